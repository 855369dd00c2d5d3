/* uploads.c - /v1/maps and /v1/recipes: list, upload, read back (api.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "api.h"

static svc_bucket bucket_of(const http_req *r)
{
    return *(const svc_bucket *)http_route_arg(r);
}

static const char *bucket_name(svc_bucket b)
{
    return b == SVC_BUCKET_MAPS ? "maps" : "recipes";
}

http_outcome api_upload_list(http_req *r)
{
    svc_bucket b = bucket_of(r);
    char **ids = NULL;
    size_t n = 0;
    char err[UG_ERR_SIZE] = "";
    svc_status st = svc_list(api_svc(r), b, &ids, &n, err);
    if (st != SVC_OK)
        return api_fail(r, st, err);
    const char *what = bucket_name(b);
    cJSON *root = cJSON_CreateObject();
    cJSON *arr = cJSON_AddArrayToObject(root, what);
    char url[128];
    cJSON *d = cJSON_CreateObject();
    cJSON_AddStringToObject(d, "id", "default");
    snprintf(url, sizeof url, "/v1/%s/default", what);
    cJSON_AddStringToObject(d, "url", url);
    cJSON_AddItemToArray(arr, d);
    for (size_t i = 0; i < n; i++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "id", ids[i]);
        snprintf(url, sizeof url, "/v1/%s/%s", what, ids[i]);
        cJSON_AddStringToObject(o, "url", url);
        cJSON_AddItemToArray(arr, o);
    }
    cJSON_AddNumberToObject(root, "count", (double)n + 1);
    svc_store_free_list(ids, n);
    char *json = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    return http_reply_json(r, 200, json, NULL, "no-store");
}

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

http_outcome api_map_post(http_req *r)
{
    size_t len;
    const uint8_t *body = http_request_body(r, &len);
    svc_upload up;
    char err[UG_ERR_SIZE] = "";
    svc_status st = svc_map_put(api_svc(r), body, len, &up, err);
    if (st != SVC_OK && st != SVC_EXISTS)
        return api_fail(r, st, err);
    char url[128];
    snprintf(url, sizeof url, "/v1/maps/%s", up.id);
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "id", up.id);
    cJSON_AddNumberToObject(root, "width", up.width);
    cJSON_AddNumberToObject(root, "height", up.height);
    cJSON_AddNumberToObject(root, "bytes", (double)up.bytes);
    cJSON_AddStringToObject(root, "url", url);
    return reply_stored(r, st, root, url);
}

http_outcome api_recipe_post(http_req *r)
{
    size_t len;
    const uint8_t *body = http_request_body(r, &len);
    svc_upload up;
    char err[UG_ERR_SIZE] = "";
    svc_status st = svc_recipe_put(api_svc(r), body, len, &up, err);
    if (st != SVC_OK && st != SVC_EXISTS)
        return api_fail(r, st, err);
    char url[128];
    snprintf(url, sizeof url, "/v1/recipes/%s", up.id);
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "id", up.id);
    cJSON_AddStringToObject(root, "url", url);
    return reply_stored(r, st, root, url);
}

/* GET /v1/{maps,recipes}/{id}: "default" (revalidated: it changes with the
 * server's version) or a content id (immutable). */
http_outcome api_upload_get(http_req *r)
{
    svc *s = api_svc(r);
    svc_bucket b = bucket_of(r);
    const char *what = b == SVC_BUCKET_MAPS ? "map" : "recipe";
    const char *id = http_param(r, "id");
    if (!svc_valid_id(id))
        return http_reply_error(r, 404, NULL, "%s '%.80s' not found (expected 'default' or a 64-hex id)",
                                what, id);
    const svc_defaults *d = svc_get_defaults(s);
    int is_default = !strcmp(id, "default");
    const char *real = !is_default ? id : b == SVC_BUCKET_MAPS ? d->map_id : d->recipe_id;
    char etag[40];
    snprintf(etag, sizeof etag, "\"%.32s\"", real);
    uint8_t *data = NULL;
    size_t len = 0;
    int builtin = 0;
    char err[UG_ERR_SIZE] = "";
    svc_status st = svc_get_bytes(s, b, real, &data, &len, &builtin, err);
    if (st != SVC_OK)
        return api_fail(r, st, err);
    http_body body = {
        .type = b == SVC_BUCKET_MAPS ? "image/png" : "application/json",
        .data = data, .len = len, .mem = HTTP_MEM_FREE, .etag = etag,
        .cache_control = is_default ? API_CC_SHORT : API_CC_IMMUTABLE,
        .compress = b == SVC_BUCKET_RECIPES,
    };
    if (builtin) {
        body.data = b == SVC_BUCKET_MAPS ? (const void *)d->map_png : (const void *)d->recipe_json;
        body.len = b == SVC_BUCKET_MAPS ? d->map_len : strlen(d->recipe_json);
        body.mem = HTTP_MEM_STATIC;
    }
    return http_reply(r, 200, &body);
}
