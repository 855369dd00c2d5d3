/*
 * asset_tool - test helper of the asset-pack tests (tests/http/assets.sh,
 * tests/web, tests/viewer, tests/hostile): makes the textures the tests
 * upload, and checks what a pack did to a render.
 *
 *   asset_tool png W H R G B A FILE        a solid RGBA PNG
 *   asset_tool leaf W H FILE [SEED]        leaves on transparency (an alpha mask,
 *                                          about half transparent), deterministic
 *   asset_tool jpeg W H SEED FILE          a mottled baseline JPEG (libjpeg, quality 90)
 *   asset_tool bark BUILTIN RED BLUE [RED2 BLUE2]
 *       the renders (PNG) of one scene and camera with the built-in assets,
 *       with a pure red and a pure blue bark (RED, BLUE) and, optionally,
 *       with a red and a blue bark on another tree model (RED2, BLUE2):
 *       the bark mask M1 = the pixels where RED and BLUE differ (the trunks)
 *       must be at least 0.2 % of the picture and mostly pure red in RED
 *       (g = b = 0), and RED must be BUILTIN byte for byte outside M1 (a
 *       red bark turns the trunks red and nothing else); with the model:
 *       M2 (RED2 vs BLUE2) the same, RED2 equal to BUILTIN outside M1 and
 *       M2 (only the trunks moved), and M2 not M1 (the model changed the
 *       trunks' shape: at least 20 % of M1 or M2 in one mask only).
 * Prints figures; exits 0 when every check passes, 1 when one fails, 2 on
 * bad usage or unreadable files.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../render/jpeg_enc.h"
#include "ug.h"

static int write_file(const char *path, const void *data, size_t len)
{
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(data, 1, len, f) != len || fclose(f)) {
        fprintf(stderr, "asset_tool: cannot write %s\n", path);
        return 2;
    }
    return 0;
}

static int write_png(const char *path, const uint8_t *rgba, int w, int h)
{
    uint8_t *png = NULL;
    size_t len = 0;
    char err[UG_ERR_SIZE];
    if (ug_png_encode_rgba8(rgba, w, h, w * 4, 6, -1, &png, &len, err) != UG_OK) {
        fprintf(stderr, "asset_tool: %s\n", err);
        return 2;
    }
    int rc = write_file(path, png, len);
    free(png);
    return rc;
}

static uint32_t hash(uint32_t x)
{
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    return x;
}

static int dims(const char *a, const char *b, int *w, int *h)
{
    *w = atoi(a);
    *h = atoi(b);
    return *w >= 1 && *h >= 1 && *w <= 8192 && *h <= 8192 ? 0 : -1;   /* over 4096: a file to refuse */
}

static int cmd_png(char **av)
{
    int w, h;
    if (dims(av[0], av[1], &w, &h)) return 2;
    uint8_t *px = malloc((size_t)w * (size_t)h * 4);
    if (!px) return 2;
    for (size_t i = 0; i < (size_t)w * (size_t)h; i++)
        for (int c = 0; c < 4; c++) px[i * 4 + (size_t)c] = (uint8_t)atoi(av[2 + c]);
    int rc = write_png(av[6], px, w, h);
    free(px);
    return rc;
}

/* Elliptic leaves on a grid, each rotated by a hash, green with some
 * yellow; transparent texels carry the mean leaf colour (as the built-in
 * leaf textures do, so mips do not darken the edges). */
static int cmd_leaf(char **av, uint32_t seed)
{
    int w, h;
    if (dims(av[0], av[1], &w, &h)) return 2;
    uint8_t *px = malloc((size_t)w * (size_t)h * 4);
    if (!px) return 2;
    int cells = 4;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            float u = (float)x / (float)w * (float)cells, v = (float)y / (float)h * (float)cells;
            int cx = (int)u, cy = (int)v;
            uint32_t hh = hash((uint32_t)(cx * 31 + cy * 977 + 5) ^ seed);
            float fx = u - (float)cx - 0.5f, fy = v - (float)cy - 0.5f;
            float a = (float)(hh & 1023) / 1023.0f * 3.14159f, ca = cosf(a), sa = sinf(a);
            float rx = fx * ca + fy * sa, ry = -fx * sa + fy * ca;
            float d = rx * rx / (0.42f * 0.42f) + ry * ry / (0.22f * 0.22f);
            uint8_t *p = px + ((size_t)y * (size_t)w + (size_t)x) * 4;
            int yellow = (hh >> 10) % 5 == 0;
            p[0] = (uint8_t)(yellow ? 150 : 60);
            p[1] = (uint8_t)(yellow ? 140 : 120);
            p[2] = 40;
            p[3] = d < 1.0f ? 255 : 0;
        }
    int rc = write_png(av[2], px, w, h);
    free(px);
    return rc;
}

static int cmd_jpeg(char **av)
{
    int w, h;
    if (dims(av[0], av[1], &w, &h)) return 2;
    uint32_t seed = (uint32_t)strtoul(av[2], NULL, 10);
    uint8_t *px = malloc((size_t)w * (size_t)h * 3);
    if (!px) return 2;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            uint32_t n = hash(seed ^ hash((uint32_t)(x / 4) * 7919u + (uint32_t)(y / 4) * 104729u));
            int k = (int)(n & 63) - 32;
            uint8_t *p = px + ((size_t)y * (size_t)w + (size_t)x) * 3;
            p[0] = (uint8_t)(110 + k);
            p[1] = (uint8_t)(150 + k);
            p[2] = (uint8_t)(60 + k / 2);
        }
    size_t len = 0;
    jpeg_opts o = {.quality = 90, .subsample = 1};
    unsigned char *jpg = jpeg_encode(px, w, h, &o, &len);
    free(px);
    if (!jpg) return 2;
    int rc = write_file(av[3], jpg, len);
    free(jpg);
    return rc;
}

static int load(const char *path, ug_image *img)
{
    char err[UG_ERR_SIZE];
    if (ug_png_load(path, img, err) != UG_OK) {
        fprintf(stderr, "asset_tool: %s: %s\n", path, err);
        return -1;
    }
    return 0;
}

static int same_px(const ug_image *a, const ug_image *b, size_t i)
{
    return !memcmp(a->rgba + i * 4, b->rgba + i * 4, 3);
}

static int pure_red(const ug_image *a, size_t i)
{
    const uint8_t *p = a->rgba + i * 4;
    return p[0] > 0 && p[1] == 0 && p[2] == 0;
}

static int fails;
static void check(int ok, const char *what)
{
    printf("%s %s\n", ok ? "ok  " : "FAIL", what);
    fails += !ok;
}

static int cmd_bark(int n, char **av)
{
    ug_image im[5];
    memset(im, 0, sizeof im);
    for (int i = 0; i < n; i++)
        if (load(av[i], &im[i])) return 2;
    for (int i = 1; i < n; i++)
        if (im[i].width != im[0].width || im[i].height != im[0].height) {
            fprintf(stderr, "asset_tool: %s is not the size of %s\n", av[i], av[0]);
            return 2;
        }
    const ug_image *B = &im[0], *R = &im[1], *U = &im[2];
    size_t np = (size_t)B->width * (size_t)B->height;
    size_t m1 = 0, red1 = 0, out1 = 0, m2 = 0, red2 = 0, out2 = 0, only = 0, both = 0;
    for (size_t i = 0; i < np; i++) {
        int in1 = !same_px(R, U, i);
        m1 += (size_t)in1;
        red1 += (size_t)(in1 && pure_red(R, i));
        out1 += (size_t)(!in1 && !same_px(R, B, i));
        if (n == 5) {
            int in2 = !same_px(&im[3], &im[4], i);
            m2 += (size_t)in2;
            red2 += (size_t)(in2 && pure_red(&im[3], i));
            out2 += (size_t)(!in1 && !in2 && !same_px(&im[3], B, i));
            only += (size_t)(in1 != in2);
            both += (size_t)(in1 || in2);
        }
    }
    printf("bark mask %zu px of %zu (%.2f %%), pure red %zu (%.1f %%), changed outside it %zu\n", m1, np,
           100.0 * (double)m1 / (double)np, red1, m1 ? 100.0 * (double)red1 / (double)m1 : 0.0, out1);
    check(m1 * 500 >= np, "the trunks cover at least 0.2 % of the picture");
    check(red1 * 2 > m1, "most trunk pixels are pure red with the red bark");
    check(out1 == 0, "the red bark changed nothing outside the trunks (byte for byte)");
    if (n == 5) {
        printf("model: bark mask %zu px, pure red %zu (%.1f %%), changed outside both masks %zu, "
               "in one mask only %zu of %zu\n", m2, red2, m2 ? 100.0 * (double)red2 / (double)m2 : 0.0, out2,
               only, both);
        check(m2 * 500 >= np, "the model's trunks cover at least 0.2 % of the picture");
        check(red2 * 2 > m2, "most of the model's trunk pixels are pure red");
        check(out2 == 0, "the model changed nothing but the trunks (byte for byte elsewhere)");
        check(only * 5 >= both, "the model changed the trunks' shape");
    }
    for (int i = 0; i < n; i++) ug_image_free(&im[i]);
    return fails ? 1 : 0;
}

int main(int argc, char **argv)
{
    if (argc >= 9 && !strcmp(argv[1], "png")) return cmd_png(argv + 2);
    if (argc >= 5 && !strcmp(argv[1], "leaf"))
        return cmd_leaf(argv + 2, argc >= 6 ? (uint32_t)strtoul(argv[5], NULL, 10) : 0u);
    if (argc >= 6 && !strcmp(argv[1], "jpeg")) return cmd_jpeg(argv + 2);
    if ((argc == 5 || argc == 7) && !strcmp(argv[1], "bark")) return cmd_bark(argc - 2, argv + 2);
    fprintf(stderr, "usage: asset_tool png W H R G B A FILE | leaf W H FILE [SEED] | jpeg W H SEED FILE |\n"
                    "       bark BUILTIN RED BLUE [RED2 BLUE2]\n");
    return 2;
}
