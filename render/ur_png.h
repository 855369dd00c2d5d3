/*
 * ur_png.h - PNG helpers for the renderer's assets (libpng), private to
 * render/: encode generated textures, decode user-supplied or fetched ones.
 */
#ifndef UR_PNG_H
#define UR_PNG_H

#include <stddef.h>
#include <stdint.h>

#define UR_PNG_MAX_DIM 4096           /* texture side limit */
#define UR_PNG_MAX_BYTES (64u << 20)  /* encoded size limit */

/* Encode RGBA8 (top row first). *out malloc'd. level: zlib 0-9. 0 or -1. */
int ur_png_encode(const uint8_t *rgba, int w, int h, int level, uint8_t **out, size_t *len, char *err,
                  size_t errsz);
/* Decode any PNG to RGBA8, rejecting sides over UR_PNG_MAX_DIM before
 * allocating. *rgba malloc'd. 0 or -1 with a message. */
int ur_png_decode(const uint8_t *data, size_t len, uint8_t **rgba, int *w, int *h, char *err,
                  size_t errsz);

#endif
