/* srv_api.c - the REST API: health, metrics, OpenAPI, maps, recipes, scenes,
 * blobs and renders (docs/api.md). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "headless.h"
#include "srv_http.h"
#include "srv_parse.h"
#include "srv_render.h"
#include "srv_scene.h"
#include "srv_static.h"

extern const unsigned char srv_openapi_json[];
extern const unsigned long srv_openapi_json_len;

#define ALLOW_GET "GET, HEAD, OPTIONS"
#define ALLOW_GET_POST "GET, HEAD, POST, OPTIONS"

static const char *const no_params[] = {NULL};
static const char *const scene_params[] = {"map", "recipe", NULL};
static const char *const render_params[] = {"map", "recipe", "width", "height", "t",
                                            "eye", "target", "fov", "ao", NULL};

size_t srv_api_body_limit(const srv_request *r)
{
    if (r->method != SRV_POST || r->trailing_slash)
        return 0;
    if (r->route == SRV_ROUTE_MAPS)
        return UG_MAP_MAX_BYTES;
    if (r->route == SRV_ROUTE_RECIPES)
        return UG_RECIPE_MAX_BYTES;
    return 0;
}

static int is_get(const srv_request *r)
{
    return r->method == SRV_GET || r->method == SRV_HEAD;
}

/* Values are parsed by srv_parse_seed/int/float/vec3 (srv_parse.c). */

/* ------------------------------------------------------------ health etc */

static enum MHD_Result handle_healthz(srv_request *r)
{
    srv_server *s = r->srv;
    if (!is_get(r))
        return srv_reply_method(r, ALLOW_GET);
    if (!srv_check_query(r, no_params))
        return MHD_YES;
    char buf[256];
    snprintf(buf, sizeof buf, "{\"status\":\"ok\",\"version\":\"%s\",\"uptime_s\":%.3f}\n",
             UG_GENERATOR_VERSION, srv_now() - s->started);
    return srv_reply_body(r, 200, "application/json", buf, strlen(buf), SRV_BODY_COPY, NULL,
                          "no-store", 0);
}

static enum MHD_Result handle_readyz(srv_request *r)
{
    srv_server *s = r->srv;
    if (!is_get(r))
        return srv_reply_method(r, ALLOW_GET);
    if (!srv_check_query(r, no_params))
        return MHD_YES;
    char err[UG_ERR_SIZE] = "";
    size_t cnt = 0;
    uint64_t bytes = 0;
    int store_ok = srv_store_stats(s->store, SRV_BUCKET_MAPS, &cnt, &bytes, err) == SRV_STORE_OK;
    int render_ok = srv_render_available(srv_server_render(s)) > 0;
    int stopping = atomic_load(&s->stopping);
    int starting = !atomic_load(&s->init_done);
    cJSON *root = cJSON_CreateObject();
    /* A store outage is shared by every replica: taking them all out of a
     * load balancer would stop the scenes that need no store (default map,
     * cached ones) too. So it reads "degraded" (200) like a missing renderer;
     * only starting and stopping are "not ready" (503). */
    cJSON_AddStringToObject(root, "status", stopping ? "stopping"
                                            : starting ? "starting"
                                            : store_ok && render_ok && s->assets ? "ready" : "degraded");
    cJSON_AddStringToObject(root, "version", UG_GENERATOR_VERSION);
    cJSON *st = cJSON_AddObjectToObject(root, "store");
    cJSON_AddStringToObject(st, "backend", srv_store_backend(s->store));
    cJSON_AddBoolToObject(st, "available", store_ok);
    if (!store_ok)
        cJSON_AddStringToObject(st, "error", err);
    cJSON *rd = cJSON_AddObjectToObject(root, "render");
    cJSON_AddBoolToObject(rd, "available", render_ok);
    cJSON_AddStringToObject(rd, "backend", render_ok ? srv_render_backend(srv_server_render(s)) : "none");
    cJSON_AddNumberToObject(rd, "threads", srv_render_available(srv_server_render(s)));
    if (!render_ok)
        cJSON_AddStringToObject(rd, "error", starting ? "starting" : srv_render_error(srv_server_render(s)));
    cJSON *as = cJSON_AddObjectToObject(root, "assets");
    cJSON_AddBoolToObject(as, "available", !starting && s->assets != NULL);
    if (starting || !s->assets)
        cJSON_AddStringToObject(as, "error", starting ? "starting" : s->assets_error);
    char *json = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    return srv_reply_json(r, !stopping && !starting ? 200 : 503, json, NULL, "no-store");
}

static enum MHD_Result handle_metrics(srv_request *r)
{
    srv_server *s = r->srv;
    if (!is_get(r))
        return srv_reply_method(r, ALLOW_GET);
    if (!srv_check_query(r, no_params))
        return MHD_YES;
    srv_metrics_gauges g;
    memset(&g, 0, sizeof g);
    srv_cache_stats cs;
    srv_cache_get_stats(s->cache, &cs);
    g.cache_bytes = cs.bytes;
    g.cache_entries = cs.entries;
    g.cache_capacity = cs.capacity;
    g.cache_evictions = cs.evictions;
    char err[UG_ERR_SIZE];
    size_t n = 0;
    uint64_t b = 0;
    if (srv_store_stats(s->store, SRV_BUCKET_MAPS, &n, &b, err) == SRV_STORE_OK) {
        g.maps_count = n;
        g.maps_bytes = b;
    }
    if (srv_store_stats(s->store, SRV_BUCKET_RECIPES, &n, &b, err) == SRV_STORE_OK) {
        g.recipes_count = n;
        g.recipes_bytes = b;
    }
    g.render_queue_depth = srv_render_depth(srv_server_render(s));
    g.render_queue_capacity = srv_render_capacity(srv_server_render(s));
    g.render_threads_ready = (uint64_t)srv_render_available(srv_server_render(s));
    int inflight = atomic_load(&s->inflight);
    g.inflight_requests = inflight > 0 ? (uint64_t)inflight : 0;
    char *text = srv_metrics_text(s->metrics, &g);
    if (!text)
        return srv_reply_error(r, 500, NULL, "out of memory");
    return srv_reply_body(r, 200, "text/plain; version=0.0.4; charset=utf-8", text, strlen(text),
                          SRV_BODY_FREE, NULL, "no-store", 1);
}

static enum MHD_Result handle_openapi(srv_request *r)
{
    if (!is_get(r))
        return srv_reply_method(r, ALLOW_GET);
    if (!srv_check_query(r, no_params))
        return MHD_YES;
    return srv_reply_body(r, 200, "application/json", (void *)srv_openapi_json,
                          srv_openapi_json_len, SRV_BODY_STATIC, r->srv->openapi_etag,
                          SRV_CC_SHORT, 1);
}

void srv_api_init(srv_server *s)
{
    srv_etag_of(srv_openapi_json, srv_openapi_json_len, s->openapi_etag);
}

/* ------------------------------------------------------------------ maps */

static int store_http(int st)
{
    switch (st) {
    case SRV_STORE_NOTFOUND: return 404;
    case SRV_STORE_FULL: return 507;
    case SRV_STORE_UNAVAILABLE: return 503;
    default: return 500;
    }
}

static const char *store_code(int st)
{
    switch (st) {
    case SRV_STORE_FULL: return "quota_exceeded";
    case SRV_STORE_UNAVAILABLE: return "store_unavailable";
    default: return "store_error";
    }
}

static enum MHD_Result handle_list(srv_request *r, srv_bucket b)
{
    srv_server *s = r->srv;
    if (!srv_check_query(r, no_params))
        return MHD_YES;
    char **ids = NULL;
    size_t n = 0;
    char err[UG_ERR_SIZE] = "";
    int st = srv_store_list(s->store, b, &ids, &n, err);
    if (st != SRV_STORE_OK)
        return srv_reply_error(r, (unsigned)store_http(st), store_code(st), "%s", err);
    const char *what = b == SRV_BUCKET_MAPS ? "maps" : "recipes";
    cJSON *root = cJSON_CreateObject();
    cJSON *arr = cJSON_AddArrayToObject(root, what);
    char url[128];
    cJSON *d = cJSON_CreateObject();
    cJSON_AddStringToObject(d, "id", "default");
    snprintf(url, sizeof url, "/v1/%s/default", what);
    cJSON_AddStringToObject(d, "url", url);
    cJSON_AddItemToArray(arr, d);
    for (size_t i = 0; i < n; i++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "id", ids[i]);
        snprintf(url, sizeof url, "/v1/%s/%s", what, ids[i]);
        cJSON_AddStringToObject(o, "url", url);
        cJSON_AddItemToArray(arr, o);
    }
    cJSON_AddNumberToObject(root, "count", (double)n + 1);
    srv_store_free_list(ids, n);
    char *json = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    return srv_reply_json(r, 200, json, NULL, "no-store");
}

static enum MHD_Result reply_created(srv_request *r, int existed, cJSON *root, const char *url)
{
    char *json = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    if (!json)
        return srv_reply_error(r, 500, NULL, "out of memory");
    size_t len = strlen(json);
    struct MHD_Response *resp = MHD_create_response_from_buffer_with_free_callback(len, json, free);
    if (!resp) {
        free(json);
        return srv_reply_error(r, 500, NULL, "out of memory");
    }
    srv_add_common_headers(resp);
    MHD_add_response_header(resp, "Content-Type", "application/json");
    MHD_add_response_header(resp, "Cache-Control", "no-store");
    MHD_add_response_header(resp, "Location", url);
    enum MHD_Result ret = srv_reply_response(r, existed ? 200 : 201, resp);
    MHD_destroy_response(resp);
    return ret;
}

static void image_free_cb(void *v)
{
    ug_image *img = v;
    ug_image_free(img);
    free(img);
}

static enum MHD_Result handle_map_upload(srv_request *r)
{
    srv_server *s = r->srv;
    if (!srv_check_query(r, no_params))
        return MHD_YES;
    if (r->body_len == 0)
        return srv_reply_error(r, 400, "empty_body", "empty body: POST the PNG file's bytes");
    ug_image *img = calloc(1, sizeof *img);
    char err[UG_ERR_SIZE] = "";
    ug_status gs = img ? ug_png_decode(r->body, r->body_len, img, err) : UG_ERR_NOMEM;
    if (gs != UG_OK) {
        free(img);
        if (gs == UG_ERR_FORMAT)
            return srv_reply_error(r, 415, "not_png", "not a PNG file: %s", err);
        if (gs == UG_ERR_NOMEM)
            return srv_reply_error(r, 503, NULL, "out of memory decoding the map");
        return srv_reply_error(r, 422, "bad_png", "unusable PNG: %s", err);
    }
    char id[65];
    ug_sha256_hex(r->body, r->body_len, id);
    int st = srv_store_put(s->store, SRV_BUCKET_MAPS, id, r->body, r->body_len, err);
    if (st != SRV_STORE_OK && st != SRV_STORE_EXISTS) {
        image_free_cb(img);
        fprintf(stderr, "STORE: map %s: %s\n", id, err);
        return srv_reply_error(r, (unsigned)store_http(st), store_code(st), "%s", err);
    }
    int w = img->width, h = img->height;
    /* The next scene with this map needs it decoded: keep it. */
    char key[80];
    snprintf(key, sizeof key, "m:%s", id);
    srv_cache_release(s->cache, srv_cache_put(s->cache, key, img,
                                              sizeof *img + (size_t)w * (size_t)h * 4, image_free_cb));
    char url[128];
    snprintf(url, sizeof url, "/v1/maps/%s", id);
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "id", id);
    cJSON_AddNumberToObject(root, "width", w);
    cJSON_AddNumberToObject(root, "height", h);
    cJSON_AddNumberToObject(root, "bytes", (double)r->body_len);
    cJSON_AddStringToObject(root, "url", url);
    return reply_created(r, st == SRV_STORE_EXISTS, root, url);
}

/* The start of GET /v1/{maps,recipes}/{id}: the route's shape, the method,
 * no query, the id's syntax. 1 = go on with *id; 0 = answered (*ret). */
static int object_id(srv_request *r, const char *what, const char **id, enum MHD_Result *ret)
{
    *ret = MHD_YES;
    if (r->nsegs != 3 || r->trailing_slash) {
        *ret = srv_reply_error(r, 404, NULL, "not found");
        return 0;
    }
    if (!is_get(r)) {
        *ret = srv_reply_method(r, ALLOW_GET);
        return 0;
    }
    if (!srv_check_query(r, no_params))
        return 0;
    *id = r->segs[2];
    if (!srv_valid_id(*id)) {
        *ret = srv_reply_error(r, 404, NULL, "%s '%.80s' not found (expected 'default' or a 64-hex id)", what,
                               *id);
        return 0;
    }
    return 1;
}

/* A stored object by id: 200 with its bytes, 404, or the store's error. */
static enum MHD_Result reply_stored(srv_request *r, srv_bucket b, const char *what, const char *id,
                                    const char *type, const char *etag, const char *cc, int compress)
{
    uint8_t *data = NULL;
    size_t len = 0;
    char err[UG_ERR_SIZE] = "";
    int st = srv_store_get(r->srv->store, b, id, &data, &len, err);
    if (st == SRV_STORE_NOTFOUND)
        return srv_reply_error(r, 404, NULL, "%s '%s' not found", what, id);
    if (st != SRV_STORE_OK)
        return srv_reply_error(r, (unsigned)store_http(st), store_code(st), "%s", err);
    return srv_reply_body(r, 200, type, data, len, SRV_BODY_FREE, etag, cc, compress);
}

static enum MHD_Result handle_map_get(srv_request *r)
{
    srv_server *s = r->srv;
    const char *id;
    enum MHD_Result ret;
    if (!object_id(r, "map", &id, &ret))
        return ret;
    char etag[40];
    if (!strcmp(id, "default")) {
        snprintf(etag, sizeof etag, "\"%.32s\"", s->default_map_id);
        return srv_reply_body(r, 200, "image/png", (void *)s->default_map_png, s->default_map_len,
                              SRV_BODY_STATIC, etag, SRV_CC_SHORT, 0);
    }
    snprintf(etag, sizeof etag, "\"%.32s\"", id);
    if (srv_etag_matches(r, etag))
        return srv_reply_not_modified(r, etag, SRV_CC_IMMUTABLE, 0);
    if (!strcmp(id, s->default_map_id))
        return srv_reply_body(r, 200, "image/png", (void *)s->default_map_png, s->default_map_len,
                              SRV_BODY_STATIC, etag, SRV_CC_IMMUTABLE, 0);
    return reply_stored(r, SRV_BUCKET_MAPS, "map", id, "image/png", etag, SRV_CC_IMMUTABLE, 0);
}

/* --------------------------------------------------------------- recipes */

static enum MHD_Result handle_recipe_upload(srv_request *r)
{
    srv_server *s = r->srv;
    if (!srv_check_query(r, no_params))
        return MHD_YES;
    ug_recipe rec;
    char err[UG_ERR_SIZE] = "";
    if (ug_recipe_parse((const char *)r->body, r->body_len, &rec, err) != UG_OK)
        return srv_reply_error(r, 422, "invalid_recipe", "%s", err[0] ? err : "invalid recipe");
    char id[65];
    ug_recipe_id(&rec, id);
    char *json = ug_recipe_to_json(&rec, 0);
    if (!json)
        return srv_reply_error(r, 500, NULL, "out of memory");
    int st = strcmp(id, s->default_recipe_id)
                 ? srv_store_put(s->store, SRV_BUCKET_RECIPES, id, json, strlen(json), err)
                 : SRV_STORE_EXISTS;
    free(json);
    if (st != SRV_STORE_OK && st != SRV_STORE_EXISTS)
        return srv_reply_error(r, (unsigned)store_http(st), store_code(st), "%s", err);
    char url[128];
    snprintf(url, sizeof url, "/v1/recipes/%s", id);
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "id", id);
    cJSON_AddStringToObject(root, "url", url);
    return reply_created(r, st == SRV_STORE_EXISTS, root, url);
}

static enum MHD_Result handle_recipe_get(srv_request *r)
{
    srv_server *s = r->srv;
    const char *id;
    enum MHD_Result ret;
    if (!object_id(r, "recipe", &id, &ret))
        return ret;
    char etag[40];
    int is_default = !strcmp(id, "default");
    snprintf(etag, sizeof etag, "\"%.32s\"", is_default ? s->default_recipe_id : id);
    const char *cc = is_default ? SRV_CC_SHORT : SRV_CC_IMMUTABLE;
    if (is_default || !strcmp(id, s->default_recipe_id))
        return srv_reply_body(r, 200, "application/json", s->default_recipe_json,
                              strlen(s->default_recipe_json), SRV_BODY_STATIC, etag, cc, 1);
    if (srv_etag_matches(r, etag))
        return srv_reply_not_modified(r, etag, cc, 1);
    return reply_stored(r, SRV_BUCKET_RECIPES, "recipe", id, "application/json", etag, cc, 1);
}

/* ---------------------------------------------------------------- scenes */

/* Common start of scene routes: seed + map/recipe. 0 = replied already. */
static int scene_ref(srv_request *r, srv_scene_ref *ref, const char *const *allowed)
{
    if (!is_get(r)) {
        srv_reply_method(r, ALLOW_GET);
        return 0;
    }
    if (!srv_check_query(r, allowed))
        return 0;
    memset(ref, 0, sizeof *ref);
    if (srv_parse_seed(r->segs[2], &ref->seed) != 0) {
        srv_reply_error(r, 400, "bad_seed",
                        "seed '%.40s': expected a decimal integer 0..4294967295 without sign, "
                        "spaces or leading zeros", r->segs[2]);
        return 0;
    }
    ref->map = srv_query(r, "map");
    ref->recipe = srv_query(r, "recipe");
    char msg[256];
    if (srv_scene_resolve(r->srv, ref, msg, sizeof msg) != 0) {
        srv_reply_error(r, 404, NULL, "%s", msg);
        return 0;
    }
    return 1;
}

static enum MHD_Result serve_part(srv_request *r, const srv_scene_ref *ref, int part)
{
    srv_server *s = r->srv;
    char plain[48], gzt[48];
    srv_scene_etags(ref, part, plain, gzt);
    int gz = r->method != SRV_HEAD && srv_accepts_gzip(r);
    const char *cc = ref->variant == 0 ? SRV_CC_IMMUTABLE : SRV_CC_SHORT;
    int status = 500;
    char msg[512];
    if (srv_etag_matches(r, plain) || srv_etag_matches(r, gzt)) {
        /* The validators depend on the inputs only: no need to touch the scene. */
        return srv_reply_not_modified(r, gz && part != UG_BLOB_HEIGHT_PNG ? gzt : plain, cc,
                                      part != UG_BLOB_HEIGHT_PNG);
    }
    srv_cache_entry *e = srv_scene_acquire(s, ref, &status, msg, sizeof msg);
    if (!e)
        return srv_reply_error(r, (unsigned)status, NULL, "%s", msg);
    char etag[48];
    struct MHD_Response *resp = srv_scene_response(s, e, ref, part, gz, etag, msg, sizeof msg);
    enum MHD_Result ret;
    if (resp)
        ret = srv_reply_response(r, 200, resp);
    else
        ret = srv_reply_error(r, 500, NULL, "%s", msg);
    srv_cache_release(s->cache, e);
    return ret;
}

static enum MHD_Result handle_scene(srv_request *r)
{
    srv_scene_ref ref;
    if (r->trailing_slash)
        return srv_reply_error(r, 404, NULL, "not found");
    if (!scene_ref(r, &ref, scene_params))
        return MHD_YES;
    return serve_part(r, &ref, SRV_PART_MANIFEST);
}

static enum MHD_Result handle_blob(srv_request *r)
{
    srv_scene_ref ref;
    int part = -1;
    if (!r->trailing_slash) {
        if (r->nsegs == 4) {
            for (int b = 0; b < UG_BLOB_INSTANCES; b++)
                if (!strcmp(r->segs[3], ug_blob_name((ug_blob)b)))
                    part = b;
        } else if (r->nsegs == 5 && !strcmp(r->segs[3], "instances")) {
            for (int k = 0; k < UG_KIND_COUNT; k++) {
                char name[64];
                snprintf(name, sizeof name, "%s.bin", ug_kind_name((ug_kind)k));
                if (!strcmp(r->segs[4], name))
                    part = UG_BLOB_INSTANCES + k;
            }
            if (part < 0)
                return srv_reply_error(r, 404, "unknown_kind",
                                       "no foliage kind '%.60s' (sapling, bush, shrub, tree)", r->segs[4]);
        }
    }
    if (part < 0)
        return srv_reply_error(r, 404, NULL, "no such scene resource (height.f32, variant.f32, "
                                             "leaf_layer.f32, height.png, instances/<kind>.bin, render.png)");
    if (!scene_ref(r, &ref, scene_params))
        return MHD_YES;
    return serve_part(r, &ref, part);
}

/* ---------------------------------------------------------------- render */

/* One render in progress, shared by every request for the same image that
 * arrives while it runs (they all wait suspended, one job is queued). The
 * render thread publishes the PNG in the cache and resumes them all; the
 * last request to answer frees the state. */
typedef struct render_state {
    srv_render_job job;
    srv_server *srv;
    srv_cache_entry *scene;     /* held while the job runs */
    srv_cache_entry *result;    /* the PNG in the cache (ok only) */
    atomic_int refs;            /* requests attached */
    srv_request *waiters;       /* attached requests, via next_waiter */
    int rejected;               /* submit failed: 503 */
    int full;
    char key[400];
    char etag[40];
    struct render_state *next_inflight;
} render_state;

typedef struct render_png {
    uint8_t *png;
    size_t len;
    struct MHD_Response *resp;
} render_png;

static void render_png_free(void *v)
{
    render_png *p = v;
    if (p->resp)
        MHD_destroy_response(p->resp);   /* frees png through its callback */
    else
        free(p->png);
    free(p);
}

static srv_cache_entry *publish_png(render_state *rs)
{
    srv_server *s = rs->srv;
    render_png *p = calloc(1, sizeof *p);
    if (!p) {
        free(rs->job.png);
        return NULL;
    }
    p->png = rs->job.png;
    p->len = rs->job.png_len;
    rs->job.png = NULL;
    p->resp = MHD_create_response_from_buffer_with_free_callback(p->len, p->png, free);
    if (!p->resp) {
        render_png_free(p);
        return NULL;
    }
    srv_add_common_headers(p->resp);
    MHD_add_response_header(p->resp, "Content-Type", "image/png");
    MHD_add_response_header(p->resp, "ETag", rs->etag);
    MHD_add_response_header(p->resp, "Cache-Control", SRV_CC_SHORT);
    char ms[32];
    snprintf(ms, sizeof ms, "%.1f", rs->job.seconds * 1e3);
    MHD_add_response_header(p->resp, "X-Render-Ms", ms);
    return srv_cache_put(s->cache, rs->key, p, sizeof *p + p->len, render_png_free);
}

/* The job is over (rendered, failed or refused): resume every request. */
static void render_finish(render_state *rs)
{
    srv_server *s = rs->srv;
    if (!rs->rejected && rs->job.ok)
        rs->result = publish_png(rs);
    else if (!rs->rejected)
        fprintf(stderr, "RENDER: %s\n", rs->job.err);
    srv_cache_release(s->cache, rs->scene);
    rs->scene = NULL;
    pthread_mutex_lock(&s->render_lock);
    render_state **pp = (render_state **)&s->renders_inflight;
    while (*pp && *pp != rs)
        pp = &(*pp)->next_inflight;
    if (*pp)
        *pp = rs->next_inflight;
    srv_request *w = rs->waiters;
    rs->waiters = NULL;
    pthread_mutex_unlock(&s->render_lock);
    while (w) {
        srv_request *n = w->next_waiter;
        w->next_waiter = NULL;
        MHD_resume_connection(w->conn);   /* w (and rs) may be gone after this */
        w = n;
    }
}

static void render_done(srv_render_job *job)
{
    render_finish((render_state *)job->user);
}

static void render_unref(srv_server *s, render_state *rs)
{
    if (atomic_fetch_sub(&rs->refs, 1) == 1) {
        srv_cache_release(s->cache, rs->result);
        srv_cache_release(s->cache, rs->scene);
        free(rs->job.png);
        free(rs);
    }
}

static enum MHD_Result reply_render(srv_request *r, srv_cache_entry *e)
{
    render_png *p = srv_cache_value(e);
    enum MHD_Result ret = srv_reply_response(r, 200, p->resp);
    srv_cache_release(r->srv->cache, e);
    return ret;
}

/* Attach r to the render in progress for key, if any (suspends r). */
static int attach_inflight(srv_server *s, srv_request *r, const char *key)
{
    pthread_mutex_lock(&s->render_lock);
    render_state *x = s->renders_inflight;
    while (x && strcmp(x->key, key))
        x = x->next_inflight;
    if (x) {
        atomic_fetch_add(&x->refs, 1);
        r->job = &x->job;
        r->suspended = 1;
        MHD_suspend_connection(r->conn);
        r->next_waiter = x->waiters;
        x->waiters = r;
    }
    pthread_mutex_unlock(&s->render_lock);
    return x != NULL;
}

static enum MHD_Result handle_render(srv_request *r)
{
    srv_server *s = r->srv;
    srv_scene_ref ref;
    if (r->trailing_slash)
        return srv_reply_error(r, 404, NULL, "not found");
    if (!scene_ref(r, &ref, render_params))
        return MHD_YES;
    int width = 1280, height = 720;
    float t = 0.0f, fov = 0.0f, eye[3], target[3];
    int have_eye = 0, have_target = 0, ao = 1;
    const char *v;
    if ((v = srv_query(r, "ao")) && srv_parse_int(v, 0, 1, &ao))
        return srv_reply_error(r, 400, "bad_parameter", "ao '%.40s': expected 0 or 1", v);
    if ((v = srv_query(r, "width")) && srv_parse_int(v, 1, 4096, &width))
        return srv_reply_error(r, 400, "bad_parameter", "width '%.40s': expected an integer 1..4096", v);
    if ((v = srv_query(r, "height")) && srv_parse_int(v, 1, 4096, &height))
        return srv_reply_error(r, 400, "bad_parameter", "height '%.40s': expected an integer 1..4096", v);
    if ((v = srv_query(r, "t")) && srv_parse_float(v, &t))
        return srv_reply_error(r, 400, "bad_parameter", "t '%.40s': expected a finite number (seconds)", v);
    if ((v = srv_query(r, "eye")) && (have_eye = 1, srv_parse_vec3(v, eye)))
        return srv_reply_error(r, 400, "bad_parameter", "eye '%.60s': expected x,y,z (finite numbers)", v);
    if ((v = srv_query(r, "target")) && (have_target = 1, srv_parse_vec3(v, target)))
        return srv_reply_error(r, 400, "bad_parameter", "target '%.60s': expected x,y,z (finite numbers)", v);
    if ((v = srv_query(r, "fov")) && (srv_parse_float(v, &fov) || !(fov > 0.0f && fov < 180.0f)))
        return srv_reply_error(r, 400, "bad_parameter", "fov '%.40s': expected degrees in (0, 180)", v);
    /* The camera checks of `understory render` (server/headless.c): both
     * refuse the same cameras (eye == target, a vertical view, ...). */
    ur_camera cam;
    char cerr[256];
    if (srv_headless_camera(&cam, t, have_eye ? eye : NULL, have_target ? target : NULL, fov, cerr))
        return srv_reply_error(r, 400, "bad_parameter", "camera: %s", cerr);
    struct srv_render *rd = srv_server_render(s);
    if (!srv_render_available(rd))
        return srv_reply_error(r, 503, "render_unavailable", "rendering is unavailable on this server: %s",
                               srv_render_error(rd));

    render_state *rs = calloc(1, sizeof *rs);
    if (!rs)
        return srv_reply_error(r, 503, NULL, "out of memory");
    rs->srv = s;
    snprintf(rs->key, sizeof rs->key,
             "r:%u:%s:%s:%dx%d:t=%.9g:eye=%.9g,%.9g,%.9g:target=%.9g,%.9g,%.9g:fov=%.9g:fit=%u:ao=%d:%s",
             (unsigned)ref.seed, ref.map_id, ref.recipe_id, width, height, (double)t,
             (double)cam.eye[0], (double)cam.eye[1], (double)cam.eye[2], (double)cam.target[0],
             (double)cam.target[1], (double)cam.target[2], (double)cam.fov_y_deg, cam.fit, ao,
             srv_render_backend(rd));
    char tagin[512];
    int n = snprintf(tagin, sizeof tagin, "%s|%s", UG_GENERATOR_VERSION, rs->key);
    srv_etag_of(tagin, (size_t)n, rs->etag);
    if (srv_etag_matches(r, rs->etag)) {
        enum MHD_Result ret = srv_reply_not_modified(r, rs->etag, SRV_CC_SHORT, 0);
        free(rs);
        return ret;
    }
    srv_cache_entry *hit = srv_cache_lookup(s->cache, rs->key);
    if (hit) {
        free(rs);
        srv_metrics_render_cache_hit(s->metrics);
        return reply_render(r, hit);
    }
    if (attach_inflight(s, r, rs->key)) {
        free(rs);
        srv_metrics_render_cache_hit(s->metrics);
        return MHD_YES;
    }
    int status = 500;
    char msg[512];
    rs->scene = srv_scene_acquire(s, &ref, &status, msg, sizeof msg);
    if (!rs->scene) {
        free(rs);
        return srv_reply_error(r, (unsigned)status, NULL, "%s", msg);
    }
    /* The scene may have taken a while: another request may have started
     * the same render meanwhile. */
    if (attach_inflight(s, r, rs->key)) {
        srv_cache_release(s->cache, rs->scene);
        free(rs);
        srv_metrics_render_cache_hit(s->metrics);
        return MHD_YES;
    }
    rs->job.scene = srv_scene_get(rs->scene);
    rs->job.camera = cam;
    rs->job.width = width;
    rs->job.height = height;
    rs->job.ao = ao;
    rs->job.done = render_done;
    rs->job.user = rs;
    atomic_init(&rs->refs, 1);
    pthread_mutex_lock(&s->render_lock);
    rs->next_inflight = s->renders_inflight;
    s->renders_inflight = rs;
    r->job = &rs->job;
    /* Suspend before submitting: the render may finish (and resume) at once.
     * A refused job resumes right away and is answered in srv_api_resume. */
    r->suspended = 1;
    MHD_suspend_connection(r->conn);
    rs->waiters = r;
    pthread_mutex_unlock(&s->render_lock);
    int sub = srv_render_submit(rd, &rs->job);
    if (sub != SRV_RENDER_QUEUED) {
        rs->rejected = 1;
        rs->full = sub == SRV_RENDER_FULL;
        render_finish(rs);
    }
    return MHD_YES;
}

struct srv_render *srv_server_render(srv_server *s)
{
    return atomic_load(&s->init_done) ? s->render : NULL;
}

void srv_server_init_finished(srv_server *s)
{
    pthread_mutex_lock(&s->init_lock);
    atomic_store(&s->init_done, 1);
    srv_request *w = s->init_waiters;
    s->init_waiters = NULL;
    pthread_mutex_unlock(&s->init_lock);
    while (w) {
        srv_request *n = w->next_waiter;
        w->next_waiter = NULL;
        MHD_resume_connection(w->conn);   /* w may be gone after this */
        w = n;
    }
}

/* 1 if the request was parked until the background init ends. */
static int wait_for_init(srv_request *r)
{
    srv_server *s = r->srv;
    if (atomic_load(&s->init_done))
        return 0;
    pthread_mutex_lock(&s->init_lock);
    if (atomic_load(&s->init_done)) {
        pthread_mutex_unlock(&s->init_lock);
        return 0;
    }
    r->suspended = 1;
    r->waiting_init = 1;
    MHD_suspend_connection(r->conn);
    r->next_waiter = s->init_waiters;
    s->init_waiters = r;
    pthread_mutex_unlock(&s->init_lock);
    return 1;
}

enum MHD_Result srv_api_resume(srv_request *r)
{
    srv_server *s = r->srv;
    if (r->waiting_init) {
        r->waiting_init = 0;
        return srv_api_handle(r);
    }
    render_state *rs = (render_state *)r->job;
    if (!rs)
        return srv_reply_error(r, 500, NULL, "resumed without a job");
    r->job = NULL;
    enum MHD_Result ret;
    if (rs->rejected) {
        if (rs->full) {
            srv_metrics_render_rejected(s->metrics);
            ret = srv_reply_error(r, 503, "render_queue_full", "render queue is full (%zu jobs); retry later",
                                  srv_render_capacity(srv_server_render(s)));
        } else {
            ret = srv_reply_error(r, 503, "render_unavailable", "rendering is unavailable: %s",
                                  srv_render_error(srv_server_render(s)));
        }
    } else if (!rs->job.ok) {
        ret = srv_reply_error(r, 500, "render_failed", "render failed: %s", rs->job.err);
    } else if (!rs->result) {
        ret = srv_reply_error(r, 503, NULL, "out of memory");
    } else {
        render_png *p = srv_cache_value(rs->result);
        ret = srv_reply_response(r, 200, p->resp);
    }
    render_unref(s, rs);
    return ret;
}

void srv_api_request_done(srv_request *r)
{
    /* Only if the connection was closed while attached to a render (the
     * shutdown order makes this not happen: render threads finish first). */
    render_state *rs = (render_state *)r->job;
    if (rs) {
        r->job = NULL;
        render_unref(r->srv, rs);
    }
}

/* ---------------------------------------------------------------- router */

static enum MHD_Result preflight(srv_request *r, const char *allow)
{
    struct MHD_Response *resp = MHD_create_response_from_buffer(0, (void *)"", MHD_RESPMEM_PERSISTENT);
    if (!resp)
        return MHD_NO;
    srv_add_common_headers(resp);
    MHD_add_response_header(resp, "Access-Control-Allow-Methods", allow);
    MHD_add_response_header(resp, "Access-Control-Allow-Headers",
                            "Authorization, Content-Type, If-None-Match");
    MHD_add_response_header(resp, "Access-Control-Max-Age", "86400");
    MHD_add_response_header(resp, "Allow", allow);
    enum MHD_Result ret = srv_reply_response(r, 204, resp);
    MHD_destroy_response(resp);
    return ret;
}

enum MHD_Result srv_api_handle(srv_request *r)
{
    int post_route = r->route == SRV_ROUTE_MAPS || r->route == SRV_ROUTE_RECIPES;
    if (r->route == SRV_ROUTE_OTHER)
        return srv_reply_error(r, 404, NULL, "no such resource (see /openapi.json)");
    if (r->method == SRV_OPTIONS)
        return preflight(r, post_route ? ALLOW_GET_POST : ALLOW_GET);
    if ((r->route == SRV_ROUTE_ASSETS || r->route == SRV_ROUTE_RENDER) && wait_for_init(r))
        return MHD_YES;
    switch (r->route) {
    case SRV_ROUTE_ROOT:
    case SRV_ROUTE_WEB:
    case SRV_ROUTE_VENDOR:
    case SRV_ROUTE_ASSETS:
        return srv_static_handle(r);
    case SRV_ROUTE_HEALTHZ:
        return handle_healthz(r);
    case SRV_ROUTE_READYZ:
        return handle_readyz(r);
    case SRV_ROUTE_METRICS:
        return handle_metrics(r);
    case SRV_ROUTE_OPENAPI:
        return handle_openapi(r);
    case SRV_ROUTE_MAPS:
    case SRV_ROUTE_RECIPES:
        if (r->trailing_slash)
            return srv_reply_error(r, 404, NULL, "not found");
        if (is_get(r))
            return handle_list(r, r->route == SRV_ROUTE_MAPS ? SRV_BUCKET_MAPS : SRV_BUCKET_RECIPES);
        if (r->method == SRV_POST)
            return r->route == SRV_ROUTE_MAPS ? handle_map_upload(r) : handle_recipe_upload(r);
        return srv_reply_method(r, ALLOW_GET_POST);
    case SRV_ROUTE_MAP:
        return handle_map_get(r);
    case SRV_ROUTE_RECIPE:
        return handle_recipe_get(r);
    case SRV_ROUTE_SCENE:
        return handle_scene(r);
    case SRV_ROUTE_BLOB:
        return handle_blob(r);
    case SRV_ROUTE_RENDER:
        return handle_render(r);
    default:
        return srv_reply_error(r, 404, NULL, "no such resource (see /openapi.json)");
    }
}
