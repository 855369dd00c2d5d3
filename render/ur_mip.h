/*
 * ur_mip.h - texture mip chains on the CPU (deterministic: the same bytes
 * on every driver, which GL's glGenerateMipmap does not promise): a 2x2 box
 * filter with alpha-weighted colour; for alpha-masked textures the alpha of
 * each level is rescaled so the share of texels passing the alpha cut (0.5)
 * stays that of level 0 (distant leaves keep their coverage instead of
 * fading). Any size (odd sides clamp at the edge), down to 1x1. Pure C,
 * no GL. Private to render/ (docs/rendering.md, "Textures").
 */
#ifndef UR_MIP_H
#define UR_MIP_H

#include <stddef.h>
#include <stdint.h>

#define UR_MIP_MAX_LEVELS 14   /* 4096 -> 1: 13 levels after level 0 */

typedef struct ur_mip_level {
    int width, height;
    const uint8_t *rgba;      /* RGBA8, top row first */
} ur_mip_level;

typedef struct ur_mips {
    int count;                        /* levels, level[0] the image itself */
    ur_mip_level level[UR_MIP_MAX_LEVELS];
    uint8_t *storage;                 /* levels 1.., one allocation (owned) */
    size_t bytes;                     /* of every level, level 0 included */
} ur_mips;

/* Build levels 1.. of an RGBA8 image of w x h (1..4096 each); level[0]
 * borrows `rgba`, which must outlive the chain. Returns 0, or -1 (out of
 * memory or bad size; *out zeroed). */
int ur_mips_build(const uint8_t *rgba, int w, int h, int alpha_mask, ur_mips *out);
void ur_mips_free(ur_mips *m);   /* frees the storage; NULL ok */

#endif
