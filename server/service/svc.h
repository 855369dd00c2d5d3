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
    SVC_GEN_BUSY = -18,        /* the generation queue is full (retry later) */
    SVC_TOO_COSTLY = -19,      /* a scene whose generation cost is over the server's ceiling */
    SVC_RENDER_TOO_LARGE = -20,/* a render over the pixel budget */
    SVC_BUSY = -21,            /* working memory taken for now (retry later) */
    SVC_BAD_TYPE = -22,        /* an asset file whose content type is not one of the accepted
                                  ones, or whose bytes are not of that type */
    SVC_BAD_ASSET = -23,       /* an asset file that does not decode, is over a limit, or breaks
                                  the rules of the pack slot that names it */
    SVC_BAD_PACK = -24,        /* a pack document that does not parse or validate */
    SVC_MISSING_FILE = -25,    /* a pack names an asset file that is not stored */
} svc_status;

/* The store's status as a service status (written once, here). */
svc_status svc_status_of_store(int store_status);

typedef struct svc svc;

#define SVC_MAX_ROUTE_LABELS 64   /* distinct metrics labels of HTTP routes */

typedef struct svc_desc {
    svc_store_desc store;
    uint64_t cache_bytes;        /* byte budget of the cache */
    int gen_threads;             /* threads per scene generation */
    int gen_workers;             /* scene generations running at once (threads of the pool) */
    int gen_queue;               /* generations queued or running before SVC_GEN_BUSY */
    uint64_t gen_memory;         /* bytes of working memory of the generations running at
                                    once, and of uploaded maps being decoded */
    double max_scene_cost;       /* ceiling of svc_scene_cost (units); 0 = none */
    uint64_t max_render_pixels;  /* width * height of one render; 0 = 4096 * 4096 */
    const char *textures;        /* texture override directory, NULL = generated */
    const char *render_backend;  /* plat_headless_create's want */
    int render_threads;          /* 0 = no rendering */
    int render_queue;            /* jobs queued or running before SVC_RENDER_BUSY */
    const char *const *route_labels;   /* metrics labels of the HTTP routes */
    size_t nroute_labels;
    uint64_t asset_cache_bytes;  /* budget of the decoded asset files (ur_asset_cache); 0 = its default */
    double asset_idle_s;         /* decoded files and GPU uploads of packs unused this long are
                                    dropped; 0 = only the budgets */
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

/* What the HTTP layer reports of itself, for the metrics and the memory
 * budget (the service knows nothing of HTTP). */
typedef struct svc_http_figures {
    int inflight;                /* requests in flight */
    uint64_t connections;        /* open now */
    uint64_t connection_bytes;   /* what one connection may hold (its memory limit + overhead) */
    uint64_t max_connections;
    uint64_t upload_bytes;       /* request bodies being received, reserved */
    uint64_t upload_limit;       /* their budget */
} svc_http_figures;

/* Prometheus text of every counter and gauge (malloc'd). */
char *svc_metrics_text(svc *s, const svc_http_figures *http);

/* The memory budget (docs/api.md, "Memory"): one bound per part, their
 * sum the budget the process's resident memory stays under, and what each
 * part holds now (estimates of the same quantities). */
enum {
    SVC_MEM_BASE = 0,          /* the resident peak once started: program, libraries, GL, assets */
    SVC_MEM_CACHE,             /* --cache-mb: scenes, blobs, decoded maps, renders */
    SVC_MEM_GENERATION,        /* --gen-memory-mb: generations running, maps being decoded */
    SVC_MEM_RENDER,            /* render threads x framebuffers of --max-render-pixels */
    SVC_MEM_CONNECTIONS,       /* --max-connections x (--connection-memory + overhead) */
    SVC_MEM_UPLOADS,           /* --upload-memory-mb: request bodies being received */
    SVC_MEM_ASSETS,            /* --asset-cache-mb (decoded pack files) + the render threads' pack uploads */
    SVC_MEM_PARTS
};
extern const char *const svc_memory_part_names[SVC_MEM_PARTS];   /* "base", "cache", ... */
typedef struct svc_memory {
    uint64_t used[SVC_MEM_PARTS], limit[SVC_MEM_PARTS];
    uint64_t budget;           /* sum of the limits */
} svc_memory;
void svc_memory_get(svc *s, const svc_http_figures *http, svc_memory *out);
/* What a render holds on its render thread (memory.c, measured with
 * Mesa llvmpipe and 4x multisampling, an upper bound for GPU backends):
 * per pixel the multisampled colour and depth, the resolve buffer, the
 * read-back frame and the PNG; per grid cell of the scene its textures,
 * mesh and level-of-detail scratch; per instance its matrices and buffers;
 * plus a fixed part. After a render over the KEEP sizes, its thread makes
 * a new GL context, giving that memory back. */
#define SVC_RENDER_BYTES_PER_PIXEL 48u
#define SVC_RENDER_BYTES_PER_CELL 80u
#define SVC_RENDER_BYTES_PER_INSTANCE 1024u
#define SVC_RENDER_FIXED_BYTES (16u << 20)
#define SVC_RENDER_KEEP_PIXELS (1920u * 1080u)
#define SVC_RENDER_KEEP_CELLS (512u * 512u)
uint64_t svc_render_bytes(uint64_t pixels, uint64_t cells, uint64_t instances);
/* The pixel budget of one render (svc_desc.max_render_pixels or 4096^2). */
uint64_t svc_max_render_pixels(const svc *s);
/* The process's peak resident size so far (VmHWM), bytes; 0 if unknown. */
uint64_t svc_memory_peak_now(void);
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

/* Scenes not in the cache are generated on the service's generation
 * threads, one job per scene shared by every request for it, admitted by
 * their cost (svc_scene_cost <= max_scene_cost, else SVC_TOO_COSTLY), by
 * the queue (SVC_GEN_BUSY when gen_queue jobs are queued or running) and by
 * memory (a job starts once its svc_scene_scratch fits in gen_memory beside
 * those running).
 *
 * Non-blocking, for HTTP handlers: SVC_OK with *out when the scene is in
 * the cache; SVC_PENDING with *wait when it is being made (w->fn is called
 * once, on another thread, possibly before this returns; then
 * svc_scene_outcome gives the scene or the error); another status (the
 * recipe unknown or too costly, ...) at once. Every *wait is left with
 * svc_scene_leave, after the outcome or when the request goes away. */
typedef struct svc_gen_wait svc_scene_wait;   /* the generation job's join-in (scene.c) */
/* The scene if it is in the cache now (SVC_OK), else SVC_NOT_FOUND. */
svc_status svc_scene_lookup(svc *s, const svc_scene_ref *ref, svc_scene **out);
svc_status svc_scene_start(svc *s, const svc_scene_ref *ref, svc_waiter *w, svc_scene **out,
                           svc_scene_wait **wait, char *err);
svc_status svc_scene_outcome(svc *s, svc_scene_wait *wait, svc_scene **out, char *err);
void svc_scene_leave(svc *s, svc_scene_wait *wait, svc_waiter *w);
/* The same, blocking until the scene is made (never on an HTTP thread
 * that must stay free: a generation can take seconds). */
svc_status svc_scene_acquire(svc *s, const svc_scene_ref *ref, svc_scene **out, char *err);
/* The generation cost of a recipe in units (one noise octave at one
 * sample) and the working memory a generation of it reserves, bytes
 * (map_cached = 0: the map must be decoded too). Formulas: cost.c,
 * docs/api.md "Generation cost". */
double svc_scene_cost(const ug_recipe *r);
uint64_t svc_scene_scratch(const ug_recipe *r, int map_cached);
/* Seconds a client refused with SVC_GEN_BUSY should wait (Retry-After). */
unsigned svc_retry_after(svc *s, svc_status st);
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
    int ao;                      /* ground ambient occlusion on (1, the default) or off (0) */
    const char *assets;          /* an asset pack id (64 hex) or NULL: the built-in assets */
} svc_render_req;

#define SVC_RENDER_KEY_MAX 512
/* The cache key of a render: equal keys, equal pictures (it names the
 * backend, since pictures differ between them, and the asset pack when
 * there is one: ":a=<pack id>" at the end). */
void svc_render_key(svc *s, const svc_render_req *q, char key[SVC_RENDER_KEY_MAX]);

typedef struct svc_render_wait svc_render_wait;   /* one request's share of a render */
typedef struct svc_render_result {
    svc_blob *png;               /* referenced: the PNG (or the GLB of svc_glb_start) */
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

/* ---- binary glTF (scene.glb): made on the render threads (the ground is
 * baked by their GL context: plat_headless_glb, the same bytes as
 * `understory generate --glb`), cached, joined and refused as renders are:
 * svc_render_lookup, svc_render_outcome (res->png is then the GLB) and
 * svc_render_leave take what these give. */

typedef struct svc_glb_req {
    svc_scene_ref ref;           /* resolved (svc_resolve) */
    int texture;                 /* ground texture side, UR_GLTF_TEXTURE_MIN..MAX */
    int instancing;              /* 1 EXT_mesh_gpu_instancing, 0 a node per instance */
    const char *assets;          /* an asset pack id (64 hex), NULL = the built-in assets */
} svc_glb_req;

/* The cache key of a GLB: equal keys, equal files. It names the seed, the
 * resolved map and recipe ids and whether each was named "default" (the
 * file's extras say which: ref.variant), the texture, the instancing, the layout version
 * (UR_GLTF_FORMAT) and the render backend (the bake's bytes are the
 * driver's). */
void svc_glb_key(svc *s, const svc_glb_req *q, char key[SVC_RENDER_KEY_MAX]);
/* Start the export, or join the one in progress for the same key: as
 * svc_render_start (SVC_RENDER_UNAVAILABLE when no render thread has a
 * context: never another file). */
svc_status svc_glb_start(svc *s, const svc_glb_req *q, const char *key, svc_waiter *w,
                         svc_render_wait **wait, char *err);
/* ---- asset packs (packs.c; docs/assets.md "Asset packs", docs/api.md) */

/* An uploaded asset file: its id (SHA-256 of the bytes), size and what
 * ur_asset_file_check found (image size and transparency, or the model's
 * counts and bounds). */
typedef struct svc_asset_file {
    char id[65];
    size_t bytes;
    const char *content_type;    /* "image/png", "image/jpeg", "model/obj" */
    ur_file_info info;
} svc_asset_file;

/* Store a texture or model: content_type "image/png", "image/jpeg" or
 * "model/obj" (parameters ignored) must be what the bytes are
 * (SVC_BAD_TYPE otherwise), and the file must decode within its limits
 * (SVC_BAD_ASSET with the reason). SVC_OK (new), SVC_EXISTS, or an error. */
svc_status svc_asset_file_put(svc *s, const void *data, size_t len, const char *content_type,
                              svc_asset_file *out, char *err);
/* A stored asset file's bytes (malloc'd) and content type, told by its
 * bytes (an image's signature, else model/obj). */
svc_status svc_asset_file_get(svc *s, const char *id, uint8_t **data, size_t *len,
                              const char **content_type, char *err);

/* An uploaded pack: its id (SHA-256 of the canonical JSON), the pack, and
 * what building its set found: per slot the file's size or counts, and the
 * model warnings (ur_assetset_report). */
typedef struct svc_pack_info {
    char id[65];
    size_t bytes;                /* of the canonical JSON */
    ur_pack pack;
    ur_assetset_report report;
} svc_pack_info;

/* Store a pack document (JSON, ur_pack_parse: SVC_BAD_PACK naming the
 * field) after building its set from the stored files through the shared
 * cache: a file not stored is SVC_MISSING_FILE, a file of the wrong kind or
 * breaking its slot's rules SVC_BAD_ASSET (err and out->report.failed_slot
 * name the slot). Stored as canonical JSON. SVC_OK (new), SVC_EXISTS, or an
 * error. */
svc_status svc_pack_put(svc *s, const void *json, size_t len, svc_pack_info *out, char *err);
/* A stored pack's canonical JSON (malloc'd). SVC_NOT_FOUND for an id that
 * is not 64 hex or not stored. */
svc_status svc_pack_get(svc *s, const char *id, uint8_t **json, size_t *len, char *err);
/* The asset set of a stored pack, built from the shared cache (decoded
 * files are kept there between requests, within its budget and idle time):
 * release it with ur_assetset_release. */
svc_status svc_pack_acquire(svc *s, const char *id, ur_assetset **out, char *err);
/* One model of a stored pack as the renderer draws it (triangulated, Z up,
 * scaled), as triangle-only OBJ text (malloc'd): v, vt, vn per vertex,
 * f a/a/a b/b/b c/c/c per triangle, numbers that read back as the same
 * float32. SVC_NOT_FOUND when the pack does not name that model slot. */
svc_status svc_pack_model_obj(svc *s, const char *id, const char *slot, char **text, size_t *len,
                              char *err);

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
/* Tiles not in the cache are generated as scenes are (svc_scene_start):
 * one job per tile on the generation threads, shared by every request for
 * it, admitted by its cost (svc_tile_cost <= max_scene_cost, else
 * SVC_TOO_COSTLY), by the queue (SVC_GEN_BUSY) and by memory
 * (svc_tile_scratch). A recipe that cannot make a world (ug_world_validate)
 * is SVC_BAD_RECIPE, at once. The same non-blocking contract as
 * svc_scene_start / _outcome / _leave. */
typedef struct svc_gen_wait svc_tile_wait;
/* The tile if it is in the cache now (SVC_OK), else SVC_NOT_FOUND. */
svc_status svc_tile_lookup(svc *s, const svc_tile_ref *ref, svc_tile **out);
svc_status svc_tile_start(svc *s, const svc_tile_ref *ref, svc_waiter *w, svc_tile **out,
                          svc_tile_wait **wait, char *err);
svc_status svc_tile_outcome(svc *s, svc_tile_wait *wait, svc_tile **out, char *err);
void svc_tile_leave(svc *s, svc_tile_wait *wait, svc_waiter *w);
/* The same, blocking until the tile is made (never on an HTTP thread that
 * must stay free, nor on a generation thread). */
svc_status svc_tile_acquire(svc *s, const svc_tile_ref *ref, svc_tile **out, char *err);
/* A level-L tile's generation cost (units) and working memory (bytes), as
 * svc_scene_cost / svc_scene_scratch with the tile's (n + 1)^2 samples and
 * the foliage a level-L tile can draw (cost.c, docs/api.md "Generation
 * cost"). */
double svc_tile_cost(const ug_recipe *r, int level);
uint64_t svc_tile_scratch(const ug_recipe *r, int level, int map_cached);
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
/* As svc_render_start: selects the tiles the camera sees (ur_world_select)
 * and holds those in the cache; the others are generated by one job on the
 * generation threads (one after the other, within the reservation of the
 * largest; every one's svc_tile_cost within max_scene_cost, else
 * SVC_TOO_COSTLY at once; the queue full: SVC_GEN_BUSY as the outcome),
 * then one render job is queued. Never generates on the caller's thread.
 * The outcome and leaving as for a scene render (svc_render_outcome,
 * svc_render_leave). */
svc_status svc_world_render_start(svc *s, const svc_world_render_req *q, const char *key,
                                  svc_waiter *w, svc_render_wait **wait, char *err);

#endif
