/* render.c - renders and GLB exports as cache values, and the join-in state
 * of a job in progress on the render threads (svc.h).
 *
 * One job in progress is shared by every request for the same picture (or
 * the same GLB) that arrives while it runs: they all join its wait list, one
 * job is queued. The render thread publishes the bytes in the cache under
 * the key ("r:..." for a PNG, "g:..." for a GLB) and calls every waiter; the
 * last to leave frees the state. */
#include <pthread.h>
#include <stdatomic.h>
#include <stddef.h>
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
    svc_scene_wait *scene_wait; /* while the scene is being generated */
    svc_waiter scene_waiter;
    ur_assetset *assets;        /* the pack's set, held while the job runs (NULL: built-in) */
    svc_world_hold *world;      /* a world render's tiles, held while the job runs */
    svc_gen_job prep;           /* a world render's new tiles, made on a generation thread */
    svc_cache_entry *result;    /* the PNG in the cache (ok only) */
    atomic_int refs;            /* requests attached */
    svc_waiter *waiters;
    svc_status refused;         /* SVC_OK, or why the job was not run */
    char msg[UG_ERR_SIZE];      /* why, when the scene could not be had */
    char key[SVC_RENDER_KEY_MAX];
    char map_as[65], recipe_as[65];   /* a GLB's ids as the request named them (job.glb points here) */
    struct svc_render_wait *next_inflight;
};

void svc_render_key(svc *s, const svc_render_req *q, char key[SVC_RENDER_KEY_MAX])
{
    const ur_camera *c = &q->camera;
    int n = snprintf(key, SVC_RENDER_KEY_MAX,
             "r:%u:%s:%s:%dx%d:eye=%.9g,%.9g,%.9g:target=%.9g,%.9g,%.9g:fov=%.9g:fit=%u:ao=%d:%s",
             (unsigned)q->ref.seed, q->ref.map_id, q->ref.recipe_id, q->width, q->height,
             (double)c->eye[0], (double)c->eye[1], (double)c->eye[2], (double)c->target[0],
             (double)c->target[1], (double)c->target[2], (double)c->fov_y_deg,
             (unsigned)c->fit, q->ao, svc_render_pool_backend(svc__render_pool(s)));
    if (q->assets && n > 0 && (size_t)n < SVC_RENDER_KEY_MAX)
        snprintf(key + n, SVC_RENDER_KEY_MAX - (size_t)n, ":a=%.64s", q->assets);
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

static void wait_unref(svc *s, svc_render_wait *rw)
{
    if (atomic_fetch_sub(&rw->refs, 1) == 1) {
        svc_cache_release(s->cache, rw->result);
        svc_scene_release(s, rw->scene);
        ur_assetset_release(rw->assets);
        svc__world_release(s, rw->world);
        free(rw->job.png);
        free(rw);
    }
}

/* The job is over (rendered, failed or refused): call every waiter, then
 * drop the reference the render held on itself while in flight. */
static void finish(svc_render_wait *rw)
{
    svc *s = rw->srv;
    if (rw->refused == SVC_OK && rw->job.ok)
        rw->result = publish_png(rw);
    else if (rw->refused == SVC_OK)
        fprintf(stderr, "%s: %s\n", rw->job.kind == SVC_JOB_GLB ? "GLB" : "RENDER", rw->job.err);
    svc_scene_release(s, rw->scene);
    rw->scene = NULL;
    ur_assetset_release(rw->assets);
    rw->assets = NULL;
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
    wait_unref(s, rw);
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

/* The scene is there: queue the render (or finish refused). */
static void submit(svc_render_wait *rw)
{
    svc *s = rw->srv;
    rw->job.scene = svc_scene_get(rw->scene);
    int sub = svc_render_pool_submit(svc__render_pool(s), &rw->job);
    if (sub != SVC_RENDER_POOL_QUEUED) {
        rw->refused = sub == SVC_RENDER_POOL_FULL ? SVC_RENDER_BUSY : SVC_RENDER_UNAVAILABLE;
        if (sub == SVC_RENDER_POOL_FULL)
            svc_metrics_render_rejected(s->metrics);
        finish(rw);
    }
}

/* The scene's generation is over (on a generation thread). */
static void scene_ready(void *user)
{
    svc_render_wait *rw = user;
    svc *s = rw->srv;
    svc_status st = svc_scene_outcome(s, rw->scene_wait, &rw->scene, rw->msg);
    svc_scene_leave(s, rw->scene_wait, &rw->scene_waiter);
    rw->scene_wait = NULL;
    if (st != SVC_OK) {
        rw->refused = st;
        finish(rw);
        return;
    }
    submit(rw);
}

void svc_glb_key(svc *s, const svc_glb_req *q, char key[SVC_RENDER_KEY_MAX])
{
    const svc_scene_ref *r = &q->ref;
    /* variant: which of the two were named "default" (the file's extras) */
    int n = snprintf(key, SVC_RENDER_KEY_MAX, "g:%u:%s:%s:variant=%d:texture=%d:instancing=%d:%s:%s",
                     (unsigned)r->seed, r->map_id, r->recipe_id, r->variant & 3, q->texture, q->instancing,
                     UR_GLTF_FORMAT, svc_render_pool_backend(svc__render_pool(s)));
    if (q->assets && n > 0 && (size_t)n < SVC_RENDER_KEY_MAX)
        snprintf(key + n, SVC_RENDER_KEY_MAX - (size_t)n, ":a=%.64s", q->assets);
}

/* Start the job of `png` or `glb` (one of them), or join the one in
 * progress for key. */
static svc_status start_job(svc *s, const svc_scene_ref *ref, const svc_render_req *png, const svc_glb_req *glb,
                            const char *key, svc_waiter *w, svc_render_wait **wait, char *err)
{
    *wait = NULL;
    if (png) {
        uint64_t pixels = (uint64_t)png->width * (uint64_t)png->height;
        if (pixels > svc_max_render_pixels(s)) {
            ug_errf(err, "a %dx%d render is %llu pixels, over this server's budget of %llu pixels "
                    "(--max-render-pixels)", png->width, png->height, (unsigned long long)pixels,
                    (unsigned long long)svc_max_render_pixels(s));
            return SVC_RENDER_TOO_LARGE;
        }
    }
    svc_render_pool *rp = svc__render_pool(s);
    if (!svc_render_pool_available(rp)) {
        ug_errf(err, "rendering is unavailable on this server: %s", svc_render_pool_error(rp));
        return SVC_RENDER_UNAVAILABLE;
    }
    svc_render_wait *rw = calloc(1, sizeof *rw);
    if (!rw) {
        ug_errf(err, "out of memory");
        return SVC_NOMEM;
    }
    rw->srv = s;
    snprintf(rw->key, sizeof rw->key, "%s", key);
    if (glb) {
        snprintf(rw->map_as, sizeof rw->map_as, "%s", ref->map ? ref->map : "default");
        snprintf(rw->recipe_as, sizeof rw->recipe_as, "%s", ref->recipe ? ref->recipe : "default");
        rw->job.kind = SVC_JOB_GLB;
        rw->job.glb = (ur_gltf_options){.texture = glb->texture, .plain_nodes = !glb->instancing,
                                        .map_id = rw->map_as, .recipe_id = rw->recipe_as};
    } else {
        rw->job.kind = SVC_JOB_PNG;
        rw->job.camera = png->camera;
        rw->job.width = png->width;
        rw->job.height = png->height;
        rw->job.ao = png->ao;
    }
    /* The pack's set (from the shared cache; decoded from the store when it
     * left it), held by the job: a missing pack is this request's error. */
    const char *pack = png ? png->assets : glb->assets;
    if (pack) {
        svc_status ps = svc_pack_acquire(s, pack, &rw->assets, err);
        if (ps != SVC_OK) {
            free(rw);
            return ps;
        }
    }
    rw->job.assets = rw->assets;
    if (glb)
        rw->job.glb.pack = rw->assets;
    rw->job.done = job_done;
    rw->job.user = rw;
    rw->scene_waiter.fn = scene_ready;
    rw->scene_waiter.user = rw;
    atomic_init(&rw->refs, 2);   /* the request, and the render while in flight */
    w->next = NULL;
    rw->waiters = w;
    /* Join the render in progress for the same picture, or be it (from
     * now, later requests join this one while its scene is made). */
    pthread_mutex_lock(&s->render_lock);
    svc_render_wait *other = join_locked(s, key, w);
    if (!other) {
        rw->next_inflight = s->renders_inflight;
        s->renders_inflight = rw;
    }
    pthread_mutex_unlock(&s->render_lock);
    if (other) {
        ur_assetset_release(rw->assets);
        free(rw);
        svc_metrics_render_cache_hit(s->metrics);
        *wait = other;
        return SVC_PENDING;
    }
    *wait = rw;
    /* The scene, from the cache or its generation (never waited for here). */
    /* rw->scene_wait is written before scene_ready can run */
    svc_status st = svc_scene_start(s, ref, &rw->scene_waiter, &rw->scene, &rw->scene_wait, rw->msg);
    if (st == SVC_PENDING)
        return SVC_PENDING;   /* rw may be gone already */
    if (st != SVC_OK) {
        rw->refused = st;
        finish(rw);
        return SVC_PENDING;
    }
    submit(rw);
    return SVC_PENDING;
}

svc_status svc_render_start(svc *s, const svc_render_req *q, const char *key, svc_waiter *w,
                            svc_render_wait **wait, char *err)
{
    return start_job(s, &q->ref, q, NULL, key, w, wait, err);
}

svc_status svc_glb_start(svc *s, const svc_glb_req *q, const char *key, svc_waiter *w,
                         svc_render_wait **wait, char *err)
{
    if (q->texture < UR_GLTF_TEXTURE_MIN || q->texture > UR_GLTF_TEXTURE_MAX ||
        (q->instancing != 0 && q->instancing != 1)) {
        *wait = NULL;
        ug_errf(err, "glb: texture %d outside %d..%d or instancing %d not 0 or 1", q->texture,
                UR_GLTF_TEXTURE_MIN, UR_GLTF_TEXTURE_MAX, q->instancing);
        return SVC_INTERNAL;
    }
    return start_job(s, &q->ref, NULL, q, key, w, wait, err);
}

svc_status svc_render_outcome(svc *s, svc_render_wait *rw, svc_render_result *res, char *err)
{
    memset(res, 0, sizeof *res);
    if (rw->refused == SVC_RENDER_BUSY) {
        ug_errf(err, "render queue is full (%zu jobs); retry later",
                svc_render_pool_capacity(svc__render_pool(s)));
        return SVC_RENDER_BUSY;
    }
    if (rw->refused == SVC_RENDER_UNAVAILABLE) {
        ug_errf(err, "rendering is unavailable: %s", svc_render_pool_error(svc__render_pool(s)));
        return rw->refused;
    }
    if (rw->refused != SVC_OK) {   /* the scene could not be had */
        ug_errf(err, "%s", rw->msg);
        return rw->refused;
    }
    if (!rw->job.ok) {
        ug_errf(err, "%s failed: %s", rw->job.kind == SVC_JOB_GLB ? "glb export" : "render", rw->job.err);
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
    if (rw)
        wait_unref(s, rw);
}

/* A world render's tiles are all held: queue the render (or finish
 * refused). */
static void world_submit(svc_render_wait *rw)
{
    svc *s = rw->srv;
    rw->refused = svc__world_fill(s, rw->world, &rw->job.world, rw->msg);
    if (rw->refused != SVC_OK) {
        finish(rw);
        return;
    }
    int sub = svc_render_pool_submit(svc__render_pool(s), &rw->job);
    if (sub != SVC_RENDER_POOL_QUEUED) {
        rw->refused = sub == SVC_RENDER_POOL_FULL ? SVC_RENDER_BUSY : SVC_RENDER_UNAVAILABLE;
        if (sub == SVC_RENDER_POOL_FULL)
            svc_metrics_render_rejected(s->metrics);
        finish(rw);
    }
}

/* On a generation thread, within the reservation of the largest new tile:
 * make the new tiles one after the other, then queue the render. */
static void world_prep_run(svc_gen_job *job)
{
    svc_render_wait *rw = (svc_render_wait *)((char *)job - offsetof(svc_render_wait, prep));
    world_submit(rw);
}

/* A world render (svc.h): the same join-in and queue as a scene render,
 * with the tiles the camera sees held instead of a scene; the tiles not in
 * the cache are made by one job on the generation threads first. */
svc_status svc_world_render_start(svc *s, const svc_world_render_req *q, const char *key, svc_waiter *w,
                                  svc_render_wait **wait, char *err)
{
    *wait = NULL;
    svc_render_pool *rp = svc__render_pool(s);
    if (!svc_render_pool_available(rp)) {
        ug_errf(err, "rendering is unavailable on this server: %s", svc_render_pool_error(rp));
        return SVC_RENDER_UNAVAILABLE;
    }
    uint64_t pixels = (uint64_t)q->width * (uint64_t)q->height;
    if (pixels > svc_max_render_pixels(s)) {
        ug_errf(err, "a %dx%d render is %llu pixels, over this server's budget of %llu pixels "
                "(--max-render-pixels)", q->width, q->height, (unsigned long long)pixels,
                (unsigned long long)svc_max_render_pixels(s));
        return SVC_RENDER_TOO_LARGE;
    }
    pthread_mutex_lock(&s->render_lock);
    *wait = join_locked(s, key, w);
    pthread_mutex_unlock(&s->render_lock);
    if (*wait) {
        svc_metrics_render_cache_hit(s->metrics);
        return SVC_PENDING;
    }
    svc_render_wait *rw = calloc(1, sizeof *rw);
    if (!rw) {
        ug_errf(err, "out of memory");
        return SVC_NOMEM;
    }
    rw->srv = s;
    snprintf(rw->key, sizeof rw->key, "%s", key);
    /* the selection and the cache lookups only: nothing is generated here */
    svc_status st = svc__world_plan(s, q, &rw->world, err);
    if (st != SVC_OK) {
        free(rw);
        return st;
    }
    rw->job.width = q->width;
    rw->job.height = q->height;
    rw->job.done = job_done;
    rw->job.user = rw;
    atomic_init(&rw->refs, 2);   /* the request, and the render while in flight */
    w->next = NULL;
    rw->waiters = w;
    pthread_mutex_lock(&s->render_lock);
    /* another request may have started the same render meanwhile */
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
    if (!svc__world_missing(rw->world)) {
        world_submit(rw);   /* every tile cached: nothing to generate */
        return SVC_PENDING;
    }
    rw->prep.scratch = svc__world_scratch(rw->world);
    rw->prep.run = world_prep_run;
    int sub = svc_gen_pool_submit(s->gen, &rw->prep);
    if (sub != SVC_GEN_POOL_QUEUED) {
        svc__gen_refusal(s, sub, rw->prep.scratch, "tile", &rw->refused, rw->msg, sizeof rw->msg);
        if (sub == SVC_GEN_POOL_FULL)
            svc_metrics_tile_rejected(s->metrics);
        finish(rw);
    }
    return SVC_PENDING;
}
