/* gen_pool.c - generation threads, their bounded queue and their memory
 * admission (gen_pool.h). One mutex guards the queue and the counters; a
 * condition variable wakes threads for a new job, for freed memory and for
 * the stop. Jobs start in submission order: a large job at the head waits
 * for memory and the jobs behind it wait too (no starvation). */
#include <pthread.h>
#include <stdlib.h>
#include <time.h>

#include "gen_pool.h"

struct svc_gen_pool {
    pthread_mutex_t lock;
    pthread_cond_t cond;
    svc_gen_job *head, *tail;
    uint64_t depth, running, capacity, used, limit, rejected;
    double mean_s;
    int stop;
    int nthreads;
    pthread_t *tids;
};

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void *gen_main(void *arg)
{
    svc_gen_pool *p = arg;
    pthread_mutex_lock(&p->lock);
    for (;;) {
        /* the head job, once its scratch fits beside the running ones */
        while (!(p->head && p->used + p->head->scratch <= p->limit) && !(p->stop && !p->head))
            pthread_cond_wait(&p->cond, &p->lock);
        if (!p->head)
            break;   /* stopping, nothing left */
        svc_gen_job *job = p->head;
        p->head = job->next;
        if (!p->head)
            p->tail = NULL;
        uint64_t scratch = job->scratch;
        p->used += scratch;
        p->running++;
        pthread_mutex_unlock(&p->lock);

        double t0 = now_s();
        job->run(job);   /* the job may be gone after this */
        double dt = now_s() - t0;

        pthread_mutex_lock(&p->lock);
        p->used -= scratch;
        p->running--;
        p->depth--;
        p->mean_s = p->mean_s > 0 ? 0.8 * p->mean_s + 0.2 * dt : dt;
        pthread_cond_broadcast(&p->cond);   /* memory freed: the head may fit now */
    }
    pthread_mutex_unlock(&p->lock);
    return NULL;
}

svc_gen_pool *svc_gen_pool_create(const svc_gen_pool_desc *d)
{
    svc_gen_pool *p = calloc(1, sizeof *p);
    if (!p)
        return NULL;
    int n = d->threads > 0 ? d->threads : 1;
    p->tids = calloc((size_t)n, sizeof *p->tids);
    if (!p->tids) {
        free(p);
        return NULL;
    }
    pthread_mutex_init(&p->lock, NULL);
    pthread_cond_init(&p->cond, NULL);
    p->capacity = d->queue > 0 ? (uint64_t)d->queue : 1;
    p->limit = d->memory;
    for (int i = 0; i < n; i++) {
        if (pthread_create(&p->tids[p->nthreads], NULL, gen_main, p) != 0)
            break;
        p->nthreads++;
    }
    if (!p->nthreads) {
        svc_gen_pool_destroy(p);
        return NULL;
    }
    return p;
}

void svc_gen_pool_stop(svc_gen_pool *p)
{
    if (!p)
        return;
    pthread_mutex_lock(&p->lock);
    int already = p->stop;
    p->stop = 1;
    pthread_cond_broadcast(&p->cond);
    pthread_mutex_unlock(&p->lock);
    if (already)
        return;
    for (int i = 0; i < p->nthreads; i++)
        pthread_join(p->tids[i], NULL);
}

void svc_gen_pool_destroy(svc_gen_pool *p)
{
    if (!p)
        return;
    svc_gen_pool_stop(p);
    pthread_cond_destroy(&p->cond);
    pthread_mutex_destroy(&p->lock);
    free(p->tids);
    free(p);
}

int svc_gen_pool_submit(svc_gen_pool *p, svc_gen_job *job)
{
    if (!p)
        return SVC_GEN_POOL_STOPPED;
    pthread_mutex_lock(&p->lock);
    int ret = SVC_GEN_POOL_QUEUED;
    if (p->stop)
        ret = SVC_GEN_POOL_STOPPED;
    else if (job->scratch > p->limit)
        ret = SVC_GEN_POOL_TOO_BIG;
    else if (p->depth >= p->capacity) {
        ret = SVC_GEN_POOL_FULL;
        p->rejected++;
    } else {
        job->next = NULL;
        if (p->tail)
            p->tail->next = job;
        else
            p->head = job;
        p->tail = job;
        p->depth++;
        pthread_cond_broadcast(&p->cond);
    }
    pthread_mutex_unlock(&p->lock);
    return ret;
}

int svc_gen_pool_try_reserve(svc_gen_pool *p, uint64_t bytes)
{
    pthread_mutex_lock(&p->lock);
    int ok = p->used + bytes <= p->limit;
    if (ok)
        p->used += bytes;
    pthread_mutex_unlock(&p->lock);
    return ok ? 0 : -1;
}

void svc_gen_pool_release(svc_gen_pool *p, uint64_t bytes)
{
    pthread_mutex_lock(&p->lock);
    p->used -= bytes;
    pthread_cond_broadcast(&p->cond);
    pthread_mutex_unlock(&p->lock);
}

void svc_gen_pool_get_stats(svc_gen_pool *p, svc_gen_pool_stats *st)
{
    pthread_mutex_lock(&p->lock);
    st->depth = p->depth;
    st->running = p->running;
    st->capacity = p->capacity;
    st->threads = (uint64_t)p->nthreads;
    st->memory_used = p->used;
    st->memory_limit = p->limit;
    st->rejected = p->rejected;
    st->mean_seconds = p->mean_s;
    pthread_mutex_unlock(&p->lock);
}
