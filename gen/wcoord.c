/* wcoord.c - exact tile splits of world lattices (wcoord.h). */
#include <string.h>

#include "wcoord.h"

__extension__ typedef unsigned __int128 u128;

/* 2^-s as a double, 0 < s <= 1022 (built from its bits: exact, no libm). */
static double pow2_neg(int s)
{
    uint64_t bits = (uint64_t)(1023 - s) << 52;
    double d;
    memcpy(&d, &bits, sizeof d);
    return d;
}

void ug_wlat_init(ug_wlat *a, double tile, double f)
{
    a->f = f;
    a->p = tile * f;
    a->m = 0;
    a->e = 0;
    if (!(a->p >= 0x1p-64) || !(a->p <= 0x1p60)) { /* tiny, zero, NaN or beyond the limits */
        a->p = a->p >= 0x1p-64 ? a->p : 0.0;
        if (!(a->p <= 0x1p60))
            a->p = 0.0; /* rejected by validation; kept defined here */
        return;
    }
    uint64_t bits;
    memcpy(&bits, &a->p, sizeof bits);
    int ex = (int)((bits >> 52) & 0x7ffu); /* normal: p >= 2^-64 */
    a->m = (bits & ((1ull << 52) - 1u)) | (1ull << 52);
    a->e = ex - 1075;
}

/* |ip| is kept below 2^62 (validation guarantees it; saturating keeps the
 * arithmetic defined for any input). */
#define IP_MAX ((u128)1 << 62)

void ug_wlat_tile(const ug_wlat *a, int64_t t, int64_t *ip, double *fp)
{
    if (a->m == 0 || t == 0) {
        *ip = 0;
        *fp = 0.0;
        return;
    }
    const int neg = t < 0;
    const uint64_t at = neg ? (uint64_t)0 - (uint64_t)t : (uint64_t)t;
    u128 mag = (u128)at * (u128)a->m; /* < 2^64 * 2^53 */
    u128 q, r = 0;
    int s = -a->e;
    if (s <= 0) /* p is an integer (s >= -8 since p <= 2^60) */
        q = mag > (IP_MAX >> -s) ? IP_MAX : mag << -s;
    else if (s >= 120) {
        q = 0; /* mag < 2^117 <= 2^s */
        r = mag;
    } else {
        q = mag >> s;
        r = mag - (q << s);
    }
    if (q > IP_MAX)
        q = IP_MAX;
    double frac = s > 0 ? (double)r * pow2_neg(s) : 0.0;
    int64_t iq = (int64_t)(uint64_t)q;
    if (neg && r != 0) { /* -(q + r/2^s) = -(q + 1) + (1 - r/2^s) */
        iq = -iq - 1;
        frac = 1.0 - frac;
    } else if (neg) {
        iq = -iq;
    }
    if (frac >= 1.0) { /* rounded up to 1 */
        frac = 0.0;
        iq += 1;
    }
    *ip = iq;
    *fp = frac;
}

static inline void split_tile(const ug_wlat *a, int64_t t, ug_wlat_memo *memo, int64_t *ip, double *fp)
{
    if (memo && memo->valid && memo->t == t) {
        *ip = memo->ip;
        *fp = memo->fp;
        return;
    }
    ug_wlat_tile(a, t, ip, fp);
    if (memo) {
        memo->valid = 1;
        memo->t = t;
        memo->ip = *ip;
        memo->fp = *fp;
    }
}

void ug_wlat_coord_d(const ug_wlat *a, int64_t t, double local, double off, ug_wlat_memo *memo,
                     int64_t *cell, double *frac)
{
    int64_t ip;
    double fp;
    split_tile(a, t, memo, &ip, &fp);
    double v = fp + local * a->f + off;
    if (!(v > -0x1p52 && v < 0x1p52)) /* NaN or beyond the documented range */
        v = 0.0;
    int64_t k = (int64_t)v;
    k -= (int64_t)((double)k > v); /* floor */
    double fr = v - (double)k;     /* exact */
    if (fr >= 1.0) {
        fr = 0.0;
        k += 1;
    }
    *cell = ip + k;
    *frac = fr;
}

void ug_wlat_coord(const ug_wlat *a, int64_t t, double local, double off, ug_wlat_memo *memo,
                   int64_t *cell, float *frac)
{
    int64_t k;
    double fr;
    ug_wlat_coord_d(a, t, local, off, memo, &k, &fr);
    float f = (float)fr;
    if (f >= 1.0f) {
        f = 0.0f;
        k += 1;
    }
    *cell = k;
    *frac = f;
}
