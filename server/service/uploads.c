/* uploads.c - maps and recipes: validated, stored content-addressed, read
 * back, decoded for generation (svc.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "svc_internal.h"

static void image_free(void *v)
{
    ug_image *img = v;
    ug_image_free(img);
    free(img);
}

static size_t image_bytes(const ug_image *img)
{
    return sizeof *img + (size_t)img->width * (size_t)img->height * 4;
}

svc_status svc_map_put(svc *s, const void *png, size_t len, svc_upload *out, char *err)
{
    memset(out, 0, sizeof *out);
    if (len == 0) {
        ug_errf(err, "empty body: POST the PNG file's bytes");
        return SVC_EMPTY;
    }
    /* Decoding takes up to 4 bytes per pixel of IHDR's size (what the
     * generation budget lends, never waiting): a PNG without a readable
     * IHDR reserves nothing and fails at once. */
    uint64_t need = 0;
    const uint8_t *b = png;
    if (len >= 24 && !memcmp(b + 12, "IHDR", 4)) {
        uint64_t w = ((uint64_t)b[16] << 24) | ((uint64_t)b[17] << 16) | ((uint64_t)b[18] << 8) | b[19];
        uint64_t h = ((uint64_t)b[20] << 24) | ((uint64_t)b[21] << 16) | ((uint64_t)b[22] << 8) | b[23];
        if (w <= UG_MAP_MAX_DIM && h <= UG_MAP_MAX_DIM)
            need = 4 * w * h;
    }
    if (need && svc_gen_pool_try_reserve(s->gen, need)) {
        ug_errf(err, "the server's working memory is taken by generations and other uploads now "
                "(--gen-memory-mb); retry");
        return SVC_BUSY;
    }
    ug_image *img = calloc(1, sizeof *img);
    char e[UG_ERR_SIZE] = "";
    ug_status gs = img ? ug_png_decode(png, len, img, e) : UG_ERR_NOMEM;
    if (gs != UG_OK) {
        if (need)
            svc_gen_pool_release(s->gen, need);
        free(img);
        if (gs == UG_ERR_FORMAT) {
            ug_errf(err, "not a PNG file: %s", e);
            return SVC_NOT_PNG;
        }
        if (gs == UG_ERR_NOMEM) {
            ug_errf(err, "out of memory decoding the map");
            return SVC_NOMEM;
        }
        ug_errf(err, "unusable PNG: %s", e);
        return SVC_BAD_PNG;
    }
    ug_sha256_hex(png, len, out->id);
    int st = svc_store_put(s->store, SVC_BUCKET_MAPS, out->id, png, len, e);
    if (st != SVC_STORE_OK && st != SVC_STORE_EXISTS) {
        image_free(img);
        if (need)
            svc_gen_pool_release(s->gen, need);
        fprintf(stderr, "STORE: map %s: %s\n", out->id, e);
        ug_errf(err, "%s", e);
        return svc_status_of_store(st);
    }
    out->width = img->width;
    out->height = img->height;
    out->bytes = len;
    /* The next scene with this map needs it decoded: keep it. */
    char key[80];
    snprintf(key, sizeof key, "m:%s", out->id);
    svc_cache_release(s->cache, svc_cache_put(s->cache, key, img, image_bytes(img), image_free));
    if (need)
        svc_gen_pool_release(s->gen, need);   /* the image is the cache's now */
    return st == SVC_STORE_EXISTS ? SVC_EXISTS : SVC_OK;
}

svc_status svc_recipe_put(svc *s, const void *json, size_t len, svc_upload *out, char *err)
{
    memset(out, 0, sizeof *out);
    ug_recipe rec;
    char e[UG_ERR_SIZE] = "";
    if (ug_recipe_parse(json, len, &rec, e) != UG_OK) {
        ug_errf(err, "%s", e[0] ? e : "invalid recipe");
        return SVC_BAD_RECIPE;
    }
    ug_recipe_id(&rec, out->id);
    char *canon = ug_recipe_to_json(&rec, 0);
    if (!canon) {
        ug_errf(err, "out of memory");
        return SVC_NOMEM;
    }
    out->bytes = strlen(canon);
    int st = strcmp(out->id, s->defaults.recipe_id)
                 ? svc_store_put(s->store, SVC_BUCKET_RECIPES, out->id, canon, out->bytes, e)
                 : SVC_STORE_EXISTS;
    free(canon);
    if (st != SVC_STORE_OK && st != SVC_STORE_EXISTS) {
        ug_errf(err, "%s", e);
        return svc_status_of_store(st);
    }
    return st == SVC_STORE_EXISTS ? SVC_EXISTS : SVC_OK;
}

svc_status svc_get_bytes(svc *s, svc_bucket b, const char *id, uint8_t **data, size_t *len,
                         int *builtin, char *err)
{
    *data = NULL;
    *len = 0;
    *builtin = 0;
    const char *what = b == SVC_BUCKET_MAPS ? "map" : "recipe";
    if (!strcmp(id, b == SVC_BUCKET_MAPS ? s->defaults.map_id : s->defaults.recipe_id)) {
        *builtin = 1;
        return SVC_OK;
    }
    char e[UG_ERR_SIZE] = "";
    int st = svc_store_get(s->store, b, id, data, len, e);
    if (st == SVC_STORE_NOTFOUND)
        ug_errf(err, "%s '%s' not found", what, id);
    else if (st != SVC_STORE_OK)
        ug_errf(err, "%s", e);
    return svc_status_of_store(st);
}

svc_status svc_list(svc *s, svc_bucket b, char ***ids, size_t *n, char *err)
{
    return svc_status_of_store(svc_store_list(s->store, b, ids, n, err));
}

svc_status svc__map_acquire(svc *s, const char *map_id, const ug_image **img, svc_cache_entry **hold,
                            char *err)
{
    *hold = NULL;
    *img = NULL;
    if (!strcmp(map_id, s->defaults.map_id)) {
        *img = &s->default_map;
        return SVC_OK;
    }
    char key[80];
    snprintf(key, sizeof key, "m:%s", map_id);
    svc_cache_result res;
    svc_cache_entry *e = svc_cache_acquire(s->cache, key, &res, NULL);
    if (!e) {
        ug_errf(err, "out of memory");
        return SVC_NOMEM;
    }
    if (res == SVC_CACHE_FAILED) {
        svc_status st = (svc_status)svc_cache_fail_status(e);
        ug_errf(err, "%s", svc_cache_fail_message(e));
        svc_cache_release(s->cache, e);
        return st;
    }
    if (res == SVC_CACHE_PRODUCE) {
        char m[UG_ERR_SIZE] = "";
        uint8_t *png = NULL;
        size_t len = 0;
        int builtin = 0;
        svc_status st = svc_get_bytes(s, SVC_BUCKET_MAPS, map_id, &png, &len, &builtin, m);
        ug_image *decoded = NULL;
        if (st == SVC_OK) {
            decoded = calloc(1, sizeof *decoded);
            char e2[UG_ERR_SIZE] = "";
            ug_status gs = decoded ? ug_png_decode(png, len, decoded, e2) : UG_ERR_NOMEM;
            if (gs != UG_OK) {
                free(decoded);
                decoded = NULL;
                st = gs == UG_ERR_NOMEM ? SVC_NOMEM : SVC_INTERNAL;
                snprintf(m, sizeof m, "stored map '%.64s' cannot be decoded: %.150s", map_id, e2);
            }
        } else if (st != SVC_NOT_FOUND) {
            char m2[UG_ERR_SIZE];
            snprintf(m2, sizeof m2, "map '%.64s': %.150s", map_id, m);
            memcpy(m, m2, sizeof m);
        }
        free(png);
        if (!decoded) {
            svc_cache_fail(s->cache, e, (int)st, m);
            ug_errf(err, "%s", m);
            svc_cache_release(s->cache, e);
            return st;
        }
        svc_cache_publish(s->cache, e, decoded, image_bytes(decoded), image_free);
    }
    *hold = e;
    *img = svc_cache_value(e);
    return SVC_OK;
}

svc_status svc__recipe_load(svc *s, const char *recipe_id, ug_recipe *out, char *err)
{
    uint8_t *json = NULL;
    size_t len = 0;
    int builtin = 0;
    char m[UG_ERR_SIZE] = "";
    svc_status st = svc_get_bytes(s, SVC_BUCKET_RECIPES, recipe_id, &json, &len, &builtin, m);
    if (st != SVC_OK) {
        if (st == SVC_NOT_FOUND)
            ug_errf(err, "%s", m);
        else
            ug_errf(err, "recipe '%.64s': %.150s", recipe_id, m);
        return st;
    }
    if (builtin) {
        *out = s->default_recipe;
        return SVC_OK;
    }
    ug_status gs = ug_recipe_parse((const char *)json, len, out, m);
    free(json);
    if (gs != UG_OK) {
        ug_errf(err, "stored recipe '%.64s' cannot be parsed: %.150s", recipe_id, m);
        return SVC_INTERNAL;
    }
    return SVC_OK;
}
