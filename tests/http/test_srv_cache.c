/* test_srv_cache.c - the server's LRU cache (server/service/cache.c): byte
 * budget, LRU order, values kept alive while referenced, single flight
 * under threads, failures handed to the waiters and then forgotten. */
#include <pthread.h>
#include <stdatomic.h>
#include <unistd.h>

#include "../unit/check.h"
#include "cache.h"

static atomic_int freed;
static void count_free(void *v)
{
    free(v);
    atomic_fetch_add(&freed, 1);
}

static void *val(void)
{
    return malloc(1);
}

static void test_budget_and_lru(void)
{
    atomic_store(&freed, 0);
    svc_cache *c = svc_cache_create(300);
    svc_cache_release(c, svc_cache_put(c, "a", val(), 100, count_free));
    svc_cache_release(c, svc_cache_put(c, "b", val(), 100, count_free));
    svc_cache_release(c, svc_cache_put(c, "c", val(), 100, count_free));
    svc_cache_stats st;
    svc_cache_get_stats(c, &st);
    CHECK(st.bytes == 300 && st.entries == 3);
    svc_cache_release(c, svc_cache_lookup(c, "a"));   /* a is now most recent */
    svc_cache_release(c, svc_cache_put(c, "d", val(), 100, count_free));
    CHECK(svc_cache_lookup(c, "b") == NULL);           /* b was least recent */
    svc_cache_entry *a = svc_cache_lookup(c, "a");
    CHECK(a != NULL);
    svc_cache_release(c, a);
    svc_cache_get_stats(c, &st);
    CHECK(st.bytes == 300 && st.entries == 3 && st.evictions == 1);
    CHECK(atomic_load(&freed) == 1);
    /* add_bytes past the budget evicts */
    svc_cache_entry *d = svc_cache_lookup(c, "d");
    svc_cache_add_bytes(c, d, 150);
    svc_cache_release(c, d);
    svc_cache_get_stats(c, &st);
    CHECK(st.bytes <= 300);
    svc_cache_destroy(c);
    CHECK(atomic_load(&freed) == 4);
}

static void test_referenced_values_survive_eviction(void)
{
    atomic_store(&freed, 0);
    svc_cache *c = svc_cache_create(100);
    svc_cache_entry *a = svc_cache_put(c, "a", val(), 100, count_free);
    svc_cache_release(c, svc_cache_put(c, "b", val(), 100, count_free));   /* evicts a */
    CHECK(svc_cache_lookup(c, "a") == NULL);
    CHECK(svc_cache_value(a) != NULL);        /* still referenced: not freed */
    /* a stays resident while in use and counts against the budget (held):
     * b, which does not fit beside it, was dropped once released */
    CHECK(atomic_load(&freed) == 1);
    svc_cache_stats st;
    svc_cache_get_stats(c, &st);
    CHECK(st.held == 100 && st.bytes == 0);
    svc_cache_release(c, a);
    CHECK(atomic_load(&freed) == 2);
    svc_cache_get_stats(c, &st);
    CHECK(st.held == 0 && st.bytes == 0);
    svc_cache_release(c, svc_cache_put(c, "b", val(), 100, count_free));   /* fits again */
    svc_cache_entry *b = svc_cache_lookup(c, "b");
    CHECK(b != NULL);
    svc_cache_release(c, b);
    /* an entry larger than the whole budget is handed out, then dropped */
    svc_cache_entry *big = svc_cache_put(c, "big", val(), 1000, count_free);
    CHECK(big != NULL && svc_cache_value(big) != NULL);
    svc_cache_release(c, big);
    CHECK(svc_cache_lookup(c, "big") == NULL);
    svc_cache_destroy(c);
}

typedef struct flight {
    svc_cache *c;
    atomic_int produced, hits, failed;
    int fail;
} flight;

static void *flyer(void *arg)
{
    flight *f = arg;
    svc_cache_result res;
    svc_cache_entry *e = svc_cache_acquire(f->c, "scene", &res, NULL);
    if (res == SVC_CACHE_PRODUCE) {
        atomic_fetch_add(&f->produced, 1);
        usleep(100 * 1000);   /* a slow generation: everyone else arrives meanwhile */
        if (f->fail)
            svc_cache_fail(f->c, e, 404, "map 'x' not found");
        else
            svc_cache_publish(f->c, e, val(), 10, count_free);
    } else if (res == SVC_CACHE_HIT) {
        atomic_fetch_add(&f->hits, 1);
    } else {
        if (svc_cache_fail_status(e) == 404 && strstr(svc_cache_fail_message(e), "not found"))
            atomic_fetch_add(&f->failed, 1);
    }
    svc_cache_release(f->c, e);
    return NULL;
}

static void run_flight(flight *f, int n)
{
    pthread_t t[16];
    for (int i = 0; i < n; i++)
        pthread_create(&t[i], NULL, flyer, f);
    for (int i = 0; i < n; i++)
        pthread_join(t[i], NULL);
}

static void test_single_flight(void)
{
    flight f = {.c = svc_cache_create(1000)};
    run_flight(&f, 12);
    CHECK(atomic_load(&f.produced) == 1);
    CHECK(atomic_load(&f.hits) == 11);
    svc_cache_destroy(f.c);
}

static void test_failure_reaches_waiters_and_is_forgotten(void)
{
    flight f = {.c = svc_cache_create(1000), .fail = 1};
    run_flight(&f, 8);
    CHECK(atomic_load(&f.produced) == 1);
    CHECK(atomic_load(&f.failed) == 7);
    svc_cache_stats st;
    svc_cache_get_stats(f.c, &st);
    CHECK(st.entries == 0 && st.bytes == 0);
    /* the next request produces again */
    svc_cache_result res;
    svc_cache_entry *e = svc_cache_acquire(f.c, "scene", &res, NULL);
    CHECK(res == SVC_CACHE_PRODUCE);
    svc_cache_publish(f.c, e, val(), 5, count_free);
    svc_cache_release(f.c, e);
    svc_cache_destroy(f.c);
}

int main(void)
{
    RUN(test_budget_and_lru);
    RUN(test_referenced_values_survive_eviction);
    RUN(test_single_flight);
    RUN(test_failure_reaches_waiters_and_is_forgotten);
    return REPORT();
}
