/* ur_ao.h - ambient occlusion of the ground, computed once per scene on the
 * CPU (docs/rendering.md, "Ambient occlusion"). Pure C, no GL: the renderer
 * uploads the grid as a texture that the terrain and foliage shaders read;
 * web/js/ao.js is the same computation (IEEE double precision, the same
 * operations in the same order, rounded to binary32 at the end), and the
 * tests check that both give the same bits.
 *
 * The grid has the height grid's size and layout (sample (i, j) at index
 * j * w + i, at the texel centre). Each value is in [0, 1]: 1 = open ground,
 * lower = occluded. It is the product of
 *   - a cavity term of the height field: at each of UR_AO_RADII box radii r
 *     (in texels), the mean height of the (2r + 1)^2 box around the sample
 *     (clipped to the grid) minus the sample's height, d; with
 *     q = max(0, 3 d / (r * cell)), cell = extent[0] / w, the occluded share
 *     q^2 / (1 + q^2) (the sky hidden by a cone of slope q); the term is
 *     1 - sum_r weight_r * share_r;
 *   - a contact term of every instance, kind by kind in ug_kind order and
 *     instance by instance in buffer order: at distance d from the
 *     instance's origin (x, y of its matrix), 1 - a_k (1 - smoothstep(r0_k s,
 *     r1_k s, d)), s the instance's scale (length of its matrix's first
 *     column), a_k, r0_k, r1_k the kind's strength and radii (ur_ao.c);
 *     the product of all of them is kept at or above UR_AO_CONTACT_MIN.
 * Deterministic: no libm transcendental functions, only +, -, *, / and
 * sqrt, all correctly rounded. */
#ifndef UR_AO_H
#define UR_AO_H

#include "ur.h"

#define UR_AO_RADII 4

/* Fill out (s->width * s->height floats). The instances are read from
 * s->foliage (count and matrices). Returns 0, or -1 when scratch memory
 * cannot be allocated (out is then all 1). */
int ur_ao_ground(const ur_scene_data *s, float *out);

#endif
