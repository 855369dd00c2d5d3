/*
 * srv_cache.h - a bounded, thread-safe LRU of reference-counted values keyed
 * by strings, with single-flight production.
 *
 * Holds generated scenes (with their serialised blobs), decoded maps and
 * rendered PNGs under one byte budget. Sizes are whatever the producer
 * declares (srv_cache_publish / srv_cache_add_bytes); when the total exceeds
 * the capacity, least recently used ready entries are dropped from the index.
 * A dropped entry is freed (value destroy callback) when the last reference
 * is released, so a value never disappears under a request that uses it.
 *
 * Single flight: srv_cache_acquire on a missing key inserts a pending entry
 * and makes the caller its producer; concurrent acquirers of the same key
 * wait (condition variable) until the producer publishes or fails it.
 */
#ifndef SRV_CACHE_H
#define SRV_CACHE_H

#include <stddef.h>
#include <stdint.h>

typedef struct srv_cache srv_cache;
typedef struct srv_cache_entry srv_cache_entry;
typedef void (*srv_cache_free_fn)(void *value);

typedef enum srv_cache_result {
    SRV_CACHE_HIT = 0,      /* ready value (possibly after waiting for its producer) */
    SRV_CACHE_PRODUCE = 1,  /* caller must srv_cache_publish or srv_cache_fail the entry */
    SRV_CACHE_FAILED = 2    /* the producer failed: status and message on the entry */
} srv_cache_result;

/* capacity in bytes (0 = keep nothing beyond the entries in use). */
srv_cache *srv_cache_create(uint64_t capacity);
/* Frees every entry; no references may be outstanding. NULL ok. */
void srv_cache_destroy(srv_cache *c);

/* Returns a referenced entry (release with srv_cache_release) and what the
 * caller has to do with it. `waited` (optional) is set when the call waited
 * for another thread's production. */
srv_cache_entry *srv_cache_acquire(srv_cache *c, const char *key, srv_cache_result *res,
                                   int *waited);
/* Non-blocking: a referenced ready entry, or NULL (absent, pending or failed). */
srv_cache_entry *srv_cache_lookup(srv_cache *c, const char *key);
/* Insert a ready value under key unless one exists; returns the referenced
 * entry that ends up in the cache (value is freed if another won the race). */
srv_cache_entry *srv_cache_put(srv_cache *c, const char *key, void *value, size_t bytes,
                               srv_cache_free_fn free_fn);

/* Producer side. publish takes ownership of value. fail: http status +
 * message handed to the waiters; the key is removed so a later request retries. */
void srv_cache_publish(srv_cache *c, srv_cache_entry *e, void *value, size_t bytes,
                       srv_cache_free_fn free_fn);
void srv_cache_fail(srv_cache *c, srv_cache_entry *e, int status, const char *message);

/* Account bytes added to a ready value after publication (lazy blobs). */
void srv_cache_add_bytes(srv_cache *c, srv_cache_entry *e, size_t bytes);

void srv_cache_release(srv_cache *c, srv_cache_entry *e);   /* NULL ok */

void *srv_cache_value(const srv_cache_entry *e);
int srv_cache_fail_status(const srv_cache_entry *e);
const char *srv_cache_fail_message(const srv_cache_entry *e);

typedef struct srv_cache_stats {
    uint64_t bytes, entries, capacity, evictions;
} srv_cache_stats;
void srv_cache_get_stats(srv_cache *c, srv_cache_stats *st);

#endif
