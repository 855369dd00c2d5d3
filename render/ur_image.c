/*
 * ur_image.c - texture files by content: PNG through the generation
 * library's hardened decoder (gen/png.c), JPEG through ur_jpeg.c
 * (ur_image.h).
 */
#include <stdio.h>
#include <string.h>

#include "ur_image.h"

ur_image_format ur_image_sniff(const void *data, size_t len)
{
    static const uint8_t png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    const uint8_t *p = data;
    if (!p) return UR_IMAGE_UNKNOWN;
    if (len >= 8 && !memcmp(p, png, 8)) return UR_IMAGE_PNG;
    if (len >= 3 && p[0] == 0xff && p[1] == 0xd8 && p[2] == 0xff) return UR_IMAGE_JPEG;
    return UR_IMAGE_UNKNOWN;
}

const char *ur_image_content_type(ur_image_format f)
{
    switch (f) {
    case UR_IMAGE_PNG: return "image/png";
    case UR_IMAGE_JPEG: return "image/jpeg";
    default: return NULL;
    }
}

ug_status ur_image_decode(const void *data, size_t len, ug_image *out, char *err)
{
    switch (ur_image_sniff(data, len)) {
    case UR_IMAGE_PNG: {
        ug_status st = ug_png_decode(data, len, out, err);
        /* the PNG decoder's own cap is the same 4096 per side; the pixel
         * budget is implied by it, checked here so the contract holds if
         * either ever changes */
        if (st == UG_OK && (uint64_t)out->width * (uint64_t)out->height > UR_IMAGE_MAX_PIXELS) {
            ug_errf(err, "png: image is %dx%d, more than %u pixels", out->width,
                    out->height, (unsigned)UR_IMAGE_MAX_PIXELS);
            ug_image_free(out);
            return UG_ERR_LIMIT;
        }
        return st;
    }
    case UR_IMAGE_JPEG: return ur_jpeg_decode(data, len, out, err);
    default:
        if (out) memset(out, 0, sizeof *out);
        ug_errf(err, "image: neither a PNG nor a JPEG file (by its first bytes)");
        return UG_ERR_FORMAT;
    }
}
