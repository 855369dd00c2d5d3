/* rng.h - integer hashing helpers and the PCG32 random number generator
 * (internal to understory_gen).
 *
 * Everything here is unsigned 32/64-bit integer arithmetic, so results are
 * identical on every compiler, optimisation level and machine. Floats are
 * built from integer bits (never from division by RAND_MAX or the like).
 */
#ifndef UG_RNG_H
#define UG_RNG_H

#include <stdint.h>

/* A strong 32-bit integer finaliser ("lowbias32", C. Wellons): every input bit
 * affects every output bit. Bijective. */
static inline uint32_t ug_mix32(uint32_t h)
{
    h ^= h >> 16;
    h *= 0x7feb352du;
    h ^= h >> 15;
    h *= 0x846ca68bu;
    h ^= h >> 16;
    return h;
}

/* Lattice hash of integer cell (x, y) under a (pre-mixed) seed. Written as
 * mix(x * UG_HASH_PX ^ (y * UG_HASH_PY ^ seed)) so rows can hoist the y part. */
#define UG_HASH_PX 0x8da6b343u
#define UG_HASH_PY 0xd8163841u
static inline uint32_t ug_hash_row(uint32_t seed, uint32_t y) { return y * UG_HASH_PY ^ seed; }
static inline uint32_t ug_hash_cell(uint32_t row, uint32_t x) { return ug_mix32(x * UG_HASH_PX ^ row); }
static inline uint32_t ug_hash2(uint32_t seed, uint32_t x, uint32_t y)
{
    return ug_hash_cell(ug_hash_row(seed, y), x);
}

/* Derived seed number `index` of `seed` (octaves, chunks, ...). */
static inline uint32_t ug_seed_index(uint32_t seed, uint32_t index)
{
    return ug_mix32(seed ^ ug_mix32(index + 0x9e3779b9u));
}

/* Uniform float in [0, 1) from the top 24 bits of a 32-bit integer. */
static inline float ug_u32_to_unit(uint32_t u) { return (float)(int32_t)(u >> 8) * 0x1p-24f; }

/* ------------------------------------------------------------------ PCG32
 * M. E. O'Neill's PCG-XSH-RR 64/32. State advances by a 64-bit LCG; the
 * output is a permuted 32-bit value. Period 2^64 per stream. */
typedef struct ug_rng {
    uint64_t state;
    uint64_t inc; /* stream selector, always odd */
} ug_rng;

static inline uint32_t ug_rng_u32(ug_rng *r)
{
    uint64_t old = r->state;
    r->state = old * 6364136223846793005ull + r->inc;
    uint32_t xorshifted = (uint32_t)(((old >> 18) ^ old) >> 27);
    uint32_t rot = (uint32_t)(old >> 59);
    return (xorshifted >> rot) | (xorshifted << ((0u - rot) & 31u));
}

/* Uniform float in [0, 1): 24 random bits, exact in binary32. */
static inline float ug_rng_float(ug_rng *r) { return ug_u32_to_unit(ug_rng_u32(r)); }

/* Seed a generator: `state` picks the position, `stream` the sequence. */
void ug_rng_seed(ug_rng *r, uint64_t state, uint64_t stream);
/* Seed from two 32-bit values, well mixed (e.g. a kind's seed and a chunk
 * index): nearby inputs give unrelated sequences. */
void ug_rng_seed2(ug_rng *r, uint32_t a, uint32_t b);
/* Uniform integer in [0, n) (n >= 1), unbiased (Lemire's method with rejection). */
uint32_t ug_rng_below(ug_rng *r, uint32_t n);
/* Uniform float in [lo, hi): lo + (hi - lo) * u. */
float ug_rng_range(ug_rng *r, float lo, float hi);

#endif
