/*
 * srv_server.h - the state of one running `understory serve`: configuration
 * and the modules every request handler reaches (store, cache, metrics,
 * assets, renderer). Created by cmd_serve.c, shared read-only by the HTTP
 * threads (the modules do their own locking).
 */
#ifndef SRV_SERVER_H
#define SRV_SERVER_H

#include <pthread.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>

#include "srv_cache.h"
#include "srv_config.h"
#include "srv_metrics.h"
#include "srv_store.h"
#include "ug.h"
#include "ur_assets.h"

struct MHD_Daemon;
struct srv_render;
struct srv_static;
struct srv_request;

typedef struct srv_server {
    srv_config cfg;
    srv_store *store;
    srv_cache *cache;
    srv_metrics *metrics;
    /* Assets and render threads start in the background (texture generation
     * and GL contexts take seconds); until init_done, requests that need them
     * wait suspended in init_waiters. Read these only after init_done. */
    atomic_int init_done;
    pthread_mutex_t init_lock;
    struct srv_request *init_waiters;
    const ur_assets *assets;          /* NULL when the assets failed to load */
    char assets_error[UG_ERR_SIZE];
    struct srv_render *render;
    pthread_mutex_t render_lock;      /* renders in progress, for coalescing */
    void *renders_inflight;
    struct srv_static *statics;

    /* The built-in defaults, resolved once. */
    const uint8_t *default_map_png;
    size_t default_map_len;
    char default_map_id[65];          /* sha256 of the embedded default map */
    ug_image default_map;             /* decoded once at start */
    ug_recipe default_recipe;
    char default_recipe_id[65];
    char *default_recipe_json;        /* canonical JSON of the default recipe */
    char openapi_etag[40];            /* of the embedded OpenAPI document */

    atomic_int inflight;              /* requests between first byte and completion */
    atomic_int stopping;
    double started;                   /* monotonic seconds at start */
    struct MHD_Daemon *daemon;
} srv_server;

/* Monotonic clock, seconds. */
double srv_now(void);

/* The background initialisation is over: resume the waiting requests. */
void srv_server_init_finished(srv_server *s);
/* s->render once initialised, else NULL. */
struct srv_render *srv_server_render(srv_server *s);

#endif
