/*
 * ur.h - Understory renderer: draws a scene into the caller's current
 * OpenGL ES 3.0 context. Owns no window and no context: the server makes an
 * EGL (or OSMesa) one, the viewer a GLFW one, then both call this.
 *
 * GL entry points are loaded through the caller's getproc (eglGetProcAddress,
 * glfwGetProcAddress, OSMesaGetProcAddress), so the same code runs on any of
 * them. Shaders are the files in shaders/ (GLSL ES 3.00), the same ones the
 * web page uses; they are embedded at build time and may be overridden from a
 * directory.
 *
 * Threading: a ur_renderer is used only on the thread whose context was
 * current at ur_renderer_create, with that context current.
 */
#ifndef UR_H
#define UR_H

#include <stddef.h>
#include <stdint.h>
#include "ug.h"
#include "ur_assets.h"
#include "ur_assetset.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef void *(*ur_getproc_fn)(const char *name);

/* A scene exactly as the API serves it (see docs/formats.md): the three
 * float32 grids and the per-kind instance buffers of column-major 4x4
 * matrices. Pointers are borrowed for the duration of ur_renderer_set_scene. */
typedef struct ur_scene_data {
    int width, height;          /* grid size */
    float extent[2];            /* metres */
    const float *height_map, *variant_map, *leaf_layer_map;
    struct { int count; const float *matrices; } foliage[UG_KIND_COUNT];
} ur_scene_data;

/* View the same grids and buffers from a generated scene (no copy). */
void ur_scene_data_from_ug(ur_scene_data *d, const ug_scene *s);

/* The ground rule of the default camera (docs/rendering.md, "Camera"):
 * bits of ur_camera.fit. */
#define UR_FIT_EYE 1u       /* eye z raised to >= ground under it + UR_EYE_CLEARANCE */
#define UR_FIT_TARGET 2u    /* target z raised to >= ground under it + UR_TARGET_CLEARANCE */
#define UR_EYE_CLEARANCE 1.2f     /* metres */
#define UR_TARGET_CLEARANCE 0.1f  /* metres */

typedef struct ur_camera {
    float eye[3], target[3], up[3];
    float fov_y_deg, near_z, far_z;
    unsigned fit;   /* UR_FIT_* bits: what the renderer keeps above the scene's ground
                       (0 = eye and target drawn exactly as given) */
} ur_camera;

/* The reference camera at bob time t (seconds): eye (1,1,2) plus
 * (0.1 sin(0.32t+1), 0.03 sin(0.33t+2), 0.05 sin(0.34t+3)), target
 * (3.5,3.5,0.3), up +z, fov 65, near 0.1, far 50, fit = UR_FIT_EYE |
 * UR_FIT_TARGET (a caller that sets eye or target itself clears its bit). */
void ur_camera_reference(ur_camera *c, float t);
/* 1 when eye, target, up are finite, eye != target, up not parallel to the
 * view direction, 0 < fov < 180 and 0 < near < far (what every caller that
 * takes a camera from outside checks first). */
int ur_camera_valid(const ur_camera *c);

/* The camera rule, the one implementation (web/js/camera.js fitGround is its
 * binary32 twin): with UR_FIT_EYE, eye[2] = max(eye[2], g(eye) +
 * UR_EYE_CLEARANCE); with UR_FIT_TARGET, target[2] = max(target[2],
 * g(target) + UR_TARGET_CLEARANCE); g = ug_ground_height of the given grid
 * (the drawn ground) at the point's x, y. Other fields are untouched. */
void ur_camera_fit_ground(ur_camera *c, const float *height_map, int width, int height,
                          const float extent[2]);

typedef struct ur_desc {
    ur_getproc_fn getproc;      /* required */
    const ur_assets *assets;    /* required: textures, models, shader sources (ur_assets.h);
                                   borrowed: must outlive the renderer */
    int msaa_samples;           /* 0 = 4 */
    int max_asset_sets;         /* asset packs kept uploaded (ur_renderer_use_assets); 0 = UR_DEFAULT_ASSET_SETS */
    size_t max_asset_bytes;     /* their GPU bytes; 0 = UR_DEFAULT_ASSET_BYTES */
} ur_desc;

#define UR_DEFAULT_ASSET_SETS 4
#define UR_DEFAULT_ASSET_BYTES ((size_t)256 << 20)

typedef struct ur_renderer ur_renderer;

ur_renderer *ur_renderer_create(const ur_desc *desc, char *err);
void ur_renderer_destroy(ur_renderer *r);  /* NULL ok; needs the context current */

/* Upload a scene (grids to textures, instances to buffers) and compute its
 * ambient occlusion (ur_ao.h). */
int ur_renderer_set_scene(ur_renderer *r, const ur_scene_data *scene, char *err);

/* Ambient occlusion on (1, the default) or off (0) for the next draws
 * (docs/rendering.md, "Ambient occlusion"). */
void ur_renderer_set_ao(ur_renderer *r, int on);

/* The camera as the draw calls use it: `in` with the ground rule of its
 * `fit` bits applied to the uploaded scene (ur_camera_fit_ground); `in`
 * itself when no scene is uploaded. in == out is fine. */
void ur_renderer_camera(const ur_renderer *r, const ur_camera *in, ur_camera *out);

/* Draw one frame of width x height into framebuffer `fbo` (0 = default),
 * resolving MSAA internally, with the camera ur_renderer_camera gives. */
int ur_renderer_draw(ur_renderer *r, const ur_camera *cam, int width, int height,
                     unsigned fbo, char *err);

/* Draw off-screen and read back RGBA8, top row first (width*height*4 bytes,
 * caller-provided). */
int ur_renderer_draw_rgba(ur_renderer *r, const ur_camera *cam, int width, int height,
                          uint8_t *rgba, char *err);

/* Draw with an asset pack's textures and models from the next frame on
 * (ur_assetset.h; NULL or an empty pack: the built-in assets of
 * ur_desc.assets). The first use of a pack in this renderer uploads the
 * slots it names (mip chains, vertex buffers; the other slots keep using
 * the built-in objects); later uses of the same pack id reuse the upload.
 * At most max_asset_sets packs and max_asset_bytes stay uploaded per
 * renderer, least recently used evicted first (the pack in use always
 * stays). The set need not outlive the call. Returns 0, or -1 with err
 * (the built-in assets are then in use). */
int ur_renderer_use_assets(ur_renderer *r, const ur_assetset *set, char *err);

typedef struct ur_renderer_asset_stats {
    int sets;                   /* packs uploaded now */
    size_t bytes;               /* their GPU bytes */
    int active;                 /* 1 when a pack is in use */
    unsigned long uploads, reuses, evictions;
} ur_renderer_asset_stats;
void ur_renderer_get_asset_stats(const ur_renderer *r, ur_renderer_asset_stats *out);

/* Delete the uploaded packs no ur_renderer_use_assets has named for more
 * than max_idle_s seconds (monotonic clock), the pack in use included (the
 * built-in assets are then in use until the next ur_renderer_use_assets):
 * a pack used once does not stay on the GPU. Returns how many were
 * deleted (counted in the stats' evictions). */
int ur_renderer_trim_assets(ur_renderer *r, double max_idle_s);

/* Flip an RGBA8 image in place, top row <-> bottom row (GL reads rows
 * bottom first; images and PNGs are top first). Needs no allocation. */
void ur_flip_rows_rgba(uint8_t *rgba, int width, int height);

#ifdef __cplusplus
}
#endif
#endif /* UR_H */
