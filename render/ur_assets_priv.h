/*
 * ur_assets_priv.h - what the renderer reads from an ur_assets beyond the
 * public file API: decoded texture pixels. Private to render/.
 */
#ifndef UR_ASSETS_PRIV_H
#define UR_ASSETS_PRIV_H

#include <stdint.h>
#include "ur_assets.h"

typedef struct ur_texture {
    int width, height;
    uint8_t *rgba;   /* RGBA8, top row first, straight alpha */
} ur_texture;

/* Decoded texture by name ("moss", "soil", "rock", "bark", "leaf_bush",
 * "leaf_shrub"); NULL when unknown. Borrowed for the life of `a`. */
const ur_texture *ur_assets_texture(const ur_assets *a, const char *name);

#endif
