/* cost.c - what a recipe costs to generate, in work and in memory, before
 * it runs (svc.h, docs/api.md "Generation cost").
 *
 * Work is counted in units of one noise octave evaluated at one sample
 * (about 10 ns of one core on the reference machine, measured by timing
 * recipes that vary one term at a time):
 *
 *   cost = cells * (24 + detail + rocks + rock mask + variant + leaf layer octaves)
 *        + sum over kinds of (36 * points_k + chunks_k * (4 + octaves_k))
 *
 * cells = grid[0] * grid[1]; 24 is the per-sample work besides the octaves
 * (map lookups, rock ridges, the three stores); points_k is the most
 * instances kind k can draw (gen/recipe.c's bound: density * bounds area *
 * channel multiplier + chunks, at most UG_MAX_INSTANCES), each about 36
 * units (placement, ground height, matrix); chunks_k = chunks[0] *
 * chunks[1], each evaluating the density noise once.
 *
 * Memory (the scratch a generation reserves from the generation budget):
 *
 *   scratch = 12 * cells + sum over kinds of (69 * points_k + 12 * chunks_k) + 8 MiB
 *
 * the three float grids the scene keeps, 64 bytes per instance matrix plus
 * 5 bytes of selection scratch per point, 12 bytes of counts per chunk, and
 * 8 MiB for the per-thread row scratch, noise caches and the map lookups.
 * A map that is not decoded in the cache adds its decoded size at most,
 * 4 * 4096 * 4096 bytes (svc_scene_scratch's map_cached = 0).
 *
 * A world tile (gen/ug_world.h) of level L is priced by the same formulas
 * with its own sizes: cells = (n + 1)^2 samples (n = grid[0], vertex-centred
 * grids), the ground octaves plus world.map.noise's when the map outside is
 * procedural, and per kind that appears at level L (ug_world_kind_max_level)
 * the lattice a tile of side S = 2^L * extent[0] walks and the points it can
 * draw (gen/world.c's bound in ug_world_validate):
 *
 *   jittered grid (world.foliage.<kind>.spacing s > 0):
 *     lattice_k = points_k = (S / s + 2)^2
 *   chunks: lattice_k = chunks_k * 4^L,
 *     points_k = density * S^2 * (gain + bias, or 1) + lattice_k
 *
 * points_k at most UG_MAX_INSTANCES; lattice_k takes chunks_k's place in
 * both formulas. */
#include "svc_internal.h"

static double points_of(const ug_foliage_recipe *f)
{
    double mult = 1.0;
    if (f->channel != UG_CH_NONE)
        mult = (double)f->channel_gain + (double)f->channel_bias;
    double area = ((double)f->bounds[2] - (double)f->bounds[0]) * ((double)f->bounds[3] - (double)f->bounds[1]);
    double n = (double)f->density * area * mult + (double)f->chunks[0] * (double)f->chunks[1];
    return n < (double)UG_MAX_INSTANCES ? n : (double)UG_MAX_INSTANCES;
}

double svc_scene_cost(const ug_recipe *r)
{
    double cells = (double)r->grid[0] * (double)r->grid[1];
    double oct = (double)(r->detail.noise.octaves + r->rocks.octaves.octaves + r->rocks.mask.octaves +
                          r->variant.noise.octaves + r->leaf_layer.noise.octaves);
    double c = cells * (24.0 + oct);
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        const ug_foliage_recipe *f = &r->foliage[k];
        double chunks = (double)f->chunks[0] * (double)f->chunks[1];
        c += 36.0 * points_of(f) + chunks * (4.0 + (double)f->noise.octaves);
    }
    return c;
}

uint64_t svc_scene_scratch(const ug_recipe *r, int map_cached)
{
    double cells = (double)r->grid[0] * (double)r->grid[1];
    double b = 12.0 * cells + 8.0 * 1048576.0;
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        const ug_foliage_recipe *f = &r->foliage[k];
        b += 69.0 * points_of(f) + 12.0 * (double)f->chunks[0] * (double)f->chunks[1];
    }
    if (!map_cached)
        b += 4.0 * UG_MAP_MAX_DIM * UG_MAP_MAX_DIM;
    return (uint64_t)b;
}

/* The lattice and the most points of kind k in a level-`level` tile (0, 0
 * when the kind does not appear at that level). */
static void tile_kind(const ug_recipe *r, int k, int level, double *lattice, double *points)
{
    *lattice = *points = 0.0;
    if (level > ug_world_kind_max_level(r, (ug_kind)k))
        return;
    const ug_foliage_recipe *f = &r->foliage[k];
    double size = (double)r->extent[0] * (double)(1u << level);
    double spacing = (double)r->world.foliage[k].spacing, n;
    if (spacing > 0.0) {
        double cells = size / spacing + 2.0;
        *lattice = cells * cells;
        n = *lattice;
    } else {
        double mult = f->channel != UG_CH_NONE ? (double)f->channel_gain + (double)f->channel_bias : 1.0;
        *lattice = (double)f->chunks[0] * (double)f->chunks[1] * (double)(1u << level) * (double)(1u << level);
        n = (double)f->density * size * size * mult + *lattice;
    }
    *points = n < (double)UG_MAX_INSTANCES ? n : (double)UG_MAX_INSTANCES;
}

static double tile_samples(const ug_recipe *r)
{
    double side = (double)r->grid[0] + 1.0;
    return side * side;
}

double svc_tile_cost(const ug_recipe *r, int level)
{
    double oct = (double)(r->detail.noise.octaves + r->rocks.octaves.octaves + r->rocks.mask.octaves +
                          r->variant.noise.octaves + r->leaf_layer.noise.octaves);
    if (r->world.map.outside == UG_OUTSIDE_PROCEDURAL)
        oct += (double)r->world.map.noise.octaves;
    double c = tile_samples(r) * (24.0 + oct);
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        double lattice, points;
        tile_kind(r, k, level, &lattice, &points);
        c += 36.0 * points + lattice * (4.0 + (double)r->foliage[k].noise.octaves);
    }
    return c;
}

uint64_t svc_tile_scratch(const ug_recipe *r, int level, int map_cached)
{
    double b = 12.0 * tile_samples(r) + 8.0 * 1048576.0;
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        double lattice, points;
        tile_kind(r, k, level, &lattice, &points);
        b += 69.0 * points + 12.0 * lattice;
    }
    if (!map_cached)
        b += 4.0 * UG_MAP_MAX_DIM * UG_MAP_MAX_DIM;
    return (uint64_t)b;
}
