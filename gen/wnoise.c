/* wnoise.c - noise on world lattices (wnoise.h). The arithmetic of every
 * value is that of noise.c, from a lattice cell and a fraction. */
#include <stdlib.h>
#include <string.h>

#include "fmath.h"
#include "rng.h"
#include "wnoise.h"

__extension__ typedef __int128 i128;

/* Lattice value in [-1, 1) (noise.c). */
static inline float lattice(uint32_t h) { return (float)(int32_t)(h >> 8) * 0x1p-23f - 1.0f; }
static inline float sign_x(uint32_t h) { return (float)(int32_t)((h >> 30) & 2u) - 1.0f; }
static inline float sign_y(uint32_t h) { return (float)(int32_t)((h >> 29) & 2u) - 1.0f; }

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

/* ------------------------------------------------------------ lines */

int ug_wline_init(ug_wline *l, const ug_octaves *o, double tile, const int64_t *t, const double *local, int n)
{
    memset(l, 0, sizeof *l);
    l->n = n;
    l->count = o->count;
    size_t cells = (size_t)o->count * (size_t)n + UG_VW;
    l->k = malloc(cells * sizeof *l->k);
    l->ix = malloc(cells * sizeof *l->ix);
    l->u = malloc(cells * sizeof *l->u);
    l->fx = malloc(cells * sizeof *l->fx);
    int64_t *cell = malloc(((size_t)n + 1) * sizeof *cell);
    if (!l->k || !l->ix || !l->u || !l->fx || !cell) {
        free(cell);
        ug_wline_free(l);
        return -1;
    }
    const int64_t cap = 4 * (int64_t)n + 64; /* denser lattices are evaluated pointwise */
    l->lat_need = UG_VW;
    for (int oc = 0; oc < o->count; oc++) {
        l->oct[oc].amp = o->amp[oc];
        l->oct[oc].seed = o->seed[oc];
        ug_wlat_init(&l->oct[oc].lat, tile, (double)o->freq[oc]);
        ug_wlat_memo memo = {0};
        size_t base = (size_t)oc * (size_t)n;
        int64_t lo = 0, hi = 0;
        for (int i = 0; i < n; i++) {
            float f;
            ug_wlat_coord(&l->oct[oc].lat, t[i], local[i], 0.0, &memo, &cell[i], &f);
            l->ix[base + (size_t)i] = (uint32_t)(uint64_t)cell[i];
            l->fx[base + (size_t)i] = f;
            l->u[base + (size_t)i] = ug_fade(f);
            lo = (i == 0 || cell[i] < lo) ? cell[i] : lo;
            hi = (i == 0 || cell[i] > hi) ? cell[i] : hi;
        }
        int64_t span = hi - lo;
        l->oct[oc].ix0 = (uint32_t)(uint64_t)lo;
        if (span >= 0 && span <= cap) {
            int m = (int)((span + 2 + UG_VW - 1) / UG_VW * UG_VW);
            l->oct[oc].m = m;
            l->lat_need = m > l->lat_need ? m : l->lat_need;
            for (int i = 0; i < n; i++)
                l->k[base + (size_t)i] = (int32_t)(cell[i] - lo);
        } else {
            l->oct[oc].m = -1;
            for (int i = 0; i < n; i++)
                l->k[base + (size_t)i] = 0;
        }
    }
    free(cell);
    return 0;
}

void ug_wline_free(ug_wline *l)
{
    free(l->k);
    free(l->ix);
    free(l->u);
    free(l->fx);
    l->k = NULL;
    l->ix = NULL;
    l->u = l->fx = NULL;
}

void ug_wline_row(const ug_wline *l, int64_t t, double local, ug_wrow *r)
{
    for (int oc = 0; oc < l->count; oc++) {
        int64_t cell;
        float f;
        ug_wlat_coord(&l->oct[oc].lat, t, local, 0.0, NULL, &cell, &f);
        r->iy[oc] = (uint32_t)(uint64_t)cell;
        r->fy[oc] = f;
        r->v[oc] = ug_fade(f);
    }
}

int ug_wcache_init(ug_wcache *c, const ug_wline *l)
{
    memset(c, 0, sizeof *c);
    size_t total = 0;
    for (int oc = 0; oc < l->count; oc++)
        total += l->oct[oc].m > 0 ? 2 * (size_t)l->oct[oc].m : 0;
    c->mem = malloc((total ? total : 1) * sizeof *c->mem);
    if (!c->mem)
        return -1;
    float *at = c->mem;
    for (int oc = 0; oc < l->count; oc++)
        if (l->oct[oc].m > 0) {
            c->row[oc][0] = at;
            c->row[oc][1] = at + l->oct[oc].m;
            at += 2 * (size_t)l->oct[oc].m;
        }
    return 0;
}

void ug_wcache_free(ug_wcache *c)
{
    free(c->mem);
    memset(c, 0, sizeof *c);
}

/* ------------------------------------------------------------ value */

static inline float value_point(uint32_t seed, uint32_t ix, uint32_t iy, float u, float v)
{
    uint32_t r0 = ug_hash_row(seed, iy), r1 = ug_hash_row(seed, iy + 1u);
    float c0 = ug_lerp(lattice(ug_hash_cell(r0, ix)), lattice(ug_hash_cell(r1, ix)), v);
    float c1 = ug_lerp(lattice(ug_hash_cell(r0, ix + 1u)), lattice(ug_hash_cell(r1, ix + 1u)), v);
    return ug_lerp(c0, c1, u);
}

/* Hashed lattice values of lattice row iy over the line's columns. */
static void value_lattice_row(const ug_wline *l, int oc, uint32_t iy, float *restrict out)
{
    const uint32_t ix0 = l->oct[oc].ix0;
    const ug_vu vr = ug_vu1(ug_hash_row(l->oct[oc].seed, iy));
    const ug_vu lane = {0u, 1u, 2u, 3u};
    for (int k = 0; k < l->oct[oc].m; k += UG_VW) {
        ug_vu xk = (ug_vu1(ix0 + (uint32_t)k) + lane) * ug_vu1(UG_HASH_PX);
        ug_vf_store(out + k, vlattice(vmix32(xk ^ vr)));
    }
}

/* lat[k] = the lattice values of column ix0 + k interpolated along y. */
static void value_lattice(const ug_wline *l, int oc, const ug_wrow *r, float *restrict lat, ug_wcache *c)
{
    const uint32_t iy = r->iy[oc];
    const ug_vf vv = ug_vf1(r->v[oc]);
    const int m = l->oct[oc].m;
    if (!c) {
        const uint32_t seed = l->oct[oc].seed, ix0 = l->oct[oc].ix0;
        const ug_vu vr0 = ug_vu1(ug_hash_row(seed, iy)), vr1 = ug_vu1(ug_hash_row(seed, iy + 1u));
        const ug_vu lane = {0u, 1u, 2u, 3u};
        for (int k = 0; k < m; k += UG_VW) {
            ug_vu xk = (ug_vu1(ix0 + (uint32_t)k) + lane) * ug_vu1(UG_HASH_PX);
            ug_vf a = vlattice(vmix32(xk ^ vr0)), b = vlattice(vmix32(xk ^ vr1));
            ug_vf_store(lat + k, a + (b - a) * vv);
        }
        return;
    }
    if (!c->valid[oc] || (iy != c->iy[oc] && iy != c->iy[oc] + 1u)) {
        value_lattice_row(l, oc, iy, c->row[oc][0]);
        value_lattice_row(l, oc, iy + 1u, c->row[oc][1]);
    } else if (iy == c->iy[oc] + 1u) {
        float *tmp = c->row[oc][0];
        c->row[oc][0] = c->row[oc][1];
        c->row[oc][1] = tmp;
        value_lattice_row(l, oc, iy + 1u, c->row[oc][1]);
    }
    c->valid[oc] = 1;
    c->iy[oc] = iy;
    const float *restrict r0 = c->row[oc][0], *restrict r1 = c->row[oc][1];
    for (int k = 0; k < m; k += UG_VW) {
        ug_vf a = ug_vf_load(r0 + k), b = ug_vf_load(r1 + k);
        ug_vf_store(lat + k, a + (b - a) * vv);
    }
}

void ug_wvalue_octave(const ug_wline *l, int oc, const ug_wrow *r, const int32_t *idx, int cnt,
                      float *restrict acc, float *restrict lat, ug_wcache *cache)
{
    const float amp = l->oct[oc].amp;
    const size_t base = (size_t)oc * (size_t)l->n;
    const float *restrict uu = l->u + base;
    if (l->oct[oc].m < 0) {
        const uint32_t seed = l->oct[oc].seed, iy = r->iy[oc];
        const float v = r->v[oc];
        const uint32_t *restrict ix = l->ix + base;
        for (int j = 0; j < cnt; j++) {
            int i = idx ? idx[j] : j;
            acc[j] += amp * value_point(seed, ix[i], iy, uu[i], v);
        }
        return;
    }
    value_lattice(l, oc, r, lat, cache);
    const int32_t *restrict kk = l->k + base;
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

void ug_wvalue_row(const ug_wline *l, const ug_wrow *r, float *out, float *lat, ug_wcache *cache)
{
    for (int i = 0; i < l->n; i++)
        out[i] = 0.0f;
    for (int oc = 0; oc < l->count; oc++)
        ug_wvalue_octave(l, oc, r, NULL, l->n, out, lat, cache);
}

/* ------------------------------------------------------------ Perlin */

static inline void perlin_column(uint32_t h0, uint32_t h1, float fy, float fy1, float v, float *p, float *q)
{
    float gx0 = sign_x(h0), gx1 = sign_x(h1), gy0 = sign_y(h0) * fy, gy1 = sign_y(h1) * fy1;
    *p = gx0 + (gx1 - gx0) * v;
    *q = gy0 + (gy1 - gy0) * v;
}

static inline float perlin_point(uint32_t seed, uint32_t ix, uint32_t iy, float fx, float fy, float u, float v)
{
    uint32_t r0 = ug_hash_row(seed, iy), r1 = ug_hash_row(seed, iy + 1u);
    float fy1 = fy - 1.0f, p0, q0, p1, q1;
    perlin_column(ug_hash_cell(r0, ix), ug_hash_cell(r1, ix), fy, fy1, v, &p0, &q0);
    perlin_column(ug_hash_cell(r0, ix + 1u), ug_hash_cell(r1, ix + 1u), fy, fy1, v, &p1, &q1);
    return ug_lerp(p0 * fx + q0, p1 * (fx - 1.0f) + q1, u);
}

void ug_wperlin_row(const ug_wline *l, const ug_wrow *r, float *out, float *lat)
{
    const int n = l->n;
    for (int i = 0; i < n; i++)
        out[i] = 0.0f;
    float *restrict lp = lat, *restrict lq = lat + l->lat_need;
    const ug_vu lane = {0u, 1u, 2u, 3u};
    for (int oc = 0; oc < l->count; oc++) {
        const float amp = l->oct[oc].amp, fy = r->fy[oc], v = r->v[oc];
        const uint32_t seed = l->oct[oc].seed, iy = r->iy[oc];
        const size_t base = (size_t)oc * (size_t)n;
        const float *restrict uu = l->u + base, *restrict ff = l->fx + base;
        if (l->oct[oc].m < 0) {
            const uint32_t *restrict ix = l->ix + base;
            for (int i = 0; i < n; i++)
                out[i] += amp * perlin_point(seed, ix[i], iy, ff[i], fy, uu[i], v);
            continue;
        }
        const uint32_t ix0 = l->oct[oc].ix0;
        const ug_vu vr0 = ug_vu1(ug_hash_row(seed, iy)), vr1 = ug_vu1(ug_hash_row(seed, iy + 1u));
        const ug_vf vv = ug_vf1(v), vfy = ug_vf1(fy), vfy1 = ug_vf1(fy - 1.0f);
        for (int k = 0; k < l->oct[oc].m; k += UG_VW) {
            ug_vu xk = (ug_vu1(ix0 + (uint32_t)k) + lane) * ug_vu1(UG_HASH_PX);
            ug_vu h0 = vmix32(xk ^ vr0), h1 = vmix32(xk ^ vr1);
            ug_vf gx0 = vsign_x(h0), gx1 = vsign_x(h1), gy0 = vsign_y(h0) * vfy, gy1 = vsign_y(h1) * vfy1;
            ug_vf_store(lp + k, gx0 + (gx1 - gx0) * vv);
            ug_vf_store(lq + k, gy0 + (gy1 - gy0) * vv);
        }
        const int32_t *restrict kk = l->k + base;
        for (int i = 0; i < n; i++) {
            int32_t k = kk[i];
            float fx = ff[i];
            out[i] += amp * ug_lerp(lp[k] * fx + lq[k], lp[k + 1] * (fx - 1.0f) + lq[k + 1], uu[i]);
        }
    }
    for (int i = 0; i < n; i++)
        out[i] = ug_clampf(out[i], -1.0f, 1.0f);
}

/* ------------------------------------------------------------ Worley */

static inline float absf(float x) { return __builtin_fabsf(x); }

static inline float cell_dist(uint32_t seed, uint32_t ix, uint32_t iy, int32_t dx, int32_t dy, float fx, float fy)
{
    uint32_t h = ug_hash2(seed, ix + (uint32_t)dx, iy + (uint32_t)dy);
    float px = (float)dx + (float)(int32_t)(h & 0xffffu) * 0x1p-16f;
    float py = (float)dy + (float)(int32_t)(h >> 16) * 0x1p-16f;
    return absf(fx - px) + absf(fy - py);
}

float ug_wworley_cell(uint32_t seed, uint32_t ix, uint32_t iy, float fx, float fy)
{
    float best = 4.0f;
    for (int32_t dy = -1; dy <= 1; dy++)
        for (int32_t dx = -1; dx <= 1; dx++) {
            float d = cell_dist(seed, ix, iy, dx, dy, fx, fy);
            best = d < best ? d : best;
        }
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

int ug_wworley_init(ug_wworley *w, uint32_t seed, double tile, double f, const int64_t *t,
                    const double *local, int n)
{
    memset(w, 0, sizeof *w);
    w->n = n;
    w->seed = seed;
    ug_wlat_init(&w->lat, tile, f);
    w->fx = malloc(((size_t)n + 1) * sizeof *w->fx);
    w->ax = malloc(((size_t)n + 1) * sizeof *w->ax);
    w->ay = malloc(((size_t)n + 1) * sizeof *w->ay);
    w->rx = malloc((size_t)n + 1);
    w->ry = malloc((size_t)n + 1);
    int64_t *cell = malloc(((size_t)n + 1) * sizeof *cell);
    if (!w->fx || !w->ax || !w->ay || !w->rx || !w->ry || !cell) {
        free(cell);
        ug_wworley_free(w);
        return -1;
    }
    ug_wlat_memo memo = {0};
    int64_t lo = 0;
    for (int i = 0; i < n; i++) {
        ug_wlat_coord(&w->lat, t[i], local[i], 0.0, &memo, &cell[i], &w->fx[i]);
        lo = (i == 0 || cell[i] < lo) ? cell[i] : lo;
    }
    w->cx0 = lo;
    for (int i = 0; i < n; i++) {
        uint64_t dx = (uint64_t)(cell[i] - lo); /* < 2^31 within the limits */
        w->ax[i] = (uint32_t)(4u * dx / 5u);
        w->rx[i] = (uint8_t)(4u * dx % 5u);
        w->ay[i] = (uint32_t)(3u * dx / 5u);
        w->ry[i] = (uint8_t)(3u * dx % 5u);
    }
    free(cell);
    return 0;
}

void ug_wworley_free(ug_wworley *w)
{
    free(w->fx);
    free(w->ax);
    free(w->ay);
    free(w->rx);
    free(w->ry);
    w->fx = NULL;
    w->ax = w->ay = NULL;
    w->rx = w->ry = NULL;
}

/* floor(b / 5) (wrapped to 32 bits) and b mod 5. */
static void div5(i128 b, uint32_t *q, int *r)
{
    i128 qq = b / 5, rr = b % 5;
    if (rr < 0) {
        qq -= 1;
        rr += 5;
    }
    *q = (uint32_t)(uint64_t)(qq & (i128)0xffffffff);
    *r = (int)rr;
}

void ug_wworley_row_init(const ug_wworley *w, int64_t t, double local, ug_wworley_row *r)
{
    int64_t cy;
    ug_wlat_coord(&w->lat, t, local, 0.0, NULL, &cy, &r->fy);
    div5((i128)4 * w->cx0 - (i128)3 * cy, &r->qx0, &r->rx0);
    div5((i128)3 * w->cx0 + (i128)4 * cy, &r->qy0, &r->ry0);
}

void ug_wworley_eval(const ug_wworley *w, const ug_wworley_row *r, const int32_t *idx, int cnt, float *out)
{
    const float fy = r->fy, fy3 = 3.0f * fy, fy4 = 4.0f * fy;
    for (int j = 0; j < cnt; j++) {
        int i = idx ? idx[j] : j;
        const float fx = w->fx[i];
        /* q.x = (4 p.x - 3 p.y) / 5 = qx0 + ax + (rx0 + rx + 4 fx - 3 fy) / 5 */
        int wx = r->rx0 + w->rx[i];
        uint32_t cx = r->qx0 + w->ax[i];
        if (wx >= 5) {
            wx -= 5;
            cx += 1u;
        }
        float tx = ((float)wx + 4.0f * fx - fy3) / 5.0f; /* (-0.6, 1.6) */
        int32_t kx = ug_floor_i(tx);
        float qx = tx - (float)kx;
        if (qx >= 1.0f) {
            qx = 0.0f;
            kx += 1;
        }
        /* q.y = (3 p.x + 4 p.y) / 5 = qy0 + ay + (ry0 + ry + 3 fx + 4 fy) / 5 */
        int wy = r->ry0 + w->ry[i];
        uint32_t cy = r->qy0 + w->ay[i];
        if (wy >= 5) {
            wy -= 5;
            cy += 1u;
        }
        float ty = ((float)wy + 3.0f * fx + fy4) / 5.0f; /* [0, 2.2) */
        int32_t ky = ug_floor_i(ty);
        float qy = ty - (float)ky;
        if (qy >= 1.0f) {
            qy = 0.0f;
            ky += 1;
        }
        out[j] = ug_wworley_cell(w->seed, cx + (uint32_t)kx, cy + (uint32_t)ky, qx, qy);
    }
}
