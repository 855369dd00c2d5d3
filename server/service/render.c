/* render.c - renders as cache values, and the join-in state of a render
 * in progress (svc.h).
 *
 * One render in progress is shared by every request for the same picture
 * that arrives while it runs: they all join its wait list, one job is
 * queued. The render thread publishes the PNG in the cache ("r:<key>") and
 * calls every waiter; the last to leave frees the state. */
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "svc_internal.h"

typedef struct render_png {
    svc_blob *png;
    double ms;
} render_png;

struct svc_render_wait {
    svc_render_job job;
    svc *srv;
    svc_scene *scene;           /* held while the job runs */
    svc_world_hold *world;      /* a world render's tiles, held while the job runs */
    svc_cache_entry *result;    /* the PNG in the cache (ok only) */
    atomic_int refs;            /* requests attached */
    svc_waiter *waiters;
    svc_status refused;         /* SVC_OK, or why the job was not run */
    char key[SVC_RENDER_KEY_MAX];
    struct svc_render_wait *next_inflight;
};

void svc_render_key(svc *s, const svc_render_req *q, char key[SVC_RENDER_KEY_MAX])
{
    const ur_camera *c = &q->camera;
    snprintf(key, SVC_RENDER_KEY_MAX,
             "r:%u:%s:%s:%dx%d:eye=%.9g,%.9g,%.9g:target=%.9g,%.9g,%.9g:fov=%.9g:%s",
             (unsigned)q->ref.seed, q->ref.map_id, q->ref.recipe_id, q->width, q->height,
             (double)c->eye[0], (double)c->eye[1], (double)c->eye[2], (double)c->target[0],
             (double)c->target[1], (double)c->target[2], (double)c->fov_y_deg,
             svc_render_pool_backend(svc__render_pool(s)));
}

static void render_png_free(void *v)
{
    render_png *p = v;
    svc_blob_unref(p->png);
    free(p);
}

static void result_of(svc_cache_entry *e, svc_render_result *res)
{
    render_png *p = svc_cache_value(e);
    svc_blob_ref(p->png);
    res->png = p->png;
    res->ms = p->ms;
}

svc_status svc_render_lookup(svc *s, const char *key, svc_render_result *res)
{
    svc_cache_entry *hit = svc_cache_lookup(s->cache, key);
    if (!hit)
        return SVC_NOT_FOUND;
    result_of(hit, res);
    svc_cache_release(s->cache, hit);
    svc_metrics_render_cache_hit(s->metrics);
    return SVC_OK;
}

static svc_cache_entry *publish_png(svc_render_wait *rw)
{
    svc *s = rw->srv;
    render_png *p = calloc(1, sizeof *p);
    size_t len = rw->job.png_len;
    if (!p) {
        free(rw->job.png);
        rw->job.png = NULL;
        return NULL;
    }
    p->png = svc__blob_new(rw->job.png, len);
    rw->job.png = NULL;
    p->ms = rw->job.seconds * 1e3;
    if (!p->png) {
        free(p);
        return NULL;
    }
    return svc_cache_put(s->cache, rw->key, p, sizeof *p + len, render_png_free);
}

/* The job is over (rendered, failed or refused): call every waiter. */
static void finish(svc_render_wait *rw)
{
    svc *s = rw->srv;
    if (rw->refused == SVC_OK && rw->job.ok)
        rw->result = publish_png(rw);
    else if (rw->refused == SVC_OK)
        fprintf(stderr, "RENDER: %s\n", rw->job.err);
    svc_scene_release(s, rw->scene);
    rw->scene = NULL;
    svc__world_release(s, rw->world);
    rw->world = NULL;
    pthread_mutex_lock(&s->render_lock);
    svc_render_wait **pp = (svc_render_wait **)&s->renders_inflight;
    while (*pp && *pp != rw)
        pp = &(*pp)->next_inflight;
    if (*pp)
        *pp = rw->next_inflight;
    svc_waiter *w = rw->waiters;
    rw->waiters = NULL;
    pthread_mutex_unlock(&s->render_lock);
    while (w) {
        svc_waiter *n = w->next;   /* w may be gone once called */
        w->fn(w->user);
        w = n;
    }
}

static void job_done(svc_render_job *job)
{
    finish((svc_render_wait *)job->user);
}

/* Join the render in progress for key, if any. Lock held. */
static svc_render_wait *join_locked(svc *s, const char *key, svc_waiter *w)
{
    svc_render_wait *x = s->renders_inflight;
    while (x && strcmp(x->key, key))
        x = x->next_inflight;
    if (x) {
        atomic_fetch_add(&x->refs, 1);
        w->next = x->waiters;
        x->waiters = w;
    }
    return x;
}

static svc_render_wait *join(svc *s, const char *key, svc_waiter *w)
{
    pthread_mutex_lock(&s->render_lock);
    svc_render_wait *x = join_locked(s, key, w);
    pthread_mutex_unlock(&s->render_lock);
    if (x)
        svc_metrics_render_cache_hit(s->metrics);
    return x;
}

svc_status svc_render_start(svc *s, const svc_render_req *q, const char *key, svc_waiter *w,
                            svc_render_wait **wait, char *err)
{
    *wait = NULL;
    svc_render_pool *rp = svc__render_pool(s);
    if (!svc_render_pool_available(rp)) {
        ug_errf(err, "rendering is unavailable on this server: %s", svc_render_pool_error(rp));
        return SVC_RENDER_UNAVAILABLE;
    }
    if ((*wait = join(s, key, w)) != NULL)
        return SVC_PENDING;
    svc_render_wait *rw = calloc(1, sizeof *rw);
    if (!rw) {
        ug_errf(err, "out of memory");
        return SVC_NOMEM;
    }
    rw->srv = s;
    snprintf(rw->key, sizeof rw->key, "%s", key);
    svc_status st = svc_scene_acquire(s, &q->ref, &rw->scene, err);
    if (st != SVC_OK) {
        free(rw);
        return st;
    }
    rw->job.scene = svc_scene_get(rw->scene);
    rw->job.camera = q->camera;
    rw->job.width = q->width;
    rw->job.height = q->height;
    rw->job.done = job_done;
    rw->job.user = rw;
    atomic_init(&rw->refs, 1);
    w->next = NULL;
    rw->waiters = w;
    pthread_mutex_lock(&s->render_lock);
    /* The scene may have taken a while: another request may have started
     * the same render meanwhile. */
    svc_render_wait *other = join_locked(s, key, w);
    if (!other) {
        rw->next_inflight = s->renders_inflight;
        s->renders_inflight = rw;
    }
    pthread_mutex_unlock(&s->render_lock);
    if (other) {
        svc_scene_release(s, rw->scene);
        free(rw);
        svc_metrics_render_cache_hit(s->metrics);
        *wait = other;
        return SVC_PENDING;
    }
    *wait = rw;
    int sub = svc_render_pool_submit(rp, &rw->job);
    if (sub != SVC_RENDER_POOL_QUEUED) {
        rw->refused = sub == SVC_RENDER_POOL_FULL ? SVC_RENDER_BUSY : SVC_RENDER_UNAVAILABLE;
        if (sub == SVC_RENDER_POOL_FULL)
            svc_metrics_render_rejected(s->metrics);
        finish(rw);
    }
    return SVC_PENDING;
}

svc_status svc_render_outcome(svc *s, svc_render_wait *rw, svc_render_result *res, char *err)
{
    memset(res, 0, sizeof *res);
    if (rw->refused == SVC_RENDER_BUSY) {
        ug_errf(err, "render queue is full (%zu jobs); retry later",
                svc_render_pool_capacity(svc__render_pool(s)));
        return SVC_RENDER_BUSY;
    }
    if (rw->refused != SVC_OK) {
        ug_errf(err, "rendering is unavailable: %s", svc_render_pool_error(svc__render_pool(s)));
        return rw->refused;
    }
    if (!rw->job.ok) {
        ug_errf(err, "render failed: %s", rw->job.err);
        return SVC_RENDER_FAILED;
    }
    if (!rw->result) {
        ug_errf(err, "out of memory");
        return SVC_NOMEM;
    }
    result_of(rw->result, res);
    return SVC_OK;
}

void svc_render_leave(svc *s, svc_render_wait *rw)
{
    if (rw && atomic_fetch_sub(&rw->refs, 1) == 1) {
        svc_cache_release(s->cache, rw->result);
        svc_scene_release(s, rw->scene);
        svc__world_release(s, rw->world);
        free(rw->job.png);
        free(rw);
    }
}

/* A world render (svc.h): the same join-in and queue as a scene render,
 * with the tiles the camera sees held instead of a scene. */
svc_status svc_world_render_start(svc *s, const svc_world_render_req *q, const char *key, svc_waiter *w,
                                  svc_render_wait **wait, char *err)
{
    *wait = NULL;
    svc_render_pool *rp = svc__render_pool(s);
    if (!svc_render_pool_available(rp)) {
        ug_errf(err, "rendering is unavailable on this server: %s", svc_render_pool_error(rp));
        return SVC_RENDER_UNAVAILABLE;
    }
    if ((*wait = join(s, key, w)) != NULL)
        return SVC_PENDING;
    svc_render_wait *rw = calloc(1, sizeof *rw);
    if (!rw) {
        ug_errf(err, "out of memory");
        return SVC_NOMEM;
    }
    rw->srv = s;
    snprintf(rw->key, sizeof rw->key, "%s", key);
    svc_status st = svc__world_hold(s, q, &rw->world, &rw->job.world, err);
    if (st != SVC_OK) {
        free(rw);
        return st;
    }
    rw->job.width = q->width;
    rw->job.height = q->height;
    rw->job.done = job_done;
    rw->job.user = rw;
    atomic_init(&rw->refs, 1);
    w->next = NULL;
    rw->waiters = w;
    pthread_mutex_lock(&s->render_lock);
    /* the tiles may have taken a while: another request may have started
     * the same render meanwhile */
    svc_render_wait *other = join_locked(s, key, w);
    if (!other) {
        rw->next_inflight = s->renders_inflight;
        s->renders_inflight = rw;
    }
    pthread_mutex_unlock(&s->render_lock);
    if (other) {
        svc__world_release(s, rw->world);
        free(rw);
        svc_metrics_render_cache_hit(s->metrics);
        *wait = other;
        return SVC_PENDING;
    }
    *wait = rw;
    int sub = svc_render_pool_submit(rp, &rw->job);
    if (sub != SVC_RENDER_POOL_QUEUED) {
        rw->refused = sub == SVC_RENDER_POOL_FULL ? SVC_RENDER_BUSY : SVC_RENDER_UNAVAILABLE;
        if (sub == SVC_RENDER_POOL_FULL)
            svc_metrics_render_rejected(s->metrics);
        finish(rw);
    }
    return SVC_PENDING;
}
