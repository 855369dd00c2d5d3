/* png.c - PNG decoding (scene maps: outside input) and encoding (height.png,
 * renders) with libpng.
 *
 * Decoding is defensive: the size limit is checked before anything else, the
 * IHDR dimensions are checked against UG_MAP_MAX_DIM before libpng allocates
 * (and again through png_set_user_limits), ancillary chunk buffers and the
 * number of cached chunks are capped (chunk bombs), every CRC error is fatal,
 * "benign" errors (extra compressed data, ...) are errors, and reading past
 * the end of the buffer is an error (truncation). libpng errors longjmp back
 * into ug_png_decode, whose message is copied into `err`. The only
 * allocation sized by the input is the output image, at most
 * UG_MAP_MAX_DIM^2 * 4 bytes.
 */
#include <errno.h>
#include <pthread.h>
#include <inttypes.h>
#include <png.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <zlib.h>

#include "ug.h"

/* Ancillary chunks (zTXt, iCCP, ...) may not decompress to more than this. */
#define UG_PNG_CHUNK_MALLOC_MAX (1u << 20)
/* At most this many ancillary chunks are kept (sPLT/text flooding). */
#define UG_PNG_CHUNK_CACHE_MAX 64u

/* ---------------------------------------------------------------- decode */

typedef struct png_reader {
    const uint8_t *data;
    size_t len, pos;
    int truncated;             /* the read callback ran past the end */
    char msg[UG_ERR_SIZE - 8]; /* libpng's error message (room for "png: ") */
    uint8_t *pixels;           /* output, owned until handed over */
    png_bytep *rows;
    png_uint_32 width, height;
} png_reader;

static void reader_error(png_structp png, png_const_charp msg)
{
    png_reader *r = png_get_error_ptr(png);
    snprintf(r->msg, sizeof r->msg, "%s", msg ? msg : "libpng error");
    png_longjmp(png, 1);
}

static void reader_warning(png_structp png, png_const_charp msg)
{
    (void)png;
    (void)msg; /* warnings are about ancillary data we do not use */
}

static void reader_read(png_structp png, png_bytep out, png_size_t n)
{
    png_reader *r = png_get_io_ptr(png);
    if (n > r->len - r->pos) {
        r->truncated = 1;
        png_error(png, "file is truncated");
    }
    memcpy(out, r->data + r->pos, n);
    r->pos += n;
}

static uint32_t be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | (uint32_t)p[3];
}

static int is_alpha(uint8_t c)
{
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z');
}

/* Walk the chunk list up to IEND before libpng sees anything: every chunk
 * must fit in the buffer, have a valid type and a correct CRC. This gives
 * clear messages for truncation and CRC damage (libpng would often report a
 * zlib error first, as it inflates IDAT before checking its CRC). */
static ug_status scan_chunks(const uint8_t *p, size_t len, char *err)
{
    size_t at = 8;
    while (at < len) {
        if (len - at < 12) {
            ug_errf(err, "png: file is truncated (chunk at offset %zu)", at);
            return UG_ERR_CORRUPT;
        }
        uint32_t n = be32(p + at);
        const uint8_t *type = p + at + 4;
        if (!is_alpha(type[0]) || !is_alpha(type[1]) || !is_alpha(type[2]) ||
            !is_alpha(type[3])) {
            ug_errf(err, "png: invalid chunk type at offset %zu", at);
            return UG_ERR_CORRUPT;
        }
        if (n > 0x7fffffffu || n > len - at - 12) {
            ug_errf(err, "png: file is truncated (%.4s chunk at offset %zu needs %" PRIu32
                    " bytes)", (const char *)type, at, n);
            return UG_ERR_CORRUPT;
        }
        uint32_t crc = (uint32_t)crc32(0L, type, (uInt)n + 4u);
        if (crc != be32(p + at + 8 + n)) {
            ug_errf(err, "png: CRC error in the %.4s chunk at offset %zu",
                    (const char *)type, at);
            return UG_ERR_CORRUPT;
        }
        if (!memcmp(type, "IEND", 4))
            return UG_OK;
        at += 12 + (size_t)n;
    }
    ug_errf(err, "png: file is truncated (no IEND chunk)");
    return UG_ERR_CORRUPT;
}

/* The libpng part; all state lives in *r so nothing local changes between
 * setjmp and longjmp. Returns 0 on success, -1 with r->msg on failure. */
static int decode_libpng(png_reader *r)
{
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, r, reader_error,
                                             reader_warning);
    if (!png) {
        snprintf(r->msg, sizeof r->msg, "out of memory");
        return -2;
    }
    png_infop info = png_create_info_struct(png);
    if (!info) {
        png_destroy_read_struct(&png, NULL, NULL);
        snprintf(r->msg, sizeof r->msg, "out of memory");
        return -2;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_read_struct(&png, &info, NULL);
        return -1;
    }
    png_set_read_fn(png, r, reader_read);
    png_set_user_limits(png, UG_MAP_MAX_DIM, UG_MAP_MAX_DIM);
    png_set_chunk_malloc_max(png, UG_PNG_CHUNK_MALLOC_MAX);
    png_set_chunk_cache_max(png, UG_PNG_CHUNK_CACHE_MAX);
    png_set_crc_action(png, PNG_CRC_ERROR_QUIT, PNG_CRC_ERROR_QUIT);
    png_set_benign_errors(png, 0);
#ifdef PNG_SKIP_sRGB_CHECK_PROFILE
    png_set_option(png, PNG_SKIP_sRGB_CHECK_PROFILE, PNG_OPTION_ON);
#endif
    /* Every chunk but IHDR, PLTE, tRNS, IDAT and IEND is skipped unread
     * (text, ICC profiles, ...: nothing to decompress, nothing to cache);
     * its CRC was checked by scan_chunks() and is checked again by libpng. */
    png_set_keep_unknown_chunks(png, PNG_HANDLE_CHUNK_NEVER, NULL, -1);

    png_read_info(png, info);
    int bit_depth = 0, color_type = 0, interlace = 0;
    png_get_IHDR(png, info, &r->width, &r->height, &bit_depth, &color_type, &interlace, NULL,
                 NULL);
    if (r->width == 0 || r->height == 0 || r->width > UG_MAP_MAX_DIM ||
        r->height > UG_MAP_MAX_DIM)
        png_error(png, "image dimensions out of range");

    png_set_expand(png);          /* palette -> RGB, gray < 8 -> 8, tRNS -> alpha */
    if (bit_depth == 16)
        png_set_scale_16(png);    /* v * 255 / 65535, rounded */
    if (!(color_type & PNG_COLOR_MASK_COLOR))
        png_set_gray_to_rgb(png);
    if (!(color_type & PNG_COLOR_MASK_ALPHA) && !png_get_valid(png, info, PNG_INFO_tRNS))
        png_set_add_alpha(png, 0xff, PNG_FILLER_AFTER);
    (void)png_set_interlace_handling(png);
    png_read_update_info(png, info);
    if (png_get_rowbytes(png, info) != (size_t)r->width * 4 || png_get_channels(png, info) != 4 ||
        png_get_bit_depth(png, info) != 8)
        png_error(png, "unsupported pixel layout after conversion");

    size_t row = (size_t)r->width * 4;
    r->pixels = malloc(row * r->height);
    r->rows = malloc(sizeof *r->rows * r->height);
    if (!r->pixels || !r->rows)
        png_error(png, "out of memory");
    for (png_uint_32 y = 0; y < r->height; y++)
        r->rows[y] = r->pixels + row * y;
    png_read_image(png, r->rows);
    png_read_end(png, NULL);      /* checks the CRCs and data up to IEND */
    png_destroy_read_struct(&png, &info, NULL);
    return 0;
}

ug_status ug_png_decode(const void *data, size_t len, ug_image *out, char *err)
{
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (!out) {
        ug_errf(err, "png: no output image");
        return UG_ERR_INVALID;
    }
    memset(out, 0, sizeof *out);
    if (!data && len) {
        ug_errf(err, "png: no input");
        return UG_ERR_INVALID;
    }
    if (len > UG_MAP_MAX_BYTES) {
        ug_errf(err, "png: file is %zu bytes, the limit is %u bytes", len,
                (unsigned)UG_MAP_MAX_BYTES);
        return UG_ERR_LIMIT;
    }
    const uint8_t *p = data;
    if (len < 8 || memcmp(p, sig, 8) != 0) {
        ug_errf(err, "png: not a PNG file (bad signature)");
        return UG_ERR_FORMAT;
    }
    /* IHDR must come first: length 13, type, width, height, ... */
    if (len < 8 + 8 + 13 + 4) {
        ug_errf(err, "png: file is truncated (no complete IHDR chunk)");
        return UG_ERR_CORRUPT;
    }
    if (be32(p + 8) != 13 || memcmp(p + 12, "IHDR", 4) != 0) {
        ug_errf(err, "png: first chunk is not a valid IHDR");
        return UG_ERR_CORRUPT;
    }
    uint32_t w = be32(p + 16), h = be32(p + 20);
    if (w == 0 || h == 0) {
        ug_errf(err, "png: image has zero width or height");
        return UG_ERR_CORRUPT;
    }
    if (w > UG_MAP_MAX_DIM || h > UG_MAP_MAX_DIM) {
        ug_errf(err, "png: image is %" PRIu32 "x%" PRIu32
                ", the limit is %dx%d pixels", w, h, UG_MAP_MAX_DIM, UG_MAP_MAX_DIM);
        return UG_ERR_LIMIT;
    }

    ug_status scanned = scan_chunks(p, len, err);
    if (scanned != UG_OK)
        return scanned;

    png_reader *r = calloc(1, sizeof *r);
    if (!r) {
        ug_errf(err, "png: out of memory");
        return UG_ERR_NOMEM;
    }
    r->data = p;
    r->len = len;
    int rc = decode_libpng(r);
    free(r->rows);
    if (rc != 0) {
        free(r->pixels);
        ug_status st = UG_ERR_CORRUPT;
        if (rc == -2 || strstr(r->msg, "out of memory"))
            st = UG_ERR_NOMEM;
        else if (strstr(r->msg, "limit") || strstr(r->msg, "too large"))
            st = UG_ERR_LIMIT;
        ug_errf(err, "png: %s", r->msg);
        free(r);
        return st;
    }
    out->width = (int)r->width;
    out->height = (int)r->height;
    out->rgba = r->pixels;
    free(r);
    return UG_OK;
}

ug_status ug_png_load(const char *path, ug_image *out, char *err)
{
    if (out)
        memset(out, 0, sizeof *out);
    if (!path || !out) {
        ug_errf(err, "png: no path or output image");
        return UG_ERR_INVALID;
    }
    FILE *f = fopen(path, "rb");
    if (!f) {
        ug_errf(err, "png: cannot open %s: %s", path, strerror(errno));
        return UG_ERR_IO;
    }
    struct stat st;
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
        fclose(f);
        ug_errf(err, "png: %s is not a regular file", path);
        return UG_ERR_IO;
    }
    if ((unsigned long long)st.st_size > UG_MAP_MAX_BYTES) {
        fclose(f);
        ug_errf(err, "png: %s is %lld bytes, the limit is %u bytes", path,
                (long long)st.st_size, (unsigned)UG_MAP_MAX_BYTES);
        return UG_ERR_LIMIT;
    }
    size_t n = (size_t)st.st_size;
    uint8_t *buf = malloc(n + 1);
    if (!buf) {
        fclose(f);
        ug_errf(err, "png: out of memory");
        return UG_ERR_NOMEM;
    }
    /* Read one byte more than expected to catch a file that grew. */
    size_t got = fread(buf, 1, n + 1, f);
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        free(buf);
        ug_errf(err, "png: read error on %s", path);
        return UG_ERR_IO;
    }
    ug_status s = ug_png_decode(buf, got, out, err);
    free(buf);
    return s;
}

void ug_image_free(ug_image *img)
{
    if (!img)
        return;
    free(img->rgba);
    memset(img, 0, sizeof *img);
}

/* ---------------------------------------------------------------- encode */

typedef struct png_writer {
    uint8_t *data;
    size_t len, cap;
    int nomem;
    char msg[UG_ERR_SIZE - 8];
} png_writer;

static void writer_error(png_structp png, png_const_charp msg)
{
    png_writer *w = png_get_error_ptr(png);
    snprintf(w->msg, sizeof w->msg, "%s", msg ? msg : "libpng error");
    png_longjmp(png, 1);
}

static void writer_write(png_structp png, png_bytep data, png_size_t n)
{
    png_writer *w = png_get_io_ptr(png);
    if (n > w->cap - w->len) {
        size_t cap = w->cap ? w->cap : 4096;
        while (cap - w->len < n) {
            if (cap > ((size_t)-1) / 2) {
                w->nomem = 1;
                png_error(png, "out of memory");
            }
            cap *= 2;
        }
        uint8_t *nd = realloc(w->data, cap);
        if (!nd) {
            w->nomem = 1;
            png_error(png, "out of memory");
        }
        w->data = nd;
        w->cap = cap;
    }
    memcpy(w->data + w->len, data, n);
    w->len += n;
}

static void writer_flush(png_structp png)
{
    (void)png;
}

typedef struct png_job {
    const uint8_t *pixels;      /* first row */
    size_t stride;              /* bytes between rows */
    int width, height;
    int color_type, bit_depth;
    int level, filter, strategy;
    const char *const *text_kv;
    const uint16_t *gray16;     /* when set: convert rows to big-endian bytes */
    int strip_alpha;            /* RGBA rows written as RGB (png_set_filler) */
    uint8_t *rowbuf;
    const uint8_t *idat;        /* when set: the whole zlib stream, rows already filtered */
    size_t idat_len;
} png_job;

/* All mutable state lives in *w / *job (see decode_libpng). */
static int encode_libpng(png_writer *w, png_job *job)
{
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, w, writer_error, NULL);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    if (!info) {
        png_destroy_write_struct(&png, NULL);
        snprintf(w->msg, sizeof w->msg, "out of memory");
        return -2;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return -1;
    }
    png_set_write_fn(png, w, writer_write, writer_flush);
    if (job->strip_alpha) {
        png_set_compression_buffer_size(png, 1u << 20);   /* fewer, larger IDAT chunks */
        png_set_compression_mem_level(png, 9);            /* larger deflate blocks */
    }
    png_set_compression_level(png, job->level);
    if (job->strategy >= 0)
        png_set_compression_strategy(png, job->strategy);
    if (job->filter >= 0)
        png_set_filter(png, PNG_FILTER_TYPE_BASE, job->filter);
    png_set_IHDR(png, info, (png_uint_32)job->width, (png_uint_32)job->height, job->bit_depth,
                 job->color_type, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_BASE,
                 PNG_FILTER_TYPE_BASE);
    if (job->text_kv) {
        png_text text[16];
        int n = 0;
        for (; job->text_kv[2 * n] && job->text_kv[2 * n + 1]; n++) {
            if (n == 16)
                png_error(png, "too many text chunks (at most 16)");
            size_t kl = strlen(job->text_kv[2 * n]);
            if (kl < 1 || kl > 79)
                png_error(png, "text key must be 1 to 79 characters");
            memset(&text[n], 0, sizeof text[n]);
            text[n].compression = PNG_TEXT_COMPRESSION_NONE;
            text[n].key = (png_charp)(uintptr_t)job->text_kv[2 * n];
            text[n].text = (png_charp)(uintptr_t)job->text_kv[2 * n + 1];
            text[n].text_length = strlen(job->text_kv[2 * n + 1]);
        }
        if (n)
            png_set_text(png, info, text, n);
    }
    png_write_info(png, info);
    if (job->idat) {
        /* compressed by ug_png_encode_rgb_up_bands: libpng frames it */
        for (size_t o = 0; o < job->idat_len; o += 1u << 20) {
            size_t n = job->idat_len - o < (1u << 20) ? job->idat_len - o : (1u << 20);
            png_write_chunk(png, (png_const_bytep) "IDAT", job->idat + o, n);
        }
        png_write_chunk(png, (png_const_bytep) "IEND", NULL, 0);
        png_destroy_write_struct(&png, &info);
        return 0;
    }
    if (job->strip_alpha)
        png_set_filler(png, 0, PNG_FILLER_AFTER);   /* on write: drops the 4th byte */
    for (int y = 0; y < job->height; y++) {
        if (job->gray16) {
            const uint16_t *src = job->gray16 + (size_t)y * (size_t)job->width;
            for (int x = 0; x < job->width; x++) {
                job->rowbuf[2 * x] = (uint8_t)(src[x] >> 8);
                job->rowbuf[2 * x + 1] = (uint8_t)(src[x] & 0xff);
            }
            png_write_row(png, job->rowbuf);
        } else {
            png_write_row(png, (png_const_bytep)(job->pixels + (size_t)y * job->stride));
        }
    }
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    return 0;
}

/* Largest side an encoder accepts (PNG allows 2^31 - 1; we keep buffers sane). */
#define UG_PNG_ENCODE_MAX_DIM 16384

static ug_status encode(png_job *job, uint8_t **out, size_t *out_len, char *err)
{
    if (out)
        *out = NULL;
    if (out_len)
        *out_len = 0;
    if (!out || !out_len || (!job->pixels && !job->gray16 && !job->idat)) {
        ug_errf(err, "png: missing pixels or output");
        return UG_ERR_INVALID;
    }
    if (job->width <= 0 || job->height <= 0 || job->width > UG_PNG_ENCODE_MAX_DIM ||
        job->height > UG_PNG_ENCODE_MAX_DIM) {
        ug_errf(err, "png: cannot encode a %dx%d image (1..%d per side)",
                job->width, job->height, UG_PNG_ENCODE_MAX_DIM);
        return UG_ERR_INVALID;
    }
    if (job->level < 0 || job->level > 9) {
        ug_errf(err, "png: compression level %d is not in [0, 9]", job->level);
        return UG_ERR_INVALID;
    }
    if (job->strategy < -1 || job->strategy > 4) {
        ug_errf(err, "png: zlib strategy %d is not -1 or in [0, 4]",
                job->strategy);
        return UG_ERR_INVALID;
    }
    if (job->filter != -1 && (job->filter & ~PNG_ALL_FILTERS)) {
        ug_errf(err, "png: filter mask 0x%x is not a PNG_FILTER_* mask",
                (unsigned)job->filter);
        return UG_ERR_INVALID;
    }
    png_writer *w = calloc(1, sizeof *w);
    if (!w) {
        ug_errf(err, "png: out of memory");
        return UG_ERR_NOMEM;
    }
    if (job->idat) {
        size_t guess = job->idat_len + 4096;
        w->data = malloc(guess);
        w->cap = w->data ? guess : 0;
    } else if (job->strip_alpha) {
        /* one allocation in the common case: a render deflates to well under
         * half its raw RGB size; the writer grows the buffer if not */
        size_t guess = (size_t)job->width * (size_t)job->height * 3 / 2 + 4096;
        w->data = malloc(guess);
        w->cap = w->data ? guess : 0;
    }
    if (job->gray16) {
        job->rowbuf = malloc((size_t)job->width * 2);
        if (!job->rowbuf) {
            free(w);
            ug_errf(err, "png: out of memory");
            return UG_ERR_NOMEM;
        }
    }
    int rc = encode_libpng(w, job);
    free(job->rowbuf);
    job->rowbuf = NULL;
    if (rc != 0) {
        ug_status st = (rc == -2 || w->nomem) ? UG_ERR_NOMEM : UG_ERR_INVALID;
        ug_errf(err, "png: %s", w->msg);
        free(w->data);
        free(w);
        return st;
    }
    *out = w->data;
    *out_len = w->len;
    free(w);
    return UG_OK;
}

ug_status ug_png_encode_rgba8(const uint8_t *rgba, int width, int height, int stride_bytes,
                              int level, int filter, uint8_t **out, size_t *out_len, char *err)
{
    return ug_png_encode_rgba8_ex(rgba, width, height, stride_bytes, level, filter, -1,
                                  out, out_len, err);
}

/* RGBA8 rows, written as RGBA or (strip_alpha) as RGB. */
static ug_status encode_rgba_rows(const uint8_t *rgba, int width, int height, int stride_bytes,
                                  int level, int filter, int strategy, int strip_alpha,
                                  uint8_t **out, size_t *out_len, char *err)
{
    if (width > 0 && stride_bytes < width * 4) {
        ug_errf(err, "png: row stride %d is less than width * 4 = %d",
                stride_bytes, width * 4);
        if (out)
            *out = NULL;
        if (out_len)
            *out_len = 0;
        return UG_ERR_INVALID;
    }
    png_job job = {
        .pixels = rgba,
        .stride = stride_bytes > 0 ? (size_t)stride_bytes : 0,
        .width = width,
        .height = height,
        .color_type = strip_alpha ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_RGBA,
        .bit_depth = 8,
        .level = level,
        .filter = filter,
        .strategy = strategy,
        .strip_alpha = strip_alpha,
    };
    return encode(&job, out, out_len, err);
}

ug_status ug_png_encode_rgba8_ex(const uint8_t *rgba, int width, int height, int stride_bytes,
                                 int level, int filter, int strategy, uint8_t **out,
                                 size_t *out_len, char *err)
{
    return encode_rgba_rows(rgba, width, height, stride_bytes, level, filter, strategy, 0, out,
                            out_len, err);
}

ug_status ug_png_encode_rgb_from_rgba(const uint8_t *rgba, int width, int height, int stride_bytes,
                                      int level, int filter, int strategy, uint8_t **out,
                                      size_t *out_len, char *err)
{
    return encode_rgba_rows(rgba, width, height, stride_bytes, level, filter, strategy, 1, out,
                            out_len, err);
}

ug_status ug_png_encode_gray16(const uint16_t *px, int width, int height,
                               const char *const *text_kv, uint8_t **out, size_t *out_len,
                               char *err)
{
    png_job job = {
        .gray16 = px,
        .width = width,
        .height = height,
        .color_type = PNG_COLOR_TYPE_GRAY,
        .bit_depth = 16,
        .level = 6,
        .filter = -1,
        .strategy = -1,
        .text_kv = text_kv,
    };
    return encode(&job, out, out_len, err);
}

/* ------------------------------------------------ banded (parallel) RGB */

typedef struct band_job {
    const uint8_t *rgba;
    size_t stride;
    int width, y0, y1, level, strategy, last, one_row;
    uint8_t *out;               /* raw deflate data of this band's rows */
    size_t len;
    uLong adler;                /* adler32 of this band's filtered rows */
    size_t raw_len;
    int rc;                     /* 0, -1 zlib error, -2 out of memory */
} band_job;

/* Rows y0..y1-1 filtered "Up" (each row minus the image row above it, the
 * first image row minus zero) and deflated as one raw stream, ended by a
 * sync flush (byte-aligned, not final) or, for the last band, Z_FINISH. */
static void *band_run(void *arg)
{
    band_job *b = arg;
    size_t rowlen = 1 + (size_t)b->width * 3;
    b->raw_len = rowlen * (size_t)(b->y1 - b->y0);
    b->adler = adler32(0L, Z_NULL, 0);
    uint8_t *row = malloc(rowlen);
    z_stream zs;
    memset(&zs, 0, sizeof zs);
    if (!row || deflateInit2(&zs, b->level, Z_DEFLATED, -15, 9, b->strategy) != Z_OK) {
        free(row);
        b->rc = -2;
        return NULL;
    }
    size_t cap = deflateBound(&zs, (uLong)b->raw_len) + 64;
    b->out = malloc(cap);
    if (!b->out) {
        deflateEnd(&zs);
        free(row);
        b->rc = -2;
        return NULL;
    }
    zs.next_out = b->out;
    zs.avail_out = (uInt)cap;
    for (int y = b->y0; y < b->y1 && b->rc == 0; y++) {
        const uint8_t *cur = b->rgba + (size_t)y * b->stride;
        const uint8_t *up = y > 0 ? cur - b->stride : NULL;
        /* PNG filter type Up (the first row minus zero); a one-row image
         * None, as libpng writes them */
        row[0] = b->one_row ? 0 : 2;
        uint8_t *o = row + 1;
        if (up && !b->one_row)
            for (int x = 0; x < b->width; x++, cur += 4, up += 4, o += 3) {
                o[0] = (uint8_t)(cur[0] - up[0]);
                o[1] = (uint8_t)(cur[1] - up[1]);
                o[2] = (uint8_t)(cur[2] - up[2]);
            }
        else
            for (int x = 0; x < b->width; x++, cur += 4, o += 3) {
                o[0] = cur[0];
                o[1] = cur[1];
                o[2] = cur[2];
            }
        b->adler = adler32(b->adler, row, (uInt)rowlen);
        zs.next_in = row;
        zs.avail_in = (uInt)rowlen;
        int flush = y + 1 < b->y1 ? Z_NO_FLUSH : (b->last ? Z_FINISH : Z_SYNC_FLUSH);
        int zr = deflate(&zs, flush);
        if (zr == Z_STREAM_ERROR || zs.avail_in != 0 || (flush == Z_FINISH && zr != Z_STREAM_END))
            b->rc = -1;
    }
    b->len = cap - zs.avail_out;
    deflateEnd(&zs);
    free(row);
    return NULL;
}

ug_status ug_png_encode_rgb_up_bands(const uint8_t *rgba, int width, int height, int stride_bytes,
                                     int level, int strategy, int bands, uint8_t **out,
                                     size_t *out_len, char *err)
{
    if (out)
        *out = NULL;
    if (out_len)
        *out_len = 0;
    if (!rgba || !out || !out_len || width < 1 || height < 1 || width > UG_PNG_ENCODE_MAX_DIM ||
        height > UG_PNG_ENCODE_MAX_DIM || stride_bytes < width * 4 || level < 0 || level > 9 ||
        strategy < 0 || strategy > Z_FIXED || bands < 1 || bands > UG_PNG_MAX_BANDS) {
        ug_errf(err, "png: banded encode needs an image of 1..%d pixels a side, stride >= width * 4, "
                "level 0..9, strategy 0..%d and 1..%d bands",
                UG_PNG_ENCODE_MAX_DIM, Z_FIXED, UG_PNG_MAX_BANDS);
        return UG_ERR_INVALID;
    }
    if (bands > height)
        bands = height;
    band_job job[UG_PNG_MAX_BANDS];
    pthread_t tid[UG_PNG_MAX_BANDS];
    int started[UG_PNG_MAX_BANDS] = {0};
    memset(job, 0, sizeof job);
    for (int i = 0; i < bands; i++) {
        job[i] = (band_job){.rgba = rgba, .stride = (size_t)stride_bytes, .width = width,
                            .y0 = (int)((int64_t)height * i / bands),
                            .y1 = (int)((int64_t)height * (i + 1) / bands), .level = level,
                            .strategy = strategy, .last = i == bands - 1, .one_row = height == 1};
    }
    /* band 0 on this thread, the others on their own (the bytes do not
     * depend on which thread ran a band, only on the band count) */
    for (int i = 1; i < bands; i++)
        started[i] = pthread_create(&tid[i], NULL, band_run, &job[i]) == 0;
    band_run(&job[0]);
    for (int i = 1; i < bands; i++) {
        if (started[i])
            pthread_join(tid[i], NULL);
        else
            band_run(&job[i]);
    }
    ug_status st = UG_OK;
    size_t total = 2 + 4;
    for (int i = 0; i < bands; i++) {
        if (job[i].rc)
            st = job[i].rc == -2 ? UG_ERR_NOMEM : UG_ERR_INVALID;
        total += job[i].len;
    }
    uint8_t *z = st == UG_OK ? malloc(total) : NULL;
    if (st == UG_OK && !z)
        st = UG_ERR_NOMEM;
    if (st == UG_OK) {
        /* zlib header (RFC 1950): deflate, 32 KiB window, FLEVEL as zlib sets it */
        unsigned flevel = (strategy >= Z_HUFFMAN_ONLY || level < 2) ? 0u : level < 6 ? 1u : level == 6 ? 2u : 3u;
        unsigned cmf = 0x78, flg = flevel << 6;
        flg += 31u - ((cmf * 256u + flg) % 31u);
        z[0] = (uint8_t)cmf;
        z[1] = (uint8_t)flg;
        size_t o = 2;
        uLong adler = job[0].adler;
        for (int i = 0; i < bands; i++) {
            memcpy(z + o, job[i].out, job[i].len);
            o += job[i].len;
            if (i > 0)
                adler = adler32_combine(adler, job[i].adler, (z_off_t)job[i].raw_len);
        }
        z[o++] = (uint8_t)(adler >> 24);
        z[o++] = (uint8_t)(adler >> 16);
        z[o++] = (uint8_t)(adler >> 8);
        z[o++] = (uint8_t)adler;
        png_job pj = {
            .width = width,
            .height = height,
            .color_type = PNG_COLOR_TYPE_RGB,
            .bit_depth = 8,
            .level = level,
            .filter = -1,
            .strategy = -1,
            .idat = z,
            .idat_len = o,
        };
        st = encode(&pj, out, out_len, err);
    } else if (err) {
        ug_errf(err, "png: %s", st == UG_ERR_NOMEM ? "out of memory" : "deflate failed");
    }
    free(z);
    for (int i = 0; i < bands; i++)
        free(job[i].out);
    return st;
}
