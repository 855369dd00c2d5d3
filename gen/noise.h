/* noise.h - deterministic 2D noise (internal to understory_gen).
 *
 * All functions are pure: the same (seed, x, y) give the same bits on every
 * machine, compiler and optimisation level. Integer hashing on unsigned
 * types; float arithmetic in a fixed order; no libm.
 *
 * Lattice hash: h(ix, iy) = ug_hash2(seed, ix, iy) (rng.h). Coordinates are
 * clamped to |x| <= 1e9 (UG_FLOOR_LIMIT) before flooring.
 *
 *  value   lattice values uniform in [-1, 1), quintic interpolation, first
 *          along y then along x. Range [-1, 1].
 *  perlin  gradient noise, gradients (+-1, +-1) picked by hash bits,
 *          quintic interpolation. Range [-1, 1] (the bound is exact for these
 *          gradients); zero at every lattice point.
 *  worley  cellular noise: one feature point per unit cell (uniform in the
 *          cell), returns the Manhattan (L1) distance to the nearest feature
 *          point, exact (3x3 cells, widened to 5x5 when the 3x3 answer could
 *          be beaten). Range [0, 2). The world point is first rotated by
 *          atan(3/4) (cos 0.8, sin 0.6) so the cells and the L1 diamonds are
 *          not aligned with the grid axes; this hides the lattice regularity.
 *
 * Fractal sums (fbm): octave o has frequency f_o = frequency * lacunarity^o
 * (repeated float multiplication), amplitude a_o = persistence^o / sum of all
 * a_o (so the weights sum to 1 and the fbm stays in the noise's range), and
 * seed ug_seed_index(seed, o). fbm(x, y) = sum_o a_o * noise_o(x * f_o, y * f_o),
 * accumulated from 0 in octave order.
 */
#ifndef UG_NOISE_H
#define UG_NOISE_H

#include <stdint.h>

#include "ug.h"

#define UG_FBM_MAX_OCTAVES 12

typedef struct ug_octaves {
    int count;
    float freq[UG_FBM_MAX_OCTAVES];
    float amp[UG_FBM_MAX_OCTAVES];
    uint32_t seed[UG_FBM_MAX_OCTAVES];
} ug_octaves;

/* Expand an fbm description (octaves clamped to 1..UG_FBM_MAX_OCTAVES). */
void ug_octaves_init(ug_octaves *o, const ug_fbm *f, uint32_t seed);

float ug_noise_value(uint32_t seed, float x, float y);
float ug_noise_perlin(uint32_t seed, float x, float y);
float ug_noise_worley(uint32_t seed, float x, float y);

/* Worley internals, exposed for tests: the rotation applied to (x, y), the
 * unrotated cellular function and the feature point of cell (cx, cy). */
void ug_noise_worley_rotate(float x, float y, float *qx, float *qy);
float ug_noise_worley_lattice(uint32_t seed, float qx, float qy);
void ug_noise_worley_feature(uint32_t seed, int32_t cx, int32_t cy, float *px, float *py);

float ug_noise_value_fbm(const ug_octaves *o, float x, float y);
/* Clamped to [-1, 1] (a no-op given the bound; a guarantee for densities). */
float ug_noise_perlin_fbm(const ug_octaves *o, float x, float y);

/* Row evaluation. A plan holds, per octave and per sample column i, the
 * lattice cell and interpolation weights of xs[i] (they do not depend on the
 * row), so each row costs one hash per lattice column and one lerp per
 * sample. Results are bit-identical to the pointwise functions at (xs[i], y).
 * Plans are read-only after init and may be shared between threads; each
 * thread brings its own `lat` scratch of 2 * lat_need floats. */
typedef struct ug_noise_plan {
    int n, count, lat_need;
    const float *xs; /* n sample x positions (not owned; must outlive the plan) */
    struct {
        float freq, amp;
        uint32_t seed;
        int32_t ix0; /* first lattice column of the row */
        int m;       /* lattice columns used (whole vectors), -1 = pointwise */
    } oct[UG_FBM_MAX_OCTAVES];
    int32_t *k;      /* count * n: lattice column - ix0 */
    float *u, *fx;   /* count * n: fade weight and cell offset */
} ug_noise_plan;

/* 0, or -1 when out of memory. */
int ug_noise_plan_init(ug_noise_plan *p, const ug_octaves *o, const float *xs, int n);
void ug_noise_plan_free(ug_noise_plan *p);

/* Optional per-thread cache of a plan's hashed lattice rows: consecutive
 * grid rows in the same or the next lattice row reuse them. Changes speed
 * only, never values. */
typedef struct ug_noise_cache {
    float *mem;
    float *row[UG_FBM_MAX_OCTAVES][2];
    int32_t iy[UG_FBM_MAX_OCTAVES];
    int valid[UG_FBM_MAX_OCTAVES];
} ug_noise_cache;
int ug_noise_cache_init(ug_noise_cache *c, const ug_noise_plan *p); /* 0 or -1 */
void ug_noise_cache_free(ug_noise_cache *c);

/* out[i] = ug_noise_value_fbm(o, xs[i], y) for i < n. cache: NULL or one
 * made for this plan. */
void ug_noise_value_plan_row(const ug_noise_plan *p, float y, float *out, float *lat, ug_noise_cache *cache);
/* One octave only, accumulated: acc[j] += a_oc * value_oc(xs[i], y) with
 * i = idx[j] (idx NULL: i = j), j < cnt. Summing octaves 0..count-1 in
 * order gives the fbm bit for bit. */
void ug_noise_value_plan_octave(const ug_noise_plan *p, int oc, float y, const int32_t *idx, int cnt,
                                float *acc, float *lat, ug_noise_cache *cache);
/* out[j] = ug_noise_worley(seed, xs[j], y) for j < cnt, bit for bit, four
 * points at a time. */
void ug_noise_worley_row(uint32_t seed, const float *xs, float y, int cnt, float *out);
/* out[i] = ug_noise_perlin_fbm(o, xs[i], y) for i < n. */
void ug_noise_perlin_plan_row(const ug_noise_plan *p, float y, float *out, float *lat);

#endif
