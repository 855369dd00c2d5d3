/*
 * vw_assets.h - the viewer's asset pack (--assets ID, docs/viewer.md): the
 * pack and its files fetched from the server (GET /v1/assets/packs/ID, then
 * GET /v1/assets/files/<id> for each file it names), checked and decoded by
 * the renderer's own code (ur_assetset_create, the server's checks), into a
 * set the renderer draws with (ur_renderer_use_assets): the same textures,
 * mip chains and models as the server's render.png?assets=ID.
 */
#ifndef VW_ASSETS_H
#define VW_ASSETS_H

#include "ur_assetset.h"
#include "vw_http.h"

/* A pack id is 64 lowercase hex digits (ur_pack_is_id). */
int vw_assets_valid_id(const char *id);

/* Fetch pack `pack_id` from `server` and build its set (*out: release with
 * ur_assetset_release). 0, or -1 with err (UG_ERR_SIZE bytes) naming the
 * URL or the slot. Blocking: the loader's worker thread calls it. */
int vw_assets_load(const vw_http_desc *http, const char *server, const char *pack_id, ur_assetset **out,
                   char *err);

#endif
