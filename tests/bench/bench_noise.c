/* bench_noise.c - the noise functions' cost per sample (ctest label "bench";
 * reports, asserts nothing about speed: the machine is shared and noisy).
 *
 *   ns per sample, single thread, over a 256x256 grid of the 15 m square,
 *   median / min of --runs runs: value fbm 6 octaves through the row plan
 *   and pointwise, one value octave, Perlin fbm 4 octaves, one Worley
 *   (Manhattan F1) octave.
 *
 * usage: bench_noise [--runs N]
 * It calls gen's private noise.h (the row plan is no product API), so it
 * lives here, linked with understory_gen, not in `understory bench`. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_stats.h"
#include "noise.h"

enum { N = 256, NFUNC = 5, RUNS_MAX = 1000 };

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static volatile float g_sink;

int main(int argc, char **argv)
{
    int runs = 9;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--runs") && i + 1 < argc) {
            char *end;
            long v = strtol(argv[++i], &end, 10);
            if (*end || v < 1 || v > RUNS_MAX) {
                fprintf(stderr, "bench_noise: --runs takes 1..%d\n", RUNS_MAX);
                return 2;
            }
            runs = (int)v;
        } else {
            fprintf(stderr, "usage: bench_noise [--runs N]\n");
            return 2;
        }
    }

    ug_fbm f6 = {6, 0.2f, 2.0f, 0.5f}, f4 = {4, 0.2f, 2.0f, 0.5f};
    ug_octaves o6, o4;
    ug_octaves_init(&o6, &f6, 13);
    ug_octaves_init(&o4, &f4, 13);
    float xs[N], row[N], sink = 0.0f;
    for (int i = 0; i < N; i++)
        xs[i] = ((float)i + 0.5f) * 15.0f / N;
    ug_noise_plan plan;
    ug_noise_cache cache;
    float *lat = NULL;
    double *t_ns = malloc((size_t)runs * NFUNC * sizeof *t_ns);
    if (!t_ns || ug_noise_plan_init(&plan, &o6, xs, N) != 0 || ug_noise_cache_init(&cache, &plan) != 0 ||
        !(lat = malloc(2 * (size_t)plan.lat_need * sizeof *lat))) {
        fprintf(stderr, "bench_noise: out of memory\n");
        return 1;
    }
    for (int run = 0; run < runs; run++) {
        double *d = t_ns + (size_t)run * NFUNC, t = now_ns();
        for (int j = 0; j < N; j++) {
            ug_noise_value_plan_row(&plan, xs[j], row, lat, &cache);
            sink += row[j];
        }
        d[0] = now_ns() - t;
        t = now_ns();
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++)
                sink += ug_noise_value_fbm(&o6, xs[i], xs[j]);
        d[1] = now_ns() - t;
        t = now_ns();
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++)
                sink += ug_noise_value(7, xs[i], xs[j]);
        d[2] = now_ns() - t;
        t = now_ns();
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++)
                sink += ug_noise_perlin_fbm(&o4, xs[i], xs[j]);
        d[3] = now_ns() - t;
        t = now_ns();
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++)
                sink += ug_noise_worley(7, xs[i], xs[j]);
        d[4] = now_ns() - t;
    }
    g_sink = sink;
    ug_noise_plan_free(&plan);
    ug_noise_cache_free(&cache);
    free(lat);

    static const char *names[NFUNC] = {"value fbm 6 octaves, row evaluator", "value fbm 6 octaves, pointwise",
                                       "value noise, one octave", "perlin fbm 4 octaves",
                                       "worley (Manhattan F1), one octave"};
    double *col = malloc((size_t)runs * sizeof *col);
    if (!col) {
        free(t_ns);
        fprintf(stderr, "bench_noise: out of memory\n");
        return 1;
    }
    printf("bench_noise: ns per sample (single thread, %dx%d samples over 15 m), %d runs\n", N, N, runs);
    printf("  %-36s %10s %10s\n", "function", "median_ns", "min_ns");
    for (int k = 0; k < NFUNC; k++) {
        for (int run = 0; run < runs; run++)
            col[run] = t_ns[(size_t)run * NFUNC + (size_t)k] / (N * N);
        double med = median(col, runs);
        printf("  %-36s %10.2f %10.2f\n", names[k], med, col[0]);
    }
    free(col);
    free(t_ns);
    return 0;
}
