/*
 * ur_texgen.h - the project's own procedural textures (no photographs).
 * Deterministic: the same bytes on every run and machine (integer hashing,
 * float arithmetic without libm transcendental functions, no FMA).
 * Private to render/; the files and their conventions are in docs/assets.md.
 */
#ifndef UR_TEXGEN_H
#define UR_TEXGEN_H

#include <stdint.h>

/* Texture names, in the order of ur_texgen_name(i): "moss", "soil", "rock",
 * "bark", "leaf_bush", "leaf_shrub". */
#define UR_TEXGEN_COUNT 6
const char *ur_texgen_name(int i);

/* Generate texture `name` as RGBA8 (top row first, straight alpha).
 * *rgba is malloc'd (caller frees). Returns 0, or -1 for an unknown name or
 * allocation failure. */
int ur_texgen(const char *name, int *width, int *height, uint8_t **rgba);

#endif
