/* svc.c - the service's life, readiness, health and metrics (svc.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "svc_internal.h"

double svc_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

svc_status svc_status_of_store(int st)
{
    switch (st) {
    case SVC_STORE_OK: return SVC_OK;
    case SVC_STORE_EXISTS: return SVC_EXISTS;
    case SVC_STORE_NOTFOUND: return SVC_NOT_FOUND;
    case SVC_STORE_FULL: return SVC_QUOTA;
    case SVC_STORE_UNAVAILABLE: return SVC_STORE_DOWN;
    case SVC_STORE_NOSPACE: return SVC_DISK_FULL;
    default: return SVC_STORE_FAILED;
    }
}

svc *svc_create(const svc_desc *desc, char *err)
{
    svc *s = calloc(1, sizeof *s);
    if (!s) {
        ug_errf(err, "out of memory");
        return NULL;
    }
    s->desc = *desc;
    s->started = svc_now();
    atomic_init(&s->ready, 0);
    pthread_mutex_init(&s->ready_lock, NULL);
    pthread_mutex_init(&s->render_lock, NULL);
    pthread_mutex_init(&s->gen_lock, NULL);
    atomic_init(&s->base_bytes, 0);
    char e[UG_ERR_SIZE] = "";
    svc_defaults *d = &s->defaults;
    d->map_png = ug_default_map_png(&d->map_len);
    if (!d->map_png || ug_png_decode(d->map_png, d->map_len, &s->default_map, e) != UG_OK) {
        ug_errf(err, "the built-in default map does not decode: %s", e);
        goto fail;
    }
    ug_sha256_hex(d->map_png, d->map_len, d->map_id);
    ug_recipe_default(&s->default_recipe);
    ug_recipe_id(&s->default_recipe, d->recipe_id);
    s->default_recipe_json = ug_recipe_to_json(&s->default_recipe, 0);
    d->recipe_json = s->default_recipe_json;
    s->store = svc_store_open(&desc->store, e);
    if (!s->store) {
        ug_errf(err, "%s", e);
        goto fail;
    }
    s->cache = svc_cache_create(desc->cache_bytes);
    s->metrics = svc_metrics_create(desc->route_labels, desc->nroute_labels);
    s->gen = svc_gen_pool_create(&(svc_gen_pool_desc){
        .threads = desc->gen_workers > 0 ? desc->gen_workers : 1,
        .queue = desc->gen_queue > 0 ? desc->gen_queue : 8,
        .memory = desc->gen_memory ? desc->gen_memory : (256ull << 20)});
    if (!s->default_recipe_json || !s->cache || !s->metrics || !s->gen) {
        ug_errf(err, "out of memory");
        goto fail;
    }
    if (svc__packs_create(s, err))
        goto fail;
    return s;
fail:
    svc_destroy(s);
    return NULL;
}

/* Background: assets, then render threads (which need them). */
static void *init_main(void *arg)
{
    svc *s = arg;
    ur_assets_desc ad = {.texture_dir = s->desc.textures};
    double t0 = svc_now();
    s->assets = ur_assets_create(&ad, s->assets_error);
    double t_assets = svc_now() - t0;
    if (!s->assets) {
        if (!s->assets_error[0])
            snprintf(s->assets_error, sizeof s->assets_error, "unknown error");
        fprintf(stderr, "ASSETS: unavailable (%s): /assets/ answers 503, rendering is off\n",
                s->assets_error);
    } else {
        fprintf(stderr, "ASSETS: %zu files in %.0f ms\n", ur_assets_count(s->assets), t_assets * 1e3);
    }
    svc_render_pool_desc rd = {
        .backend = s->desc.render_backend,
        .threads = s->desc.render_threads,
        .queue = s->desc.render_queue,
        .assets = s->assets,
        .metrics = s->metrics,
        .asset_idle_s = s->desc.asset_idle_s,
    };
    t0 = svc_now();
    s->render = svc_render_pool_create(&rd);
    if (svc_render_pool_available(s->render))
        fprintf(stderr, "RENDER: %d thread(s) on %s, queue %d, started in %.0f ms\n",
                svc_render_pool_available(s->render), svc_render_pool_backend(s->render),
                s->desc.render_queue, (svc_now() - t0) * 1e3);
    else
        fprintf(stderr, "RENDER: unavailable (%s): render.png answers 503\n",
                svc_render_pool_error(s->render));
    /* What the process holds once started (program, libraries, GL driver,
     * assets): the fixed part of the memory budget (memory.c). */
    atomic_store(&s->base_bytes, svc_memory_peak_now());
    pthread_mutex_lock(&s->ready_lock);
    atomic_store(&s->ready, 1);
    svc_waiter *w = s->ready_waiters;
    s->ready_waiters = NULL;
    pthread_mutex_unlock(&s->ready_lock);
    while (w) {
        svc_waiter *n = w->next;   /* w may be gone once called */
        w->fn(w->user);
        w = n;
    }
    return NULL;
}

int svc_start(svc *s, char *err)
{
    if (pthread_create(&s->init_tid, NULL, init_main, s) != 0) {
        ug_errf(err, "cannot start the initialisation thread");
        return -1;
    }
    s->init_started = 1;
    svc__packs_start(s);
    return 0;
}

void svc_stop(svc *s)
{
    if (!s)
        return;
    if (s->init_started) {
        pthread_join(s->init_tid, NULL);   /* parked requests are resumed when it ends */
        s->init_started = 0;
    }
    /* Queued generations finish (their waiters are called, renders among
     * them queue their jobs), then the render threads finish theirs. */
    svc_gen_pool_stop(s->gen);
    svc_render_pool_stop(s->render);
    svc__packs_stop(s);
}

void svc_destroy(svc *s)
{
    if (!s)
        return;
    svc_stop(s);
    svc_gen_pool_destroy(s->gen);
    svc_render_pool_destroy(s->render);   /* its jobs release their asset sets */
    svc__packs_destroy(s);
    ur_assets_destroy(s->assets);
    svc_cache_destroy(s->cache);
    svc_metrics_destroy(s->metrics);
    svc_store_close(s->store);
    free(s->default_recipe_json);
    ug_image_free(&s->default_map);
    pthread_mutex_destroy(&s->ready_lock);
    pthread_mutex_destroy(&s->render_lock);
    pthread_mutex_destroy(&s->gen_lock);
    free(s);
}

int svc_ready(const svc *s)
{
    return atomic_load(&((svc *)s)->ready);
}

int svc_when_ready(svc *s, svc_waiter *w)
{
    if (atomic_load(&s->ready))
        return 0;
    pthread_mutex_lock(&s->ready_lock);
    if (atomic_load(&s->ready)) {
        pthread_mutex_unlock(&s->ready_lock);
        return 0;
    }
    w->next = s->ready_waiters;
    s->ready_waiters = w;
    pthread_mutex_unlock(&s->ready_lock);
    return 1;
}

svc_render_pool *svc__render_pool(svc *s)
{
    return atomic_load(&s->ready) ? s->render : NULL;
}

const ur_assets *svc_assets(svc *s, const char **why)
{
    if (!atomic_load(&s->ready)) {
        *why = "starting";
        return NULL;
    }
    *why = s->assets_error;
    return s->assets;
}

const svc_defaults *svc_get_defaults(const svc *s)
{
    return &s->defaults;
}

void svc_get_health(svc *s, svc_health *h)
{
    memset(h, 0, sizeof *h);
    size_t cnt = 0;
    uint64_t bytes = 0;
    h->starting = !atomic_load(&s->ready);
    h->store_backend = svc_store_backend(s->store);
    h->store_ok = svc_store_stats(s->store, SVC_BUCKET_MAPS, &cnt, &bytes, h->store_error) == SVC_STORE_OK;
    svc_render_pool *rp = svc__render_pool(s);
    h->render_threads = svc_render_pool_available(rp);
    h->render_ok = h->render_threads > 0;
    h->render_backend = h->render_ok ? svc_render_pool_backend(rp) : "none";
    h->render_error = h->starting ? "starting" : svc_render_pool_error(rp);
    h->assets_ok = !h->starting && s->assets != NULL;
    h->assets_error = h->starting ? "starting" : s->assets_error;
    h->uptime_s = svc_now() - s->started;
}

char *svc_metrics_text(svc *s, const svc_http_figures *http)
{
    svc_metrics_gauges g;
    memset(&g, 0, sizeof g);
    svc_cache_stats cs;
    svc_cache_get_stats(s->cache, &cs);
    g.cache_bytes = cs.bytes;
    g.cache_held = cs.held;
    g.cache_entries = cs.entries;
    g.cache_capacity = cs.capacity;
    g.cache_evictions = cs.evictions;
    char err[UG_ERR_SIZE];
    size_t n = 0;
    uint64_t b = 0;
    if (svc_store_stats(s->store, SVC_BUCKET_MAPS, &n, &b, err) == SVC_STORE_OK) {
        g.maps_count = n;
        g.maps_bytes = b;
    }
    if (svc_store_stats(s->store, SVC_BUCKET_RECIPES, &n, &b, err) == SVC_STORE_OK) {
        g.recipes_count = n;
        g.recipes_bytes = b;
    }
    svc_render_pool *rp = svc__render_pool(s);
    g.render_queue_depth = svc_render_pool_depth(rp);
    g.render_queue_capacity = svc_render_pool_capacity(rp);
    g.render_threads_ready = (uint64_t)svc_render_pool_available(rp);
    svc_gen_pool_stats gs;
    svc_gen_pool_get_stats(s->gen, &gs);
    g.gen_queue_depth = gs.depth;
    g.gen_queue_capacity = gs.capacity;
    g.gen_running = gs.running;
    g.gen_workers = gs.threads;
    g.inflight_requests = http && http->inflight > 0 ? (uint64_t)http->inflight : 0;
    g.connections = http ? http->connections : 0;
    _Static_assert(SVC_MEM_PARTS == SVC_METRICS_MEM_PARTS, "metrics.h names every memory part");
    svc_memory mem;
    svc_memory_get(s, http, &mem);
    for (int i = 0; i < SVC_MEM_PARTS; i++) {
        g.memory_used[i] = mem.used[i];
        g.memory_limit[i] = mem.limit[i];
    }
    g.memory_budget = mem.budget;
    g.memory_names = svc_memory_part_names;
    return svc__packs_metrics(s, svc_metrics_text_of(s->metrics, &g));
}

unsigned svc_retry_after(svc *s, svc_status st)
{
    if (st != SVC_GEN_BUSY)
        return 1;
    /* about the time for one of the jobs ahead to end */
    svc_gen_pool_stats gs;
    svc_gen_pool_get_stats(s->gen, &gs);
    double t = gs.mean_seconds * (double)(gs.depth ? gs.depth : 1) / (double)(gs.threads ? gs.threads : 1);
    return t < 1.0 ? 1u : t > 60.0 ? 60u : (unsigned)(t + 0.999);
}

void svc_count_request(svc *s, const char *route_label, unsigned status, double seconds)
{
    svc_metrics_request(s->metrics, route_label, status, seconds);
}

void svc_count_upload_rejected(svc *s)
{
    svc_metrics_upload_rejected(s->metrics);
}
