/* render_pool.c - render threads and their bounded queue (render_pool.h). */
#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "headless.h"
#include "render_pool.h"
#include "svc.h"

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
    uint64_t held;             /* svc_render_bytes kept by the threads' renderers */
    double asset_idle_s;
    size_t asset_sets, asset_bytes;   /* uploaded packs, summed over the threads */
};

/* This thread's uploaded packs into the pool's sums. Lock held. */
static void publish_asset_stats(svc_render_pool *r, plat_headless *h, size_t *sets, size_t *bytes)
{
    ur_renderer_asset_stats st;
    plat_headless_asset_stats(h, &st);
    r->asset_sets = r->asset_sets - *sets + (size_t)st.sets;
    r->asset_bytes = r->asset_bytes - *bytes + st.bytes;
    *sets = (size_t)st.sets;
    *bytes = st.bytes;
}

/* Wait for a job or stop; with idle packs to drop, wake up to drop them.
 * Lock held. */
static void wait_for_job(svc_render_pool *r, plat_headless *h, size_t *sets, size_t *bytes)
{
    while (!r->head && !r->stop) {
        if (r->asset_idle_s <= 0 || *sets == 0) {
            pthread_cond_wait(&r->cond, &r->lock);
            continue;
        }
        double period = r->asset_idle_s / 4 < 0.25 ? 0.25 : r->asset_idle_s / 4;
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        double t = (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9 + (period > 30 ? 30 : period);
        ts.tv_sec = (time_t)t;
        ts.tv_nsec = (long)((t - (double)ts.tv_sec) * 1e9);
        if (pthread_cond_timedwait(&r->cond, &r->lock, &ts) == ETIMEDOUT && !r->head && !r->stop) {
            pthread_mutex_unlock(&r->lock);
            plat_headless_trim_assets(h, r->asset_idle_s);
            pthread_mutex_lock(&r->lock);
            publish_asset_stats(r, h, sets, bytes);
        }
    }
}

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
    uint64_t kept = 0;   /* svc_render_bytes this thread's renderer holds */
    size_t my_sets = 0, my_bytes = 0;
    for (;;) {
        wait_for_job(r, h, &my_sets, &my_bytes);
        if (!r->head && r->stop)
            break;
        svc_render_job *job = r->head;
        r->head = job->next;
        if (!r->head)
            r->tail = NULL;
        /* a GLB bakes its ground into a texture x texture framebuffer */
        uint64_t pixels = job->kind == SVC_JOB_GLB ? (uint64_t)job->glb.texture * (uint64_t)job->glb.texture
                                                   : (uint64_t)job->width * (uint64_t)job->height;
        uint64_t cells = 0, inst = 0;
        if (job->world) {   /* a world render: every tile it draws */
            for (int i = 0; i < job->world->count; i++) {
                const ur_scene_data *d = &job->world->tiles[i].data;
                cells += (uint64_t)d->width * (uint64_t)d->height;
                for (int k = 0; k < UG_KIND_COUNT; k++)
                    inst += (uint64_t)d->foliage[k].count;
            }
        } else {
            cells = (uint64_t)job->scene->width * (uint64_t)job->scene->height;
            for (int k = 0; k < UG_KIND_COUNT; k++)
                inst += (uint64_t)job->scene->foliage[k].count;
        }
        /* this thread now holds what this render needs, instead of what it kept */
        uint64_t need = svc_render_bytes(pixels, cells, inst);
        r->held = r->held - kept + need;
        kept = need;
        pthread_mutex_unlock(&r->lock);

        double t0 = now_s();
        job->err[0] = 0;
        job->png = NULL;
        job->png_len = 0;
        if (!h)   /* lost after a large render: try again */
            h = plat_headless_create(r->want, r->assets, 0, NULL, 0, job->err);
        int glb = job->kind == SVC_JOB_GLB;
        /* Every job names its assets: a pack, or NULL for the built-in ones
         * (a GLB job's options carry the same pack: ur_renderer_glb). */
        if (glb)
            job->ok = h && plat_headless_glb(h, job->scene, &job->glb, &job->png, &job->png_len, job->err) == 0;
        else if (job->world)
            job->ok = h && plat_headless_use_assets(h, NULL, job->err) == 0 &&
                      plat_headless_render_world_png(h, job->world, job->width, job->height, &job->png,
                                                     &job->png_len, job->err) == 0;
        else
            job->ok = h && plat_headless_use_assets(h, job->assets, job->err) == 0 &&
                      plat_headless_render_png(h, job->scene, &job->camera, job->width, job->height, job->ao,
                                               &job->png, &job->png_len, job->err) == 0;
        job->seconds = now_s() - t0;
        if (r->asset_idle_s > 0)
            plat_headless_trim_assets(h, r->asset_idle_s);
        if (!job->ok && !job->err[0])
            snprintf(job->err, sizeof job->err, glb ? "glb export failed" : "render failed");
        if (r->metrics && glb)
            svc_metrics_glb(r->metrics, job->seconds, job->ok);
        else if (r->metrics)
            svc_metrics_render(r->metrics, job->seconds, job->ok);
        pthread_mutex_lock(&r->lock);
        r->depth--;
        publish_asset_stats(r, h, &my_sets, &my_bytes);
        pthread_mutex_unlock(&r->lock);
        job->done(job);   /* the job may be gone after this */

        /* Large framebuffers and scenes are not kept for the next render:
         * the context goes and a new one is made (a few hundred ms, after
         * the answer): Mesa keeps a deleted renderbuffer's storage for as
         * long as its context lives. */
        if (pixels > SVC_RENDER_KEEP_PIXELS || cells > SVC_RENDER_KEEP_CELLS) {
            plat_headless_destroy(h);
            h = plat_headless_create(r->want, r->assets, 0, NULL, 0, err);
            if (!h)
                fprintf(stderr, "RENDER: a new context after a large render failed: %s\n", err);
            pthread_mutex_lock(&r->lock);
            r->held -= kept;
            kept = 0;
            publish_asset_stats(r, h, &my_sets, &my_bytes);   /* the old context's uploads are gone */
            pthread_mutex_unlock(&r->lock);
        }
        pthread_mutex_lock(&r->lock);
    }
    r->held -= kept;
    r->asset_sets -= my_sets;
    r->asset_bytes -= my_bytes;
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
    r->asset_idle_s = desc->asset_idle_s;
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

uint64_t svc_render_pool_target_bytes(svc_render_pool *r)
{
    if (!r)
        return 0;
    pthread_mutex_lock(&r->lock);
    uint64_t b = r->held;
    pthread_mutex_unlock(&r->lock);
    return b;
}

void svc_render_pool_asset_stats(const svc_render_pool *r, size_t *sets, size_t *bytes)
{
    *sets = 0;
    *bytes = 0;
    if (!r)
        return;
    svc_render_pool *w = (svc_render_pool *)r;   /* the lock only */
    pthread_mutex_lock(&w->lock);
    *sets = w->asset_sets;
    *bytes = w->asset_bytes;
    pthread_mutex_unlock(&w->lock);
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
