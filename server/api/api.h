/*
 * api.h - the REST API of Understory (docs/api.md, server/openapi.json): the
 * route table the HTTP layer serves, and its handlers, which turn requests
 * into service calls (svc.h) and service results into replies
 * (http_reply.h).
 *
 * Adding an endpoint = one row in routes.c + one handler + its test (the
 * route test checks the row against openapi.json and docs/api.md).
 */
#ifndef API_H
#define API_H

#include <stddef.h>

#include "http.h"
#include "http_reply.h"
#include "svc.h"

/* The state the handlers share (http_app(r)). */
typedef struct api api;

typedef struct api_desc {
    svc *svc;
    const char *web_root;        /* files for / and /web/ (NULL or missing: 404) */
    const char *vendor_root;     /* node_modules for /vendor/ */
} api_desc;

api *api_create(const api_desc *d);
void api_destroy(api *a);   /* NULL ok */
/* The HTTP server, once started: /readyz says "stopping" while it drains,
 * /metrics counts its requests in flight, connections and upload bytes
 * (upload_memory: the budget it was given, http_desc.upload_memory). */
void api_set_http(api *a, http_server *h, uint64_t upload_memory);

/* The route table (routes.c) and its metric labels. */
extern const http_route api_routes[];
extern const size_t api_nroutes;
/* The distinct metric labels of api_routes (for svc_desc.route_labels). */
size_t api_route_labels(const char **labels, size_t max);

/* http_desc hooks: count requests and rejected uploads in the metrics. */
void api_on_done(void *app, const http_route *route, unsigned status, double seconds);
void api_on_body_rejected(void *app);

/* Every error code a handler can answer with (the docs test reads it
 * together with http_layer_codes), NULL-terminated. */
extern const char *const api_error_codes[];

/* The OpenAPI document, embedded at build time (server/openapi.json). */
extern const unsigned char srv_openapi_json[];
extern const unsigned long srv_openapi_json_len;

/* ---- for the handlers (api_*.c) */

svc *api_svc(const http_req *r);
/* Answer a service error with its HTTP status and code (status.c: the one
 * mapping). */
http_outcome api_fail(http_req *r, svc_status st, const char *msg);
unsigned api_http_status(svc_status st);

#define API_CC_IMMUTABLE "public, max-age=31536000, immutable"
#define API_CC_SHORT "public, max-age=60"

/* Handlers, by file. */
http_outcome api_healthz(http_req *r);          /* health.c */
http_outcome api_readyz(http_req *r);
http_outcome api_metrics(http_req *r);
http_outcome api_openapi(http_req *r);
http_outcome api_upload_list(http_req *r);      /* uploads.c; arg: svc_bucket */
http_outcome api_map_post(http_req *r);
http_outcome api_recipe_post(http_req *r);
http_outcome api_upload_get(http_req *r);       /* arg: svc_bucket */
http_outcome api_scene_part(http_req *r);       /* scenes.c; arg: the part (int) */
http_outcome api_scene_instances(http_req *r);
http_outcome api_render(http_req *r);           /* render.c: render.png */
http_outcome api_scene_glb(http_req *r);        /* render.c: scene.glb */
http_outcome api_tile_part(http_req *r);        /* worlds.c; arg: the part (int) */
http_outcome api_tile_instances(http_req *r);
http_outcome api_world_render(http_req *r);
enum { API_STATIC_ROOT, API_STATIC_WEB, API_STATIC_VENDOR };   /* api_static_file's arg */
http_outcome api_static_file(http_req *r);      /* static.c: /, /web/, /vendor/ */
http_outcome api_asset(http_req *r);            /* /assets/... */
http_outcome api_asset_file_list(http_req *r);  /* assets.c: /v1/assets/files, /v1/assets/packs */
http_outcome api_asset_file_post(http_req *r);
http_outcome api_asset_file_get(http_req *r);
http_outcome api_pack_list(http_req *r);
http_outcome api_pack_post(http_req *r);
http_outcome api_pack_get(http_req *r);
http_outcome api_pack_model(http_req *r);
/* assets.c: the assets= query of a consumer: 0 with *id NULL (absent) or a
 * 64-hex pack id, or -1 with *out answered (empty: 400, malformed: 404). */
int api_assets_param(http_req *r, const char **id, http_outcome *out);

/* static.c's state inside api */
typedef struct api_static api_static;
api_static *api_static_create(const char *web_root, const char *vendor_root);
void api_static_destroy(api_static *st);
api_static *api_statics(const http_req *r);

/* A scene's or a world tile's part (a ug_blob or SVC_PART_MANIFEST) as an
 * answer (scenes.c, worlds.c): its two validators (plain and gzip), made
 * from the text of its inputs, and its Cache-Control (immutable when both
 * map and recipe are named by content id). */
typedef struct api_part {
    int part;
    char plain[48], gz[48];
    const char *cache_control;
} api_part;
void api_part_init(api_part *p, int part, const char *inputs, size_t len, int immutable);
/* 304 when If-None-Match names one of p's validators: 1 with *out answered
 * (a "*" proves nothing about whether the scene exists: 0). */
int api_part_not_modified(http_req *r, const api_part *p, http_outcome *out);
/* 200 with the part's bytes (blob shared with the cache, released by the
 * reply; is_gz: they are the gzip representation). */
http_outcome api_part_reply(http_req *r, const api_part *p, svc_blob *blob, int is_gz);

/* Park a request until the service's background start has ended (assets,
 * render threads); resume is called then. Returns HTTP_SUSPENDED, or
 * HTTP_DONE after calling resume at once when already ready. */
http_outcome api_after_start(http_req *r, http_handler resume);

#endif
