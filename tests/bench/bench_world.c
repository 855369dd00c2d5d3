/* bench_world.c - world tile figures (ctest label "bench"; reports, asserts
 * nothing about speed: the machine is shared and noisy).
 *
 *   time per level-0 tile and per level-2 tile (wall clock, median / min /
 *   max of --runs runs, each run a different tile), beside the full default
 *   scene timed in the same runs (interleaved), and the ratio of the medians;
 *   the process CPU time of the same runs (less sensitive to a loaded
 *   machine);
 *   bytes per km^2 at every level: every blob of a tile (docs/formats.md:
 *   three float grids, height.png, the instance buffers) over its area, the
 *   mean of a few tiles per level.
 *
 * usage: bench_world [--runs N] [--threads N] [--warm-heap]
 * Default map, default recipe, seed 13. --warm-heap keeps freed memory in the
 * process (mallopt), as a long-running server can (docs/generation.md). */
#include <malloc.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_stats.h"
#include "ug.h"
#include "ug_world.h"

static double wall_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

static double cpu_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

static ug_tile *tile(const ug_image *map, int level, int32_t tx, int32_t ty, int threads)
{
    char err[UG_ERR_SIZE];
    ug_tile *t = NULL;
    ug_tile_desc d = {.seed = 13, .map = map, .level = level, .tx = tx, .ty = ty, .threads = threads};
    if (ug_tile_generate(&d, &t, err) != UG_OK) {
        fprintf(stderr, "bench_world: tile %d/%d/%d: %s\n", level, (int)tx, (int)ty, err);
        exit(1);
    }
    return t;
}

static size_t tile_bytes(const ug_tile *t)
{
    size_t total = 0;
    for (int b = 0; b < UG_BLOB_COUNT; b++) {
        uint8_t *blob = NULL;
        size_t len = 0;
        char err[UG_ERR_SIZE];
        if (ug_tile_blob(t, (ug_blob)b, &blob, &len, err) != UG_OK) {
            fprintf(stderr, "bench_world: blob %d: %s\n", b, err);
            exit(1);
        }
        total += len;
        free(blob);
    }
    return total;
}

/* runs of level `level` tiles (different tiles along a row) and of scenes
 * (different seeds), interleaved */
static void time_level(const ug_image *map, int level, int runs, int threads, int with_scene)
{
    double *tw = calloc((size_t)runs, sizeof *tw), *sw = calloc((size_t)runs, sizeof *sw);
    double tcpu = 0.0, scpu = 0.0;
    char err[UG_ERR_SIZE];
    for (int r = -1; r < runs; r++) { /* r = -1: one untimed warm-up */
        double c0 = cpu_ms(), t0 = wall_ms();
        ug_tile *t = tile(map, level, r * 3 - 20, 7, threads);
        double t1 = wall_ms(), c1 = cpu_ms();
        ug_tile_destroy(t);
        if (r >= 0) {
            tw[r] = t1 - t0;
            tcpu += c1 - c0;
        }
        if (!with_scene)
            continue;
        ug_scene *s = NULL;
        ug_generate_desc d = {.seed = 13u + (uint32_t)(r + 1), .map = map, .threads = threads};
        c0 = cpu_ms();
        t0 = wall_ms();
        if (ug_scene_generate(&d, &s, err) != UG_OK) {
            fprintf(stderr, "bench_world: scene: %s\n", err);
            exit(1);
        }
        t1 = wall_ms();
        c1 = cpu_ms();
        ug_scene_destroy(s);
        if (r >= 0) {
            sw[r] = t1 - t0;
            scpu += c1 - c0;
        }
    }
    double tmed = median(tw, runs);
    printf("level-%d tile: median %.2f ms (min %.2f, max %.2f), cpu %.2f ms per tile\n", level, tmed, tw[0],
           tw[runs - 1], tcpu / runs);
    if (with_scene) {
        double smed = median(sw, runs);
        printf("scene (same runs): median %.2f ms (min %.2f, max %.2f), cpu %.2f ms per scene\n", smed, sw[0],
               sw[runs - 1], scpu / runs);
        printf("level-%d tile / scene: %.2f (medians), %.2f (cpu)\n", level, tmed / smed, tcpu / scpu);
    }
    free(tw);
    free(sw);
}

int main(int argc, char **argv)
{
    int runs = 21, threads = 2, warm = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--runs") && i + 1 < argc)
            runs = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--threads") && i + 1 < argc)
            threads = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--warm-heap"))
            warm = 1;
        else {
            fprintf(stderr, "usage: bench_world [--runs N] [--threads N] [--warm-heap]\n");
            return 2;
        }
    }
    if (runs < 1 || runs > 10000 || threads < 1 || threads > 64) {
        fprintf(stderr, "bench_world: --runs 1..10000, --threads 1..64\n");
        return 2;
    }
    if (warm) {
        mallopt(M_MMAP_THRESHOLD, 64 << 20);
        mallopt(M_TRIM_THRESHOLD, 256 << 20);
    }
    char err[UG_ERR_SIZE];
    size_t len = 0;
    const uint8_t *png = ug_default_map_png(&len);
    ug_image map = {0};
    if (ug_png_decode(png, len, &map, err) != UG_OK) {
        fprintf(stderr, "bench_world: default map: %s\n", err);
        return 1;
    }
    printf("bench_world: %s %s, default map, default recipe, seed 13, %d runs, %d threads%s\n",
           UG_GENERATOR_VERSION, UG_WORLD_VERSION, runs, threads, warm ? ", warm heap" : "");
    time_level(&map, 0, runs, threads, 1);
    time_level(&map, 2, runs, threads, 0);

    printf("bytes per km^2 (all blobs of a tile / its area; mean of 4 tiles):\n");
    printf("| level | tile side m | bytes per tile | MB per km^2 | instances per tile (sapling, bush, shrub, tree) |\n");
    printf("| --- | --- | --- | --- | --- |\n");
    for (int level = 0; level <= UG_WORLD_MAX_LEVEL; level++) {
        double bytes = 0.0, counts[UG_KIND_COUNT] = {0};
        float side = 0.0f;
        for (int q = 0; q < 4; q++) {
            ug_tile *t = tile(&map, level, q * 5 - 9, -3 + q, threads);
            bytes += (double)tile_bytes(t);
            for (int k = 0; k < UG_KIND_COUNT; k++)
                counts[k] += t->scene.foliage[k].count;
            side = t->size;
            ug_tile_destroy(t);
        }
        bytes /= 4.0;
        double km2 = (double)side * (double)side * 1e-6;
        printf("| %d | %g | %.0f | %.3f | %.0f, %.0f, %.0f, %.0f |\n", level, (double)side, bytes, bytes / km2 * 1e-6,
               counts[0] / 4, counts[1] / 4, counts[2] / 4, counts[3] / 4);
    }
    ug_image_free(&map);
    return 0;
}
