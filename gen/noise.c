/* noise.c - value, Perlin and Worley noise and their fractal sums (noise.h). */
#include <stdlib.h>

#include "fmath.h"
#include "noise.h"
#include "rng.h"

void ug_octaves_init(ug_octaves *o, const ug_fbm *f, uint32_t seed)
{
    int n = f->octaves < 1 ? 1 : (f->octaves > UG_FBM_MAX_OCTAVES ? UG_FBM_MAX_OCTAVES : f->octaves);
    float freq = f->frequency, amp = 1.0f, sum = 0.0f;
    o->count = n;
    for (int i = 0; i < n; i++) {
        o->freq[i] = freq;
        o->amp[i] = amp;
        o->seed[i] = ug_seed_index(seed, (uint32_t)i);
        sum += amp;
        freq *= f->lacunarity;
        amp *= f->persistence;
    }
    for (int i = 0; i < n; i++)
        o->amp[i] = o->amp[i] / sum;
}

/* Lattice value in [-1, 1). */
static inline float lattice(uint32_t h) { return (float)(int32_t)(h >> 8) * 0x1p-23f - 1.0f; }

float ug_noise_value(uint32_t seed, float x, float y)
{
    x = ug_clamp_coord(x);
    y = ug_clamp_coord(y);
    int32_t ix = ug_floor_i(x), iy = ug_floor_i(y);
    float u = ug_fade(x - (float)ix), v = ug_fade(y - (float)iy);
    uint32_t r0 = ug_hash_row(seed, (uint32_t)iy), r1 = ug_hash_row(seed, (uint32_t)iy + 1u);
    uint32_t x0 = (uint32_t)ix, x1 = (uint32_t)ix + 1u;
    float c0 = ug_lerp(lattice(ug_hash_cell(r0, x0)), lattice(ug_hash_cell(r1, x0)), v);
    float c1 = ug_lerp(lattice(ug_hash_cell(r0, x1)), lattice(ug_hash_cell(r1, x1)), v);
    return ug_lerp(c0, c1, u);
}

/* Gradient (+-1, +-1) from two hash bits, dotted with (dx, dy). */
static inline float grad(uint32_t h, float dx, float dy)
{
    float sx = (float)(int32_t)((h >> 30) & 2u) - 1.0f;
    float sy = (float)(int32_t)((h >> 29) & 2u) - 1.0f;
    return sx * dx + sy * dy;
}

float ug_noise_perlin(uint32_t seed, float x, float y)
{
    x = ug_clamp_coord(x);
    y = ug_clamp_coord(y);
    int32_t ix = ug_floor_i(x), iy = ug_floor_i(y);
    float fx = x - (float)ix, fy = y - (float)iy;
    float u = ug_fade(fx), v = ug_fade(fy);
    uint32_t r0 = ug_hash_row(seed, (uint32_t)iy), r1 = ug_hash_row(seed, (uint32_t)iy + 1u);
    uint32_t x0 = (uint32_t)ix, x1 = (uint32_t)ix + 1u;
    float c0 = ug_lerp(grad(ug_hash_cell(r0, x0), fx, fy), grad(ug_hash_cell(r1, x0), fx, fy - 1.0f), v);
    float c1 = ug_lerp(grad(ug_hash_cell(r0, x1), fx - 1.0f, fy),
                       grad(ug_hash_cell(r1, x1), fx - 1.0f, fy - 1.0f), v);
    return ug_lerp(c0, c1, u);
}

void ug_noise_worley_rotate(float x, float y, float *qx, float *qy)
{
    *qx = 0.8f * x - 0.6f * y;
    *qy = 0.6f * x + 0.8f * y;
}

void ug_noise_worley_feature(uint32_t seed, int32_t cx, int32_t cy, float *px, float *py)
{
    uint32_t h = ug_hash2(seed, (uint32_t)cx, (uint32_t)cy);
    *px = (float)cx + (float)(int32_t)(h & 0xffffu) * 0x1p-16f;
    *py = (float)cy + (float)(int32_t)(h >> 16) * 0x1p-16f;
}

static inline float absf(float x) { return x < 0.0f ? -x : x; }

/* Distance from (fx, fy) (cell-local, in [0,1)) to the feature of cell offset
 * (dx, dy) relative to cell (ix, iy); the feature offset is hashed. */
static inline float cell_dist(uint32_t seed, int32_t ix, int32_t iy, int32_t dx, int32_t dy, float fx,
                              float fy)
{
    uint32_t h = ug_hash2(seed, (uint32_t)ix + (uint32_t)dx, (uint32_t)iy + (uint32_t)dy);
    float px = (float)dx + (float)(int32_t)(h & 0xffffu) * 0x1p-16f;
    float py = (float)dy + (float)(int32_t)(h >> 16) * 0x1p-16f;
    return absf(fx - px) + absf(fy - py);
}

float ug_noise_worley_lattice(uint32_t seed, float qx, float qy)
{
    qx = ug_clamp_coord(qx);
    qy = ug_clamp_coord(qy);
    int32_t ix = ug_floor_i(qx), iy = ug_floor_i(qy);
    float fx = qx - (float)ix, fy = qy - (float)iy;
    float best = 4.0f;
    for (int32_t dy = -1; dy <= 1; dy++)
        for (int32_t dx = -1; dx <= 1; dx++) {
            float d = cell_dist(seed, ix, iy, dx, dy, fx, fy);
            best = d < best ? d : best;
        }
    /* Cells two away are at least this far (the own cell's feature is always
     * closer than 2, so nothing beyond two cells can win). */
    float ring = 1.0f + fx;
    ring = 2.0f - fx < ring ? 2.0f - fx : ring;
    ring = 1.0f + fy < ring ? 1.0f + fy : ring;
    ring = 2.0f - fy < ring ? 2.0f - fy : ring;
    if (best > ring) {
        for (int32_t dy = -2; dy <= 2; dy++)
            for (int32_t dx = -2; dx <= 2; dx++) {
                if (dx > -2 && dx < 2 && dy > -2 && dy < 2)
                    continue;
                float d = cell_dist(seed, ix, iy, dx, dy, fx, fy);
                best = d < best ? d : best;
            }
    }
    return best;
}

float ug_noise_worley(uint32_t seed, float x, float y)
{
    float qx, qy;
    ug_noise_worley_rotate(x, y, &qx, &qy);
    return ug_noise_worley_lattice(seed, qx, qy);
}

float ug_noise_value_fbm(const ug_octaves *o, float x, float y)
{
    float s = 0.0f;
    for (int i = 0; i < o->count; i++)
        s += o->amp[i] * ug_noise_value(o->seed[i], x * o->freq[i], y * o->freq[i]);
    return s;
}

float ug_noise_perlin_fbm(const ug_octaves *o, float x, float y)
{
    float s = 0.0f;
    for (int i = 0; i < o->count; i++)
        s += o->amp[i] * ug_noise_perlin(o->seed[i], x * o->freq[i], y * o->freq[i]);
    return ug_clampf(s, -1.0f, 1.0f);
}

int ug_noise_row_init(ug_noise_row *r, int n)
{
    r->n_cap = n < 1 ? 1 : n;
    r->lat_cap = 4 * r->n_cap + 64;
    r->lat = malloc((size_t)r->lat_cap * sizeof *r->lat);
    r->k = malloc((size_t)r->n_cap * sizeof *r->k);
    r->u = malloc((size_t)r->n_cap * sizeof *r->u);
    if (!r->lat || !r->k || !r->u) {
        ug_noise_row_free(r);
        return -1;
    }
    return 0;
}

void ug_noise_row_free(ug_noise_row *r)
{
    free(r->lat);
    free(r->k);
    free(r->u);
    r->lat = NULL;
    r->k = NULL;
    r->u = NULL;
}

void ug_noise_value_fbm_row(const ug_octaves *o, const float *xs, int n, float y, float *out,
                            ug_noise_row *r)
{
    float xmin = xs[0], xmax = xs[0];
    for (int i = 1; i < n; i++) {
        xmin = xs[i] < xmin ? xs[i] : xmin;
        xmax = xs[i] > xmax ? xs[i] : xmax;
    }
    for (int i = 0; i < n; i++)
        out[i] = 0.0f;
    float *restrict lat = r->lat;
    int32_t *restrict kk = r->k;
    float *restrict uu = r->u;
    for (int oc = 0; oc < o->count; oc++) {
        const float f = o->freq[oc], amp = o->amp[oc];
        const uint32_t seed = o->seed[oc];
        int32_t ix0 = ug_floor_i(ug_clamp_coord(xmin * f));
        int32_t ix1 = ug_floor_i(ug_clamp_coord(xmax * f));
        int64_t m = (int64_t)ix1 - ix0 + 2;
        if (m > r->lat_cap) { /* lattice denser than the scratch: pointwise */
            for (int i = 0; i < n; i++)
                out[i] += amp * ug_noise_value(seed, xs[i] * f, y * f);
            continue;
        }
        float py = ug_clamp_coord(y * f);
        int32_t iy = ug_floor_i(py);
        float v = ug_fade(py - (float)iy);
        uint32_t r0 = ug_hash_row(seed, (uint32_t)iy), r1 = ug_hash_row(seed, (uint32_t)iy + 1u);
        int mm = (int)m;
        for (int k = 0; k < mm; k++) {
            uint32_t xk = (uint32_t)ix0 + (uint32_t)k;
            lat[k] = ug_lerp(lattice(ug_hash_cell(r0, xk)), lattice(ug_hash_cell(r1, xk)), v);
        }
        for (int i = 0; i < n; i++) {
            float px = ug_clamp_coord(xs[i] * f);
            int32_t ix = ug_floor_i(px);
            uu[i] = ug_fade(px - (float)ix);
            kk[i] = ix - ix0;
        }
        for (int i = 0; i < n; i++) {
            int32_t k = kk[i];
            out[i] += amp * ug_lerp(lat[k], lat[k + 1], uu[i]);
        }
    }
}
