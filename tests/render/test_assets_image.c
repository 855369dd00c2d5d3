/* test_assets_image.c - texture files (render/ur_image.h): JPEGs made here
 * with libjpeg's encoder decode to the pixels they were made from (baseline,
 * 4:4:4 and 4:2:0, progressive, greyscale), PNG and JPEG told apart by
 * content, and every limit and damage gives its error: size per side and
 * file size before any pixel buffer, CMYK, too many scans, truncation,
 * extraneous bytes, not an image. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "jpeg_enc.h"
#include "ug.h"
#include "ur_image.h"

/* A smooth test picture (JPEG keeps it within a few levels). */
static unsigned char *picture(int w, int h, int ch)
{
    unsigned char *p = malloc((size_t)w * (size_t)h * (size_t)ch);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            for (int c = 0; c < ch; c++)
                p[((size_t)y * (size_t)w + (size_t)x) * (size_t)ch + (size_t)c] =
                    (unsigned char)(c == 0 ? 40 + x * 160 / w : c == 1 ? 30 + y * 180 / h : 200 - (x + y) * 100 / (w + h));
    return p;
}

/* Largest channel difference between decoded RGBA and the RGB/grey source. */
static int max_diff(const ug_image *img, const unsigned char *src, int ch)
{
    int worst = 0;
    for (int i = 0; i < img->width * img->height; i++)
        for (int c = 0; c < 3; c++) {
            int s = src[(size_t)i * (size_t)ch + (size_t)(ch == 1 ? 0 : c)];
            int d = abs((int)img->rgba[(size_t)i * 4 + (size_t)c] - s);
            if (d > worst) worst = d;
        }
    return worst;
}

static int all_opaque(const ug_image *img)
{
    for (int i = 0; i < img->width * img->height; i++)
        if (img->rgba[(size_t)i * 4 + 3] != 255) return 0;
    return 1;
}

static void test_baseline_rgb(void)
{
    const int w = 70, h = 45;   /* not multiples of the 8 / 16 px blocks */
    unsigned char *src = picture(w, h, 3);
    for (int sub = 0; sub < 2; sub++) {
        jpeg_opts o = {.subsample = sub};
        size_t len;
        unsigned char *j = jpeg_encode(src, w, h, &o, &len);
        CHECK(ur_image_sniff(j, len) == UR_IMAGE_JPEG);
        CHECK_STR(ur_image_content_type(ur_image_sniff(j, len)), "image/jpeg");
        ug_image img;
        char err[UG_ERR_SIZE] = "";
        CHECK_MSG(ur_jpeg_decode(j, len, &img, err) == UG_OK, "%s", err);
        CHECK(img.width == w && img.height == h);
        CHECK(all_opaque(&img));
        int d = max_diff(&img, src, 3);
        CHECK_MSG(d <= (sub ? 12 : 6), "4:%s: max difference %d", sub ? "2:0" : "4:4", d);
        /* by content through ur_image_decode: the same pixels */
        ug_image again;
        CHECK(ur_image_decode(j, len, &again, err) == UG_OK);
        CHECK(again.rgba && !memcmp(again.rgba, img.rgba, (size_t)w * (size_t)h * 4));
        ug_image_free(&again);
        ug_image_free(&img);
        free(j);
    }
    free(src);
}

static void test_progressive_and_grey(void)
{
    const int w = 33, h = 64;
    unsigned char *src = picture(w, h, 3), *grey = picture(w, h, 1);
    jpeg_opts o = {.progressive = 1};
    size_t len;
    unsigned char *j = jpeg_encode(src, w, h, &o, &len);
    ug_image img;
    char err[UG_ERR_SIZE] = "";
    CHECK_MSG(ur_jpeg_decode(j, len, &img, err) == UG_OK, "progressive: %s", err);
    CHECK(img.width == w && img.height == h && max_diff(&img, src, 3) <= 12);
    ug_image_free(&img);
    free(j);
    jpeg_opts g = {.space = JCS_GRAYSCALE};
    j = jpeg_encode(grey, w, h, &g, &len);
    CHECK_MSG(ur_jpeg_decode(j, len, &img, err) == UG_OK, "grey: %s", err);
    CHECK(img.width == w && img.height == h && max_diff(&img, grey, 1) <= 4 && all_opaque(&img));
    for (int i = 0; img.rgba && i < w * h; i++)
        if (img.rgba[i * 4] != img.rgba[i * 4 + 1] || img.rgba[i * 4] != img.rgba[i * 4 + 2]) {
            CHECK_MSG(0, "grey pixel %d is not grey", i);
            break;
        }
    ug_image_free(&img);
    free(j);
    free(src);
    free(grey);
}

/* Offset of the SOFn marker's height field, or 0. */
static size_t sof_dims(const unsigned char *j, size_t len)
{
    for (size_t i = 2; i + 9 < len; i++)
        if (j[i] == 0xff && (j[i + 1] == 0xc0 || j[i + 1] == 0xc1 || j[i + 1] == 0xc2)) return i + 5;
    return 0;
}

static void put16(unsigned char *p, int v)
{
    p[0] = (unsigned char)(v >> 8);
    p[1] = (unsigned char)v;
}

static void test_limits(void)
{
    unsigned char *src = picture(16, 16, 3);
    size_t len;
    unsigned char *j = jpeg_encode(src, 16, 16, NULL, &len);
    size_t at = sof_dims(j, len);
    CHECK(at > 0);
    char err[UG_ERR_SIZE] = "";
    ug_image img;
    /* width 5000 in the frame header: refused from the header */
    put16(j + at + 2, 5000);
    CHECK(ur_jpeg_decode(j, len, &img, err) == UG_ERR_LIMIT && img.rgba == NULL);
    CHECK_MSG(strstr(err, "5000x16") && strstr(err, "4096"), "%s", err);
    put16(j + at + 2, 16);
    put16(j + at, 4097);
    CHECK(ur_image_decode(j, len, &img, err) == UG_ERR_LIMIT && strstr(err, "16x4097"));
    put16(j + at, 0);   /* zero height: libjpeg refuses the header */
    CHECK(ur_jpeg_decode(j, len, &img, err) != UG_OK && err[0]);
    put16(j + at, 16);
    CHECK(ur_jpeg_decode(j, len, &img, err) == UG_OK);
    ug_image_free(&img);
    /* file size */
    size_t big = UR_IMAGE_MAX_BYTES + 1;
    unsigned char *huge = calloc(1, big);
    memcpy(huge, j, len);
    CHECK(ur_jpeg_decode(huge, big, &img, err) == UG_ERR_LIMIT && strstr(err, "bytes"));
    CHECK(ur_image_decode(huge, big, &img, err) == UG_ERR_LIMIT);
    free(huge);
    free(j);
    free(src);
}

static void test_cmyk_refused(void)
{
    unsigned char *px = malloc(16 * 16 * 4);
    memset(px, 100, 16 * 16 * 4);
    jpeg_opts o = {.space = JCS_CMYK};
    size_t len;
    unsigned char *j = jpeg_encode(px, 16, 16, &o, &len);
    ug_image img;
    char err[UG_ERR_SIZE] = "";
    CHECK(ur_jpeg_decode(j, len, &img, err) == UG_ERR_FORMAT && strstr(err, "CMYK") && !img.rgba);
    free(j);
    free(px);
}

/* A valid progressive script of 1 + 63 * 3 = 190 scans (one AC coefficient
 * per scan and component): over UR_JPEG_MAX_SCANS. */
static void test_too_many_scans(void)
{
    static jpeg_scan_info scans[1 + 63 * 3];
    int n = 0;
    scans[n++] = (jpeg_scan_info){3, {0, 1, 2, 0}, 0, 0, 0, 0};
    for (int c = 0; c < 3; c++)
        for (int k = 1; k <= 63; k++) scans[n++] = (jpeg_scan_info){1, {c, 0, 0, 0}, k, k, 0, 0};
    unsigned char *src = picture(16, 16, 3);
    jpeg_opts o = {.scans = scans, .nscans = n, .subsample = 0};
    size_t len;
    unsigned char *j = jpeg_encode(src, 16, 16, &o, &len);
    ug_image img;
    char err[UG_ERR_SIZE] = "";
    CHECK_MSG(ur_jpeg_decode(j, len, &img, err) == UG_ERR_LIMIT && strstr(err, "scans"), "%s", err);
    free(j);
    /* the same image in 64 + 1 scans decodes */
    jpeg_opts fewer = {.scans = scans, .nscans = 1 + 63, .subsample = 0};
    j = jpeg_encode(src, 16, 16, &fewer, &len);
    CHECK_MSG(ur_jpeg_decode(j, len, &img, err) == UG_OK, "%s", err);
    ug_image_free(&img);
    free(j);
    free(src);
}

static void test_damage(void)
{
    const int w = 64, h = 64;
    unsigned char *src = picture(w, h, 3);
    size_t len;
    unsigned char *j = jpeg_encode(src, w, h, NULL, &len);
    ug_image img;
    char err[UG_ERR_SIZE] = "";
    /* truncated in the entropy-coded data: libjpeg would fill grey */
    CHECK(ur_jpeg_decode(j, len * 2 / 3, &img, err) == UG_ERR_CORRUPT && !img.rgba);
    CHECK_MSG(strstr(err, "truncated"), "%s", err);
    /* truncated in the headers */
    CHECK(ur_jpeg_decode(j, 40, &img, err) == UG_ERR_CORRUPT && err[0]);
    CHECK(ur_jpeg_decode(j, 3, &img, err) == UG_ERR_CORRUPT);
    /* junk between two markers (after the APP0 segment): a libjpeg
     * warning, so an error */
    CHECK(j[2] == 0xff && j[3] == 0xe0);
    size_t after = 4 + ((size_t)j[4] << 8 | j[5]);
    unsigned char *x = malloc(len + 3);
    memcpy(x, j, after);
    memcpy(x + after, "abc", 3);
    memcpy(x + after + 3, j + after, len - after);
    CHECK(ur_jpeg_decode(x, len + 3, &img, err) == UG_ERR_CORRUPT);
    CHECK_MSG(strstr(err, "extraneous"), "%s", err);
    /* bytes after EOI are ignored */
    unsigned char *tail = malloc(len + 5);
    memcpy(tail, j, len);
    memcpy(tail + len, "tail!", 5);
    CHECK(ur_jpeg_decode(tail, len + 5, &img, err) == UG_OK);
    ug_image_free(&img);
    free(tail);
    free(x);
    free(j);
    free(src);
}

static void test_sniff(void)
{
    uint8_t rgba[4 * 4 * 4];
    memset(rgba, 90, sizeof rgba);
    uint8_t *png = NULL;
    size_t plen = 0;
    char err[UG_ERR_SIZE] = "";
    CHECK(ug_png_encode_rgba8(rgba, 4, 4, 16, 6, -1, &png, &plen, err) == UG_OK);
    CHECK(ur_image_sniff(png, plen) == UR_IMAGE_PNG);
    CHECK_STR(ur_image_content_type(UR_IMAGE_PNG), "image/png");
    CHECK(ur_image_content_type(UR_IMAGE_UNKNOWN) == NULL);
    ug_image img;
    CHECK(ur_image_decode(png, plen, &img, err) == UG_OK && img.width == 4 && img.rgba[0] == 90);
    ug_image_free(&img);
    /* the JPEG decoder refuses a PNG, and garbage is neither */
    CHECK(ur_jpeg_decode(png, plen, &img, err) == UG_ERR_FORMAT && strstr(err, "not a JPEG"));
    CHECK(ur_image_sniff("v 0 0 0\n", 8) == UR_IMAGE_UNKNOWN);
    CHECK(ur_image_decode("v 0 0 0\n", 8, &img, err) == UG_ERR_FORMAT && strstr(err, "neither"));
    CHECK(ur_image_sniff(NULL, 0) == UR_IMAGE_UNKNOWN && ur_image_sniff("\xff\xd8", 2) == UR_IMAGE_UNKNOWN);
    CHECK(ur_jpeg_decode(NULL, 0, &img, err) == UG_ERR_FORMAT);
    CHECK(ur_jpeg_decode("x", 1, NULL, err) == UG_ERR_INVALID);
    free(png);
}

int main(void)
{
    RUN(test_baseline_rgb);
    RUN(test_progressive_and_grey);
    RUN(test_limits);
    RUN(test_cmyk_refused);
    RUN(test_too_many_scans);
    RUN(test_damage);
    RUN(test_sniff);
    return REPORT();
}
