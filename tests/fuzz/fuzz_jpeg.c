/* fuzz_jpeg.c - libFuzzer target for ur_jpeg_decode and ur_image_decode
 * (JPEG textures of asset packs; render/ur_jpeg.c through libjpeg-turbo).
 * Properties: no crash, leak, overflow or undefined behaviour, and no
 * allocation over the libFuzzer malloc limit (the size checks come before
 * the pixel buffer); a rejected file has a message and a zeroed image; an
 * accepted one is 1..UR_IMAGE_MAX_DIM per side within UR_IMAGE_MAX_PIXELS,
 * opaque (JPEG has no alpha), and decodes to the same pixels a second time
 * and through ur_image_decode (detection by content). */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "ur_image.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    ug_image img;
    char err[UG_ERR_SIZE];
    err[0] = 0;
    memset(&img, 0x55, sizeof img);
    ug_status st = ur_jpeg_decode(data, size, &img, err);
    if (st != UG_OK) {
        if (!err[0] || !memchr(err, 0, sizeof err) || strncmp(err, "jpeg: ", 6) || img.rgba || img.width ||
            img.height)
            abort();
        /* by content: a JPEG refused by the JPEG decoder is refused by ur_image_decode too */
        if (ur_image_sniff(data, size) == UR_IMAGE_JPEG) {
            ug_image other;
            if (ur_image_decode(data, size, &other, err) == UG_OK) abort();
        }
        return 0;
    }
    if (img.width < 1 || img.height < 1 || img.width > UR_IMAGE_MAX_DIM || img.height > UR_IMAGE_MAX_DIM ||
        (uint64_t)img.width * (uint64_t)img.height > UR_IMAGE_MAX_PIXELS || !img.rgba)
        abort();
    size_t n = (size_t)img.width * (size_t)img.height;
    for (size_t i = 0; i < n; i++)
        if (img.rgba[i * 4 + 3] != 255) abort();
    ug_image again;
    if (ur_image_decode(data, size, &again, err) != UG_OK || again.width != img.width ||
        again.height != img.height || memcmp(again.rgba, img.rgba, n * 4))
        abort();
    ug_image_free(&again);
    ug_image_free(&img);
    return 0;
}
