/*
 * ur_gltf.h - a scene as one binary glTF 2.0 file (GLB), for game engines,
 * three.js, Blender: the whole contract of the writer. Pure C, no GL: the
 * ground's base colour is an input (baked by the renderer, ur_bake.h); the
 * rest comes from the scene and the assets. docs/formats.md ("Binary glTF")
 * describes the same layout for readers.
 *
 * Frame: glTF's, metres, +Y up, right-handed: the scene's z-up frame
 * rotated -90 degrees about x, (x, y, z) -> (X, Y, Z) = (x, z, -y). The square
 * [0, ex] x [0, ey] of the ground lies at X in [0, ex], Z in [-ey, 0].
 *
 * Layout (indices in this order; what the scene lacks, a kind without
 * instances, a leaf layer without leaves, has no node, mesh, material or
 * texture of its own, so the file holds nothing empty):
 *  - scene 0 "understory": nodes "ground", "leaf_layer", "sapling", "bush",
 *    "shrub", "tree", "camera" (node i + 1 follows node i in this list:
 *    the ground is node 0 and mesh 0, a node's mesh and material share
 *    their index); with plain nodes the instance nodes follow, kind by kind.
 *  - mesh "ground": one triangle primitive, the renderer's (W+2) x (H+2)
 *    vertex grid (a vertex at every texel centre plus the border ring at
 *    x, y = 0 and extent, heights clamped to the edge texel) and its split:
 *    cell (a, b) .. (a+1, b+1) is the triangles (a,b) (a+1,b) (a+1,b+1) and
 *    (a,b) (a+1,b+1) (a,b+1), counter-clockwise seen from above. The surface
 *    is exactly ug_ground_height(), so every instance stands on it. POSITION,
 *    NORMAL (the renderer's central differences, unit length), TEXCOORD_0
 *    (u = x / ex, v = 1 - y / ey: the image is the square seen from above,
 *    far edge y = ey at the top, as scene maps are), indices uint32.
 *    Material "ground": the baked base colour (a JPEG, ur_jpeg_encode.h at
 *    UR_JPEG_GROUND_QUALITY; clamp to edge), opaque, single-sided,
 *    metallic 0, roughness 1.
 *  - mesh "leaf_layer": the grid cells the renderer draws leaves on (some
 *    corner's variant >= 0.42), at the leaf layer's heights. POSITION,
 *    NORMAL, TEXCOORD_0 = 1.6 * (x, y) (the renderer's top-down mapping),
 *    COLOR_0 (unsigned byte normalised RGBA: rgb the height darkening
 *    clamp(0.3 + 2 z, 0, 1) decoded from sRGB, alpha the renderer's mask
 *    smoothstep(0.42, 0.62, variant) times the top weight of its triplanar
 *    blend), indices. Material "leaf_layer": textures/leaf_bush.png
 *    (mirrored repeat) times COLOR_0, alphaMode MASK, alphaCutoff 0.6 (the
 *    renderer's cut), double-sided (the renderer draws both faces).
 *  - one mesh per foliage kind, its model (models/<kind>.obj) turned into the
 *    +Y-up frame, POSITION, NORMAL, TEXCOORD_0 (v flipped to glTF's top-left
 *    origin; none for the untextured sapling), indices, and one
 *    material: "sapling" flat colour (92, 63, 83) decoded from sRGB, opaque,
 *    single-sided; "bush" leaf_bush.png and "shrub" leaf_shrub.png, MASK
 *    with alphaCutoff 0.5, double-sided; "tree" bark.png, opaque,
 *    single-sided (the renderer culls the back faces of trees and saplings).
 *  - instances: every instance matrix of the scene is a rotation about the
 *    up axis times a non-uniform scale, M = T(t) Rz(theta) S(sx, sy, sz)
 *    (gen/foliage.c). In the +Y-up frame that is translation (tx, tz, -ty),
 *    rotation theta about +Y, quaternion (0, sin(theta/2), 0, cos(theta/2)),
 *    scale (sx, sz, sy). Default: the kind's node carries the mesh and
 *    EXT_mesh_gpu_instancing with TRANSLATION (VEC3), ROTATION (VEC4, unit
 *    quaternions) and SCALE (VEC3) float accessors of `count` elements, in
 *    the instance buffer's order. plain_nodes: the kind's node has one child
 *    node per instance, each with the kind's mesh and the same T, R, S
 *    (geometry never duplicated), for engines without the extension.
 *    Reconstructing T R S reproduces each matrix to 1e-5.
 *  - node "camera": the reference camera at t = 0 (or the caller's), after
 *    the camera rule (ur_camera_fit_ground: as the renderer draws it),
 *    perspective, yfov in radians, znear, zfar, no aspect ratio.
 *  - asset.generator is UG_GENERATOR_VERSION; asset.extras and the scene's
 *    extras hold {"format": UR_GLTF_FORMAT, "seed", "map", "recipe",
 *    "extent", "grid", "texture", "instancing"}, and "assets" (the pack
 *    id, after "recipe") when an asset pack replaces built-in assets.
 *  - images: the ground JPEG (image/jpeg), then leaf_bush, leaf_shrub, bark
 *    as the assets serve them (PNG, their bytes unchanged: they carry the
 *    alpha the MASK materials cut), all embedded in the BIN chunk.
 *  - Colours: the renderer shades in gamma space; glTF factors and vertex
 *    colours are linear, so constant colours are decoded from sRGB; the
 *    textures (sRGB in glTF) are the renderer's bytes. The light (the
 *    renderer's half-Lambert term) is not baked: engines light the meshes.
 *
 * Deterministic: the same inputs give the same bytes (fixed order, no
 * clocks, floats printed as the shortest text that reads back the same,
 * the JPEG's fixed settings: the same bytes with the same libjpeg-turbo).
 */
#ifndef UR_GLTF_H
#define UR_GLTF_H

#include <stddef.h>
#include <stdint.h>
#include "ug.h"
#include "ur.h"
#include "ur_assets.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Version of this layout (asset.extras.format); bumped when it changes. */
#define UR_GLTF_FORMAT "understory-glb/3"   /* 3: grids in uint16 parts; 2: the ground texture is a JPEG (1: a PNG) */

/* Ground base-colour texture: texture x texture texels. */
#define UR_GLTF_TEXTURE_MIN 512
#define UR_GLTF_TEXTURE_MAX 4096
#define UR_GLTF_TEXTURE_DEFAULT 2048

/* Largest GLB the writer makes (checked before allocating). */
#define UR_GLTF_MAX_BYTES ((size_t)1 << 30)

/* What a request chooses. Zero means default. */
typedef struct ur_gltf_options {
    int texture;            /* ground texture side, UR_GLTF_TEXTURE_MIN..MAX; 0 = 2048 */
    int plain_nodes;        /* 0 = EXT_mesh_gpu_instancing (default); 1 = a node per instance
                               (the service's instancing=0) */
    const char *map_id;     /* "default" or 64 lowercase hex digits; NULL = "default" */
    const char *recipe_id;  /* the same */
    const ur_camera *camera;/* the camera node; NULL = the reference camera at t = 0
                               (ur_camera_reference), what the CLI and the service use */
    const struct ur_assetset *pack;   /* an asset pack (ur_assetset.h), NULL (or the empty pack) =
                               the built-in assets: the models it names replace the built-in
                               ones (as the renderer draws them: triangulated, Z up, scaled),
                               its leaf_bush, leaf_shrub and bark textures the built-in PNGs
                               (embedded as PNG files of the decoded texels, opaque slots with
                               alpha 255), and ur_renderer_glb bakes the ground with its moss,
                               soil and rock; the extras then name it ("assets") */
} ur_gltf_options;

typedef struct ur_gltf_desc {
    const ur_scene_data *scene;  /* required (ur_scene_data_from_ug) */
    uint32_t seed;
    const ur_assets *assets;     /* required: models/<kind>.obj, textures/{leaf_bush,leaf_shrub,bark}.png */
    const uint8_t *ground_rgba;  /* required: opt.texture^2 RGBA8 texels (alpha ignored), top row first,
                                    the top row the far edge y = ey (ur_renderer_bake_ground) */
    ur_gltf_options opt;
} ur_gltf_desc;

/* Write the GLB. *glb is malloc'd (caller frees), *len its size. Returns
 * UG_OK, or UG_ERR_INVALID (bad options or ids, a grid value not finite, an
 * instance matrix that is not T Rz S with positive scales, a model that does
 * not parse), UG_ERR_LIMIT (over UR_GLTF_MAX_BYTES), UG_ERR_NOMEM, with a
 * message in err (UG_ERR_SIZE). */
ug_status ur_gltf_write(const ur_gltf_desc *d, uint8_t **glb, size_t *len, char *err);

/* The decomposition the writer uses, in the scene's z-up frame: an instance
 * matrix (column-major 4x4) into translation t, unit quaternion q (x, y, z,
 * w: a rotation about z, so q[0] = q[1] = 0) and scale s, with
 * M = T(t) R(q) S(s). 0, or -1 when M is not of that form (within 1e-5 of
 * its largest scale) or a scale is not positive. */
int ur_gltf_decompose(const float m[16], float t[3], float q[4], float s[3]);

#ifdef __cplusplus
}
#endif
#endif /* UR_GLTF_H */
