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
    r->lat = malloc(4 * (size_t)r->lat_cap * sizeof *r->lat); /* Perlin needs 4 per column */
    r->k = malloc(((size_t)r->n_cap + UG_VW) * sizeof *r->k);
    r->u = malloc(((size_t)r->n_cap + UG_VW) * sizeof *r->u);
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

/* Vector forms of ug_mix32 / ug_hash_cell / lattice(). */
static inline ug_vu vmix32(ug_vu h)
{
    h ^= h >> 16;
    h *= ug_vu1(0x7feb352du);
    h ^= h >> 15;
    h *= ug_vu1(0x846ca68bu);
    h ^= h >> 16;
    return h;
}
static inline ug_vf vlattice(ug_vu h)
{
    return ug_vi_to_f((ug_vi)(h >> 8)) * ug_vf1(0x1p-23f) - ug_vf1(1.0f);
}

/* Lattice range of a row at frequency f (xmin, xmax: the row's extremes),
 * rounded up to whole vectors; -1 when over the scratch capacity. */
static int row_range(float xmin, float xmax, float f, int cap, int32_t *ix0)
{
    int32_t a = ug_floor_i(ug_clamp_coord(xmin * f));
    int32_t b = ug_floor_i(ug_clamp_coord(xmax * f));
    int64_t m = ((int64_t)b - a + 2 + UG_VW - 1) / UG_VW * UG_VW;
    *ix0 = a;
    return m > cap ? -1 : (int)m;
}

static void row_extremes(const float *xs, int n, float *xmin, float *xmax)
{
    float lo = xs[0], hi = xs[0];
    for (int i = 1; i < n; i++) {
        lo = xs[i] < lo ? xs[i] : lo;
        hi = xs[i] > hi ? xs[i] : hi;
    }
    *xmin = lo;
    *xmax = hi;
}

void ug_noise_value_fbm_row(const ug_octaves *o, const float *xs, int n, float y, float *out,
                            ug_noise_row *r)
{
    for (int i = 0; i < n; i++)
        out[i] = 0.0f;
    float *restrict lat = r->lat;
    int32_t *restrict kk = r->k;
    float *restrict uu = r->u;
    const int nv = n / UG_VW * UG_VW;
    const ug_vu lane = {0u, 1u, 2u, 3u};
    float xmin, xmax;
    row_extremes(xs, n, &xmin, &xmax);
    for (int oc = 0; oc < o->count; oc++) {
        const float f = o->freq[oc], amp = o->amp[oc];
        const uint32_t seed = o->seed[oc];
        int32_t ix0;
        int m = row_range(xmin, xmax, f, r->lat_cap, &ix0);
        if (m < 0) { /* lattice denser than the scratch: pointwise */
            for (int i = 0; i < n; i++)
                out[i] += amp * ug_noise_value(seed, xs[i] * f, y * f);
            continue;
        }
        float py = ug_clamp_coord(y * f);
        int32_t iy = ug_floor_i(py);
        float v = ug_fade(py - (float)iy);
        uint32_t r0 = ug_hash_row(seed, (uint32_t)iy), r1 = ug_hash_row(seed, (uint32_t)iy + 1u);
        const ug_vu vr0 = ug_vu1(r0), vr1 = ug_vu1(r1);
        const ug_vf vv = ug_vf1(v);
        for (int k = 0; k < m; k += UG_VW) {
            ug_vu xk = (ug_vu1((uint32_t)ix0 + (uint32_t)k) + lane) * ug_vu1(UG_HASH_PX);
            ug_vf a = vlattice(vmix32(xk ^ vr0)), b = vlattice(vmix32(xk ^ vr1));
            ug_vf_store(lat + k, a + (b - a) * vv);
        }
        const ug_vf vf = ug_vf1(f);
        const ug_vi vix0 = (ug_vi){ix0, ix0, ix0, ix0};
        for (int i = 0; i < nv; i += UG_VW) {
            ug_vf px = ug_vclamp_coord(ug_vf_load(xs + i) * vf);
            ug_vi ix = ug_vfloor_i(px);
            ug_vf_store(uu + i, ug_vfade(px - ug_vi_to_f(ix)));
            ug_vi k = ix - vix0;
            __builtin_memcpy(kk + i, &k, sizeof k);
        }
        for (int i = nv; i < n; i++) {
            float px = ug_clamp_coord(xs[i] * f);
            int32_t ix = ug_floor_i(px);
            uu[i] = ug_fade(px - (float)ix);
            kk[i] = ix - ix0;
        }
        const ug_vf vamp = ug_vf1(amp);
        for (int i = 0; i < nv; i += UG_VW) {
            const int32_t *k = kk + i;
            ug_vf a = {lat[k[0]], lat[k[1]], lat[k[2]], lat[k[3]]};
            ug_vf b = {lat[k[0] + 1], lat[k[1] + 1], lat[k[2] + 1], lat[k[3] + 1]};
            ug_vf_store(out + i, ug_vf_load(out + i) + vamp * (a + (b - a) * ug_vf_load(uu + i)));
        }
        for (int i = nv; i < n; i++) {
            int32_t k = kk[i];
            out[i] += amp * ug_lerp(lat[k], lat[k + 1], uu[i]);
        }
    }
}

/* Gradient signs of a hash (see grad()), as lane vectors. */
static inline ug_vf vsign_x(ug_vu h) { return ug_vi_to_f((ug_vi)((h >> 30) & ug_vu1(2u))) - ug_vf1(1.0f); }
static inline ug_vf vsign_y(ug_vu h) { return ug_vi_to_f((ug_vi)((h >> 29) & ug_vu1(2u))) - ug_vf1(1.0f); }

void ug_noise_perlin_fbm_row(const ug_octaves *o, const float *xs, int n, float y, float *out,
                             ug_noise_row *r)
{
    for (int i = 0; i < n; i++)
        out[i] = 0.0f;
    const int cap = r->lat_cap;
    /* per lattice column k: gradient of row iy = (A, B/fy), of row iy+1 = (C, D/(fy-1)) */
    float *restrict la = r->lat, *restrict lb = la + cap, *restrict lc = lb + cap, *restrict ld = lc + cap;
    const ug_vu lane = {0u, 1u, 2u, 3u};
    float xmin, xmax;
    row_extremes(xs, n, &xmin, &xmax);
    for (int oc = 0; oc < o->count; oc++) {
        const float f = o->freq[oc], amp = o->amp[oc];
        const uint32_t seed = o->seed[oc];
        int32_t ix0;
        int m = row_range(xmin, xmax, f, cap, &ix0);
        if (m < 0) {
            for (int i = 0; i < n; i++)
                out[i] += amp * ug_noise_perlin(seed, xs[i] * f, y * f);
            continue;
        }
        float py = ug_clamp_coord(y * f);
        int32_t iy = ug_floor_i(py);
        float fy = py - (float)iy, v = ug_fade(fy);
        uint32_t r0 = ug_hash_row(seed, (uint32_t)iy), r1 = ug_hash_row(seed, (uint32_t)iy + 1u);
        const ug_vu vr0 = ug_vu1(r0), vr1 = ug_vu1(r1);
        const ug_vf vfy = ug_vf1(fy), vfy1 = ug_vf1(fy - 1.0f);
        for (int k = 0; k < m; k += UG_VW) {
            ug_vu xk = (ug_vu1((uint32_t)ix0 + (uint32_t)k) + lane) * ug_vu1(UG_HASH_PX);
            ug_vu h0 = vmix32(xk ^ vr0), h1 = vmix32(xk ^ vr1);
            ug_vf_store(la + k, vsign_x(h0));
            ug_vf_store(lb + k, vsign_y(h0) * vfy);
            ug_vf_store(lc + k, vsign_x(h1));
            ug_vf_store(ld + k, vsign_y(h1) * vfy1);
        }
        for (int i = 0; i < n; i++) {
            float px = ug_clamp_coord(xs[i] * f);
            int32_t ix = ug_floor_i(px);
            float fx = px - (float)ix, fx1 = fx - 1.0f, u = ug_fade(fx);
            int32_t k = ix - ix0;
            float c0 = ug_lerp(la[k] * fx + lb[k], lc[k] * fx + ld[k], v);
            float c1 = ug_lerp(la[k + 1] * fx1 + lb[k + 1], lc[k + 1] * fx1 + ld[k + 1], v);
            out[i] += amp * ug_lerp(c0, c1, u);
        }
    }
    for (int i = 0; i < n; i++)
        out[i] = ug_clampf(out[i], -1.0f, 1.0f);
}
