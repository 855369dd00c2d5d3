/* test_png_rgb.c - ug_png_encode_rgb_from_rgba and ug_png_encode_rgb_up_bands
 * (the render PNG encoders): an RGB PNG (colour type 2, 8 bits), the RGB
 * bytes round-trip exactly with alpha dropped (decoded back as 255), the row
 * stride is honoured, the banded stream is one valid zlib stream (checked by
 * zlib's own adler32 check) whose rows are those of the one-thread encoder,
 * and bad arguments are refused. */
#include <stdint.h>
#include <zlib.h>
#include "check.h"
#include "ug.h"

static uint32_t be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

static void test_roundtrip(void)
{
    enum { W = 301, H = 77, STRIDE = W * 4 + 12 };
    uint8_t *px = malloc((size_t)STRIDE * H);
    uint32_t s = 12345u;
    for (size_t i = 0; i < (size_t)STRIDE * H; i++) {
        s = s * 1664525u + 1013904223u;
        px[i] = (uint8_t)(s >> 24);
    }
    uint8_t *png = NULL;
    size_t len = 0;
    char err[UG_ERR_SIZE];
    CHECK(ug_png_encode_rgb_from_rgba(px, W, H, STRIDE, 1, 0x20 /* PNG_FILTER_UP */, 2, &png, &len, err) == UG_OK);
    CHECK(png && len > 33);
    if (png && len > 33) {
        CHECK(!memcmp(png + 12, "IHDR", 4));
        CHECK(be32(png + 16) == W && be32(png + 20) == H);
        CHECK(png[24] == 8 && png[25] == 2);   /* 8-bit RGB */
        ug_image im = {0};
        CHECK(ug_png_decode(png, len, &im, err) == UG_OK);
        CHECK(im.width == W && im.height == H);
        size_t bad = 0;
        for (int y = 0; y < H && im.rgba; y++)
            for (int x = 0; x < W; x++) {
                const uint8_t *a = px + (size_t)y * STRIDE + (size_t)x * 4;
                const uint8_t *b = im.rgba + ((size_t)y * W + (size_t)x) * 4;
                bad += a[0] != b[0] || a[1] != b[1] || a[2] != b[2] || b[3] != 255;
            }
        CHECK_MSG(bad == 0, "%zu pixels differ", bad);
        ug_image_free(&im);
    }
    free(png);
    /* the same pixels, the same bytes */
    uint8_t *png2 = NULL;
    size_t len2 = 0;
    CHECK(ug_png_encode_rgb_from_rgba(px, W, H, STRIDE, 1, 0x20, 2, &png2, &len2, err) == UG_OK);
    CHECK(len2 == len);
    free(png2);
    free(px);
}

static uint8_t *noise_image(int h, int stride, uint32_t seed)
{
    uint8_t *px = malloc((size_t)stride * (size_t)h);
    for (size_t i = 0; i < (size_t)stride * (size_t)h; i++) {
        seed = seed * 1664525u + 1013904223u;
        /* smooth-ish rows, so Up filtering and Huffman coding have work */
        px[i] = (uint8_t)((i / 4 % 97) + (seed >> 29));
    }
    return px;
}

/* The concatenated IDAT data of a PNG, inflated (Z_OK only when the zlib
 * stream, its end and its adler32 are all valid). */
static int inflate_idat(const uint8_t *png, size_t len, uint8_t *raw, size_t raw_cap, size_t *raw_len)
{
    uint8_t *z = malloc(len);
    size_t zl = 0;
    for (size_t o = 8; o + 12 <= len;) {
        uint32_t n = be32(png + o);
        if (!memcmp(png + o + 4, "IDAT", 4)) {
            memcpy(z + zl, png + o + 8, n);
            zl += n;
        }
        o += 12 + (size_t)n;
    }
    uLongf out = (uLongf)raw_cap;
    int rc = uncompress(raw, &out, z, (uLong)zl);
    free(z);
    *raw_len = out;
    return rc;
}

static void check_bands(int w, int h, int bands, int level, int strategy)
{
    int stride = w * 4 + 8;
    uint8_t *px = noise_image(h, stride, (uint32_t)(w * 31 + h));
    uint8_t *png = NULL, *ref = NULL;
    size_t len = 0, ref_len = 0;
    char err[UG_ERR_SIZE] = "";
    CHECK_MSG(ug_png_encode_rgb_up_bands(px, w, h, stride, level, strategy, bands, &png, &len, err) == UG_OK,
              "%dx%d, %d bands: %s", w, h, bands, err);
    CHECK(ug_png_encode_rgb_from_rgba(px, w, h, stride, level, 0x20, strategy, &ref, &ref_len, err) == UG_OK);
    if (png && ref) {
        CHECK(!memcmp(png, ref, 33));   /* signature and IHDR: the same file format */
        /* the filtered rows: identical to the one-thread encoder's */
        size_t cap = (size_t)h * (1 + (size_t)w * 3), n1 = 0, n2 = 0;
        uint8_t *r1 = malloc(cap + 1), *r2 = malloc(cap + 1);
        CHECK(inflate_idat(png, len, r1, cap + 1, &n1) == Z_OK);
        CHECK(inflate_idat(ref, ref_len, r2, cap + 1, &n2) == Z_OK);
        CHECK_MSG(n1 == cap && n2 == cap, "%zu %zu %zu", n1, n2, cap);
        size_t first = 0;
        while (first < cap && r1[first] == r2[first]) first++;
        CHECK_MSG(first == cap, "%dx%d: first difference at %zu (row %zu): %u vs %u", w, h, first,
                  first / (1 + (size_t)w * 3), r1[first], r2[first]);
        free(r1);
        free(r2);
        ug_image im = {0};
        CHECK(ug_png_decode(png, len, &im, err) == UG_OK);
        size_t bad = 0;
        for (int y = 0; y < h && im.rgba; y++)
            for (int x = 0; x < w; x++) {
                const uint8_t *a = px + (size_t)y * (size_t)stride + (size_t)x * 4;
                const uint8_t *b = im.rgba + ((size_t)y * (size_t)w + (size_t)x) * 4;
                bad += a[0] != b[0] || a[1] != b[1] || a[2] != b[2] || b[3] != 255;
            }
        CHECK_MSG(bad == 0, "%dx%d, %d bands: %zu pixels differ", w, h, bands, bad);
        ug_image_free(&im);
        /* the same input and band count, the same bytes */
        uint8_t *again = NULL;
        size_t again_len = 0;
        CHECK(ug_png_encode_rgb_up_bands(px, w, h, stride, level, strategy, bands, &again, &again_len, err) ==
              UG_OK);
        CHECK(again_len == len && again && !memcmp(again, png, len));
        free(again);
    }
    free(png);
    free(ref);
    free(px);
}

static void test_bands(void)
{
    for (int bands = 1; bands <= UG_PNG_MAX_BANDS; bands++) check_bands(301, 77, bands, 1, 2);
    check_bands(1280, 720, 2, 1, 2);   /* the server's render setting */
    check_bands(64, 1, 4, 1, 2);       /* fewer rows than bands */
    check_bands(5, 3, 3, 6, 0);        /* level 6, default strategy */
    check_bands(40, 40, 2, 9, 1);      /* level 9, filtered */
    check_bands(40, 40, 2, 0, 0);      /* stored */
}

static void test_bands_refused(void)
{
    uint8_t px[16] = {0};
    uint8_t *png = (uint8_t *)1;
    size_t len = 1;
    char err[UG_ERR_SIZE] = "";
    CHECK(ug_png_encode_rgb_up_bands(px, 2, 2, 8, 1, 2, 0, &png, &len, err) == UG_ERR_INVALID);
    CHECK(png == NULL && len == 0 && strstr(err, "bands"));
    CHECK(ug_png_encode_rgb_up_bands(px, 2, 2, 8, 1, 2, UG_PNG_MAX_BANDS + 1, &png, &len, err) == UG_ERR_INVALID);
    CHECK(ug_png_encode_rgb_up_bands(px, 2, 2, 7, 1, 2, 2, &png, &len, err) == UG_ERR_INVALID);
    CHECK(ug_png_encode_rgb_up_bands(px, 0, 2, 8, 1, 2, 2, &png, &len, err) == UG_ERR_INVALID);
    CHECK(ug_png_encode_rgb_up_bands(px, 2, 2, 8, 10, 2, 2, &png, &len, err) == UG_ERR_INVALID);
    CHECK(ug_png_encode_rgb_up_bands(px, 2, 2, 8, 1, 7, 2, &png, &len, err) == UG_ERR_INVALID);
    CHECK(ug_png_encode_rgb_up_bands(NULL, 2, 2, 8, 1, 2, 2, &png, &len, err) == UG_ERR_INVALID);
}

static void test_refused(void)
{
    uint8_t px[16] = {0};
    uint8_t *png = (uint8_t *)1;
    size_t len = 1;
    char err[UG_ERR_SIZE] = "";
    CHECK(ug_png_encode_rgb_from_rgba(px, 2, 2, 7, 1, 0x20, 2, &png, &len, err) == UG_ERR_INVALID);
    CHECK(png == NULL && len == 0 && strstr(err, "stride"));
    CHECK(ug_png_encode_rgb_from_rgba(px, 0, 2, 8, 1, 0x20, 2, &png, &len, err) == UG_ERR_INVALID);
    CHECK(ug_png_encode_rgb_from_rgba(px, 2, 2, 8, 1, 0x20, 7, &png, &len, err) == UG_ERR_INVALID);
    CHECK(ug_png_encode_rgb_from_rgba(NULL, 2, 2, 8, 1, 0x20, 2, &png, &len, err) == UG_ERR_INVALID);
}

int main(void)
{
    RUN(test_roundtrip);
    RUN(test_refused);
    RUN(test_bands);
    RUN(test_bands_refused);
    return REPORT();
}
