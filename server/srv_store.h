/*
 * srv_store.h - where uploaded maps and recipes live, content-addressed.
 *
 * Two backends behind one interface:
 *   - the local data directory (default): DATA_DIR/maps/<id>.png and
 *     DATA_DIR/recipes/<id>.json, each written to a temporary file in the same
 *     directory, fsynced, renamed, and the directory fsynced; stale temporary
 *     files are removed at open;
 *   - Redis (spec "redis://HOST:PORT[/DB]"), shared by every replica.
 * Objects are immutable: put of an existing id is a no-op reporting EXISTS.
 * Quotas (count and bytes per bucket, 0 = unlimited) are enforced by put.
 * Thread-safe: every function may be called from any server thread.
 */
#ifndef SRV_STORE_H
#define SRV_STORE_H

#include <stddef.h>
#include <stdint.h>

typedef enum srv_bucket { SRV_BUCKET_MAPS = 0, SRV_BUCKET_RECIPES, SRV_BUCKET_COUNT } srv_bucket;

typedef enum srv_store_status {
    SRV_STORE_OK = 0,          /* created / found */
    SRV_STORE_EXISTS = 1,      /* put: already stored (same id => same bytes) */
    SRV_STORE_NOTFOUND = -1,
    SRV_STORE_FULL = -2,       /* put: quota reached (HTTP 507) */
    SRV_STORE_UNAVAILABLE = -3,/* backend down (HTTP 503) */
    SRV_STORE_IO = -4          /* local I/O error (HTTP 500) */
} srv_store_status;

typedef struct srv_store_desc {
    const char *spec;          /* NULL or "" = local data directory; "redis://HOST:PORT[/DB]" */
    const char *data_dir;      /* local backend's directory (created if missing) */
    size_t max_count[SRV_BUCKET_COUNT];   /* 0 = unlimited */
    uint64_t max_bytes[SRV_BUCKET_COUNT]; /* 0 = unlimited */
} srv_store_desc;

typedef struct srv_store srv_store;

/* Backend operations; each backend fills one of these. `self` is backend state. */
typedef struct srv_store_ops {
    const char *name;          /* "dir" or "redis" */
    int (*put)(void *self, srv_bucket b, const char *id, const void *data, size_t len, char *err);
    int (*get)(void *self, srv_bucket b, const char *id, uint8_t **data, size_t *len, char *err);
    /* ids: malloc'd array of malloc'd strings, sorted. */
    int (*list)(void *self, srv_bucket b, char ***ids, size_t *n, char *err);
    int (*stats)(void *self, srv_bucket b, size_t *count, uint64_t *bytes, char *err);
    void (*close)(void *self);
} srv_store_ops;

/* Opens the backend named by desc->spec. NULL with err on failure (bad spec,
 * unusable directory). A Redis backend opens even if Redis is down: calls then
 * return SRV_STORE_UNAVAILABLE until it is back (reconnecting by itself). */
srv_store *srv_store_open(const srv_store_desc *desc, char *err);
void srv_store_close(srv_store *s);   /* NULL ok */
const char *srv_store_backend(const srv_store *s);

/* All return an srv_store_status. err: UG_ERR_SIZE bytes. */
int srv_store_put(srv_store *s, srv_bucket b, const char *id, const void *data, size_t len, char *err);
int srv_store_get(srv_store *s, srv_bucket b, const char *id, uint8_t **data, size_t *len, char *err);
int srv_store_list(srv_store *s, srv_bucket b, char ***ids, size_t *n, char *err);
int srv_store_stats(srv_store *s, srv_bucket b, size_t *count, uint64_t *bytes, char *err);
void srv_store_free_list(char **ids, size_t n);

/* The Redis spec parser (srv_store_redis.c; built with or without hiredis):
 * "redis://HOST:PORT[/DB]" -> host (SRV_REDIS_HOST_MAX + 1 bytes), port,
 * db. Returns 0, or -1 with err (UG_ERR_SIZE bytes). Exposed for tests/fuzz. */
#define SRV_REDIS_HOST_MAX 253
int srv_store_redis_parse_spec(const char *spec, char *host, int *port, int *db, char *err);

/* Backend constructors (srv_store_dir.c, srv_store_redis.c). */
void *srv_store_dir_open(const srv_store_desc *desc, const srv_store_ops **ops, char *err);
void *srv_store_redis_open(const srv_store_desc *desc, const srv_store_ops **ops, char *err);

#endif
