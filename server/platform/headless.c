/*
 * headless.c - an off-screen GLES 3.0 context plus renderer (headless.h).
 *
 * The context comes from the first backend of the table below that starts
 * ("auto"), or the one named. Each backend is one file (context.h). Each
 * plat_headless belongs to the thread that created it.
 */
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "context.h"
#include "headless.h"
#include "ur_bake.h"

/* The backends, in the order "auto" tries them. */
static const struct {
    const char *name;
    plat_context_start start;
} backends[] = {
    {"egl-device", plat_egl_device_start},
    {"egl-surfaceless", plat_egl_surfaceless_start},
    {"osmesa", plat_osmesa_start},
};
#define NBACKENDS (sizeof backends / sizeof backends[0])

const char *const plat_backend_names[] = {"auto", "egl-device", "egl-surfaceless", "osmesa", "none", NULL};

struct plat_headless {
    plat_gl gl;
    ur_renderer *renderer;
    /* last uploaded scene */
    const ug_scene *scene_ptr;
    uint64_t scene_digest;
    int have_scene;
    uint8_t *rgba;
    size_t rgba_cap;
    /* world renders: tiles on the GPU, by content key */
    ur_world *world;
    struct resident *resident;
    int nresident, cap_resident;
    uint64_t frame;
};

plat_headless *plat_headless_create(const char *want, const ur_assets *assets, int msaa_samples,
                                    char *backend, size_t backend_size, char *err)
{
    if (backend && backend_size)
        backend[0] = 0;
    if (!want)
        want = "auto";
    int is_auto = !strcmp(want, "auto"), pick = -1;
    for (size_t i = 0; i < NBACKENDS; i++)
        if (!strcmp(want, backends[i].name))
            pick = (int)i;
    if (!strcmp(want, "none")) {
        ug_errf(err, "headless rendering disabled (backend \"none\")");
        return NULL;
    }
    if (!is_auto && pick < 0) {
        ug_errf(err, "unknown render backend \"%.40s\" (auto, egl-device, egl-surfaceless, osmesa, none)",
                want);
        return NULL;
    }
    if (!assets) {
        ug_errf(err, "headless: no assets");
        return NULL;
    }
    plat_headless *h = calloc(1, sizeof *h);
    if (!h) {
        ug_errf(err, "headless: out of memory");
        return NULL;
    }
    char why[NBACKENDS][UG_ERR_SIZE];
    int ok = 0;
    for (size_t i = 0; i < NBACKENDS && !ok; i++) {
        why[i][0] = 0;
        if (is_auto || (int)i == pick)
            ok = backends[i].start(&h->gl, backend, backend_size, why[i]) == 0;
    }
    if (!ok) {
        if (is_auto)
            ug_errf(err, "no headless GL backend: device: %.60s; surfaceless: %.60s; osmesa: %.60s",
                    why[0], why[1], why[2]);
        else
            ug_errf(err, "%s", why[pick]);
        free(h);
        return NULL;
    }
    ur_desc d = {.getproc = h->gl.getproc, .assets = assets, .msaa_samples = msaa_samples};
    char rerr[UG_ERR_SIZE];
    h->renderer = ur_renderer_create(&d, rerr);
    if (!h->renderer) {
        ug_errf(err, "%s", rerr);
        h->gl.end(h->gl.impl);
        free(h);
        return NULL;
    }
    return h;
}

void plat_headless_destroy(plat_headless *h)
{
    if (!h)
        return;
    ur_world_destroy(h->world);
    free(h->resident);
    ur_renderer_destroy(h->renderer);
    h->gl.end(h->gl.impl);
    free(h->rgba);
    free(h);
}

/* Digest of everything the renderer uploads from a scene (64-bit, word-wise
 * multiply-xorshift): a scene freed and another allocated at the same
 * address is still told apart. */
static uint64_t mix_words(uint64_t h, const void *p, size_t bytes)
{
    const uint8_t *b = p;
    size_t n = bytes / 4;
    for (size_t i = 0; i < n; i++) {
        uint32_t w;
        memcpy(&w, b + i * 4, 4);
        h = (h ^ w) * 0x100000001b3ull;
        h ^= h >> 29;
    }
    for (size_t i = n * 4; i < bytes; i++) h = (h ^ b[i]) * 0x100000001b3ull;
    return h;
}

static uint64_t scene_digest(const ug_scene *s)
{
    uint64_t h = 0xcbf29ce484222325ull;
    int dims[2] = {s->width, s->height};
    h = mix_words(h, &s->seed, sizeof s->seed);
    h = mix_words(h, dims, sizeof dims);
    h = mix_words(h, s->extent, sizeof s->extent);
    size_t n = (size_t)s->width * (size_t)s->height * sizeof(float);
    if (s->height_map) h = mix_words(h, s->height_map, n);
    if (s->variant_map) h = mix_words(h, s->variant_map, n);
    if (s->leaf_layer_map) h = mix_words(h, s->leaf_layer_map, n);
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        h = mix_words(h, &s->foliage[k].count, sizeof(int));
        if (s->foliage[k].matrices && s->foliage[k].count > 0)
            h = mix_words(h, s->foliage[k].matrices, (size_t)s->foliage[k].count * 64);
    }
    return h;
}

/* Upload `scene` unless it is the one uploaded last. */
static int upload_scene(plat_headless *h, const ug_scene *scene, char *err)
{
    uint64_t dg = scene_digest(scene);
    if (!h->have_scene || h->scene_ptr != scene || h->scene_digest != dg) {
        ur_scene_data d;
        ur_scene_data_from_ug(&d, scene);
        h->have_scene = 0;
        if (ur_renderer_set_scene(h->renderer, &d, err)) return -1;
        h->scene_ptr = scene;
        h->scene_digest = dg;
        h->have_scene = 1;
    }
    return 0;
}

int plat_headless_glb(plat_headless *h, const ug_scene *scene, const ur_gltf_options *opt, uint8_t **glb,
                      size_t *glb_len, char *err)
{
    *glb = NULL;
    *glb_len = 0;
    if (!h || !scene) {
        ug_errf(err, "headless: no context or scene");
        return -1;
    }
    if (upload_scene(h, scene, err)) return -1;
    ur_scene_data d;
    ur_scene_data_from_ug(&d, scene);
    ur_renderer_set_ao(h->renderer, 1);   /* the bake is the default picture's ground */
    return ur_renderer_glb(h->renderer, &d, scene->seed, opt, glb, glb_len, err);
}

int plat_headless_render_png(plat_headless *h, const ug_scene *scene, const ur_camera *cam, int width, int height,
                             int ao, uint8_t **png, size_t *png_len, char *err)
{
    *png = NULL;
    *png_len = 0;
    if (!h || !scene || !cam) {
        ug_errf(err, "headless: no context, scene or camera");
        return -1;
    }
    if (width < 1 || height < 1 || width > 4096 || height > 4096) {
        ug_errf(err, "headless: size %dx%d outside 1..4096", width, height);
        return -1;
    }
    if (upload_scene(h, scene, err)) return -1;
    size_t need = (size_t)width * (size_t)height * 4;
    if (need > h->rgba_cap) {
        uint8_t *p = realloc(h->rgba, need);
        if (!p) {
            ug_errf(err, "headless: out of memory for %dx%d", width, height);
            return -1;
        }
        h->rgba = p;
        h->rgba_cap = need;
    }
    ur_renderer_set_ao(h->renderer, ao);
    if (ur_renderer_draw_rgba(h->renderer, cam, width, height, h->rgba, err)) return -1;
    return plat_encode_png(h->rgba, width, height, png, png_len, err);
}

int plat_headless_use_assets(plat_headless *h, const ur_assetset *set, char *err)
{
    if (!h) {
        ug_errf(err, "headless: no context");
        return -1;
    }
    return ur_renderer_use_assets(h->renderer, set, err);
}

int plat_headless_trim_assets(plat_headless *h, double max_idle_s)
{
    return h ? ur_renderer_trim_assets(h->renderer, max_idle_s) : 0;
}

void plat_headless_asset_stats(const plat_headless *h, ur_renderer_asset_stats *out)
{
    ur_renderer_get_asset_stats(h ? h->renderer : NULL, out);
}

/* ------------------------------------------------------------ worlds */

typedef struct resident {
    uint64_t key;
    int handle;
    uint64_t last;               /* frame that last drew it */
} resident;

static int frame_buffer(plat_headless *h, int width, int height, char *err)
{
    size_t need = (size_t)width * (size_t)height * 4;
    if (need > h->rgba_cap) {
        uint8_t *p = realloc(h->rgba, need);
        if (!p) {
            ug_errf(err, "headless: out of memory for %dx%d", width, height);
            return -1;
        }
        h->rgba = p;
        h->rgba_cap = need;
    }
    return 0;
}

/* The handle of a tile on the GPU, uploading it when its key is new. */
static int resident_handle(plat_headless *h, const ur_world_tile *t, uint64_t key, char *err)
{
    for (int i = 0; i < h->nresident; i++)
        if (h->resident[i].key == key) {
            h->resident[i].last = h->frame;
            return h->resident[i].handle;
        }
    if (h->nresident == h->cap_resident) {
        int ncap = h->cap_resident ? h->cap_resident * 2 : 64;
        resident *p = realloc(h->resident, (size_t)ncap * sizeof *p);
        if (!p) {
            ug_errf(err, "headless: out of memory");
            return -1;
        }
        h->resident = p;
        h->cap_resident = ncap;
    }
    int handle = ur_world_upload(h->world, t, err);
    if (handle < 0)
        return -1;
    h->resident[h->nresident++] = (resident){key, handle, h->frame};
    return handle;
}

/* Keep this frame's tiles and up to PLAT_WORLD_KEEP others, the most
 * recently drawn. */
static void evict(plat_headless *h)
{
    for (;;) {
        int others = 0, oldest = -1;
        for (int i = 0; i < h->nresident; i++)
            if (h->resident[i].last != h->frame) {
                others++;
                if (oldest < 0 || h->resident[i].last < h->resident[oldest].last)
                    oldest = i;
            }
        if (others <= PLAT_WORLD_KEEP)
            return;
        ur_world_release(h->world, h->resident[oldest].handle);
        h->resident[oldest] = h->resident[--h->nresident];
    }
}

int plat_headless_render_world_png(plat_headless *h, const plat_world_frame *f, int width, int height,
                                   uint8_t **png, size_t *png_len, char *err)
{
    *png = NULL;
    *png_len = 0;
    if (!h || !f || (f->count > 0 && (!f->tiles || !f->keys)) || f->count < 0 ||
        f->count > UR_WORLD_MAX_TILES) {
        ug_errf(err, "headless: no context or world frame");
        return -1;
    }
    if (width < 1 || height < 1 || width > 4096 || height > 4096) {
        ug_errf(err, "headless: size %dx%d outside 1..4096", width, height);
        return -1;
    }
    if (!h->world && !(h->world = ur_world_create(h->renderer, err)))
        return -1;
    h->frame++;
    int *handles = f->count ? malloc((size_t)f->count * sizeof *handles) : NULL;
    if (f->count && !handles) {
        ug_errf(err, "headless: out of memory");
        return -1;
    }
    for (int i = 0; i < f->count; i++)
        if ((handles[i] = resident_handle(h, &f->tiles[i], f->keys[i], err)) < 0) {
            free(handles);
            return -1;
        }
    int rc = frame_buffer(h, width, height, err);
    ur_world_set_detail(h->world, f->detail);
    if (rc == 0)
        rc = ur_world_draw_rgba(h->world, &f->camera, handles, f->count, width, height, h->rgba, NULL, err);
    free(handles);
    evict(h);
    if (rc)
        return -1;
    return plat_encode_png(h->rgba, width, height, png, png_len, err);
}

/* ------------------------------------------------------------ PNG */

/* RGB, rows filtered "Up", zlib level 1 with the Huffman-only strategy, in
 * PLAT_PNG_BANDS bands compressed at once (ug_png_encode_rgb_up_bands, framed
 * by libpng; docs/rendering.md). The band count is fixed, so the bytes are
 * the same on every machine whatever its core count. */
#define PLAT_PNG_BANDS 2
int plat_encode_png(const uint8_t *rgba, int width, int height, uint8_t **png, size_t *png_len, char *err)
{
    *png = NULL;
    *png_len = 0;
    if (!rgba || width < 1 || height < 1 || width > 4096 || height > 4096) {
        ug_errf(err, "png: bad image");
        return -1;
    }
    return ug_png_encode_rgb_up_bands(rgba, width, height, width * 4, 1, Z_HUFFMAN_ONLY, PLAT_PNG_BANDS, png, png_len,
                                      err)
               ? -1
               : 0;
}

int plat_camera(ur_camera *cam, float t, const float *eye, const float *target, float fov_deg, char *err)
{
    if (!cam) {
        ug_errf(err, "camera: no output");
        return -1;
    }
    if (!(t == t) || t > 1e6f || t < -1e6f) {
        ug_errf(err, "t must be a finite number of seconds in [-1e6, 1e6]");
        return -1;
    }
    ur_camera_reference(cam, t);
    if (eye) cam->fit &= ~UR_FIT_EYE;         /* explicit: drawn as given */
    if (target) cam->fit &= ~UR_FIT_TARGET;
    for (int i = 0; i < 3; i++) {
        if (eye) {
            if (!(eye[i] >= -1e5f && eye[i] <= 1e5f)) {
                ug_errf(err, "eye must be three finite numbers within 1e5 m");
                return -1;
            }
            cam->eye[i] = eye[i];
        }
        if (target) {
            if (!(target[i] >= -1e5f && target[i] <= 1e5f)) {
                ug_errf(err, "target must be three finite numbers within 1e5 m");
                return -1;
            }
            cam->target[i] = target[i];
        }
    }
    if (fov_deg != 0.0f) {
        if (!(fov_deg > 0.0f && fov_deg < 180.0f)) {
            ug_errf(err, "fov must be in (0, 180) degrees");
            return -1;
        }
        cam->fov_y_deg = fov_deg;
    }
    float f[3] = {cam->target[0] - cam->eye[0], cam->target[1] - cam->eye[1], cam->target[2] - cam->eye[2]};
    if (!(f[0] * f[0] + f[1] * f[1] + f[2] * f[2] > 1e-12f)) {
        ug_errf(err, "eye (%g,%g,%g) and target (%g,%g,%g) must differ", (double)cam->eye[0],
                 (double)cam->eye[1], (double)cam->eye[2], (double)cam->target[0], (double)cam->target[1],
                 (double)cam->target[2]);
        return -1;
    }
    if (!ur_camera_valid(cam)) {
        ug_errf(err,
                 "the view from eye (%g,%g,%g) to target (%g,%g,%g) is vertical (parallel to up +z): "
                 "move eye or target sideways",
                 (double)cam->eye[0], (double)cam->eye[1], (double)cam->eye[2], (double)cam->target[0],
                 (double)cam->target[1], (double)cam->target[2]);
        return -1;
    }
    return 0;
}
