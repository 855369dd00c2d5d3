/* world.c - world tiles: validation, geometry, the three grids on world
 * lattices, and the stages of ug_tile_generate (ug_world.h; the algorithm in
 * docs/generation.md, "Worlds").
 *
 * The grids use the scene's formulas (terrain.h) and sub-seeds
 * ("height.detail", "height.rocks.octave<o>", "height.rocks.mask",
 * "variant", "leaf_layer"), evaluated at world positions through exact
 * world lattices (wcoord.h, wnoise.h) and the world's scene map (wmap.h).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmath.h"
#include "rng.h"
#include "wtile.h"

#define FAIL(code, ...)                                                                       \
    do {                                                                                      \
        ug_errf(err, __VA_ARGS__);                                                            \
        return code;                                                                          \
    } while (0)

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

/* ------------------------------------------------------------ validation */

ug_status ug_tile_check(int64_t level, int64_t tx, int64_t ty, char *err)
{
    if (level < 0 || level > UG_WORLD_MAX_LEVEL)
        FAIL(UG_ERR_INVALID, "level: expected an integer in [0, %d], got %lld", UG_WORLD_MAX_LEVEL,
             (long long)level);
    if (tx < INT32_MIN || tx > INT32_MAX)
        FAIL(UG_ERR_INVALID, "tx: expected an integer in [%ld, %ld], got %lld", (long)INT32_MIN,
             (long)INT32_MAX, (long long)tx);
    if (ty < INT32_MIN || ty > INT32_MAX)
        FAIL(UG_ERR_INVALID, "ty: expected an integer in [%ld, %ld], got %lld", (long)INT32_MIN,
             (long)INT32_MAX, (long long)ty);
    return UG_OK;
}

/* Survival threshold of level L (metres): min_samples sample spacings; 0 at
 * level 0 (everything survives). */
static float level_threshold(const ug_recipe *r, int level)
{
    if (level == 0)
        return 0.0f;
    float size = r->extent[0] * (float)(1u << level);
    return r->world.lod_min_samples * (size / (float)r->grid[0]);
}

int ug_world_kind_max_level(const ug_recipe *r, ug_kind k)
{
    if (!r || (unsigned)k >= UG_KIND_COUNT)
        return -1;
    const ug_foliage_recipe *fr = &r->foliage[k];
    if (!(fr->density > 0.0f))
        return -1;
    float emax = r->world.foliage[k].size * fr->scale[1] * fr->stretch[1];
    int top = 0;
    for (int level = 1; level <= UG_WORLD_MAX_LEVEL; level++)
        if (emax >= level_threshold(r, level))
            top = level;
    return top;
}

/* Every octave of an fbm within the lattice limit. */
static ug_status check_lattice(const ug_fbm *f, double tile, const char *name, char *err)
{
    ug_octaves o;
    ug_octaves_init(&o, f, 0);
    for (int i = 0; i < o.count; i++) {
        double p = tile * (double)o.freq[i];
        if (!(p <= UG_WORLD_MAX_LATTICE))
            FAIL(UG_ERR_LIMIT,
                 "%s: octave %d has %.9g lattice cells per tile (frequency * extent), worlds allow "
                 "at most %.0f",
                 name, i, p, UG_WORLD_MAX_LATTICE);
    }
    return UG_OK;
}

ug_status ug_world_validate(const ug_recipe *r, char *err)
{
    ug_status st = ug_recipe_validate(r, err);
    if (st != UG_OK)
        return st;
    if (r->extent[0] != r->extent[1])
        FAIL(UG_ERR_INVALID, "extent: world tiles are squares, expected extent[0] == extent[1], got %g and %g",
             (double)r->extent[0], (double)r->extent[1]);
    if (r->grid[0] != r->grid[1])
        FAIL(UG_ERR_INVALID, "grid: world tiles are squares, expected grid[0] == grid[1], got %d and %d",
             r->grid[0], r->grid[1]);
    if (r->grid[0] > UG_WORLD_MAX_CELLS)
        FAIL(UG_ERR_LIMIT, "grid: world tiles have at most %d cells per side ((n + 1)^2 samples), got %d",
             UG_WORLD_MAX_CELLS, r->grid[0]);
    const double tile = (double)r->extent[0];
    if ((st = check_lattice(&r->detail.noise, tile, "height.detail.noise", err)) ||
        (st = check_lattice(&r->rocks.octaves, tile, "height.rocks.octaves", err)) ||
        (st = check_lattice(&r->variant.noise, tile, "variant.noise", err)) ||
        (st = check_lattice(&r->leaf_layer.noise, tile, "leaf_layer.noise", err)))
        return st;
    ug_octaves rocks;
    ug_octaves_init(&rocks, &r->rocks.octaves, 0);
    for (int o = 0; o < rocks.count; o++) {
        ug_fbm m = r->rocks.mask;
        m.frequency = m.frequency * rocks.freq[o];
        if ((st = check_lattice(&m, tile, "height.rocks.mask", err)))
            return st;
    }
    if (r->world.map.outside == UG_OUTSIDE_PROCEDURAL &&
        (st = check_lattice(&r->world.map.noise, tile, "world.map.noise", err)))
        return st;
    for (int a = 0; a < 2; a++) {
        double ex = r->world.map.extent[a] > 0.0f ? (double)r->world.map.extent[a] : (double)r->extent[a];
        double p = tile * (double)UG_MAP_MAX_DIM / ex;
        if (!(p <= UG_WORLD_MAX_LATTICE))
            FAIL(UG_ERR_LIMIT,
                 "world.map.extent[%d]: %g m is too small: a %d-texel map would have %.9g texels per "
                 "tile, worlds allow at most %.0f",
                 a, ex, UG_MAP_MAX_DIM, p, UG_WORLD_MAX_LATTICE);
    }
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        const char *kn = ug_kind_name((ug_kind)k);
        const ug_foliage_recipe *fr = &r->foliage[k];
        float spacing = r->world.foliage[k].spacing;
        char name[64];
        snprintf(name, sizeof name, "foliage.%s.noise", kn);
        if ((st = check_lattice(&fr->noise, tile, name, err)))
            return st;
        if (spacing > 0.0f && r->world.foliage[k].min_distance > spacing)
            FAIL(UG_ERR_INVALID,
                 "world.foliage.%s.min_distance: expected at most world.foliage.%s.spacing (%g), got %g",
                 kn, kn, (double)spacing, (double)r->world.foliage[k].min_distance);
        int top = ug_world_kind_max_level(r, (ug_kind)k);
        for (int level = 0; level <= top; level++) {
            double size = tile * (double)(1u << level), bound;
            if (spacing > 0.0f) {
                double cells = size / (double)spacing + 2.0;
                bound = cells * cells;
            } else {
                double mult = fr->channel != UG_CH_NONE ? (double)fr->channel_gain + (double)fr->channel_bias : 1.0;
                bound = (double)fr->density * size * size * mult +
                        (double)fr->chunks[0] * (double)fr->chunks[1] * (double)(1u << level) *
                            (double)(1u << level);
            }
            if (bound > (double)UG_MAX_INSTANCES)
                FAIL(UG_ERR_LIMIT,
                     "foliage.%s: a level-%d tile could draw up to %.0f instances (%s), the limit is %d; "
                     "lower the density or raise world.lod.min_samples",
                     kn, level, bound > 1e15 ? 1e15 : bound,
                     spacing > 0.0f ? "jittered-grid cells per tile" : "density * area * (gain + bias) + chunks",
                     UG_MAX_INSTANCES);
        }
    }
    return UG_OK;
}

/* ------------------------------------------------------------ terrain */

typedef struct wterrain {
    const ug_wtile *w;
    ug_octaves detail, variant, leaf;
    int rock_count;
    float rock_amp[UG_FBM_MAX_OCTAVES];
    ug_octaves mask[UG_FBM_MAX_OCTAVES];
    float mask_rest[UG_FBM_MAX_OCTAVES][UG_FBM_MAX_OCTAVES];
    ug_wline detail_l, variant_l, leaf_l, mask_l[UG_FBM_MAX_OCTAVES];
    ug_wworley rock_w[UG_FBM_MAX_OCTAVES];
    ug_wmap_line map_l;
    int lat_need;
} wterrain;

typedef struct wscratch {
    float *lat, *a, *b, *wd, *tmp;
    int32_t *idx;
    ug_wcache detail_c, variant_c, leaf_c, mask_c[UG_FBM_MAX_OCTAVES];
} wscratch;

static void wterrain_free(wterrain *t)
{
    ug_wline_free(&t->detail_l);
    ug_wline_free(&t->variant_l);
    ug_wline_free(&t->leaf_l);
    for (int o = 0; o < UG_FBM_MAX_OCTAVES; o++) {
        ug_wline_free(&t->mask_l[o]);
        ug_wworley_free(&t->rock_w[o]);
    }
    ug_wmap_line_free(&t->map_l);
}

static int wterrain_init(wterrain *t, const ug_wtile *w)
{
    memset(t, 0, sizeof *t);
    t->w = w;
    const ug_recipe *r = w->r;
    ug_octaves_init(&t->detail, &r->detail.noise, ug_subseed(w->seed, "height.detail"));
    ug_octaves_init(&t->variant, &r->variant.noise, ug_subseed(w->seed, "variant"));
    ug_octaves_init(&t->leaf, &r->leaf_layer.noise, ug_subseed(w->seed, "leaf_layer"));
    int ok = ug_wline_init(&t->detail_l, &t->detail, w->T, w->ct, w->cl, w->n1) == 0;
    ok &= ug_wline_init(&t->variant_l, &t->variant, w->T, w->ct, w->cl, w->n1) == 0;
    ok &= ug_wline_init(&t->leaf_l, &t->leaf, w->T, w->ct, w->cl, w->n1) == 0;
    ok &= ug_wmap_line_init(&t->map_l, &w->wmap, w->ct, w->cl, w->n1) == 0;
    ug_octaves rocks;
    ug_octaves_init(&rocks, &r->rocks.octaves, 0);
    t->rock_count = rocks.count;
    uint32_t mask_seed = ug_subseed(w->seed, "height.rocks.mask");
    for (int o = 0; o < rocks.count && ok; o++) {
        char name[40];
        snprintf(name, sizeof name, "height.rocks.octave%d", o);
        t->rock_amp[o] = rocks.amp[o];
        ok &= ug_wworley_init(&t->rock_w[o], ug_subseed(w->seed, name), w->T, (double)rocks.freq[o], w->ct,
                              w->cl, w->n1) == 0;
        ug_fbm m = r->rocks.mask;
        m.frequency = m.frequency * rocks.freq[o]; /* the mask lives in rock space (terrain.h) */
        ug_octaves_init(&t->mask[o], &m, ug_seed_index(mask_seed, (uint32_t)o));
        ok &= ug_wline_init(&t->mask_l[o], &t->mask[o], w->T, w->ct, w->cl, w->n1) == 0;
        float rest = 0.0f;
        for (int q = t->mask[o].count - 1; q >= 0; q--) {
            t->mask_rest[o][q] = rest;
            rest += t->mask[o].amp[q];
        }
    }
    if (!ok) {
        wterrain_free(t);
        return -1;
    }
    t->lat_need = t->map_l.lat_need;
    const ug_wline *lines[3] = {&t->detail_l, &t->variant_l, &t->leaf_l};
    for (int i = 0; i < 3; i++)
        t->lat_need = lines[i]->lat_need > t->lat_need ? lines[i]->lat_need : t->lat_need;
    for (int o = 0; o < t->rock_count; o++)
        t->lat_need = t->mask_l[o].lat_need > t->lat_need ? t->mask_l[o].lat_need : t->lat_need;
    return 0;
}

static void wscratch_free(wscratch *s)
{
    ug_wcache_free(&s->detail_c);
    ug_wcache_free(&s->variant_c);
    ug_wcache_free(&s->leaf_c);
    for (int o = 0; o < UG_FBM_MAX_OCTAVES; o++)
        ug_wcache_free(&s->mask_c[o]);
    free(s->lat);
    free(s->a);
    free(s->b);
    free(s->wd);
    free(s->tmp);
    free(s->idx);
    memset(s, 0, sizeof *s);
}

static int wscratch_init(wscratch *s, const wterrain *t)
{
    memset(s, 0, sizeof *s);
    size_t n = (size_t)t->w->n1 + UG_VW;
    s->lat = malloc(2 * (size_t)t->lat_need * sizeof *s->lat);
    s->a = malloc(n * sizeof *s->a);
    s->b = malloc(n * sizeof *s->b);
    s->wd = malloc(n * sizeof *s->wd);
    s->tmp = malloc(n * sizeof *s->tmp);
    s->idx = malloc(n * sizeof *s->idx);
    int ok = ug_wcache_init(&s->detail_c, &t->detail_l) == 0;
    ok &= ug_wcache_init(&s->variant_c, &t->variant_l) == 0;
    ok &= ug_wcache_init(&s->leaf_c, &t->leaf_l) == 0;
    for (int o = 0; o < t->rock_count; o++)
        ok &= ug_wcache_init(&s->mask_c[o], &t->mask_l[o]) == 0;
    if (!ok || !s->lat || !s->a || !s->b || !s->wd || !s->tmp || !s->idx) {
        wscratch_free(s);
        return -1;
    }
    return 0;
}

#define UG_MASK_SLACK 1e-4f /* as terrain.c: far above the rounding of the partial sums */

static void height_row(const wterrain *t, int j, float *out, wscratch *s)
{
    const ug_wtile *w = t->w;
    const ug_recipe *r = w->r;
    const int n1 = w->n1;
    const int64_t ty = w->rt[j];
    const double ly = w->rl[j];
    const float thr = r->rocks.mask_threshold, gain = r->rocks.mask_gain;
    float *restrict rocks = s->a, *restrict acc = s->b;
    int32_t *restrict idx = s->idx;
    for (int i = 0; i < n1; i++)
        rocks[i] = 0.0f;
    for (int o = 0; o < t->rock_count; o++) {
        /* the mask fbm octave by octave, only where it can still exceed the
         * threshold (exact: terrain.c) */
        const ug_wline *ml = &t->mask_l[o];
        ug_wrow wr;
        ug_wline_row(ml, ty, ly, &wr);
        for (int i = 0; i < n1; i++)
            acc[i] = 0.0f;
        ug_wvalue_octave(ml, 0, &wr, NULL, n1, acc, s->lat, &s->mask_c[o]);
        int cnt = 0;
        for (int i = 0; i < n1; i++) {
            idx[cnt] = i;
            acc[cnt] = acc[i];
            cnt += acc[i] + t->mask_rest[o][0] + UG_MASK_SLACK > thr;
        }
        for (int q = 1; q < ml->count && cnt > 0; q++) {
            ug_wvalue_octave(ml, q, &wr, idx, cnt, acc, s->lat, &s->mask_c[o]);
            int keep = 0;
            for (int c = 0; c < cnt; c++) {
                idx[keep] = idx[c];
                acc[keep] = acc[c];
                keep += acc[c] + t->mask_rest[o][q] + UG_MASK_SLACK > thr;
            }
            cnt = keep;
        }
        int nr = 0;
        for (int c = 0; c < cnt; c++) {
            float rk = gain * (acc[c] - thr);
            if (rk > 0.0f) {
                idx[nr] = idx[c];
                acc[nr] = rk < 1.0f ? rk : 1.0f;
                nr++;
            }
        }
        if (nr > 0) {
            ug_wworley_row wwr;
            ug_wworley_row_init(&t->rock_w[o], ty, ly, &wwr);
            ug_wworley_eval(&t->rock_w[o], &wwr, idx, nr, s->wd);
            for (int c = 0; c < nr; c++)
                rocks[idx[c]] += t->rock_amp[o] * (r->rocks.rock_gain * acc[c] * s->wd[c]);
        }
    }
    ug_wrow dr;
    ug_wline_row(&t->detail_l, ty, ly, &dr);
    ug_wvalue_row(&t->detail_l, &dr, out, s->lat, &s->detail_c);
    ug_wmap_row mr;
    ug_wmap_row_init(&t->map_l, ty, ly, &mr);
    ug_wmap_row_eval(&t->map_l, r->base.channel, &mr, acc, s->tmp, s->lat);
    for (int i = 0; i < n1; i++) {
        float c = acc[i];
        float base = r->base.amplitude * (c * c);
        out[i] = base + r->rocks.amplitude * rocks[i] + (r->detail.amplitude * out[i] + r->detail.offset);
    }
}

static void variant_row(const wterrain *t, int j, float *out, wscratch *s)
{
    const ug_wtile *w = t->w;
    const ug_recipe *r = w->r;
    ug_wrow vr;
    ug_wline_row(&t->variant_l, w->rt[j], w->rl[j], &vr);
    ug_wvalue_row(&t->variant_l, &vr, out, s->lat, &s->variant_c);
    ug_wmap_row mr;
    ug_wmap_row_init(&t->map_l, w->rt[j], w->rl[j], &mr);
    ug_wmap_row_eval(&t->map_l, r->variant.channel, &mr, s->a, s->tmp, s->lat);
    for (int i = 0; i < w->n1; i++) {
        float g = s->a[i];
        float v = r->variant.channel_gain * (g * g) + r->variant.noise_amp * out[i] + r->variant.offset;
        v = ug_clampf(v, 0.0f, 1.0f);
        out[i] = v * v;
    }
}

static void leaf_row(const wterrain *t, int j, const float *height, float *out, wscratch *s)
{
    const ug_wtile *w = t->w;
    const ug_recipe *r = w->r;
    ug_wrow lr;
    ug_wline_row(&t->leaf_l, w->rt[j], w->rl[j], &lr);
    ug_wvalue_row(&t->leaf_l, &lr, out, s->lat, &s->leaf_c);
    for (int i = 0; i < w->n1; i++)
        out[i] = height[i] + (r->leaf_layer.min + r->leaf_layer.range * (0.5f * out[i] + 0.5f));
}

typedef struct grid_job {
    const wterrain *t;
    ug_scene *s;
    int stage; /* 0 height, 1 variant, 2 leaf */
    int failed[UG_POOL_MAX_THREADS];
} grid_job;

static void grid_worker(void *p, int worker, int nworkers)
{
    grid_job *g = p;
    wscratch sc;
    if (wscratch_init(&sc, g->t) != 0) {
        g->failed[worker] = 1;
        return;
    }
    const int n1 = g->t->w->n1;
    int j0 = (int)((int64_t)n1 * worker / nworkers), j1 = (int)((int64_t)n1 * (worker + 1) / nworkers);
    for (int j = j0; j < j1; j++) {
        size_t off = (size_t)j * (size_t)n1;
        if (g->stage == 0)
            height_row(g->t, j, g->s->height_map + off, &sc);
        else if (g->stage == 1)
            variant_row(g->t, j, g->s->variant_map + off, &sc);
        else
            leaf_row(g->t, j, g->s->height_map + off, g->s->leaf_layer_map + off, &sc);
    }
    wscratch_free(&sc);
}

/* ------------------------------------------------------------ the tile */

void ug_tile_destroy(ug_tile *t)
{
    if (!t)
        return;
    free(t->scene.height_map);
    free(t->scene.variant_map);
    free(t->scene.leaf_layer_map);
    for (int k = 0; k < UG_KIND_COUNT; k++)
        free(t->scene.foliage[k].matrices);
    free(t);
}

float ug_tile_ground_height(const ug_tile *t, float x, float y)
{
    if (!t || !t->scene.height_map || t->cells < 1)
        return 0.0f;
    const int n = t->cells, w = n + 1;
    const float *hm = t->scene.height_map;
    float gx = x * (float)n / t->size, gy = y * (float)n / t->size;
    gx = gx >= 0.0f ? (gx <= (float)n ? gx : (float)n) : 0.0f; /* NaN -> 0 */
    gy = gy >= 0.0f ? (gy <= (float)n ? gy : (float)n) : 0.0f;
    int i = (int)gx, j = (int)gy;
    i = i > n - 1 ? n - 1 : i;
    j = j > n - 1 ? n - 1 : j;
    float fx = gx - (float)i, fy = gy - (float)j;
    size_t r0 = (size_t)j * (size_t)w, r1 = r0 + (size_t)w;
    float h00 = hm[r0 + (size_t)i], h10 = hm[r0 + (size_t)i + 1];
    float h01 = hm[r1 + (size_t)i], h11 = hm[r1 + (size_t)i + 1];
    if (fx >= fy) /* triangle (i,j) (i+1,j) (i+1,j+1), as ug_ground_height */
        return h00 + (h10 - h00) * fx + (h11 - h10) * fy;
    return h00 + (h11 - h01) * fx + (h01 - h00) * fy;
}

static void wtile_free(ug_wtile *w)
{
    free(w->ct);
    free(w->rt);
    free(w->cl);
    free(w->rl);
}

ug_status ug_tile_generate(const ug_tile_desc *desc, ug_tile **out, char *err)
{
    if (err)
        err[0] = '\0';
    if (!out)
        FAIL(UG_ERR_INVALID, "ug_tile_generate: out is NULL");
    *out = NULL;
    if (!desc)
        FAIL(UG_ERR_INVALID, "ug_tile_generate: desc is NULL");
    double t0 = now_ms();
    ug_recipe defaults;
    const ug_recipe *r = desc->recipe;
    if (!r) {
        ug_recipe_default(&defaults);
        r = &defaults;
    }
    ug_status st = ug_tile_check(desc->level, desc->tx, desc->ty, err);
    if (st == UG_OK)
        st = ug_world_validate(r, err);
    if (st != UG_OK)
        return st;
    const ug_image *map = desc->map;
    if (map && (map->width < 1 || map->height < 1 || map->width > UG_MAP_MAX_DIM ||
                map->height > UG_MAP_MAX_DIM || !map->rgba))
        FAIL(UG_ERR_INVALID, "map: expected an RGBA8 image of 1..%d x 1..%d pixels", UG_MAP_MAX_DIM,
             UG_MAP_MAX_DIM);
    if (desc->threads < 0)
        FAIL(UG_ERR_INVALID, "threads: expected 0 (one) or more");

    ug_wtile w;
    memset(&w, 0, sizeof w);
    w.r = r;
    w.map = map;
    w.seed = desc->seed;
    w.level = desc->level;
    w.n = r->grid[0];
    w.n1 = w.n + 1;
    w.stride = (int64_t)1 << w.level;
    w.T = (double)r->extent[0];
    w.dT = w.T / (double)w.n;
    w.tx0 = (int64_t)desc->tx * w.stride;
    w.ty0 = (int64_t)desc->ty * w.stride;
    w.size = r->extent[0] * (float)w.stride;
    w.spacing = w.size / (float)w.n;
    ug_wmap_init(&w.wmap, r, map, desc->seed);
    w.ct = malloc((size_t)w.n1 * sizeof *w.ct);
    w.rt = malloc((size_t)w.n1 * sizeof *w.rt);
    w.cl = malloc((size_t)w.n1 * sizeof *w.cl);
    w.rl = malloc((size_t)w.n1 * sizeof *w.rl);
    ug_tile *tile = calloc(1, sizeof *tile);
    size_t cells = (size_t)w.n1 * (size_t)w.n1;
    if (tile) {
        tile->scene.height_map = malloc(cells * sizeof(float));
        tile->scene.variant_map = malloc(cells * sizeof(float));
        tile->scene.leaf_layer_map = malloc(cells * sizeof(float));
    }
    if (!w.ct || !w.rt || !w.cl || !w.rl || !tile || !tile->scene.height_map || !tile->scene.variant_map ||
        !tile->scene.leaf_layer_map) {
        wtile_free(&w);
        ug_tile_destroy(tile);
        FAIL(UG_ERR_NOMEM, "out of memory for %dx%d tile grids", w.n1, w.n1);
    }
    /* canonical sample positions (wtile.h): sample i of this tile is level-0
     * sample i * 2^level past the corner */
    for (int i = 0; i < w.n1; i++) {
        int64_t o = (int64_t)i * w.stride;
        w.ct[i] = w.tx0 + o / w.n;
        w.rt[i] = w.ty0 + o / w.n;
        w.cl[i] = w.rl[i] = (double)(o % w.n) * w.dT;
    }
    w.tile = tile;
    tile->level = desc->level;
    tile->tx = desc->tx;
    tile->ty = desc->ty;
    tile->cells = w.n;
    tile->tile_size = r->extent[0];
    tile->size = w.size;
    tile->spacing = w.spacing;
    tile->origin_tile[0] = w.tx0;
    tile->origin_tile[1] = w.ty0;
    tile->origin[0] = (double)w.tx0 * w.T;
    tile->origin[1] = (double)w.ty0 * w.T;
    for (int k = 0; k < UG_KIND_COUNT; k++)
        tile->max_level[k] = ug_world_kind_max_level(r, (ug_kind)k);
    ug_scene *s = &tile->scene;
    s->seed = desc->seed;
    s->extent[0] = s->extent[1] = w.size;
    s->width = s->height = w.n1;

    wterrain terr;
    if (wterrain_init(&terr, &w) != 0) {
        wtile_free(&w);
        ug_tile_destroy(tile);
        FAIL(UG_ERR_NOMEM, "out of memory for the tile's noise lines");
    }
    double stage_ms[3 + UG_KIND_COUNT];
    memset(stage_ms, 0, sizeof stage_ms);
    int threads = desc->threads < 1 ? 1 : (desc->threads > UG_POOL_MAX_THREADS ? UG_POOL_MAX_THREADS : desc->threads);
    ug_pool *pool = malloc(sizeof *pool);
    if (!pool) {
        wterrain_free(&terr);
        wtile_free(&w);
        ug_tile_destroy(tile);
        FAIL(UG_ERR_NOMEM, "out of memory");
    }
    ug_pool_start(pool, threads);
    grid_job g;
    for (int stage = 0; stage < 3; stage++) {
        double ts = now_ms();
        memset(&g, 0, sizeof g);
        g.t = &terr;
        g.s = s;
        g.stage = stage;
        ug_pool_run(pool, grid_worker, &g);
        for (int i = 0; i < UG_POOL_MAX_THREADS; i++)
            if (g.failed[i]) {
                ug_pool_stop(pool);
                free(pool);
                wterrain_free(&terr);
                wtile_free(&w);
                ug_tile_destroy(tile);
                FAIL(UG_ERR_NOMEM, "out of memory for row scratch");
            }
        stage_ms[stage] = now_ms() - ts;
    }
    wterrain_free(&terr);
    float lo = s->height_map[0], hi = s->height_map[0];
    for (size_t i = 1; i < cells; i++) {
        float v = s->height_map[i];
        lo = v < lo ? v : lo;
        hi = v > hi ? v : hi;
    }
    s->height_min = lo;
    s->height_max = hi;

    for (int k = 0; k < UG_KIND_COUNT; k++) {
        double ts = now_ms();
        st = ug_wfoliage_generate(&w, (ug_kind)k, pool, &s->foliage[k], err);
        if (st != UG_OK) {
            ug_pool_stop(pool);
            free(pool);
            wtile_free(&w);
            ug_tile_destroy(tile);
            return st;
        }
        stage_ms[3 + k] = now_ms() - ts;
    }
    ug_pool_stop(pool);
    free(pool);
    wtile_free(&w);
    if (desc->timings) {
        ug_timings *tm = desc->timings;
        tm->height_ms = stage_ms[0];
        tm->variant_ms = stage_ms[1];
        tm->leaf_layer_ms = stage_ms[2];
        for (int k = 0; k < UG_KIND_COUNT; k++)
            tm->foliage_ms[k] = stage_ms[3 + k];
        tm->total_ms = now_ms() - t0;
    }
    *out = tile;
    return UG_OK;
}
