/*
 * ur_models.h - the foliage models as OBJ text, and the OBJ parser for them
 * and for uploaded models (OBJ as Blender exports it; the grammar, limits
 * and rules: docs/assets.md, "OBJ models"). Private to render/ (asset packs
 * reach it through ur_assetset.h).
 */
#ifndef UR_MODELS_H
#define UR_MODELS_H

#include <stddef.h>
#include <stdint.h>

/* "sapling", "bush", "shrub", "tree" for kind 0..3 (ug_kind order). */
const char *ur_model_name(int kind);
/* OBJ text of a model, malloc'd, NUL-terminated; *len excludes the NUL.
 * Deterministic. NULL for an unknown kind or no memory. */
char *ur_model_obj(int kind, size_t *len);

/* The sapling's stem (a bent 3-sided prism in two segments and its tip
 * cone) is the first UR_SAPLING_STEM_TRIANGLES triangles of sapling.obj,
 * the twigs and leaves follow: distant saplings draw only the stem
 * (docs/rendering.md, "Foliage"). */
#define UR_SAPLING_STEM_TRIANGLES 15

#define UR_MESH_MAX_VERTICES 65536

/* An indexed triangle list: vertex_count distinct corners (position /
 * texcoord / normal triples of the OBJ), each 8 floats interleaved: position
 * xyz, normal xyz, texcoord uv (OBJ convention, v = 0 bottom); index_count =
 * 3 * triangles indices into them, in the file's order. */
typedef struct ur_mesh {
    int vertex_count;
    float *data;
    int index_count;
    uint32_t *indices;
} ur_mesh;

/* Limits of an OBJ file (outside input), each checked before it is
 * exceeded: the file, one line, the v / vt / vn statements (each), the
 * corners of one face, the triangles kept, and |coordinate| (any number of
 * v, vt, vn). Distinct vertices: UR_MESH_MAX_VERTICES. */
#define UR_OBJ_MAX_BYTES (16u << 20)
#define UR_OBJ_MAX_LINE 4096
#define UR_OBJ_MAX_ELEMENTS 262144
#define UR_OBJ_MAX_FACE_CORNERS 256
#define UR_OBJ_MAX_TRIANGLES 131072
#define UR_OBJ_MAX_COORD 1.0e6f
/* Concave polygons of up to this many corners are ear-clipped; a larger
 * concave polygon is an error (convex ones of any size up to
 * UR_OBJ_MAX_FACE_CORNERS are fans). */
#define UR_OBJ_MAX_EAR_CORNERS 64

/* What a parse found (counts of statements and of what was done). */
typedef struct ur_obj_info {
    int positions, texcoords, normals;  /* v, vt, vn statements */
    int faces;                          /* f statements */
    int triangles;                      /* kept: index_count / 3 */
    int degenerate;                     /* triangles dropped: a repeated position, or (near) zero area */
    int concave;                        /* polygons triangulated by ear clipping */
    int flat_normals;                   /* corners without a (non-zero) vn: the face's normal */
    int missing_texcoords;              /* corners without vt: (0, 0) */
    int ignored;                        /* o, g, s, usemtl, mtllib, l, p statements */
} ur_obj_info;

/* Parse OBJ text: `v x y z [w | r g b]`, `vt u [v [w]]`, `vn x y z`,
 * `f` with 3..UR_OBJ_MAX_FACE_CORNERS corners `v`, `v/vt`, `v//vn` or
 * `v/vt/vn` (1-based, or negative: -1 is the last one defined so far);
 * `#` comments, blank lines, `o g s usemtl mtllib l p` ignored; anything
 * else is an error. Polygons are triangulated (a fan when convex, ear
 * clipping when concave, keeping the winding); degenerate triangles are
 * dropped and counted (an error only when none is left). Deterministic.
 * 0 on success (info, when not NULL, filled); -1 with a message naming the
 * line in err, and `out` zeroed. err holds errsz bytes: not ug_errf's
 * UG_ERR_SIZE, because the parser stands alone (no gen/ dependency; the
 * fuzz_obj target links it with libm only) and callers embed its message
 * in their own, so they size it. */
int ur_obj_parse_ex(const char *text, size_t len, ur_mesh *out, ur_obj_info *info, char *err, size_t errsz);
/* ur_obj_parse_ex without the info. */
int ur_obj_parse(const char *text, size_t len, ur_mesh *out, char *err, size_t errsz);
void ur_mesh_free(ur_mesh *m);   /* NULL ok */

/* Turn a Y-up model (Blender's OBJ axes: +Y up, -Z forward) into the
 * project's Z-up frame when up_y != 0: (x, y, z) -> (x, -z, y) for positions
 * and normals (a rotation: windings and outward normals stay so); then
 * multiply positions by `scale`. */
void ur_mesh_orient(ur_mesh *m, int up_y, float scale);
/* Axis-aligned bounds of the positions (zeros for an empty mesh). */
void ur_mesh_bounds(const ur_mesh *m, float lo[3], float hi[3]);

#endif
