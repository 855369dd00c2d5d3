/*
 * ur_jpeg_encode.h - JPEG encoding through libjpeg-turbo's libjpeg API: the
 * GLB's baked ground texture (ur_gltf.h). The decoder is ur_image.h's
 * ur_jpeg_decode.
 *
 * One fixed set of settings, so the same pixels give the same bytes on every
 * run and machine with the same libjpeg-turbo version (its integer paths,
 * SIMD or not, give identical output):
 *  - baseline sequential JPEG (SOF0), JFIF 1.01 APP0 marker with density
 *    1:1 and no thumbnail, no other markers (no EXIF, no ICC profile, no
 *    comment);
 *  - YCbCr from RGB (libjpeg's integer conversion), chroma subsampled 2x2
 *    (4:2:0: Y h2v2, Cb and Cr h1v1; libjpeg's box average of each 2 x 2
 *    block, no input smoothing);
 *  - the Annex K quantisation tables scaled to `quality` (jpeg_set_quality,
 *    force_baseline: every entry in 1..255);
 *  - the accurate integer forward DCT (JDCT_ISLOW; never the float DCT,
 *    whose results differ between SIMD and C);
 *  - optimal Huffman tables computed for the image (optimize_coding: a
 *    second pass over the coefficients, about 5-10 % smaller);
 *  - no restart markers.
 * Thread-safe (no shared state).
 */
#ifndef UR_JPEG_ENCODE_H
#define UR_JPEG_ENCODE_H

#include <stddef.h>
#include <stdint.h>
#include "ug.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The quality of the GLB's ground texture (docs/formats.md, "The baked
 * ground texture": measured against the lossless bake on the default scene,
 * 2048 x 2048: 1.16 MB at 37.0 dB PSNR; 85 gives 0.88 MB at 35.9 dB, 95
 * 1.73 MB at 38.9 dB). */
#define UR_JPEG_GROUND_QUALITY 90

/* Largest side the encoder takes (the JPEG format allows 65535; the GLB's
 * textures are at most 4096). */
#define UR_JPEG_ENCODE_MAX_DIM 16384

/* Encode width x height pixels of 4 bytes each (R, G, B and one byte that is
 * ignored: RGBA with its alpha dropped), rows `stride` bytes apart, top row
 * first, as a JPEG with the settings above at `quality` (1..100).
 * *jpeg is malloc'd (caller frees), *len its size. UG_OK, or
 * UG_ERR_INVALID (sizes, stride, quality), UG_ERR_NOMEM, with a message in
 * err (UG_ERR_SIZE bytes, may be NULL) starting "jpeg: "; on failure *jpeg
 * is NULL and *len 0. */
ug_status ur_jpeg_encode_rgbx(const uint8_t *rgbx, int width, int height, size_t stride, int quality,
                              uint8_t **jpeg, size_t *len, char *err);

#ifdef __cplusplus
}
#endif
#endif /* UR_JPEG_ENCODE_H */
