/* test_rng.c - PCG32: repeatability, streams, uniformity of floats and bounded ints. */
#include "check.h"
#include "rng.h"

static void test_repeatable(void)
{
    ug_rng a, b;
    ug_rng_seed(&a, 42, 54);
    ug_rng_seed(&b, 42, 54);
    for (int i = 0; i < 1000; i++)
        CHECK(ug_rng_u32(&a) == ug_rng_u32(&b));
    /* the PCG32 reference sequence for state 42, stream 54 (pcg32-demo) */
    ug_rng_seed(&a, 42, 54);
    const uint32_t ref[6] = {0xa15c02b7u, 0x7b47f409u, 0xba1d3330u, 0x83d2f293u, 0xbfa4784bu, 0xcbed606eu};
    for (int i = 0; i < 6; i++)
        CHECK(ug_rng_u32(&a) == ref[i]);
}

static void test_seeds_differ(void)
{
    ug_rng a, b;
    int same = 0;
    for (uint32_t s = 0; s < 1000; s++) {
        ug_rng_seed2(&a, 7u, s);
        ug_rng_seed2(&b, 7u, s + 1u);
        same += ug_rng_u32(&a) == ug_rng_u32(&b);
        ug_rng_seed2(&b, 8u, s);
        ug_rng_seed2(&a, 7u, s);
        same += ug_rng_u32(&a) == ug_rng_u32(&b);
    }
    CHECK(same == 0);
    /* first draws of neighbouring chunks are uncorrelated */
    double sxy = 0, sx = 0, sy = 0, sxx = 0, syy = 0;
    const int n = 20000;
    for (int c = 0; c < n; c++) {
        ug_rng_seed2(&a, 99u, (uint32_t)c);
        ug_rng_seed2(&b, 99u, (uint32_t)c + 1u);
        double x = ug_rng_float(&a), y = ug_rng_float(&b);
        sx += x; sy += y; sxy += x * y; sxx += x * x; syy += y * y;
    }
    double cov = sxy / n - (sx / n) * (sy / n);
    double corr = cov / sqrt((sxx / n - (sx / n) * (sx / n)) * (syy / n - (sy / n) * (sy / n)));
    CHECK(fabs(corr) < 0.03);
}

static void test_float_uniform(void)
{
    ug_rng r;
    ug_rng_seed(&r, 1, 2);
    enum { N = 200000, BINS = 20 };
    long bins[BINS] = {0};
    double sum = 0;
    float lo = 1, hi = 0;
    for (int i = 0; i < N; i++) {
        float u = ug_rng_float(&r);
        CHECK(u >= 0.0f && u < 1.0f);
        lo = u < lo ? u : lo;
        hi = u > hi ? u : hi;
        sum += u;
        bins[(int)(u * BINS)]++;
    }
    CHECK_NEAR(sum / N, 0.5, 0.005);
    CHECK(lo < 0.001f && hi > 0.999f);
    double chi2 = 0, expect = (double)N / BINS;
    for (int b = 0; b < BINS; b++)
        chi2 += ((double)bins[b] - expect) * ((double)bins[b] - expect) / expect;
    CHECK_MSG(chi2 < 43.8, "chi2 = %g (19 dof, p = 0.001 at 43.8)", chi2); /* 19 dof */
    /* the largest value is exact: 1 - 2^-24 */
    CHECK(ug_u32_to_unit(0xffffffffu) == 1.0f - 0x1p-24f);
    CHECK(ug_u32_to_unit(0) == 0.0f);
}

static void test_below_and_range(void)
{
    ug_rng r;
    ug_rng_seed(&r, 3, 4);
    long hist[7] = {0};
    for (int i = 0; i < 70000; i++) {
        uint32_t v = ug_rng_below(&r, 7);
        CHECK(v < 7);
        hist[v < 7 ? v : 0]++;
    }
    for (int b = 0; b < 7; b++)
        CHECK_NEAR(hist[b], 10000, 400);
    CHECK(ug_rng_below(&r, 1) == 0);
    CHECK(ug_rng_below(&r, 0) == 0);
    for (int i = 0; i < 1000; i++) {
        uint32_t v = ug_rng_below(&r, 0x80000001u);
        CHECK(v <= 0x80000000u);
        float f = ug_rng_range(&r, 0.4f, 1.2f);
        CHECK(f >= 0.4f && f <= 1.2f);
    }
    CHECK(ug_rng_range(&r, 1.0f, 1.0f) == 1.0f);
}

int main(void)
{
    RUN(test_repeatable);
    RUN(test_seeds_differ);
    RUN(test_float_uniform);
    RUN(test_below_and_range);
    return REPORT();
}
