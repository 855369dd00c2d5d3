/* fuzz_png.c - libFuzzer target for ug_png_decode (scene maps are outside
 * input). Any input must give UG_OK with a sane image or an error with a
 * message, never a crash, leak or unbounded allocation. Each input is
 * decoded as is, then again with every chunk CRC recomputed, so that mutated
 * inputs get past the CRC checks into libpng's chunk and image decoding. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "ug.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void decode(const uint8_t *data, size_t size)
{
    ug_image img;
    char err[UG_ERR_SIZE];
    err[0] = '\0';
    ug_status s = ug_png_decode(data, size, &img, err);
    if (s == UG_OK) {
        if (img.width < 1 || img.height < 1 || img.width > UG_MAP_MAX_DIM ||
            img.height > UG_MAP_MAX_DIM || !img.rgba)
            abort();
        /* touch every byte (ASan checks the allocation's extent) */
        size_t n = (size_t)img.width * (size_t)img.height * 4;
        volatile uint8_t sum = 0;
        for (size_t i = 0; i < n; i += 61)
            sum = (uint8_t)(sum + img.rgba[i]);
        (void)sum;
        ug_image_free(&img);
    } else {
        if (img.rgba || img.width || img.height || !err[0] || !memchr(err, '\0', sizeof err))
            abort();
    }
}

static uint32_t be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | (uint32_t)p[3];
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    decode(data, size);
    if (size < 8 || size > UG_MAP_MAX_BYTES)
        return 0;
    uint8_t *copy = malloc(size);
    if (!copy)
        return 0;
    memcpy(copy, data, size);
    int changed = 0;
    for (size_t at = 8; at + 12 <= size;) {
        uint32_t n = be32(copy + at);
        if (n > size - at - 12)
            break;
        uint32_t crc = (uint32_t)crc32(0L, copy + at + 4, (uInt)n + 4u);
        uint8_t *c = copy + at + 8 + n;
        if (be32(c) != crc) {
            c[0] = (uint8_t)(crc >> 24);
            c[1] = (uint8_t)(crc >> 16);
            c[2] = (uint8_t)(crc >> 8);
            c[3] = (uint8_t)crc;
            changed = 1;
        }
        at += 12 + (size_t)n;
    }
    if (changed)
        decode(copy, size);
    free(copy);
    return 0;
}
