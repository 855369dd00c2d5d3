/*
 * ur_pack.h - asset packs: the small JSON document that names, per slot, a
 * stored file by id; every slot it does not name keeps the built-in asset.
 *
 *   {"textures": {"moss": ID, "soil": ID, "rock": ID, "bark": ID,
 *                 "leaf_bush": ID, "leaf_shrub": ID},
 *    "models": {"sapling": {"file": ID, "up": "z", "scale": 1}, "bush": ...,
 *               "shrub": ..., "tree": ...}}
 *
 * Any subset of the slots (the empty pack is the built-in look). ID is the
 * lowercase hex SHA-256 of the file's bytes (64 digits), as the upload
 * answered. Pure C (cJSON), no GL, no files, no globals; thread-safe.
 * The format, the rules and the canonical form byte by byte:
 * docs/assets.md, "Asset packs".
 *
 * Errors: ug_status and a message in err (UG_ERR_SIZE bytes, may be NULL)
 * naming the field ("models.tree.scale: expected a number in [0.0001,
 * 10000], got 0").
 */
#ifndef UR_PACK_H
#define UR_PACK_H

#include <stddef.h>
#include <stdint.h>
#include "ug.h"

#ifdef __cplusplus
extern "C" {
#endif

#define UR_PACK_TEXTURES 6        /* moss, soil, rock, bark, leaf_bush, leaf_shrub */
#define UR_PACK_MODELS 4          /* sapling, bush, shrub, tree (ug_kind order) */
#define UR_PACK_MAX_BYTES (16u << 10)
#define UR_PACK_SCALE_MIN 0.0001f
#define UR_PACK_SCALE_MAX 10000.0f
#define UR_FILE_ID_LEN 64         /* hex digits of a file or pack id */

typedef struct ur_pack_model {
    char file[UR_FILE_ID_LEN + 1];   /* "" = the built-in model */
    int up_y;                        /* "up": 0 = "z" (the default), 1 = "y" */
    float scale;                     /* "scale": default 1, in [UR_PACK_SCALE_MIN, UR_PACK_SCALE_MAX] */
} ur_pack_model;

typedef struct ur_pack {
    char texture[UR_PACK_TEXTURES][UR_FILE_ID_LEN + 1];   /* "" = the built-in texture */
    ur_pack_model model[UR_PACK_MODELS];
} ur_pack;

/* The empty pack (every slot built-in, scales 1, up "z"). */
void ur_pack_init(ur_pack *p);

/* Slot names: texture i ("moss", ... "leaf_shrub"), model k ("sapling",
 * ... "tree"); NULL out of range. Index by name: -1 when unknown. */
const char *ur_pack_texture_name(int i);
const char *ur_pack_model_name(int k);
int ur_pack_texture_index(const char *name);
int ur_pack_model_index(const char *name);
/* Texture slots whose image must carry an alpha mask: leaf_bush, leaf_shrub. */
int ur_pack_texture_needs_alpha(int i);

/* 1 when s is a file or pack id: exactly 64 lowercase hex digits. */
int ur_pack_is_id(const char *s);

/* Parse and validate a pack document (at most UR_PACK_MAX_BYTES of JSON,
 * an object with the optional keys "textures" and "models"). Rejected with
 * the field named: unknown keys at any level, duplicate keys, wrong types,
 * ids that are not 64 lowercase hex digits, "up" other than "y" or "z",
 * "scale" outside [UR_PACK_SCALE_MIN, UR_PACK_SCALE_MAX], a model without
 * "file", NUL bytes, trailing data. On failure *out is the empty pack. */
ug_status ur_pack_parse(const char *json, size_t len, ur_pack *out, char *err);

/* Validate a pack built in C (the rules of ur_pack_parse). */
ug_status ur_pack_validate(const ur_pack *p, char *err);

/* The canonical JSON of a pack (malloc'd, NUL-terminated, no newline):
 * no whitespace, "textures" then "models" (both always present), named
 * slots only, in the order of the slot lists above, each model as
 * {"file":ID,"up":"y"|"z","scale":N} with N the shortest decimal that reads
 * back as the same float32 (integers without a point: 1, 0.5, 0.0254).
 * Equal packs give equal bytes, whatever the input's key order, spacing or
 * defaults left out. NULL when out of memory or the pack is invalid. */
char *ur_pack_to_json(const ur_pack *p);

/* The pack id: lowercase hex SHA-256 of ur_pack_to_json(p); out[65].
 * Returns 0, or -1 (out = "") when the pack is invalid or out of memory. */
int ur_pack_id(const ur_pack *p, char out[65]);

/* 1 when no slot is named (the built-in look). */
int ur_pack_is_empty(const ur_pack *p);

#ifdef __cplusplus
}
#endif
#endif /* UR_PACK_H */
