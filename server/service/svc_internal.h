/*
 * svc_internal.h - what the service's files share: the svc structure and
 * the helpers between them. Not for the API layer (it uses svc.h).
 */
#ifndef SVC_INTERNAL_H
#define SVC_INTERNAL_H

#include <pthread.h>
#include <stdatomic.h>

#include "cache.h"
#include "gen_pool.h"
#include "metrics.h"
#include "render_pool.h"
#include "svc.h"

struct svc {
    svc_desc desc;
    svc_store *store;
    svc_cache *cache;
    svc_metrics *metrics;
    /* Filled by the background initialisation; read only once ready. */
    atomic_int ready;
    pthread_mutex_t ready_lock;
    svc_waiter *ready_waiters;
    pthread_t init_tid;
    int init_started;
    ur_assets *assets;            /* NULL when they failed to load */
    char assets_error[UG_ERR_SIZE];
    svc_render_pool *render;
    /* Renders in progress (render.c), for joining. */
    pthread_mutex_t render_lock;
    void *renders_inflight;
    /* Scene generation (scene.c): its threads and the jobs in flight. */
    svc_gen_pool *gen;
    pthread_mutex_t gen_lock;
    void *scenes_inflight;
    /* Memory (memory.c): the resident size once started, the base of the budget. */
    atomic_uint_fast64_t base_bytes;
    /* The built-in defaults, resolved once. */
    svc_defaults defaults;
    ug_image default_map;         /* decoded once at start */
    ug_recipe default_recipe;
    char *default_recipe_json;
    double started;               /* monotonic seconds */
    struct svc_packs *packs;      /* packs.c: the shared asset cache and its janitor */
};

double svc_now(void);

/* The render pool once ready, else NULL. */
svc_render_pool *svc__render_pool(svc *s);

/* uploads.c: a decoded map by resolved id (cached "m:<id>"); *hold is the
 * cache reference to release (NULL for the built-in map). */
svc_status svc__map_acquire(svc *s, const char *map_id, const ug_image **img, svc_cache_entry **hold,
                            char *err);
/* uploads.c: a recipe by resolved id. */
svc_status svc__recipe_load(svc *s, const char *recipe_id, ug_recipe *out, char *err);

/* packs.c: the shared asset cache (created with the service, its janitor
 * thread trimming idle entries started with svc_start, stopped with
 * svc_stop), and its gauges appended to the metrics text. */
int svc__packs_create(svc *s, char *err);
void svc__packs_start(svc *s);
void svc__packs_stop(svc *s);
void svc__packs_destroy(svc *s);
char *svc__packs_metrics(svc *s, char *text);   /* text realloc'd with the asset lines; NULL = OOM */
/* The assets part of the memory budget (svc_memory_get): the decoded files in the shared cache plus
 * the packs the render threads keep uploaded, and their bounds. */
void svc__packs_memory(svc *s, uint64_t *used, uint64_t *limit);
/* world_render.c: the tiles of a world render (selected for its camera,
 * acquired), held while its job runs; *frame points into the hold. */
typedef struct svc_world_hold svc_world_hold;
struct plat_world_frame;
svc_status svc__world_hold(svc *s, const svc_world_render_req *q, svc_world_hold **out,
                           const struct plat_world_frame **frame, char *err);
void svc__world_release(svc *s, svc_world_hold *h);   /* NULL ok */

/* blob.c */
svc_blob *svc__blob_new(uint8_t *data, size_t len);   /* takes data (malloc'd); NULL = OOM (data freed) */

#endif
