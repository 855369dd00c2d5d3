/*
 * headless.h - an off-screen GL context plus renderer, for the server's render
 * threads and `understory render` (the same code, so the same bytes).
 *
 * Tries, in order: EGL device platform (a GPU's EGL device), EGL surfaceless
 * Mesa (llvmpipe on a CPU-only machine), OSMesa. Each srv_headless lives on the
 * thread that created it and is used only there.
 */
#ifndef SRV_HEADLESS_H
#define SRV_HEADLESS_H

#include <stddef.h>
#include <stdint.h>
#include "ug.h"
#include "ur.h"

typedef struct srv_headless srv_headless;

/* Creates the context and the renderer. `want` selects the backend: "auto"
 * (or NULL: device, then surfaceless, then OSMesa), "egl-device",
 * "egl-surfaceless", "osmesa" or "none" (always fails: for tests and for
 * servers that must not render). `backend` (may be NULL) receives a short
 * description such as "EGL surfaceless (llvmpipe)" for logs and /readyz.
 * Returns NULL with err filled when no backend works. */
srv_headless *srv_headless_create(const char *want, const ur_assets *assets, char *backend,
                                  size_t backend_size, char *err);
/* The same with the renderer's multisampling: msaa_samples 0 = the default
 * 4x, 1 = none, else clamped to what the context supports. */
srv_headless *srv_headless_create_msaa(const char *want, const ur_assets *assets, int msaa_samples,
                                       char *backend, size_t backend_size, char *err);
void srv_headless_destroy(srv_headless *h);   /* NULL ok */

/* Render a scene and encode it as PNG (malloc'd, caller frees); ao: ambient
 * occlusion on (1) or off (0) (ur_renderer_set_ao). */
int srv_headless_render_png(srv_headless *h, const ug_scene *scene, const ur_camera *cam,
                            int width, int height, int ao, uint8_t **png, size_t *png_len, char *err);

/* The PNG encoder of srv_headless_render_png, for benchmarks and tests: an
 * opaque RGBA8 frame (top row first, alpha ignored) as an 8-bit RGB PNG, rows
 * filtered "Up", deflated with zlib's Huffman-only strategy, level 1 (measured
 * the fastest adequate choice: docs/rendering.md), through libpng
 * (ug_png_encode_rgb_from_rgba). *png malloc'd. 0 or -1. */
int srv_headless_encode_png(const uint8_t *rgba, int width, int height, uint8_t **png, size_t *png_len,
                            char *err);

/* The camera of a render request: the reference camera at bob time t
 * (ur_camera_reference: kept above the scene's ground when drawn), then
 * eye / target replaced, exactly as given (their UR_FIT_* bit cleared),
 * when not NULL and the
 * vertical field of view when fov_deg != 0 (0 = the reference 65 degrees). Returns 0, or -1 with err filled
 * when the request is not a usable camera: t not finite or |t| > 1e6, a
 * coordinate not finite or beyond 1e5 m, eye == target, a view direction
 * parallel to +z, fov outside (0, 180). Both `understory render` and the
 * render endpoint build their camera here, so one request gives one image. */
int srv_headless_camera(ur_camera *cam, float t, const float *eye, const float *target, float fov_deg,
                        char *err);

#endif
