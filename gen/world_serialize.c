/* world_serialize.c - a tile's blobs and manifest (ug_world.h), byte for
 * byte as docs/formats.md ("World tiles") specifies. The blobs are the
 * scene's (serialize.c) over the tile's scene view; the manifest is built
 * here with the same number rules (ug_fmt.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "uc_constants.h"   /* the sky (assets/constants.json) */
#include "ug_fmt.h"
#include "ug_world.h"

ug_status ug_tile_blob(const ug_tile *t, ug_blob b, uint8_t **out, size_t *len, char *err)
{
    if (!t) {
        if (out)
            *out = NULL;
        if (len)
            *len = 0;
        ug_errf(err, "serialize: no tile");
        return UG_ERR_INVALID;
    }
    return ug_scene_blob(&t->scene, b, out, len, err);
}

static cJSON *num_f(float v)
{
    char t[32];
    ug__fmt_float(v, t);
    return cJSON_CreateRaw(t);
}

static cJSON *num_i(long long v)
{
    char t[32];
    snprintf(t, sizeof t, "%lld", v);
    return cJSON_CreateRaw(t);
}

/* The shortest text (up to 17 significant digits) that reads back (strtod)
 * as the same double; integers below 2^53 without a point. */
static cJSON *num_d(double v)
{
    char t[40];
    if (v == 0.0 || !isfinite(v))
        strcpy(t, "0");
    else if (fabs(v) < 9007199254740992.0 && v == floor(v))
        snprintf(t, sizeof t, "%.0f", v);
    else
        for (int p = 1; p <= 17; p++) {
            snprintf(t, sizeof t, "%.*g", p, v);
            if (strtod(t, NULL) == v)
                break;
        }
    return cJSON_CreateRaw(t);
}

static void add(cJSON *obj, const char *key, cJSON *v, int *ok)
{
    if (!obj || !v || !cJSON_AddItemToObject(obj, key, v)) {
        cJSON_Delete(v);
        *ok = 0;
    }
}

static void push(cJSON *arr, cJSON *v, int *ok)
{
    if (!arr || !v || !cJSON_AddItemToArray(arr, v)) {
        cJSON_Delete(v);
        *ok = 0;
    }
}

static cJSON *url(const char *prefix, ug_blob b, const char *suffix)
{
    const char *name = ug_blob_name(b);
    size_t n = strlen(prefix) + strlen(name) + strlen(suffix) + 1;
    char *t = malloc(n);
    if (!t)
        return NULL;
    snprintf(t, n, "%s%s%s", prefix, name, suffix);
    cJSON *s = cJSON_CreateString(t);
    free(t);
    return s;
}

/* height.png's scale: as serialize.c (range / 65535 as float32, 0 if flat). */
static float png_scale(const ug_scene *s)
{
    double range = (double)s->height_max - (double)s->height_min;
    return range > 0.0 ? (float)(range / 65535.0) : 0.0f;
}

char *ug_tile_manifest_json(const ug_tile *t, const char *map_id, const char *recipe_id,
                            const char *url_prefix, const char *url_suffix)
{
    if (!t || !map_id || !recipe_id)
        return NULL;
    const ug_scene *s = &t->scene;
    const char *pre = url_prefix ? url_prefix : "", *suf = url_suffix ? url_suffix : "";
    int ok = 1;
    cJSON *root = cJSON_CreateObject();
    add(root, "generator", cJSON_CreateString(UG_GENERATOR_VERSION), &ok);
    add(root, "world", cJSON_CreateString(UG_WORLD_VERSION), &ok);
    add(root, "seed", num_i((long long)s->seed), &ok);
    add(root, "map", cJSON_CreateString(map_id), &ok);
    add(root, "recipe", cJSON_CreateString(recipe_id), &ok);
    add(root, "level", num_i(t->level), &ok);
    add(root, "tx", num_i(t->tx), &ok);
    add(root, "ty", num_i(t->ty), &ok);
    add(root, "tile_size", num_f(t->tile_size), &ok);
    cJSON *ext = cJSON_CreateArray();
    push(ext, num_f(s->extent[0]), &ok);
    push(ext, num_f(s->extent[1]), &ok);
    add(root, "extent", ext, &ok);
    cJSON *org = cJSON_CreateArray();
    push(org, num_d(t->origin[0]), &ok);
    push(org, num_d(t->origin[1]), &ok);
    add(root, "origin", org, &ok);
    cJSON *ot = cJSON_CreateArray();
    push(ot, num_i(t->origin_tile[0]), &ok);
    push(ot, num_i(t->origin_tile[1]), &ok);
    add(root, "origin_tile", ot, &ok);
    add(root, "layout", cJSON_CreateString("vertex"), &ok);
    add(root, "spacing", num_f(t->spacing), &ok);

    static const char *const grid_keys[3] = {"height", "variant", "leaf_layer"};
    cJSON *grids = cJSON_CreateObject();
    for (int g = 0; g < 3; g++) {
        cJSON *o = cJSON_CreateObject();
        add(o, "width", num_i(s->width), &ok);
        add(o, "height", num_i(s->height), &ok);
        add(o, "format", cJSON_CreateString("float32le"), &ok);
        add(o, "bytes", num_i((long long)s->width * (long long)s->height * 4), &ok);
        add(o, "url", url(pre, (ug_blob)g, suf), &ok);
        if (g == 0) {
            add(o, "min", num_f(s->height_min), &ok);
            add(o, "max", num_f(s->height_max), &ok);
        }
        add(grids, grid_keys[g], o, &ok);
    }
    add(root, "grids", grids, &ok);

    cJSON *hp = cJSON_CreateObject();
    add(hp, "url", url(pre, UG_BLOB_HEIGHT_PNG, suf), &ok);
    add(hp, "width", num_i(s->width), &ok);
    add(hp, "height", num_i(s->height), &ok);
    add(hp, "bit_depth", num_i(16), &ok);
    add(hp, "offset", num_f(s->height_min), &ok);
    add(hp, "scale", num_f(png_scale(s)), &ok);
    add(root, "height_png", hp, &ok);

    cJSON *fol = cJSON_CreateArray();
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        cJSON *o = cJSON_CreateObject();
        add(o, "kind", cJSON_CreateString(ug_kind_name((ug_kind)k)), &ok);
        add(o, "count", num_i(s->foliage[k].count > 0 ? s->foliage[k].count : 0), &ok);
        add(o, "stride", num_i(64), &ok);
        add(o, "format", cJSON_CreateString("mat4x4_float32le_column_major"), &ok);
        add(o, "url", url(pre, (ug_blob)(UG_BLOB_INSTANCES + k), suf), &ok);
        add(o, "max_level", num_i(t->max_level[k]), &ok);
        push(fol, o, &ok);
    }
    add(root, "foliage", fol, &ok);
    static const float sky[3] = UC_SKY_RGB8;
    cJSON *sk = cJSON_CreateArray();
    for (int i = 0; i < 3; i++)
        push(sk, num_f(sky[i]), &ok);
    add(root, "sky", sk, &ok);

    char *txt = ok ? cJSON_Print(root) : NULL;
    cJSON_Delete(root);
    if (!txt)
        return NULL;
    size_t n = strlen(txt);
    char *outs = malloc(n + 2);
    if (outs) {
        memcpy(outs, txt, n);
        outs[n] = '\n';
        outs[n + 1] = '\0';
    }
    cJSON_free(txt);
    return outs;
}
