/* scene.c - ug_scene_generate: the stages, their threads, and the ground
 * surface (ug.h).
 *
 * Stages, in order: height, variant, leaf layer (needs height), then the four
 * foliage kinds (need height). Grid stages split rows between workers (worker
 * t takes rows t, t + n, ...); foliage splits chunk rows the same way. Every
 * row and chunk is a pure function of its inputs, so the output does not
 * depend on the number of threads.
 */
#include <math.h>
#include <assert.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmath.h"
#include "foliage.h"
#include "noise.h"
#include "terrain.h"
#include "ug.h"

#define UG_MAX_THREADS 64
#define UG_MAX_EXTENT 10000.0f /* metres, any coordinate or size */
#define UG_MAX_CHUNKS_AXIS 1024

/* ------------------------------------------------------------ ground */

float ug_ground_height(const float *hm, int w, int h, const float extent[2], float x, float y)
{
    if (!hm || w < 1 || h < 1)
        return 0.0f;
    /* texel-centre index space; the border ring carries the edge heights, so
     * clamping to [0, n-1] gives the same surface outside the centres */
    float gx = x * (float)w / extent[0] - 0.5f;
    float gy = y * (float)h / extent[1] - 0.5f;
    gx = (gx >= 0.0f) ? (gx <= (float)(w - 1) ? gx : (float)(w - 1)) : 0.0f; /* NaN -> 0 */
    gy = (gy >= 0.0f) ? (gy <= (float)(h - 1) ? gy : (float)(h - 1)) : 0.0f;
    int i = (int)gx, j = (int)gy;
    if (i > w - 2)
        i = w > 1 ? w - 2 : 0;
    if (j > h - 2)
        j = h > 1 ? h - 2 : 0;
    float fx = gx - (float)i, fy = gy - (float)j;
    int i1 = i + 1 < w ? i + 1 : i, j1 = j + 1 < h ? j + 1 : j;
    float h00 = hm[(size_t)j * (size_t)w + (size_t)i], h10 = hm[(size_t)j * (size_t)w + (size_t)i1];
    float h01 = hm[(size_t)j1 * (size_t)w + (size_t)i], h11 = hm[(size_t)j1 * (size_t)w + (size_t)i1];
    if (fx >= fy) /* triangle (i,j) (i+1,j) (i+1,j+1) */
        return h00 + (h10 - h00) * fx + (h11 - h10) * fy;
    return h00 + (h11 - h01) * fx + (h01 - h00) * fy; /* (i,j) (i+1,j+1) (i,j+1) */
}

/* ------------------------------------------------------- validation */

#define FAIL(...) do { ug_errf(err, __VA_ARGS__); return UG_ERR_INVALID; } while (0)

/* ---------------------------------------------------------- threads */

typedef void (*job_fn)(void *ctx, int worker, int nworkers);

/* A pool for one generation: threads - 1 workers started once, woken per
 * stage (a generation counter under a mutex), the calling thread acting as
 * worker 0. If a thread cannot start, the pool is smaller: same output. */
typedef struct pool {
    int n; /* workers including the caller */
    pthread_t tid[UG_MAX_THREADS];
    pthread_mutex_t mu;
    pthread_cond_t wake, done;
    unsigned gen;
    int pending, quit;
    job_fn fn;
    void *ctx;
} pool;

typedef struct pool_arg {
    pool *p;
    int worker;
} pool_arg;

static void *pool_main(void *arg)
{
    pool_arg *a = arg;
    pool *p = a->p;
    unsigned seen = 0;
    for (;;) {
        pthread_mutex_lock(&p->mu);
        while (p->gen == seen && !p->quit)
            pthread_cond_wait(&p->wake, &p->mu);
        if (p->quit) {
            pthread_mutex_unlock(&p->mu);
            return NULL;
        }
        seen = p->gen;
        job_fn fn = p->fn;
        void *ctx = p->ctx;
        int n = p->n;
        pthread_mutex_unlock(&p->mu);
        fn(ctx, a->worker, n);
        pthread_mutex_lock(&p->mu);
        if (--p->pending == 0)
            pthread_cond_signal(&p->done);
        pthread_mutex_unlock(&p->mu);
    }
}

static void pool_start(pool *p, pool_arg *args, int threads)
{
    p->n = 1;
    p->gen = 0;
    p->pending = 0;
    p->quit = 0;
    pthread_mutex_init(&p->mu, NULL);
    pthread_cond_init(&p->wake, NULL);
    pthread_cond_init(&p->done, NULL);
    for (int t = 1; t < threads; t++) {
        args[t] = (pool_arg){p, t};
        if (pthread_create(&p->tid[t], NULL, pool_main, &args[t]) != 0)
            break;
        p->n = t + 1;
    }
}

static void pool_run(pool *p, job_fn fn, void *ctx)
{
    if (p->n > 1) {
        pthread_mutex_lock(&p->mu);
        p->fn = fn;
        p->ctx = ctx;
        p->pending = p->n - 1;
        p->gen++;
        pthread_cond_broadcast(&p->wake);
        pthread_mutex_unlock(&p->mu);
    }
    fn(ctx, 0, p->n);
    if (p->n > 1) {
        pthread_mutex_lock(&p->mu);
        while (p->pending > 0)
            pthread_cond_wait(&p->done, &p->mu);
        pthread_mutex_unlock(&p->mu);
    }
}

static void pool_stop(pool *p)
{
    pthread_mutex_lock(&p->mu);
    p->quit = 1;
    pthread_cond_broadcast(&p->wake);
    pthread_mutex_unlock(&p->mu);
    for (int t = 1; t < p->n; t++)
        pthread_join(p->tid[t], NULL);
    pthread_mutex_destroy(&p->mu);
    pthread_cond_destroy(&p->wake);
    pthread_cond_destroy(&p->done);
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

/* ------------------------------------------------------------ stages */

typedef struct grid_job {
    const ug_terrain *t;
    ug_scene *s;
    int stage; /* 0 height, 1 variant, 2 leaf */
    int failed[UG_MAX_THREADS];
} grid_job;

static void grid_worker(void *p, int worker, int nworkers)
{
    grid_job *g = p;
    ug_terrain_scratch sc;
    if (ug_terrain_scratch_init(&sc, g->t) != 0) {
        g->failed[worker] = 1;
        return;
    }
    const int w = g->t->w, h = g->t->h;
    /* a contiguous block of rows per worker, so the lattice-row cache hits */
    int j0 = (int)((int64_t)h * worker / nworkers), j1 = (int)((int64_t)h * (worker + 1) / nworkers);
    for (int j = j0; j < j1; j++) {
        size_t off = (size_t)j * (size_t)w;
        if (g->stage == 0)
            ug_terrain_height_row(g->t, j, g->s->height_map + off, &sc);
        else if (g->stage == 1)
            ug_terrain_variant_row(g->t, j, g->s->variant_map + off, &sc);
        else
            ug_terrain_leaf_row(g->t, j, g->s->height_map + off, g->s->leaf_layer_map + off, &sc);
    }
    ug_terrain_scratch_free(&sc);
}

static void count_worker(void *p, int worker, int nworkers) { ug_foliage_count(p, worker, nworkers); }
static void emit_worker(void *p, int worker, int nworkers) { ug_foliage_emit(p, worker, nworkers); }

void ug_scene_destroy(ug_scene *s)
{
    if (!s)
        return;
    free(s->height_map);
    free(s->variant_map);
    free(s->leaf_layer_map);
    for (int k = 0; k < UG_KIND_COUNT; k++)
        free(s->foliage[k].matrices);
    free(s);
}

static ug_status generate(const ug_generate_desc *desc, ug_scene **out, char *err);

/* The recipe's map.axes: a row-x map is turned top-down (ug_map_top_down)
 * before anything reads it. A bad map or recipe goes through unchanged and
 * generate() reports it. */
ug_status ug_scene_generate(const ug_generate_desc *desc, ug_scene **out, char *err)
{
    const ug_image *map = desc ? desc->map : NULL;
    if (!desc || !desc->recipe || desc->recipe->map.axes != UG_AXES_ROW_X || !map || !map->rgba ||
        map->width < 1 || map->height < 1 || map->width > UG_MAP_MAX_DIM || map->height > UG_MAP_MAX_DIM)
        return generate(desc, out, err);
    ug_image top;
    ug_status st = ug_map_top_down(map, UG_AXES_ROW_X, &top, err);
    if (st != UG_OK) {
        if (out)
            *out = NULL;
        return st;
    }
    ug_generate_desc d = *desc;
    d.map = &top;
    st = generate(&d, out, err);
    ug_image_free(&top);
    return st;
}

static ug_status generate(const ug_generate_desc *desc, ug_scene **out, char *err)
{
    if (err)
        err[0] = '\0';
    if (!out)
        FAIL("ug_scene_generate: out is NULL");
    *out = NULL;
    if (!desc)
        FAIL("ug_scene_generate: desc is NULL");
    double t0 = now_ms();
    ug_recipe defaults;
    const ug_recipe *r = desc->recipe;
    if (!r) {
        ug_recipe_default(&defaults);
        r = &defaults;
    }
    /* The recipe table's validation (every field's range, docs/recipe.md)
     * is the one guard on what this module allocates. */
    ug_status st = ug_recipe_validate(r, err);
    if (st != UG_OK)
        return st;
    const ug_image *map = desc->map;
    if (map && (map->width < 1 || map->height < 1 || map->width > UG_MAP_MAX_DIM ||
                map->height > UG_MAP_MAX_DIM || !map->rgba))
        FAIL("map: expected an RGBA8 image of 1..%d x 1..%d pixels", UG_MAP_MAX_DIM, UG_MAP_MAX_DIM);
    if (desc->threads < 0)
        FAIL("threads: expected 0 (one) or more");
    int threads = desc->threads < 1 ? 1 : (desc->threads > UG_MAX_THREADS ? UG_MAX_THREADS : desc->threads);

    ug_scene *s = calloc(1, sizeof *s);
    if (!s) {
        ug_errf(err, "out of memory");
        return UG_ERR_NOMEM;
    }
    s->seed = desc->seed;
    s->extent[0] = r->extent[0];
    s->extent[1] = r->extent[1];
    s->width = r->grid[0];
    s->height = r->grid[1];
    size_t cells = (size_t)s->width * (size_t)s->height;
    s->height_map = malloc(cells * sizeof(float));
    s->variant_map = malloc(cells * sizeof(float));
    s->leaf_layer_map = malloc(cells * sizeof(float));
    ug_terrain t;
    int terr_ok = ug_terrain_init(&t, r, map, desc->seed) == 0;
    if (!s->height_map || !s->variant_map || !s->leaf_layer_map || !terr_ok) {
        if (terr_ok)
            ug_terrain_free(&t);
        ug_scene_destroy(s);
        ug_errf(err, "out of memory for %dx%d grids", r->grid[0], r->grid[1]);
        return UG_ERR_NOMEM;
    }

    double stage_ms[3 + UG_KIND_COUNT];
    static_assert(UG_MAX_THREADS <= UG_FOLIAGE_MAX_WORKERS, "worker flags");
    pool pl;
    pool_arg pargs[UG_MAX_THREADS];
    pool_start(&pl, pargs, threads);
    grid_job g;
    for (int stage = 0; stage < 3; stage++) {
        double ts = now_ms();
        memset(&g, 0, sizeof g);
        g.t = &t;
        g.s = s;
        g.stage = stage;
        pool_run(&pl, grid_worker, &g);
        for (int i = 0; i < UG_MAX_THREADS; i++)
            if (g.failed[i]) {
                pool_stop(&pl);
                ug_terrain_free(&t);
                ug_scene_destroy(s);
                ug_errf(err, "out of memory for row scratch");
                return UG_ERR_NOMEM;
            }
        stage_ms[stage] = now_ms() - ts;
        if (stage == 0) {
            float lo = s->height_map[0], hi = s->height_map[0];
            for (size_t i = 1; i < cells; i++) {
                float v = s->height_map[i];
                lo = v < lo ? v : lo;
                hi = v > hi ? v : hi;
            }
            s->height_min = lo;
            s->height_max = hi;
        }
    }
    ug_terrain_free(&t);

    for (int k = 0; k < UG_KIND_COUNT; k++) {
        double ts = now_ms();
        ug_foliage_job fj;
        st = ug_foliage_begin(&fj, (ug_kind)k, &r->foliage[k], desc->seed, map, r->extent, s->height_map,
                              s->width, s->height, err);
        if (st == UG_OK) {
            pool_run(&pl, count_worker, &fj);
            st = ug_foliage_plan(&fj, err);
        }
        if (st == UG_OK) {
            pool_run(&pl, emit_worker, &fj);
            s->foliage[k].count = fj.total;
            s->foliage[k].matrices = fj.out;
            fj.out = NULL;
        }
        free(fj.out);
        ug_foliage_end(&fj);
        if (st != UG_OK) {
            pool_stop(&pl);
            ug_scene_destroy(s);
            return st;
        }
        stage_ms[3 + k] = now_ms() - ts;
    }
    pool_stop(&pl);

    if (desc->timings) {
        ug_timings *tm = desc->timings;
        tm->height_ms = stage_ms[0];
        tm->variant_ms = stage_ms[1];
        tm->leaf_layer_ms = stage_ms[2];
        for (int k = 0; k < UG_KIND_COUNT; k++)
            tm->foliage_ms[k] = stage_ms[3 + k];
        tm->total_ms = now_ms() - t0;
    }
    *out = s;
    return UG_OK;
}
