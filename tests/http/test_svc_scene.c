/* test_svc_scene.c - the service's scenes without HTTP (svc.h): the
 * blocking svc_scene_acquire and the non-blocking svc_scene_start go
 * through the same generation pool; concurrent requests for one scene make
 * one generation; a full queue refuses (SVC_GEN_BUSY) and a recipe over the
 * cost ceiling is refused (SVC_TOO_COSTLY) before anything runs. */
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
        /* the default recipe costs 6.2 M: over this server's 5 M ceiling */
        CHECK(svc_scene_start(s, &ref, &n[i].w, &sc, &w[i], err) == SVC_TOO_COSTLY);
        CHECK_MSG(strstr(err, "6.2 M") && strstr(err, "5.0 M"), "%s", err);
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

int main(void)
{
    char dir[] = "/tmp/understory-svc-scene.XXXXXX";
    if (!mkdtemp(dir))
        return 1;
    RUN_ARG(test_blocking_acquire_single_flight, dir);
    RUN_ARG(test_queue_full_and_cost_ceiling, dir);
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", dir);
    return REPORT();
}
