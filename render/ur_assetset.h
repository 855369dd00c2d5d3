/*
 * ur_assetset.h - what a renderer draws an asset pack with: for each slot
 * the pack names, the file fetched by id (through the caller's callback:
 * the library knows no store), checked against the slot's rules, decoded
 * and prepared (texture mip chains; models triangulated, turned Z-up and
 * scaled); every other slot falls back to the built-in asset. Pure C, no GL.
 *
 * Sets are immutable and reference-counted, and may be shared between
 * threads; what they hold lives in an ur_asset_cache (shared, bounded),
 * pinned while the set lives. A renderer uploads a set once per context
 * and keeps a bounded number of them (ur_renderer_use_assets, ur.h).
 *
 * The same code checks uploads: ur_asset_file_check for one file (the
 * upload of a texture or model), ur_assetset_create for a pack (its files
 * exist, have the right kind, pass their slot's rules; the report's
 * warnings say where a model looks wrong for its slot).
 *
 * Slot rules and the model warnings: docs/assets.md, "Asset packs".
 */
#ifndef UR_ASSETSET_H
#define UR_ASSETSET_H

#include <stddef.h>
#include <stdint.h>
#include "ug.h"
#include "ur_asset_cache.h"
#include "ur_pack.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Fetch a stored file by id (64 hex digits). Returns 0 with *data
 * (malloc'd; the library frees it) and *len, 1 when there is no such file,
 * -1 on any other failure (the store is unavailable) with a message in err
 * (256 bytes). Called from whichever thread builds a set: must be
 * thread-safe when sets are built on several threads. */
typedef int (*ur_file_fetch_fn)(void *user, const char *id, uint8_t **data, size_t *len, char *err);

/* Outcomes, for the caller's status codes (HTTP in brackets: a suggestion). */
typedef enum ur_asset_status {
    UR_ASSET_OK = 0,
    UR_ASSET_INVALID = 1,      /* bad arguments, an invalid pack, or an unknown content type [400] */
    UR_ASSET_MISSING = 2,      /* a file the pack names is not stored [422] */
    UR_ASSET_BAD_FILE = 3,     /* a file does not decode, is over a limit, is of the wrong kind for its
                                  slot or breaks the slot's rules [422; 400 or 413 for an upload] */
    UR_ASSET_UNAVAILABLE = 4,  /* the fetch callback failed [503] */
    UR_ASSET_NOMEM = 5         /* [503] */
} ur_asset_status;

/* ------------------------------------------------------------- one file */

typedef enum ur_file_kind { UR_FILE_UNKNOWN = 0, UR_FILE_PNG, UR_FILE_JPEG, UR_FILE_OBJ } ur_file_kind;

typedef struct ur_file_info {
    ur_file_kind kind;
    int width, height;        /* images */
    int transparent_permille; /* images: texels with alpha < 128, per mille (0 for JPEG) */
    int vertices, triangles;  /* models: distinct vertices, triangles kept */
    int degenerate;           /* models: degenerate triangles dropped */
    int polygons;             /* models: f statements */
    float lo[3], hi[3];       /* models: bounds as written in the file (no up / scale) */
} ur_file_info;

/* Check an upload: content_type "image/png", "image/jpeg" or "model/obj"
 * (parameters after ';' and case ignored) must be what the bytes are (told
 * by content: an image's signature; an OBJ must not be an image), and the
 * file must decode within the limits (ur_image.h, ur_models.h). Returns
 * UR_ASSET_OK with *info (may be NULL), UR_ASSET_INVALID for another
 * content type, UR_ASSET_BAD_FILE with err (UG_ERR_SIZE bytes) otherwise.
 * Decodes the whole file: a 4096 x 4096 JPEG takes a few hundred ms. */
int ur_asset_file_check(const void *data, size_t len, const char *content_type, ur_file_info *info,
                        char *err);

/* ------------------------------------------------------------- a set */

#define UR_ASSETSET_MAX_WARNINGS 16

typedef struct ur_asset_warning {
    char slot[24];            /* "models.tree", "textures.bark" */
    char message[232];
} ur_asset_warning;

/* What building a set found, per slot (zeros for built-in slots). */
typedef struct ur_assetset_report {
    char failed_slot[24];     /* the slot of a failure ("" when none or not slot-bound) */
    int warning_count;        /* <= UR_ASSETSET_MAX_WARNINGS */
    ur_asset_warning warning[UR_ASSETSET_MAX_WARNINGS];
    struct { ur_file_kind kind; int width, height; } texture[UR_PACK_TEXTURES];
    struct {
        int vertices, triangles, degenerate;
        float lo[3], hi[3];   /* metres, after "up" and "scale": what the renderer draws */
    } model[UR_PACK_MODELS];
    int cache_hits, cache_misses;   /* slots found decoded / decoded now */
} ur_assetset_report;

typedef struct ur_assetset ur_assetset;

typedef struct ur_assetset_desc {
    const ur_pack *pack;        /* required (copied) */
    ur_file_fetch_fn fetch;     /* required unless the pack is empty */
    void *fetch_user;
    ur_asset_cache *cache;      /* shared cache; NULL = a private one freed with the set */
} ur_assetset_desc;

/* Build the set of a pack. Returns UR_ASSET_OK with *out (release it), or
 * a status with err (UG_ERR_SIZE bytes) naming the slot and the file, and
 * report->failed_slot. report (may be NULL) is filled either way. Decoding
 * happens once per file and decoding in the cache (concurrent builds of the
 * same file wait for one decode). Deterministic: the same pack and files
 * give the same set. */
int ur_assetset_create(const ur_assetset_desc *desc, ur_assetset **out, ur_assetset_report *report, char *err);
ur_assetset *ur_assetset_retain(ur_assetset *s);   /* returns s; NULL ok */
void ur_assetset_release(ur_assetset *s);          /* NULL ok; the last release unpins the entries */

/* The pack id (64 hex digits) and the pack. */
const char *ur_assetset_id(const ur_assetset *s);
const ur_pack *ur_assetset_pack(const ur_assetset *s);

/* Texture slot i as the set draws it: 1 with `img` viewing the decoded
 * image (borrowed for the set's life; alpha forced to 255 for the opaque
 * slots), 0 when the slot is built-in. */
int ur_assetset_image(const ur_assetset *s, int i, ug_image *img);
/* Model slot k as the set draws it (Z up, metres): 1 with vertex_count
 * vertices of 8 floats (position, normal, uv) and index_count indices
 * (borrowed), 0 when the slot is built-in. */
int ur_assetset_model(const ur_assetset *s, int k, const float **vertices, int *vertex_count,
                      const uint32_t **indices, int *index_count);

#ifdef __cplusplus
}
#endif
#endif /* UR_ASSETSET_H */
