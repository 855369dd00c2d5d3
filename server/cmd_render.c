/* cmd_render.c - `understory render`: generate a scene and render it to a PNG
 * through the headless context (server/headless.c), the same code path as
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

#include "cli_scene.h"
#include "commands.h"
#include "headless.h"
#include "srv_fs.h"
#include "ug.h"
#include "ur.h"

#define RENDER_MAX_BENCH 1000

static void usage(FILE *f)
{
    fprintf(f,
            "usage: understory render --seed N --out FILE.png [options]\n"
            "  --seed N          scene seed, a decimal integer in [0, 4294967295]\n"
            "  --out FILE        output PNG (written atomically; '-' = standard output)\n"
            "  --map FILE        scene map PNG (default: the built-in default map)\n"
            "  --recipe FILE     recipe JSON (default: the reference recipe)\n"
            "  --width W         image width, 1..4096 (default 1280)\n"
            "  --height H        image height, 1..4096 (default 720)\n"
            "  --t T             camera bob time in seconds (default 0)\n"
            "  --eye x,y,z       camera position (default: the reference camera at time t,\n"
            "                    kept 1.2 m above the ground under it)\n"
            "  --target x,y,z    point looked at (default 3.5,3.5,0.3)\n"
            "  --fov F           vertical field of view in degrees, (0, 180) (default 65)\n"
            "  --ao 0|1          ambient occlusion off or on (default 1)\n"
            "  --textures DIR    PNG files that replace generated textures by name\n"
            "                    (moss.png, soil.png, rock.png, bark.png, leaf_bush.png, leaf_shrub.png)\n"
            "  --backend B       auto | egl-device | egl-surfaceless | osmesa | none (default auto)\n"
            "  --threads N       generation threads, 1..64 (default 2; output does not depend on it)\n"
            "  --msaa N          multisampling: 1 (none), 2, 4 (default, as the server) or 8\n"
            "  --bench N         time N runs of: cached-scene render + encode, new scene\n"
            "                    (generate + upload + render + encode), encode alone, and the PNG\n"
            "                    level/filter table; prints median/min/max in ms (no --out needed)\n");
}

static int parse_int(const char *s, int lo, int hi, int *out)
{
    uint32_t v;
    if (cli_parse_u32(s, &v) || v < (uint32_t)lo || v > (uint32_t)hi) return -1;
    *out = (int)v;
    return 0;
}

static int parse_float(const char *s, float *out)
{
    if (!s || !*s) return -1;
    char *end;
    errno = 0;
    float v = strtof(s, &end);
    if (*end || errno || !(v == v) || v > 1e30f || v < -1e30f) return -1;
    *out = v;
    return 0;
}

static int parse_vec3(const char *s, float v[3])
{
    char buf[128];
    if (!s || strlen(s) >= sizeof buf) return -1;
    strcpy(buf, s);
    char *p = buf;
    for (int i = 0; i < 3; i++) {
        char *c = strchr(p, ',');
        if ((i < 2) != (c != NULL)) return -1;
        if (c) *c = 0;
        if (parse_float(p, &v[i])) return -1;
        p = c ? c + 1 : p;
    }
    return 0;
}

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
    if (srv_write_file_atomic(path, tmp, data, len, 0, err, sizeof err) != 0) {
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

static int bench(srv_headless *hl, const ug_generate_desc *gd, const ur_camera *cam, int w, int h, int ao, int n,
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
    if (srv_headless_render_png(hl, scene, cam, w, h, ao, &png, &len, err)) goto fail;
    free(png);
    png = NULL;
    double c0 = cpu_ms();
    for (int i = 0; i < n; i++) {
        double t0 = now_ms();
        if (srv_headless_render_png(hl, scene, cam, w, h, ao, &png, &len, err)) goto fail;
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
        int rc = srv_headless_render_png(hl, s2, cam, w, h, ao, &png, &len, err);
        t[i] = now_ms() - t0;
        ug_scene_destroy(s2);
        free(png);
        png = NULL;
        if (rc) goto fail_img;
    }
    report("new scene: generate + upload + render + encode", t, n);
    for (int i = 0; i < n; i++) {
        double t0 = now_ms();
        int st = srv_headless_encode_png(img.rgba, img.width, img.height, &png, &len, err);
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
    uint32_t seed = 0;
    int have_seed = 0, width = 1280, height = 720, threads = 2, bench_n = 0, msaa = 4, ao = 1;
    float t = 0.0f, fov = 0.0f, eye[3], target[3];
    int have_eye = 0, have_target = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return 0;
        }
        if (i + 1 >= argc) {
            fprintf(stderr, "understory render: %s needs a value\n", a);
            usage(stderr);
            return 2;
        }
        const char *v = argv[++i];
        int bad = 0;
        if (!strcmp(a, "--seed")) bad = cli_parse_u32(v, &seed), have_seed = 1;
        else if (!strcmp(a, "--out")) out = v;
        else if (!strcmp(a, "--map")) map_path = v;
        else if (!strcmp(a, "--recipe")) recipe_path = v;
        else if (!strcmp(a, "--textures")) tex_dir = v;
        else if (!strcmp(a, "--backend")) backend_want = v;
        else if (!strcmp(a, "--width")) bad = parse_int(v, 1, 4096, &width);
        else if (!strcmp(a, "--height")) bad = parse_int(v, 1, 4096, &height);
        else if (!strcmp(a, "--threads")) bad = parse_int(v, 1, 64, &threads);
        else if (!strcmp(a, "--bench")) bad = parse_int(v, 1, RENDER_MAX_BENCH, &bench_n);
        else if (!strcmp(a, "--msaa")) bad = parse_int(v, 1, 8, &msaa) || (msaa & (msaa - 1));
        else if (!strcmp(a, "--t")) bad = parse_float(v, &t);
        else if (!strcmp(a, "--ao")) bad = parse_int(v, 0, 1, &ao);
        else if (!strcmp(a, "--fov")) bad = parse_float(v, &fov) || !(fov > 0.0f && fov < 180.0f);
        else if (!strcmp(a, "--eye")) bad = parse_vec3(v, eye), have_eye = 1;
        else if (!strcmp(a, "--target")) bad = parse_vec3(v, target), have_target = 1;
        else {
            fprintf(stderr, "understory render: unknown option %s\n", a);
            usage(stderr);
            return 2;
        }
        if (bad) {
            fprintf(stderr, "understory render: bad value for %s: '%s'\n", a, v);
            usage(stderr);
            return 2;
        }
    }
    if (!have_seed || (!out && !bench_n)) {
        fprintf(stderr, "understory render: --seed and --out are required\n");
        usage(stderr);
        return 2;
    }
    char err[UG_ERR_SIZE];
    ur_camera cam;
    if (srv_headless_camera(&cam, t, have_eye ? eye : NULL, have_target ? target : NULL, fov, err)) {
        fprintf(stderr, "understory render: %s\n", err);
        return 2;
    }

    int rc = 1;
    ur_assets *assets = NULL;
    srv_headless *hl = NULL;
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
    hl = srv_headless_create_msaa(backend_want, assets, msaa, backend, sizeof backend, err);
    if (!hl) {
        fprintf(stderr, "RENDER: cannot start a headless GL context: %s\n", err);
        goto done;
    }
    fprintf(stderr, "RENDER: backend %s\n", backend);
    ug_generate_desc gd = {.seed = seed, .map = &in.map, .recipe = &in.recipe, .threads = threads};
    if (bench_n) {
        rc = bench(hl, &gd, &cam, width, height, ao, bench_n, msaa, backend);
        goto done;
    }
    if (ug_scene_generate(&gd, &scene, err)) {
        fprintf(stderr, "understory render: %s\n", err);
        goto done;
    }
    if (srv_headless_render_png(hl, scene, &cam, width, height, ao, &png, &png_len, err)) {
        fprintf(stderr, "understory render: %s\n", err);
        goto done;
    }
    if (write_atomic(out, png, png_len)) goto done;
    rc = 0;
done:
    free(png);
    ug_scene_destroy(scene);
    srv_headless_destroy(hl);
    ur_assets_destroy(assets);
    cli_scene_free(&in);
    return rc;
}
