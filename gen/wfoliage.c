/* wfoliage.c - instances of a world tile (wtile.h; docs/generation.md,
 * "Foliage in a world").
 *
 * Two samplers, both on world-aligned lattices, so that a point's existence
 * and values depend only on the world, never on the tile that asks:
 *
 *  chunks (spacing == 0): the level-0 tile's chunk grid (chunks[0] x
 *    chunks[1] per level-0 tile) continued over the world; chunk (cx, cy),
 *    world chunk indices, draws from its own RNG seeded by
 *    (K_chunk, cx, cy), K_chunk = ug_subseed(K, "world.chunk"); the count
 *    floor(d(centre) * area + U), then per point x, y (uniform in the
 *    chunk), yaw, scale, stretch, as the scene does. A chunk lies inside
 *    exactly one level-0 tile, hence inside one tile of every level.
 *
 *  jittered grid (spacing > 0): cells of side `spacing` on a world lattice
 *    (wcoord.h, T / spacing cells per level-0 tile); cell (ix, iy) draws
 *    from its RNG seeded by (K_cell, ix, iy), K_cell = ug_subseed(K,
 *    "world.cell"): U (acceptance), the point's offset in the cell along x
 *    and y (0.5 + jitter (U - 0.5), jitter = 1 - min_distance / spacing),
 *    yaw, scale, stretch. The point exists when U < d(cell centre) *
 *    spacing^2. It belongs to the tile whose half-open box holds it; tile
 *    edges are the exact lattice coordinates t * p (ug_wlat_tile), compared
 *    the same way by both neighbours.
 *
 * d is the scene's density (foliage.h) at the chunk or cell centre, on world
 * lattices (seeds as the scene: K = ug_subseed(seed, "foliage.<kind>"),
 * density octaves from ug_subseed(K, "density")). At level L >= 1 only
 * points with size * (scale * stretch) >= min_samples * spacing_L are kept
 * (float; scale * stretch is the matrix's m[10]),
 * and none beyond the kind's max level. Output order: chunk or cell rows of
 * the tile from y = 0, each row from x = 0, points in draw order.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmath.h"
#include "rng.h"
#include "wtile.h"

/* A worker's region of the kind's output: its rows' instances, at most
 * `cap` (a bound from the density, so the region never moves). */
typedef struct wbuf {
    float *m;
    int count, cap;
    int failed; /* 1 out of memory, 2 over the bound */
} wbuf;

typedef struct wkind {
    const ug_wtile *w;
    const ug_foliage_recipe *fr;
    ug_kind kind;
    uint32_t kseed;       /* K_chunk or K_cell */
    ug_octaves density;
    float thr;            /* survival threshold, 0 at level 0 */
    float size;           /* world.foliage.<kind>.size */
    int grid;             /* jittered grid (1) or chunks (0) */
    int ncols, nrows;
    int64_t *col_t, *row_t;
    double *col_l, *row_l;
    ug_wline dline;
    ug_wmap_line mline;
    int lat_need;
    /* chunks */
    int c0, c1;           /* chunks per level-0 tile along x, y */
    double csx, csy;      /* chunk side, metres (double) */
    float area;
    /* jittered grid */
    ug_wlat cell[2];
    int64_t is[2], ie[2]; /* cells at the tile's start and end edges */
    double fs[2], fe[2];
    float spacing, jitter;
    wbuf out[UG_POOL_MAX_THREADS];
} wkind;

static void set_err(char *err, const char *msg)
{
    if (err)
        snprintf(err, UG_ERR_SIZE, "%s", msg);
}

static float *append(wbuf *b)
{
    if (b->count >= b->cap) {
        b->failed = 2;
        return NULL;
    }
    return b->m + (size_t)b->count++ * 16;
}

/* The largest float below v (v > 0, finite). */
static float below(float v)
{
    uint32_t u;
    memcpy(&u, &v, sizeof u);
    u -= 1u;
    memcpy(&v, &u, sizeof v);
    return v;
}

/* Metres from the tile's corner as a float in [0, size). */
static float tile_coord(double d, float size)
{
    float f = (float)(d > 0.0 ? d : 0.0);
    return f < size ? f : below(size);
}

/* Is lattice coordinate ix + frac at or past the edge (ip, fp) of a tile? */
static inline int at_or_past(int64_t ix, double frac, int64_t ip, double fp)
{
    return (double)(ix - ip) + frac >= fp;
}

/* The canonical position (t, local) of cell centre ix + 0.5 on lattice a:
 * the level-0 tile t whose edges t p and (t + 1) p enclose it, found from
 * the hint by the same comparison as at_or_past. */
static void cell_centre(const ug_wlat *a, double spacing, int64_t ix, int64_t hint, int64_t *t, double *local)
{
    int64_t ip, ip1;
    double fp, fp1;
    for (int guard = 0; guard < 1 << 20; guard++) { /* a few steps; the bound keeps it total */
        ug_wlat_tile(a, hint, &ip, &fp);
        if (!at_or_past(ix, 0.5, ip, fp)) {
            hint--;
            continue;
        }
        ug_wlat_tile(a, hint + 1, &ip1, &fp1);
        if (at_or_past(ix, 0.5, ip1, fp1)) {
            hint++;
            continue;
        }
        break;
    }
    *t = hint;
    *local = ((double)(ix - ip) + 0.5 - fp) * spacing;
}

static void wkind_free(wkind *j)
{
    ug_wline_free(&j->dline);
    ug_wmap_line_free(&j->mline);
    free(j->col_t);
    free(j->row_t);
    free(j->col_l);
    free(j->row_l);
}

/* Column or row positions of the sampler along one axis. */
static int positions(wkind *j, int axis, int64_t t0, int64_t **pt, double **pl, int *count)
{
    const ug_wtile *w = j->w;
    int64_t n;
    if (j->grid)
        n = j->ie[axis] - j->is[axis] + 1;
    else
        n = (int64_t)(axis ? j->c1 : j->c0) * w->stride;
    if (n < 1 || n > UG_MAX_INSTANCES) /* bounded by ug_world_validate */
        return -1;
    *count = (int)n;
    *pt = malloc((size_t)n * sizeof **pt);
    *pl = malloc((size_t)n * sizeof **pl);
    if (!*pt || !*pl)
        return -1;
    int64_t hint = t0 - 1;
    for (int64_t q = 0; q < n; q++) {
        if (j->grid) {
            cell_centre(&j->cell[axis], (double)j->spacing, j->is[axis] + q, hint, &(*pt)[q], &(*pl)[q]);
            hint = (*pt)[q];
        } else {
            int c = axis ? j->c1 : j->c0;
            double cs = axis ? j->csy : j->csx;
            (*pt)[q] = t0 + q / c;
            (*pl)[q] = ((double)(q % c) + 0.5) * cs;
        }
    }
    return 0;
}

static void kind_worker(void *p, int worker, int nworkers)
{
    wkind *j = p;
    const ug_wtile *w = j->w;
    const ug_foliage_recipe *fr = j->fr;
    wbuf *b = &j->out[worker];
    const int nc = j->ncols;
    float *nz = malloc((size_t)nc * sizeof *nz), *ch = malloc((size_t)nc * sizeof *ch);
    float *tmp = malloc((size_t)nc * sizeof *tmp), *lat = malloc(2 * (size_t)j->lat_need * sizeof *lat);
    if (!nz || !ch || !tmp || !lat) {
        b->failed = 1;
        goto done;
    }
    int r0 = (int)((int64_t)j->nrows * worker / nworkers), r1 = (int)((int64_t)j->nrows * (worker + 1) / nworkers);
    const float sp2 = j->spacing * j->spacing;
    for (int row = r0; row < r1 && !b->failed; row++) {
        ug_wrow dr;
        ug_wline_row(&j->dline, j->row_t[row], j->row_l[row], &dr);
        ug_wperlin_row(&j->dline, &dr, nz, lat);
        if (fr->channel != UG_CH_NONE) {
            ug_wmap_row mr;
            ug_wmap_row_init(&j->mline, j->row_t[row], j->row_l[row], &mr);
            ug_wmap_row_eval(&j->mline, fr->channel, &mr, ch, tmp, lat);
        }
        for (int col = 0; col < nc && !b->failed; col++) {
            /* = ug_foliage_density at the centre */
            float d = fr->density * (0.5f * nz[col] + 0.5f);
            if (fr->channel != UG_CH_NONE)
                d = d * (fr->channel_gain * (ch[col] * ch[col]) + fr->channel_bias);
            ug_rng rng;
            if (j->grid) {
                int64_t ix = j->is[0] + col, iy = j->is[1] + row;
                ug_rng_seed2(&rng, ug_hash2(j->kseed, (uint32_t)(uint64_t)ix, (uint32_t)(uint64_t)iy),
                             ug_hash2(j->kseed ^ 0x9e3779b9u, (uint32_t)((uint64_t)ix >> 32),
                                      (uint32_t)((uint64_t)iy >> 32)));
                float ua = ug_rng_float(&rng);
                float px = 0.5f + j->jitter * (ug_rng_float(&rng) - 0.5f);
                float py = 0.5f + j->jitter * (ug_rng_float(&rng) - 0.5f);
                float yaw = ug_rng_float(&rng);
                float s = ug_rng_range(&rng, fr->scale[0], fr->scale[1]);
                float z = ug_rng_range(&rng, fr->stretch[0], fr->stretch[1]);
                if (!(ua < d * sp2))
                    continue;
                if (!at_or_past(ix, (double)px, j->is[0], j->fs[0]) || at_or_past(ix, (double)px, j->ie[0], j->fe[0]) ||
                    !at_or_past(iy, (double)py, j->is[1], j->fs[1]) || at_or_past(iy, (double)py, j->ie[1], j->fe[1]))
                    continue; /* another tile's */
                if (w->level > 0 && j->size * (s * z) < j->thr)
                    continue;
                float x = tile_coord(((double)(ix - j->is[0]) + (double)px - j->fs[0]) * (double)j->spacing, w->size);
                float y = tile_coord(((double)(iy - j->is[1]) + (double)py - j->fs[1]) * (double)j->spacing, w->size);
                float *m = append(b);
                if (!m)
                    break;
                ug_foliage_matrix(m, x, y, ug_tile_ground_height(w->tile, x, y), yaw, s, z);
                continue;
            }
            /* chunks: world chunk indices */
            const int64_t a = col / j->c0, bb = row / j->c1;
            const int cc0 = col % j->c0, cc1 = row % j->c1;
            int64_t cx = (w->tx0 + a) * j->c0 + cc0, cy = (w->ty0 + bb) * j->c1 + cc1;
            ug_rng_seed2(&rng, ug_hash2(j->kseed, (uint32_t)(uint64_t)cx, (uint32_t)(uint64_t)cy),
                         ug_hash2(j->kseed ^ 0x9e3779b9u, (uint32_t)((uint64_t)cx >> 32),
                                  (uint32_t)((uint64_t)cy >> 32)));
            float e = d * j->area;
            float tcount = e + ug_rng_float(&rng);
            int count = tcount < (float)UG_MAX_INSTANCES ? (int)tcount : UG_MAX_INSTANCES;
            for (int q = 0; q < count; q++) {
                float ux = ug_rng_float(&rng), uy = ug_rng_float(&rng);
                float yaw = ug_rng_float(&rng);
                float s = ug_rng_range(&rng, fr->scale[0], fr->scale[1]);
                float z = ug_rng_range(&rng, fr->stretch[0], fr->stretch[1]);
                if (w->level > 0 && j->size * (s * z) < j->thr)
                    continue;
                float x = tile_coord((double)a * w->T + ((double)cc0 + (double)ux) * j->csx, w->size);
                float y = tile_coord((double)bb * w->T + ((double)cc1 + (double)uy) * j->csy, w->size);
                float *m = append(b);
                if (!m)
                    break;
                ug_foliage_matrix(m, x, y, ug_tile_ground_height(w->tile, x, y), yaw, s, z);
            }
        }
    }
done:
    free(nz);
    free(ch);
    free(tmp);
    free(lat);
}

ug_status ug_wfoliage_generate(const ug_wtile *w, ug_kind k, ug_pool *pool, ug_instances *out, char *err)
{
    out->count = 0;
    out->matrices = NULL;
    if (w->level > w->tile->max_level[k]) { /* thinned away at this level */
        out->matrices = malloc(16 * sizeof *out->matrices); /* never NULL, as a scene's */
        if (!out->matrices) {
            set_err(err, "foliage: out of memory");
            return UG_ERR_NOMEM;
        }
        return UG_OK;
    }
    const ug_recipe *r = w->r;
    wkind *j = calloc(1, sizeof *j);
    if (!j) {
        set_err(err, "foliage: out of memory");
        return UG_ERR_NOMEM;
    }
    j->w = w;
    j->fr = &r->foliage[k];
    j->kind = k;
    char name[64];
    snprintf(name, sizeof name, "foliage.%s", ug_kind_name(k));
    uint32_t kseed = ug_subseed(w->seed, name);
    ug_octaves_init(&j->density, &j->fr->noise, ug_subseed(kseed, "density"));
    j->size = r->world.foliage[k].size;
    j->thr = w->level > 0 ? r->world.lod_min_samples * w->spacing : 0.0f;
    j->spacing = r->world.foliage[k].spacing;
    j->grid = j->spacing > 0.0f;
    int ok;
    if (j->grid) {
        j->kseed = ug_subseed(kseed, "world.cell");
        j->jitter = 1.0f - r->world.foliage[k].min_distance / j->spacing;
        const int64_t t0[2] = {w->tx0, w->ty0};
        for (int a = 0; a < 2; a++) {
            ug_wlat_init(&j->cell[a], w->T, 1.0 / (double)j->spacing);
            ug_wlat_tile(&j->cell[a], t0[a], &j->is[a], &j->fs[a]);
            ug_wlat_tile(&j->cell[a], t0[a] + w->stride, &j->ie[a], &j->fe[a]);
        }
    } else {
        j->kseed = ug_subseed(kseed, "world.chunk");
        j->c0 = j->fr->chunks[0];
        j->c1 = j->fr->chunks[1];
        j->csx = w->T / (double)j->c0;
        j->csy = w->T / (double)j->c1;
        j->area = (r->extent[0] / (float)j->c0) * (r->extent[1] / (float)j->c1);
    }
    ok = positions(j, 0, w->tx0, &j->col_t, &j->col_l, &j->ncols) == 0 &&
         positions(j, 1, w->ty0, &j->row_t, &j->row_l, &j->nrows) == 0 &&
         ug_wline_init(&j->dline, &j->density, w->T, j->col_t, j->col_l, j->ncols) == 0 &&
         ug_wmap_line_init(&j->mline, &w->wmap, j->col_t, j->col_l, j->ncols) == 0;
    if (!ok) {
        wkind_free(j);
        free(j);
        set_err(err, "foliage: out of memory for the sampling lines");
        return UG_ERR_NOMEM;
    }
    j->lat_need = j->dline.lat_need > j->mline.lat_need ? j->dline.lat_need : j->mline.lat_need;
    /* One output array holding every worker's region (worker t takes rows
     * [t R / n, (t + 1) R / n)), each sized by a bound on its rows' points:
     * per chunk floor(e + U) <= ceil(density * area * (gain + bias)) + 1, per
     * cell at most 1. Untouched pages cost nothing; the regions are closed
     * up afterwards. */
    double per = 1.0;
    if (!j->grid) {
        double mult = j->fr->channel != UG_CH_NONE ? (double)j->fr->channel_gain + (double)j->fr->channel_bias : 1.0;
        per = ceil((double)j->fr->density * (double)j->area * mult) + 1.0;
    }
    const int nw = pool->n;
    size_t total_cap = 0;
    size_t start[UG_POOL_MAX_THREADS];
    for (int t = 0; t < nw; t++) {
        int r0 = (int)((int64_t)j->nrows * t / nw), r1 = (int)((int64_t)j->nrows * (t + 1) / nw);
        double cap = per * (double)j->ncols * (double)(r1 - r0);
        start[t] = total_cap;
        j->out[t].cap = cap < 2.0 * UG_MAX_INSTANCES ? (int)cap : 2 * UG_MAX_INSTANCES;
        total_cap += (size_t)j->out[t].cap;
    }
    if (total_cap > 2 * (size_t)UG_MAX_INSTANCES)
        total_cap = 2 * (size_t)UG_MAX_INSTANCES; /* regions past it are cut: a bound, checked */
    float *all = malloc((total_cap > 0 ? total_cap : 1) * 16 * sizeof *all);
    if (!all) {
        wkind_free(j);
        free(j);
        set_err(err, "foliage: out of memory for the instances");
        return UG_ERR_NOMEM;
    }
    for (int t = 0; t < nw; t++) {
        if (start[t] + (size_t)j->out[t].cap > total_cap)
            j->out[t].cap = start[t] < total_cap ? (int)(total_cap - start[t]) : 0;
        j->out[t].m = all + (start[t] < total_cap ? start[t] : 0) * 16;
    }
    ug_pool_run(pool, kind_worker, j);
    int64_t total = 0;
    ug_status st = UG_OK;
    for (int i = 0; i < UG_POOL_MAX_THREADS; i++) {
        if (j->out[i].failed == 1)
            st = UG_ERR_NOMEM;
        else if (j->out[i].failed == 2 && st == UG_OK)
            st = UG_ERR_LIMIT;
        total += j->out[i].count;
    }
    if (st == UG_OK && total > UG_MAX_INSTANCES)
        st = UG_ERR_LIMIT;
    if (st != UG_OK) {
        free(all);
        if (err)
            snprintf(err, UG_ERR_SIZE, st == UG_ERR_LIMIT ? "foliage.%s: more than %d instances in one tile"
                                                          : "foliage.%s: out of memory for the instances",
                     ug_kind_name(k), UG_MAX_INSTANCES);
        wkind_free(j);
        free(j);
        return st;
    }
    size_t at = 0;
    for (int t = 0; t < nw; t++) {
        if (j->out[t].count && j->out[t].m != all + at)
            memmove(all + at, j->out[t].m, (size_t)j->out[t].count * 16 * sizeof *all);
        at += (size_t)j->out[t].count * 16;
    }
    float *m = realloc(all, (size_t)(total > 0 ? total : 1) * 16 * sizeof *all);
    out->count = (int)total;
    out->matrices = m ? m : all;
    wkind_free(j);
    free(j);
    return UG_OK;
}
