/* cache.c - bounded LRU with single flight (cache.h). One mutex and one
 * condition variable guard the index; values are immutable once published
 * (lazily added parts are guarded by the value's own lock). */
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "cache.h"

enum { ST_PENDING, ST_READY, ST_FAILED };

struct svc_cache_entry {
    char *key;
    uint32_t hash;
    int state;
    int indexed;               /* in the hash table and LRU list */
    int held;                  /* out of the index, still referenced: its bytes count as held */
    unsigned refs;
    void *value;
    svc_cache_free_fn free_fn;
    size_t bytes;
    int fail_status;
    char fail_message[256];
    svc_cache_entry *hnext;    /* hash chain */
    svc_cache_entry *prev, *next;  /* LRU list: head = most recent */
};

struct svc_cache {
    pthread_mutex_t lock;
    pthread_cond_t cond;
    svc_cache_entry **table;
    size_t nbuckets, nentries;
    svc_cache_entry *head, *tail;
    uint64_t bytes, capacity, evictions;
    uint64_t held;             /* bytes of entries evicted (or never indexed) while in use */
};

static uint32_t hash_str(const char *s)
{
    uint32_t h = 2166136261u;
    for (; *s; s++)
        h = (h ^ (uint8_t)*s) * 16777619u;
    return h;
}

svc_cache *svc_cache_create(uint64_t capacity)
{
    svc_cache *c = calloc(1, sizeof *c);
    if (!c)
        return NULL;
    c->nbuckets = 256;
    c->table = calloc(c->nbuckets, sizeof *c->table);
    if (!c->table) {
        free(c);
        return NULL;
    }
    c->capacity = capacity;
    pthread_mutex_init(&c->lock, NULL);
    pthread_cond_init(&c->cond, NULL);
    return c;
}

static void entry_free(svc_cache_entry *e)
{
    if (e->value && e->free_fn)
        e->free_fn(e->value);
    free(e->key);
    free(e);
}

void svc_cache_destroy(svc_cache *c)
{
    if (!c)
        return;
    svc_cache_entry *e = c->head;
    while (e) {
        svc_cache_entry *n = e->next;
        entry_free(e);
        e = n;
    }
    free(c->table);
    pthread_cond_destroy(&c->cond);
    pthread_mutex_destroy(&c->lock);
    free(c);
}

static svc_cache_entry *find(svc_cache *c, const char *key, uint32_t h)
{
    for (svc_cache_entry *e = c->table[h & (c->nbuckets - 1)]; e; e = e->hnext)
        if (e->hash == h && !strcmp(e->key, key))
            return e;
    return NULL;
}

static void lru_unlink(svc_cache *c, svc_cache_entry *e)
{
    if (e->prev)
        e->prev->next = e->next;
    else
        c->head = e->next;
    if (e->next)
        e->next->prev = e->prev;
    else
        c->tail = e->prev;
    e->prev = e->next = NULL;
}

static void lru_push_front(svc_cache *c, svc_cache_entry *e)
{
    e->prev = NULL;
    e->next = c->head;
    if (c->head)
        c->head->prev = e;
    c->head = e;
    if (!c->tail)
        c->tail = e;
}

static void grow(svc_cache *c)
{
    size_t nb = c->nbuckets * 2;
    svc_cache_entry **t = calloc(nb, sizeof *t);
    if (!t)
        return;   /* keep the old table: longer chains, still correct */
    for (size_t i = 0; i < c->nbuckets; i++) {
        svc_cache_entry *e = c->table[i];
        while (e) {
            svc_cache_entry *n = e->hnext;
            e->hnext = t[e->hash & (nb - 1)];
            t[e->hash & (nb - 1)] = e;
            e = n;
        }
    }
    free(c->table);
    c->table = t;
    c->nbuckets = nb;
}

static svc_cache_entry *insert(svc_cache *c, const char *key, uint32_t h)
{
    svc_cache_entry *e = calloc(1, sizeof *e);
    if (!e)
        return NULL;
    e->key = strdup(key);
    if (!e->key) {
        free(e);
        return NULL;
    }
    e->hash = h;
    e->indexed = 1;
    e->refs = 1;   /* the index's reference */
    if (c->nentries + 1 > c->nbuckets)
        grow(c);
    size_t b = h & (c->nbuckets - 1);
    e->hnext = c->table[b];
    c->table[b] = e;
    c->nentries++;
    lru_push_front(c, e);
    return e;
}

/* Remove from index and LRU; drops the index's reference. Lock held. */
static void unindex(svc_cache *c, svc_cache_entry *e)
{
    if (!e->indexed)
        return;
    svc_cache_entry **pp = &c->table[e->hash & (c->nbuckets - 1)];
    while (*pp && *pp != e)
        pp = &(*pp)->hnext;
    if (*pp)
        *pp = e->hnext;
    lru_unlink(c, e);
    e->indexed = 0;
    c->nentries--;
    c->bytes -= e->bytes;
    if (--e->refs == 0) {
        entry_free(e);
    } else {
        /* still in use: resident until the last release */
        e->held = 1;
        c->held += e->bytes;
    }
}

/* Drop least recently used ready entries until what is resident (the
 * index and the entries still in use outside it) fits the capacity. */
static void evict(svc_cache *c)
{
    svc_cache_entry *e = c->tail;
    while (c->bytes + c->held > c->capacity && e) {
        svc_cache_entry *p = e->prev;
        if (e->state == ST_READY) {
            unindex(c, e);
            c->evictions++;
        }
        e = p;
    }
}

svc_cache_entry *svc_cache_acquire(svc_cache *c, const char *key, svc_cache_result *res,
                                   int *waited)
{
    uint32_t h = hash_str(key);
    if (waited)
        *waited = 0;
    pthread_mutex_lock(&c->lock);
    svc_cache_entry *e = find(c, key, h);
    if (!e) {
        e = insert(c, key, h);
        if (!e) {
            pthread_mutex_unlock(&c->lock);
            return NULL;
        }
        e->state = ST_PENDING;
        e->refs++;
        pthread_mutex_unlock(&c->lock);
        *res = SVC_CACHE_PRODUCE;
        return e;
    }
    e->refs++;
    if (e->state == ST_PENDING && waited)
        *waited = 1;
    while (e->state == ST_PENDING)
        pthread_cond_wait(&c->cond, &c->lock);
    if (e->state == ST_READY && e->indexed) {
        lru_unlink(c, e);
        lru_push_front(c, e);
    }
    *res = e->state == ST_READY ? SVC_CACHE_HIT : SVC_CACHE_FAILED;
    pthread_mutex_unlock(&c->lock);
    return e;
}

svc_cache_entry *svc_cache_lookup(svc_cache *c, const char *key)
{
    uint32_t h = hash_str(key);
    pthread_mutex_lock(&c->lock);
    svc_cache_entry *e = find(c, key, h);
    if (e && e->state == ST_READY) {
        e->refs++;
        lru_unlink(c, e);
        lru_push_front(c, e);
    } else {
        e = NULL;
    }
    pthread_mutex_unlock(&c->lock);
    return e;
}

svc_cache_entry *svc_cache_put(svc_cache *c, const char *key, void *value, size_t bytes,
                               svc_cache_free_fn free_fn)
{
    uint32_t h = hash_str(key);
    pthread_mutex_lock(&c->lock);
    svc_cache_entry *e = find(c, key, h);
    if (e && e->state == ST_READY) {
        e->refs++;
        pthread_mutex_unlock(&c->lock);
        if (free_fn)
            free_fn(value);
        return e;
    }
    if (e) {
        /* pending or failed under this key: keep ours outside the index */
        e = NULL;
    } else {
        e = insert(c, key, h);
    }
    if (!e) {
        e = calloc(1, sizeof *e);
        if (!e) {
            pthread_mutex_unlock(&c->lock);
            if (free_fn)
                free_fn(value);
            return NULL;
        }
        e->refs = 0;
    }
    e->state = ST_READY;
    e->value = value;
    e->free_fn = free_fn;
    e->bytes = bytes;
    e->refs++;
    if (e->indexed) {
        c->bytes += bytes;
    } else {
        e->held = 1;
        c->held += bytes;
    }
    evict(c);
    pthread_mutex_unlock(&c->lock);
    return e;
}

void svc_cache_publish(svc_cache *c, svc_cache_entry *e, void *value, size_t bytes,
                       svc_cache_free_fn free_fn)
{
    pthread_mutex_lock(&c->lock);
    e->value = value;
    e->free_fn = free_fn;
    e->bytes = bytes;
    e->state = ST_READY;
    if (e->indexed) {
        c->bytes += bytes;
        evict(c);
    }
    pthread_cond_broadcast(&c->cond);
    pthread_mutex_unlock(&c->lock);
}

void svc_cache_fail(svc_cache *c, svc_cache_entry *e, int status, const char *message)
{
    pthread_mutex_lock(&c->lock);
    e->state = ST_FAILED;
    e->fail_status = status;
    if (message) {
        strncpy(e->fail_message, message, sizeof e->fail_message - 1);
        e->fail_message[sizeof e->fail_message - 1] = 0;
    }
    unindex(c, e);
    pthread_cond_broadcast(&c->cond);
    pthread_mutex_unlock(&c->lock);
}

void svc_cache_add_bytes(svc_cache *c, svc_cache_entry *e, size_t bytes)
{
    pthread_mutex_lock(&c->lock);
    e->bytes += bytes;
    if (e->indexed)
        c->bytes += bytes;
    else if (e->held)
        c->held += bytes;
    evict(c);
    pthread_mutex_unlock(&c->lock);
}

void svc_cache_release(svc_cache *c, svc_cache_entry *e)
{
    if (!e)
        return;
    pthread_mutex_lock(&c->lock);
    int last = --e->refs == 0;
    if (last && e->held)
        c->held -= e->bytes;
    pthread_mutex_unlock(&c->lock);
    if (last)
        entry_free(e);
}

void svc_cache_ref(svc_cache *c, svc_cache_entry *e)
{
    pthread_mutex_lock(&c->lock);
    e->refs++;
    pthread_mutex_unlock(&c->lock);
}

void *svc_cache_value(const svc_cache_entry *e)
{
    return e->value;
}

int svc_cache_fail_status(const svc_cache_entry *e)
{
    return e->fail_status;
}

const char *svc_cache_fail_message(const svc_cache_entry *e)
{
    return e->fail_message;
}

void svc_cache_get_stats(svc_cache *c, svc_cache_stats *st)
{
    pthread_mutex_lock(&c->lock);
    st->bytes = c->bytes;
    st->held = c->held;
    st->entries = c->nentries;
    st->capacity = c->capacity;
    st->evictions = c->evictions;
    pthread_mutex_unlock(&c->lock);
}
