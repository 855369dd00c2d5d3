/* test_svc_gen.c - scene generation admission without HTTP: the
 * generation pool (server/service/gen_pool.c: bounded queue, memory
 * admission in order, reservations that never wait) and the cost and
 * scratch formulas (server/service/cost.c) with the figures docs/api.md
 * quotes ("Generation cost", "Memory"). */
#include <pthread.h>
#include <stdatomic.h>
#include <unistd.h>

#include "../unit/check.h"
#include "gen_pool.h"
#include "svc.h"

/* ---- the pool */

typedef struct tjob {
    svc_gen_job job;
    pthread_mutex_t *gate;       /* held by the test: the job blocks on it */
    atomic_int *running, *peak, *order;
    int id, seen_order;
} tjob;

static void tjob_run(svc_gen_job *j)
{
    tjob *t = (tjob *)j;
    int now = atomic_fetch_add(t->running, 1) + 1;
    int p = atomic_load(t->peak);
    while (now > p && !atomic_compare_exchange_weak(t->peak, &p, now)) {
    }
    t->seen_order = atomic_fetch_add(t->order, 1);
    pthread_mutex_lock(t->gate);
    pthread_mutex_unlock(t->gate);
    atomic_fetch_sub(t->running, 1);
}

static void test_pool_queue_and_memory(void)
{
    pthread_mutex_t gate = PTHREAD_MUTEX_INITIALIZER;
    atomic_int running = 0, peak = 0, order = 0;
    /* 4 threads, 6 jobs at most, 100 bytes of memory; jobs of 60 bytes:
     * only one fits at a time, whatever the threads */
    svc_gen_pool *p = svc_gen_pool_create(&(svc_gen_pool_desc){.threads = 4, .queue = 6, .memory = 100});
    CHECK(p != NULL);
    pthread_mutex_lock(&gate);
    tjob jobs[8];
    int queued = 0, full = 0;
    for (int i = 0; i < 8; i++) {
        jobs[i] = (tjob){.job = {.scratch = 60, .run = tjob_run}, .gate = &gate, .running = &running,
                         .peak = &peak, .order = &order, .id = i};
        int st = svc_gen_pool_submit(p, &jobs[i].job);
        queued += st == SVC_GEN_POOL_QUEUED;
        full += st == SVC_GEN_POOL_FULL;
    }
    CHECK(queued == 6 && full == 2);
    tjob big = {.job = {.scratch = 101, .run = tjob_run}};
    CHECK(svc_gen_pool_submit(p, &big.job) == SVC_GEN_POOL_TOO_BIG);
    usleep(100 * 1000);
    svc_gen_pool_stats st;
    svc_gen_pool_get_stats(p, &st);
    CHECK(st.depth == 6 && st.running == 1 && st.memory_used == 60 && st.rejected == 2);
    /* the budget is taken: a reservation fails at once, without waiting */
    CHECK(svc_gen_pool_try_reserve(p, 50) == -1);
    CHECK(svc_gen_pool_try_reserve(p, 40) == 0);
    svc_gen_pool_release(p, 40);
    pthread_mutex_unlock(&gate);
    svc_gen_pool_stop(p);   /* runs what is queued first */
    CHECK(atomic_load(&peak) == 1);
    for (int i = 0; i < 6; i++)
        CHECK_MSG(jobs[i].seen_order == i, "job %d started %d-th", i, jobs[i].seen_order);
    svc_gen_pool_get_stats(p, &st);
    CHECK(st.depth == 0 && st.memory_used == 0 && st.mean_seconds > 0);
    tjob late = {.job = {.scratch = 1, .run = tjob_run}};
    CHECK(svc_gen_pool_submit(p, &late.job) == SVC_GEN_POOL_STOPPED);
    svc_gen_pool_destroy(p);
}

static void test_pool_runs_in_parallel_when_memory_allows(void)
{
    pthread_mutex_t gate = PTHREAD_MUTEX_INITIALIZER;
    atomic_int running = 0, peak = 0, order = 0;
    svc_gen_pool *p = svc_gen_pool_create(&(svc_gen_pool_desc){.threads = 3, .queue = 8, .memory = 1000});
    pthread_mutex_lock(&gate);
    tjob jobs[5];
    for (int i = 0; i < 5; i++) {
        jobs[i] = (tjob){.job = {.scratch = 100, .run = tjob_run}, .gate = &gate, .running = &running,
                         .peak = &peak, .order = &order, .id = i};
        CHECK(svc_gen_pool_submit(p, &jobs[i].job) == SVC_GEN_POOL_QUEUED);
    }
    usleep(100 * 1000);
    CHECK(atomic_load(&running) == 3);   /* the threads, not the memory, bound it */
    pthread_mutex_unlock(&gate);
    svc_gen_pool_destroy(p);
    CHECK(atomic_load(&peak) == 3);
}

/* ---- the formulas, and the figures docs/api.md gives */

static ug_recipe heavy(void)
{
    ug_recipe r;
    ug_recipe_default(&r);
    r.grid[0] = r.grid[1] = 2048;
    r.detail.noise.octaves = r.rocks.octaves.octaves = r.rocks.mask.octaves = 12;
    r.variant.noise.octaves = r.leaf_layer.noise.octaves = 12;
    for (int k = 0; k < UG_KIND_COUNT; k++)
        r.foliage[k].noise.octaves = 12;
    return r;
}

static void test_cost_figures(void)
{
    ug_recipe d;
    ug_recipe_default(&d);
    double c = svc_scene_cost(&d);
    CHECK_MSG(c > 5.9e6 && c < 6.0e6, "default recipe: %.3f M (docs: 5.95 M)", c / 1e6);
    ug_recipe h = heavy();
    c = svc_scene_cost(&h);
    CHECK_MSG(c > 355e6 && c < 356e6, "heavy recipe: %.3f M (docs: 356 M)", c / 1e6);
    char err[UG_ERR_SIZE];
    CHECK(ug_recipe_validate(&h, err) == UG_OK);
    /* the costliest legal recipe: the heavy terrain and every kind drawing
     * the most points, each of its chunks costing the most octaves */
    ug_recipe m = h;
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        ug_foliage_recipe *f = &m.foliage[k];
        f->chunks[0] = 400;
        f->chunks[1] = 500;   /* 200000 chunks: each draws at least its one point */
        f->density = 0;
    }
    CHECK_MSG(ug_recipe_validate(&m, err) == UG_OK, "%s", err);
    c = svc_scene_cost(&m);
    CHECK_MSG(c > 390e6 && c < 398e6, "costliest legal recipe: %.3f M (docs: about 394 M)", c / 1e6);
    CHECK(c < 400e6);   /* the default ceiling admits every legal recipe */
    /* scratch of the heavy scene: docs say about 61 MiB */
    double mib = (double)svc_scene_scratch(&h, 1) / 1048576.0;
    CHECK_MSG(mib > 60 && mib < 62, "heavy scratch %.1f MiB (docs: about 61 MiB)", mib);
    CHECK(svc_scene_scratch(&h, 0) == svc_scene_scratch(&h, 1) + 4ull * 4096 * 4096);
    /* more grid, more octaves, more points: more cost */
    ug_recipe a = d;
    a.grid[0] *= 2;
    CHECK(svc_scene_cost(&a) > svc_scene_cost(&d));
    a = d;
    a.variant.noise.octaves++;
    CHECK(svc_scene_cost(&a) > svc_scene_cost(&d));
    a = d;
    a.foliage[UG_BUSH].density *= 2;
    CHECK(svc_scene_cost(&a) > svc_scene_cost(&d));
    CHECK(svc_scene_scratch(&a, 1) > svc_scene_scratch(&d, 1));
}

int main(void)
{
    RUN(test_pool_queue_and_memory);
    RUN(test_pool_runs_in_parallel_when_memory_allows);
    RUN(test_cost_figures);
    return REPORT();
}
