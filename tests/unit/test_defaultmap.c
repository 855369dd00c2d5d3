/* test_defaultmap.c - assets/default-map.png is exactly what tools/mkmap.c
 * makes (bytes and pixels), the library embeds that file, and the map has
 * the features docs/default-map.md promises (raised far edges, low ground
 * before the camera corner, foliage patches, tree clusters, rolling relief
 * with boulders). */
#define MKMAP_NO_MAIN
#include "../../tools/mkmap.c"

#include "check.h"
#include "ug.h"

static uint8_t *read_file(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    uint8_t *d = malloc(UG_MAP_MAX_BYTES);
    *n = d ? fread(d, 1, UG_MAP_MAX_BYTES, f) : 0;
    fclose(f);
    return d;
}

static uint8_t *gen_pixels;

static void test_committed_file_is_mkmap_output(void)
{
    size_t n = 0, gn = 0;
    uint8_t *file = read_file(UNDERSTORY_SOURCE_DIR "/assets/default-map.png", &n);
    CHECK(file != NULL);
    uint8_t *png = NULL;
    CHECK(mkmap_encode(gen_pixels, &png, &gn) == 0);
    CHECK_MSG(file && png && n == gn && !memcmp(file, png, n),
              "assets/default-map.png (%zu bytes) differs from mkmap's output (%zu bytes): "
              "rerun build/tools/mkmap assets/default-map.png only if the map is meant to change",
              n, gn);
    ug_image img;
    char err[UG_ERR_SIZE] = "";
    CHECK_MSG(file && ug_png_decode(file, n, &img, err) == UG_OK, "%s", err);
    CHECK(img.width == MKMAP_SIZE && img.height == MKMAP_SIZE);
    CHECK_MSG(img.rgba && !memcmp(img.rgba, gen_pixels, (size_t)MKMAP_SIZE * MKMAP_SIZE * 4),
              "decoded pixels differ from mkmap's");
    ug_image_free(&img);
    size_t en = 0;
    const uint8_t *emb = ug_default_map_png(&en);
    CHECK(emb && file && en == n && !memcmp(emb, file, n));
    free(file);
    free(png);
}

/* Mean of channel c over the world rectangle [x0, x1] x [y0, y1] (metres). */
static double mean(int c, double x0, double y0, double x1, double y1)
{
    double s = 0;
    int k = 0;
    for (int v = 0; v < MKMAP_SIZE; v++)
        for (int u = 0; u < MKMAP_SIZE; u++) {
            double x = (u + 0.5) * 15.0 / MKMAP_SIZE, y = 15.0 - (v + 0.5) * 15.0 / MKMAP_SIZE;
            if (x < x0 || x > x1 || y < y0 || y > y1)
                continue;
            s += gen_pixels[((size_t)v * MKMAP_SIZE + (size_t)u) * 4 + (size_t)c] / 255.0;
            k++;
        }
    return s / k;
}

/* Base height (the default recipe's 2 R^2, metres) of pixel (u, v). */
static double base_h(int u, int v)
{
    double r = gen_pixels[((size_t)v * MKMAP_SIZE + (size_t)u) * 4] / 255.0;
    return 2.0 * r * r;
}

static void test_map_features(void)
{
    /* far edges high, the ground before the camera corner low enough for
     * the reference eye at 2 m, patches and clusters in between */
    CHECK(mean(0, 14.5, 0, 15, 15) > 0.85);
    CHECK(mean(0, 0, 14.5, 15, 15) > 0.85);
    CHECK(mean(0, 0, 0, 2.5, 2.5) < 0.45);
    CHECK(mean(2, 0, 0, 4, 4) == 0.0);
    double g = mean(1, 3, 3, 15, 15), b = mean(2, 3, 3, 15, 15);
    CHECK(g > 0.3 && g < 0.8);
    CHECK(b > 0.02 && b < 0.3);
    for (size_t i = 0; i < (size_t)MKMAP_SIZE * MKMAP_SIZE; i++)
        if (gen_pixels[i * 4 + 3] != 255) {
            CHECK_MSG(0, "alpha is not 255");
            break;
        }
}

/* The middle of the square (2..11 m) rolls: relief at the scale of mounds
 * (means over 1.5 m blocks spread by more than 0.12 m) and within them
 * (heights about their block's mean spread by more than 2 cm), no clipped
 * floor (red never 0: hollows keep sinking), and boulders break through:
 * some slopes past 35 degrees, but few (no terraces or walls). */
static void test_map_rolls(void)
{
    const double px = 15.0 / MKMAP_SIZE;
    const int u0 = (int)(2.0 / px), u1 = (int)(11.0 / px), blk = (int)(1.5 / px);
    double bs = 0, bs2 = 0, fs2 = 0;
    int nb = 0, nf = 0, zero = 0, steep = 0, ns = 0;
    for (int bv = MKMAP_SIZE - u1; bv + blk <= MKMAP_SIZE - u0; bv += blk)
        for (int bu = u0; bu + blk <= u1; bu += blk) {
            double m = 0;
            for (int v = bv; v < bv + blk; v++)
                for (int u = bu; u < bu + blk; u++) m += base_h(u, v);
            m /= (double)(blk * blk);
            bs += m;
            bs2 += m * m;
            nb++;
            for (int v = bv; v < bv + blk; v++)
                for (int u = bu; u < bu + blk; u++) {
                    double d = base_h(u, v) - m;
                    fs2 += d * d;
                    nf++;
                    zero += gen_pixels[((size_t)v * MKMAP_SIZE + (size_t)u) * 4] == 0;
                    if (u + 2 < MKMAP_SIZE && v + 2 < MKMAP_SIZE) {
                        double gx = (base_h(u + 2, v) - base_h(u, v)) / (2 * px);
                        double gy = (base_h(u, v + 2) - base_h(u, v)) / (2 * px);
                        steep += gx * gx + gy * gy > 0.7 * 0.7;
                        ns++;
                    }
                }
        }
    double coarse = sqrt(bs2 / nb - (bs / nb) * (bs / nb)), fine = sqrt(fs2 / nf);
    CHECK_MSG(coarse > 0.12, "mound-scale relief %.3f m", coarse);
    CHECK_MSG(fine > 0.02, "relief within mounds %.3f m", fine);
    CHECK_MSG(zero == 0, "%d pixels at red 0 (a clipped floor)", zero);
    double sh = (double)steep / ns;
    CHECK_MSG(sh > 0.003 && sh < 0.1, "share of slopes past 35 degrees %.4f", sh);
}

int main(void)
{
    gen_pixels = malloc((size_t)MKMAP_SIZE * MKMAP_SIZE * 4);
    mkmap_render(gen_pixels);
    RUN(test_committed_file_is_mkmap_output);
    RUN(test_map_features);
    RUN(test_map_rolls);
    free(gen_pixels);
    return REPORT();
}
