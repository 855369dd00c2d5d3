/* terrain.h - scene-map sampling and the three grids: ground height, variant
 * and leaf layer (internal to understory_gen). Formulas: docs/formats.md and
 * docs/reference.md; parameters from ug_recipe.
 *
 *   height  = base + rocks + detail
 *     base   = base.amplitude * C^2                 (C = base.channel)
 *     detail = detail.amplitude * fbm_value(detail.noise) + detail.offset
 *     rocks  = rocks.amplitude * sum_o a_o * rock_o(x * f_o, y * f_o)
 *              (a_o, f_o from rocks.octaves as in noise.h; seed per octave)
 *     rock_o(q) = rock_gain * rockiness_o(q) * worley_o(q)
 *     rockiness_o(q) = min(1, mask_gain * max(0, fbm_value(rocks.mask)(q) - mask_threshold))
 *              (Worley is not evaluated where rockiness is 0: exact, fast)
 *   variant = clamp(channel_gain * G^2 + noise_amp * fbm_value + offset, 0, 1)^2
 *   leaf    = height + (min + range * (0.5 * fbm_value + 0.5))      (absolute)
 *
 * Sub-seeds (ug_subseed of the scene seed): "height.detail",
 * "height.rocks.octave<o>" (Worley of rock octave o), "height.rocks.mask"
 * (then ug_seed_index(., o) for octave o's mask), "variant", "leaf_layer".
 *
 * Scene-map sampling: ug.h conventions (column -> +x, top row = far edge
 * y = extent[1], bilinear at texel centres, clamped to the edge, so points
 * outside the square take the edge texels). Channel value / 255. A NULL map
 * or UG_CH_NONE reads 0.
 */
#ifndef UG_TERRAIN_H
#define UG_TERRAIN_H

#include "noise.h"
#include "ug.h"

/* One axis of a bilinear map lookup. */
typedef struct ug_map_axis {
    int32_t i0, i1;
    float w;
} ug_map_axis;

void ug_map_axis_x(const ug_image *map, float extent_x, float x, ug_map_axis *a);
void ug_map_axis_y(const ug_image *map, float extent_y, float y, ug_map_axis *a);
/* Bilinear channel value in [0, 1] from precomputed axes. */
float ug_map_value(const ug_image *map, ug_channel ch, const ug_map_axis *ax, const ug_map_axis *ay);
/* Channel value in [0, 1] at world (x, y). */
float ug_map_sample(const ug_image *map, ug_channel ch, const float extent[2], float x, float y);

typedef struct ug_terrain {
    const ug_recipe *r;
    const ug_image *map;
    int w, h;
    float ex, ey;
    float *xs;          /* w sample x positions */
    ug_map_axis *cols;  /* w map lookups along x */
    ug_octaves detail, variant, leaf;
    int rock_count;
    float rock_freq[UG_FBM_MAX_OCTAVES], rock_amp[UG_FBM_MAX_OCTAVES];
    uint32_t rock_seed[UG_FBM_MAX_OCTAVES];
    ug_octaves mask[UG_FBM_MAX_OCTAVES];
    /* row plans over xs (noise.h) and, per rock octave o, the weight left
     * after mask octave q: mask_rest[o][q] = sum of a_r for r > q */
    ug_noise_plan detail_plan, variant_plan, leaf_plan, mask_plan[UG_FBM_MAX_OCTAVES];
    float mask_rest[UG_FBM_MAX_OCTAVES][UG_FBM_MAX_OCTAVES];
    int lat_need;
} ug_terrain;

/* Per-thread scratch for row evaluation. */
typedef struct ug_terrain_scratch {
    float *lat;     /* 2 * lat_need */
    float *a, *b;   /* w floats each */
    int32_t *idx;   /* w */
    float *wx, *wd; /* w: Worley inputs and outputs */
    ug_noise_cache detail_cache, variant_cache, leaf_cache, mask_cache[UG_FBM_MAX_OCTAVES];
} ug_terrain_scratch;

/* Recipe sizes must already be validated. 0 or -1 (out of memory). */
int ug_terrain_init(ug_terrain *t, const ug_recipe *r, const ug_image *map, uint32_t seed);
void ug_terrain_free(ug_terrain *t);
int ug_terrain_scratch_init(ug_terrain_scratch *s, const ug_terrain *t);
void ug_terrain_scratch_free(ug_terrain_scratch *s);

/* Sample y of grid row j: ((j + 0.5) * extent[1] / height). */
float ug_terrain_row_y(const ug_terrain *t, int j);

/* Row j of each grid (w floats). The leaf row needs the height row. */
void ug_terrain_height_row(const ug_terrain *t, int j, float *out, ug_terrain_scratch *s);
void ug_terrain_variant_row(const ug_terrain *t, int j, float *out, ug_terrain_scratch *s);
void ug_terrain_leaf_row(const ug_terrain *t, int j, const float *height_row, float *out,
                         ug_terrain_scratch *s);

/* Pointwise versions at any world (x, y): bit-identical to the rows at the
 * grid's sample positions (tests). */
float ug_terrain_height_at(const ug_terrain *t, float x, float y);
float ug_terrain_rocks_at(const ug_terrain *t, float x, float y); /* rocks term alone */
float ug_terrain_variant_at(const ug_terrain *t, float x, float y);
float ug_terrain_leaf_at(const ug_terrain *t, float x, float y); /* absolute */

#endif
