/* wtile.h - one tile being generated: its geometry and sample positions,
 * shared by world.c (grids) and wfoliage.c (instances). Internal to
 * understory_gen; docs/generation.md, "Worlds".
 *
 * Canonical positions: a grid sample is identified by its level-0 sample
 * index g (int64, g = x / (T / n)); its position is (t, local) with
 * t = floor(g / n) and local = (g mod n) * (T / n) in double. Every field
 * is a function of that pair alone, so a sample shared by two tiles, or by
 * two levels, has the same bits in both.
 */
#ifndef UG_WTILE_H
#define UG_WTILE_H

#include "foliage.h"
#include "noise.h"
#include "pool.h"
#include "ug_world.h"
#include "wcoord.h"
#include "wmap.h"
#include "wnoise.h"

typedef struct ug_wtile {
    const ug_recipe *r;
    const ug_image *map;
    uint32_t seed;
    int level, n, n1;   /* n cells, n1 = n + 1 samples per side */
    int64_t stride;     /* 2^level */
    double T, dT;       /* level-0 tile side, T / n */
    int64_t tx0, ty0;   /* level-0 tile of the corner */
    float size, spacing;
    int64_t *ct, *rt;   /* n1 column / row positions: level-0 tile ... */
    double *cl, *rl;    /* ... and the offset in it, metres */
    ug_wmap wmap;
    ug_tile *tile;
} ug_wtile;

/* The instances of kind k (tile->scene grids already filled). UG_OK,
 * UG_ERR_NOMEM or UG_ERR_LIMIT. */
ug_status ug_wfoliage_generate(const ug_wtile *w, ug_kind k, ug_pool *pool, ug_instances *out, char *err);

#endif
