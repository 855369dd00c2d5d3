/*
 * gen_pool.h - the scene generation threads, fed by a bounded queue, with
 * admission by memory.
 *
 * Scene generation never runs on an HTTP thread: a request submits a job
 * (or gets "full": 503), suspends, and the job's run function, on one of
 * the pool's threads, calls it back. Each job declares the bytes it needs
 * while it runs (its scratch: the grids it fills, foliage buffers, a map to
 * decode); a thread starts the next job only once that fits in the pool's
 * memory budget beside the jobs running, so the generation part of the
 * server's memory budget (docs/api.md, "Memory") holds whatever is queued.
 * Other short users of the same budget (decoding an uploaded map) take
 * bytes with svc_gen_pool_try_reserve, never waiting.
 */
#ifndef SVC_GEN_POOL_H
#define SVC_GEN_POOL_H

#include <stddef.h>
#include <stdint.h>

typedef struct svc_gen_pool svc_gen_pool;

typedef struct svc_gen_job {
    uint64_t scratch;                        /* bytes reserved while it runs */
    void (*run)(struct svc_gen_job *job);    /* on a pool thread; may free the job */
    struct svc_gen_job *next;                /* the pool's */
} svc_gen_job;

typedef struct svc_gen_pool_desc {
    int threads;                 /* >= 1 */
    int queue;                   /* jobs queued or running before "full", >= 1 */
    uint64_t memory;             /* bytes of scratch of the jobs running at once */
} svc_gen_pool_desc;

svc_gen_pool *svc_gen_pool_create(const svc_gen_pool_desc *d);   /* NULL: out of memory */
/* Run what is queued, then stop the threads (later submits: STOPPED). */
void svc_gen_pool_stop(svc_gen_pool *p);
void svc_gen_pool_destroy(svc_gen_pool *p);   /* stops first; NULL ok */

enum {
    SVC_GEN_POOL_QUEUED = 0,
    SVC_GEN_POOL_FULL = -1,      /* queue + running at capacity */
    SVC_GEN_POOL_STOPPED = -2,
    SVC_GEN_POOL_TOO_BIG = -3,   /* scratch over the whole budget: can never run */
};
int svc_gen_pool_submit(svc_gen_pool *p, svc_gen_job *job);

/* Take bytes of the budget now, or fail (0 / -1); give them back with release. */
int svc_gen_pool_try_reserve(svc_gen_pool *p, uint64_t bytes);
void svc_gen_pool_release(svc_gen_pool *p, uint64_t bytes);

typedef struct svc_gen_pool_stats {
    uint64_t depth;              /* queued + running */
    uint64_t running;
    uint64_t capacity;
    uint64_t threads;
    uint64_t memory_used;        /* reserved now */
    uint64_t memory_limit;
    uint64_t rejected;           /* submits refused: full */
    double mean_seconds;         /* of recent jobs (moving average), 0 before the first */
} svc_gen_pool_stats;
void svc_gen_pool_get_stats(svc_gen_pool *p, svc_gen_pool_stats *st);

#endif
