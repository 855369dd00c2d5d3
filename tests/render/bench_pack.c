/* bench_pack.c - benchmark (ctest label bench) of asset packs in the
 * renderer: the first frame with a new pack (fetch from memory, decode, mip
 * chains, GPU upload, draw and read back) and the repeated frame with the
 * same pack (set rebuilt from the cache, upload reused, draw), at 1280x720
 * on the machine's headless GL (llvmpipe here), default scene of seed 13,
 * reference camera. Each run uses a pack of new files (new ids: nothing
 * cached): six textures of SIDE x SIDE (the four opaque ones JPEG, as
 * photographs come, the two leaf ones PNG with alpha) and a tree model.
 * Prints median, min and max of RUNS runs per phase, and the built-in frame
 * for comparison.
 *
 *   bench_pack [RUNS (7)] [SIDE (1024)]
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "egl_ctx.h"
#include "jpeg_enc.h"
#include "ug.h"
#include "ur.h"
#include "ur_assetset.h"

#define W 1280
#define H 720
#define MAX_RUNS 31

static struct {
    char id[65];
    uint8_t *data;
    size_t len;
} store[MAX_RUNS * 8];
static int nstore;

static const char *put(uint8_t *data, size_t len)   /* takes data */
{
    ug_sha256_hex(data, len, store[nstore].id);
    store[nstore].data = data;
    store[nstore].len = len;
    return store[nstore++].id;
}

static int fetch(void *user, const char *id, uint8_t **data, size_t *len, char *err)
{
    (void)user;
    (void)err;
    for (int i = 0; i < nstore; i++)
        if (!strcmp(store[i].id, id)) {
            *data = malloc(store[i].len);
            memcpy(*data, store[i].data, store[i].len);
            *len = store[i].len;
            return 0;
        }
    return 1;
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

static uint32_t hash(uint32_t x)
{
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    return x;
}

/* A photograph-like texture: coarse blotches plus per-pixel grain. */
static const char *texture(int side, uint32_t seed, int alpha)
{
    size_t n = (size_t)side * (size_t)side;
    uint8_t *px = malloc(n * (alpha ? 4 : 3));
    for (int y = 0; y < side; y++)
        for (int x = 0; x < side; x++) {
            uint32_t c = hash(seed ^ (uint32_t)(x / 16) * 73856093u ^ (uint32_t)(y / 16) * 19349663u);
            uint32_t g = hash(seed * 31u + (uint32_t)(y * side + x));
            uint8_t *p = px + ((size_t)y * (size_t)side + (size_t)x) * (alpha ? 4 : 3);
            for (int k = 0; k < 3; k++) p[k] = (uint8_t)(60 + ((c >> (k * 8)) & 63) + (g >> (k * 5) & 15));
            if (alpha) p[3] = ((c >> 24) & 1) ? 255 : 0;
        }
    uint8_t *out = NULL;
    size_t len = 0;
    if (alpha) {
        char err[UG_ERR_SIZE];
        if (ug_png_encode_rgba8(px, side, side, side * 4, 6, -1, &out, &len, err) != UG_OK) abort();
    } else {
        jpeg_opts o = {.quality = 90, .subsample = 1};
        out = jpeg_encode(px, side, side, &o, &len);
    }
    free(px);
    return put(out, len);
}

static const char *tree_model(uint32_t seed)
{
    char *t = malloc(4096);
    int o = snprintf(t, 4096, "# bench tree %u\no Trunk\n", (unsigned)seed);
    static const float c6[6][2] = {{1, 0}, {0.5f, 0.8660254f}, {-0.5f, 0.8660254f}, {-1, 0}, {-0.5f, -0.8660254f}, {0.5f, -0.8660254f}};
    for (int ring = 0; ring < 2; ring++)
        for (int i = 0; i < 6; i++) {
            float r = ring ? 0.12f : 0.4f;
            o += snprintf(t + o, 4096 - (size_t)o, "v %.6f %.6f %.6f\n", (double)(r * c6[i][0]), (double)(r * c6[i][1]),
                          ring ? 6.5 : -0.3);
        }
    o += snprintf(t + o, 4096 - (size_t)o, "vt 0 0\nvt 1 0\nvt 1 8\nvt 0 8\nusemtl Bark\n");
    for (int i = 0; i < 6; i++) {
        int a = i + 1, b = (i + 1) % 6 + 1;
        o += snprintf(t + o, 4096 - (size_t)o, "f %d/1 %d/2 %d/3 %d/4\n", a, b, b + 6, a + 6);
    }
    o += snprintf(t + o, 4096 - (size_t)o, "f 7 8 9 10 11 12\n");
    return put((uint8_t *)t, (size_t)o);
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static void report(const char *what, double *v, int n)
{
    double s[MAX_RUNS];
    memcpy(s, v, (size_t)n * sizeof *v);
    qsort(s, (size_t)n, sizeof *s, cmp);
    printf("  %-44s median %8.1f ms   min %8.1f   max %8.1f\n", what, s[n / 2], s[0], s[n - 1]);
}

int main(int argc, char **argv)
{
    int runs = argc > 1 ? atoi(argv[1]) : 7, side = argc > 2 ? atoi(argv[2]) : 1024;
    if (runs < 1 || runs > MAX_RUNS || side < 1 || side > 4096) {
        fprintf(stderr, "usage: bench_pack [RUNS 1..%d] [SIDE 1..4096]\n", MAX_RUNS);
        return 2;
    }
    EGLDisplay dpy;
    EGLContext ctx;
    char err[UG_ERR_SIZE] = "";
    if (egl_ctx_start(&dpy, &ctx, err, sizeof err)) {
        fprintf(stderr, "EGL: %s\n", err);
        return 1;
    }
    ur_assets *assets = ur_assets_create(NULL, err);
    ur_desc rd = {.getproc = egl_ctx_getproc, .assets = assets};
    ur_renderer *ren = assets ? ur_renderer_create(&rd, err) : NULL;
    if (!ren) {
        fprintf(stderr, "renderer: %s\n", err);
        return 1;
    }
    const unsigned char *(*get_string)(unsigned) = NULL;
    void *gs = egl_ctx_getproc("glGetString");
    memcpy(&get_string, &gs, sizeof gs);
    size_t mlen;
    const uint8_t *mpng = ug_default_map_png(&mlen);
    ug_image map;
    ug_scene *scene = NULL;
    ug_generate_desc gd = {.seed = 13, .map = &map, .threads = 2};
    if (ug_png_decode(mpng, mlen, &map, err) || ug_scene_generate(&gd, &scene, err)) {
        fprintf(stderr, "scene: %s\n", err);
        return 1;
    }
    ur_scene_data sd;
    ur_scene_data_from_ug(&sd, scene);
    ur_camera cam;
    ur_camera_reference(&cam, 0.0f);
    uint8_t *px = malloc((size_t)W * H * 4);
    if (ur_renderer_set_scene(ren, &sd, err) || ur_renderer_draw_rgba(ren, &cam, W, H, px, err)) {
        fprintf(stderr, "draw: %s\n", err);
        return 1;
    }
    /* the packs, made before any timing */
    ur_pack packs[MAX_RUNS];
    size_t bytes = 0;
    for (int r = 0; r < runs; r++) {
        ur_pack_init(&packs[r]);
        for (int i = 0; i < UR_PACK_TEXTURES; i++)
            memcpy(packs[r].texture[i], texture(side, (uint32_t)(r * 16 + i + 1), ur_pack_texture_needs_alpha(i)), 65);
        memcpy(packs[r].model[3].file, tree_model((uint32_t)r), 65);
    }
    for (int i = 0; i < 7; i++) bytes += store[i].len;
    ur_asset_cache *cache = ur_asset_cache_create(NULL);
    double builtin[MAX_RUNS], build[MAX_RUNS], upload[MAX_RUNS], draw1[MAX_RUNS], first[MAX_RUNS],
        rebuild[MAX_RUNS], reuse[MAX_RUNS], draw2[MAX_RUNS], repeat[MAX_RUNS];
    for (int r = 0; r < runs; r++) {
        double t0 = now_ms();
        if (ur_renderer_use_assets(ren, NULL, err) || ur_renderer_draw_rgba(ren, &cam, W, H, px, err)) break;
        builtin[r] = now_ms() - t0;

        ur_assetset *s = NULL;
        ur_assetset_desc d = {.pack = &packs[r], .fetch = fetch, .cache = cache};
        t0 = now_ms();
        if (ur_assetset_create(&d, &s, NULL, err)) break;
        double t1 = now_ms();
        if (ur_renderer_use_assets(ren, s, err)) break;
        double t2 = now_ms();
        if (ur_renderer_draw_rgba(ren, &cam, W, H, px, err)) break;
        double t3 = now_ms();
        ur_assetset_release(s);
        build[r] = t1 - t0;
        upload[r] = t2 - t1;
        draw1[r] = t3 - t2;
        first[r] = t3 - t0;

        t0 = now_ms();
        if (ur_assetset_create(&d, &s, NULL, err)) break;
        t1 = now_ms();
        if (ur_renderer_use_assets(ren, s, err)) break;
        t2 = now_ms();
        if (ur_renderer_draw_rgba(ren, &cam, W, H, px, err)) break;
        t3 = now_ms();
        ur_assetset_release(s);
        rebuild[r] = t1 - t0;
        reuse[r] = t2 - t1;
        draw2[r] = t3 - t2;
        repeat[r] = t3 - t0;
    }
    if (err[0]) {
        fprintf(stderr, "bench: %s\n", err);
        return 1;
    }
    ur_renderer_asset_stats rs;
    ur_renderer_get_asset_stats(ren, &rs);
    ur_asset_cache_stats cs;
    ur_asset_cache_get_stats(cache, &cs);
    printf("asset pack benchmark: %dx%d, %s, %d runs, seed 13 reference camera\n", W, H,
           get_string ? (const char *)get_string(0x1F01) : "?", runs);
    printf("  pack: 4 JPEG + 2 PNG textures of %dx%d (%.1f MiB of files), a 20-triangle tree\n", side, side,
           (double)bytes / (1 << 20));
    report("built-in frame (draw + read back)", builtin, runs);
    report("first frame with a new pack", first, runs);
    report("  of which: set (fetch, decode, mips)", build, runs);
    report("  of which: GPU upload", upload, runs);
    report("  of which: draw + read back", draw1, runs);
    report("repeated frame with the same pack", repeat, runs);
    report("  of which: set from the cache", rebuild, runs);
    report("  of which: switch (upload reused)", reuse, runs);
    report("  of which: draw + read back", draw2, runs);
    printf("  renderer: %d packs uploaded (%.1f MiB), %lu uploads, %lu evictions; cache %zu entries, %.1f MiB\n",
           rs.sets, (double)rs.bytes / (1 << 20), rs.uploads, rs.evictions, cs.entries, (double)cs.bytes / (1 << 20));
    free(px);
    ur_renderer_destroy(ren);
    ur_asset_cache_destroy(cache);
    ug_scene_destroy(scene);
    ug_image_free(&map);
    ur_assets_destroy(assets);
    egl_ctx_end(dpy, ctx);
    for (int i = 0; i < nstore; i++) free(store[i].data);
    return 0;
}
