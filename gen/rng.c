/* rng.c - PCG32 seeding and bounded draws (see rng.h). */
#include "rng.h"

void ug_rng_seed(ug_rng *r, uint64_t state, uint64_t stream)
{
    r->state = 0;
    r->inc = (stream << 1) | 1u;
    (void)ug_rng_u32(r);
    r->state += state;
    (void)ug_rng_u32(r);
}

void ug_rng_seed2(ug_rng *r, uint32_t a, uint32_t b)
{
    uint32_t h0 = ug_hash2(ug_mix32(a), b, 0x51ed270bu);
    uint32_t h1 = ug_hash2(ug_mix32(a ^ 0xa3b195a7u), b, 0x2c9277b5u);
    ug_rng_seed(r, ((uint64_t)h0 << 32) | h1, ug_mix32(a + 0x68e31da4u));
}

uint32_t ug_rng_below(ug_rng *r, uint32_t n)
{
    if (n <= 1)
        return 0;
    uint64_t m = (uint64_t)ug_rng_u32(r) * n;
    uint32_t low = (uint32_t)m;
    if (low < n) {
        uint32_t threshold = (0u - n) % n;
        while (low < threshold) {
            m = (uint64_t)ug_rng_u32(r) * n;
            low = (uint32_t)m;
        }
    }
    return (uint32_t)(m >> 32);
}

float ug_rng_range(ug_rng *r, float lo, float hi)
{
    return lo + (hi - lo) * ug_rng_float(r);
}
