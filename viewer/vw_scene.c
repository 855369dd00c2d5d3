/* vw_scene.c - a scene from a server or from the library. See vw_scene.h. */
#include "vw_scene.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "vw_manifest.h"
#include "ug.h"

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

/* Blobs are little-endian float32; swap on a big-endian host. */
static void le_floats(float *f, size_t n)
{
    const uint16_t probe = 1;
    if (*(const uint8_t *)&probe)
        return;
    uint8_t *b = (uint8_t *)f;
    for (size_t i = 0; i < n; i++, b += 4) {
        uint8_t t0 = b[0], t1 = b[1];
        b[0] = b[3];
        b[1] = b[2];
        b[2] = t1;
        b[3] = t0;
    }
}

void vw_scene_destroy(vw_scene *s)
{
    if (!s)
        return;
    if (s->generated) {
        ug_scene_destroy(s->generated);
    } else {
        free(s->height_map);
        free(s->variant_map);
        free(s->leaf_layer_map);
        for (int k = 0; k < UG_KIND_COUNT; k++)
            free(s->matrices[k]);
    }
    free(s);
}

static int fetch_blob(const vw_http_desc *http, const char *manifest_url,
                      const vw_manifest_blob *b, const char *name, float **out, char *err)
{
    *out = NULL;
    char url[VW_URL_MAX];
    if (vw_manifest_resolve(manifest_url, b->url, url, sizeof url)) {
        ug_errf(err, "manifest: %s: URL too long", name);
        return -1;
    }
    uint8_t *data;
    size_t len;
    if (vw_http_get(http, url, b->bytes, &data, &len, NULL, err))
        return -1;
    if (len != b->bytes) {
        ug_errf(err, "GET %s: %zu bytes, the manifest says %zu", url, len, b->bytes);
        free(data);
        return -1;
    }
    le_floats((float *)(void *)data, len / 4);
    *out = (float *)(void *)data;  /* malloc'd memory is suitably aligned for float */
    return 0;
}

int vw_scene_fetch(const vw_http_desc *http, const char *server, uint32_t seed, const char *map,
                   const char *recipe, vw_scene **out, char *err)
{
    *out = NULL;
    double t0 = now_ms();
    char emap[200], erecipe[200], url[VW_URL_MAX];
    if (vw_http_escape(map ? map : "default", emap, sizeof emap) ||
        vw_http_escape(recipe ? recipe : "default", erecipe, sizeof erecipe)) {
        ug_errf(err, "map or recipe id too long");
        return -1;
    }
    size_t sl = strlen(server);
    while (sl && server[sl - 1] == '/')
        sl--;
    int n = snprintf(url, sizeof url, "%.*s/v1/scenes/%u?map=%s&recipe=%s", (int)sl, server,
                     (unsigned)seed, emap, erecipe);
    if (n < 0 || (size_t)n >= sizeof url) {
        ug_errf(err, "server URL too long");
        return -1;
    }
    uint8_t *json;
    size_t len;
    if (vw_http_get(http, url, VW_MANIFEST_MAX_BYTES, &json, &len, NULL, err))
        return -1;
    vw_manifest *m = malloc(sizeof *m);
    vw_scene *s = calloc(1, sizeof *s);
    if (!m || !s) {
        ug_errf(err, "out of memory");
        goto fail;
    }
    char merr[UG_ERR_SIZE];
    if (vw_manifest_parse((const char *)json, len, m, merr)) {
        ug_errf(err, "GET %s: %s", url, merr);
        goto fail;
    }
    if (m->seed != seed) {
        ug_errf(err, "GET %s: the manifest is for seed %u", url, (unsigned)m->seed);
        goto fail;
    }
    s->seed = seed;
    snprintf(s->map, sizeof s->map, "%s", m->map);
    snprintf(s->recipe, sizeof s->recipe, "%s", m->recipe);
    s->width = m->width;
    s->height = m->height;
    s->extent[0] = m->extent[0];
    s->extent[1] = m->extent[1];
    if (fetch_blob(http, url, &m->blob[UG_BLOB_HEIGHT_F32], "height", &s->height_map, err) ||
        fetch_blob(http, url, &m->blob[UG_BLOB_VARIANT_F32], "variant", &s->variant_map, err) ||
        fetch_blob(http, url, &m->blob[UG_BLOB_LEAF_LAYER_F32], "leaf_layer", &s->leaf_layer_map,
                   err))
        goto fail;
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        s->count[k] = m->count[k];
        if (!m->count[k])
            continue;  /* an empty buffer needs no request */
        if (fetch_blob(http, url, &m->blob[UG_BLOB_INSTANCES + k], ug_kind_name((ug_kind)k),
                       &s->matrices[k], err))
            goto fail;
    }
    free(json);
    free(m);
    s->load_ms = now_ms() - t0;
    *out = s;
    return 0;
fail:
    free(json);
    free(m);
    vw_scene_destroy(s);
    return -1;
}

int vw_scene_generate(uint32_t seed, const ug_image *map, const ug_recipe *recipe,
                      const char *map_name, const char *recipe_name, vw_scene **out, char *err)
{
    *out = NULL;
    double t0 = now_ms();
    ug_image def = {0, 0, NULL};
    if (!map) {
        size_t len;
        const uint8_t *png = ug_default_map_png(&len);
        char perr[UG_ERR_SIZE];
        if (ug_png_decode(png, len, &def, perr) != UG_OK) {
            ug_errf(err, "embedded default map: %s", perr);
            return -1;
        }
        map = &def;
    }
    vw_scene *s = calloc(1, sizeof *s);
    if (!s) {
        ug_image_free(&def);
        ug_errf(err, "out of memory");
        return -1;
    }
    ug_generate_desc gd = {.seed = seed, .map = map, .recipe = recipe, .threads = 2};
    char gerr[UG_ERR_SIZE];
    ug_status st = ug_scene_generate(&gd, &s->generated, gerr);
    ug_image_free(&def);
    if (st != UG_OK) {
        ug_errf(err, "generating seed %u: %s", (unsigned)seed, gerr);
        free(s);
        return -1;
    }
    const ug_scene *g = s->generated;
    s->seed = seed;
    snprintf(s->map, sizeof s->map, "%s", map_name ? map_name : "default");
    snprintf(s->recipe, sizeof s->recipe, "%s", recipe_name ? recipe_name : "default");
    s->width = g->width;
    s->height = g->height;
    s->extent[0] = g->extent[0];
    s->extent[1] = g->extent[1];
    s->height_map = g->height_map;
    s->variant_map = g->variant_map;
    s->leaf_layer_map = g->leaf_layer_map;
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        s->count[k] = g->foliage[k].count;
        s->matrices[k] = g->foliage[k].matrices;
    }
    s->load_ms = now_ms() - t0;
    *out = s;
    return 0;
}

void vw_scene_data(const vw_scene *s, ur_scene_data *d)
{
    memset(d, 0, sizeof *d);
    d->width = s->width;
    d->height = s->height;
    d->extent[0] = s->extent[0];
    d->extent[1] = s->extent[1];
    d->height_map = s->height_map;
    d->variant_map = s->variant_map;
    d->leaf_layer_map = s->leaf_layer_map;
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        d->foliage[k].count = s->count[k];
        d->foliage[k].matrices = s->matrices[k];
    }
}

int vw_scene_instances(const vw_scene *s)
{
    int n = 0;
    for (int k = 0; k < UG_KIND_COUNT; k++)
        n += s->count[k];
    return n;
}
