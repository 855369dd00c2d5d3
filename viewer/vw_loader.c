/* vw_loader.c - scene (and asset) loading on a worker thread. See vw_loader.h. */
#include "vw_loader.h"

#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vw_assets.h"
#include "ug.h"

struct vw_loader {
    vw_loader_desc desc;
    pthread_t thread;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    _Atomic int cancel;       /* aborts the transfer in flight */
    int stop;
    int pending;              /* a request waits */
    uint32_t pending_seed;
    int pending_assets;
    int running;              /* the worker is on a request */
    int done;                 /* `result` holds a finished one */
    vw_load_result result;
};

static void result_free(vw_load_result *r)
{
    vw_scene_destroy(r->scene);
    ur_assets_destroy(r->assets);
    ur_assetset_release(r->pack);
    memset(r, 0, sizeof *r);
}

/* ur_assets fetch callback: GET <server>/assets/<path>. */
#define ASSET_MAX_BYTES (64u << 20)
static int fetch_asset(void *user, const char *path, uint8_t **data, size_t *len, char *err)
{
    const vw_loader *l = user;
    for (const char *p = path; *p; p++) {
        int ok = (*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') ||
                 *p == '/' || *p == '.' || *p == '_' || *p == '-';
        if (!ok || (p[0] == '.' && p[1] == '.')) {
            ug_errf(err, "asset path '%s' has characters outside [A-Za-z0-9/._-]", path);
            return -1;
        }
    }
    char url[2048];
    size_t sl = strlen(l->desc.server);
    while (sl && l->desc.server[sl - 1] == '/')
        sl--;
    int n = snprintf(url, sizeof url, "%.*s/assets/%s", (int)sl, l->desc.server, path);
    if (n < 0 || (size_t)n >= sizeof url) {
        ug_errf(err, "asset URL too long");
        return -1;
    }
    return vw_http_get(&l->desc.http, url, ASSET_MAX_BYTES, data, len, NULL, err);
}

/* One request, on the worker, without the lock. The scene first (so a server
 * that is down is reported by the scene URL), then the assets. */
static void load(vw_loader *l, uint32_t seed, int with_assets, vw_load_result *r)
{
    memset(r, 0, sizeof *r);
    r->seed = seed;
    const vw_loader_desc *d = &l->desc;
    int rc = d->local ? vw_scene_generate(seed, d->map_img, d->recipe_local, d->map_name,
                                          d->recipe_name, &r->scene, r->err)
                      : vw_scene_fetch(&d->http, d->server, seed, d->map, d->recipe, &r->scene,
                                       r->err);
    if (rc == 0 && with_assets) {
        ur_assets_desc ad = {0};
        if (d->local) {
            ad.texture_dir = d->texture_dir;
        } else {
            ad.fetch = fetch_asset;
            ad.fetch_user = l;
        }
        char e[UG_ERR_SIZE] = "";
        r->assets = ur_assets_create(&ad, e);
        if (!r->assets) {
            ug_errf(r->err, "%s", e[0] ? e : "assets: could not be loaded");
            rc = -1;
        }
        /* --assets: the pack, with the assets it draws over */
        if (rc == 0 && d->assets && vw_assets_load(&d->http, d->server, d->assets, &r->pack, r->err))
            rc = -1;
    }
    if (rc) {
        if (!r->err[0])
            ug_errf(r->err, "loading seed %u failed", (unsigned)seed);
        vw_scene_destroy(r->scene);
        ur_assets_destroy(r->assets);
        ur_assetset_release(r->pack);
        r->scene = NULL;
        r->assets = NULL;
        r->pack = NULL;
    }
}

static void *worker(void *arg)
{
    vw_loader *l = arg;
    pthread_mutex_lock(&l->mu);
    for (;;) {
        while (!l->pending && !l->stop)
            pthread_cond_wait(&l->cv, &l->mu);
        if (l->stop)
            break;
        uint32_t seed = l->pending_seed;
        int with_assets = l->pending_assets;
        l->pending = 0;
        l->running = 1;
        atomic_store(&l->cancel, 0);
        pthread_mutex_unlock(&l->mu);

        vw_load_result r;
        load(l, seed, with_assets, &r);

        pthread_mutex_lock(&l->mu);
        l->running = 0;
        if (l->pending || l->stop) {
            /* superseded: a newer request keeps the asset wish of this one */
            if (l->pending && with_assets)
                l->pending_assets = 1;
            result_free(&r);
            continue;
        }
        if (l->done)
            result_free(&l->result);
        l->result = r;
        l->done = 1;
        pthread_cond_broadcast(&l->cv);
    }
    pthread_mutex_unlock(&l->mu);
    return NULL;
}

vw_loader *vw_loader_create(const vw_loader_desc *desc, char *err)
{
    vw_loader *l = calloc(1, sizeof *l);
    if (!l) {
        ug_errf(err, "out of memory");
        return NULL;
    }
    l->desc = *desc;
    l->desc.http.cancel = &l->cancel;
    atomic_init(&l->cancel, 0);
    pthread_mutex_init(&l->mu, NULL);
    pthread_cond_init(&l->cv, NULL);
    if (pthread_create(&l->thread, NULL, worker, l)) {
        ug_errf(err, "cannot start the loader thread");
        pthread_cond_destroy(&l->cv);
        pthread_mutex_destroy(&l->mu);
        free(l);
        return NULL;
    }
    return l;
}

void vw_loader_destroy(vw_loader *l)
{
    if (!l)
        return;
    pthread_mutex_lock(&l->mu);
    l->stop = 1;
    atomic_store(&l->cancel, 1);
    pthread_cond_broadcast(&l->cv);
    pthread_mutex_unlock(&l->mu);
    pthread_join(l->thread, NULL);
    if (l->done)
        result_free(&l->result);
    pthread_cond_destroy(&l->cv);
    pthread_mutex_destroy(&l->mu);
    free(l);
}

void vw_loader_request(vw_loader *l, uint32_t seed, int with_assets)
{
    pthread_mutex_lock(&l->mu);
    if (l->pending && l->pending_assets)
        with_assets = 1;  /* an earlier wish for assets is not dropped */
    if (l->done) {        /* an unread older result is stale now */
        if (l->result.assets)
            with_assets = 1;
        result_free(&l->result);
        l->done = 0;
    }
    l->pending = 1;
    l->pending_seed = seed;
    l->pending_assets = with_assets;
    if (l->running)
        atomic_store(&l->cancel, 1);
    pthread_cond_broadcast(&l->cv);
    pthread_mutex_unlock(&l->mu);
}

int vw_loader_poll(vw_loader *l, vw_load_result *out)
{
    pthread_mutex_lock(&l->mu);
    int got = l->done;
    if (got) {
        *out = l->result;
        memset(&l->result, 0, sizeof l->result);
        l->done = 0;
    }
    pthread_mutex_unlock(&l->mu);
    return got;
}

void vw_loader_wait(vw_loader *l, vw_load_result *out)
{
    pthread_mutex_lock(&l->mu);
    while (!l->done)
        pthread_cond_wait(&l->cv, &l->mu);
    *out = l->result;
    memset(&l->result, 0, sizeof l->result);
    l->done = 0;
    pthread_mutex_unlock(&l->mu);
}

int vw_loader_busy(vw_loader *l)
{
    pthread_mutex_lock(&l->mu);
    int busy = l->pending || l->running;
    pthread_mutex_unlock(&l->mu);
    return busy;
}
