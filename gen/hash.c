/* hash.c - byte-string hashing and named sub-seeds (ug.h).
 *
 * ug_hash_bytes: FNV-1a over the bytes, started from a mixed seed, then the
 * lowbias32 finaliser over (state ^ length). Unsigned arithmetic only, so the
 * value is the same everywhere. Not cryptographic. */
#include <string.h>

#include "rng.h"
#include "ug.h"

uint32_t ug_hash_bytes(uint32_t seed, const void *data, size_t len)
{
    const unsigned char *p = data;
    uint32_t h = 0x811c9dc5u ^ ug_mix32(seed + 0x9e3779b9u);
    for (size_t i = 0; i < len; i++) {
        h ^= p[i];
        h *= 0x01000193u;
    }
    return ug_mix32(h ^ (uint32_t)len ^ ((uint32_t)((uint64_t)len >> 32) * 0x85ebca6bu));
}

uint32_t ug_subseed(uint32_t seed, const char *name)
{
    return ug_hash_bytes(seed, name, name ? strlen(name) : 0);
}
