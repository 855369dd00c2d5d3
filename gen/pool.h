/* pool.h - a small worker pool for one generation (internal to
 * understory_gen).
 *
 * threads - 1 workers are started once and woken per stage; the calling
 * thread acts as worker 0. If a thread cannot start, the pool is smaller:
 * every stage is written so that its output does not depend on the number of
 * workers. (The same design as the scene's pool in scene.c.)
 */
#ifndef UG_POOL_H
#define UG_POOL_H

#include <pthread.h>

#define UG_POOL_MAX_THREADS 64

typedef void (*ug_pool_fn)(void *ctx, int worker, int nworkers);

typedef struct ug_pool ug_pool;

typedef struct ug_pool_arg {
    ug_pool *p;
    int worker;
} ug_pool_arg;

struct ug_pool {
    int n; /* workers including the caller */
    pthread_t tid[UG_POOL_MAX_THREADS];
    ug_pool_arg args[UG_POOL_MAX_THREADS];
    pthread_mutex_t mu;
    pthread_cond_t wake, done;
    unsigned gen;
    int pending, quit;
    ug_pool_fn fn;
    void *ctx;
};

/* Start up to `threads` workers (1..UG_POOL_MAX_THREADS, clamped). */
void ug_pool_start(ug_pool *p, int threads);
/* Run fn(ctx, worker, n) on every worker, the caller included; returns when
 * all are done. */
void ug_pool_run(ug_pool *p, ug_pool_fn fn, void *ctx);
void ug_pool_stop(ug_pool *p);

#endif
