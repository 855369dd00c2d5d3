/*
 * srv_static.h - files for the web page: GET /, /web/<path>, /vendor/<pkg>/<path>
 * (node_modules packages on an allowlist) and the renderer's assets
 * (/assets/index.json, /assets/<path> from ur_assets).
 *
 * Paths arrive as decoded segments already free of "", ".", "..", '/', NUL and
 * control characters (srv_http.c); here a file must also resolve (realpath)
 * inside its root, be a regular file, and not be hidden (no segment starting
 * with '.'). Every file gets a strong ETag (SHA-256 of its bytes) and
 * "Cache-Control: public, max-age=60" (revalidate with If-None-Match).
 */
#ifndef SRV_STATIC_H
#define SRV_STATIC_H

#include "srv_http.h"

typedef struct srv_static srv_static;

/* Roots may be missing (those routes answer 404). */
srv_static *srv_static_create(const char *web_root, const char *vendor_root);
/* Attach the assets once loaded (before any asset request is served); NULL
 * assets make the asset routes answer 503 with assets_error. */
void srv_static_set_assets(srv_static *st, const ur_assets *assets, const char *assets_error);
void srv_static_destroy(srv_static *st);   /* NULL ok */

enum MHD_Result srv_static_handle(srv_request *r);   /* ROOT, WEB, VENDOR, ASSETS routes */

#endif
