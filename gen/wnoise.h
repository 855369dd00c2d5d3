/* wnoise.h - value, Perlin and Worley noise on world lattices (internal to
 * understory_gen; docs/generation.md, "Worlds").
 *
 * The noise functions are those of noise.h (same lattice hash, lattice
 * values, gradients, fade and interpolation order), evaluated from a lattice
 * cell (integer, wrapped to 32 bits for hashing: the lattice repeats every
 * 2^32 cells) and a fraction in [0, 1) instead of a float coordinate, so
 * they are as exact at tile 10^6 as at tile 0 (wcoord.h).
 *
 * A *line* is a set of n world positions along x (t[i], local[i]) in
 * increasing order (grid columns, chunk centres). ug_wline_init computes,
 * for every octave of an fbm and every position, the lattice cell and the
 * fraction; a *row* (one y position, ug_wline_row) gives each octave's
 * lattice row and fraction. The row evaluators then cost one hash per
 * lattice column per octave (two lattice rows, cached between consecutive
 * rows) plus one lerp per position, or, where the lattice is denser than the
 * positions (coarse tiles), four hashes per position. Both ways give the
 * same bits: a position's value depends only on its own cell and fraction,
 * never on the line it is part of.
 *
 * Worley (rocks): the world point p (in lattice units) is rotated by
 * atan(3/4), q = ((4 px - 3 py) / 5, (3 px + 4 py) / 5), the same rotation as
 * noise.h, computed with exact integers: with p = cell + fraction, the
 * integer parts 4 cx - 3 cy and 3 cx + 4 cy are divided by 5 exactly
 * (128-bit), and only the small remainder plus the fractions is rounded.
 * The Manhattan F1 distance is then taken as in noise.h (3x3 cells, 5x5 when
 * needed, 16 + 16 hash bits per feature point).
 */
#ifndef UG_WNOISE_H
#define UG_WNOISE_H

#include <stdint.h>

#include "noise.h"
#include "wcoord.h"

typedef struct ug_wline {
    int n, count, lat_need;
    struct {
        float amp;
        uint32_t seed;
        ug_wlat lat;
        uint32_t ix0; /* lattice column of position 0 (wrapped) */
        int m;        /* lattice columns used by row mode (whole vectors), -1 = pointwise */
    } oct[UG_FBM_MAX_OCTAVES];
    int32_t *k;    /* count * n: lattice column - ix0 (row mode) */
    uint32_t *ix;  /* count * n: lattice column (pointwise mode) */
    float *u, *fx; /* count * n: fade weight and fraction */
} ug_wline;

/* One y position for every octave of a line's fbm. */
typedef struct ug_wrow {
    uint32_t iy[UG_FBM_MAX_OCTAVES];
    float fy[UG_FBM_MAX_OCTAVES], v[UG_FBM_MAX_OCTAVES];
} ug_wrow;

/* Per-thread cache of a line's hashed lattice rows (value noise). */
typedef struct ug_wcache {
    float *mem;
    float *row[UG_FBM_MAX_OCTAVES][2];
    uint32_t iy[UG_FBM_MAX_OCTAVES];
    int valid[UG_FBM_MAX_OCTAVES];
} ug_wcache;

/* 0, or -1 when out of memory. tile: the level-0 tile side T, metres. */
int ug_wline_init(ug_wline *l, const ug_octaves *o, double tile, const int64_t *t, const double *local, int n);
void ug_wline_free(ug_wline *l);
void ug_wline_row(const ug_wline *l, int64_t t, double local, ug_wrow *r);
int ug_wcache_init(ug_wcache *c, const ug_wline *l); /* 0 or -1 */
void ug_wcache_free(ug_wcache *c);

/* Value fbm octave oc, accumulated: acc[j] += amp * value(position idx[j])
 * (idx NULL: position j), j < cnt. lat: scratch of 2 * lat_need floats.
 * Summing every octave in order from acc = 0 gives the fbm. */
void ug_wvalue_octave(const ug_wline *l, int oc, const ug_wrow *r, const int32_t *idx, int cnt, float *acc,
                      float *lat, ug_wcache *cache);
/* out[i] = value fbm at position i, i < n. */
void ug_wvalue_row(const ug_wline *l, const ug_wrow *r, float *out, float *lat, ug_wcache *cache);
/* out[i] = Perlin fbm clamped to [-1, 1], i < n. */
void ug_wperlin_row(const ug_wline *l, const ug_wrow *r, float *out, float *lat);

/* Worley over a line: the columns' exact cells (one Worley octave). */
typedef struct ug_wworley {
    int n;
    uint32_t seed;
    ug_wlat lat;
    int64_t cx0;  /* cell of position 0 */
    float *fx;    /* n fractions */
    uint32_t *ax, *ay; /* n: floor(4 dx / 5), floor(3 dx / 5) (wrapped), dx = cell - cx0 */
    uint8_t *rx, *ry;  /* n: 4 dx mod 5, 3 dx mod 5 */
} ug_wworley;

typedef struct ug_wworley_row {
    uint32_t qx0, qy0; /* floor((4 cx0 - 3 cy) / 5), floor((3 cx0 + 4 cy) / 5), wrapped */
    int rx0, ry0;      /* the remainders, 0..4 */
    float fy;
} ug_wworley_row;

int ug_wworley_init(ug_wworley *w, uint32_t seed, double tile, double f, const int64_t *t,
                    const double *local, int n);
void ug_wworley_free(ug_wworley *w);
void ug_wworley_row_init(const ug_wworley *w, int64_t t, double local, ug_wworley_row *r);
/* out[j] = Worley F1 (Manhattan) at position idx[j], j < cnt. */
void ug_wworley_eval(const ug_wworley *w, const ug_wworley_row *r, const int32_t *idx, int cnt, float *out);

/* Pointwise Worley F1 from a rotated cell and its fraction (tests). */
float ug_wworley_cell(uint32_t seed, uint32_t cx, uint32_t cy, float fx, float fy);

#endif
