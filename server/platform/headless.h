/*
 * headless.h - the platform layer: an off-screen GL context plus renderer,
 * for the server's render threads and `understory render` (the same code,
 * so the same bytes).
 *
 * Backends (one file each, context.h), tried in this order by "auto":
 * "egl-device" (a GPU's EGL device), "egl-surfaceless" (Mesa llvmpipe on a
 * CPU-only machine), "osmesa". Each plat_headless lives on the thread that
 * created it and is used only there.
 */
#ifndef PLAT_HEADLESS_H
#define PLAT_HEADLESS_H

#include <stddef.h>
#include <stdint.h>

#include "ug.h"
#include "ur.h"
#include "ur_gltf.h"

typedef struct plat_headless plat_headless;

/* The names `want` takes, NULL-terminated ("auto" first, "none" last). */
extern const char *const plat_backend_names[];

/* Creates the context and the renderer. `want` selects the backend: "auto"
 * (or NULL), "egl-device", "egl-surfaceless", "osmesa", or "none" (always
 * fails: for tests and for servers that must not render). msaa_samples: 0 =
 * the default 4x, 1 = none, else clamped to what the context supports.
 * `backend` (may be NULL) receives a short description such as
 * "EGL surfaceless (llvmpipe)". NULL with err when no backend works. */
plat_headless *plat_headless_create(const char *want, const ur_assets *assets, int msaa_samples,
                                    char *backend, size_t backend_size, char *err);
void plat_headless_destroy(plat_headless *h);   /* NULL ok */

/* Render a scene and encode it as PNG (malloc'd, caller frees); ao: ground
 * ambient occlusion on (1) or off (0) (ur_renderer_set_ao). The scene is
 * uploaded again only when its content changed. 0 or -1 with err. */
int plat_headless_render_png(plat_headless *h, const ug_scene *scene, const ur_camera *cam,
                             int width, int height, int ao, uint8_t **png, size_t *png_len, char *err);

/* The scene as a binary glTF (render/ur_gltf.h): the ground's base colour
 * baked by this context's renderer at opt->texture (render/ur_bake.h), then
 * the writer with `opt` (scene uploaded again only when its content
 * changed). The service's scene.glb and `understory generate --glb` both
 * come from here, so one request gives one file. *glb malloc'd (caller
 * frees). 0, or -1 with err filled. */
int plat_headless_glb(plat_headless *h, const ug_scene *scene, const ur_gltf_options *opt, uint8_t **glb,
                      size_t *glb_len, char *err);

/* Asset packs (docs/assets.md): the next renders draw with `set`'s
 * textures and models (NULL: the built-in ones; ur_renderer_use_assets:
 * uploaded once per context, a bounded number kept); drop the packs not
 * used for max_idle_s (ur_renderer_trim_assets, returns how many); this
 * context's uploads. */
int plat_headless_use_assets(plat_headless *h, const ur_assetset *set, char *err);
int plat_headless_trim_assets(plat_headless *h, double max_idle_s);
void plat_headless_asset_stats(const plat_headless *h, ur_renderer_asset_stats *out);
/* A world render (docs/rendering.md, "Worlds"): the tiles to draw and the
 * camera. keys[i] names tile i's content (equal keys, equal tiles), so a
 * tile uploaded for an earlier render is drawn again without uploading it;
 * the context keeps the tiles of its last render and up to
 * PLAT_WORLD_KEEP more, least recently drawn first out. */
#include "ur_world.h"
#define PLAT_WORLD_KEEP 64
typedef struct plat_world_frame {
    const ur_world_tile *tiles;
    const uint64_t *keys;
    int count;
    ur_world_camera camera;
    float detail;                /* ur_world_set_detail: small foliage within, metres */
} plat_world_frame;
int plat_headless_render_world_png(plat_headless *h, const plat_world_frame *f, int width, int height,
                                   uint8_t **png, size_t *png_len, char *err);

/* The PNG encoder of plat_headless_render_png, for benchmarks and tests: an
 * opaque RGBA8 frame (top row first, alpha ignored) as an 8-bit RGB PNG, rows
 * filtered "Up", deflated with zlib's Huffman-only strategy, level 1 (measured
 * the fastest adequate choice: docs/rendering.md), in two bands compressed at
 * once, through libpng (ug_png_encode_rgb_up_bands). *png malloc'd. 0 or -1. */
int plat_encode_png(const uint8_t *rgba, int width, int height, uint8_t **png, size_t *png_len,
                    char *err);

/* The camera of a render request: the reference camera at bob time t
 * (ur_camera_reference: kept above the scene's ground when drawn, its
 * UR_FIT_* bits), then eye / target replaced, exactly as given (their
 * UR_FIT_* bit cleared), when not NULL and the vertical field of view when fov_deg != 0 (0 = the reference 65 degrees).
 * Returns 0, or -1 with err filled when the request is not a usable camera:
 * t not finite or |t| > 1e6, a coordinate not finite or beyond 1e5 m,
 * eye == target, a view direction parallel to +z, fov outside (0, 180).
 * Both `understory render` and the render endpoint build their camera here,
 * so one request gives one image. */
int plat_camera(ur_camera *cam, float t, const float *eye, const float *target, float fov_deg,
                char *err);

#endif
