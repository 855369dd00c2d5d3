/* render_pool.c - render threads and their bounded queue (render_pool.h). */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "headless.h"
#include "render_pool.h"

struct svc_render_pool {
    pthread_mutex_t lock;
    pthread_cond_t cond;       /* jobs queued / stop / thread started */
    svc_render_job *head, *tail;
    size_t depth;              /* queued + running */
    size_t capacity;
    int stop;
    int nthreads, started, ready;
    pthread_t *tids;
    char backend[128];
    char error[UG_ERR_SIZE];
    const char *want;
    const ur_assets *assets;
    svc_metrics *metrics;
};

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void *render_main(void *arg)
{
    svc_render_pool *r = arg;
    char backend[128] = "", err[UG_ERR_SIZE] = "";
    plat_headless *h = NULL;
    if (r->assets)
        h = plat_headless_create(r->want, r->assets, 0, backend, sizeof backend, err);
    else
        snprintf(err, sizeof err, "renderer assets are unavailable");
    pthread_mutex_lock(&r->lock);
    r->started++;
    if (h) {
        r->ready++;
        if (!r->backend[0])
            snprintf(r->backend, sizeof r->backend, "%s", backend[0] ? backend : "unknown");
    } else if (!r->error[0]) {
        snprintf(r->error, sizeof r->error, "%s", err[0] ? err : "no backend could start");
    }
    pthread_cond_broadcast(&r->cond);
    if (!h) {
        pthread_mutex_unlock(&r->lock);
        return NULL;
    }
    for (;;) {
        while (!r->head && !r->stop)
            pthread_cond_wait(&r->cond, &r->lock);
        if (!r->head && r->stop)
            break;
        svc_render_job *job = r->head;
        r->head = job->next;
        if (!r->head)
            r->tail = NULL;
        pthread_mutex_unlock(&r->lock);

        double t0 = now_s();
        job->err[0] = 0;
        job->png = NULL;
        job->png_len = 0;
        if (job->world)
            job->ok = plat_headless_render_world_png(h, job->world, job->width, job->height, &job->png,
                                                     &job->png_len, job->err) == 0;
        else
            job->ok = plat_headless_render_png(h, job->scene, &job->camera, job->width, job->height,
                                              &job->png, &job->png_len, job->err) == 0;
        job->seconds = now_s() - t0;
        if (!job->ok && !job->err[0])
            snprintf(job->err, sizeof job->err, "render failed");
        if (r->metrics)
            svc_metrics_render(r->metrics, job->seconds, job->ok);

        pthread_mutex_lock(&r->lock);
        r->depth--;
        pthread_mutex_unlock(&r->lock);
        job->done(job);   /* the job may be gone after this */
        pthread_mutex_lock(&r->lock);
    }
    pthread_mutex_unlock(&r->lock);
    plat_headless_destroy(h);
    return NULL;
}

svc_render_pool *svc_render_pool_create(const svc_render_pool_desc *desc)
{
    svc_render_pool *r = calloc(1, sizeof *r);
    if (!r)
        return NULL;
    pthread_mutex_init(&r->lock, NULL);
    pthread_cond_init(&r->cond, NULL);
    r->capacity = desc->queue > 0 ? (size_t)desc->queue : 8;
    r->want = desc->backend ? desc->backend : "auto";
    r->assets = desc->assets;
    r->metrics = desc->metrics;
    if (desc->threads <= 0) {
        snprintf(r->error, sizeof r->error, "rendering disabled (--render-threads 0)");
        return r;
    }
    if (!strcmp(r->want, "none")) {
        snprintf(r->error, sizeof r->error, "rendering disabled (--render-backend none)");
        return r;
    }
    r->tids = calloc((size_t)desc->threads, sizeof *r->tids);
    if (!r->tids) {
        snprintf(r->error, sizeof r->error, "out of memory");
        return r;
    }
    for (int i = 0; i < desc->threads; i++) {
        if (pthread_create(&r->tids[r->nthreads], NULL, render_main, r) != 0) {
            snprintf(r->error, sizeof r->error, "cannot start a render thread");
            break;
        }
        r->nthreads++;
    }
    pthread_mutex_lock(&r->lock);
    while (r->started < r->nthreads)
        pthread_cond_wait(&r->cond, &r->lock);
    if (r->ready)
        r->error[0] = 0;
    pthread_mutex_unlock(&r->lock);
    return r;
}

void svc_render_pool_stop(svc_render_pool *r)
{
    if (!r)
        return;
    pthread_mutex_lock(&r->lock);
    int already = r->stop;
    r->stop = 1;
    pthread_cond_broadcast(&r->cond);
    pthread_mutex_unlock(&r->lock);
    if (already)
        return;
    for (int i = 0; i < r->nthreads; i++)
        pthread_join(r->tids[i], NULL);
    /* Jobs left when no thread could run them: complete them as failures. */
    pthread_mutex_lock(&r->lock);
    svc_render_job *j = r->head;
    r->head = r->tail = NULL;
    r->ready = 0;
    pthread_mutex_unlock(&r->lock);
    while (j) {
        svc_render_job *n = j->next;
        j->ok = 0;
        snprintf(j->err, sizeof j->err, "server shutting down");
        j->done(j);
        j = n;
    }
}

void svc_render_pool_destroy(svc_render_pool *r)
{
    if (!r)
        return;
    svc_render_pool_stop(r);
    free(r->tids);
    pthread_cond_destroy(&r->cond);
    pthread_mutex_destroy(&r->lock);
    free(r);
}

int svc_render_pool_available(const svc_render_pool *r)
{
    return r && !r->stop ? r->ready : 0;
}

const char *svc_render_pool_backend(const svc_render_pool *r)
{
    return r ? r->backend : "";
}

const char *svc_render_pool_error(const svc_render_pool *r)
{
    return r ? r->error : "rendering not configured";
}

size_t svc_render_pool_depth(svc_render_pool *r)
{
    if (!r)
        return 0;
    pthread_mutex_lock(&r->lock);
    size_t d = r->depth;
    pthread_mutex_unlock(&r->lock);
    return d;
}

size_t svc_render_pool_capacity(const svc_render_pool *r)
{
    return r ? r->capacity : 0;
}

int svc_render_pool_submit(svc_render_pool *r, svc_render_job *job)
{
    if (!r || !r->ready)
        return SVC_RENDER_POOL_UNAVAILABLE;
    pthread_mutex_lock(&r->lock);
    if (r->stop) {
        pthread_mutex_unlock(&r->lock);
        return SVC_RENDER_POOL_UNAVAILABLE;
    }
    if (r->depth >= r->capacity) {
        pthread_mutex_unlock(&r->lock);
        return SVC_RENDER_POOL_FULL;
    }
    job->next = NULL;
    if (r->tail)
        r->tail->next = job;
    else
        r->head = job;
    r->tail = job;
    r->depth++;
    pthread_cond_signal(&r->cond);
    pthread_mutex_unlock(&r->lock);
    return SVC_RENDER_POOL_QUEUED;
}
