/* serialize.c - a scene's blobs and manifest, byte for byte as specified in
 * docs/formats.md, and SHA-256 content ids (OpenSSL EVP).
 *
 * Every multi-byte value is written explicitly little-endian, whatever the
 * host. Numbers in the manifest use the fewest significant digits that read
 * back as the same float32 (or the exact integer), so manifests are
 * byte-identical across machines.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>
#include <openssl/evp.h>
#include <zlib.h>

#include "ug.h"
#include "uc_constants.h"   /* camera, sky (assets/constants.json) */
#include "ug_fmt.h"

static const char *const blob_names[UG_BLOB_COUNT] = {
    "height.f32",
    "variant.f32",
    "leaf_layer.f32",
    "height.png",
    "instances/sapling.bin",
    "instances/bush.bin",
    "instances/shrub.bin",
    "instances/tree.bin",
};

const char *ug_blob_name(ug_blob b)
{
    return (unsigned)b < UG_BLOB_COUNT ? blob_names[b] : NULL;
}

void ug_sha256_hex(const void *data, size_t len, char out[65])
{
    static const char hex[] = "0123456789abcdef";
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned int n = 0;
    if (!EVP_Digest(len ? data : "", len, md, &n, EVP_sha256(), NULL) || n != 32) {
        memset(out, '0', 64);
        out[64] = '\0';
        return;
    }
    for (unsigned i = 0; i < 32; i++) {
        out[2 * i] = hex[md[i] >> 4];
        out[2 * i + 1] = hex[md[i] & 15];
    }
    out[64] = '\0';
}

/* ------------------------------------------------------------ helpers */

static void put_f32le(uint8_t *p, float v)
{
    uint32_t u;
    memcpy(&u, &v, 4);
    p[0] = (uint8_t)u;
    p[1] = (uint8_t)(u >> 8);
    p[2] = (uint8_t)(u >> 16);
    p[3] = (uint8_t)(u >> 24);
}


static const float *grid_of(const ug_scene *s, ug_blob b)
{
    return b == UG_BLOB_HEIGHT_F32    ? s->height_map
           : b == UG_BLOB_VARIANT_F32 ? s->variant_map
                                      : s->leaf_layer_map;
}

/* height.png scale: metres per 16-bit step, a float32 (0 for a flat scene). */
static float png_scale(const ug_scene *s)
{
    double range = (double)s->height_max - (double)s->height_min;
    return range > 0.0 ? (float)(range / 65535.0) : 0.0f;
}

static ug_status height_png(const ug_scene *s, uint8_t **out, size_t *len, char *err)
{
    size_t n = (size_t)s->width * (size_t)s->height;
    uint16_t *px = malloc(n * sizeof *px);
    if (!px) {
        ug_errf(err, "serialize: out of memory");
        return UG_ERR_NOMEM;
    }
    double off = (double)s->height_min;
    float scale = png_scale(s);
    /* PNG rows run top first and the top row is the far edge y = extent[1]
     * ("seen from above", like scene maps): PNG row r holds grid row
     * height - 1 - r. */
    for (int r = 0; r < s->height; r++) {
        const float *src = s->height_map + (size_t)(s->height - 1 - r) * (size_t)s->width;
        uint16_t *dst = px + (size_t)r * (size_t)s->width;
        for (int i = 0; i < s->width; i++) {
            double v = scale > 0.0f ? ((double)src[i] - off) / (double)scale : 0.0;
            double q = floor(v + 0.5);
            dst[i] = (uint16_t)(q < 0.0 ? 0.0 : q > 65535.0 ? 65535.0 : q);
        }
    }
    char offs[32], scales[32], seed[16];
    ug__fmt_float(s->height_min, offs);
    ug__fmt_float(scale, scales);
    snprintf(seed, sizeof seed, "%u", (unsigned)s->seed);
    const char *kv[] = {"Software",          UG_GENERATOR_VERSION,
                        "understory:seed",   seed,
                        "understory:offset", offs,
                        "understory:scale",  scales,
                        "understory:units",  "height in metres = offset + sample * scale",
                        NULL};
    ug_status st = ug_png_encode_gray16(px, s->width, s->height, kv, out, len, err);
    free(px);
    return st;
}

ug_status ug_scene_blob(const ug_scene *s, ug_blob b, uint8_t **out, size_t *len, char *err)
{
    if (out)
        *out = NULL;
    if (len)
        *len = 0;
    if (!s || !out || !len || (unsigned)b >= UG_BLOB_COUNT) {
        ug_errf(err, "serialize: bad scene, blob or output");
        return UG_ERR_INVALID;
    }
    if (b <= UG_BLOB_HEIGHT_PNG) {
        if (s->width <= 0 || s->height <= 0 || s->width > UG_MAX_GRID ||
            s->height > UG_MAX_GRID || !grid_of(s, b == UG_BLOB_HEIGHT_PNG ? UG_BLOB_HEIGHT_F32 : b)) {
            ug_errf(err, "serialize: scene has no grid");
            return UG_ERR_INVALID;
        }
    }
    if (b == UG_BLOB_HEIGHT_PNG)
        return height_png(s, out, len, err);
    const float *src;
    size_t nf;
    if (b < UG_BLOB_HEIGHT_PNG) {
        src = grid_of(s, b);
        nf = (size_t)s->width * (size_t)s->height;
    } else {
        const ug_instances *in = &s->foliage[b - UG_BLOB_INSTANCES];
        if (in->count < 0 || in->count > UG_MAX_INSTANCES || (in->count && !in->matrices)) {
            ug_errf(err, "serialize: bad instance set");
            return UG_ERR_INVALID;
        }
        src = in->matrices;
        nf = (size_t)in->count * 16;
    }
    uint8_t *d = malloc(nf * 4 + 1); /* +1: a valid pointer for empty blobs */
    if (!d) {
        ug_errf(err, "serialize: out of memory");
        return UG_ERR_NOMEM;
    }
    for (size_t i = 0; i < nf; i++)
        put_f32le(d + 4 * i, src[i]);
    *out = d;
    *len = nf * 4;
    return UG_OK;
}

/* ------------------------------------------------------------ manifest */

static cJSON *num_f(float v)
{
    char t[32];
    ug__fmt_float(v, t);
    return cJSON_CreateRaw(t);
}

static cJSON *num_u(unsigned long long v)
{
    char t[32];
    snprintf(t, sizeof t, "%llu", v);
    return cJSON_CreateRaw(t);
}

static cJSON *arr_f(const float *v, int n)
{
    cJSON *a = cJSON_CreateArray();
    for (int i = 0; a && i < n; i++) {
        cJSON *x = num_f(v[i]);
        if (!x || !cJSON_AddItemToArray(a, x)) {
            cJSON_Delete(x);
            cJSON_Delete(a);
            return NULL;
        }
    }
    return a;
}

/* add, tracking failure in *ok */
static void add(cJSON *obj, const char *key, cJSON *v, int *ok)
{
    if (!obj || !v || !cJSON_AddItemToObject(obj, key, v)) {
        cJSON_Delete(v);
        *ok = 0;
    }
}

static cJSON *url(const char *prefix, ug_blob b, const char *suffix)
{
    size_t n = strlen(prefix) + strlen(blob_names[b]) + strlen(suffix) + 1;
    char *t = malloc(n);
    if (!t)
        return NULL;
    snprintf(t, n, "%s%s%s", prefix, blob_names[b], suffix);
    cJSON *s = cJSON_CreateString(t);
    free(t);
    return s;
}

static char *manifest(const ug_scene *s, const char *map_id, const char *recipe_id, const char *url_prefix,
                      const char *url_suffix, int served);

char *ug_manifest_json(const ug_scene *s, const char *map_id, const char *recipe_id,
                       const char *url_prefix, const char *url_suffix)
{
    return manifest(s, map_id, recipe_id, url_prefix, url_suffix, 0);
}

char *ug_manifest_json_served(const ug_scene *s, const char *map_id, const char *recipe_id,
                              const char *url_prefix, const char *url_suffix)
{
    return manifest(s, map_id, recipe_id, url_prefix, url_suffix, 1);
}

static char *manifest(const ug_scene *s, const char *map_id, const char *recipe_id, const char *url_prefix,
                      const char *url_suffix, int served)
{
    if (!s || !map_id || !recipe_id)
        return NULL;
    const char *pre = url_prefix ? url_prefix : "", *suf = url_suffix ? url_suffix : "";
    int ok = 1;
    cJSON *root = cJSON_CreateObject();
    add(root, "generator", cJSON_CreateString(UG_GENERATOR_VERSION), &ok);
    add(root, "seed", num_u(s->seed), &ok);
    add(root, "map", cJSON_CreateString(map_id), &ok);
    add(root, "recipe", cJSON_CreateString(recipe_id), &ok);
    add(root, "extent", arr_f(s->extent, 2), &ok);

    static const char *const grid_keys[3] = {"height", "variant", "leaf_layer"};
    cJSON *grids = cJSON_CreateObject();
    for (int g = 0; g < 3; g++) {
        cJSON *o = cJSON_CreateObject();
        add(o, "width", num_u((unsigned)s->width), &ok);
        add(o, "height", num_u((unsigned)s->height), &ok);
        add(o, "format", cJSON_CreateString("float32le"), &ok);
        add(o, "bytes", num_u((unsigned long long)s->width * (unsigned long long)s->height * 4),
            &ok);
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
    add(hp, "width", num_u((unsigned)s->width), &ok);
    add(hp, "height", num_u((unsigned)s->height), &ok);
    add(hp, "bit_depth", num_u(16), &ok);
    add(hp, "offset", num_f(s->height_min), &ok);
    add(hp, "scale", num_f(png_scale(s)), &ok);
    add(root, "height_png", hp, &ok);

    cJSON *fol = cJSON_CreateArray();
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        cJSON *o = cJSON_CreateObject();
        add(o, "kind", cJSON_CreateString(ug_kind_name((ug_kind)k)), &ok);
        add(o, "count", num_u((unsigned)(s->foliage[k].count > 0 ? s->foliage[k].count : 0)),
            &ok);
        add(o, "stride", num_u(64), &ok);
        add(o, "format", cJSON_CreateString("mat4x4_float32le_column_major"), &ok);
        add(o, "url", url(pre, (ug_blob)(UG_BLOB_INSTANCES + k), suf), &ok);
        if (!o || !fol || !cJSON_AddItemToArray(fol, o)) {
            cJSON_Delete(o);
            ok = 0;
        }
    }
    add(root, "foliage", fol, &ok);

    /* The reference camera (docs/reference.md): eye + bob(t), bob_i = amplitude_i *
     * sin(frequency_i * t + phase_i), t in seconds. */
    static const float eye[3] = UC_CAMERA_EYE, target[3] = UC_CAMERA_TARGET, up[3] = UC_CAMERA_UP;
    static const float bob_amp[3] = UC_CAMERA_BOB_AMPLITUDE, bob_freq[3] = UC_CAMERA_BOB_FREQUENCY,
                       bob_phase[3] = UC_CAMERA_BOB_PHASE;
    cJSON *cam = cJSON_CreateObject();
    add(cam, "eye", arr_f(eye, 3), &ok);
    add(cam, "target", arr_f(target, 3), &ok);
    add(cam, "up", arr_f(up, 3), &ok);
    add(cam, "fov_y_deg", num_f(UC_CAMERA_FOV_Y_DEG), &ok);
    add(cam, "near", num_f(UC_CAMERA_NEAR_Z), &ok);
    add(cam, "far", num_f(UC_CAMERA_FAR_Z), &ok);
    cJSON *bob = cJSON_CreateObject();
    add(bob, "amplitude", arr_f(bob_amp, 3), &ok);
    add(bob, "frequency", arr_f(bob_freq, 3), &ok);
    add(bob, "phase", arr_f(bob_phase, 3), &ok);
    add(cam, "bob", bob, &ok);
    add(root, "camera", cam, &ok);

    static const float sky[3] = UC_SKY_RGB8;
    add(root, "sky", arr_f(sky, 3), &ok);

    if (served) {
        /* made on request by the service's renderer, never a file beside a
         * file manifest */
        cJSON *glb = cJSON_CreateObject();
        size_t n = strlen(pre) + sizeof "scene.glb" + strlen(suf);
        char *u = malloc(n);
        if (u)
            snprintf(u, n, "%sscene.glb%s", pre, suf);
        add(glb, "url", u ? cJSON_CreateString(u) : NULL, &ok);
        free(u);
        add(glb, "type", cJSON_CreateString("model/gltf-binary"), &ok);
        add(root, "glb", glb, &ok);
    }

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

uint8_t *ug_gzip(const void *data, size_t len, int level, size_t *out_len)
{
    z_stream zs;
    memset(&zs, 0, sizeof zs);
    if (len > 0xffffffffu || deflateInit2(&zs, level, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
        return NULL;
    uLong bound = deflateBound(&zs, (uLong)len);
    uint8_t *out = malloc(bound);
    if (!out) {
        deflateEnd(&zs);
        return NULL;
    }
    zs.next_in = (Bytef *)(uintptr_t)data;
    zs.avail_in = (uInt)len;
    zs.next_out = out;
    zs.avail_out = (uInt)bound;
    int rc = deflate(&zs, Z_FINISH);
    *out_len = zs.total_out;
    deflateEnd(&zs);
    if (rc != Z_STREAM_END) {
        free(out);
        return NULL;
    }
    return out;
}
