/* test_render_cli.c - image checks of `understory render` (the same code path
 * as GET /v1/scenes/{seed}/render.png) on whatever headless backend the
 * machine has (llvmpipe in CI). Image checks, not byte checks across
 * machines: size, sky colour, textured ground, trees where the instance
 * buffer puts them, default and test-made maps, --textures, same bytes twice
 * on one machine, and the usage errors. Small images: llvmpipe is slow. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "check.h"
#include "uc_constants.h"   /* the sky */
#include "ug.h"
#include "ur.h"
#include "ur_camera.h"

static const char *bin;
static char tmp[64];

/* Run `understory render ARGS`; returns the exit status (stderr to a log). */
static int render(const char *args)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "'%s' render %s 2>>'%s/log.txt'", bin, args, tmp);
    int st = system(cmd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
}

static int load(const char *name, ug_image *img)
{
    char path[256], err[UG_ERR_SIZE];
    snprintf(path, sizeof path, "%s/%s", tmp, name);
    memset(img, 0, sizeof *img);
    if (ug_png_load(path, img, err)) {
        fprintf(stderr, "load %s: %s\n", path, err);
        return -1;
    }
    return 0;
}

static uint8_t *slurp(const char *name, size_t *len)
{
    char path[256];
    snprintf(path, sizeof path, "%s/%s", tmp, name);
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    uint8_t *b = malloc((size_t)n + 1);
    *len = fread(b, 1, (size_t)n, f);
    fclose(f);
    return b;
}

static void write_file(const char *name, const void *data, size_t len)
{
    char path[256];
    snprintf(path, sizeof path, "%s/%s", tmp, name);
    FILE *f = fopen(path, "wb");
    CHECK(f != NULL);
    if (!f) return;
    CHECK(fwrite(data, 1, len, f) == len);
    fclose(f);
}

static const uint8_t *px(const ug_image *im, int x, int y)
{
    return im->rgba + ((size_t)y * (size_t)im->width + (size_t)x) * 4;
}

static int is_sky(const uint8_t *p)
{
    return p[0] == UC_SKY_R8 && p[1] == UC_SKY_G8 && p[2] == UC_SKY_B8;
}

/* The reference render every other check compares against. */
static ug_image ref;

static void test_size(void)
{
    char a[512];
    snprintf(a, sizeof a, "--seed 13 --width 200 --height 120 --out '%s/size.png'", tmp);
    CHECK(render(a) == 0);
    ug_image im;
    CHECK(load("size.png", &im) == 0);
    CHECK(im.width == 200 && im.height == 120);
    ug_image_free(&im);
    snprintf(a, sizeof a, "--seed 13 --width 1 --height 3 --out '%s/tiny.png'", tmp);
    CHECK(render(a) == 0);
    CHECK(load("tiny.png", &im) == 0);
    CHECK(im.width == 1 && im.height == 3);
    ug_image_free(&im);
}

static void test_sky_and_ground(void)
{
    int w = ref.width, h = ref.height;
    /* sky shows above the hills at the top of the picture */
    int sky_top = 0;
    for (int x = 0; x < w; x++) sky_top += is_sky(px(&ref, x, 0));
    CHECK_MSG(sky_top > w / 5, "only %d of %d top-row pixels are sky", sky_top, w);
    /* the lower half is ground: no sky, textured (variance), many colours */
    int sky_low = 0;
    double sum = 0, sum2 = 0;
    int n = 0;
    static uint8_t seen[1 << 15];
    memset(seen, 0, sizeof seen);
    int distinct = 0;
    for (int y = h / 2; y < h; y++)
        for (int x = 0; x < w; x++) {
            const uint8_t *p = px(&ref, x, y);
            sky_low += is_sky(p);
            double lum = 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
            sum += lum;
            sum2 += lum * lum;
            n++;
            unsigned key = (unsigned)(p[0] >> 3) << 10 | (unsigned)(p[1] >> 3) << 5 | (unsigned)(p[2] >> 3);
            if (!seen[key]) {
                seen[key] = 1;
                distinct++;
            }
        }
    double mean = sum / n, sd = sqrt(sum2 / n - mean * mean);
    CHECK_MSG(sky_low < n / 100, "%d sky pixels in the lower half", sky_low);
    CHECK_MSG(sd > 8.0, "lower half luminance sd %.2f", sd);
    CHECK_MSG(distinct > 300, "lower half has only %d distinct 15-bit colours", distinct);
    /* a forest floor: green dominates the lower half on average */
    double g = 0, r = 0, b = 0;
    for (int y = h / 2; y < h; y++)
        for (int x = 0; x < w; x++) {
            r += px(&ref, x, y)[0];
            g += px(&ref, x, y)[1];
            b += px(&ref, x, y)[2];
        }
    CHECK_MSG(g > b * 1.3 && mean > 25.0 && mean < 200.0, "lower half mean rgb %.0f %.0f %.0f", r / n, g / n,
              b / n);
}

static void test_same_bytes(void)
{
    char a[512];
    snprintf(a, sizeof a, "--seed 13 --width 320 --height 180 --out '%s/again.png'", tmp);
    CHECK(render(a) == 0);
    size_t la = 0, lb = 0;
    uint8_t *x = slurp("ref.png", &la), *y = slurp("again.png", &lb);
    CHECK(x && y && la == lb && la > 0 && !memcmp(x, y, la));
    free(x);
    free(y);
    /* a different time moves the camera: a different picture */
    snprintf(a, sizeof a, "--seed 13 --width 320 --height 180 --t 7 --out '%s/t7.png'", tmp);
    CHECK(render(a) == 0);
    x = slurp("ref.png", &la);
    y = slurp("t7.png", &lb);
    CHECK(x && y && (la != lb || memcmp(x, y, la)));
    free(x);
    free(y);
}

/* Trees: a render of the same scene with tree density 0 differs, and only
 * where the tree instance matrices project (ambient occlusion off: the
 * trunks' contact shadows darken the ground around them). */
static void test_trees(void)
{
    const char *rec = "{\"foliage\": {\"tree\": {\"density\": 0}}}";
    write_file("notrees.json", rec, strlen(rec));
    char a[512];
    snprintf(a, sizeof a,
             "--seed 13 --width 320 --height 180 --ao 0 --recipe '%s/notrees.json' --out '%s/notrees.png'", tmp,
             tmp);
    CHECK(render(a) == 0);
    snprintf(a, sizeof a, "--seed 13 --width 320 --height 180 --ao 0 --out '%s/trees.png'", tmp);
    CHECK(render(a) == 0);
    ug_image nt, ref_noao;
    if (load("notrees.png", &nt)) {
        CHECK(0);
        return;
    }
    if (load("trees.png", &ref_noao)) {
        CHECK(0);
        ug_image_free(&nt);
        return;
    }
    /* the trees of the scene, generated here exactly as the command does */
    size_t mlen;
    const uint8_t *mpng = ug_default_map_png(&mlen);
    ug_image map = {0};
    char err[UG_ERR_SIZE];
    CHECK(ug_png_decode(mpng, mlen, &map, err) == UG_OK);
    ug_generate_desc gd = {.seed = 13, .map = &map};
    ug_scene *s = NULL;
    CHECK(ug_scene_generate(&gd, &s, err) == UG_OK);
    if (!s) return;
    CHECK(s->foliage[UG_TREE].count > 10);
    int w = ref_noao.width, h = ref_noao.height;
    uint8_t *mask = calloc((size_t)w * (size_t)h, 1);
    ur_camera cam;
    ur_camera_reference(&cam, 0.0f);
    ur_camera_fit_ground(&cam, s->height_map, s->width, s->height, s->extent);   /* as the renderer draws it */
    float vp[16];
    ur_camera_view_proj(&cam, (float)w / (float)h, vp);
    int on_screen = 0;
    float focal = 0.5f * (float)h / tanf(cam.fov_y_deg * 3.14159265f / 360.0f); /* pixels per metre at depth 1 */
    for (int k = 0; k < s->foliage[UG_TREE].count; k++) {
        const float *m = s->foliage[UG_TREE].matrices + k * 16;
        /* the trunk (docs/assets.md: radius <= 0.36 m, z -0.4 .. 6.7 in model
         * space): discs along its axis, each as wide as the trunk there */
        float sc = sqrtf(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
        int seen = 0;
        for (int step = 0; step <= 256; step++) {
            float z = -0.4f + 7.1f * (float)step / 256.0f, w4[3], clip[4];
            for (int i = 0; i < 3; i++) w4[i] = m[8 + i] * z + m[12 + i];
            ur_camera_project(vp, w4, clip);
            if (clip[3] < 0.1f) continue;
            float sx = (clip[0] / clip[3] * 0.5f + 0.5f) * (float)w, sy = (0.5f - clip[1] / clip[3] * 0.5f) * (float)h;
            float pr = 0.37f * sc * focal / clip[3] + 2.0f;
            for (int y = (int)(sy - pr); y <= (int)(sy + pr); y++)
                for (int x = (int)(sx - pr); x <= (int)(sx + pr); x++) {
                    if (x < 0 || y < 0 || x >= w || y >= h) continue;
                    if (((float)x - sx) * ((float)x - sx) + ((float)y - sy) * ((float)y - sy) > pr * pr) continue;
                    mask[(size_t)y * (size_t)w + (size_t)x] = 1;
                    seen = 1;
                }
        }
        on_screen += seen;
    }
    CHECK(on_screen > 3);
    size_t diff_in = 0, diff_out = 0, in = 0;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            int d = memcmp(px(&ref_noao, x, y), px(&nt, x, y), 3) != 0;
            int m = mask[(size_t)y * (size_t)w + (size_t)x];
            in += (size_t)m;
            if (d && m) diff_in++;
            if (d && !m) diff_out++;
        }
    CHECK_MSG(diff_in > (size_t)(w * h) / 50, "only %zu pixels differ where trees project", diff_in);
    CHECK_MSG(diff_out <= diff_in / 100, "%zu pixels differ outside the trees (%zu inside)", diff_out, diff_in);
    CHECK_MSG(in < (size_t)(w * h) / 2, "trees cover %zu of %d pixels", in, w * h);
    free(mask);
    ug_scene_destroy(s);
    ug_image_free(&map);
    ug_image_free(&nt);
    ug_image_free(&ref_noao);
}

/* A map made here (a ridge across a flat square, no foliage channels) renders
 * and looks different from the default map. */
static void test_custom_map(void)
{
    enum { N = 64 };
    static uint8_t m[N * N * 4];
    for (int y = 0; y < N; y++)
        for (int x = 0; x < N; x++) {
            uint8_t *p = m + (y * N + x) * 4;
            int d = abs(x - y);
            p[0] = (uint8_t)(d < 8 ? 255 - d * 30 : 0);
            p[1] = (uint8_t)(x * 4);
            p[2] = 0;
            p[3] = 255;
        }
    uint8_t *png = NULL;
    size_t len = 0;
    char err[UG_ERR_SIZE];
    CHECK(ug_png_encode_rgba8(m, N, N, N * 4, 6, -1, &png, &len, err) == UG_OK);
    write_file("map.png", png, len);
    free(png);
    char a[512];
    snprintf(a, sizeof a, "--seed 13 --width 320 --height 180 --map '%s/map.png' --out '%s/map-render.png'", tmp,
             tmp);
    CHECK(render(a) == 0);
    ug_image im;
    if (load("map-render.png", &im)) {
        CHECK(0);
        return;
    }
    CHECK(im.width == ref.width && im.height == ref.height);
    size_t diff = 0, n = (size_t)im.width * (size_t)im.height;
    for (size_t i = 0; i < n; i++) diff += memcmp(im.rgba + i * 4, ref.rgba + i * 4, 3) != 0;
    CHECK_MSG(diff > n / 4, "only %zu of %zu pixels differ from the default map's render", diff, n);
    ug_image_free(&im);
}

/* --textures: a user moss.png (flat red) replaces the generated moss. */
static void test_textures_option(void)
{
    char dir[256];
    snprintf(dir, sizeof dir, "%s/tex", tmp);
    CHECK(mkdir(dir, 0755) == 0);
    static uint8_t red[16 * 16 * 4];
    for (int i = 0; i < 16 * 16; i++) {
        red[i * 4] = 255;
        red[i * 4 + 1] = 0;
        red[i * 4 + 2] = 0;
        red[i * 4 + 3] = 255;
    }
    uint8_t *png = NULL;
    size_t len = 0;
    char err[UG_ERR_SIZE];
    CHECK(ug_png_encode_rgba8(red, 16, 16, 64, 6, -1, &png, &len, err) == UG_OK);
    write_file("tex/moss.png", png, len);
    free(png);
    char a[512];
    snprintf(a, sizeof a, "--seed 13 --width 320 --height 180 --textures '%s' --out '%s/red.png'", dir, tmp);
    CHECK(render(a) == 0);
    ug_image im;
    if (load("red.png", &im)) {
        CHECK(0);
        return;
    }
    size_t reddish = 0, reddish_ref = 0, n = (size_t)im.width * (size_t)im.height;
    for (size_t i = 0; i < n; i++) {
        const uint8_t *p = im.rgba + i * 4, *q = ref.rgba + i * 4;
        reddish += p[0] > 2 * p[1] + 20 && p[0] > 2 * p[2] + 20;
        reddish_ref += q[0] > 2 * q[1] + 20 && q[0] > 2 * q[2] + 20;
    }
    CHECK_MSG(reddish > n / 20 && reddish > 10 * (reddish_ref + 1), "red pixels: %zu (default textures: %zu)",
              reddish, reddish_ref);
    ug_image_free(&im);
    /* a broken texture file is an error, not a silent fallback */
    write_file("tex/rock.png", "nope", 4);
    snprintf(a, sizeof a, "--seed 13 --width 32 --height 18 --textures '%s' --out '%s/bad.png'", dir, tmp);
    CHECK(render(a) == 1);
}

static void test_usage_errors(void)
{
    char a[512];
    const char *bad[] = {"--seed 13 --width 0", "--seed 13 --width 4097", "--seed 13 --height 0",
                         "--seed 13 --t nan", "--seed 13 --t x", "--seed 13 --eye 1,1", "--seed 13 --eye 1,1,1,1",
                         "--seed 13 --target a,b,c", "--seed 13 --eye 1,1,1 --target 1,1,1",
                         "--seed 13 --eye 2,2,5 --target 2,2,0", "--seed 13 --fov 0", "--seed 13 --fov 180",
                         "--seed -1", "--seed 13 --bogus 1", "--width 10"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        snprintf(a, sizeof a, "%s --out '%s/never.png'", bad[i], tmp);
        CHECK_MSG(render(a) == 2, "'%s' should be a usage error", bad[i]);
    }
    snprintf(a, sizeof a, "--seed 13 --backend none --out '%s/never.png'", tmp);
    CHECK(render(a) == 1);
    snprintf(a, sizeof a, "--seed 13 --backend vulkan --out '%s/never.png'", tmp);
    CHECK(render(a) == 1);
    snprintf(a, sizeof a, "--seed 13 --map '%s/missing.png' --out '%s/never.png'", tmp, tmp);
    CHECK(render(a) == 1);
    char p[256];
    snprintf(p, sizeof p, "%s/never.png", tmp);
    CHECK(access(p, F_OK) != 0);
}

/* Every available backend renders the same scene recognisably (not byte
 * equal: different rasterisers may round differently). */
static void test_backends(void)
{
    char a[512];
    snprintf(a, sizeof a, "--seed 13 --width 160 --height 90 --backend egl-surfaceless --out '%s/sl.png'", tmp);
    int sl = render(a);
    snprintf(a, sizeof a, "--seed 13 --width 160 --height 90 --backend osmesa --out '%s/osm.png'", tmp);
    int osm = render(a);
    CHECK(sl == 0 || osm == 0);
    if (sl == 0 && osm == 0) {
        ug_image x, y;
        CHECK(load("sl.png", &x) == 0 && load("osm.png", &y) == 0);
        size_t n = (size_t)x.width * (size_t)x.height, close = 0;
        for (size_t i = 0; i < n; i++) {
            int d = 0;
            for (size_t c = 0; c < 3; c++) d += abs((int)x.rgba[i * 4 + c] - (int)y.rgba[i * 4 + c]);
            close += d < 30;
        }
        CHECK_MSG(close > n * 9 / 10, "surfaceless and OSMesa agree on only %zu of %zu pixels", close, n);
        ug_image_free(&x);
        ug_image_free(&y);
    }
    /* no GPU here: egl-device fails cleanly (or renders where there is one) */
    snprintf(a, sizeof a, "--seed 13 --width 16 --height 9 --backend egl-device --out '%s/dev.png'", tmp);
    int dev = render(a);
    CHECK(dev == 0 || dev == 1);
}

int main(void)
{
    bin = getenv("UNDERSTORY_BIN");
    if (!bin) {
        fprintf(stderr, "set UNDERSTORY_BIN\n");
        return 1;
    }
    snprintf(tmp, sizeof tmp, "/tmp/ur-cli-XXXXXX");
    if (!mkdtemp(tmp)) return 1;
    char a[512];
    snprintf(a, sizeof a, "--seed 13 --width 320 --height 180 --out '%s/ref.png'", tmp);
    if (render(a) != 0 || load("ref.png", &ref)) {
        fprintf(stderr, "the reference render failed; log in %s/log.txt\n", tmp);
        return 1;
    }
    RUN(test_size);
    RUN(test_sky_and_ground);
    RUN(test_same_bytes);
    RUN(test_trees);
    RUN(test_custom_map);
    RUN(test_textures_option);
    RUN(test_usage_errors);
    RUN(test_backends);
    ug_image_free(&ref);
    int rc = REPORT();
    if (rc == 0) {
        char cmd[128];
        snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmp);
        if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", tmp);
    } else {
        fprintf(stderr, "files and log kept in %s\n", tmp);
    }
    return rc;
}
