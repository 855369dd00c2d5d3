/* cmd_render.c - `understory render`: generate a scene and render it to a PNG
 * through the headless context (server/platform/headless.c), the same code path as
 * GET /v1/scenes/{seed}/render.png, so the same request gives the same bytes
 * on one machine. `--bench N` times the render path instead (docs/rendering.md).
 */
#include <errno.h>
#include <fcntl.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>
#include <zlib.h>

#include "cli.h"
#include "cli_assets.h"
#include "cli_scene.h"
#include "commands.h"
#include "fs.h"
#include "headless.h"
#include "ug.h"
#include "ur.h"

#define RENDER_MAX_BENCH 1000

static int write_atomic(const char *path, const uint8_t *data, size_t len)
{
    if (!strcmp(path, "-")) {
        if (fwrite(data, 1, len, stdout) != len || fflush(stdout)) {
            fprintf(stderr, "understory render: cannot write standard output\n");
            return -1;
        }
        return 0;
    }
    char tmp[4200], err[512];
    if (snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid()) >= (int)sizeof tmp) {
        fprintf(stderr, "understory render: output path too long\n");
        return -1;
    }
    if (svc_write_file_atomic(path, tmp, data, len, 0, err, sizeof err) != 0) {
        fprintf(stderr, "understory render: cannot write %s: %s\n", path, err);
        return -1;
    }
    return 0;
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

static double cpu_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static void report(const char *what, double *t, int n)
{
    qsort(t, (size_t)n, sizeof *t, cmp_double);
    double med = n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]);
    printf("%-44s median %8.1f ms   min %8.1f   max %8.1f   (n=%d)\n", what, med, t[0], t[n - 1], n);
}

static int bench(plat_headless *hl, const ug_generate_desc *gd, const ur_camera *cam, int w, int h, int ao, int n,
                 int msaa, const char *backend)
{
    char err[UG_ERR_SIZE];
    double *t = calloc((size_t)n, sizeof *t);
    if (!t) return 1;
    printf("render benchmark: %dx%d, %d runs, %d samples, ambient occlusion %s, backend %s\n", w, h, n, msaa,
           ao ? "on" : "off", backend);
    ug_scene *scene = NULL;
    if (ug_scene_generate(gd, &scene, err)) {
        fprintf(stderr, "understory render: %s\n", err);
        free(t);
        return 1;
    }
    uint8_t *png = NULL;
    size_t len = 0;
    /* warm-up: first upload, shader and framebuffer creation */
    if (plat_headless_render_png(hl, scene, cam, w, h, ao, &png, &len, err)) goto fail;
    free(png);
    png = NULL;
    double c0 = cpu_ms();
    for (int i = 0; i < n; i++) {
        double t0 = now_ms();
        if (plat_headless_render_png(hl, scene, cam, w, h, ao, &png, &len, err)) goto fail;
        t[i] = now_ms() - t0;
        if (i + 1 < n) {
            free(png);
            png = NULL;
        }
    }
    double cpu = (cpu_ms() - c0) / n;
    report("cached scene: render + read back + encode", t, n);
    printf("  (process CPU time per cached render, all threads: %.1f ms)\n", cpu);
    /* the frame, decoded, for the encoder timings */
    ug_image img = {0};
    if (ug_png_decode(png, len, &img, err)) goto fail;
    printf("PNG size %zu bytes\n", len);
    free(png);
    png = NULL;
    for (int i = 0; i < n; i++) {
        ug_generate_desc d = *gd;
        d.seed = gd->seed + 1u + (uint32_t)i;
        ug_scene *s2 = NULL;
        double t0 = now_ms();
        if (ug_scene_generate(&d, &s2, err)) goto fail_img;
        int rc = plat_headless_render_png(hl, s2, cam, w, h, ao, &png, &len, err);
        t[i] = now_ms() - t0;
        ug_scene_destroy(s2);
        free(png);
        png = NULL;
        if (rc) goto fail_img;
    }
    report("new scene: generate + upload + render + encode", t, n);
    for (int i = 0; i < n; i++) {
        double t0 = now_ms();
        int st = plat_encode_png(img.rgba, img.width, img.height, &png, &len, err);
        t[i] = now_ms() - t0;
        free(png);
        png = NULL;
        if (st) goto fail_img;
    }
    report("encode alone (RGB, up, Huffman, 2 bands)", t, n);
    printf("  encoded PNG %zu bytes\n", len);
    for (int i = 0; i < n; i++) {
        double t0 = now_ms();
        ug_status st = ug_png_encode_rgb_from_rgba(img.rgba, img.width, img.height, img.width * 4, 1, PNG_FILTER_UP,
                                                   Z_HUFFMAN_ONLY, &png, &len, err);
        t[i] = now_ms() - t0;
        free(png);
        png = NULL;
        if (st) goto fail_img;
    }
    report("  the same in one band (libpng alone)", t, n);
    static const struct {
        const char *name;
        int filter;
    } filters[] = {{"none", PNG_FILTER_NONE}, {"sub", PNG_FILTER_SUB},     {"up", PNG_FILTER_UP},
                   {"avg", PNG_FILTER_AVG},   {"paeth", PNG_FILTER_PAETH}, {"all", PNG_ALL_FILTERS}};
    int m = n < 5 ? n : 5;
    printf("ug_png_encode_rgba8 (RGBA) level/filter table, median of %d:\n", m);
    for (int level = 1; level <= 3; level++)
        for (size_t f = 0; f < sizeof filters / sizeof filters[0]; f++) {
            for (int i = 0; i < m; i++) {
                double t0 = now_ms();
                ug_status st = ug_png_encode_rgba8(img.rgba, img.width, img.height, img.width * 4, level,
                                                   filters[f].filter, &png, &len, err);
                t[i] = now_ms() - t0;
                free(png);
                png = NULL;
                if (st) goto fail_img;
            }
            qsort(t, (size_t)m, sizeof *t, cmp_double);
            printf("  level %d filter %-5s %8.1f ms %9zu bytes\n", level, filters[f].name, t[m / 2], len);
        }
    ug_image_free(&img);
    ug_scene_destroy(scene);
    free(t);
    return 0;
fail_img:
    ug_image_free(&img);
fail:
    fprintf(stderr, "understory render: %s\n", err);
    free(png);
    ug_scene_destroy(scene);
    free(t);
    return 1;
}

int cmd_render(int argc, char **argv)
{
    const char *out = NULL, *map_path = NULL, *recipe_path = NULL, *tex_dir = NULL, *backend_want = "auto";
    const char *pack_path = NULL, *asset_dir = NULL;
    uint32_t seed = 0;
    int width = 1280, height = 720, threads = 2, bench_n = 0, msaa = 4, ao = 1;
    float t = 0.0f, fov = 0.0f, eye[3], target[3];
    int have_eye = 0, have_target = 0, have_fov = 0;
    const cli_option opts[] = {
        {.name = "seed", .type = CLI_SEED, .out = &seed, .arg = "N",
         .help = "scene seed, a decimal integer in [0, 4294967295] (required)"},
        {.name = "out", .type = CLI_PATH, .out = &out, .arg = "FILE",
         .help = "output PNG, written atomically; '-' = standard output"},
        {.name = "map", .type = CLI_PATH, .out = &map_path, .arg = "FILE",
         .help = "scene map PNG [the built-in default map]"},
        {.name = "recipe", .type = CLI_PATH, .out = &recipe_path, .arg = "FILE",
         .help = "recipe JSON [the reference recipe]"},
        {.name = "width", .type = CLI_INT, .out = &width, .arg = "W",
         .help = "image width [1280]", .lo = 1, .hi = 4096},
        {.name = "height", .type = CLI_INT, .out = &height, .arg = "H",
         .help = "image height [720]", .lo = 1, .hi = 4096},
        {.name = "t", .type = CLI_FLOAT, .out = &t, .arg = "T", .help = "camera bob time in seconds [0]"},
        {.name = "eye", .type = CLI_VEC3, .out = eye, .arg = "x,y,z",
         .help = "camera position, drawn as given [the reference camera at time t, kept 1.2 m above the "
         "ground under it]", .given = &have_eye},
        {.name = "target", .type = CLI_VEC3, .out = target, .arg = "x,y,z",
         .help = "point looked at [3.5,3.5,0.3]", .given = &have_target},
        {.name = "fov", .type = CLI_FLOAT, .out = &fov, .arg = "F",
         .help = "vertical field of view in degrees, in (0, 180) [65]", .given = &have_fov},
        {.name = "ao", .type = CLI_INT, .out = &ao, .arg = "0|1",
         .help = "ground ambient occlusion off or on [1]", .lo = 0, .hi = 1},
        {.name = "textures", .type = CLI_PATH, .out = &tex_dir, .arg = "DIR",
         .help = "PNG files that replace generated textures by name (moss.png, soil.png, rock.png, "
         "bark.png, leaf_bush.png, leaf_shrub.png)"},
        {.name = "assets", .type = CLI_PATH, .out = &pack_path, .arg = "PACK.json",
         .help = "an asset pack (docs/assets.md) whose files are in --asset-dir, found by their SHA-256, as "
         "render.png?assets= draws it [the built-in assets]"},
        {.name = "asset-dir", .type = CLI_PATH, .out = &asset_dir, .arg = "DIR",
         .help = "where the pack's files are [the pack file's directory]"},
        {.name = "backend", .type = CLI_STRING, .out = &backend_want, .arg = "B",
         .help = "auto|egl-device|egl-surfaceless|osmesa|none [auto]"},
        {.name = "threads", .type = CLI_INT, .out = &threads, .arg = "N",
         .help = "generation threads; output does not depend on it [2]", .lo = 1, .hi = 64},
        {.name = "msaa", .type = CLI_INT, .out = &msaa, .arg = "N",
         .help = "multisampling: 1 (none), 2, 4 (as the server) or 8 [4]", .lo = 1, .hi = 8},
        {.name = "bench", .type = CLI_INT, .out = &bench_n, .arg = "N",
         .help = "time N runs of: cached-scene render + encode, new scene (generate + upload + render + "
         "encode), encode alone, and the PNG level/filter table; median/min/max in ms (no --out needed)", .lo = 1, .hi = RENDER_MAX_BENCH},
    };
    static const char *const required[] = {"seed", NULL};
    const cli_command cmd = {"understory render", "--seed N --out FILE.png [options]",
                             "Generate a scene and render it to a PNG through the headless context, as "
                             "GET /v1/scenes/{seed}/render.png does.",
                             opts, sizeof opts / sizeof opts[0], required};
    int pr = cli_parse(&cmd, argc, argv);
    if (pr)
        return pr == 1 ? 0 : 2;
    if (msaa & (msaa - 1)) {
        fprintf(stderr, "understory render: --msaa: expected 1, 2, 4 or 8, got %d\n", msaa);
        return 2;
    }
    if (have_fov && !(fov > 0.0f && fov < 180.0f)) {
        fprintf(stderr, "understory render: --fov: expected degrees in (0, 180)\n");
        return 2;
    }
    if (!out && !bench_n) {
        fprintf(stderr, "understory render: --out is required (or --bench N)\n");
        cli_usage(&cmd, stderr);
        return 2;
    }
    char err[UG_ERR_SIZE];
    ur_camera cam;
    if (plat_camera(&cam, t, have_eye ? eye : NULL, have_target ? target : NULL, fov, err)) {
        fprintf(stderr, "understory render: %s\n", err);
        return 2;
    }

    if (asset_dir && !pack_path) {
        fprintf(stderr, "understory render: --asset-dir goes with --assets\n");
        return 2;
    }
    int rc = 1;
    ur_assets *assets = NULL;
    ur_assetset *pack = NULL;
    plat_headless *hl = NULL;
    ug_scene *scene = NULL;
    uint8_t *png = NULL;
    size_t png_len = 0;
    cli_scene in;
    if (cli_scene_load(&in, "understory render", map_path, recipe_path)) return 1;
    ur_assets_desc ad = {.texture_dir = tex_dir};
    assets = ur_assets_create(&ad, err);
    if (!assets) {
        fprintf(stderr, "understory render: %s\n", err);
        goto done;
    }
    char backend[256];
    hl = plat_headless_create(backend_want, assets, msaa, backend, sizeof backend, err);
    if (!hl) {
        fprintf(stderr, "RENDER: cannot start a headless GL context: %s\n", err);
        goto done;
    }
    fprintf(stderr, "RENDER: backend %s\n", backend);
    if (pack_path && (cli_assets_load("understory render", pack_path, asset_dir, &pack) ||
                      plat_headless_use_assets(hl, pack, err))) {
        if (pack) fprintf(stderr, "understory render: --assets: %s\n", err);
        goto done;
    }
    ug_generate_desc gd = {.seed = seed, .map = &in.map, .recipe = &in.recipe, .threads = threads};
    if (bench_n) {
        rc = bench(hl, &gd, &cam, width, height, ao, bench_n, msaa, backend);
        goto done;
    }
    if (ug_scene_generate(&gd, &scene, err)) {
        fprintf(stderr, "understory render: %s\n", err);
        goto done;
    }
    if (plat_headless_render_png(hl, scene, &cam, width, height, ao, &png, &png_len, err)) {
        fprintf(stderr, "understory render: %s\n", err);
        goto done;
    }
    if (write_atomic(out, png, png_len)) goto done;
    rc = 0;
done:
    free(png);
    ug_scene_destroy(scene);
    plat_headless_destroy(hl);
    ur_assetset_release(pack);
    ur_assets_destroy(assets);
    cli_scene_free(&in);
    return rc;
}
