/* noise.c - value, Perlin and Worley noise and their fractal sums (noise.h). */
#include <stdlib.h>
#include <string.h>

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

/* Gradient signs (+-1) of a lattice hash: bit 31 for x, bit 30 for y. */
static inline float sign_x(uint32_t h) { return (float)(int32_t)((h >> 30) & 2u) - 1.0f; }
static inline float sign_y(uint32_t h) { return (float)(int32_t)((h >> 29) & 2u) - 1.0f; }

/* Perlin noise, written per lattice column c: with the gradients g0 (row iy)
 * and g1 (row iy + 1) of the column, the y-interpolated dot product is the
 * linear function P * dx + Q of the x offset dx, where
 *   P = gx0 + (gx1 - gx0) * v,  Q = gy0 * fy + (gy1 * (fy - 1) - gy0 * fy) * v,
 * and noise = lerp(P0 * fx + Q0, P1 * (fx - 1) + Q1, u). (Exactly Perlin's
 * interpolation, in an order that lets a row share P and Q per column.) */
/* P and Q of one lattice column from its two gradient hashes. */
static inline void perlin_column(uint32_t h0, uint32_t h1, float fy, float fy1, float v, float *p, float *q)
{
    float gx0 = sign_x(h0), gx1 = sign_x(h1), gy0 = sign_y(h0) * fy, gy1 = sign_y(h1) * fy1;
    *p = gx0 + (gx1 - gx0) * v;
    *q = gy0 + (gy1 - gy0) * v;
}

float ug_noise_perlin(uint32_t seed, float x, float y)
{
    x = ug_clamp_coord(x);
    y = ug_clamp_coord(y);
    int32_t ix = ug_floor_i(x), iy = ug_floor_i(y);
    float fx = x - (float)ix, fy = y - (float)iy;
    float u = ug_fade(fx), v = ug_fade(fy), fy1 = fy - 1.0f;
    uint32_t r0 = ug_hash_row(seed, (uint32_t)iy), r1 = ug_hash_row(seed, (uint32_t)iy + 1u);
    float p0, q0, p1, q1;
    perlin_column(ug_hash_cell(r0, (uint32_t)ix), ug_hash_cell(r1, (uint32_t)ix), fy, fy1, v, &p0, &q0);
    perlin_column(ug_hash_cell(r0, (uint32_t)ix + 1u), ug_hash_cell(r1, (uint32_t)ix + 1u), fy, fy1, v, &p1, &q1);
    return ug_lerp(p0 * fx + q0, p1 * (fx - 1.0f) + q1, u);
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

static inline float absf(float x) { return __builtin_fabsf(x); } /* exact; clears the sign bit */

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

/* Vector forms of ug_mix32 / ug_hash_cell / lattice() / sign_x / sign_y. */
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
static inline ug_vf vsign_x(ug_vu h) { return ug_vi_to_f((ug_vi)((h >> 30) & ug_vu1(2u))) - ug_vf1(1.0f); }
static inline ug_vf vsign_y(ug_vu h) { return ug_vi_to_f((ug_vi)((h >> 29) & ug_vu1(2u))) - ug_vf1(1.0f); }

int ug_noise_plan_init(ug_noise_plan *p, const ug_octaves *o, const float *xs, int n)
{
    memset(p, 0, sizeof *p);
    p->n = n;
    p->count = o->count;
    p->xs = xs;
    size_t cells = (size_t)o->count * (size_t)n + UG_VW;
    p->k = malloc(cells * sizeof *p->k);
    p->u = malloc(cells * sizeof *p->u);
    p->fx = malloc(cells * sizeof *p->fx);
    if (!p->k || !p->u || !p->fx) {
        ug_noise_plan_free(p);
        return -1;
    }
    float xmin = xs[0], xmax = xs[0];
    for (int i = 1; i < n; i++) {
        xmin = xs[i] < xmin ? xs[i] : xmin;
        xmax = xs[i] > xmax ? xs[i] : xmax;
    }
    const int cap = 4 * n + 64; /* denser lattices are evaluated pointwise */
    p->lat_need = UG_VW;
    const int nv = n / UG_VW * UG_VW;
    for (int oc = 0; oc < o->count; oc++) {
        const float f = o->freq[oc];
        p->oct[oc].freq = f;
        p->oct[oc].amp = o->amp[oc];
        p->oct[oc].seed = o->seed[oc];
        int32_t a = ug_floor_i(ug_clamp_coord(xmin * f)), b = ug_floor_i(ug_clamp_coord(xmax * f));
        int64_t m = ((int64_t)b - a + 2 + UG_VW - 1) / UG_VW * UG_VW; /* whole vectors */
        p->oct[oc].ix0 = a;
        p->oct[oc].m = m > cap ? -1 : (int)m;
        if (m <= cap && m > p->lat_need)
            p->lat_need = (int)m;
        int32_t *kk = p->k + (size_t)oc * (size_t)n;
        float *uu = p->u + (size_t)oc * (size_t)n, *ff = p->fx + (size_t)oc * (size_t)n;
        const ug_vf vf = ug_vf1(f);
        const ug_vi va = (ug_vi){a, a, a, a};
        for (int i = 0; i < nv; i += UG_VW) {
            ug_vf px = ug_vclamp_coord(ug_vf_load(xs + i) * vf);
            ug_vi ix = ug_vfloor_i(px);
            ug_vf fx = px - ug_vi_to_f(ix);
            ug_vf_store(ff + i, fx);
            ug_vf_store(uu + i, ug_vfade(fx));
            ug_vi k = ix - va;
            memcpy(kk + i, &k, sizeof k);
        }
        for (int i = nv; i < n; i++) {
            float px = ug_clamp_coord(xs[i] * f);
            int32_t ix = ug_floor_i(px);
            ff[i] = px - (float)ix;
            uu[i] = ug_fade(ff[i]);
            kk[i] = ix - a;
        }
    }
    return 0;
}

void ug_noise_plan_free(ug_noise_plan *p)
{
    free(p->k);
    free(p->u);
    free(p->fx);
    p->k = NULL;
    p->u = NULL;
    p->fx = NULL;
}

int ug_noise_cache_init(ug_noise_cache *c, const ug_noise_plan *p)
{
    memset(c, 0, sizeof *c);
    size_t total = 0;
    for (int oc = 0; oc < p->count; oc++)
        total += p->oct[oc].m > 0 ? 2 * (size_t)p->oct[oc].m : 0;
    c->mem = malloc((total ? total : 1) * sizeof *c->mem);
    if (!c->mem)
        return -1;
    float *at = c->mem;
    for (int oc = 0; oc < p->count; oc++)
        if (p->oct[oc].m > 0) {
            c->row[oc][0] = at;
            c->row[oc][1] = at + p->oct[oc].m;
            at += 2 * (size_t)p->oct[oc].m;
        }
    return 0;
}

void ug_noise_cache_free(ug_noise_cache *c)
{
    free(c->mem);
    memset(c, 0, sizeof *c);
}

/* Hashed lattice values of lattice row iy (before the y interpolation). */
static void value_lattice_row(const ug_noise_plan *p, int oc, int32_t iy, float *restrict out)
{
    const int32_t ix0 = p->oct[oc].ix0;
    const ug_vu vr = ug_vu1(ug_hash_row(p->oct[oc].seed, (uint32_t)iy));
    const ug_vu lane = {0u, 1u, 2u, 3u};
    for (int k = 0; k < p->oct[oc].m; k += UG_VW) {
        ug_vu xk = (ug_vu1((uint32_t)ix0 + (uint32_t)k) + lane) * ug_vu1(UG_HASH_PX);
        ug_vf_store(out + k, vlattice(vmix32(xk ^ vr)));
    }
}

/* Lattice values of octave oc for the row at y, interpolated along y. With a
 * cache, the hashed lattice rows iy and iy + 1 of the previous call are
 * reused (same values: the output does not change). */
static void value_lattice(const ug_noise_plan *p, int oc, float y, float *restrict lat, ug_noise_cache *c)
{
    const float f = p->oct[oc].freq;
    float py = ug_clamp_coord(y * f);
    int32_t iy = ug_floor_i(py);
    float v = ug_fade(py - (float)iy);
    const ug_vf vv = ug_vf1(v);
    const int m = p->oct[oc].m;
    if (!c) {
        const uint32_t seed = p->oct[oc].seed;
        const int32_t ix0 = p->oct[oc].ix0;
        const ug_vu vr0 = ug_vu1(ug_hash_row(seed, (uint32_t)iy)), vr1 = ug_vu1(ug_hash_row(seed, (uint32_t)iy + 1u));
        const ug_vu lane = {0u, 1u, 2u, 3u};
        for (int k = 0; k < m; k += UG_VW) {
            ug_vu xk = (ug_vu1((uint32_t)ix0 + (uint32_t)k) + lane) * ug_vu1(UG_HASH_PX);
            ug_vf a = vlattice(vmix32(xk ^ vr0)), b = vlattice(vmix32(xk ^ vr1));
            ug_vf_store(lat + k, a + (b - a) * vv);
        }
        return;
    }
    if (!c->valid[oc] || (iy != c->iy[oc] && iy != c->iy[oc] + 1)) {
        value_lattice_row(p, oc, iy, c->row[oc][0]);
        value_lattice_row(p, oc, (int32_t)((uint32_t)iy + 1u), c->row[oc][1]);
    } else if (iy == c->iy[oc] + 1) {
        float *t = c->row[oc][0];
        c->row[oc][0] = c->row[oc][1];
        c->row[oc][1] = t;
        value_lattice_row(p, oc, (int32_t)((uint32_t)iy + 1u), c->row[oc][1]);
    }
    c->valid[oc] = 1;
    c->iy[oc] = iy;
    const float *restrict r0 = c->row[oc][0], *restrict r1 = c->row[oc][1];
    for (int k = 0; k < m; k += UG_VW) {
        ug_vf a = ug_vf_load(r0 + k), b = ug_vf_load(r1 + k);
        ug_vf_store(lat + k, a + (b - a) * vv);
    }
}

void ug_noise_value_plan_octave(const ug_noise_plan *p, int oc, float y, const int32_t *idx, int cnt,
                                float *restrict acc, float *restrict lat, ug_noise_cache *cache)
{
    const float amp = p->oct[oc].amp, f = p->oct[oc].freq;
    const int n = p->n;
    if (p->oct[oc].m < 0) { /* lattice denser than the scratch: pointwise */
        for (int j = 0; j < cnt; j++) {
            int i = idx ? idx[j] : j;
            acc[j] += amp * ug_noise_value(p->oct[oc].seed, p->xs[i] * f, y * f);
        }
        return;
    }
    value_lattice(p, oc, y, lat, cache);
    const int32_t *restrict kk = p->k + (size_t)oc * (size_t)n;
    const float *restrict uu = p->u + (size_t)oc * (size_t)n;
    if (idx) {
        for (int j = 0; j < cnt; j++) {
            int i = idx[j];
            int32_t k = kk[i];
            acc[j] += amp * ug_lerp(lat[k], lat[k + 1], uu[i]);
        }
        return;
    }
    const int nv = cnt / UG_VW * UG_VW;
    const ug_vf vamp = ug_vf1(amp);
    for (int i = 0; i < nv; i += UG_VW) {
        const int32_t *k = kk + i;
        ug_vf a = {lat[k[0]], lat[k[1]], lat[k[2]], lat[k[3]]};
        ug_vf b = {lat[k[0] + 1], lat[k[1] + 1], lat[k[2] + 1], lat[k[3] + 1]};
        ug_vf_store(acc + i, ug_vf_load(acc + i) + vamp * (a + (b - a) * ug_vf_load(uu + i)));
    }
    for (int i = nv; i < cnt; i++) {
        int32_t k = kk[i];
        acc[i] += amp * ug_lerp(lat[k], lat[k + 1], uu[i]);
    }
}

void ug_noise_value_plan_row(const ug_noise_plan *p, float y, float *out, float *lat, ug_noise_cache *cache)
{
    for (int i = 0; i < p->n; i++)
        out[i] = 0.0f;
    for (int oc = 0; oc < p->count; oc++)
        ug_noise_value_plan_octave(p, oc, y, NULL, p->n, out, lat, cache);
}

void ug_noise_perlin_plan_row(const ug_noise_plan *p, float y, float *out, float *lat)
{
    const int n = p->n;
    for (int i = 0; i < n; i++)
        out[i] = 0.0f;
    float *restrict lp = lat, *restrict lq = lat + p->lat_need;
    const ug_vu lane = {0u, 1u, 2u, 3u};
    for (int oc = 0; oc < p->count; oc++) {
        const float f = p->oct[oc].freq, amp = p->oct[oc].amp;
        const uint32_t seed = p->oct[oc].seed;
        if (p->oct[oc].m < 0) {
            for (int i = 0; i < n; i++)
                out[i] += amp * ug_noise_perlin(seed, p->xs[i] * f, y * f);
            continue;
        }
        const int32_t ix0 = p->oct[oc].ix0;
        float py = ug_clamp_coord(y * f);
        int32_t iy = ug_floor_i(py);
        float fy = py - (float)iy, v = ug_fade(fy);
        const ug_vu vr0 = ug_vu1(ug_hash_row(seed, (uint32_t)iy)), vr1 = ug_vu1(ug_hash_row(seed, (uint32_t)iy + 1u));
        const ug_vf vv = ug_vf1(v), vfy = ug_vf1(fy), vfy1 = ug_vf1(fy - 1.0f);
        for (int k = 0; k < p->oct[oc].m; k += UG_VW) {
            ug_vu xk = (ug_vu1((uint32_t)ix0 + (uint32_t)k) + lane) * ug_vu1(UG_HASH_PX);
            ug_vu h0 = vmix32(xk ^ vr0), h1 = vmix32(xk ^ vr1);
            ug_vf gx0 = vsign_x(h0), gx1 = vsign_x(h1), gy0 = vsign_y(h0) * vfy, gy1 = vsign_y(h1) * vfy1;
            ug_vf_store(lp + k, gx0 + (gx1 - gx0) * vv);
            ug_vf_store(lq + k, gy0 + (gy1 - gy0) * vv);
        }
        const int32_t *restrict kk = p->k + (size_t)oc * (size_t)n;
        const float *restrict uu = p->u + (size_t)oc * (size_t)n, *restrict ff = p->fx + (size_t)oc * (size_t)n;
        for (int i = 0; i < n; i++) {
            int32_t k = kk[i];
            float fx = ff[i];
            out[i] += amp * ug_lerp(lp[k] * fx + lq[k], lp[k + 1] * (fx - 1.0f) + lq[k + 1], uu[i]);
        }
    }
    for (int i = 0; i < n; i++)
        out[i] = ug_clampf(out[i], -1.0f, 1.0f);
}

void ug_noise_worley_row(uint32_t seed, const float *xs, float y, int cnt, float *out)
{
    const int nv = cnt / UG_VW * UG_VW;
    const ug_vi absmask = {0x7fffffff, 0x7fffffff, 0x7fffffff, 0x7fffffff};
    const ug_vu vseed = ug_vu1(seed), lo16 = ug_vu1(0xffffu);
    for (int j = 0; j < nv; j += UG_VW) {
        ug_vf x = ug_vf_load(xs + j), vy = ug_vf1(y);
        ug_vf qx = ug_vclamp_coord(ug_vf1(0.8f) * x - ug_vf1(0.6f) * vy);
        ug_vf qy = ug_vclamp_coord(ug_vf1(0.6f) * x + ug_vf1(0.8f) * vy);
        ug_vi ix = ug_vfloor_i(qx), iy = ug_vfloor_i(qy);
        ug_vf fx = qx - ug_vi_to_f(ix), fy = qy - ug_vi_to_f(iy);
        ug_vf best = ug_vf1(4.0f);
        for (int32_t dy = -1; dy <= 1; dy++) {
            ug_vu row = ((ug_vu)iy + ug_vu1((uint32_t)dy)) * ug_vu1(UG_HASH_PY) ^ vseed;
            for (int32_t dx = -1; dx <= 1; dx++) {
                ug_vu h = vmix32(((ug_vu)ix + ug_vu1((uint32_t)dx)) * ug_vu1(UG_HASH_PX) ^ row);
                ug_vf px = ug_vf1((float)dx) + ug_vi_to_f((ug_vi)(h & lo16)) * ug_vf1(0x1p-16f);
                ug_vf py = ug_vf1((float)dy) + ug_vi_to_f((ug_vi)(h >> 16)) * ug_vf1(0x1p-16f);
                ug_vf d = (ug_vf)((ug_vi)(fx - px) & absmask) + (ug_vf)((ug_vi)(fy - py) & absmask);
                best = ug_vsel((ug_vi)(d < best), d, best);
            }
        }
        ug_vf_store(out + j, best);
        /* lanes where a cell two away could be nearer: the scalar function */
        for (int l = 0; l < UG_VW; l++) {
            float f0 = fx[l], f1 = fy[l];
            float ring = 1.0f + f0;
            ring = 2.0f - f0 < ring ? 2.0f - f0 : ring;
            ring = 1.0f + f1 < ring ? 1.0f + f1 : ring;
            ring = 2.0f - f1 < ring ? 2.0f - f1 : ring;
            if (best[l] > ring)
                out[j + l] = ug_noise_worley(seed, xs[j + l], y);
        }
    }
    for (int j = nv; j < cnt; j++)
        out[j] = ug_noise_worley(seed, xs[j], y);
}
