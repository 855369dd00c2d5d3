/*
 * ur_asset_cache.h - a bounded cache of decoded asset files (texture mip
 * chains, parsed models), shared by every request and render thread of a
 * process, keyed by strings (the file id and how it was decoded; see
 * ur_assetset.c).
 *
 * Bounds: a byte budget and an entry count; least recently used entries go
 * first. An entry in use (acquired and not yet released: an ur_assetset
 * holds its entries) is never evicted, so the cache may exceed its budget
 * by what is in use at once, and shrinks back as soon as those are
 * released. With max_idle_s set, entries unused for longer are dropped too
 * (on every acquire and release, and by ur_asset_cache_trim), so a pack used
 * once does not stay resident, however large the budget.
 *
 * Loading: the first thread to ask for a missing key runs the loader
 * (outside the lock); threads asking for the same key meanwhile wait for
 * it instead of loading it again. A failed load is not cached.
 *
 * Thread-safe: every function may be called from any thread, except
 * ur_asset_cache_destroy, which needs every entry released.
 */
#ifndef UR_ASSET_CACHE_H
#define UR_ASSET_CACHE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define UR_ASSET_CACHE_DEFAULT_BYTES ((size_t)512 << 20)
#define UR_ASSET_CACHE_DEFAULT_ENTRIES 1024
#define UR_ASSET_CACHE_MAX_KEY 160

typedef struct ur_asset_cache_desc {
    size_t max_bytes;   /* budget of the values' bytes; 0 = UR_ASSET_CACHE_DEFAULT_BYTES */
    int max_entries;    /* 0 = UR_ASSET_CACHE_DEFAULT_ENTRIES */
    double max_idle_s;  /* > 0: drop entries unused for this long; 0 = only the budget */
} ur_asset_cache_desc;

typedef struct ur_asset_cache ur_asset_cache;
typedef struct ur_cache_entry ur_cache_entry;

/* NULL desc = defaults. NULL only when out of memory. */
ur_asset_cache *ur_asset_cache_create(const ur_asset_cache_desc *desc);
void ur_asset_cache_destroy(ur_asset_cache *c);   /* NULL ok; every entry must be released */

/* Loads the value of a key: *value and *bytes (what it occupies) on
 * success, returning 0; else a non-zero status (handed back to the
 * acquirer) and a message in err (256 bytes). */
typedef int (*ur_cache_load_fn)(void *user, void **value, size_t *bytes, char *err);

/* The entry of `key` (at most UR_ASSET_CACHE_MAX_KEY bytes), loaded with
 * `load` when absent; `free_value` frees a value when it is evicted.
 * The entry stays valid (and in memory) until ur_asset_cache_release.
 * On failure returns NULL, *status = the loader's status (or -1 for a bad
 * key or no memory) and err. `hit` (may be NULL) = 1 when no load ran. */
ur_cache_entry *ur_asset_cache_acquire(ur_asset_cache *c, const char *key, ur_cache_load_fn load,
                                       void (*free_value)(void *), void *user, int *hit, int *status,
                                       char *err);
void *ur_cache_entry_value(const ur_cache_entry *e);
void ur_asset_cache_release(ur_asset_cache *c, ur_cache_entry *e);   /* NULL e ok */

/* Evict down to the budget and drop idle entries now. */
void ur_asset_cache_trim(ur_asset_cache *c);

typedef struct ur_asset_cache_stats {
    size_t entries, bytes;          /* resident (loaded) */
    size_t in_use, in_use_bytes;    /* of those, acquired now */
    uint64_t hits, misses, evictions, expirations;
    size_t max_bytes;
    int max_entries;
} ur_asset_cache_stats;
void ur_asset_cache_get_stats(ur_asset_cache *c, ur_asset_cache_stats *out);

#ifdef __cplusplus
}
#endif
#endif /* UR_ASSET_CACHE_H */
