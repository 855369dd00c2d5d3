/* test_hash.c - ug_hash_bytes / ug_subseed: determinism, spread, avalanche. */
#include <stdint.h>

#include "check.h"
#include "rng.h"
#include "ug.h"

static int popcount32(uint32_t x)
{
    int n = 0;
    while (x) {
        n += (int)(x & 1u);
        x >>= 1;
    }
    return n;
}

static void test_subseed_is_hash_of_name(void)
{
    const char *names[] = {"height.detail", "variant", "leaf_layer", "foliage.sapling", ""};
    for (int i = 0; i < 5; i++)
        for (uint32_t s = 0; s < 50; s++)
            CHECK(ug_subseed(s * 2654435761u, names[i]) ==
                  ug_hash_bytes(s * 2654435761u, names[i], strlen(names[i])));
}

static void test_golden_values(void)
{
    /* Regression values: changing them changes every generated scene, so it
     * must come with a UG_GENERATOR_VERSION bump and new golden digests. */
    CHECK(ug_hash_bytes(0, "", 0) == 0xed79056au);
    CHECK(ug_subseed(13, "variant") == 0x541825edu);
    CHECK(ug_subseed(4294967295u, "foliage.tree") == 0x4701ea56u);
}

static void test_names_and_seeds_differ(void)
{
    const char *names[] = {"height.detail", "height.rocks.octave0", "height.rocks.octave1",
                           "height.rocks.octave2", "height.rocks.mask", "variant", "leaf_layer",
                           "foliage.sapling", "foliage.bush", "foliage.shrub", "foliage.tree"};
    enum { N = sizeof names / sizeof names[0] };
    for (uint32_t s = 0; s < 200; s++)
        for (int a = 0; a < N; a++)
            for (int b = a + 1; b < N; b++)
                CHECK(ug_subseed(s, names[a]) != ug_subseed(s, names[b]));
    /* 10000 consecutive seeds: no collision for one name */
    static uint32_t seen[10000];
    for (uint32_t s = 0; s < 10000; s++)
        seen[s] = ug_subseed(s, "variant");
    int collisions = 0;
    for (int a = 0; a < 10000; a++)
        for (int b = a + 1; b < 10000; b++)
            collisions += seen[a] == seen[b];
    CHECK(collisions == 0);
}

static void test_avalanche(void)
{
    /* flipping one input bit (seed or data) flips about half the output bits */
    long total = 0, count = 0;
    for (uint32_t s = 0; s < 2000; s++) {
        uint8_t data[8];
        for (int i = 0; i < 8; i++)
            data[i] = (uint8_t)(ug_mix32(s * 8u + (uint32_t)i) & 0xffu);
        uint32_t h = ug_hash_bytes(s, data, sizeof data);
        int bit = (int)(s % 96u);
        if (bit < 32) {
            total += popcount32(h ^ ug_hash_bytes(s ^ (1u << bit), data, sizeof data));
        } else {
            bit -= 32;
            data[bit / 8] ^= (uint8_t)(1u << (bit % 8));
            total += popcount32(h ^ ug_hash_bytes(s, data, sizeof data));
        }
        count++;
    }
    double mean = (double)total / (double)count;
    CHECK_NEAR(mean, 16.0, 0.5);
    /* length is part of the hash: trailing zero bytes change it */
    uint8_t z[4] = {0, 0, 0, 0};
    CHECK(ug_hash_bytes(7, z, 3) != ug_hash_bytes(7, z, 4));
}

static void test_mix_and_cell_hash_spread(void)
{
    /* neighbouring lattice cells: output bits are balanced */
    long ones[32] = {0};
    for (uint32_t y = 0; y < 64; y++)
        for (uint32_t x = 0; x < 64; x++) {
            uint32_t h = ug_hash2(12345u, x, y);
            for (int b = 0; b < 32; b++)
                ones[b] += (h >> b) & 1u;
        }
    for (int b = 0; b < 32; b++)
        CHECK_MSG(ones[b] > 4096 * 45 / 100 && ones[b] < 4096 * 55 / 100, "bit %d: %ld of 4096", b, ones[b]);
}

int main(void)
{
    RUN(test_subseed_is_hash_of_name);
    RUN(test_golden_values);
    RUN(test_names_and_seeds_differ);
    RUN(test_avalanche);
    RUN(test_mix_and_cell_hash_spread);
    return REPORT();
}
