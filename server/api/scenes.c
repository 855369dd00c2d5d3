/* scenes.c - /v1/scenes/{seed} (the manifest) and its blobs (api.h,
 * docs/formats.md). Validators depend on the inputs only (generator
 * version, seed, map and recipe ids, part), so a revalidation is answered
 * without generating anything. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api.h"

/* Seed and map/recipe of a scene route. 0, or answered (*out). */
int api_scene_ref(http_req *r, svc_scene_ref *ref, http_outcome *out)
{
    memset(ref, 0, sizeof *ref);
    const char *seed = http_param(r, "seed");
    if (ug_parse_seed(seed, &ref->seed) != 0) {
        *out = http_reply_error(r, 400, "bad_seed",
                                "seed '%.40s': expected a decimal integer 0..4294967295 without sign, "
                                "spaces or leading zeros", seed);
        return -1;
    }
    ref->map = http_query(r, "map");
    ref->recipe = http_query(r, "recipe");
    if ((ref->map && !ref->map[0]) || (ref->recipe && !ref->recipe[0])) {
        *out = http_reply_error(r, 400, "bad_parameter", "%s= is empty: name 'default' or a 64-hex id, "
                                "or leave the key out", ref->map && !ref->map[0] ? "map" : "recipe");
        return -1;
    }
    char err[UG_ERR_SIZE] = "";
    svc_status st = svc_resolve(api_svc(r), ref, err);
    if (st != SVC_OK) {
        *out = api_fail(r, st, err);
        return -1;
    }
    return 0;
}

static void part_etag(const svc_scene_ref *ref, int part, int gz, char out[48])
{
    char in[400];
    int n;
    if (part == SVC_PART_MANIFEST)
        n = snprintf(in, sizeof in, "%s|seed=%u|map=%s|recipe=%s|manifest|variant=%d",
                     UG_GENERATOR_VERSION, (unsigned)ref->seed, ref->map_id, ref->recipe_id,
                     ref->variant);
    else
        n = snprintf(in, sizeof in, "%s|seed=%u|map=%s|recipe=%s|blob=%s", UG_GENERATOR_VERSION,
                     (unsigned)ref->seed, ref->map_id, ref->recipe_id, ug_blob_name((ug_blob)part));
    char t[40];
    http_etag_of(in, (size_t)n, t);
    if (gz)
        http_etag_gz(t, out);
    else
        memcpy(out, t, 40);
}

static const char *part_type(int part)
{
    if (part == SVC_PART_MANIFEST)
        return "application/json";
    if (part == UG_BLOB_HEIGHT_PNG)
        return "image/png";
    return "application/octet-stream";
}

static http_outcome serve_part(http_req *r, int part)
{
    svc *s = api_svc(r);
    svc_scene_ref ref;
    http_outcome out;
    if (api_scene_ref(r, &ref, &out))
        return out;
    char plain[48], gzt[48];
    part_etag(&ref, part, 0, plain);
    part_etag(&ref, part, 1, gzt);
    int gz = http_accepts_gzip(r);
    int compressible = svc_part_compressible(part);
    const char *cc = ref.variant == 0 ? API_CC_IMMUTABLE : API_CC_SHORT;
    /* A validator we gave out: no need to touch the scene. "*" proves
     * nothing about this scene (its map may not exist): look it up. */
    const char *inm = http_header(r, "If-None-Match");
    if (inm && !strchr(inm, '*') && (http_etag_matches(r, plain) || http_etag_matches(r, gzt)))
        return http_reply_not_modified(r, gz && compressible ? gzt : plain, cc, compressible);
    svc_scene *sc = NULL;
    char err[UG_ERR_SIZE] = "";
    svc_status st = svc_scene_acquire(s, &ref, &sc, err);
    if (st != SVC_OK)
        return api_fail(r, st, err);
    char prefix[64], suffix[200];
    snprintf(prefix, sizeof prefix, "/v1/scenes/%u/", (unsigned)ref.seed);
    snprintf(suffix, sizeof suffix, "?map=%s&recipe=%s", ref.map, ref.recipe);
    svc_blob *blob = NULL;
    int is_gz = 0;
    st = svc_scene_part(s, sc, &ref, part, gz, prefix, suffix, &blob, &is_gz, err);
    svc_scene_release(s, sc);
    if (st != SVC_OK)
        return api_fail(r, st, err);
    return http_reply(r, 200, &(http_body){
        .type = part_type(part), .data = svc_blob_data(blob), .len = svc_blob_len(blob),
        .mem = HTTP_MEM_SHARED, .release = svc_blob_unref, .release_cls = blob,
        .etag = is_gz ? gzt : plain, .cache_control = cc,
        .vary = compressible && (is_gz || svc_blob_len(blob) >= HTTP_GZIP_MIN),
        .encoding = is_gz ? "gzip" : NULL});
}

http_outcome api_scene_part(http_req *r)
{
    return serve_part(r, *(const int *)http_route_arg(r));
}

http_outcome api_scene_instances(http_req *r)
{
    const char *kind = http_param(r, "kind");
    for (int k = 0; k < UG_KIND_COUNT; k++)
        if (!strcmp(kind, ug_kind_name((ug_kind)k)))
            return serve_part(r, UG_BLOB_INSTANCES + k);
    return http_reply_error(r, 404, "unknown_kind", "no foliage kind '%.60s' (sapling, bush, shrub, tree)",
                            kind);
}
