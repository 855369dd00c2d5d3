/*
 * store_redis.c - the Redis store backend (hiredis), shared by replicas.
 *
 * Spec: "redis://HOST:PORT[/DB]", parsed strictly (see svc_store_redis_parse_spec): HOST a
 * DNS name or IPv4 address (letters, digits, '.', '-', '_') or a bracketed
 * IPv6 address, PORT 1..65535, DB 0..999999 (decimal, no sign, no leading
 * zeros), nothing else (no user, password, query or trailing slash). A
 * password, when Redis needs one, comes from the environment variable
 * UNDERSTORY_REDIS_PASSWORD (kept out of the command line and the logs).
 *
 * Keys (binary-safe values; ids must be 64 lowercase hex digits and objects
 * at most svc_bucket_max_object bytes, as in the dir backend:
 * other ids answer IO on put and NOTFOUND on get, larger puts FULL):
 *   understory:map:<id>        STRING   the uploaded PNG bytes
 *   understory:recipe:<id>     STRING   the uploaded recipe JSON bytes
 *   understory:maps            ZSET     every map id, score 0, so ZRANGE
 *   understory:recipes         ZSET     returns the ids in byte order
 *   understory:maps:bytes      STRING   integer: total bytes of the maps
 *   understory:recipes:bytes   STRING   integer: total bytes of the recipes
 * and the same three keys for asset files (understory:assetfile:<id>,
 * understory:assetfiles, understory:assetfiles:bytes) and asset packs
 * (understory:pack:<id>, understory:packs, understory:packs:bytes).
 * A put is one Lua script, atomic on the Redis server: when the object exists
 * it answers EXISTS and changes nothing (SETNX semantics); otherwise it checks
 * the quotas against ZCARD and the byte counter, then SET + ZADD + INCRBY. So
 * any number of replicas putting the same or different objects at the same
 * time never double-count and never overshoot a quota.
 *
 * Connections: a pool of RS_POOL hiredis contexts, each used by one thread at
 * a time under its own mutex, connected lazily. Every connect and every
 * command is bounded (RS_CONNECT_MS to connect, RS_IO_MS per read/write), so
 * no request waits on Redis for longer than about 2 * RS_IO_MS. When Redis is
 * unreachable, calls answer SVC_STORE_UNAVAILABLE (HTTP 503) at once; one
 * call per backoff window (RS_BACKOFF_MIN_MS doubling up to
 * RS_BACKOFF_MAX_MS) probes it (rs_gate), so the backend reconnects by itself
 * when Redis returns, without a restart, and a hung Redis blocks at most that
 * one call per window. A command that fails on a connection that was
 * open before (Redis restarted: EOF or reset) is retried once on a fresh
 * connection; every operation here is idempotent, so this is safe.
 * State changes (reachable / unreachable) are logged once to stderr with the
 * tag "STORE: ".
 *
 * Built only when hiredis was found (UNDERSTORY_HAVE_HIREDIS, set by
 * server/CMakeLists.txt); otherwise svc_store_redis_open() reports that this
 * build has no Redis support.
 */
#include <stdio.h>
#include <string.h>
#include "store.h"
#include "ug.h"

#define RS_HOST_MAX SVC_REDIS_HOST_MAX

/* Parses a decimal number of 1..maxdigits digits, no sign, no leading zero
 * (except "0" itself), ending exactly at `end`. */
static int rs_parse_uint(const char *p, const char *end, int maxdigits, long *out)
{
    long v = 0;
    if (p >= end || end - p > maxdigits) return -1;
    if (*p == '0' && end - p > 1) return -1;
    for (; p < end; p++) {
        if (*p < '0' || *p > '9') return -1;
        v = v * 10 + (*p - '0');
    }
    *out = v;
    return 0;
}

/* "redis://HOST:PORT[/DB]" -> host, port, db. Returns 0, or -1 with err.
 * Outside the hiredis part: no hiredis needed, so the fuzz tier can test it. */
int svc_store_redis_parse_spec(const char *spec, char *host, int *port, int *db, char *err)
{
    static const char scheme[] = "redis://";
    const size_t sl = sizeof scheme - 1;
    if (strncmp(spec, scheme, sl) != 0) {
        ug_errf(err, "store spec '%.120s': expected redis://HOST:PORT[/DB]", spec);
        return -1;
    }
    const char *h = spec + sl, *hend, *p;
    if (*h == '[') {               /* [IPv6] */
        hend = strchr(h, ']');
        if (!hend) {
            ug_errf(err, "store spec '%.120s': missing ']' after the IPv6 address", spec);
            return -1;
        }
        h++;
        for (const char *q = h; q < hend; q++)
            if (!(*q == ':' || *q == '.' || (*q >= '0' && *q <= '9') ||
                  (*q >= 'a' && *q <= 'f') || (*q >= 'A' && *q <= 'F'))) {
                ug_errf(err, "store spec '%.120s': bad character in the IPv6 address", spec);
                return -1;
            }
        p = hend + 1;
    } else {
        hend = h;
        while ((*hend >= 'a' && *hend <= 'z') || (*hend >= 'A' && *hend <= 'Z') ||
               (*hend >= '0' && *hend <= '9') || *hend == '.' || *hend == '-' || *hend == '_')
            hend++;
        p = hend;
    }
    if (hend == h) {
        ug_errf(err, "store spec '%.120s': missing host (expected redis://HOST:PORT[/DB])", spec);
        return -1;
    }
    if ((size_t)(hend - h) > RS_HOST_MAX) {
        ug_errf(err, "store spec: host longer than %d characters", RS_HOST_MAX);
        return -1;
    }
    if (*p != ':') {
        if (*p == '\0')
            ug_errf(err, "store spec '%.120s': missing ':PORT' (expected redis://HOST:PORT[/DB])", spec);
        else
            ug_errf(err, "store spec '%.120s': unexpected character '%c' in the host "
                    "(user, password and options are not accepted)", spec, *p);
        return -1;
    }
    p++;
    const char *pend = p;
    while (*pend >= '0' && *pend <= '9') pend++;
    long v;
    if (rs_parse_uint(p, pend, 5, &v) != 0 || v < 1 || v > 65535) {
        ug_errf(err, "store spec '%.120s': port must be a decimal number 1..65535", spec);
        return -1;
    }
    *port = (int)v;
    *db = 0;
    if (*pend == '/') {
        const char *d = pend + 1, *dend = d;
        while (*dend >= '0' && *dend <= '9') dend++;
        if (*dend != '\0' || rs_parse_uint(d, dend, 6, &v) != 0) {
            ug_errf(err, "store spec '%.120s': database must be a decimal number 0..999999 "
                    "and end the spec", spec);
            return -1;
        }
        *db = (int)v;
    } else if (*pend != '\0') {
        ug_errf(err, "store spec '%.120s': unexpected '%c' after the port "
                "(expected redis://HOST:PORT[/DB])", spec, *pend);
        return -1;
    }
    memcpy(host, h, (size_t)(hend - h));
    host[hend - h] = '\0';
    return 0;
}

#ifndef UNDERSTORY_HAVE_HIREDIS

void *svc_store_redis_open(const svc_store_desc *desc, const svc_store_ops **ops, char *err)
{
    (void)desc; (void)ops;
    ug_errf(err, "redis store: this build has no Redis support "
            "(install libhiredis-dev and rebuild)");
    return NULL;
}

#else

#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <sys/time.h>
#include <time.h>
#include <hiredis/hiredis.h>

#define RS_POOL 8                  /* connections per process */
#define RS_CONNECT_MS 1000         /* connect timeout */
#define RS_IO_MS 3000              /* timeout of each socket read / write */
#define RS_BACKOFF_MIN_MS 50       /* first wait after a failed connect */
#define RS_BACKOFF_MAX_MS 1000     /* longest wait between connect attempts */
#define RS_ID_LEN 64               /* ids: lowercase hex SHA-256 */

static const char *const rs_obj_prefix[SVC_BUCKET_COUNT] = { "understory:map:", "understory:recipe:",
                                                             "understory:assetfile:", "understory:pack:" };
static const char *const rs_index_key[SVC_BUCKET_COUNT] = { "understory:maps", "understory:recipes",
                                                            "understory:assetfiles", "understory:packs" };
static const char *const rs_bytes_key[SVC_BUCKET_COUNT] = { "understory:maps:bytes", "understory:recipes:bytes",
                                                            "understory:assetfiles:bytes", "understory:packs:bytes" };
/* As svc_bucket_noun (store.c, not linked into the spec parser's fuzz target). */
static const char *const rs_noun[SVC_BUCKET_COUNT] = { "map", "recipe", "asset file", "pack" };
/* Largest object per bucket, put or read back (as the dir backend). */
static const size_t rs_max_object[SVC_BUCKET_COUNT] = { UG_MAP_MAX_BYTES, UG_RECIPE_MAX_BYTES,
                                                        SVC_ASSET_FILE_MAX_BYTES, SVC_PACK_MAX_BYTES };

/* KEYS: object, index, byte counter. ARGV: bytes, id, max count, max bytes
 * (0 = unlimited). Returns 0 created, 1 exists, -2 quota full. */
static const char rs_put_script[] =
    "if redis.call('EXISTS', KEYS[1]) == 1 then return 1 end\n"
    "local n = redis.call('ZCARD', KEYS[2])\n"
    "local b = tonumber(redis.call('GET', KEYS[3]) or '0')\n"
    "local len = string.len(ARGV[1])\n"
    "local mc = tonumber(ARGV[3])\n"
    "local mb = tonumber(ARGV[4])\n"
    "if mc > 0 and n + 1 > mc then return -2 end\n"
    "if mb > 0 and b + len > mb then return -2 end\n"
    "redis.call('SET', KEYS[1], ARGV[1])\n"
    "redis.call('ZADD', KEYS[2], 0, ARGV[2])\n"
    "redis.call('INCRBY', KEYS[3], len)\n"
    "return 0\n";

/* KEYS: index, byte counter. Returns {count, bytes}, read atomically. */
static const char rs_stats_script[] =
    "return {redis.call('ZCARD', KEYS[1]), tonumber(redis.call('GET', KEYS[2]) or '0')}\n";

typedef struct rs_conn {
    pthread_mutex_t mu;
    redisContext *c;               /* NULL = not connected */
} rs_conn;

typedef struct rs_store {
    char host[RS_HOST_MAX + 1];
    int port;
    int db;
    char *password;                /* NULL = no AUTH */
    size_t max_count[SVC_BUCKET_COUNT];
    uint64_t max_bytes[SVC_BUCKET_COUNT];
    rs_conn conn[RS_POOL];
    atomic_uint next;              /* round-robin start for acquiring */
    atomic_int down;               /* Redis marked unreachable (read without the lock) */
    pthread_mutex_t state_mu;      /* guards the fields below, and writes of down */
    int backoff_ms;
    int64_t retry_at_ms;           /* monotonic ms; no connect before this */
    char last_err[160];
} rs_store;

static int64_t rs_now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static struct timeval rs_tv(int ms)
{
    struct timeval tv;
    tv.tv_sec = ms / 1000;
    tv.tv_usec = (ms % 1000) * 1000;
    return tv;
}

/* Ids are content addresses: 64 lowercase hex digits (SHA-256), exactly as
 * the dir backend accepts, so the two backends answer alike. */
static int rs_valid_id(const char *id)
{
    size_t n = 0;
    if (!id) return 0;
    for (; id[n]; n++)
        if (n >= RS_ID_LEN || !((id[n] >= '0' && id[n] <= '9') || (id[n] >= 'a' && id[n] <= 'f')))
            return 0;
    return n == RS_ID_LEN;
}

static void rs_mark_down(rs_store *s, const char *why)
{
    pthread_mutex_lock(&s->state_mu);
    if (!atomic_load(&s->down))
        fprintf(stderr, "STORE: redis %s:%d unavailable: %s (requests needing the store get 503; "
                "retrying on later calls after a short backoff)\n", s->host, s->port, why);
    atomic_store(&s->down, 1);
    s->backoff_ms = s->backoff_ms ? s->backoff_ms * 2 : RS_BACKOFF_MIN_MS;
    if (s->backoff_ms > RS_BACKOFF_MAX_MS) s->backoff_ms = RS_BACKOFF_MAX_MS;
    s->retry_at_ms = rs_now_ms() + s->backoff_ms;
    snprintf(s->last_err, sizeof s->last_err, "%s", why);
    pthread_mutex_unlock(&s->state_mu);
}

static void rs_mark_up(rs_store *s)
{
    pthread_mutex_lock(&s->state_mu);
    if (atomic_load(&s->down))
        fprintf(stderr, "STORE: redis %s:%d reachable again\n", s->host, s->port);
    atomic_store(&s->down, 0);
    s->backoff_ms = 0;
    s->retry_at_ms = 0;
    pthread_mutex_unlock(&s->state_mu);
}

/* Runs one setup command on a fresh connection; 0 if it answered +OK. */
static int rs_setup_cmd(redisContext *c, int argc, const char **argv, char *why, size_t whysz)
{
    redisReply *r = redisCommandArgv(c, argc, argv, NULL);
    if (!r) {
        snprintf(why, whysz, "%s: %s", argv[0], c->errstr);
        return -1;
    }
    int ok = r->type == REDIS_REPLY_STATUS;
    if (!ok)
        snprintf(why, whysz, "%s refused: %.100s", argv[0],
                 r->type == REDIS_REPLY_ERROR ? r->str : "unexpected reply");
    freeReplyObject(r);
    return ok ? 0 : -1;
}

/* Circuit breaker. While Redis is marked down, one caller per backoff
 * window gets through to probe it (and holds the window until it knows);
 * every other caller gets UNAVAILABLE at once, without touching a
 * connection. So an outage, even a hung Redis that accepts connections and
 * never answers, costs at most one bounded wait per window, not one per
 * request. */
static int rs_gate(rs_store *s, char *err)
{
    if (!atomic_load(&s->down)) return SVC_STORE_OK;
    int64_t now = rs_now_ms();
    pthread_mutex_lock(&s->state_mu);
    if (atomic_load(&s->down) && now < s->retry_at_ms) {
        ug_errf(err, "redis %s:%d unavailable (%s); retrying in %d ms", s->host, s->port,
                s->last_err, (int)(s->retry_at_ms - now));
        pthread_mutex_unlock(&s->state_mu);
        return SVC_STORE_UNAVAILABLE;
    }
    /* This caller probes; the window stays closed until it has an answer. */
    s->retry_at_ms = now + RS_CONNECT_MS + 2 * RS_IO_MS;
    pthread_mutex_unlock(&s->state_mu);
    return SVC_STORE_OK;
}

/* Connects k (its lock held). SVC_STORE_OK or SVC_STORE_UNAVAILABLE. */
static int rs_connect(rs_store *s, rs_conn *k, char *err)
{
    char why[160];
    redisContext *c = redisConnectWithTimeout(s->host, s->port, rs_tv(RS_CONNECT_MS));
    if (!c || c->err) {
        snprintf(why, sizeof why, "%s", c ? c->errstr : "out of memory");
        redisFree(c);
        goto fail;
    }
    if (redisSetTimeout(c, rs_tv(RS_IO_MS)) != REDIS_OK) {
        snprintf(why, sizeof why, "cannot set socket timeouts: %s", c->errstr);
        redisFree(c);
        goto fail;
    }
    redisEnableKeepAlive(c);
    if (s->password) {
        const char *argv[2] = { "AUTH", s->password };
        if (rs_setup_cmd(c, 2, argv, why, sizeof why) != 0) { redisFree(c); goto fail; }
    }
    if (s->db != 0) {
        char dbs[16];
        snprintf(dbs, sizeof dbs, "%d", s->db);
        const char *argv[2] = { "SELECT", dbs };
        if (rs_setup_cmd(c, 2, argv, why, sizeof why) != 0) { redisFree(c); goto fail; }
    }
    k->c = c;
    rs_mark_up(s);
    return SVC_STORE_OK;
fail:
    rs_mark_down(s, why);
    ug_errf(err, "redis %s:%d unavailable: %s", s->host, s->port, why);
    return SVC_STORE_UNAVAILABLE;
}

/* Takes a free pool connection, or waits for one (holders are bounded by the
 * I/O timeouts). */
static rs_conn *rs_acquire(rs_store *s)
{
    unsigned start = atomic_fetch_add(&s->next, 1u) % RS_POOL;
    for (unsigned i = 0; i < RS_POOL; i++) {
        rs_conn *k = &s->conn[(start + i) % RS_POOL];
        if (pthread_mutex_trylock(&k->mu) == 0) return k;
    }
    rs_conn *k = &s->conn[start];
    pthread_mutex_lock(&k->mu);
    return k;
}

static void rs_release(rs_conn *k) { pthread_mutex_unlock(&k->mu); }

/* Runs one command; *out is a reply that is not a connection error (it may
 * be a Redis error reply). SVC_STORE_OK or SVC_STORE_UNAVAILABLE with err. */
static int rs_command(rs_store *s, int argc, const char **argv, const size_t *argvlen,
                      redisReply **out, char *err)
{
    int st = rs_gate(s, err);
    if (st != SVC_STORE_OK) return st;
    rs_conn *k = rs_acquire(s);
    st = SVC_STORE_UNAVAILABLE;
    for (int attempt = 0; attempt < 2; attempt++) {
        int fresh = 0;
        if (!k->c) {
            st = rs_connect(s, k, err);
            if (st != SVC_STORE_OK) break;
            fresh = 1;
        }
        errno = 0;
        redisReply *r = redisCommandArgv(k->c, argc, argv, argvlen);
        int saved_errno = errno;
        if (r) {
            *out = r;
            st = SVC_STORE_OK;
            if (atomic_load(&s->down)) rs_mark_up(s);   /* a probe on an open connection */
            break;
        }
        char why[160];
        int ctx_err = k->c->err;
        snprintf(why, sizeof why, "%s", k->c->errstr[0] ? k->c->errstr : "connection error");
        redisFree(k->c);
        k->c = NULL;
        /* A connection that had worked and now sees EOF / reset: Redis
         * restarted or dropped idle clients. Retry once on a new one; a
         * timeout is not retried (it would double the wait). */
        int stale = !fresh && (ctx_err == REDIS_ERR_EOF ||
                               (ctx_err == REDIS_ERR_IO &&
                                (saved_errno == ECONNRESET || saved_errno == EPIPE)));
        if (!stale) {
            rs_mark_down(s, why);
            ug_errf(err, "redis %s:%d unavailable: %s", s->host, s->port, why);
            st = SVC_STORE_UNAVAILABLE;
            break;
        }
    }
    rs_release(k);
    return st;
}

/* An error reply from Redis (LOADING, OOM, READONLY, MISCONF, NOAUTH...):
 * the store cannot serve now. */
static int rs_reply_error(const rs_store *s, redisReply *r, const char *what, char *err)
{
    ug_errf(err, "redis %s:%d: %s failed: %.150s", s->host, s->port, what, r->str ? r->str : "error");
    freeReplyObject(r);
    return SVC_STORE_UNAVAILABLE;
}

static int rs_unexpected(const rs_store *s, redisReply *r, const char *what, char *err)
{
    ug_errf(err, "redis %s:%d: unexpected reply type %d to %s", s->host, s->port, r->type, what);
    freeReplyObject(r);
    return SVC_STORE_IO;
}

static int rs_key(char *key, size_t keysz, svc_bucket b, const char *id)
{
    int n = snprintf(key, keysz, "%s%s", rs_obj_prefix[b], id);
    return n > 0 && (size_t)n < keysz ? 0 : -1;
}

static int rs_check(svc_bucket b, const char *id, char *err)
{
    if ((unsigned)b >= SVC_BUCKET_COUNT) {
        ug_errf(err, "redis store: bad bucket %d", (int)b);
        return -1;
    }
    if (id && !rs_valid_id(id)) {
        ug_errf(err, "redis store: invalid id (expected %d lowercase hex digits)", RS_ID_LEN);
        return -1;
    }
    return 0;
}

static int rs_put(void *self, svc_bucket b, const char *id, const void *data, size_t len, char *err)
{
    rs_store *s = self;
    if (rs_check(b, id, err) != 0) return SVC_STORE_IO;
    if (len > rs_max_object[b]) {
        ug_errf(err, "redis store: object of %zu bytes exceeds the limit of %zu", len, rs_max_object[b]);
        return SVC_STORE_FULL;
    }
    char key[64 + RS_ID_LEN], mc[32], mb[32];
    rs_key(key, sizeof key, b, id);
    snprintf(mc, sizeof mc, "%zu", s->max_count[b]);
    snprintf(mb, sizeof mb, "%llu", (unsigned long long)s->max_bytes[b]);
    const char *argv[10] = { "EVAL", rs_put_script, "3", key, rs_index_key[b], rs_bytes_key[b],
                             data ? (const char *)data : "", id, mc, mb };
    size_t argvlen[10] = { 4, sizeof rs_put_script - 1, 1, strlen(key), strlen(rs_index_key[b]),
                           strlen(rs_bytes_key[b]), data ? len : 0, strlen(id), strlen(mc), strlen(mb) };
    redisReply *r = NULL;
    int st = rs_command(s, 10, argv, argvlen, &r, err);
    if (st != SVC_STORE_OK) return st;
    if (r->type == REDIS_REPLY_ERROR) return rs_reply_error(s, r, "put", err);
    if (r->type != REDIS_REPLY_INTEGER) return rs_unexpected(s, r, "put", err);
    long long v = r->integer;
    freeReplyObject(r);
    if (v == 0) return SVC_STORE_OK;
    if (v == 1) return SVC_STORE_EXISTS;
    if (v == -2) {
        ug_errf(err, "%s quota reached (%zu objects, %llu bytes at most)",
                rs_noun[b], s->max_count[b],
                (unsigned long long)s->max_bytes[b]);
        return SVC_STORE_FULL;
    }
    ug_errf(err, "redis store: put script answered %lld", v);
    return SVC_STORE_IO;
}

static int rs_get(void *self, svc_bucket b, const char *id, uint8_t **data, size_t *len, char *err)
{
    rs_store *s = self;
    *data = NULL;
    *len = 0;
    if (rs_check(b, id, err) != 0) return SVC_STORE_NOTFOUND;
    char key[64 + RS_ID_LEN];
    rs_key(key, sizeof key, b, id);
    const char *argv[2] = { "GET", key };
    redisReply *r = NULL;
    int st = rs_command(s, 2, argv, NULL, &r, err);
    if (st != SVC_STORE_OK) return st;
    if (r->type == REDIS_REPLY_NIL) {
        freeReplyObject(r);
        ug_errf(err, "%s '%s' not found", rs_noun[b], id);
        return SVC_STORE_NOTFOUND;
    }
    if (r->type == REDIS_REPLY_ERROR) return rs_reply_error(s, r, "get", err);
    if (r->type != REDIS_REPLY_STRING) return rs_unexpected(s, r, "get", err);
    if (r->len > rs_max_object[b]) {
        ug_errf(err, "redis store: object '%s' is %zu bytes, over the %zu limit", id, r->len, rs_max_object[b]);
        freeReplyObject(r);
        return SVC_STORE_IO;
    }
    uint8_t *buf = malloc(r->len ? r->len : 1);
    if (!buf) {
        freeReplyObject(r);
        ug_errf(err, "redis store: out of memory (%zu bytes)", r->len);
        return SVC_STORE_IO;
    }
    memcpy(buf, r->str, r->len);
    *data = buf;
    *len = r->len;
    freeReplyObject(r);
    return SVC_STORE_OK;
}

static int rs_cmp(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static int rs_list(void *self, svc_bucket b, char ***ids, size_t *n, char *err)
{
    rs_store *s = self;
    *ids = NULL;
    *n = 0;
    if (rs_check(b, NULL, err) != 0) return SVC_STORE_IO;
    const char *argv[4] = { "ZRANGE", rs_index_key[b], "0", "-1" };
    redisReply *r = NULL;
    int st = rs_command(s, 4, argv, NULL, &r, err);
    if (st != SVC_STORE_OK) return st;
    if (r->type == REDIS_REPLY_ERROR) return rs_reply_error(s, r, "list", err);
    if (r->type != REDIS_REPLY_ARRAY) return rs_unexpected(s, r, "list", err);
    char **out = calloc(r->elements ? r->elements : 1, sizeof *out);
    if (!out) {
        freeReplyObject(r);
        ug_errf(err, "redis store: out of memory listing %zu ids", r->elements);
        return SVC_STORE_IO;
    }
    size_t m = 0;
    for (size_t i = 0; i < r->elements; i++) {
        redisReply *e = r->element[i];
        if (e->type != REDIS_REPLY_STRING || strlen(e->str) != e->len || !rs_valid_id(e->str))
            continue;              /* not one of ours: skip */
        out[m] = malloc(e->len + 1);
        if (!out[m]) {
            for (size_t j = 0; j < m; j++) free(out[j]);
            free(out);
            freeReplyObject(r);
            ug_errf(err, "redis store: out of memory listing ids");
            return SVC_STORE_IO;
        }
        memcpy(out[m], e->str, e->len + 1);
        m++;
    }
    freeReplyObject(r);
    qsort(out, m, sizeof *out, rs_cmp);
    *ids = out;
    *n = m;
    return SVC_STORE_OK;
}

static int rs_stats(void *self, svc_bucket b, size_t *count, uint64_t *bytes, char *err)
{
    rs_store *s = self;
    *count = 0;
    *bytes = 0;
    if (rs_check(b, NULL, err) != 0) return SVC_STORE_IO;
    const char *argv[5] = { "EVAL", rs_stats_script, "2", rs_index_key[b], rs_bytes_key[b] };
    redisReply *r = NULL;
    int st = rs_command(s, 5, argv, NULL, &r, err);
    if (st != SVC_STORE_OK) return st;
    if (r->type == REDIS_REPLY_ERROR) return rs_reply_error(s, r, "stats", err);
    if (r->type != REDIS_REPLY_ARRAY || r->elements != 2 ||
        r->element[0]->type != REDIS_REPLY_INTEGER || r->element[1]->type != REDIS_REPLY_INTEGER ||
        r->element[0]->integer < 0 || r->element[1]->integer < 0)
        return rs_unexpected(s, r, "stats", err);
    *count = (size_t)r->element[0]->integer;
    *bytes = (uint64_t)r->element[1]->integer;
    freeReplyObject(r);
    return SVC_STORE_OK;
}

static void rs_close(void *self)
{
    rs_store *s = self;
    if (!s) return;
    for (int i = 0; i < RS_POOL; i++) {
        redisFree(s->conn[i].c);
        pthread_mutex_destroy(&s->conn[i].mu);
    }
    pthread_mutex_destroy(&s->state_mu);
    free(s->password);
    free(s);
}

static const svc_store_ops rs_ops = {
    .name = "redis",
    .put = rs_put,
    .get = rs_get,
    .list = rs_list,
    .stats = rs_stats,
    .close = rs_close,
};

void *svc_store_redis_open(const svc_store_desc *desc, const svc_store_ops **ops, char *err)
{
    if (!desc || !desc->spec) {
        ug_errf(err, "redis store: no spec");
        return NULL;
    }
    rs_store *s = calloc(1, sizeof *s);
    if (!s) {
        ug_errf(err, "redis store: out of memory");
        return NULL;
    }
    if (svc_store_redis_parse_spec(desc->spec, s->host, &s->port, &s->db, err) != 0) {
        free(s);
        return NULL;
    }
    const char *pw = getenv("UNDERSTORY_REDIS_PASSWORD");
    if (pw && pw[0]) {
        s->password = strdup(pw);
        if (!s->password) {
            free(s);
            ug_errf(err, "redis store: out of memory");
            return NULL;
        }
    }
    for (int b = 0; b < SVC_BUCKET_COUNT; b++) {
        s->max_count[b] = desc->max_count[b];
        s->max_bytes[b] = desc->max_bytes[b];
    }
    for (int i = 0; i < RS_POOL; i++) pthread_mutex_init(&s->conn[i].mu, NULL);
    pthread_mutex_init(&s->state_mu, NULL);
    atomic_init(&s->next, 0u);
    atomic_init(&s->down, 0);

    /* One connection now, so the log says at start whether Redis is there.
     * Failure is not fatal: calls answer 503 until Redis is reachable. */
    char cerr[UG_ERR_SIZE];
    pthread_mutex_lock(&s->conn[0].mu);
    if (rs_connect(s, &s->conn[0], cerr) == SVC_STORE_OK)
        fprintf(stderr, "STORE: redis %s:%d db %d connected\n", s->host, s->port, s->db);
    pthread_mutex_unlock(&s->conn[0].mu);
    *ops = &rs_ops;
    return s;
}

#endif /* UNDERSTORY_HAVE_HIREDIS */
