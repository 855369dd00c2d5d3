/* test_png.c - PNG decoding of every colour type / bit depth, rejection of
 * bad input, and the encoders. Test images are made here with libpng's writer
 * (and by hand with zlib for malformed streams). */
#include <png.h>
#include <stdint.h>
#include <zlib.h>

#include "check.h"
#include "ug.h"

#define W 7
#define H 5

/* ------------------------------------------------------------ helpers */

typedef struct buf {
    uint8_t *d;
    size_t n, cap;
} buf;

static void buf_put(buf *b, const void *p, size_t n)
{
    if (b->n + n > b->cap) {
        size_t cap = b->cap ? b->cap : 256;
        while (cap < b->n + n)
            cap *= 2;
        b->d = realloc(b->d, cap);
        b->cap = cap;
    }
    memcpy(b->d + b->n, p, n);
    b->n += n;
}

static void put32(buf *b, uint32_t v)
{
    uint8_t p[4] = {(uint8_t)(v >> 24), (uint8_t)(v >> 16), (uint8_t)(v >> 8), (uint8_t)v};
    buf_put(b, p, 4);
}

static void put_chunk(buf *b, const char *type, const void *data, size_t n)
{
    put32(b, (uint32_t)n);
    size_t at = b->n;
    buf_put(b, type, 4);
    if (n)
        buf_put(b, data, n);
    uLong crc = crc32(0L, b->d + at, (uInt)(n + 4));
    put32(b, (uint32_t)crc);
}

static void write_cb(png_structp png, png_bytep data, png_size_t n)
{
    buf_put(png_get_io_ptr(png), data, n);
}

static void flush_cb(png_structp png)
{
    (void)png;
}

/* Sample value of channel c at (x, y) for bit depth d. */
static unsigned sample(int x, int y, int c, int d)
{
    if (d == 16)
        return (unsigned)(x * 4099 + y * 771 + c * 12345 + x * y * 97) & 0xffffu;
    unsigned n = 1u << d;
    return (unsigned)(x * 7 + y * 13 + c * 5 + x * y) % n;
}

static uint8_t to8(unsigned v, int d)
{
    if (d == 16)
        return (uint8_t)((v * 255u + 32767u) / 65535u);
    return (uint8_t)(v * 255u / ((1u << d) - 1u));
}

#define NPAL 16
static void palette_rgb(int i, uint8_t rgb[3])
{
    rgb[0] = (uint8_t)(i * 17);
    rgb[1] = (uint8_t)(255 - i * 9);
    rgb[2] = (uint8_t)((i * 31) & 0xff);
}

/* Make a PNG of W x H with libpng's writer. trns: add a tRNS chunk (palette:
 * alphas for the first entries; gray/RGB: the colour of pixel (0, 0)). */
static buf make_png(int color_type, int d, int interlace, int trns)
{
    buf b = {0};
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(png);
    if (setjmp(png_jmpbuf(png))) {
        fprintf(stderr, "make_png failed\n");
        exit(1);
    }
    png_set_write_fn(png, &b, write_cb, flush_cb);
    png_set_IHDR(png, info, W, H, d, color_type,
                 interlace ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_BASE,
                 PNG_FILTER_TYPE_BASE);
    int npal = 1 << (d < 4 ? d : 4);
    if (color_type == PNG_COLOR_TYPE_PALETTE) {
        png_color pal[NPAL];
        for (int i = 0; i < npal; i++) {
            uint8_t rgb[3];
            palette_rgb(i, rgb);
            pal[i] = (png_color){rgb[0], rgb[1], rgb[2]};
        }
        png_set_PLTE(png, info, pal, npal);
        if (trns) {
            png_byte a[NPAL];
            for (int i = 0; i < npal; i++)
                a[i] = (png_byte)(i * 40 + 3);
            png_set_tRNS(png, info, a, npal > 2 ? npal / 2 + 1 : 1, NULL);
        }
    } else if (trns) {
        png_color_16 t = {0};
        t.gray = (png_uint_16)sample(0, 0, 0, d);
        t.red = (png_uint_16)sample(0, 0, 0, d);
        t.green = (png_uint_16)sample(0, 0, 1, d);
        t.blue = (png_uint_16)sample(0, 0, 2, d);
        png_set_tRNS(png, info, NULL, 0, &t);
    }
    png_write_info(png, info);
    int ch = png_get_channels(png, info);
    size_t rowbytes = png_get_rowbytes(png, info);
    uint8_t *img = calloc(rowbytes * H, 1);
    png_bytep rows[H];
    for (int y = 0; y < H; y++) {
        uint8_t *row = img + rowbytes * (size_t)y;
        rows[y] = row;
        for (int x = 0; x < W; x++) {
            for (int c = 0; c < ch; c++) {
                unsigned v = sample(x, y, c, d);
                if (color_type == PNG_COLOR_TYPE_PALETTE)
                    v %= (unsigned)npal;
                if (d == 16) {
                    row[(x * ch + c) * 2] = (uint8_t)(v >> 8);
                    row[(x * ch + c) * 2 + 1] = (uint8_t)v;
                } else if (d == 8) {
                    row[x * ch + c] = (uint8_t)v;
                } else {
                    int per = 8 / d, bit = (x % per) * d;
                    row[x / per] |= (uint8_t)(v << (8 - d - bit));
                }
            }
        }
    }
    png_write_image(png, rows);
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    free(img);
    return b;
}

/* The RGBA8 the decoder must produce for make_png(...)'s pixel (x, y). */
static void expected(int color_type, int d, int trns, int x, int y, uint8_t out[4])
{
    int npal = 1 << (d < 4 ? d : 4);
    switch (color_type) {
    case PNG_COLOR_TYPE_GRAY: {
        unsigned v = sample(x, y, 0, d);
        out[0] = out[1] = out[2] = to8(v, d);
        out[3] = (trns && v == sample(0, 0, 0, d)) ? 0 : 255;
        break;
    }
    case PNG_COLOR_TYPE_GRAY_ALPHA:
        out[0] = out[1] = out[2] = to8(sample(x, y, 0, d), d);
        out[3] = to8(sample(x, y, 1, d), d);
        break;
    case PNG_COLOR_TYPE_RGB: {
        int same = 1;
        for (int c = 0; c < 3; c++) {
            out[c] = to8(sample(x, y, c, d), d);
            same &= sample(x, y, c, d) == sample(0, 0, c, d);
        }
        out[3] = (trns && same) ? 0 : 255;
        break;
    }
    case PNG_COLOR_TYPE_RGB_ALPHA:
        for (int c = 0; c < 4; c++)
            out[c] = to8(sample(x, y, c, d), d);
        break;
    case PNG_COLOR_TYPE_PALETTE: {
        int i = (int)(sample(x, y, 0, d) % (unsigned)npal);
        palette_rgb(i, out);
        int ntrans = npal > 2 ? npal / 2 + 1 : 1;
        out[3] = (trns && i < ntrans) ? (uint8_t)(i * 40 + 3) : 255;
        break;
    }
    }
}

static int check_decode(int color_type, int d, int interlace, int trns)
{
    buf b = make_png(color_type, d, interlace, trns);
    ug_image img;
    char err[UG_ERR_SIZE] = "";
    ug_status s = ug_png_decode(b.d, b.n, &img, err);
    int bad = 0;
    if (s != UG_OK || img.width != W || img.height != H) {
        fprintf(stderr, "type %d depth %d interlace %d trns %d: status %d (%s)\n", color_type, d,
                interlace, trns, s, err);
        free(b.d);
        return 1;
    }
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            uint8_t e[4] = {0, 0, 0, 0};
            expected(color_type, d, trns, x, y, e);
            const uint8_t *p = img.rgba + ((size_t)y * W + (size_t)x) * 4;
            if (memcmp(p, e, 4) != 0 && !bad++)
                fprintf(stderr,
                        "type %d depth %d interlace %d trns %d: pixel (%d,%d) = %u %u %u %u, "
                        "expected %u %u %u %u\n",
                        color_type, d, interlace, trns, x, y, p[0], p[1], p[2], p[3], e[0], e[1],
                        e[2], e[3]);
        }
    ug_image_free(&img);
    CHECK(img.rgba == NULL && img.width == 0);
    free(b.d);
    return bad;
}

/* ------------------------------------------------------------ decoding */

static void test_every_colour_type_and_depth(void)
{
    static const int gray[] = {1, 2, 4, 8, 16}, pal[] = {1, 2, 4, 8}, deep[] = {8, 16};
    for (int il = 0; il < 2; il++) {
        for (size_t i = 0; i < 5; i++) {
            CHECK(check_decode(PNG_COLOR_TYPE_GRAY, gray[i], il, 0) == 0);
            CHECK(check_decode(PNG_COLOR_TYPE_GRAY, gray[i], il, 1) == 0);
        }
        for (size_t i = 0; i < 4; i++) {
            CHECK(check_decode(PNG_COLOR_TYPE_PALETTE, pal[i], il, 0) == 0);
            CHECK(check_decode(PNG_COLOR_TYPE_PALETTE, pal[i], il, 1) == 0);
        }
        for (size_t i = 0; i < 2; i++) {
            CHECK(check_decode(PNG_COLOR_TYPE_GRAY_ALPHA, deep[i], il, 0) == 0);
            CHECK(check_decode(PNG_COLOR_TYPE_RGB, deep[i], il, 0) == 0);
            CHECK(check_decode(PNG_COLOR_TYPE_RGB, deep[i], il, 1) == 0);
            CHECK(check_decode(PNG_COLOR_TYPE_RGB_ALPHA, deep[i], il, 0) == 0);
        }
    }
}

/* A valid 64x64 RGBA PNG made by our own encoder. */
static buf valid_png(void)
{
    uint8_t px[64 * 64 * 4];
    for (size_t i = 0; i < sizeof px; i++)
        px[i] = (uint8_t)(i * 7 + (i >> 8));
    buf b = {0};
    uint8_t *out = NULL;
    size_t n = 0;
    if (ug_png_encode_rgba8(px, 64, 64, 64 * 4, 6, -1, &out, &n, NULL) != UG_OK)
        exit(1);
    b.d = out;
    b.n = b.cap = n;
    return b;
}

static ug_status decode_status(const void *d, size_t n, char *err)
{
    ug_image img;
    memset(&img, 0xab, sizeof img);
    ug_status s = ug_png_decode(d, n, &img, err);
    if (s != UG_OK)
        CHECK(img.rgba == NULL && img.width == 0 && img.height == 0);
    ug_image_free(&img);
    return s;
}

static void test_not_a_png(void)
{
    char err[UG_ERR_SIZE];
    CHECK(decode_status("", 0, err) == UG_ERR_FORMAT);
    CHECK(decode_status("hello, world, this is text", 26, err) == UG_ERR_FORMAT);
    CHECK(strstr(err, "not a PNG") != NULL);
    static const uint8_t jpeg[] = {0xff, 0xd8, 0xff, 0xe0, 0, 16, 'J', 'F', 'I', 'F', 0, 1};
    CHECK(decode_status(jpeg, sizeof jpeg, err) == UG_ERR_FORMAT);
    ug_image img;
    CHECK(ug_png_decode(NULL, 5, &img, err) == UG_ERR_INVALID);
    CHECK(ug_png_decode("x", 1, NULL, err) == UG_ERR_INVALID);
}

static void test_truncated(void)
{
    buf b = valid_png();
    char err[UG_ERR_SIZE];
    CHECK(decode_status(b.d, b.n, err) == UG_OK);
    size_t cuts[] = {4, 8, 12, 20, 30, 33, 37, 41, 60, b.n / 2, b.n - 20, b.n - 12, b.n - 4,
                     b.n - 1};
    for (size_t i = 0; i < sizeof cuts / sizeof cuts[0]; i++) {
        ug_status s = decode_status(b.d, cuts[i], err);
        CHECK_MSG(s != UG_OK, "cut at %zu of %zu decoded", cuts[i], b.n);
        if (cuts[i] >= 8)
            CHECK_MSG(s == UG_ERR_CORRUPT, "cut at %zu: status %d (%s)", cuts[i], s, err);
    }
    free(b.d);
}

/* Offset of the first chunk of this type, or 0. */
static size_t find_chunk(const buf *b, const char *type)
{
    size_t at = 8;
    while (at + 12 <= b->n) {
        uint32_t len = (uint32_t)b->d[at] << 24 | (uint32_t)b->d[at + 1] << 16 |
                       (uint32_t)b->d[at + 2] << 8 | b->d[at + 3];
        if (!memcmp(b->d + at + 4, type, 4))
            return at;
        at += 12 + len;
    }
    return 0;
}

static void test_corrupt_crc(void)
{
    char err[UG_ERR_SIZE];
    buf b = valid_png();
    b.d[29] ^= 0x01; /* IHDR CRC */
    CHECK(decode_status(b.d, b.n, err) == UG_ERR_CORRUPT);
    CHECK_MSG(strstr(err, "CRC") != NULL, "%s", err);
    b.d[29] ^= 0x01;
    b.d[25] ^= 0x01; /* an IHDR data byte: bit depth 8 -> 9, CRC now wrong */
    CHECK(decode_status(b.d, b.n, err) == UG_ERR_CORRUPT);
    b.d[25] ^= 0x01;
    size_t idat = find_chunk(&b, "IDAT");
    CHECK(idat > 0);
    b.d[idat + 8 + 10] ^= 0x40; /* IDAT payload: CRC now wrong */
    CHECK(decode_status(b.d, b.n, err) == UG_ERR_CORRUPT);
    CHECK_MSG(strstr(err, "CRC error in the IDAT chunk") != NULL, "%s", err);
    b.d[idat + 8 + 10] ^= 0x40;
    size_t iend = find_chunk(&b, "IEND");
    b.d[iend + 8] ^= 0x01; /* IEND CRC */
    CHECK(decode_status(b.d, b.n, err) == UG_ERR_CORRUPT);
    free(b.d);
}

/* Build a PNG by hand: IHDR (w, h, depth, type), optional extra chunk before
 * IDAT, IDAT = deflate(raw), IEND. */
static buf hand_png(uint32_t w, uint32_t h, int depth, int type, const uint8_t *raw, size_t rawn,
                    const char *extra_type, const void *extra, size_t extran)
{
    buf b = {0};
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    buf_put(&b, sig, 8);
    uint8_t ihdr[13] = {(uint8_t)(w >> 24), (uint8_t)(w >> 16), (uint8_t)(w >> 8), (uint8_t)w,
                        (uint8_t)(h >> 24), (uint8_t)(h >> 16), (uint8_t)(h >> 8), (uint8_t)h,
                        (uint8_t)depth,     (uint8_t)type,      0,                 0,
                        0};
    put_chunk(&b, "IHDR", ihdr, 13);
    if (extra_type)
        put_chunk(&b, extra_type, extra, extran);
    uLongf zn = compressBound((uLong)rawn);
    uint8_t *z = malloc(zn);
    compress2(z, &zn, raw, (uLong)rawn, 9);
    put_chunk(&b, "IDAT", z, zn);
    free(z);
    put_chunk(&b, "IEND", NULL, 0);
    return b;
}

static void test_dimensions(void)
{
    char err[UG_ERR_SIZE];
    uint8_t raw[5 * 4] = {0}; /* 4 rows of filter byte + 4 gray pixels */
    buf ok = hand_png(4, 4, 8, 0, raw, sizeof raw, NULL, NULL, 0);
    CHECK(decode_status(ok.d, ok.n, err) == UG_OK);
    free(ok.d);
    buf z = hand_png(0, 4, 8, 0, raw, sizeof raw, NULL, NULL, 0);
    CHECK(decode_status(z.d, z.n, err) == UG_ERR_CORRUPT);
    CHECK_MSG(strstr(err, "zero") != NULL, "%s", err);
    free(z.d);
    buf z2 = hand_png(4, 0, 8, 0, raw, sizeof raw, NULL, NULL, 0);
    CHECK(decode_status(z2.d, z2.n, err) == UG_ERR_CORRUPT);
    free(z2.d);
    buf big = hand_png(UG_MAP_MAX_DIM + 1, 4, 8, 0, raw, sizeof raw, NULL, NULL, 0);
    CHECK(decode_status(big.d, big.n, err) == UG_ERR_LIMIT);
    CHECK_MSG(strstr(err, "4097x4") && strstr(err, "4096x4096"), "%s", err);
    free(big.d);
    buf huge = hand_png(0x7fffffffu, 0x7fffffffu, 8, 6, raw, sizeof raw, NULL, NULL, 0);
    CHECK(decode_status(huge.d, huge.n, err) == UG_ERR_LIMIT);
    free(huge.d);
    buf bad = hand_png(4, 4, 3, 0, raw, sizeof raw, NULL, NULL, 0); /* depth 3 */
    CHECK(decode_status(bad.d, bad.n, err) == UG_ERR_CORRUPT);
    free(bad.d);
}

static void test_idat_length(void)
{
    char err[UG_ERR_SIZE];
    uint8_t raw[9 * 8 * 2] = {0}; /* 8 rows of 1 + 8 gray bytes, then as much again */
    for (size_t i = 0; i < sizeof raw; i++)
        raw[i] = (i % 9) ? (uint8_t)i : 0;
    buf ok = hand_png(8, 8, 8, 0, raw, 72, NULL, NULL, 0);
    CHECK(decode_status(ok.d, ok.n, err) == UG_OK);
    free(ok.d);
    buf shortb = hand_png(8, 8, 8, 0, raw, 40, NULL, NULL, 0);
    CHECK(decode_status(shortb.d, shortb.n, err) == UG_ERR_CORRUPT);
    free(shortb.d);
    buf longb = hand_png(8, 8, 8, 0, raw, sizeof raw, NULL, NULL, 0);
    CHECK_MSG(decode_status(longb.d, longb.n, err) == UG_ERR_CORRUPT, "%s", err);
    free(longb.d);
    /* No IDAT at all. */
    buf none = {0};
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    buf_put(&none, sig, 8);
    uint8_t ihdr[13] = {0, 0, 0, 8, 0, 0, 0, 8, 8, 0, 0, 0, 0};
    put_chunk(&none, "IHDR", ihdr, 13);
    put_chunk(&none, "IEND", NULL, 0);
    CHECK(decode_status(none.d, none.n, err) == UG_ERR_CORRUPT);
    free(none.d);
    /* Filter byte out of range. */
    uint8_t badf[72] = {0};
    badf[9] = 7;
    buf bf = hand_png(8, 8, 8, 0, badf, sizeof badf, NULL, NULL, 0);
    CHECK(decode_status(bf.d, bf.n, err) == UG_ERR_CORRUPT);
    free(bf.d);
}

static void test_too_big_file(void)
{
    char err[UG_ERR_SIZE];
    buf b = valid_png();
    size_t n = (size_t)UG_MAP_MAX_BYTES + 1;
    uint8_t *big = calloc(n, 1);
    memcpy(big, b.d, b.n);
    CHECK(decode_status(big, n, err) == UG_ERR_LIMIT);
    CHECK_MSG(strstr(err, "16777217") != NULL, "%s", err);
    /* Exactly the limit is allowed in size (trailing bytes after IEND are ignored). */
    CHECK_MSG(decode_status(big, n - 1, err) == UG_OK, "%s", err);
    free(big);
    free(b.d);
}

static void test_chunk_bombs(void)
{
    char err[UG_ERR_SIZE];
    uint8_t raw[5 * 4] = {0};
    /* zTXt: keyword, NUL, method 0, deflate of 64 MiB of zeros (~64 KiB).
     * Text and ICC chunks are skipped unread, so the bomb never inflates. */
    size_t zeros = 64u << 20;
    uint8_t *src = calloc(zeros, 1);
    uLongf zn = compressBound((uLong)zeros);
    uint8_t *chunk = malloc(zn + 16);
    memcpy(chunk, "Comment\0\0", 9);
    CHECK(compress2(chunk + 9, &zn, src, (uLong)zeros, 9) == Z_OK);
    free(src);
    buf ztxt = hand_png(4, 4, 8, 0, raw, sizeof raw, "zTXt", chunk, zn + 9);
    CHECK(ztxt.n < (1u << 20));
    ug_status s = decode_status(ztxt.d, ztxt.n, err);
    CHECK_MSG(s == UG_OK, "%d %s", s, err);
    free(ztxt.d);
    /* iCCP with the same payload. */
    memcpy(chunk, "icc\0\0", 5);
    memmove(chunk + 5, chunk + 9, zn);
    buf iccp = hand_png(4, 4, 8, 0, raw, sizeof raw, "iCCP", chunk, zn + 5);
    s = decode_status(iccp.d, iccp.n, err);
    CHECK_MSG(s == UG_OK, "%d %s", s, err);
    /* ... but a damaged one is still caught by its CRC. */
    iccp.d[33 + 8 + 100] ^= 1;
    CHECK(decode_status(iccp.d, iccp.n, err) == UG_ERR_CORRUPT);
    CHECK_MSG(strstr(err, "CRC error in the iCCP chunk"), "%s", err);
    free(iccp.d);
    free(chunk);
    /* An IDAT bomb: more image data than the image needs is an error. */
    size_t rawbig = 4u << 20;
    uint8_t *zs = calloc(rawbig, 1);
    buf idat = hand_png(4, 4, 8, 0, zs, rawbig, NULL, NULL, 0);
    free(zs);
    CHECK(idat.n < (64u << 10));
    CHECK(decode_status(idat.d, idat.n, err) == UG_ERR_CORRUPT);
    free(idat.d);
    /* A flood of small text chunks is capped, not fatal. */
    buf flood = {0};
    buf one = hand_png(4, 4, 8, 0, raw, sizeof raw, NULL, NULL, 0);
    buf_put(&flood, one.d, 33); /* signature + IHDR */
    for (int i = 0; i < 2000; i++)
        put_chunk(&flood, "tEXt", "k\0v", 3);
    buf_put(&flood, one.d + 33, one.n - 33);
    CHECK_MSG(decode_status(flood.d, flood.n, err) == UG_OK, "%s", err);
    free(one.d);
    free(flood.d);
    /* Unknown ancillary chunks are skipped, but their CRC is still checked. */
    buf unk = hand_png(4, 4, 8, 0, raw, sizeof raw, "vpAg", "abcdefgh", 8);
    CHECK(decode_status(unk.d, unk.n, err) == UG_OK);
    unk.d[33 + 8 + 2] ^= 1;
    CHECK(decode_status(unk.d, unk.n, err) == UG_ERR_CORRUPT);
    free(unk.d);
}

static void test_load(void)
{
    char err[UG_ERR_SIZE];
    ug_image img;
    CHECK(ug_png_load("/nonexistent/x.png", &img, err) == UG_ERR_IO);
    CHECK(strstr(err, "/nonexistent/x.png") != NULL);
    CHECK(ug_png_load("/", &img, err) == UG_ERR_IO);
    CHECK(ug_png_load(UNDERSTORY_SOURCE_DIR "/assets/default-map.png", &img, err) == UG_OK);
    CHECK(img.width == 512 && img.height == 512);
    ug_image_free(&img);
    ug_image_free(NULL);
}

/* ------------------------------------------------------------ encoding */

static void test_encode_rgba8_round_trip(void)
{
    enum { EW = 33, EH = 17, STRIDE = EW * 4 + 12 };
    uint8_t *px = malloc((size_t)STRIDE * EH);
    for (int i = 0; i < STRIDE * EH; i++)
        px[i] = (uint8_t)(i * 131 + (i >> 5));
    static const int levels[] = {0, 1, 3, 6, 9};
    static const int filters[] = {-1, PNG_FILTER_NONE, PNG_FILTER_SUB, PNG_FILTER_UP,
                                  PNG_FILTER_PAETH, PNG_ALL_FILTERS};
    for (size_t l = 0; l < 5; l++)
        for (size_t f = 0; f < 6; f++) {
            uint8_t *out = NULL;
            size_t n = 0;
            char err[UG_ERR_SIZE] = "";
            CHECK_MSG(ug_png_encode_rgba8(px, EW, EH, STRIDE, levels[l], filters[f], &out, &n,
                                          err) == UG_OK, "%s", err);
            ug_image img;
            CHECK(ug_png_decode(out, n, &img, err) == UG_OK);
            CHECK(img.width == EW && img.height == EH);
            int same = 1;
            for (int y = 0; y < EH && img.rgba; y++)
                same &= !memcmp(img.rgba + (size_t)y * EW * 4, px + (size_t)y * STRIDE, EW * 4);
            CHECK_MSG(same, "level %d filter %d", levels[l], filters[f]);
            ug_image_free(&img);
            free(out);
        }
    uint8_t *out = (uint8_t *)1;
    size_t n = 1;
    char err[UG_ERR_SIZE];
    CHECK(ug_png_encode_rgba8(px, EW, EH, EW * 4 - 1, 6, -1, &out, &n, err) == UG_ERR_INVALID);
    CHECK(out == NULL && n == 0);
    CHECK(ug_png_encode_rgba8(px, 0, EH, STRIDE, 6, -1, &out, &n, err) == UG_ERR_INVALID);
    CHECK(ug_png_encode_rgba8(px, EW, EH, STRIDE, 10, -1, &out, &n, err) == UG_ERR_INVALID);
    CHECK(ug_png_encode_rgba8(px, EW, EH, STRIDE, 6, 0x3, &out, &n, err) == UG_ERR_INVALID);
    CHECK(ug_png_encode_rgba8(NULL, EW, EH, STRIDE, 6, -1, &out, &n, err) == UG_ERR_INVALID);
    /* every zlib strategy round-trips */
    for (int st = -1; st <= 4; st++) {
        CHECK(ug_png_encode_rgba8_ex(px, EW, EH, STRIDE, 1, PNG_FILTER_UP, st, &out, &n, err) ==
              UG_OK);
        ug_image img;
        CHECK(ug_png_decode(out, n, &img, err) == UG_OK);
        int ok = img.rgba != NULL;
        for (int y = 0; ok && y < EH; y++)
            ok = !memcmp(img.rgba + (size_t)y * EW * 4, px + (size_t)y * STRIDE, EW * 4);
        CHECK_MSG(ok, "strategy %d", st);
        ug_image_free(&img);
        free(out);
    }
    CHECK(ug_png_encode_rgba8_ex(px, EW, EH, STRIDE, 1, -1, 5, &out, &n, err) == UG_ERR_INVALID);
    free(px);
}

typedef struct reader {
    const uint8_t *d;
    size_t n, pos;
} reader;

static void read_cb(png_structp png, png_bytep out, png_size_t n)
{
    reader *r = png_get_io_ptr(png);
    if (n > r->n - r->pos)
        png_error(png, "eof");
    memcpy(out, r->d + r->pos, n);
    r->pos += n;
}

static void test_encode_gray16(void)
{
    enum { GW = 19, GH = 11 };
    uint16_t px[GW * GH];
    for (int i = 0; i < GW * GH; i++)
        px[i] = (uint16_t)(i * 2731 + 17);
    const char *kv[] = {"understory:offset", "-0.25", "understory:scale", "3.0e-05", NULL};
    uint8_t *out = NULL;
    size_t n = 0;
    char err[UG_ERR_SIZE] = "";
    CHECK_MSG(ug_png_encode_gray16(px, GW, GH, kv, &out, &n, err) == UG_OK, "%s", err);
    /* Read back raw 16-bit samples (network byte order) and the text. */
    reader r = {out, n, 0};
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(png);
    if (setjmp(png_jmpbuf(png))) {
        CHECK_MSG(0, "libpng failed reading gray16");
        return;
    }
    png_set_read_fn(png, &r, read_cb);
    png_read_info(png, info);
    CHECK(png_get_bit_depth(png, info) == 16);
    CHECK(png_get_color_type(png, info) == PNG_COLOR_TYPE_GRAY);
    CHECK(png_get_image_width(png, info) == GW && png_get_image_height(png, info) == GH);
    uint8_t row[GW * 2];
    int same = 1;
    for (int y = 0; y < GH; y++) {
        png_read_row(png, row, NULL);
        for (int x = 0; x < GW; x++)
            same &= ((uint16_t)(row[2 * x] << 8 | row[2 * x + 1])) == px[y * GW + x];
    }
    CHECK(same);
    png_read_end(png, info);
    png_textp text = NULL;
    int nt = png_get_text(png, info, &text, NULL);
    CHECK(nt == 2);
    if (nt == 2) {
        CHECK_STR(text[0].key, "understory:offset");
        CHECK_STR(text[0].text, "-0.25");
        CHECK_STR(text[1].key, "understory:scale");
        CHECK_STR(text[1].text, "3.0e-05");
    }
    png_destroy_read_struct(&png, &info, NULL);
    /* Our decoder reduces it to 8 bits: the high byte, rounded. */
    ug_image img;
    CHECK(ug_png_decode(out, n, &img, err) == UG_OK);
    CHECK(img.rgba && img.rgba[4 * 5] == (uint8_t)((px[5] * 255u + 32767u) / 65535u));
    ug_image_free(&img);
    free(out);
    /* Bad text key. */
    const char *badkv[] = {"", "x", NULL};
    CHECK(ug_png_encode_gray16(px, GW, GH, badkv, &out, &n, err) == UG_ERR_INVALID);
    CHECK(out == NULL);
    /* Deterministic bytes. */
    uint8_t *a = NULL, *b = NULL;
    size_t an = 0, bn = 0;
    ug_png_encode_gray16(px, GW, GH, kv, &a, &an, NULL);
    ug_png_encode_gray16(px, GW, GH, kv, &b, &bn, NULL);
    CHECK(an == bn && a && b && !memcmp(a, b, an));
    free(a);
    free(b);
}

int main(void)
{
    RUN(test_every_colour_type_and_depth);
    RUN(test_not_a_png);
    RUN(test_truncated);
    RUN(test_corrupt_crc);
    RUN(test_dimensions);
    RUN(test_idat_length);
    RUN(test_too_big_file);
    RUN(test_chunk_bombs);
    RUN(test_load);
    RUN(test_encode_rgba8_round_trip);
    RUN(test_encode_gray16);
    return REPORT();
}
