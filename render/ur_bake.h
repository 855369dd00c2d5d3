/*
 * ur_bake.h - the renderer's own ground shading baked into a texture, and the
 * scene's GLB made with it (ur_gltf.h). Needs the renderer's GL context
 * current, as every ur_renderer call does.
 *
 * The bake draws the uploaded scene's ground mesh top-down into a
 * size x size image with terrain.frag's UR_BAKE variant: the same triplanar
 * albedo as a frame (moss and soil blended by the variant map, rock on the
 * slopes, their texture scales), the same height darkening, no light term
 * and LOD bias 0. Texel (i, j) of the image (row j from the top) is the
 * ground at x = (i + 0.5) ex / size, y = ey - (j + 0.5) ey / size, i.e. the
 * glTF ground mesh's TEXCOORD_0 (u = x / ex, v = 1 - y / ey).
 * Deterministic on one GL driver (bytes may differ between drivers).
 * Both use the same assets: ur_renderer_glb puts opt->pack in use
 * (ur_renderer_use_assets; NULL = the built-in assets of ur_desc.assets)
 * before it bakes with the moss, soil and rock textures in use, and the
 * writer takes the pack's models and leaf and bark textures where it names
 * them, the built-in ones elsewhere. The renderer keeps that pack in use
 * afterwards (the next ur_renderer_use_assets chooses again).
 */
#ifndef UR_BAKE_H
#define UR_BAKE_H

#include <stddef.h>
#include <stdint.h>
#include "ur.h"
#include "ur_gltf.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Bake the ground of the scene last given to ur_renderer_set_scene into
 * rgba (size * size * 4 bytes, caller-provided, top row first, alpha 255:
 * the ground variant writes alpha 1).
 * size in UR_GLTF_TEXTURE_MIN..UR_GLTF_TEXTURE_MAX and at most the
 * context's renderbuffer limit. 0, or -1 with err filled (no scene, bad
 * size, shader or GL failure). */
int ur_renderer_bake_ground(ur_renderer *r, int size, uint8_t *rgba, char *err);

/* The GLB of `scene`, which must be the scene last given to
 * ur_renderer_set_scene (its grid size and extent are checked): bake at
 * opt->texture (0 = UR_GLTF_TEXTURE_DEFAULT), then ur_gltf_write with the
 * renderer's assets. *glb malloc'd. 0, or -1 with err filled. The service's
 * scene.glb and `understory generate --glb` both come from here. */
int ur_renderer_glb(ur_renderer *r, const ur_scene_data *scene, uint32_t seed, const ur_gltf_options *opt,
                    uint8_t **glb, size_t *len, char *err);

#ifdef __cplusplus
}
#endif
#endif /* UR_BAKE_H */
