/* test_svc_scene.c - the service's scenes without HTTP (svc.h): the
 * blocking svc_scene_acquire and the non-blocking svc_scene_start go
 * through the same generation pool; concurrent requests for one scene make
 * one generation; a full queue refuses (SVC_GEN_BUSY) and a recipe over the
 * cost ceiling is refused (SVC_TOO_COSTLY) before anything runs. World
 * tiles (svc_tile_start / svc_tile_acquire) go through the same pool, with
 * the same rules. */
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <unistd.h>

#include "../unit/check.h"
#include "svc.h"

#define RUN_ARG(fn, arg) do { int before_ = check_failures_; fn(arg); \
    if (check_failures_ == before_) { check_passed_++; printf("ok   %s\n", #fn); } \
    else { check_failed_++; printf("FAIL %s\n", #fn); } } while (0)

static svc *make(const char *dir, int workers, int queue, double max_cost)
{
    char err[UG_ERR_SIZE] = "";
    svc_desc d = {
        .store = {.data_dir = dir},
        .cache_bytes = 64u << 20,
        .gen_threads = 1,
        .gen_workers = workers,
        .gen_queue = queue,
        .gen_memory = 256u << 20,
        .max_scene_cost = max_cost,
        .render_backend = "none",
    };
    svc *s = svc_create(&d, err);
    CHECK_MSG(s != NULL, "%s", err);
    return s;
}

static int metric(svc *s, const char *name)
{
    char *t = svc_metrics_text(s, NULL);
    const char *p = t ? strstr(t, name) : NULL;
    int v = -1;
    while (p && (p[strlen(name)] != ' ' || (p > t && p[-1] != '\n')))
        p = strstr(p + 1, name);
    if (p)
        v = atoi(p + strlen(name) + 1);
    free(t);
    return v;
}

typedef struct acq {
    svc *s;
    uint32_t seed;
    svc_status st;
    int count;
} acq;

static void *acquirer(void *arg)
{
    acq *a = arg;
    svc_scene_ref ref = {.seed = a->seed};
    char err[UG_ERR_SIZE];
    a->st = svc_resolve(a->s, &ref, err);
    svc_scene *sc = NULL;
    if (a->st == SVC_OK)
        a->st = svc_scene_acquire(a->s, &ref, &sc, err);
    if (a->st == SVC_OK) {
        const ug_scene *g = svc_scene_get(sc);
        a->count = g->width * g->height;
    }
    svc_scene_release(a->s, sc);
    return NULL;
}

static void test_blocking_acquire_single_flight(const char *dir)
{
    svc *s = make(dir, 2, 8, 0);
    if (!s)
        return;
    pthread_t t[6];
    acq a[6];
    for (int i = 0; i < 6; i++) {
        a[i] = (acq){.s = s, .seed = 77};
        pthread_create(&t[i], NULL, acquirer, &a[i]);
    }
    for (int i = 0; i < 6; i++) {
        pthread_join(t[i], NULL);
        CHECK_MSG(a[i].st == SVC_OK && a[i].count == 256 * 256, "acquirer %d: status %d", i, a[i].st);
    }
    CHECK_MSG(metric(s, "understory_scene_generations_total") == 1, "generations %d",
              metric(s, "understory_scene_generations_total"));
    /* a cached scene comes at once from the non-blocking form too */
    svc_scene_ref ref = {.seed = 77};
    char err[UG_ERR_SIZE];
    svc_resolve(s, &ref, err);
    svc_scene *sc = NULL;
    svc_scene_wait *w = NULL;
    svc_waiter never = {0};
    CHECK(svc_scene_start(s, &ref, &never, &sc, &w, err) == SVC_OK && sc && !w);
    svc_scene_release(s, sc);
    svc_stop(s);
    svc_destroy(s);
}

typedef struct note {
    svc_waiter w;
    atomic_int called;
} note;

static void noted(void *user)
{
    atomic_fetch_add(&((note *)user)->called, 1);
}

static void test_queue_full_and_cost_ceiling(const char *dir)
{
    /* one worker, a queue of 2: the third distinct scene is refused */
    svc *s = make(dir, 1, 2, 5e6);
    if (!s)
        return;
    note n[3];
    svc_scene_wait *w[3] = {0};
    char err[UG_ERR_SIZE];
    for (int i = 0; i < 3; i++) {
        n[i].w.fn = noted;
        n[i].w.user = &n[i];
        atomic_init(&n[i].called, 0);
        svc_scene_ref ref = {.seed = 100u + (uint32_t)i};
        svc_resolve(s, &ref, err);
        svc_scene *sc = NULL;
        /* the default recipe costs 5.95 M: over this server's 5 M ceiling */
        CHECK(svc_scene_start(s, &ref, &n[i].w, &sc, &w[i], err) == SVC_TOO_COSTLY);
        CHECK_MSG(strstr(err, "6.0 M") && strstr(err, "5.0 M"), "%s", err);
        CHECK(!w[i] && atomic_load(&n[i].called) == 0);
    }
    svc_stop(s);
    svc_destroy(s);

    s = make(dir, 1, 2, 0);
    /* scenes that take a while (a 1024 x 1024 grid): the first still runs
     * when the third arrives */
    svc_upload up;
    static const char slow[] = "{\"grid\": [1024, 1024]}";
    CHECK(svc_recipe_put(s, slow, sizeof slow - 1, &up, err) >= 0);
    for (int i = 0; i < 3; i++) {
        svc_scene_ref ref = {.seed = 200u + (uint32_t)i, .recipe = up.id};
        svc_resolve(s, &ref, err);
        svc_scene *sc = NULL;
        atomic_store(&n[i].called, 0);
        CHECK(svc_scene_start(s, &ref, &n[i].w, &sc, &w[i], err) == SVC_PENDING && w[i]);
    }
    /* the third was refused at once: its waiter was called, its outcome says why */
    CHECK(atomic_load(&n[2].called) == 1);
    svc_scene *sc = NULL;
    CHECK(svc_scene_outcome(s, w[2], &sc, err) == SVC_GEN_BUSY && !sc);
    CHECK_MSG(strstr(err, "saturated") != NULL, "%s", err);
    CHECK(svc_retry_after(s, SVC_GEN_BUSY) >= 1);
    svc_scene_leave(s, w[2], &n[2].w);
    for (int i = 0; i < 2; i++) {
        for (int k = 0; k < 600 && !atomic_load(&n[i].called); k++)
            usleep(50 * 1000);
        CHECK(atomic_load(&n[i].called) == 1);
        CHECK(svc_scene_outcome(s, w[i], &sc, err) == SVC_OK && sc);
        svc_scene_release(s, sc);
        svc_scene_leave(s, w[i], &n[i].w);
    }
    svc_stop(s);
    svc_destroy(s);
}

typedef struct tacq {
    svc *s;
    svc_tile_ref ref;
    svc_status st;
    int count;
} tacq;

static void *tile_acquirer(void *arg)
{
    tacq *a = arg;
    char err[UG_ERR_SIZE];
    a->st = svc_resolve(a->s, &a->ref.scene, err);
    svc_tile *t = NULL;
    if (a->st == SVC_OK)
        a->st = svc_tile_acquire(a->s, &a->ref, &t, err);
    if (a->st == SVC_OK)
        a->count = svc_tile_get(t)->scene.width;
    svc_tile_release(a->s, t);
    return NULL;
}

static void test_tile_single_flight(const char *dir)
{
    svc *s = make(dir, 2, 8, 0);
    if (!s)
        return;
    pthread_t t[6];
    tacq a[6];
    for (int i = 0; i < 6; i++) {
        a[i] = (tacq){.s = s, .ref = {.scene = {.seed = 31}, .level = 1, .tx = -3, .ty = 7}};
        pthread_create(&t[i], NULL, tile_acquirer, &a[i]);
    }
    for (int i = 0; i < 6; i++) {
        pthread_join(t[i], NULL);
        CHECK_MSG(a[i].st == SVC_OK && a[i].count == 257, "tile acquirer %d: status %d", i, a[i].st);
    }
    CHECK_MSG(metric(s, "understory_tile_generations_total") == 1, "tile generations %d",
              metric(s, "understory_tile_generations_total"));
    CHECK_MSG(metric(s, "understory_scene_generations_total") == 0, "scene generations %d",
              metric(s, "understory_scene_generations_total"));
    /* cached now: the non-blocking form answers at once */
    svc_tile_ref ref = {.scene = {.seed = 31}, .level = 1, .tx = -3, .ty = 7};
    char err[UG_ERR_SIZE];
    svc_resolve(s, &ref.scene, err);
    svc_tile *tile = NULL;
    svc_tile_wait *w = NULL;
    svc_waiter never = {0};
    CHECK(svc_tile_start(s, &ref, &never, &tile, &w, err) == SVC_OK && tile && !w);
    svc_tile_release(s, tile);
    svc_stop(s);
    svc_destroy(s);
}

static void test_tile_queue_full_and_cost_ceiling(const char *dir)
{
    ug_recipe d;
    ug_recipe_default(&d);
    double c0 = svc_tile_cost(&d, 0), c1 = svc_tile_cost(&d, 1), c4 = svc_tile_cost(&d, 4);
    /* docs/api.md, Generation cost: the default recipe's tiles */
    CHECK_MSG(c0 > 5.7e6 && c0 < 5.8e6, "level-0 tile: %.3f M (docs: 5.77 M)", c0 / 1e6);
    CHECK_MSG(c1 > c0 && c1 < 10e6, "level-1 tile: %.3f M", c1 / 1e6);
    CHECK_MSG(c4 < c1, "level-4 tile: %.3f M (only trees)", c4 / 1e6);
    uint64_t b0 = svc_tile_scratch(&d, 0, 1);
    CHECK_MSG(b0 > (9u << 20) && b0 < (16u << 20), "level-0 tile scratch %.1f MiB", (double)b0 / 1048576.0);
    CHECK(svc_tile_scratch(&d, 0, 0) == b0 + 4ull * 4096 * 4096);
    /* a ceiling under the tile's cost: refused before anything runs */
    svc *s = make(dir, 1, 2, 0.9 * c0);
    if (!s)
        return;
    note n = {.w = {.fn = noted, .user = &n}};
    atomic_init(&n.called, 0);
    char err[UG_ERR_SIZE];
    svc_tile_ref ref = {.scene = {.seed = 5}, .level = 0, .tx = 1, .ty = 2};
    svc_resolve(s, &ref.scene, err);
    svc_tile *t = NULL;
    svc_tile_wait *w = NULL;
    CHECK(svc_tile_start(s, &ref, &n.w, &t, &w, err) == SVC_TOO_COSTLY && !w && !t);
    CHECK_MSG(strstr(err, "level-0 tile") && strstr(err, "--max-scene-cost"), "%s", err);
    CHECK(atomic_load(&n.called) == 0);
    CHECK(metric(s, "understory_tile_generation_refused_total") == 1);
    CHECK(metric(s, "understory_tile_generations_total") == 0);
    svc_stop(s);
    svc_destroy(s);

    /* one worker, a queue of 2, tiles that take a while (1024 cells a
     * side): of 6 distinct new tiles the first two are taken, the others
     * refused at once (SVC_GEN_BUSY), counted as rejected tiles */
    s = make(dir, 1, 2, 0);
    svc_upload up;
    static const char slow_tiles[] = "{\"grid\": [1024, 1024], \"world\": {\"lod\": {\"min_samples\": 16}}}";
    CHECK_MSG(svc_recipe_put(s, slow_tiles, sizeof slow_tiles - 1, &up, err) >= 0, "%s", err);
    note nn[6];
    svc_tile_wait *ww[6] = {0};
    for (int i = 0; i < 6; i++) {
        nn[i].w.fn = noted;
        nn[i].w.user = &nn[i];
        atomic_init(&nn[i].called, 0);
        svc_tile_ref r = {.scene = {.seed = 9, .recipe = up.id}, .level = 0, .tx = i, .ty = 0};
        svc_resolve(s, &r.scene, err);
        CHECK_MSG(svc_tile_start(s, &r, &nn[i].w, &t, &ww[i], err) == SVC_PENDING && ww[i], "%s", err);
    }
    int busy = 0, made = 0;
    for (int i = 0; i < 6; i++) {
        if (!ww[i])
            continue;
        for (int k = 0; k < 1200 && !atomic_load(&nn[i].called); k++)
            usleep(50 * 1000);
        CHECK(atomic_load(&nn[i].called) == 1);
        svc_status st = svc_tile_outcome(s, ww[i], &t, err);
        if (st == SVC_GEN_BUSY) {
            busy++;
            CHECK_MSG(strstr(err, "tile generation is saturated") != NULL, "%s", err);
        } else if (st == SVC_OK) {
            made++;
            CHECK(svc_tile_get(t)->scene.width == 1025);
        }
        svc_tile_release(s, t);
        t = NULL;
        svc_tile_leave(s, ww[i], &nn[i].w);
    }
    CHECK_MSG(made == 2 && busy == 4, "made %d, refused %d", made, busy);
    CHECK(metric(s, "understory_tile_generation_rejected_total") == busy);
    CHECK(metric(s, "understory_scene_generation_rejected_total") == 0);
    CHECK(metric(s, "understory_tile_generations_total") == made);
    svc_stop(s);
    svc_destroy(s);
}

int main(void)
{
    char dir[] = "/tmp/understory-svc-scene.XXXXXX";
    if (!mkdtemp(dir))
        return 1;
    RUN_ARG(test_blocking_acquire_single_flight, dir);
    RUN_ARG(test_queue_full_and_cost_ceiling, dir);
    RUN_ARG(test_tile_single_flight, dir);
    RUN_ARG(test_tile_queue_full_and_cost_ceiling, dir);
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", dir);
    return REPORT();
}
