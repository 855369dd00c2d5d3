/*
 * ur_models.h - the foliage models as OBJ text, and a small OBJ parser
 * (the subset the project writes: triangles only, `v`, `vt`, `vn`,
 * `f a/b/c a/b/c a/b/c`; comments, `o`, `g`, `s` ignored). Private to render/.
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

/* Parse OBJ text. 0 on success; -1 with a message in err. */
int ur_obj_parse(const char *text, size_t len, ur_mesh *out, char *err, size_t errsz);
void ur_mesh_free(ur_mesh *m);

#endif
