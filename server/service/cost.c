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
 * 4 * 4096 * 4096 bytes (svc_scene_scratch's map_cached = 0). */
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
