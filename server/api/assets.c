/* assets.c - /v1/assets/files and /v1/assets/packs: upload, list and read
 * back the textures, models and packs of "bring your own look", plus the
 * assets= parameter of the consumers (api.h; docs/api.md "Asset packs",
 * docs/assets.md). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "api.h"

int api_assets_param(http_req *r, const char **id, http_outcome *out)
{
    *id = http_query(r, "assets");
    if (!*id)
        return 0;
    if (!(*id)[0]) {
        *out = http_reply_error(r, 400, "bad_parameter",
                                "assets= is empty: name an asset pack by its 64-hex id, or leave the key out");
        return -1;
    }
    if (!ur_pack_is_id(*id)) {
        *out = http_reply_error(r, 404, "not_found", "pack '%.80s' not found (expected a 64-hex id)", *id);
        return -1;
    }
    return 0;
}

/* ------------------------------------------------------------ lists */

static http_outcome list(http_req *r, svc_bucket b, const char *what, const char *prefix)
{
    char **ids = NULL;
    size_t n = 0;
    char err[UG_ERR_SIZE] = "";
    svc_status st = svc_list(api_svc(r), b, &ids, &n, err);
    if (st != SVC_OK)
        return api_fail(r, st, err);
    cJSON *root = cJSON_CreateObject();
    cJSON *arr = cJSON_AddArrayToObject(root, what);
    char url[160];
    for (size_t i = 0; i < n; i++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "id", ids[i]);
        snprintf(url, sizeof url, "%s/%s", prefix, ids[i]);
        cJSON_AddStringToObject(o, "url", url);
        cJSON_AddItemToArray(arr, o);
    }
    cJSON_AddNumberToObject(root, "count", (double)n);
    svc_store_free_list(ids, n);
    char *json = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    return http_reply_json(r, 200, json, NULL, "no-store");
}

http_outcome api_asset_file_list(http_req *r)
{
    return list(r, SVC_BUCKET_ASSET_FILES, "files", "/v1/assets/files");
}

http_outcome api_pack_list(http_req *r)
{
    return list(r, SVC_BUCKET_PACKS, "packs", "/v1/assets/packs");
}

/* ------------------------------------------------------------ files */

/* 201 (stored now) or 200 (stored before), with Location. */
static http_outcome reply_stored(http_req *r, svc_status st, cJSON *root, const char *url)
{
    char *json = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    if (!json)
        return http_reply_error(r, 503, NULL, "out of memory");
    return http_reply(r, st == SVC_EXISTS ? 200 : 201,
                      &(http_body){.type = "application/json", .data = json, .len = strlen(json),
                                   .mem = HTTP_MEM_FREE, .location = url});
}

/* A float32 as the double of its shortest decimal (0.2f prints 0.2). */
static double short_double(float x)
{
    char b[40];
    for (int p = 6; p <= 9; p++) {
        snprintf(b, sizeof b, "%.*g", p, (double)x);
        double d = strtod(b, NULL);
        if ((float)d == x) return d;
    }
    return (double)x;
}

static cJSON *vec3(const float v[3])
{
    double d[3] = {short_double(v[0]), short_double(v[1]), short_double(v[2])};
    return cJSON_CreateDoubleArray(d, 3);
}

static cJSON *bounds(const float lo[3], const float hi[3])
{
    cJSON *b = cJSON_CreateObject();
    cJSON_AddItemToObject(b, "min", vec3(lo));
    cJSON_AddItemToObject(b, "max", vec3(hi));
    return b;
}

http_outcome api_asset_file_post(http_req *r)
{
    size_t len;
    const uint8_t *body = http_request_body(r, &len);
    svc_asset_file f;
    char err[UG_ERR_SIZE] = "";
    svc_status st = svc_asset_file_put(api_svc(r), body, len, http_header(r, "Content-Type"), &f, err);
    if (st != SVC_OK && st != SVC_EXISTS)
        return api_fail(r, st, err);
    char url[128];
    snprintf(url, sizeof url, "/v1/assets/files/%s", f.id);
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "id", f.id);
    cJSON_AddStringToObject(root, "url", url);
    cJSON_AddStringToObject(root, "content_type", f.content_type);
    cJSON_AddNumberToObject(root, "bytes", (double)f.bytes);
    if (f.info.kind == UR_FILE_OBJ) {
        cJSON_AddNumberToObject(root, "vertices", f.info.vertices);
        cJSON_AddNumberToObject(root, "triangles", f.info.triangles);
        cJSON_AddNumberToObject(root, "polygons", f.info.polygons);
        cJSON_AddNumberToObject(root, "degenerate", f.info.degenerate);
        cJSON_AddItemToObject(root, "bounds", bounds(f.info.lo, f.info.hi));
    } else {
        cJSON_AddNumberToObject(root, "width", f.info.width);
        cJSON_AddNumberToObject(root, "height", f.info.height);
        cJSON_AddNumberToObject(root, "transparent", f.info.transparent_permille / 1000.0);
    }
    return reply_stored(r, st, root, url);
}

http_outcome api_asset_file_get(http_req *r)
{
    const char *id = http_param(r, "id");
    uint8_t *data = NULL;
    size_t len = 0;
    const char *type = NULL;
    char err[UG_ERR_SIZE] = "";
    svc_status st = svc_asset_file_get(api_svc(r), id, &data, &len, &type, err);
    if (st != SVC_OK)
        return api_fail(r, st, err);
    char etag[40];
    snprintf(etag, sizeof etag, "\"%.32s\"", id);
    return http_reply(r, 200, &(http_body){
        .type = type, .data = data, .len = len, .mem = HTTP_MEM_FREE, .etag = etag,
        .cache_control = API_CC_IMMUTABLE, .compress = !strcmp(type, "model/obj")});
}

/* ------------------------------------------------------------ packs */

static const char *format_name(ur_file_kind k)
{
    return k == UR_FILE_PNG ? "png" : k == UR_FILE_JPEG ? "jpeg" : "obj";
}

/* A pack refused for one of its files: the error object names the slot. */
static http_outcome fail_slot(http_req *r, svc_status st, const char *msg, const char *slot)
{
    if (!slot || !slot[0])
        return api_fail(r, st, msg);
    unsigned status = api_http_status(st);
    cJSON *root = cJSON_CreateObject();
    cJSON *e = cJSON_AddObjectToObject(root, "error");
    cJSON_AddNumberToObject(e, "status", status);
    cJSON_AddStringToObject(e, "code", st == SVC_MISSING_FILE ? "missing_file" : "bad_asset");
    cJSON_AddStringToObject(e, "message", msg);
    cJSON_AddStringToObject(e, "slot", slot);
    char *json = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    return http_reply_json(r, status, json, NULL, "no-store");
}

http_outcome api_pack_post(http_req *r)
{
    size_t len;
    const uint8_t *body = http_request_body(r, &len);
    svc_pack_info *p = malloc(sizeof *p);
    if (!p)
        return http_reply_error(r, 503, NULL, "out of memory");
    char err[UG_ERR_SIZE] = "";
    svc_status st = svc_pack_put(api_svc(r), body, len, p, err);
    if (st != SVC_OK && st != SVC_EXISTS) {
        http_outcome o = (st == SVC_MISSING_FILE || st == SVC_BAD_ASSET)
                             ? fail_slot(r, st, err, p->report.failed_slot)
                             : api_fail(r, st, err);
        free(p);
        return o;
    }
    char url[128];
    snprintf(url, sizeof url, "/v1/assets/packs/%s", p->id);
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "id", p->id);
    cJSON_AddStringToObject(root, "url", url);
    cJSON_AddNumberToObject(root, "bytes", (double)p->bytes);
    char *canon = ur_pack_to_json(&p->pack);
    cJSON *cp = canon ? cJSON_Parse(canon) : NULL;
    free(canon);
    cJSON_AddItemToObject(root, "pack", cp ? cp : cJSON_CreateNull());
    cJSON *tex = cJSON_AddObjectToObject(root, "textures");
    for (int i = 0; i < UR_PACK_TEXTURES; i++) {
        if (!p->pack.texture[i][0])
            continue;
        cJSON *t = cJSON_AddObjectToObject(tex, ur_pack_texture_name(i));
        cJSON_AddStringToObject(t, "file", p->pack.texture[i]);
        cJSON_AddStringToObject(t, "format", format_name(p->report.texture[i].kind));
        cJSON_AddNumberToObject(t, "width", p->report.texture[i].width);
        cJSON_AddNumberToObject(t, "height", p->report.texture[i].height);
    }
    cJSON *mod = cJSON_AddObjectToObject(root, "models");
    for (int k = 0; k < UR_PACK_MODELS; k++) {
        if (!p->pack.model[k].file[0])
            continue;
        cJSON *m = cJSON_AddObjectToObject(mod, ur_pack_model_name(k));
        cJSON_AddStringToObject(m, "file", p->pack.model[k].file);
        cJSON_AddNumberToObject(m, "vertices", p->report.model[k].vertices);
        cJSON_AddNumberToObject(m, "triangles", p->report.model[k].triangles);
        cJSON_AddNumberToObject(m, "degenerate", p->report.model[k].degenerate);
        cJSON_AddItemToObject(m, "bounds", bounds(p->report.model[k].lo, p->report.model[k].hi));
        char murl[200];
        snprintf(murl, sizeof murl, "%s/models/%s.obj", url, ur_pack_model_name(k));
        cJSON_AddStringToObject(m, "url", murl);
    }
    cJSON *warn = cJSON_AddArrayToObject(root, "warnings");
    for (int w = 0; w < p->report.warning_count; w++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "slot", p->report.warning[w].slot);
        cJSON_AddStringToObject(o, "message", p->report.warning[w].message);
        cJSON_AddItemToArray(warn, o);
    }
    free(p);
    return reply_stored(r, st, root, url);
}

http_outcome api_pack_get(http_req *r)
{
    const char *id = http_param(r, "id");
    uint8_t *json = NULL;
    size_t len = 0;
    char err[UG_ERR_SIZE] = "";
    svc_status st = svc_pack_get(api_svc(r), id, &json, &len, err);
    if (st != SVC_OK)
        return api_fail(r, st, err);
    char etag[40];
    snprintf(etag, sizeof etag, "\"%.32s\"", id);
    return http_reply(r, 200, &(http_body){
        .type = "application/json", .data = json, .len = len, .mem = HTTP_MEM_FREE, .etag = etag,
        .cache_control = API_CC_IMMUTABLE, .compress = 1});
}

http_outcome api_pack_model(http_req *r)
{
    const char *id = http_param(r, "id"), *slot = http_param(r, "slot");
    if (!ur_pack_is_id(id))
        return http_reply_error(r, 404, "not_found", "pack '%.80s' not found (expected a 64-hex id)", id);
    if (ur_pack_model_index(slot) < 0)
        return http_reply_error(r, 404, "not_found",
                                "no model slot '%.40s' (the slots: sapling, bush, shrub, tree)", slot);
    /* The prepared mesh depends on the server's OBJ reader: revalidated,
     * with a validator of the pack, the slot and the version. */
    char tagin[200], etag[40];
    int n = snprintf(tagin, sizeof tagin, "%s|pack-model|%s|%s", UG_GENERATOR_VERSION, id, slot);
    http_etag_of(tagin, (size_t)n, etag);
    const char *inm = http_header(r, "If-None-Match");
    if (inm && !strchr(inm, '*') && http_etag_matches(r, etag))
        return http_reply_not_modified(r, etag, API_CC_SHORT, 0);
    char *text = NULL;
    size_t len = 0;
    char err[UG_ERR_SIZE] = "";
    svc_status st = svc_pack_model_obj(api_svc(r), id, slot, &text, &len, err);
    if (st != SVC_OK)
        return api_fail(r, st, err);
    return http_reply(r, 200, &(http_body){
        .type = "model/obj", .data = text, .len = len, .mem = HTTP_MEM_FREE, .etag = etag,
        .cache_control = API_CC_SHORT, .compress = 1});
}
