/* wcoord.h - world coordinates without large floats (internal to
 * understory_gen; docs/generation.md, "Precision far from the origin").
 *
 * A position along one world axis is a pair (t, local): t the signed level-0
 * tile index (int64), local the offset in metres inside that tile (double,
 * [0, T) for the positions the world uses; T the level-0 tile side). The
 * metre value t * T + local is never formed in floating point where it feeds
 * a lattice.
 *
 * A lattice of frequency f (lattice units per metre: noise octaves, the scene
 * map's texels, the trees' spacing cells) has p = fl64(T * f) units per tile
 * (exact when T and f are float32 values: their product has at most 48
 * significant bits). The coordinate of (t, local) is
 *
 *     t * p + local * f + off
 *
 * where t * p is split exactly into an integer and a fraction (a 128-bit
 * product of t and the 53-bit mantissa of p), and only the fraction plus
 * local * f + off (a small double) is rounded. So the integer lattice cell is
 * exact and the fraction has the same precision at tile 10^6 as at tile 0.
 *
 * Limits (ug_world_validate checks them for every lattice of a recipe):
 * |t| <= 2^40 and p <= 2^22 (UG_WORLD_MAX_LATTICE), so every cell index is
 * below 2^62 in magnitude; local * f + off must stay below 2^52. A p below
 * 2^-64 is treated as 0 (the lattice does not move between tiles).
 * Everything is integer arithmetic or IEEE double with round to nearest, in a
 * fixed order: deterministic on every machine.
 */
#ifndef UG_WCOORD_H
#define UG_WCOORD_H

#include <stdint.h>

typedef struct ug_wlat {
    double f;   /* lattice units per metre */
    double p;   /* lattice units per level-0 tile, fl64(T * f) */
    uint64_t m; /* p = m * 2^e exactly (m < 2^53), m = 0 for p = 0 */
    int e;
} ug_wlat;

/* The last tile split, reused while t repeats (changes speed only). */
typedef struct ug_wlat_memo {
    int valid;
    int64_t t, ip;
    double fp;
} ug_wlat_memo;

void ug_wlat_init(ug_wlat *a, double tile, double f);
/* t * p = ip + fp exactly split: ip = floor(t * p), fp in [0, 1) (the
 * fraction rounded to double; a fraction that rounds to 1 carries into ip). */
void ug_wlat_tile(const ug_wlat *a, int64_t t, int64_t *ip, double *fp);
/* The lattice coordinate of (t, local) + off: *cell = its floor, *frac the
 * rest rounded to float, in [0, 1) (a rest that rounds to 1 carries into
 * the cell). memo: NULL or a memo used with this lattice only. */
void ug_wlat_coord(const ug_wlat *a, int64_t t, double local, double off, ug_wlat_memo *memo,
                   int64_t *cell, float *frac);
/* The same with the rest kept as a double in [0, 1). */
void ug_wlat_coord_d(const ug_wlat *a, int64_t t, double local, double off, ug_wlat_memo *memo,
                     int64_t *cell, double *frac);

/* floor(a / b) and the remainder in [0, b) for b > 0. */
static inline int64_t ug_floor_div64(int64_t a, int64_t b)
{
    int64_t q = a / b;
    return q - (int64_t)((a % b) < 0);
}
static inline int64_t ug_mod64(int64_t a, int64_t b)
{
    int64_t r = a % b;
    return r < 0 ? r + b : r;
}

#endif
