/*
 * cache.h - a bounded, thread-safe LRU of reference-counted values keyed
 * by strings, with single-flight production.
 *
 * Holds generated scenes (with their serialised blobs), decoded maps and
 * rendered PNGs under one byte budget. Sizes are whatever the producer
 * declares (svc_cache_publish / svc_cache_add_bytes); when the total exceeds
 * the capacity, least recently used ready entries are dropped from the index.
 * A dropped entry is freed (value destroy callback) when the last reference
 * is released, so a value never disappears under a request that uses it;
 * until then its bytes count as held, and the index keeps bytes + held
 * within the capacity (only the entries in use can push it over).
 *
 * Single flight: svc_cache_acquire on a missing key inserts a pending entry
 * and makes the caller its producer; concurrent acquirers of the same key
 * wait (condition variable) until the producer publishes or fails it.
 */
#ifndef SVC_CACHE_H
#define SVC_CACHE_H

#include <stddef.h>
#include <stdint.h>

typedef struct svc_cache svc_cache;
typedef struct svc_cache_entry svc_cache_entry;
typedef void (*svc_cache_free_fn)(void *value);

typedef enum svc_cache_result {
    SVC_CACHE_HIT = 0,      /* ready value (possibly after waiting for its producer) */
    SVC_CACHE_PRODUCE = 1,  /* caller must svc_cache_publish or svc_cache_fail the entry */
    SVC_CACHE_FAILED = 2    /* the producer failed: status and message on the entry */
} svc_cache_result;

/* capacity in bytes (0 = keep nothing beyond the entries in use). */
svc_cache *svc_cache_create(uint64_t capacity);
/* Frees every entry; no references may be outstanding. NULL ok. */
void svc_cache_destroy(svc_cache *c);

/* Returns a referenced entry (release with svc_cache_release) and what the
 * caller has to do with it. `waited` (optional) is set when the call waited
 * for another thread's production. */
svc_cache_entry *svc_cache_acquire(svc_cache *c, const char *key, svc_cache_result *res,
                                   int *waited);
/* Non-blocking: a referenced ready entry, or NULL (absent, pending or failed). */
svc_cache_entry *svc_cache_lookup(svc_cache *c, const char *key);
/* Insert a ready value under key unless one exists; returns the referenced
 * entry that ends up in the cache (value is freed if another won the race). */
svc_cache_entry *svc_cache_put(svc_cache *c, const char *key, void *value, size_t bytes,
                               svc_cache_free_fn free_fn);

/* Producer side. publish takes ownership of value. fail: a status (svc_status) +
 * message handed to the waiters; the key is removed so a later request retries. */
void svc_cache_publish(svc_cache *c, svc_cache_entry *e, void *value, size_t bytes,
                       svc_cache_free_fn free_fn);
void svc_cache_fail(svc_cache *c, svc_cache_entry *e, int status, const char *message);

/* Account bytes added to a ready value after publication (lazy blobs). */
void svc_cache_add_bytes(svc_cache *c, svc_cache_entry *e, size_t bytes);

void svc_cache_release(svc_cache *c, svc_cache_entry *e);   /* NULL ok */
/* One more reference to an entry already held. */
void svc_cache_ref(svc_cache *c, svc_cache_entry *e);

void *svc_cache_value(const svc_cache_entry *e);
int svc_cache_fail_status(const svc_cache_entry *e);
const char *svc_cache_fail_message(const svc_cache_entry *e);

typedef struct svc_cache_stats {
    uint64_t bytes, entries, capacity, evictions;
    uint64_t held;       /* bytes of entries out of the index but still in use */
} svc_cache_stats;
void svc_cache_get_stats(svc_cache *c, svc_cache_stats *st);

#endif
