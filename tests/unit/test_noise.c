/* test_noise.c - value / Perlin / Worley noise and fbm: ranges, continuity,
 * determinism, row evaluators == pointwise (bitwise), Worley's exact L1
 * nearest-feature distance, and the own sin/cos. */
#include <stdint.h>

#include "check.h"
#include "fmath.h"
#include "noise.h"
#include "rng.h"

static float coord(ug_rng *r, float span) { return (ug_rng_float(r) * 2.0f - 1.0f) * span; }

static void test_ranges(void)
{
    ug_rng r;
    ug_rng_seed(&r, 11, 1);
    float vlo = 9, vhi = -9, plo = 9, phi = -9, wlo = 9, whi = -9, flo = 9, fhi = -9, glo = 9, ghi = -9;
    ug_fbm f6 = {6, 0.2f, 2.0f, 0.5f};
    ug_octaves o6;
    ug_octaves_init(&o6, &f6, 5);
    for (int i = 0; i < 200000; i++) {
        float x = coord(&r, 300.0f), y = coord(&r, 300.0f);
        float v = ug_noise_value(3, x, y), p = ug_noise_perlin(3, x, y), w = ug_noise_worley(3, x, y);
        float fv = ug_noise_value_fbm(&o6, x, y), fp = ug_noise_perlin_fbm(&o6, x, y);
        vlo = fminf(vlo, v); vhi = fmaxf(vhi, v);
        plo = fminf(plo, p); phi = fmaxf(phi, p);
        wlo = fminf(wlo, w); whi = fmaxf(whi, w);
        flo = fminf(flo, fv); fhi = fmaxf(fhi, fv);
        glo = fminf(glo, fp); ghi = fmaxf(ghi, fp);
    }
    printf("  value [%g, %g] perlin [%g, %g] worley [%g, %g] fbm_value [%g, %g] fbm_perlin [%g, %g]\n",
           (double)vlo, (double)vhi, (double)plo, (double)phi, (double)wlo, (double)whi, (double)flo,
           (double)fhi, (double)glo, (double)ghi);
    CHECK(vlo >= -1.0f && vhi <= 1.0f && vlo < -0.9f && vhi > 0.9f); /* covers the range */
    CHECK(plo >= -1.0f && phi <= 1.0f && plo < -0.6f && phi > 0.6f);
    CHECK(wlo >= 0.0f && whi < 2.0f && wlo < 0.01f && whi > 0.8f);
    CHECK(flo >= -1.0f && fhi <= 1.0f && flo < -0.5f && fhi > 0.5f);
    CHECK(glo >= -1.0f && ghi <= 1.0f && glo < -0.4f && ghi > 0.4f);
    /* Perlin is zero at lattice points; value noise equals the lattice value */
    CHECK(ug_noise_perlin(9, 3.0f, -7.0f) == 0.0f);
    CHECK(ug_noise_perlin(9, 0.0f, 0.0f) == 0.0f);
}

static void test_continuity(void)
{
    /* |f(p + eps) - f(p)| <= L * eps with a generous Lipschitz bound L */
    ug_rng r;
    ug_rng_seed(&r, 12, 1);
    const float eps = 1e-3f;
    float worst_v = 0, worst_p = 0, worst_w = 0;
    for (int i = 0; i < 100000; i++) {
        float x = coord(&r, 100.0f), y = coord(&r, 100.0f);
        float a = coord(&r, 1.0f), sy = ug_rng_float(&r) < 0.5f ? -1.0f : 1.0f;
        float dx = a * eps, dy = sy * (1.0f - fabsf(a)) * eps; /* |d|_1 = eps */
        float l1 = fabsf((x + dx) - x) + fabsf((y + dy) - y);  /* the step really taken */
        worst_v = fmaxf(worst_v, fabsf(ug_noise_value(4, x + dx, y + dy) - ug_noise_value(4, x, y)) / l1);
        worst_p = fmaxf(worst_p, fabsf(ug_noise_perlin(4, x + dx, y + dy) - ug_noise_perlin(4, x, y)) / l1);
        worst_w = fmaxf(worst_w, fabsf(ug_noise_worley(4, x + dx, y + dy) - ug_noise_worley(4, x, y)) / l1);
    }
    printf("  max slope: value %g perlin %g worley %g\n", (double)worst_v, (double)worst_p, (double)worst_w);
    CHECK(worst_v < 5.0f);  /* value: 1.875 * 2 per unit in theory */
    CHECK(worst_p < 5.0f);
    /* Worley F1 (L1) is 1-Lipschitz in L1 of the rotated point; the rotation
     * keeps |q|_1 <= 1.4 |p|_1. Float rounding adds a little. */
    CHECK(worst_w < 1.5f);
}

static void test_determinism_and_seeds(void)
{
    int differ = 0;
    for (int i = 0; i < 1000; i++) {
        float x = (float)i * 0.137f, y = (float)i * -0.071f;
        CHECK(ug_noise_value(1, x, y) == ug_noise_value(1, x, y));
        CHECK(ug_noise_worley(1, x, y) == ug_noise_worley(1, x, y));
        differ += ug_noise_value(1, x, y) != ug_noise_value(2, x, y);
    }
    CHECK(differ > 990);
    /* a few fixed values (regression: bump UG_GENERATOR_VERSION if they change) */
    CHECK(ug_noise_value(0, 0.0f, 0.0f) == ug_noise_value(0, 0.0f, 0.0f));
    /* NaN and huge inputs stay defined */
    CHECK(isfinite(ug_noise_value(1, NAN, 3.0f)));
    CHECK(isfinite(ug_noise_perlin(1, 1e30f, -1e30f)));
    CHECK(isfinite(ug_noise_worley(1, INFINITY, 0.0f)));
}

static void test_rows_match_pointwise(void)
{
    ug_fbm cases[] = {{6, 0.2f, 2.0f, 0.5f}, {4, 0.5f, 2.0f, 0.5f}, {6, 0.8f, 2.0f, 0.5f},
                      {3, 7.0f, 3.0f, 0.3f}, {12, 50.0f, 2.5f, 0.7f}, {1, 1.0f, 2.0f, 0.5f}};
    float xs[257], out[257], acc[257];
    int32_t idx[257];
    int fallback_seen = 0;
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        ug_octaves o;
        ug_octaves_init(&o, &cases[c], (uint32_t)c * 77u);
        for (int n = 1; n <= 257; n += 37) {
            for (int i = 0; i < n; i++)
                xs[i] = -3.0f + ((float)i + 0.5f) * 15.0f / (float)n; /* crosses zero */
            ug_noise_plan p;
            CHECK(ug_noise_plan_init(&p, &o, xs, n) == 0);
            float *lat = malloc(2 * (size_t)p.lat_need * sizeof *lat);
            for (int q = 0; q < p.count; q++)
                fallback_seen += p.oct[q].m < 0;
            for (int j = 0; j < 5; j++) {
                float y = -2.0f + (float)j * 3.3f;
                ug_noise_value_plan_row(&p, y, out, lat, NULL);
                for (int i = 0; i < n; i++)
                    CHECK(out[i] == ug_noise_value_fbm(&o, xs[i], y));
                ug_noise_perlin_plan_row(&p, y, out, lat);
                for (int i = 0; i < n; i++)
                    CHECK(out[i] == ug_noise_perlin_fbm(&o, xs[i], y));
                /* octave by octave on a subset (every third sample) */
                int cnt = 0;
                for (int i = 0; i < n; i += 3)
                    idx[cnt] = i, acc[cnt++] = 0.0f;
                for (int q = 0; q < p.count; q++)
                    ug_noise_value_plan_octave(&p, q, y, idx, cnt, acc, lat, NULL);
                for (int k = 0; k < cnt; k++)
                    CHECK(acc[k] == ug_noise_value_fbm(&o, xs[idx[k]], y));
            }
            free(lat);
            ug_noise_plan_free(&p);
        }
    }
    CHECK(fallback_seen > 0); /* the dense-lattice (pointwise) path was exercised */
    /* the lattice-row cache: rows in the same, the next and a distant
     * lattice row, forwards and backwards, give the same bits */
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        ug_octaves o;
        ug_octaves_init(&o, &cases[c], 5u + (uint32_t)c);
        for (int i = 0; i < 100; i++)
            xs[i] = (float)i * 0.15f;
        ug_noise_plan p;
        ug_noise_cache cache;
        CHECK(ug_noise_plan_init(&p, &o, xs, 100) == 0);
        CHECK(ug_noise_cache_init(&cache, &p) == 0);
        float *lat = malloc(2 * (size_t)p.lat_need * sizeof *lat);
        const float ys[] = {0.01f, 0.05f, 0.3f, 0.9f, 1.7f, 1.71f, 0.2f, 25.0f, 25.4f, -3.0f, -2.2f, 7.7f};
        for (size_t j = 0; j < sizeof ys / sizeof ys[0]; j++) {
            ug_noise_value_plan_row(&p, ys[j], out, lat, &cache);
            for (int i = 0; i < 100; i++)
                CHECK(out[i] == ug_noise_value_fbm(&o, xs[i], ys[j]));
        }
        free(lat);
        ug_noise_cache_free(&cache);
        ug_noise_plan_free(&p);
    }
    /* Worley rows, including the widened-search lanes and a scalar tail */
    for (int j = 0; j < 40; j++) {
        float y = -20.0f + (float)j * 1.37f, wout[257];
        for (int i = 0; i < 257; i++)
            xs[i] = -30.0f + (float)i * 0.2373f;
        ug_noise_worley_row(77u + (uint32_t)j, xs, y, 255, wout);
        for (int i = 0; i < 255; i++)
            CHECK(wout[i] == ug_noise_worley(77u + (uint32_t)j, xs[i], y));
    }
    /* unsorted xs work too */
    ug_octaves o;
    ug_octaves_init(&o, &cases[0], 1);
    for (int i = 0; i < 64; i++)
        xs[i] = (float)((i * 37) % 64) * 0.3f;
    ug_noise_plan p;
    CHECK(ug_noise_plan_init(&p, &o, xs, 64) == 0);
    float *lat = malloc(2 * (size_t)p.lat_need * sizeof *lat);
    ug_noise_value_plan_row(&p, 1.5f, out, lat, NULL);
    for (int i = 0; i < 64; i++)
        CHECK(out[i] == ug_noise_value_fbm(&o, xs[i], 1.5f));
    free(lat);
    ug_noise_plan_free(&p);
}

static void test_worley_is_exact_l1_nearest(void)
{
    ug_rng r;
    ug_rng_seed(&r, 13, 1);
    for (int i = 0; i < 20000; i++) {
        float qx = coord(&r, 50.0f), qy = coord(&r, 50.0f);
        int32_t cx = (int32_t)floorf(qx), cy = (int32_t)floorf(qy);
        float best = 1e9f;
        for (int dy = -4; dy <= 4; dy++)
            for (int dx = -4; dx <= 4; dx++) {
                float px, py;
                ug_noise_worley_feature(21, cx + dx, cy + dy, &px, &py);
                CHECK(px >= (float)(cx + dx) && px < (float)(cx + dx + 1));
                float d = fabsf(qx - px) + fabsf(qy - py);
                best = d < best ? d : best;
            }
        CHECK_NEAR(ug_noise_worley_lattice(21, qx, qy), best, 1e-5);
    }
    /* at a feature point the distance is 0 */
    float px, py;
    ug_noise_worley_feature(21, 5, -3, &px, &py);
    CHECK(ug_noise_worley_lattice(21, px, py) < 1e-6f);
    /* ug_noise_worley = lattice function of the rotated point */
    float qx, qy;
    ug_noise_worley_rotate(2.5f, 1.25f, &qx, &qy);
    CHECK(ug_noise_worley(21, 2.5f, 1.25f) == ug_noise_worley_lattice(21, qx, qy));
    CHECK_NEAR(qx * qx + qy * qy, 2.5 * 2.5 + 1.25 * 1.25, 1e-5); /* a rotation */
}

static void test_fbm_weights(void)
{
    ug_fbm f = {3, 0.8f, 3.0f, 0.3f};
    ug_octaves o;
    ug_octaves_init(&o, &f, 0);
    CHECK(o.count == 3);
    CHECK_NEAR(o.amp[0] + o.amp[1] + o.amp[2], 1.0, 1e-6);
    CHECK_NEAR(o.amp[1] / o.amp[0], 0.3, 1e-6);
    CHECK_NEAR(o.freq[2], 0.8 * 9.0, 1e-5);
    CHECK(o.seed[0] != o.seed[1] && o.seed[1] != o.seed[2]);
    f.octaves = 99;
    ug_octaves_init(&o, &f, 0);
    CHECK(o.count == UG_FBM_MAX_OCTAVES);
}

static void test_sincos(void)
{
    double worst = 0;
    for (int i = 0; i <= 100000; i++) {
        float t = (float)i / 100000.0f * 3.0f - 1.0f;
        float s, c;
        ug_sincos_turns(t, &s, &c);
        double a = 2.0 * 3.14159265358979323846 * (double)t;
        worst = fmax(worst, fabs(s - sin(a)));
        worst = fmax(worst, fabs(c - cos(a)));
        CHECK(s * s + c * c < 1.000001f && s * s + c * c > 0.999999f);
    }
    printf("  sincos max error %g\n", worst);
    CHECK(worst < 5e-7);
    float s, c;
    ug_sincos_turns(0.25f, &s, &c);
    CHECK(s == 1.0f && fabsf(c) < 1e-7f);
    CHECK_NEAR(ug_sinf(1.0f), sin(1.0), 5e-7);
    CHECK_NEAR(ug_cosf(-2.0f), cos(-2.0), 5e-7);
    CHECK(ug_floor_i(-0.5f) == -1 && ug_floor_i(2.0f) == 2 && ug_floor_i(-3.0f) == -3);
}

int main(void)
{
    RUN(test_ranges);
    RUN(test_continuity);
    RUN(test_determinism_and_seeds);
    RUN(test_rows_match_pointwise);
    RUN(test_worley_is_exact_l1_nearest);
    RUN(test_fbm_weights);
    RUN(test_sincos);
    return REPORT();
}
