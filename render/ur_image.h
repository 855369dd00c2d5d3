/*
 * ur_image.h - texture image files: PNG and JPEG, told apart by their bytes
 * (never by a name or a declared type), decoded into the generation
 * library's ug_image (RGBA8, top row first, straight alpha), the type the
 * PNG decoder produces. Pure C, no GL; deterministic (libjpeg-turbo's
 * default integer IDCT and "fancy" upsampling give the same pixels for the
 * same bytes on every run and machine with the same library version).
 *
 * Outside input: every limit below is checked before anything sized by the
 * input is allocated. Errors: ug_status and a message in err (UG_ERR_SIZE
 * bytes, may be NULL), starting "png: ", "jpeg: " or "image: ". On failure `out` is
 * left zeroed. Thread-safe (no shared state).
 */
#ifndef UR_IMAGE_H
#define UR_IMAGE_H

#include <stddef.h>
#include <stdint.h>
#include "ug.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Limits of a texture file (both formats): the encoded size, pixels per
 * side, and the pixel budget (width * height, so at most 64 MiB decoded). */
#define UR_IMAGE_MAX_BYTES UG_MAP_MAX_BYTES       /* 16 MiB */
#define UR_IMAGE_MAX_DIM UG_MAP_MAX_DIM           /* 4096 */
#define UR_IMAGE_MAX_PIXELS (1u << 24)            /* 4096 * 4096 */

/* JPEG only: progressive files may not have more scans than this (each scan
 * is a pass over the whole image; a file of thousands of tiny scans would
 * otherwise cost minutes), and libjpeg's own working memory (coefficient
 * buffers of progressive files, at most 4096 x 4096 x 3 x 2 bytes) is
 * capped at UR_JPEG_MAX_MEMORY. */
#define UR_JPEG_MAX_SCANS 100
#define UR_JPEG_MAX_MEMORY (128u << 20)

typedef enum ur_image_format {
    UR_IMAGE_UNKNOWN = 0,
    UR_IMAGE_PNG,       /* 89 50 4E 47 0D 0A 1A 0A */
    UR_IMAGE_JPEG       /* FF D8 FF (SOI, then a marker) */
} ur_image_format;

/* The format of a file by its first bytes. */
ur_image_format ur_image_sniff(const void *data, size_t len);
/* "image/png", "image/jpeg"; NULL for UR_IMAGE_UNKNOWN. */
const char *ur_image_content_type(ur_image_format f);

/* Decode a PNG or a JPEG, whichever the bytes are (ug_png_decode or
 * ur_jpeg_decode). UG_ERR_FORMAT for anything else. */
ug_status ur_image_decode(const void *data, size_t len, ug_image *out, char *err);

/* Decode a JPEG (baseline, extended or progressive; greyscale or YCbCr/RGB;
 * 8-bit samples) with libjpeg-turbo into RGBA8 with alpha 255. Rejected:
 * not a JPEG (UG_ERR_FORMAT), over UR_IMAGE_MAX_BYTES, a side over
 * UR_IMAGE_MAX_DIM or more than UR_IMAGE_MAX_PIXELS pixels (UG_ERR_LIMIT,
 * read from the frame header before any pixel buffer exists), CMYK/YCCK or
 * other component counts than 1 or 3 (UG_ERR_FORMAT), more than
 * UR_JPEG_MAX_SCANS scans (UG_ERR_LIMIT), and every libjpeg error or
 * warning (truncation, corrupt entropy data, extraneous bytes: the library
 * would otherwise fill the rest with grey) as UG_ERR_CORRUPT. Bytes after
 * the EOI marker are ignored (cameras append data there); EXIF orientation
 * is not applied. */
ug_status ur_jpeg_decode(const void *data, size_t len, ug_image *out, char *err);

#ifdef __cplusplus
}
#endif
#endif /* UR_IMAGE_H */
