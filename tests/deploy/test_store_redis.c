/*
 * test_store_redis.c - the Redis store backend (server/service/store_redis.c)
 * against a real redis-server on loopback, and through the store dispatch
 * (server/service/store.c) side by side with the dir backend.
 *
 * Run by tests/deploy/store_redis.sh, which starts a private redis-server and
 * passes in the environment:
 *   REDIS_PORT   its port (the test uses databases 1..9 of it, flushed first)
 *   REDIS_STOP   shell command that stops it
 *   REDIS_START  shell command that starts it again on the same port and
 *                returns once it answers PING
 *   REDIS_PAUSE, REDIS_RESUME  shell commands that SIGSTOP / SIGCONT it
 */
#include <pthread.h>
#include <signal.h>
#include <stdint.h>
#include <time.h>

#include "../unit/check.h"
#include "store.h"
#include "ug.h"

static int redis_port;

/* A valid id (64 lowercase hex digits, like a SHA-256) made from a name:
 * FNV-1a of the name, four rounds. HID("x") lives until the end of the
 * enclosing block. */
static const char *hexid(char *out, const char *name)
{
    for (int r = 0; r < 4; r++) {
        uint64_t h = UINT64_C(1469598103934665603) ^ (uint64_t)r;
        for (const char *p = name; *p; p++) h = (h ^ (uint8_t)*p) * UINT64_C(1099511628211);
        snprintf(out + 16 * r, 17, "%016llx", (unsigned long long)h);
    }
    return out;
}
#define HID(name) hexid((char[65]){0}, name)

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

typedef struct store { const svc_store_ops *ops; void *self; } store;

static store open_spec(const char *spec, size_t max_count, uint64_t max_bytes, char *err)
{
    svc_store_desc d;
    memset(&d, 0, sizeof d);
    d.spec = spec;
    d.max_count[SVC_BUCKET_MAPS] = max_count;
    d.max_bytes[SVC_BUCKET_MAPS] = max_bytes;
    store s = { NULL, NULL };
    err[0] = '\0';
    s.self = svc_store_redis_open(&d, &s.ops, err);
    return s;
}

static store open_db(int db, size_t max_count, uint64_t max_bytes)
{
    char spec[64], err[UG_ERR_SIZE];
    snprintf(spec, sizeof spec, "redis://127.0.0.1:%d/%d", redis_port, db);
    store s = open_spec(spec, max_count, max_bytes, err);
    CHECK_MSG(s.self != NULL, "%s", err);
    return s;
}

static void close_store(store s)
{
    if (s.self) s.ops->close(s.self);
}

static void free_ids(char **ids, size_t n)
{
    for (size_t i = 0; i < n; i++) free(ids[i]);
    free(ids);
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

static void test_spec_rejects_bad(void)
{
    static const char *bad[] = {
        "redis://", "redis://host", "redis://host:", "redis://:6379", "redis://host:0",
        "redis://host:65536", "redis://host:6379x", "redis://host:+1", "redis://host:-1",
        "redis://host:06379", "redis://host:6379/", "redis://host:6379/x", "redis://host:6379/1/2",
        "redis://host:6379/01", "redis://host:6379/1234567", "redis://host:6379?db=1",
        "redis://user:pw@host:6379", "redis://ho st:6379", "redis://[::1:6379", "redis://[zz]:6379",
        "http://host:6379", "REDIS://host:6379", "redis:/host:6379", "redis://host:99999999999999",
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char err[UG_ERR_SIZE];
        store s = open_spec(bad[i], 0, 0, err);
        CHECK_MSG(s.self == NULL, "accepted '%s'", bad[i]);
        CHECK_MSG(err[0] != '\0', "no message for '%s'", bad[i]);
        CHECK_MSG(strstr(err, "store spec") != NULL, "'%s': %s", bad[i], err);
        close_store(s);
    }
}

/* Valid specs open even with nothing listening (port 1), and then answer
 * UNAVAILABLE quickly with a message. */
static void test_spec_accepts_good_and_opens_when_down(void)
{
    static const char *good[] = {
        "redis://127.0.0.1:1", "redis://localhost:1/0", "redis://[::1]:1/15", "redis://127.0.0.1:1/999999",
    };
    for (size_t i = 0; i < sizeof good / sizeof good[0]; i++) {
        char err[UG_ERR_SIZE];
        store s = open_spec(good[i], 0, 0, err);
        CHECK_MSG(s.self != NULL, "rejected '%s': %s", good[i], err);
        if (!s.self) continue;
        CHECK_STR(s.ops->name, "redis");
        double t0 = now_s();
        uint8_t *data = NULL;
        size_t len = 0;
        int st = s.ops->get(s.self, SVC_BUCKET_MAPS, HID("abc"), &data, &len, err);
        CHECK_MSG(st == SVC_STORE_UNAVAILABLE, "'%s': get gave %d", good[i], st);
        CHECK(strstr(err, "unavailable") != NULL);
        st = s.ops->put(s.self, SVC_BUCKET_MAPS, HID("abc"), "x", 1, err);
        CHECK(st == SVC_STORE_UNAVAILABLE);
        CHECK(now_s() - t0 < 3.0);
        close_store(s);
    }
}

static void test_put_get_list_stats(void)
{
    store s = open_db(1, 0, 0);
    if (!s.self) return;
    char err[UG_ERR_SIZE];
    const char bin[] = { 'a', 0, 'b', 0, (char)0xff, '\n' };
    CHECK(s.ops->put(s.self, SVC_BUCKET_MAPS, HID("ccc"), bin, sizeof bin, err) == SVC_STORE_OK);
    CHECK(s.ops->put(s.self, SVC_BUCKET_MAPS, HID("aaa"), "12345", 5, err) == SVC_STORE_OK);
    CHECK(s.ops->put(s.self, SVC_BUCKET_MAPS, HID("bbb"), "", 0, err) == SVC_STORE_OK);
    CHECK(s.ops->put(s.self, SVC_BUCKET_MAPS, HID("aaa"), "12345", 5, err) == SVC_STORE_EXISTS);
    CHECK(s.ops->put(s.self, SVC_BUCKET_RECIPES, HID("aaa"), "{}", 2, err) == SVC_STORE_OK);

    uint8_t *data = NULL;
    size_t len = 0;
    CHECK(s.ops->get(s.self, SVC_BUCKET_MAPS, HID("ccc"), &data, &len, err) == SVC_STORE_OK);
    CHECK(len == sizeof bin && data && memcmp(data, bin, sizeof bin) == 0);
    free(data);
    CHECK(s.ops->get(s.self, SVC_BUCKET_MAPS, HID("bbb"), &data, &len, err) == SVC_STORE_OK);
    CHECK(len == 0 && data != NULL);
    free(data);
    CHECK(s.ops->get(s.self, SVC_BUCKET_RECIPES, HID("aaa"), &data, &len, err) == SVC_STORE_OK);
    CHECK(len == 2 && memcmp(data, "{}", 2) == 0);
    free(data);
    CHECK(s.ops->get(s.self, SVC_BUCKET_MAPS, HID("zzz"), &data, &len, err) == SVC_STORE_NOTFOUND);
    CHECK(data == NULL && strstr(err, "not found") != NULL);
    CHECK(s.ops->get(s.self, SVC_BUCKET_RECIPES, HID("ccc"), &data, &len, err) == SVC_STORE_NOTFOUND);

    char **ids = NULL;
    size_t n = 0;
    CHECK(s.ops->list(s.self, SVC_BUCKET_MAPS, &ids, &n, err) == SVC_STORE_OK);
    CHECK(n == 3);
    if (n == 3) {
        const char *want[3] = { HID("aaa"), HID("bbb"), HID("ccc") };
        qsort(want, 3, sizeof want[0], cmp_str);
        for (int i = 0; i < 3; i++) CHECK_STR(ids[i], want[i]);
    }
    free_ids(ids, n);
    CHECK(s.ops->list(s.self, SVC_BUCKET_RECIPES, &ids, &n, err) == SVC_STORE_OK);
    CHECK(n == 1);
    free_ids(ids, n);

    size_t count = 0;
    uint64_t bytes = 0;
    CHECK(s.ops->stats(s.self, SVC_BUCKET_MAPS, &count, &bytes, err) == SVC_STORE_OK);
    CHECK(count == 3 && bytes == sizeof bin + 5);
    CHECK(s.ops->stats(s.self, SVC_BUCKET_RECIPES, &count, &bytes, err) == SVC_STORE_OK);
    CHECK(count == 1 && bytes == 2);

    /* Another "replica" sees the same objects. */
    store t = open_db(1, 0, 0);
    if (t.self) {
        CHECK(t.ops->get(t.self, SVC_BUCKET_MAPS, HID("aaa"), &data, &len, err) == SVC_STORE_OK);
        CHECK(len == 5 && memcmp(data, "12345", 5) == 0);
        free(data);
        CHECK(t.ops->put(t.self, SVC_BUCKET_MAPS, HID("ccc"), bin, sizeof bin, err) == SVC_STORE_EXISTS);
    }
    close_store(t);
    /* Another database does not. */
    store u = open_db(2, 0, 0);
    if (u.self) {
        CHECK(u.ops->get(u.self, SVC_BUCKET_MAPS, HID("aaa"), &data, &len, err) == SVC_STORE_NOTFOUND);
        CHECK(u.ops->stats(u.self, SVC_BUCKET_MAPS, &count, &bytes, err) == SVC_STORE_OK);
        CHECK(count == 0 && bytes == 0);
    }
    close_store(u);
    close_store(s);
}

static void test_invalid_ids(void)
{
    store s = open_db(1, 0, 0);
    if (!s.self) return;
    char err[UG_ERR_SIZE];
    char upper[65], short63[64], long65[66];
    snprintf(upper, sizeof upper, "%s", HID("u"));
    upper[3] = 'A';
    memcpy(short63, HID("s"), 63);
    short63[63] = '\0';
    snprintf(long65, sizeof long65, "%s0", HID("l"));
    const char *bad[] = { "", "../x", "a b", "aaa", upper, short63, long65, "default" };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        uint8_t *data = NULL;
        size_t len = 0;
        CHECK_MSG(s.ops->put(s.self, SVC_BUCKET_MAPS, bad[i], "x", 1, err) == SVC_STORE_IO, "'%s'", bad[i]);
        CHECK(strstr(err, "invalid id") != NULL);
        CHECK(s.ops->get(s.self, SVC_BUCKET_MAPS, bad[i], &data, &len, err) == SVC_STORE_NOTFOUND);
    }
    close_store(s);
}

static void test_large_object(void)
{
    store s = open_db(3, 0, 0);
    if (!s.self) return;
    char err[UG_ERR_SIZE];
    size_t n = (size_t)16 << 20;
    uint8_t *big = malloc(n);
    CHECK(big != NULL);
    if (!big) { close_store(s); return; }
    for (size_t i = 0; i < n; i++) big[i] = (uint8_t)(i * 2654435761u >> 24);
    CHECK(s.ops->put(s.self, SVC_BUCKET_MAPS, HID("big"), big, n, err) == SVC_STORE_OK);
    uint8_t *data = NULL;
    size_t len = 0;
    CHECK(s.ops->get(s.self, SVC_BUCKET_MAPS, HID("big"), &data, &len, err) == SVC_STORE_OK);
    CHECK(len == n && data && memcmp(data, big, n) == 0);
    free(data);
    free(big);
    close_store(s);
}

static void test_quota(void)
{
    char err[UG_ERR_SIZE];
    store s = open_db(4, 2, 0);
    if (s.self) {
        CHECK(s.ops->put(s.self, SVC_BUCKET_MAPS, HID("a"), "1", 1, err) == SVC_STORE_OK);
        CHECK(s.ops->put(s.self, SVC_BUCKET_MAPS, HID("b"), "1", 1, err) == SVC_STORE_OK);
        CHECK(s.ops->put(s.self, SVC_BUCKET_MAPS, HID("c"), "1", 1, err) == SVC_STORE_FULL);
        CHECK(strstr(err, "quota") != NULL);
        CHECK(s.ops->put(s.self, SVC_BUCKET_MAPS, HID("a"), "1", 1, err) == SVC_STORE_EXISTS);
        /* Quotas are per bucket: recipes have none here. */
        CHECK(s.ops->put(s.self, SVC_BUCKET_RECIPES, HID("c"), "1", 1, err) == SVC_STORE_OK);
        uint8_t *data = NULL;
        size_t len = 0;
        CHECK(s.ops->get(s.self, SVC_BUCKET_MAPS, HID("c"), &data, &len, err) == SVC_STORE_NOTFOUND);
    }
    close_store(s);
    store t = open_db(5, 0, 10);
    if (t.self) {
        CHECK(t.ops->put(t.self, SVC_BUCKET_MAPS, HID("a"), "123456", 6, err) == SVC_STORE_OK);
        CHECK(t.ops->put(t.self, SVC_BUCKET_MAPS, HID("b"), "12345", 5, err) == SVC_STORE_FULL);
        CHECK(t.ops->put(t.self, SVC_BUCKET_MAPS, HID("c"), "1234", 4, err) == SVC_STORE_OK);
        size_t count = 0;
        uint64_t bytes = 0;
        CHECK(t.ops->stats(t.self, SVC_BUCKET_MAPS, &count, &bytes, err) == SVC_STORE_OK);
        CHECK(count == 2 && bytes == 10);
    }
    close_store(t);
}

/* Two "replicas" (stores), four threads each, racing on the same ids. */
enum { RACE_THREADS = 8, RACE_IDS = 150 };
typedef struct race { store *s; int created, exists, other; int distinct; int tid; } race;

static void *race_main(void *arg)
{
    race *r = arg;
    char err[UG_ERR_SIZE], id[65], buf[RACE_IDS + 1];
    memset(buf, 'x', sizeof buf);
    for (int i = 0; i < RACE_IDS; i++) {
        if (r->distinct) snprintf(id, sizeof id, "%056x%08x", (unsigned)r->tid + 1, (unsigned)i);
        else snprintf(id, sizeof id, "%064x", (unsigned)i);
        int st = r->s->ops->put(r->s->self, SVC_BUCKET_MAPS, id, buf, (size_t)i + 1, err);
        if (st == SVC_STORE_OK) r->created++;
        else if (st == SVC_STORE_EXISTS || st == SVC_STORE_FULL) r->exists++;
        else r->other++;
    }
    return NULL;
}

static void run_race(int db, size_t max_count, int distinct, int *created, int *exists, int *other)
{
    store a = open_db(db, max_count, 0), b = open_db(db, max_count, 0);
    race rs[RACE_THREADS];
    pthread_t th[RACE_THREADS];
    *created = *exists = *other = 0;
    if (a.self && b.self) {
        for (int i = 0; i < RACE_THREADS; i++) {
            rs[i] = (race){ (i & 1) ? &b : &a, 0, 0, 0, distinct, i };
            pthread_create(&th[i], NULL, race_main, &rs[i]);
        }
        for (int i = 0; i < RACE_THREADS; i++) {
            pthread_join(th[i], NULL);
            *created += rs[i].created;
            *exists += rs[i].exists;
            *other += rs[i].other;
        }
    }
    close_store(a);
    close_store(b);
}

static void test_concurrent_puts_count_once(void)
{
    int created, exists, other;
    run_race(6, 0, 0, &created, &exists, &other);
    CHECK_MSG(created == RACE_IDS, "created %d", created);
    CHECK(exists == RACE_THREADS * RACE_IDS - RACE_IDS);
    CHECK(other == 0);
    store s = open_db(6, 0, 0);
    if (!s.self) return;
    char err[UG_ERR_SIZE];
    size_t count = 0;
    uint64_t bytes = 0;
    CHECK(s.ops->stats(s.self, SVC_BUCKET_MAPS, &count, &bytes, err) == SVC_STORE_OK);
    CHECK(count == RACE_IDS);
    CHECK_MSG(bytes == (uint64_t)RACE_IDS * (RACE_IDS + 1) / 2, "bytes %llu", (unsigned long long)bytes);
    close_store(s);
}

static void test_concurrent_quota_never_overshoots(void)
{
    int created, exists, other;
    run_race(7, 100, 1, &created, &exists, &other);
    CHECK_MSG(created == 100, "created %d", created);
    CHECK(other == 0);
    store s = open_db(7, 0, 0);
    if (!s.self) return;
    char err[UG_ERR_SIZE];
    size_t count = 0;
    uint64_t bytes = 0;
    char **ids = NULL;
    size_t n = 0;
    CHECK(s.ops->stats(s.self, SVC_BUCKET_MAPS, &count, &bytes, err) == SVC_STORE_OK);
    CHECK(count == 100);
    CHECK(s.ops->list(s.self, SVC_BUCKET_MAPS, &ids, &n, err) == SVC_STORE_OK);
    CHECK(n == 100);
    for (size_t i = 1; i < n; i++) CHECK(strcmp(ids[i - 1], ids[i]) < 0);
    free_ids(ids, n);
    close_store(s);
}

static int run_env(const char *name)
{
    const char *cmd = getenv(name);
    if (!cmd) {
        fprintf(stderr, "%s not set\n", name);
        return -1;
    }
    return system(cmd);
}

/* Redis restarts between two calls: the pooled connection is stale; the
 * next call retries on a fresh one and succeeds without a 503. */
static void test_restart_is_transparent(void)
{
    store s = open_db(8, 0, 0);
    if (!s.self) return;
    char err[UG_ERR_SIZE];
    CHECK(s.ops->put(s.self, SVC_BUCKET_MAPS, HID("before"), "1", 1, err) == SVC_STORE_OK);
    CHECK(run_env("REDIS_STOP") == 0);
    CHECK(run_env("REDIS_START") == 0);
    int st = s.ops->put(s.self, SVC_BUCKET_MAPS, HID("after"), "1", 1, err);
    CHECK_MSG(st == SVC_STORE_OK, "%d %s", st, err);
    close_store(s);
}

/* Redis down: every call answers UNAVAILABLE, none blocks; back up: calls
 * work again on the same store, by themselves. */
static void test_outage_and_recovery(void)
{
    store s = open_db(9, 0, 0);
    if (!s.self) return;
    char err[UG_ERR_SIZE];
    uint8_t *data = NULL;
    size_t len = 0;
    CHECK(s.ops->put(s.self, SVC_BUCKET_MAPS, HID("m1"), "1", 1, err) == SVC_STORE_OK);
    CHECK(run_env("REDIS_STOP") == 0);
    double t0 = now_s();
    int unavailable = 0;
    for (int i = 0; i < 50; i++) {
        char **ids = NULL;
        size_t n = 0, count = 0;
        uint64_t bytes = 0;
        unavailable += s.ops->get(s.self, SVC_BUCKET_MAPS, HID("m1"), &data, &len, err) == SVC_STORE_UNAVAILABLE;
        unavailable += s.ops->put(s.self, SVC_BUCKET_MAPS, HID("m2"), "1", 1, err) == SVC_STORE_UNAVAILABLE;
        unavailable += s.ops->list(s.self, SVC_BUCKET_MAPS, &ids, &n, err) == SVC_STORE_UNAVAILABLE;
        unavailable += s.ops->stats(s.self, SVC_BUCKET_MAPS, &count, &bytes, err) == SVC_STORE_UNAVAILABLE;
    }
    double dt = now_s() - t0;
    CHECK_MSG(unavailable == 200, "%d of 200 calls unavailable", unavailable);
    CHECK(strstr(err, "unavailable") != NULL);
    CHECK_MSG(dt < 5.0, "200 calls during the outage took %.2f s", dt);
    printf("     outage: 200 calls answered 503 in %.3f s (%s)\n", dt, err);

    CHECK(run_env("REDIS_START") == 0);
    t0 = now_s();
    int st = SVC_STORE_UNAVAILABLE;
    while (now_s() - t0 < 10.0) {
        st = s.ops->put(s.self, SVC_BUCKET_MAPS, HID("m2"), "22", 2, err);
        if (st != SVC_STORE_UNAVAILABLE) break;
        struct timespec ts = { 0, 20 * 1000000 };
        nanosleep(&ts, NULL);
    }
    CHECK_MSG(st == SVC_STORE_OK, "after restart: %d %s", st, err);
    printf("     recovered %.3f s after Redis answered again\n", now_s() - t0);
    CHECK(s.ops->get(s.self, SVC_BUCKET_MAPS, HID("m2"), &data, &len, err) == SVC_STORE_OK);
    CHECK(len == 2);
    free(data);
    close_store(s);
}

typedef struct probe { store *s; int st; double dt; } probe;

static void *probe_main(void *arg)
{
    probe *p = arg;
    char err[UG_ERR_SIZE];
    uint8_t *data = NULL;
    size_t len = 0;
    double t0 = now_s();
    p->st = p->s->ops->get(p->s->self, SVC_BUCKET_MAPS, HID("h1"), &data, &len, err);
    p->dt = now_s() - t0;
    free(data);
    return NULL;
}

/* Redis hung (SIGSTOP: connections are accepted by the kernel, nothing
 * answers): calls give up after the I/O timeout with UNAVAILABLE instead of
 * blocking the request; after SIGCONT they work again. */
static void test_hung_redis_times_out(void)
{
    store s = open_db(9, 0, 0);
    if (!s.self) return;
    char err[UG_ERR_SIZE];
    uint8_t *data = NULL;
    size_t len = 0;
    CHECK(s.ops->put(s.self, SVC_BUCKET_MAPS, HID("h1"), "1", 1, err) == SVC_STORE_OK);
    CHECK(run_env("REDIS_PAUSE") == 0);
    for (int i = 0; i < 2; i++) {
        /* One caller probes the hung Redis and waits for the I/O timeout... */
        probe p = { &s, 0, 0.0 };
        pthread_t th;
        pthread_create(&th, NULL, probe_main, &p);
        struct timespec ts = { 0, 300 * 1000000 };
        nanosleep(&ts, NULL);
        /* ...while every other caller is answered at once, once the store
         * knows Redis is down (i = 1); before the first timeout (i = 0) it
         * cannot know, and the call is only bounded. */
        double t0 = now_s();
        int st = s.ops->get(s.self, SVC_BUCKET_MAPS, HID("h1"), &data, &len, err);
        double dt = now_s() - t0;
        CHECK_MSG(st == SVC_STORE_UNAVAILABLE, "call during the probe gave %d", st);
        CHECK_MSG(dt < (i == 0 ? 8.0 : 0.5), "call %d during the probe took %.2f s", i, dt);
        pthread_join(th, NULL);
        CHECK_MSG(p.st == SVC_STORE_UNAVAILABLE, "probe %d during the hang gave %d", i, p.st);
        CHECK_MSG(p.dt < 8.0, "probe %d during the hang took %.2f s", i, p.dt);
        printf("     hung Redis: probe %d answered %d after %.2f s, another call after %.3f s\n",
               i, p.st, p.dt, dt);
        ts.tv_sec = 1;   /* past the longest backoff */
        ts.tv_nsec = 100 * 1000000;
        nanosleep(&ts, NULL);
    }
    CHECK(run_env("REDIS_RESUME") == 0);
    double t0 = now_s();
    int st = SVC_STORE_UNAVAILABLE;
    while (now_s() - t0 < 10.0) {
        st = s.ops->get(s.self, SVC_BUCKET_MAPS, HID("h1"), &data, &len, err);
        if (st != SVC_STORE_UNAVAILABLE) break;
        struct timespec ts = { 0, 20 * 1000000 };
        nanosleep(&ts, NULL);
    }
    CHECK_MSG(st == SVC_STORE_OK && len == 1, "after SIGCONT: %d %s", st, err);
    free(data);
    close_store(s);
}

/* The same sequence through svc_store_open() (server/service/store.c) on the
 * dir backend and on Redis: both must answer alike (the server cannot tell
 * them apart), and the dispatch must pick the backend from the spec. */
static void run_contract(svc_store *st, const char *name, int *codes, int *ncodes)
{
    char err[UG_ERR_SIZE];
    int n = 0;
    uint8_t *data = NULL;
    size_t len = 0, count = 0;
    uint64_t bytes = 0;
    char **ids = NULL;
    size_t nids = 0;
    codes[n++] = svc_store_put(st, SVC_BUCKET_MAPS, HID("bb"), "12345", 5, err);
    codes[n++] = svc_store_put(st, SVC_BUCKET_MAPS, HID("aa"), "123", 3, err);
    codes[n++] = svc_store_put(st, SVC_BUCKET_MAPS, HID("aa"), "123", 3, err);
    codes[n++] = svc_store_put(st, SVC_BUCKET_MAPS, HID("cc"), "1", 1, err);         /* count quota 2 */
    codes[n++] = svc_store_put(st, SVC_BUCKET_RECIPES, HID("r1"), "{\"a\":1}", 7, err);
    codes[n++] = svc_store_put(st, SVC_BUCKET_RECIPES, HID("r2"), "{\"a\":22}", 8, err); /* bytes quota 10 */
    codes[n++] = svc_store_put(st, SVC_BUCKET_MAPS, "../x", "1", 1, err);   /* invalid id */
    static char big[(64u << 10) + 1];
    codes[n++] = svc_store_put(st, SVC_BUCKET_RECIPES, HID("big"), big, sizeof big, err); /* over the object limit */
    codes[n++] = svc_store_get(st, SVC_BUCKET_MAPS, HID("aa"), &data, &len, err);
    CHECK_MSG(len == 3 && data && memcmp(data, "123", 3) == 0, "%s: get aa", name);
    free(data);
    data = NULL;
    codes[n++] = svc_store_get(st, SVC_BUCKET_MAPS, HID("zz"), &data, &len, err);
    CHECK_MSG(data == NULL, "%s: get of a missing id returns no data", name);
    codes[n++] = svc_store_get(st, SVC_BUCKET_RECIPES, HID("aa"), &data, &len, err);
    codes[n++] = svc_store_list(st, SVC_BUCKET_MAPS, &ids, &nids, err);
    {
        const char *want[2] = { HID("aa"), HID("bb") };
        qsort(want, 2, sizeof want[0], cmp_str);
        CHECK_MSG(nids == 2 && !strcmp(ids[0], want[0]) && !strcmp(ids[1], want[1]), "%s: list", name);
    }
    svc_store_free_list(ids, nids);
    codes[n++] = svc_store_stats(st, SVC_BUCKET_MAPS, &count, &bytes, err);
    CHECK_MSG(count == 2 && bytes == 8, "%s: stats maps %zu %llu", name, count, (unsigned long long)bytes);
    codes[n++] = svc_store_stats(st, SVC_BUCKET_RECIPES, &count, &bytes, err);
    CHECK_MSG(count == 1 && bytes == 7, "%s: stats recipes %zu %llu", name, count, (unsigned long long)bytes);
    *ncodes = n;
}

static void test_same_contract_as_dir_backend(void)
{
    static const int expect[] = {
        SVC_STORE_OK, SVC_STORE_OK, SVC_STORE_EXISTS, SVC_STORE_FULL, SVC_STORE_OK, SVC_STORE_FULL,
        SVC_STORE_IO, SVC_STORE_FULL, SVC_STORE_OK, SVC_STORE_NOTFOUND, SVC_STORE_NOTFOUND,
        SVC_STORE_OK, SVC_STORE_OK, SVC_STORE_OK,
    };
    char dir[] = "/tmp/understory-store-dir.XXXXXX", spec[64], err[UG_ERR_SIZE];
    CHECK(mkdtemp(dir) != NULL);
    snprintf(spec, sizeof spec, "redis://127.0.0.1:%d/10", redis_port);
    const char *specs[2] = { "", spec };
    const char *names[2] = { "dir", "redis" };
    int codes[2][32], n[2] = { 0, 0 };
    for (int i = 0; i < 2; i++) {
        svc_store_desc d;
        memset(&d, 0, sizeof d);
        d.spec = specs[i];
        d.data_dir = dir;
        d.max_count[SVC_BUCKET_MAPS] = 2;
        d.max_bytes[SVC_BUCKET_RECIPES] = 10;
        svc_store *st = svc_store_open(&d, err);
        CHECK_MSG(st != NULL, "%s: %s", names[i], err);
        if (!st) continue;
        CHECK_STR(svc_store_backend(st), names[i]);
        run_contract(st, names[i], codes[i], &n[i]);
        svc_store_close(st);
    }
    CHECK(n[0] == (int)(sizeof expect / sizeof expect[0]) && n[1] == n[0]);
    for (int k = 0; k < n[0] && k < n[1]; k++) {
        CHECK_MSG(codes[0][k] == expect[k], "dir step %d: %d, expected %d", k, codes[0][k], expect[k]);
        CHECK_MSG(codes[1][k] == codes[0][k], "step %d: redis %d, dir %d", k, codes[1][k], codes[0][k]);
    }
    svc_store_desc bad;
    memset(&bad, 0, sizeof bad);
    bad.spec = "redis://127.0.0.1:6379/x";
    bad.data_dir = dir;
    CHECK(svc_store_open(&bad, err) == NULL && strstr(err, "database") != NULL);
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    CHECK(system(cmd) == 0);
}

int main(void)
{
    signal(SIGPIPE, SIG_IGN);
    const char *p = getenv("REDIS_PORT");
    if (!p) {
        fprintf(stderr, "REDIS_PORT not set: run through tests/deploy/store_redis.sh\n");
        return 2;
    }
    redis_port = atoi(p);
    RUN(test_spec_rejects_bad);
    RUN(test_spec_accepts_good_and_opens_when_down);
    RUN(test_put_get_list_stats);
    RUN(test_invalid_ids);
    RUN(test_large_object);
    RUN(test_quota);
    RUN(test_concurrent_puts_count_once);
    RUN(test_concurrent_quota_never_overshoots);
    RUN(test_restart_is_transparent);
    RUN(test_outage_and_recovery);
    RUN(test_hung_redis_times_out);
    RUN(test_same_contract_as_dir_backend);
    return REPORT();
}
