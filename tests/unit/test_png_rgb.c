/* test_png_rgb.c - ug_png_encode_rgb_from_rgba (the render PNG encoder):
 * an RGB PNG (colour type 2, 8 bits), the RGB bytes round-trip exactly with
 * alpha dropped (decoded back as 255), the row stride is honoured, and bad
 * arguments are refused. */
#include <stdint.h>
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
    return REPORT();
}
