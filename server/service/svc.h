/*
 * svc.h - the service: what `understory serve` does, without HTTP.
 *
 * It owns the store of uploads (maps, recipes), the cache (scenes with
 * their serialised parts, decoded maps, rendered PNGs), the metrics, the
 * renderer's assets and the render threads. Every operation returns one
 * status type, svc_status (never an HTTP code: the API layer maps it, in one
 * table), and writes a message into err (UG_ERR_SIZE bytes, NULL allowed).
 * Thread-safe: every function may be called from any thread.
 *
 * Start-up: svc_create opens the store and the cache (fast); svc_start
 * loads the assets and starts the render threads on a background thread
 * (seconds). Until that ends svc_ready is 0 and operations that need it
 * register a waiter (svc_when_ready).
 */
#ifndef SVC_H
#define SVC_H

#include <stddef.h>
#include <stdint.h>

#include "store.h"
#include "ug.h"
#include "ur.h"
#include "ur_assets.h"

typedef enum svc_status {
    SVC_OK = 0,
    SVC_EXISTS = 1,            /* upload: stored before (same id, same bytes) */
    SVC_PENDING = 2,           /* the outcome comes later, through a waiter */
    SVC_NOT_FOUND = -1,        /* no such map / recipe / part */
    SVC_BAD_ID = -2,           /* an id that is not "default" or 64 hex */
    SVC_EMPTY = -3,            /* an upload without bytes */
    SVC_NOT_PNG = -4,          /* a map that is not a PNG */
    SVC_BAD_PNG = -5,          /* a PNG the generator cannot use */
    SVC_BAD_RECIPE = -6,       /* a recipe that does not parse or validate */
    SVC_GEN_FAILED = -7,       /* generation refused the inputs (limits) */
    SVC_QUOTA = -8,            /* the store's quota is reached */
    SVC_STORE_DOWN = -9,       /* the store backend is down */
    SVC_STORE_FAILED = -10,    /* the store failed (I/O) */
    SVC_NOMEM = -11,           /* out of memory */
    SVC_RENDER_UNAVAILABLE = -12,
    SVC_RENDER_BUSY = -13,     /* the render queue is full */
    SVC_RENDER_FAILED = -14,
    SVC_ASSETS_UNAVAILABLE = -15,
    SVC_INTERNAL = -16,        /* a stored object that no longer decodes, ... */
    SVC_DISK_FULL = -17,       /* the store's disk has no space left */
} svc_status;

/* The store's status as a service status (written once, here). */
svc_status svc_status_of_store(int store_status);

typedef struct svc svc;

#define SVC_MAX_ROUTE_LABELS 64   /* distinct metrics labels of HTTP routes */

typedef struct svc_desc {
    svc_store_desc store;
    uint64_t cache_bytes;        /* byte budget of the cache */
    int gen_threads;             /* threads per scene generation */
    const char *textures;        /* texture override directory, NULL = generated */
    const char *render_backend;  /* plat_headless_create's want */
    int render_threads;          /* 0 = no rendering */
    int render_queue;            /* jobs queued or running before SVC_RENDER_BUSY */
    const char *const *route_labels;   /* metrics labels of the HTTP routes */
    size_t nroute_labels;
} svc_desc;

svc *svc_create(const svc_desc *desc, char *err);
/* Start the background initialisation (assets, render threads). */
int svc_start(svc *s, char *err);
/* Wait for the background initialisation, stop the render threads after
 * their queued jobs (their waiters are called), keep the rest usable. */
void svc_stop(svc *s);
void svc_destroy(svc *s);   /* after svc_stop; NULL ok */

/* ---- readiness */

typedef struct svc_waiter {
    void (*fn)(void *user);    /* called once, on another thread */
    void *user;
    struct svc_waiter *next;   /* the service's */
} svc_waiter;

int svc_ready(const svc *s);
/* 0 when ready now (w untouched); 1 when w will be called once it is. */
int svc_when_ready(svc *s, svc_waiter *w);

typedef struct svc_health {
    int starting;
    const char *store_backend;
    int store_ok;
    char store_error[UG_ERR_SIZE];
    int render_ok, render_threads;
    const char *render_backend;
    const char *render_error;
    int assets_ok;
    const char *assets_error;
    double uptime_s;
} svc_health;
void svc_get_health(svc *s, svc_health *h);

/* Prometheus text of every counter and gauge (malloc'd). inflight: the
 * HTTP layer's requests in flight. */
char *svc_metrics_text(svc *s, int inflight);
/* One finished HTTP request, for the metrics. */
void svc_count_request(svc *s, const char *route_label, unsigned status, double seconds);
void svc_count_upload_rejected(svc *s);

/* The renderer's assets once ready (NULL with *why when unavailable). */
const ur_assets *svc_assets(svc *s, const char **why);

/* ---- shared bytes */

/* An immutable byte buffer shared by the cache and the requests sending it;
 * freed with the last reference. */
typedef struct svc_blob svc_blob;
const uint8_t *svc_blob_data(const svc_blob *b);
size_t svc_blob_len(const svc_blob *b);
void svc_blob_ref(svc_blob *b);
void svc_blob_unref(void *b);   /* void * for use as a release callback */

/* ---- uploads */

/* The built-in map and recipe. */
typedef struct svc_defaults {
    const uint8_t *map_png;
    size_t map_len;
    char map_id[65];             /* SHA-256 of map_png */
    char recipe_id[65];
    const char *recipe_json;     /* canonical */
} svc_defaults;
const svc_defaults *svc_get_defaults(const svc *s);

typedef struct svc_upload {
    char id[65];
    int width, height;           /* maps */
    size_t bytes;
} svc_upload;

/* Store a map (PNG bytes) or a recipe (JSON): SVC_OK (new), SVC_EXISTS, or
 * an error. */
svc_status svc_map_put(svc *s, const void *png, size_t len, svc_upload *out, char *err);
svc_status svc_recipe_put(svc *s, const void *json, size_t len, svc_upload *out, char *err);
/* The stored bytes of an upload by 64-hex id (or the default's id):
 * *data malloc'd or NULL for the built-in one (then *builtin = 1 and the
 * bytes are svc_get_defaults's). */
svc_status svc_get_bytes(svc *s, svc_bucket b, const char *id, uint8_t **data, size_t *len,
                         int *builtin, char *err);
/* Ids of the stored uploads of a bucket (sorted, malloc'd: svc_store_free_list). */
svc_status svc_list(svc *s, svc_bucket b, char ***ids, size_t *n, char *err);

/* ---- scenes */

/* What a request names: ids as given ("default" or 64 hex). */
typedef struct svc_scene_ref {
    uint32_t seed;
    const char *map;             /* as given; NULL or "" = "default" */
    const char *recipe;
    char map_id[65];             /* resolved */
    char recipe_id[65];
    int variant;                 /* bit 0: map given as "default", bit 1: recipe as "default" */
} svc_scene_ref;

/* 1 if s is "default" or 64 lowercase hex digits. */
int svc_valid_id(const char *s);
/* Resolve "default" to the built-in ids. SVC_BAD_ID with err naming the
 * malformed one. */
svc_status svc_resolve(svc *s, svc_scene_ref *ref, char *err);

typedef struct svc_scene svc_scene;   /* a held cache entry */
/* The scene (generated now if needed, once for concurrent requests). */
svc_status svc_scene_acquire(svc *s, const svc_scene_ref *ref, svc_scene **out, char *err);
const ug_scene *svc_scene_get(const svc_scene *sc);
void svc_scene_release(svc *s, svc_scene *sc);   /* NULL ok */

/* The parts of a scene: its blobs (ug_blob), then the manifest. */
#define SVC_PART_MANIFEST UG_BLOB_COUNT
/* One part's bytes, serialised once and kept with the scene: plain, or
 * gzip when gzip and it pays (*is_gzip says which). The manifest's URLs are
 * url_prefix + blob name + url_suffix, per variant. *out referenced:
 * svc_blob_unref. */
svc_status svc_scene_part(svc *s, svc_scene *sc, const svc_scene_ref *ref, int part, int gzip,
                          const char *url_prefix, const char *url_suffix, svc_blob **out,
                          int *is_gzip, char *err);
/* Whether a part is ever sent gzip'd (PNG and small parts are not). */
int svc_part_compressible(int part);

/* ---- renders */

typedef struct svc_render_req {
    svc_scene_ref ref;
    ur_camera camera;
    int width, height;
} svc_render_req;

#define SVC_RENDER_KEY_MAX 400
/* The cache key of a render: equal keys, equal pictures (it names the
 * backend, since pictures differ between them). */
void svc_render_key(svc *s, const svc_render_req *q, char key[SVC_RENDER_KEY_MAX]);

typedef struct svc_render_wait svc_render_wait;   /* one request's share of a render */
typedef struct svc_render_result {
    svc_blob *png;               /* referenced */
    double ms;                   /* the render's time on its thread */
} svc_render_result;

/* A render already in the cache: SVC_OK with *res, else SVC_NOT_FOUND. */
svc_status svc_render_lookup(svc *s, const char *key, svc_render_result *res);
/* Start the render, or join the one in progress for the same key:
 * SVC_PENDING with *wait (w->fn is called on a render thread when it ends,
 * possibly before this returns), or an error. */
svc_status svc_render_start(svc *s, const svc_render_req *q, const char *key, svc_waiter *w,
                            svc_render_wait **wait, char *err);
/* After w->fn: the outcome (SVC_OK with *res, or an error). */
svc_status svc_render_outcome(svc *s, svc_render_wait *wait, svc_render_result *res, char *err);
/* Leave the render (after the outcome, or when the request goes away). */
void svc_render_leave(svc *s, svc_render_wait *wait);

/* ---- world tiles (tiles.c; docs/api.md "Worlds", gen/ug_world.h) */

#include "ug_world.h"

/* A tile a request names: the scene reference (seed, map, recipe, resolved
 * by svc_resolve) plus level, tx, ty, already checked by ug_tile_check. */
typedef struct svc_tile_ref {
    svc_scene_ref scene;
    int level;
    int32_t tx, ty;
} svc_tile_ref;

typedef struct svc_tile svc_tile;    /* a held cache entry */
/* The tile, generated now if needed (once for concurrent requests, as
 * svc_scene_acquire: a blocking call on the caller's thread). A recipe
 * that cannot make a world (ug_world_validate) is SVC_BAD_RECIPE. */
svc_status svc_tile_acquire(svc *s, const svc_tile_ref *ref, svc_tile **out, char *err);
const ug_tile *svc_tile_get(const svc_tile *t);
void svc_tile_release(svc *s, svc_tile *t);   /* NULL ok */
/* One part of a tile (a ug_blob or SVC_PART_MANIFEST), as svc_scene_part:
 * serialised once, plain and gzip, kept with the tile. */
svc_status svc_tile_part(svc *s, svc_tile *t, const svc_tile_ref *ref, int part, int gzip,
                         const char *url_prefix, const char *url_suffix, svc_blob **out,
                         int *is_gzip, char *err);

/* ---- world renders (world_render.c; docs/rendering.md "Worlds") */

typedef struct svc_world_render_req {
    svc_scene_ref ref;
    double eye[3], target[3];    /* world metres */
    float fov_y_deg;
    int width, height;
    float view_distance;         /* metres: tiles farther away are not drawn */
    float lod_distance;          /* metres: level 0 within it, level L within 2^L times it */
} svc_world_render_req;

/* As svc_render_key, for a world render ("w:..."). */
void svc_world_render_key(svc *s, const svc_world_render_req *q, char key[SVC_RENDER_KEY_MAX]);
/* As svc_render_start: selects the tiles the camera sees (ur_world_select),
 * acquires each (svc_tile_acquire, on the caller's thread), then queues one
 * render job; the outcome and leaving as for a scene render
 * (svc_render_outcome, svc_render_leave). */
svc_status svc_world_render_start(svc *s, const svc_world_render_req *q, const char *key,
                                  svc_waiter *w, svc_render_wait **wait, char *err);

#endif
