/*
 * ur_asset_cache.c - the shared bounded cache of decoded asset files
 * (ur_asset_cache.h): one mutex, a doubly linked list in recency order (head
 * = most recently used), entries found by a linear scan (at most
 * max_entries, default 1024: microseconds against the milliseconds of a
 * decode), a condition variable for threads waiting on a load in flight.
 */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ug.h"
#include "ur_asset_cache.h"

enum { ST_LOADING, ST_READY };

struct ur_cache_entry {
    char *key;
    void *value;
    size_t bytes;
    void (*free_value)(void *);
    int refs;
    int state;
    double last_use;        /* monotonic seconds */
    ur_cache_entry *prev, *next;
};

struct ur_asset_cache {
    pthread_mutex_t lock;
    pthread_cond_t loaded;
    ur_cache_entry *head, *tail;
    size_t entries, bytes;         /* ready entries and their bytes */
    size_t max_bytes;
    int max_entries;
    double max_idle;
    uint64_t hits, misses, evictions, expirations;
};

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

ur_asset_cache *ur_asset_cache_create(const ur_asset_cache_desc *desc)
{
    ur_asset_cache *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    ur_asset_cache_desc d = {0};
    if (desc) d = *desc;
    c->max_bytes = d.max_bytes ? d.max_bytes : UR_ASSET_CACHE_DEFAULT_BYTES;
    c->max_entries = d.max_entries > 0 ? d.max_entries : UR_ASSET_CACHE_DEFAULT_ENTRIES;
    c->max_idle = d.max_idle_s > 0.0 ? d.max_idle_s : 0.0;
    pthread_mutex_init(&c->lock, NULL);
    pthread_cond_init(&c->loaded, NULL);
    return c;
}

static void unlink_entry(ur_asset_cache *c, ur_cache_entry *e)
{
    if (e->prev) e->prev->next = e->next;
    else c->head = e->next;
    if (e->next) e->next->prev = e->prev;
    else c->tail = e->prev;
    e->prev = e->next = NULL;
}

static void push_front(ur_asset_cache *c, ur_cache_entry *e)
{
    e->prev = NULL;
    e->next = c->head;
    if (c->head) c->head->prev = e;
    c->head = e;
    if (!c->tail) c->tail = e;
}

static void free_entry(ur_cache_entry *e)
{
    if (e->free_value && e->value) e->free_value(e->value);
    free(e->key);
    free(e);
}

/* Under the lock: drop idle entries, then evict from the least recently
 * used end until within the budget. Entries in use or loading stay. Values
 * are freed after the lock is released (*dead: a list through ->next). */
static void shrink(ur_asset_cache *c, ur_cache_entry **dead)
{
    double t = c->max_idle > 0.0 ? now_s() : 0.0;
    for (ur_cache_entry *e = c->tail, *prev; e; e = prev) {
        prev = e->prev;
        if (e->state != ST_READY || e->refs > 0) continue;
        int idle = c->max_idle > 0.0 && t - e->last_use > c->max_idle;
        int over = c->bytes > c->max_bytes || c->entries > (size_t)c->max_entries;
        if (!idle && !over) continue;
        unlink_entry(c, e);
        c->entries--;
        c->bytes -= e->bytes;
        if (idle && !over) c->expirations++;
        else c->evictions++;
        e->next = *dead;
        *dead = e;
    }
}

static void free_dead(ur_cache_entry *dead)
{
    while (dead) {
        ur_cache_entry *n = dead->next;
        free_entry(dead);
        dead = n;
    }
}

ur_cache_entry *ur_asset_cache_acquire(ur_asset_cache *c, const char *key, ur_cache_load_fn load,
                                       void (*free_value)(void *), void *user, int *hit, int *status,
                                       char *err)
{
    int st_dummy, hit_dummy;
    if (!status) status = &st_dummy;
    if (!hit) hit = &hit_dummy;
    *hit = 0;
    *status = -1;
    if (!c || !key || !load || strlen(key) > UR_ASSET_CACHE_MAX_KEY) {
        ug_errf(err, "asset cache: bad key or loader");
        return NULL;
    }
    pthread_mutex_lock(&c->lock);
    for (;;) {
        ur_cache_entry *e = c->head;
        while (e && strcmp(e->key, key)) e = e->next;
        if (!e) break;
        if (e->state == ST_READY) {
            e->refs++;
            e->last_use = now_s();
            unlink_entry(c, e);
            push_front(c, e);
            c->hits++;
            pthread_mutex_unlock(&c->lock);
            *hit = 1;
            *status = 0;
            return e;
        }
        /* another thread is loading it: wait, then look again (a failed
         * load removes the entry, and this thread loads it itself) */
        pthread_cond_wait(&c->loaded, &c->lock);
    }
    ur_cache_entry *e = calloc(1, sizeof *e);
    char *k = e ? strdup(key) : NULL;
    if (!e || !k) {
        free(e);
        pthread_mutex_unlock(&c->lock);
        ug_errf(err, "asset cache: out of memory");
        return NULL;
    }
    e->key = k;
    e->state = ST_LOADING;
    e->refs = 1;
    e->free_value = free_value;
    push_front(c, e);
    c->misses++;
    pthread_mutex_unlock(&c->lock);

    void *value = NULL;
    size_t bytes = 0;
    char lerr[256] = "";
    int rc = load(user, &value, &bytes, lerr);

    ur_cache_entry *dead = NULL;
    pthread_mutex_lock(&c->lock);
    if (rc != 0) {
        unlink_entry(c, e);
        pthread_cond_broadcast(&c->loaded);
        pthread_mutex_unlock(&c->lock);
        e->value = NULL;
        free_entry(e);
        if (value && free_value) free_value(value);
        *status = rc;
        ug_errf(err, "%s", lerr[0] ? lerr : "cannot load");
        return NULL;
    }
    e->value = value;
    e->bytes = bytes + sizeof *e + strlen(k) + 1;
    e->state = ST_READY;
    e->last_use = now_s();
    c->entries++;
    c->bytes += e->bytes;
    shrink(c, &dead);
    pthread_cond_broadcast(&c->loaded);
    pthread_mutex_unlock(&c->lock);
    free_dead(dead);
    *status = 0;
    return e;
}

void *ur_cache_entry_value(const ur_cache_entry *e)
{
    return e ? e->value : NULL;
}

void ur_asset_cache_release(ur_asset_cache *c, ur_cache_entry *e)
{
    if (!c || !e) return;
    ur_cache_entry *dead = NULL;
    pthread_mutex_lock(&c->lock);
    if (e->refs > 0) e->refs--;
    e->last_use = now_s();
    shrink(c, &dead);
    pthread_mutex_unlock(&c->lock);
    free_dead(dead);
}

void ur_asset_cache_trim(ur_asset_cache *c)
{
    if (!c) return;
    ur_cache_entry *dead = NULL;
    pthread_mutex_lock(&c->lock);
    shrink(c, &dead);
    pthread_mutex_unlock(&c->lock);
    free_dead(dead);
}

void ur_asset_cache_get_stats(ur_asset_cache *c, ur_asset_cache_stats *out)
{
    memset(out, 0, sizeof *out);
    if (!c) return;
    pthread_mutex_lock(&c->lock);
    out->entries = c->entries;
    out->bytes = c->bytes;
    for (const ur_cache_entry *e = c->head; e; e = e->next)
        if (e->state == ST_READY && e->refs > 0) {
            out->in_use++;
            out->in_use_bytes += e->bytes;
        }
    out->hits = c->hits;
    out->misses = c->misses;
    out->evictions = c->evictions;
    out->expirations = c->expirations;
    out->max_bytes = c->max_bytes;
    out->max_entries = c->max_entries;
    pthread_mutex_unlock(&c->lock);
}

void ur_asset_cache_destroy(ur_asset_cache *c)
{
    if (!c) return;
    for (ur_cache_entry *e = c->head, *n; e; e = n) {
        n = e->next;
        free_entry(e);
    }
    pthread_mutex_destroy(&c->lock);
    pthread_cond_destroy(&c->loaded);
    free(c);
}
