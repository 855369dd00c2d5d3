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

#include "commands.h"
#include "noise.h"
#include "ug.h"

#define BENCH_MAX_RUNS 100000
#define NSTAGES (3 + UG_KIND_COUNT)

static void usage(FILE *f)
{
    fprintf(f,
            "usage: understory bench [--runs N] [--threads N] [--seed N] [--warm-heap] [--json]\n"
            "  --runs N     generations to time (1..%d, default 50)\n"
            "  --threads N  worker threads (1..64, default: number of CPUs)\n"
            "  --seed N     scene seed (default 13)\n"
            "  --warm-heap  keep freed memory in the process (mallopt) as a long-running\n"
            "               server can: outputs then reuse mapped pages instead of taking\n"
            "               fresh page faults (default: glibc's defaults)\n"
            "  --json       print one JSON object instead of a table\n",
            BENCH_MAX_RUNS);
}

static int parse_int(const char *s, long lo, long hi, long *out)
{
    char *end;
    if (!s || !*s)
        return -1;
    long v = strtol(s, &end, 10);
    if (*end || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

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
    long runs = 50, seed = 13;
    long threads = sysconf(_SC_NPROCESSORS_ONLN);
    int json = 0, warm_heap = 0;
    if (threads < 1)
        threads = 1;
    if (threads > 64)
        threads = 64;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return 0;
        } else if (!strcmp(a, "--json")) {
            json = 1;
        } else if (!strcmp(a, "--warm-heap")) {
            warm_heap = 1;
        } else if (!strcmp(a, "--runs") && i + 1 < argc) {
            if (parse_int(argv[++i], 1, BENCH_MAX_RUNS, &runs)) goto bad;
        } else if (!strcmp(a, "--threads") && i + 1 < argc) {
            if (parse_int(argv[++i], 1, 64, &threads)) goto bad;
        } else if (!strcmp(a, "--seed") && i + 1 < argc) {
            if (parse_int(argv[++i], 0, 4294967295L, &seed)) goto bad;
        } else {
            goto bad;
        }
    }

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
    for (long run = -1; run < runs; run++) {
        ug_timings tm;
        ug_scene *scene = NULL;
        ug_generate_desc d = {.seed = (uint32_t)seed, .map = &map, .recipe = &recipe,
                              .threads = (int)threads, .timings = &tm};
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
        for (long run = 0; run < runs; run++)
            col[run] = samples[(size_t)run * (NSTAGES + 1) + (size_t)s];
        st[s] = stats(col, (int)runs);
    }
    free(col);
    free(samples);

    if (json) {
        printf("{\"generator\": \"%s\", \"seed\": %ld, \"map\": \"default\", \"runs\": %ld, \"threads\": %ld, "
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
        printf("understory bench: %s, default map, default recipe, seed %ld, %ld runs, %ld threads%s\n",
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

bad:
    usage(stderr);
    return 2;
}
