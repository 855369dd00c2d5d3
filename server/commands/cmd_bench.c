/* cmd_bench.c - `understory bench`: time the generation of the full default
 * scene (default map, default recipe, seed 13) over repeated runs and print
 * median / min / max of the whole and of each stage. (The noise functions'
 * cost per sample is tests/bench/bench_noise.c: it needs gen's private
 * noise.h.) */
#include <malloc.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "cli.h"
#include "commands.h"
#include "ug.h"

#define BENCH_MAX_RUNS 100000
#define NSTAGES (3 + UG_KIND_COUNT)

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
                             "Benchmark scene generation (default map and recipe): median/min/max of the "
                             "total and per stage.",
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
        printf("}}\n");
    } else {
        printf("understory bench: %s, default map, default recipe, seed %u, %d runs, %d threads%s\n",
               UG_GENERATOR_VERSION, seed, runs, threads, warm_heap ? ", warm heap" : "");
        printf("%-16s %10s %10s %10s\n", "stage", "median_ms", "min_ms", "max_ms");
        for (int s = 0; s <= NSTAGES; s++)
            printf("%-16s %10.3f %10.3f %10.3f\n", names[s], st[s].median, st[s].min, st[s].max);
        printf("instances:");
        for (int k = 0; k < UG_KIND_COUNT; k++)
            printf(" %s %d", ug_kind_name((ug_kind)k), counts[k]);
        printf("\n");
    }
    return 0;
}
