/* cmd_bench.c - `understory bench`: time the generation of the full default
 * scene (default map, default recipe, seed 13) over repeated runs and print
 * median / min / max of the whole and of each stage, plus the cost per sample
 * of the noise functions measured in the same process. */
#include <malloc.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "commands.h"
#include "noise.h"
#include "ug.h"

#define BENCH_MAX_RUNS 100000
#define NSTAGES (3 + UG_KIND_COUNT)


static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

typedef struct stat3 { double median, min, max; } stat3;

static stat3 stats(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    stat3 s = {n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]), v[0], v[n - 1]};
    return s;
}

/* ns per sample of each noise over a 256x256 grid of the 15 m square. */
typedef struct noise_ns { double value_fbm_row, value_fbm_point, value, perlin_fbm, worley; } noise_ns;

static volatile float g_sink;

static noise_ns bench_noise(void)
{
    enum { N = 256 };
    noise_ns r;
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
    if (ug_noise_plan_init(&plan, &o6, xs, N) != 0 || ug_noise_cache_init(&cache, &plan) != 0 ||
        !(lat = malloc(2 * (size_t)plan.lat_need * sizeof *lat))) {
        memset(&r, 0, sizeof r);
        return r;
    }
    double best[5] = {1e30, 1e30, 1e30, 1e30, 1e30};
    for (int rep = 0; rep < 5; rep++) {
        double t = now_ns();
        for (int j = 0; j < N; j++) {
            ug_noise_value_plan_row(&plan, xs[j], row, lat, &cache);
            sink += row[j];
        }
        double d[5];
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
        for (int k = 0; k < 5; k++)
            best[k] = d[k] < best[k] ? d[k] : best[k];
    }
    g_sink = sink;
    ug_noise_plan_free(&plan);
    ug_noise_cache_free(&cache);
    free(lat);
    r.value_fbm_row = best[0] / (N * N);
    r.value_fbm_point = best[1] / (N * N);
    r.value = best[2] / (N * N);
    r.perlin_fbm = best[3] / (N * N);
    r.worley = best[4] / (N * N);
    return r;
}

int cmd_bench(int argc, char **argv)
{
    int runs = 50;
    uint32_t seed = 13;
    long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
    int threads = ncpu < 1 ? 1 : ncpu > 64 ? 64 : (int)ncpu;
    int json = 0, warm_heap = 0;
    const cli_option opts[] = {
        {.name = "runs", .type = CLI_INT, .out = &runs, .arg = "N",
         .help = "timed runs after one warm-up [50]", .lo = 1, .hi = BENCH_MAX_RUNS},
        {.name = "threads", .type = CLI_INT, .out = &threads, .arg = "N",
         .help = "generation threads [the number of CPUs]", .lo = 1, .hi = 64},
        {.name = "seed", .type = CLI_SEED, .out = &seed, .arg = "N", .help = "scene seed [13]"},
        {.name = "json", .type = CLI_FLAG, .out = &json, .help = "print the figures as JSON"},
        {.name = "warm-heap", .type = CLI_FLAG, .out = &warm_heap,
         .help = "keep freed memory in the heap between runs (mallopt), as a long-running server does"},
    };
    const cli_command cmd = {"understory bench", "[options]",
                             "Benchmark scene generation (default map and recipe): median/min/max per "
                             "stage, and the noise functions in ns per sample.",
                             opts, sizeof opts / sizeof opts[0], NULL};
    int pr = cli_parse(&cmd, argc, argv);
    if (pr)
        return pr == 1 ? 0 : 2;

    if (warm_heap) {
        mallopt(M_MMAP_THRESHOLD, 64 << 20);
        mallopt(M_TRIM_THRESHOLD, 256 << 20);
    }
    char err[UG_ERR_SIZE];
    size_t png_len = 0;
    const uint8_t *png = ug_default_map_png(&png_len);
    ug_image map = {0};
    if (ug_png_decode(png, png_len, &map, err) != UG_OK) {
        fprintf(stderr, "understory bench: default map: %s\n", err);
        return 1;
    }
    ug_recipe recipe;
    ug_recipe_default(&recipe);

    double *samples = malloc((size_t)runs * (NSTAGES + 1) * sizeof *samples);
    if (!samples) {
        ug_image_free(&map);
        fprintf(stderr, "understory bench: out of memory\n");
        return 1;
    }
    int counts[UG_KIND_COUNT] = {0};
    /* one untimed warm-up run, then the timed ones */
    for (int run = -1; run < runs; run++) {
        ug_timings tm;
        ug_scene *scene = NULL;
        ug_generate_desc d = {.seed = seed, .map = &map, .recipe = &recipe,
                              .threads = threads, .timings = &tm};
        if (ug_scene_generate(&d, &scene, err) != UG_OK) {
            fprintf(stderr, "understory bench: %s\n", err);
            free(samples);
            ug_image_free(&map);
            return 1;
        }
        for (int k = 0; k < UG_KIND_COUNT; k++)
            counts[k] = scene->foliage[k].count;
        ug_scene_destroy(scene);
        if (run < 0)
            continue;
        double *row = samples + (size_t)run * (NSTAGES + 1);
        row[0] = tm.total_ms;
        row[1] = tm.height_ms;
        row[2] = tm.variant_ms;
        row[3] = tm.leaf_layer_ms;
        for (int k = 0; k < UG_KIND_COUNT; k++)
            row[4 + k] = tm.foliage_ms[k];
    }
    ug_image_free(&map);
    noise_ns nz = bench_noise();

    const char *names[NSTAGES + 1] = {"total", "height", "variant", "leaf_layer", "foliage.sapling",
                                      "foliage.bush", "foliage.shrub", "foliage.tree"};
    stat3 st[NSTAGES + 1];
    double *col = malloc((size_t)runs * sizeof *col);
    if (!col) {
        free(samples);
        return 1;
    }
    for (int s = 0; s <= NSTAGES; s++) {
        for (int run = 0; run < runs; run++)
            col[run] = samples[(size_t)run * (NSTAGES + 1) + (size_t)s];
        st[s] = stats(col, (int)runs);
    }
    free(col);
    free(samples);

    if (json) {
        printf("{\"generator\": \"%s\", \"seed\": %u, \"map\": \"default\", \"runs\": %d, \"threads\": %d, "
               "\"warm_heap\": %s,\n",
               UG_GENERATOR_VERSION, seed, runs, threads, warm_heap ? "true" : "false");
        printf(" \"total\": {\"median_ms\": %.4f, \"min_ms\": %.4f, \"max_ms\": %.4f},\n", st[0].median,
               st[0].min, st[0].max);
        printf(" \"stages\": {");
        for (int s = 1; s <= NSTAGES; s++)
            printf("%s\n  \"%s\": {\"median_ms\": %.4f, \"min_ms\": %.4f, \"max_ms\": %.4f}", s > 1 ? "," : "",
                   names[s], st[s].median, st[s].min, st[s].max);
        printf("},\n \"instances\": {");
        for (int k = 0; k < UG_KIND_COUNT; k++)
            printf("%s\"%s\": %d", k ? ", " : "", ug_kind_name((ug_kind)k), counts[k]);
        printf("},\n \"noise\": {\"value_fbm6_row_ns\": %.3f, \"value_fbm6_point_ns\": %.3f, "
               "\"value_ns\": %.3f, \"perlin_fbm4_ns\": %.3f, \"worley_ns\": %.3f}}\n",
               nz.value_fbm_row, nz.value_fbm_point, nz.value, nz.perlin_fbm, nz.worley);
    } else {
        printf("understory bench: %s, default map, default recipe, seed %u, %d runs, %d threads%s\n",
               UG_GENERATOR_VERSION, seed, runs, threads, warm_heap ? ", warm heap" : "");
        printf("%-16s %10s %10s %10s\n", "stage", "median_ms", "min_ms", "max_ms");
        for (int s = 0; s <= NSTAGES; s++)
            printf("%-16s %10.3f %10.3f %10.3f\n", names[s], st[s].median, st[s].min, st[s].max);
        printf("instances:");
        for (int k = 0; k < UG_KIND_COUNT; k++)
            printf(" %s %d", ug_kind_name((ug_kind)k), counts[k]);
        printf("\nnoise, ns per sample (single thread, 256x256 samples over 15 m):\n");
        printf("  value fbm 6 octaves, row evaluator   %8.2f\n", nz.value_fbm_row);
        printf("  value fbm 6 octaves, pointwise       %8.2f\n", nz.value_fbm_point);
        printf("  value noise, one octave              %8.2f\n", nz.value);
        printf("  perlin fbm 4 octaves                 %8.2f\n", nz.perlin_fbm);
        printf("  worley (Manhattan F1), one octave    %8.2f\n", nz.worley);
    }
    return 0;
}
