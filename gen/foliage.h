/* foliage.h - instanced foliage scattering (internal to understory_gen).
 *
 * Per kind (docs/reference.md, parameters from ug_foliage_recipe):
 *   d(p) = density * (0.5 * fbm_perlin(noise)(p) + 0.5) [* (channel_gain * C^2 + channel_bias)]
 *   (the bracket only when channel != UG_CH_NONE; C sampled as in terrain.h,
 *   clamped to the map edge outside the square).
 * The bounds are split into chunks[0] x chunks[1] chunks, chunk index
 * c = cj * chunks[0] + ci. Chunk c has its own RNG, so the result does not
 * depend on how chunks are shared between threads:
 *   e = d(chunk centre) * chunk area; n = floor(e + U);
 *   then per point, in this order: x = cx0 + U*cw, y = cy0 + U*ch,
 *   yaw = 2*pi*U, s = lerp(scale), z = lerp(stretch).
 * Instances are in chunk order, points in draw order within a chunk. With
 * limit > 0 and more candidates than the limit, a seeded partial
 * Fisher-Yates picks `limit` of them, kept in chunk order.
 * Matrix = translate(x, y, ground(x, y)) * rotZ(yaw) * scale(s, s, s*z),
 * column-major; ground = ug_ground_height on the scene's height map.
 *
 * Sub-seeds: kind seed K = ug_subseed(scene seed, "foliage.<kind name>");
 * density noise octaves from ug_subseed(K, "density"); chunk c's RNG is
 * ug_rng_seed2(K, c); the limit's RNG is ug_rng_seed2(ug_subseed(K, "limit"), 0).
 * A kind's instances depend only on the seed, the map, the height map and its
 * own recipe entry.
 */
#ifndef UG_FOLIAGE_H
#define UG_FOLIAGE_H

#include "noise.h"
#include "ug.h"

#define UG_FOLIAGE_MAX_CHUNKS (1 << 20)               /* chunks[0] * chunks[1] */
#define UG_FOLIAGE_MAX_WORKERS 64
#define UG_FOLIAGE_MAX_CANDIDATES (8 * UG_MAX_INSTANCES) /* before the limit */

typedef struct ug_foliage_job {
    /* inputs */
    const ug_foliage_recipe *fr;
    const char *name;
    uint32_t kseed;
    ug_octaves density;
    const ug_image *map;
    float extent[2];
    const float *hm;
    int w, h;
    /* derived */
    int cx, cy, nchunks;
    float x0, y0, cw, ch, area;
    float *xs;          /* cx chunk-centre x positions */
    ug_noise_plan plan; /* density noise over xs */
    struct ug_map_axis *axc; /* cx map lookups along x (terrain.h) */
    int32_t *counts;    /* nchunks: candidates per chunk */
    int32_t *raw_start; /* nchunks + 1 */
    int32_t *out_start; /* nchunks + 1 */
    uint8_t *keep;      /* candidates, or NULL when all are kept */
    int total;          /* instances out */
    float *out;         /* total * 16, owned by the caller after plan */
    int failed[UG_FOLIAGE_MAX_WORKERS]; /* out of memory in a worker */
} ug_foliage_job;

/* Density at world (x, y), instances per m^2. */
float ug_foliage_density(const ug_foliage_recipe *fr, const ug_octaves *density, const ug_image *map,
                         const float extent[2], float x, float y);

/* Set up a kind (recipe validated). UG_OK or UG_ERR_NOMEM. */
ug_status ug_foliage_begin(ug_foliage_job *j, ug_kind kind, const ug_foliage_recipe *fr, uint32_t seed,
                           const ug_image *map, const float extent[2], const float *hm, int w, int h,
                           char *err);
/* Phase 1 (parallel): count candidates of chunk rows worker, worker + n, ... */
void ug_foliage_count(ug_foliage_job *j, int worker, int nworkers);
/* Between phases (one thread): totals, limits (UG_ERR_LIMIT), selection, output allocation. */
ug_status ug_foliage_plan(ug_foliage_job *j, char *err);
/* Phase 2 (parallel): write the matrices of chunk rows worker, worker + n, ... */
void ug_foliage_emit(ug_foliage_job *j, int worker, int nworkers);
/* Free the temporaries (not j->out). */
void ug_foliage_end(ug_foliage_job *j);

/* Write translate(x,y,z) * rotZ(2*pi*yaw_turns) * scale(s,s,s*stretch), column-major. */
void ug_foliage_matrix(float m[16], float x, float y, float z, float yaw_turns, float s, float stretch);

#endif
