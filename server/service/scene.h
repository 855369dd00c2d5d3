/*
 * srv_scene.h - generated scenes as cache values: the ug_scene plus its
 * serialised blobs and manifests, each kept as ready-made libmicrohttpd
 * responses (plain and gzip, immutable or revalidated) so that a cached
 * request allocates nothing and copies nothing.
 *
 * Key: (seed, map id, recipe id) with ids resolved ("default" -> the content
 * id of the built-in map / recipe). Production is single-flight through
 * svc_cache; decoded maps are cached too ("m:<id>").
 */
#ifndef SRV_SCENE_H
#define SRV_SCENE_H

#include <microhttpd.h>
#include <stdint.h>

#include "cache.h"
#include "srv_server.h"
#include "ug.h"

#define SRV_CC_IMMUTABLE "public, max-age=31536000, immutable"
#define SRV_CC_SHORT "public, max-age=60"

/* What a request names: ids as given ("default" or 64 hex). */
typedef struct srv_scene_ref {
    uint32_t seed;
    const char *map;        /* as given */
    const char *recipe;     /* as given */
    char map_id[65];        /* resolved */
    char recipe_id[65];
    int variant;            /* bit 0: map given as "default", bit 1: recipe given as "default" */
} srv_scene_ref;

/* Index of the manifest among the servable parts (after the blobs). */
#define SRV_PART_MANIFEST UG_BLOB_COUNT

/* 1 if s is "default" or 64 lowercase hex digits. */
int srv_valid_id(const char *s);

/* Resolve names; 0, or 404 with msg when a name is malformed. */
int srv_scene_resolve(srv_server *s, srv_scene_ref *ref, char *msg, size_t msg_size);

/* A referenced cache entry holding the scene (generating it if needed), or
 * NULL with *status (404 unknown map/recipe, 500, 503) and msg. */
svc_cache_entry *srv_scene_acquire(srv_server *s, const srv_scene_ref *ref, int *status, char *msg,
                                   size_t msg_size);
const ug_scene *srv_scene_get(const svc_cache_entry *e);

/* The ready-made response for one part (a ug_blob or SRV_PART_MANIFEST) in
 * one variant; NULL with msg on failure. etag receives the validator of the
 * returned representation. Borrowed: valid while the entry is referenced. */
struct MHD_Response *srv_scene_response(srv_server *s, svc_cache_entry *e, const srv_scene_ref *ref,
                                        int part, int gzip, char etag[48], char *msg,
                                        size_t msg_size);
/* Both validators of a part (plain and gzip), for If-None-Match. */
void srv_scene_etags(const srv_scene_ref *ref, int part, char plain[48], char gz[48]);

/* Decoded map by resolved id (cached "m:<id>"). Returns the image, or NULL
 * with status/msg; *hold receives the cache reference to release with
 * svc_cache_release (NULL for the built-in map). */
const ug_image *srv_map_acquire(srv_server *s, const char *map_id, svc_cache_entry **hold,
                                int *status, char *msg, size_t msg_size);

#endif
