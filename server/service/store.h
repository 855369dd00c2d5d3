/*
 * store.h - where uploaded maps, recipes, asset files and asset packs live,
 * content-addressed.
 *
 * Two backends behind one interface:
 *   - the local data directory (default): DATA_DIR/maps/<id>.png,
 *     DATA_DIR/recipes/<id>.json, DATA_DIR/assets/files/<id> (a texture or
 *     model, as uploaded) and DATA_DIR/assets/packs/<id>.json (a canonical
 *     pack), each written to a temporary file in the same
 *     directory, fsynced, renamed, and the directory fsynced; stale temporary
 *     files are removed at open;
 *   - Redis (spec "redis://HOST:PORT[/DB]"), shared by every replica.
 * Objects are immutable: put of an existing id is a no-op reporting EXISTS.
 * Quotas (count and bytes per bucket, 0 = unlimited) are enforced by put.
 * Thread-safe: every function may be called from any server thread.
 */
#ifndef SVC_STORE_H
#define SVC_STORE_H

#include <stddef.h>
#include <stdint.h>

typedef enum svc_bucket {
    SVC_BUCKET_MAPS = 0,
    SVC_BUCKET_RECIPES,
    SVC_BUCKET_ASSET_FILES,    /* textures (PNG, JPEG) and models (OBJ) of asset packs */
    SVC_BUCKET_PACKS,          /* asset packs, canonical JSON (render/ur_pack.h) */
    SVC_BUCKET_COUNT
} svc_bucket;

/* Largest object of a bucket, put or read back: maps UG_MAP_MAX_BYTES,
 * recipes UG_RECIPE_MAX_BYTES, asset files SVC_ASSET_FILE_MAX_BYTES (the
 * texture and OBJ limit, UR_IMAGE_MAX_BYTES = UR_OBJ_MAX_BYTES), packs
 * SVC_PACK_MAX_BYTES (UR_PACK_MAX_BYTES; checked equal in packs.c). */
#define SVC_ASSET_FILE_MAX_BYTES (16u << 20)
#define SVC_PACK_MAX_BYTES (16u << 10)
size_t svc_bucket_max_object(svc_bucket b);
/* What one object of a bucket is called in messages: "map", "recipe",
 * "asset file", "pack". */
const char *svc_bucket_noun(svc_bucket b);

typedef enum svc_store_status {
    SVC_STORE_OK = 0,          /* created / found */
    SVC_STORE_EXISTS = 1,      /* put: already stored (same id => same bytes) */
    SVC_STORE_NOTFOUND = -1,
    SVC_STORE_FULL = -2,       /* put: quota reached (HTTP 507) */
    SVC_STORE_UNAVAILABLE = -3,/* backend down (HTTP 503) */
    SVC_STORE_IO = -4,         /* local I/O error (HTTP 500) */
    SVC_STORE_NOSPACE = -5     /* put: the disk is full (HTTP 507) */
} svc_store_status;

typedef struct svc_store_desc {
    const char *spec;          /* NULL or "" = local data directory; "redis://HOST:PORT[/DB]" */
    const char *data_dir;      /* local backend's directory (created if missing) */
    size_t max_count[SVC_BUCKET_COUNT];   /* 0 = unlimited */
    uint64_t max_bytes[SVC_BUCKET_COUNT]; /* 0 = unlimited */
} svc_store_desc;

typedef struct svc_store svc_store;

/* Backend operations; each backend fills one of these. `self` is backend state. */
typedef struct svc_store_ops {
    const char *name;          /* "dir" or "redis" */
    int (*put)(void *self, svc_bucket b, const char *id, const void *data, size_t len, char *err);
    int (*get)(void *self, svc_bucket b, const char *id, uint8_t **data, size_t *len, char *err);
    /* ids: malloc'd array of malloc'd strings, sorted. */
    int (*list)(void *self, svc_bucket b, char ***ids, size_t *n, char *err);
    int (*stats)(void *self, svc_bucket b, size_t *count, uint64_t *bytes, char *err);
    void (*close)(void *self);
} svc_store_ops;

/* Opens the backend named by desc->spec. NULL with err on failure (bad spec,
 * unusable directory). A Redis backend opens even if Redis is down: calls then
 * return SVC_STORE_UNAVAILABLE until it is back (reconnecting by itself). */
svc_store *svc_store_open(const svc_store_desc *desc, char *err);
void svc_store_close(svc_store *s);   /* NULL ok */
const char *svc_store_backend(const svc_store *s);

/* All return an svc_store_status. err: UG_ERR_SIZE bytes; messages name no
 * server path (those go to the log): they reach clients. */
int svc_store_put(svc_store *s, svc_bucket b, const char *id, const void *data, size_t len, char *err);
int svc_store_get(svc_store *s, svc_bucket b, const char *id, uint8_t **data, size_t *len, char *err);
int svc_store_list(svc_store *s, svc_bucket b, char ***ids, size_t *n, char *err);
int svc_store_stats(svc_store *s, svc_bucket b, size_t *count, uint64_t *bytes, char *err);
void svc_store_free_list(char **ids, size_t n);

/* The Redis spec parser (store_redis.c; built with or without hiredis):
 * "redis://HOST:PORT[/DB]" -> host (SVC_REDIS_HOST_MAX + 1 bytes), port,
 * db. Returns 0, or -1 with err (UG_ERR_SIZE bytes). Exposed for tests/fuzz. */
#define SVC_REDIS_HOST_MAX 253
int svc_store_redis_parse_spec(const char *spec, char *host, int *port, int *db, char *err);

/* Backend constructors (store_dir.c, store_redis.c). */
void *svc_store_dir_open(const svc_store_desc *desc, const svc_store_ops **ops, char *err);
void *svc_store_redis_open(const svc_store_desc *desc, const svc_store_ops **ops, char *err);

#endif
