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
/* world_render.c: the tiles of a world render, held while its job runs.
 * Planned on the request's thread (svc__world_plan: the recipe, the
 * tiles the camera sees, those in the cache held at once, the others'
 * cost checked against the ceiling: SVC_TOO_COSTLY), then filled
 * (svc__world_fill: the new tiles generated one after the other, on a
 * generation thread within a reservation of svc__world_scratch bytes, or at
 * once when there are none); *frame points into the hold. */
typedef struct svc_world_hold svc_world_hold;
struct plat_world_frame;
svc_status svc__world_plan(svc *s, const svc_world_render_req *q, svc_world_hold **out, char *err);
int svc__world_missing(const svc_world_hold *h);           /* tiles not in the cache when planned */
uint64_t svc__world_scratch(const svc_world_hold *h);      /* the most one of them reserves */
svc_status svc__world_fill(svc *s, svc_world_hold *h, const struct plat_world_frame **frame, char *err);
void svc__world_release(svc *s, svc_world_hold *h);   /* NULL ok */

/* scene.c: generation jobs. One job per cache key being made ("s:..." a
 * scene, "t:..." a world tile) on the generation pool (gen_pool.h), shared
 * by every request for that key that arrives while it is queued or running:
 * they join its waiters (the list is s->scenes_inflight, under gen_lock).
 * A job's run acquires its key in the cache (single flight: a producer in
 * progress elsewhere, such as a world render's preparation, is waited for,
 * not repeated) and calls produce when it is the producer. */
#define SVC_GEN_KEY_MAX 200
typedef struct svc_gen_wait svc_gen_wait;
struct svc_gen_wait {
    svc_gen_job job;            /* first: the pool's job is the wait */
    svc *srv;
    char key[SVC_GEN_KEY_MAX];
    /* what to make, set by the starter, read by produce on a pool thread */
    svc_tile_ref what;          /* what.scene: ids resolved; map/recipe point at map_as/recipe_as or NULL */
    char map_as[65], recipe_as[65];
    ug_recipe recipe;
    svc_status (*produce)(svc *s, svc_cache_entry *e, svc_gen_wait *w, char *err);  /* publish or fail e */
    void (*rejected)(svc_metrics *m);   /* counts a refusal for a full queue; NULL ok */
    const char *noun;           /* "scene", "tile": in the refusal messages */
    /* the join-in (gen_lock) */
    int refs;                   /* requests attached + 1 while queued or running */
    int done;
    svc_waiter *waiters;
    svc_status status;
    char msg[UG_ERR_SIZE];
    svc_cache_entry *entry;     /* the value (status SVC_OK), held until freed */
    svc_gen_wait *next_inflight;
};
/* The entry of key now (SVC_OK, *hit referenced), or the job in flight for
 * it joined by waiter (SVC_PENDING, *wait), else SVC_NOT_FOUND. */
svc_status svc__gen_find(svc *s, const char *key, svc_waiter *waiter, svc_cache_entry **hit,
                         svc_gen_wait **wait);
/* Queue w (calloc'd; key, what, recipe, job.scratch, produce, rejected,
 * noun filled) for waiter: 1. Or join the job for the same key another
 * request queued meanwhile (w freed): 0. Either way *wait is what waiter
 * waits on; a refusal (queue full: SVC_GEN_BUSY, scratch over the budget:
 * SVC_TOO_COSTLY) is its outcome, and waiter may be called before this
 * returns. */
int svc__gen_submit(svc *s, svc_gen_wait *w, svc_waiter *waiter, svc_gen_wait **wait);
/* After the waiter's call: SVC_OK with *out referenced, or the error. */
svc_status svc__gen_outcome(svc *s, svc_gen_wait *w, svc_cache_entry **out, char *err);
void svc__gen_leave(svc *s, svc_gen_wait *w, svc_waiter *waiter);   /* NULL ok */
/* The status and message of a refused svc_gen_pool_submit (sub). */
void svc__gen_refusal(svc *s, int sub, uint64_t scratch, const char *noun, svc_status *st, char *msg,
                      size_t msg_size);
/* 1 when the map's decoded image needs no decoding (built-in or cached). */
int svc__map_cached(svc *s, const char *map_id);
/* A waiter to block on (the blocking forms; never on a generation thread). */
typedef struct svc_blocking {
    svc_waiter w;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    int done;
} svc_blocking;
void svc__blocking_init(svc_blocking *b);
void svc__blocking_wait(svc_blocking *b);
void svc__blocking_destroy(svc_blocking *b);

/* tiles.c: a tile made now on the calling generation thread, within its
 * job's reservation (a world render's preparation): from the cache, or
 * generated (single flight through the cache). ref->scene resolved, recipe
 * its loaded recipe (passed ug_world_validate). */
svc_status svc__tile_make(svc *s, const svc_tile_ref *ref, const ug_recipe *recipe, svc_tile **out,
                          char *err);
/* tiles.c: the tile if it is in the cache now (no metrics), else NULL. */
svc_tile *svc__tile_cached(svc *s, const svc_tile_ref *ref);

/* blob.c */
svc_blob *svc__blob_new(uint8_t *data, size_t len);   /* takes data (malloc'd); NULL = OOM (data freed) */

#endif
