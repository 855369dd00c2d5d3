/* fuzz_texture.c - libFuzzer target for ur_png_decode (render/ur_png.c):
 * textures, which the viewer fetches from a server's /assets/textures/ and
 * `--textures DIR` reads from disk. Properties: no crash, leak or unbounded
 * allocation; an accepted image is 1..UR_PNG_MAX_DIM per side with w*h*4
 * bytes; a rejected one has a message and no pixels. As in fuzz_png, each
 * input is also decoded with every chunk CRC recomputed, so that mutations
 * reach libpng's chunk and image decoding. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "ur_png.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void decode(const uint8_t *data, size_t size)
{
    uint8_t *rgba = NULL;
    int w = -1, h = -1;
    char err[128];
    err[0] = '\0';
    if (ur_png_decode(data, size, &rgba, &w, &h, err, sizeof err) == 0) {
        if (w < 1 || h < 1 || w > UR_PNG_MAX_DIM || h > UR_PNG_MAX_DIM || !rgba)
            abort();
        size_t n = (size_t)w * (size_t)h * 4;
        volatile uint8_t sum = rgba[n - 1];  /* ASan checks the allocation's extent */
        for (size_t i = 0; i < n; i += 97)
            sum = (uint8_t)(sum + rgba[i]);
        (void)sum;
        free(rgba);
    } else if (rgba || !err[0] || !memchr(err, '\0', sizeof err)) {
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
    if (size < 8 || size > UR_PNG_MAX_BYTES)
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
