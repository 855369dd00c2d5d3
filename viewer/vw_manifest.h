/*
 * vw_manifest.h - the scene manifest as the viewer reads it (the JSON of
 * ug_manifest_json(), docs/formats.md), checked before any blob is fetched:
 * grid and counts within the library's limits, and every blob's declared byte
 * size equal to what its shape implies (grids: width * height * 4; instance
 * buffers: count * 64), so a blob can be validated against it after download.
 */
#ifndef VW_MANIFEST_H
#define VW_MANIFEST_H

#include <stddef.h>
#include <stdint.h>

#include "ug.h"

/* Manifests are small; anything bigger is refused unread. */
#define VW_MANIFEST_MAX_BYTES (1u << 20)
#define VW_URL_MAX 2048

typedef struct vw_manifest_blob {
    char url[VW_URL_MAX];   /* as written in the manifest (may be relative) */
    size_t bytes;           /* declared size, checked against the shape */
} vw_manifest_blob;

typedef struct vw_manifest {
    uint32_t seed;
    char generator[64];          /* "understory-gen/<version>", e.g. "understory-gen/1" */
    char map[80], recipe[80];    /* "default" or 64-hex ids */
    float extent[2];
    int width, height;           /* grid */
    int count[UG_KIND_COUNT];    /* instances per kind */
    /* Grids (UG_BLOB_HEIGHT_F32 .. UG_BLOB_LEAF_LAYER_F32) and instance
     * buffers (UG_BLOB_INSTANCES + kind); UG_BLOB_HEIGHT_PNG unused. */
    vw_manifest_blob blob[UG_BLOB_COUNT];
} vw_manifest;

/* Parse and validate. Returns 0, or -1 with a message naming the field. */
int vw_manifest_parse(const char *json, size_t len, vw_manifest *m, char *err);

/* Absolute URL of a blob: `url` as is when it has a scheme, server origin +
 * url when it starts with '/', else the manifest's directory + url. Returns 0,
 * or -1 when it does not fit. */
int vw_manifest_resolve(const char *manifest_url, const char *url, char *out, size_t size);

#endif
