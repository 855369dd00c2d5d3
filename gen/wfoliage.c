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
 *
 * Chunks run in two phases, as the scene's foliage: count every chunk's
 * candidates, allocate exactly, then write each row from its first slot.
 * Cell rows get one slot per cell. Rows are closed up afterwards (nothing
 * moves for chunks at level 0, where every candidate is kept).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmath.h"
#include "rng.h"
#include "wtile.h"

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
    int32_t *counts;      /* ncols * nrows: each chunk's candidates */
    /* jittered grid */
    ug_wlat cell[2];
    int64_t is[2], ie[2]; /* cells at the tile's start and end edges */
    double fs[2], fe[2];
    float spacing, jitter;
    /* output: row r's instances are written from slot row_start[r] on
     * (its candidates' first slot: chunk candidates, or one slot per cell),
     * row_out[r] of them; the rows are closed up afterwards */
    int64_t *row_start;
    int32_t *row_out;
    float *out;
    int failed[UG_POOL_MAX_THREADS];
} wkind;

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
    free(j->counts);
    free(j->row_start);
    free(j->row_out);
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

/* Seed the RNG of chunk or cell (x, y) (world indices). */
static void seed_at(ug_rng *rng, uint32_t kseed, int64_t x, int64_t y)
{
    ug_rng_seed2(rng, ug_hash2(kseed, (uint32_t)(uint64_t)x, (uint32_t)(uint64_t)y),
                 ug_hash2(kseed ^ 0x9e3779b9u, (uint32_t)((uint64_t)x >> 32), (uint32_t)((uint64_t)y >> 32)));
}

typedef struct wscratch {
    float *nz, *ch, *tmp, *lat;
} wscratch;

static int wscratch_init(wscratch *s, const wkind *j)
{
    s->nz = malloc((size_t)j->ncols * sizeof *s->nz);
    s->ch = malloc((size_t)j->ncols * sizeof *s->ch);
    s->tmp = malloc((size_t)j->ncols * sizeof *s->tmp);
    s->lat = malloc(2 * (size_t)j->lat_need * sizeof *s->lat);
    return s->nz && s->ch && s->tmp && s->lat ? 0 : -1;
}

static void wscratch_free(wscratch *s)
{
    free(s->nz);
    free(s->ch);
    free(s->tmp);
    free(s->lat);
}

/* d (instances per m^2) at the row's chunk or cell centres: = ug_foliage_density */
static void density_row(const wkind *j, int row, wscratch *s)
{
    const ug_foliage_recipe *fr = j->fr;
    ug_wrow dr;
    ug_wline_row(&j->dline, j->row_t[row], j->row_l[row], &dr);
    ug_wperlin_row(&j->dline, &dr, s->nz, s->lat);
    if (fr->channel != UG_CH_NONE) {
        ug_wmap_row mr;
        ug_wmap_row_init(&j->mline, j->row_t[row], j->row_l[row], &mr);
        ug_wmap_row_eval(&j->mline, fr->channel, &mr, s->ch, s->tmp, s->lat);
    }
    for (int col = 0; col < j->ncols; col++) {
        float d = fr->density * (0.5f * s->nz[col] + 0.5f);
        if (fr->channel != UG_CH_NONE)
            d = d * (fr->channel_gain * (s->ch[col] * s->ch[col]) + fr->channel_bias);
        s->nz[col] = d;
    }
}

static void rows_of(const wkind *j, int worker, int nworkers, int *r0, int *r1)
{
    *r0 = (int)((int64_t)j->nrows * worker / nworkers);
    *r1 = (int)((int64_t)j->nrows * (worker + 1) / nworkers);
}

/* Chunks, phase 1: each chunk's count floor(d * area + U). */
static void count_worker(void *p, int worker, int nworkers)
{
    wkind *j = p;
    const ug_wtile *w = j->w;
    wscratch s;
    if (wscratch_init(&s, j) != 0) {
        j->failed[worker] = 1;
        wscratch_free(&s);
        return;
    }
    int r0, r1;
    rows_of(j, worker, nworkers, &r0, &r1);
    for (int row = r0; row < r1; row++) {
        density_row(j, row, &s);
        const int64_t cy = (w->ty0 + row / j->c1) * j->c1 + row % j->c1;
        for (int col = 0; col < j->ncols; col++) {
            const int64_t cx = (w->tx0 + col / j->c0) * j->c0 + col % j->c0;
            ug_rng rng;
            seed_at(&rng, j->kseed, cx, cy);
            float t = s.nz[col] * j->area + ug_rng_float(&rng);
            /* t >= 0; saturated (the recipe's bound keeps it far below) */
            j->counts[(size_t)row * (size_t)j->ncols + (size_t)col] =
                t < (float)UG_MAX_INSTANCES ? (int32_t)t : UG_MAX_INSTANCES;
        }
    }
    wscratch_free(&s);
}

/* Chunks, phase 2: the points, written from their row's first slot. */
static void emit_worker(void *p, int worker, int nworkers)
{
    wkind *j = p;
    const ug_wtile *w = j->w;
    const ug_foliage_recipe *fr = j->fr;
    int r0, r1;
    rows_of(j, worker, nworkers, &r0, &r1);
    for (int row = r0; row < r1; row++) {
        const int64_t bb = row / j->c1;
        const int cc1 = row % j->c1;
        const int64_t cy = (w->ty0 + bb) * j->c1 + cc1;
        float *o = j->out + (size_t)j->row_start[row] * 16;
        int32_t written = 0;
        for (int col = 0; col < j->ncols; col++) {
            int32_t n = j->counts[(size_t)row * (size_t)j->ncols + (size_t)col];
            if (n == 0)
                continue;
            const int64_t a = col / j->c0;
            const int cc0 = col % j->c0;
            ug_rng rng;
            seed_at(&rng, j->kseed, (w->tx0 + a) * j->c0 + cc0, cy);
            (void)ug_rng_u32(&rng); /* the count's U */
            for (int32_t q = 0; q < n; q++) {
                float ux = ug_rng_float(&rng), uy = ug_rng_float(&rng);
                float yaw = ug_rng_float(&rng);
                float sc = ug_rng_range(&rng, fr->scale[0], fr->scale[1]);
                float z = ug_rng_range(&rng, fr->stretch[0], fr->stretch[1]);
                if (w->level > 0 && j->size * (sc * z) < j->thr)
                    continue;
                float x = tile_coord((double)a * w->T + ((double)cc0 + (double)ux) * j->csx, w->size);
                float y = tile_coord((double)bb * w->T + ((double)cc1 + (double)uy) * j->csy, w->size);
                ug_foliage_matrix(o, x, y, ug_tile_ground_height(w->tile, x, y), yaw, sc, z);
                o += 16;
                written++;
            }
        }
        j->row_out[row] = written;
    }
}

/* Jittered grid, one phase: a cell row's points from its first slot (one
 * slot per cell). */
static void cell_worker(void *p, int worker, int nworkers)
{
    wkind *j = p;
    const ug_wtile *w = j->w;
    const ug_foliage_recipe *fr = j->fr;
    wscratch s;
    if (wscratch_init(&s, j) != 0) {
        j->failed[worker] = 1;
        wscratch_free(&s);
        return;
    }
    const float sp2 = j->spacing * j->spacing;
    int r0, r1;
    rows_of(j, worker, nworkers, &r0, &r1);
    for (int row = r0; row < r1; row++) {
        density_row(j, row, &s);
        const int64_t iy = j->is[1] + row;
        float *o = j->out + (size_t)j->row_start[row] * 16;
        int32_t written = 0;
        for (int col = 0; col < j->ncols; col++) {
            const int64_t ix = j->is[0] + col;
            ug_rng rng;
            seed_at(&rng, j->kseed, ix, iy);
            float ua = ug_rng_float(&rng);
            float px = 0.5f + j->jitter * (ug_rng_float(&rng) - 0.5f);
            float py = 0.5f + j->jitter * (ug_rng_float(&rng) - 0.5f);
            float yaw = ug_rng_float(&rng);
            float sc = ug_rng_range(&rng, fr->scale[0], fr->scale[1]);
            float z = ug_rng_range(&rng, fr->stretch[0], fr->stretch[1]);
            if (!(ua < s.nz[col] * sp2))
                continue;
            if (!at_or_past(ix, (double)px, j->is[0], j->fs[0]) || at_or_past(ix, (double)px, j->ie[0], j->fe[0]) ||
                !at_or_past(iy, (double)py, j->is[1], j->fs[1]) || at_or_past(iy, (double)py, j->ie[1], j->fe[1]))
                continue; /* another tile's */
            if (w->level > 0 && j->size * (sc * z) < j->thr)
                continue;
            float x = tile_coord(((double)(ix - j->is[0]) + (double)px - j->fs[0]) * (double)j->spacing, w->size);
            float y = tile_coord(((double)(iy - j->is[1]) + (double)py - j->fs[1]) * (double)j->spacing, w->size);
            ug_foliage_matrix(o, x, y, ug_tile_ground_height(w->tile, x, y), yaw, sc, z);
            o += 16;
            written++;
        }
        j->row_out[row] = written;
    }
    wscratch_free(&s);
}

static ug_status fail(wkind *j, ug_status st, char *err, const char *msg)
{
    ug_errf(err, "foliage.%s: %s", ug_kind_name(j->kind), msg);
    free(j->out);
    wkind_free(j);
    free(j);
    return st;
}

static int any_failed(const wkind *j)
{
    for (int i = 0; i < UG_POOL_MAX_THREADS; i++)
        if (j->failed[i])
            return 1;
    return 0;
}

ug_status ug_wfoliage_generate(const ug_wtile *w, ug_kind k, ug_pool *pool, ug_instances *out, char *err)
{
    out->count = 0;
    out->matrices = NULL;
    if (w->level > w->tile->max_level[k]) { /* thinned away at this level */
        out->matrices = malloc(16 * sizeof *out->matrices); /* never NULL, as a scene's */
        if (!out->matrices) {
            ug_errf(err, "foliage: out of memory");
            return UG_ERR_NOMEM;
        }
        return UG_OK;
    }
    const ug_recipe *r = w->r;
    wkind *j = calloc(1, sizeof *j);
    if (!j) {
        ug_errf(err, "foliage: out of memory");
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
    int ok = positions(j, 0, w->tx0, &j->col_t, &j->col_l, &j->ncols) == 0 &&
             positions(j, 1, w->ty0, &j->row_t, &j->row_l, &j->nrows) == 0 &&
             ug_wline_init(&j->dline, &j->density, w->T, j->col_t, j->col_l, j->ncols) == 0 &&
             ug_wmap_line_init(&j->mline, &w->wmap, j->col_t, j->col_l, j->ncols) == 0;
    if (ok) {
        j->row_start = malloc(((size_t)j->nrows + 1) * sizeof *j->row_start);
        j->row_out = malloc((size_t)j->nrows * sizeof *j->row_out);
        if (!j->grid)
            j->counts = malloc((size_t)j->nrows * (size_t)j->ncols * sizeof *j->counts);
        ok = j->row_start && j->row_out && (j->grid || j->counts);
    }
    if (!ok)
        return fail(j, UG_ERR_NOMEM, err, "out of memory for the sampling lines");
    j->lat_need = j->dline.lat_need > j->mline.lat_need ? j->dline.lat_need : j->mline.lat_need;
    /* slots: chunk rows by their candidates (counted first), cell rows one
     * per cell; bounded by ug_world_validate's per-tile bound */
    if (!j->grid) {
        ug_pool_run(pool, count_worker, j);
        if (any_failed(j))
            return fail(j, UG_ERR_NOMEM, err, "out of memory for the density rows");
    }
    int64_t slots = 0;
    for (int row = 0; row < j->nrows; row++) {
        j->row_start[row] = slots;
        if (j->grid)
            slots += j->ncols;
        else
            for (int col = 0; col < j->ncols; col++)
                slots += j->counts[(size_t)row * (size_t)j->ncols + (size_t)col];
        if (slots > 2 * (int64_t)UG_MAX_INSTANCES)
            return fail(j, UG_ERR_LIMIT, err, "more candidates in one tile than the recipe's bound");
    }
    j->row_start[j->nrows] = slots;
    j->out = malloc((size_t)(slots > 0 ? slots : 1) * 16 * sizeof *j->out);
    if (!j->out)
        return fail(j, UG_ERR_NOMEM, err, "out of memory for the instances");
    ug_pool_run(pool, j->grid ? cell_worker : emit_worker, j);
    if (any_failed(j))
        return fail(j, UG_ERR_NOMEM, err, "out of memory for the density rows");
    /* close up the rows (nothing moves at level 0 with chunks: every
     * candidate is kept) */
    int64_t total = 0;
    for (int row = 0; row < j->nrows; row++) {
        if (j->row_start[row] != total && j->row_out[row] > 0)
            memmove(j->out + (size_t)total * 16, j->out + (size_t)j->row_start[row] * 16,
                    (size_t)j->row_out[row] * 16 * sizeof *j->out);
        total += j->row_out[row];
    }
    if (total > UG_MAX_INSTANCES)
        return fail(j, UG_ERR_LIMIT, err, "more instances in one tile than the limit");
    float *m = total < slots ? realloc(j->out, (size_t)(total > 0 ? total : 1) * 16 * sizeof *m) : NULL;
    out->count = (int)total;
    out->matrices = m ? m : j->out;
    j->out = NULL;
    wkind_free(j);
    free(j);
    return UG_OK;
}
