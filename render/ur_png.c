/* ur_png.c - PNG encode/decode for assets through libpng's simplified API. */
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ur_png.h"

int ur_png_encode(const uint8_t *rgba, int w, int h, int level, uint8_t **out, size_t *len, char *err,
                  size_t errsz)
{
    (void)level; /* the simplified API uses zlib's default level */
    *out = NULL;
    *len = 0;
    png_image im;
    memset(&im, 0, sizeof im);
    im.version = PNG_IMAGE_VERSION;
    im.width = (png_uint_32)w;
    im.height = (png_uint_32)h;
    im.format = PNG_FORMAT_RGBA;
    png_alloc_size_t size = 0;
    if (!png_image_write_to_memory(&im, NULL, &size, 0, rgba, 0, NULL)) {
        snprintf(err, errsz, "PNG encode: %s", im.message);
        return -1;
    }
    uint8_t *buf = malloc(size);
    if (!buf) {
        snprintf(err, errsz, "PNG encode: out of memory");
        return -1;
    }
    if (!png_image_write_to_memory(&im, buf, &size, 0, rgba, 0, NULL)) {
        snprintf(err, errsz, "PNG encode: %s", im.message);
        free(buf);
        return -1;
    }
    *out = buf;
    *len = size;
    return 0;
}

int ur_png_decode(const uint8_t *data, size_t len, uint8_t **rgba, int *w, int *h, char *err,
                  size_t errsz)
{
    *rgba = NULL;
    if (len > UR_PNG_MAX_BYTES) {
        snprintf(err, errsz, "PNG: file over %u bytes", UR_PNG_MAX_BYTES);
        return -1;
    }
    /* Every chunk must fit in the file: libpng allocates an ancillary
     * chunk's declared length before reading it (a 2 GB tEXt in a 300 byte
     * file). */
    for (size_t at = 8; len >= 8 && at + 8 <= len;) {
        const uint8_t *c = data + at;
        size_t n = (size_t)c[0] << 24 | (size_t)c[1] << 16 | (size_t)c[2] << 8 | c[3];
        if (n > len - at - 8 || len - at - 8 - n < 4) {
            snprintf(err, errsz, "PNG: %.4s chunk at offset %zu runs past the end of the file",
                     (const char *)c + 4, at);
            return -1;
        }
        if (!memcmp(c + 4, "IEND", 4))
            break;
        at += 12 + n;
    }
    png_image im;
    memset(&im, 0, sizeof im);
    im.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_memory(&im, data, len)) {
        snprintf(err, errsz, "PNG: %s", im.message);
        return -1;
    }
    if (im.width == 0 || im.height == 0 || im.width > UR_PNG_MAX_DIM || im.height > UR_PNG_MAX_DIM) {
        snprintf(err, errsz, "PNG: %ux%u outside 1..%d per side", (unsigned)im.width, (unsigned)im.height,
                 UR_PNG_MAX_DIM);
        png_image_free(&im);
        return -1;
    }
    im.format = PNG_FORMAT_RGBA;
    uint8_t *buf = malloc(PNG_IMAGE_SIZE(im));
    if (!buf) {
        png_image_free(&im);
        snprintf(err, errsz, "PNG: out of memory");
        return -1;
    }
    if (!png_image_finish_read(&im, NULL, buf, 0, NULL)) {
        snprintf(err, errsz, "PNG: %s", im.message);
        free(buf);
        return -1;
    }
    *rgba = buf;
    *w = (int)im.width;
    *h = (int)im.height;
    return 0;
}
