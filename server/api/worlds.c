/* worlds.c - /v1/worlds/{seed}/tiles/{level}/{tx}/{ty} (the tile manifest)
 * and its blobs, and /v1/worlds/{seed}/render.png (api.h; docs/api.md
 * "Worlds", docs/formats.md "World tiles").
 *
 * Tiles follow the scene routes' rules: validators from the inputs only
 * (generator and world versions, seed, map and recipe ids, level, tx, ty,
 * part), so a revalidation generates nothing; immutable caching when map
 * and recipe are named by content id. Coordinates are parsed as int64 and
 * checked by ug_tile_check (400 bad_tile) before anything else. A tile
 * not in the cache is generated on the generation threads (svc_tile_start):
 * the request suspends meanwhile, so no worker waits for a generation, and a
 * full queue or a tile over the cost ceiling answers at once (503 with
 * Retry-After, 422). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api.h"
#include "world_params.h"

int api_scene_ref(http_req *r, svc_scene_ref *ref, http_outcome *out);   /* scenes.c */

/* Seed, map, recipe, level, tx, ty of a tile route. 0, or answered (*out). */
static int tile_ref(http_req *r, svc_tile_ref *ref, http_outcome *out)
{
    memset(ref, 0, sizeof *ref);
    static const char *const names[3] = {"level", "tx", "ty"};
    int64_t v[3];
    for (int i = 0; i < 3; i++) {
        const char *t = http_param(r, names[i]);
        if (api_parse_i64(t, &v[i])) {
            *out = http_reply_error(r, 400, "bad_tile",
                                    "%s '%.40s': expected a decimal integer (optional '-', no '+', "
                                    "spaces or leading zeros)", names[i], t ? t : "");
            return -1;
        }
    }
    char err[UG_ERR_SIZE] = "";
    if (ug_tile_check(v[0], v[1], v[2], err) != UG_OK) {
        *out = http_reply_error(r, 400, "bad_tile", "%s", err);
        return -1;
    }
    if (api_scene_ref(r, &ref->scene, out))
        return -1;
    ref->level = (int)v[0];
    ref->tx = (int32_t)v[1];
    ref->ty = (int32_t)v[2];
    return 0;
}

/* The part's validators and Cache-Control, from its inputs. */
static void part_of(const svc_tile_ref *ref, int part, api_part *p)
{
    const svc_scene_ref *s = &ref->scene;
    char in[400], what[64];
    if (part == SVC_PART_MANIFEST)
        snprintf(what, sizeof what, "manifest|variant=%d", s->variant);
    else
        snprintf(what, sizeof what, "blob=%s", ug_blob_name((ug_blob)part));
    int n = snprintf(in, sizeof in, "%s|%s|seed=%u|map=%s|recipe=%s|level=%d|tx=%d|ty=%d|%s",
                     UG_GENERATOR_VERSION, UG_WORLD_VERSION, (unsigned)s->seed, s->map_id, s->recipe_id,
                     ref->level, (int)ref->tx, (int)ref->ty, what);
    api_part_init(p, part, in, n > 0 ? (size_t)n : 0, s->variant == 0);
}

/* A tile request waiting for its generation (suspended: no worker thread
 * waits), as a scene request (scenes.c). */
typedef struct tile_wait {
    svc_waiter w;
    http_req *r;
    svc *svc;
    svc_tile_ref ref;             /* map/recipe point into the request's query */
    int part;
    svc_tile_wait *wait;          /* NULL when the tile came at once or was refused */
    svc_tile *tile;
    svc_status st;
    char msg[UG_ERR_SIZE];
} tile_wait;

static void tile_wait_free(void *p)
{
    tile_wait *tw = p;
    svc_tile_leave(tw->svc, tw->wait, &tw->w);
    svc_tile_release(tw->svc, tw->tile);
    free(tw);
}

static void tile_ready(void *user)
{
    tile_wait *tw = user;
    http_resume(tw->r);
}

/* The tile is there: answer with the part. */
static http_outcome send_part(http_req *r, const svc_tile_ref *ref, int part, svc_tile *t)
{
    svc *s = api_svc(r);
    api_part p;
    part_of(ref, part, &p);
    char prefix[128], suffix[200], err[UG_ERR_SIZE] = "";
    snprintf(prefix, sizeof prefix, "/v1/worlds/%u/tiles/%d/%d/%d/", (unsigned)ref->scene.seed, ref->level,
             (int)ref->tx, (int)ref->ty);
    snprintf(suffix, sizeof suffix, "?map=%s&recipe=%s", ref->scene.map, ref->scene.recipe);
    svc_blob *blob = NULL;
    int is_gz = 0;
    svc_status st = svc_tile_part(s, t, ref, part, http_accepts_gzip(r), prefix, suffix, &blob, &is_gz, err);
    if (st != SVC_OK)
        return api_fail(r, st, err);
    return api_part_reply(r, &p, blob, is_gz);
}

static http_outcome tile_resumed(http_req *r)
{
    tile_wait *tw = http_state(r);
    if (tw->wait) {
        tw->st = svc_tile_outcome(tw->svc, tw->wait, &tw->tile, tw->msg);
        svc_tile_leave(tw->svc, tw->wait, &tw->w);
        tw->wait = NULL;
    }
    if (tw->st != SVC_OK)
        return api_fail(r, tw->st, tw->msg);
    return send_part(r, &tw->ref, tw->part, tw->tile);   /* the tile is released with the state */
}

static http_outcome serve_part(http_req *r, int part)
{
    svc *s = api_svc(r);
    svc_tile_ref ref;
    http_outcome out;
    if (tile_ref(r, &ref, &out))
        return out;
    /* a validator we gave out: no need to touch the tile ("*" proves
     * nothing about it: look it up) */
    api_part p;
    part_of(&ref, part, &p);
    if (api_part_not_modified(r, &p, &out))
        return out;
    svc_tile *cached = NULL;
    if (svc_tile_lookup(s, &ref, &cached) == SVC_OK) {
        http_outcome sent = send_part(r, &ref, part, cached);   /* cached: at once, no suspension */
        svc_tile_release(s, cached);
        return sent;
    }
    tile_wait *tw = calloc(1, sizeof *tw);
    if (!tw)
        return http_reply_error(r, 503, NULL, "out of memory");
    tw->w.fn = tile_ready;
    tw->w.user = tw;
    tw->r = r;
    tw->svc = s;
    tw->ref = ref;
    tw->part = part;
    http_set_state(r, tw, tile_wait_free);
    /* A tile being made parks the request until its generation thread calls back (suspend
     * first: it may call back before svc_tile_start returns). */
    http_outcome o = http_suspend(r, tile_resumed);
    svc_status st = svc_tile_start(s, &ref, &tw->w, &tw->tile, &tw->wait, tw->msg);
    if (st != SVC_PENDING) {
        tw->st = st;
        http_resume(r);   /* answered on the resumed call, from this worker */
    }
    return o;
}

http_outcome api_tile_part(http_req *r)
{
    return serve_part(r, *(const int *)http_route_arg(r));
}

http_outcome api_tile_instances(http_req *r)
{
    const char *kind = http_param(r, "kind");
    for (int k = 0; k < UG_KIND_COUNT; k++)
        if (!strcmp(kind, ug_kind_name((ug_kind)k)))
            return serve_part(r, UG_BLOB_INSTANCES + k);
    return http_reply_error(r, 404, "unknown_kind", "no foliage kind '%.60s' (sapling, bush, shrub, tree)",
                            kind);
}

/* ------------------------------------------------------------ render.png */

/* Horizontal coordinates as far as any world reaches (the int32 tile range
 * of the largest level-0 tiles), heights as the scene renders'. */
#define API_WORLD_MAX_XY 1e13
#define API_WORLD_MAX_Z 1e5

typedef struct world_wait {
    svc_waiter w;
    http_req *r;
    svc *svc;
    svc_render_wait *wait;        /* NULL when the render could not start */
    svc_status refused;
    char msg[UG_ERR_SIZE];
    char etag[40];
} world_wait;

static void wait_free(void *p)
{
    world_wait *ww = p;
    svc_render_leave(ww->svc, ww->wait);
    free(ww);
}

static void rendered(void *user)
{
    world_wait *ww = user;
    http_resume(ww->r);
}

static http_outcome reply_png(http_req *r, const char *etag, const svc_render_result *res)
{
    char ms[32];
    snprintf(ms, sizeof ms, "%.1f", res->ms);
    return http_reply(r, 200, &(http_body){
        .type = "image/png", .data = svc_blob_data(res->png), .len = svc_blob_len(res->png),
        .mem = HTTP_MEM_SHARED, .release = svc_blob_unref, .release_cls = res->png,
        .etag = etag, .cache_control = API_CC_SHORT, .extra_name = "X-Render-Ms",
        .extra_value = ms});
}

static http_outcome resumed(http_req *r)
{
    world_wait *ww = http_state(r);
    if (!ww->wait)
        return api_fail(r, ww->refused, ww->msg);
    svc_render_result res;
    char err[UG_ERR_SIZE] = "";
    svc_status st = svc_render_outcome(ww->svc, ww->wait, &res, err);
    if (st != SVC_OK)
        return api_fail(r, st, err);
    return reply_png(r, ww->etag, &res);
}

static http_outcome bad(http_req *r, const char *key, const char *v, const char *want)
{
    return http_reply_error(r, 400, "bad_parameter", "%s '%.60s': expected %s", key, v, want);
}

static http_outcome start(http_req *r)
{
    svc *s = api_svc(r);
    svc_world_render_req q;
    memset(&q, 0, sizeof q);
    http_outcome out;
    if (api_scene_ref(r, &q.ref, &out))
        return out;
    q.width = 1280;
    q.height = 720;
    q.fov_y_deg = 65.0f;
    q.view_distance = 400.0f;
    q.lod_distance = 30.0f;
    double eye[3] = {1.0, 1.0, 2.0}, target[3] = {3.5, 3.5, 0.3};
    const char *v;
    if ((v = http_query(r, "width")) && ug_parse_int(v, 1, 4096, &q.width))
        return bad(r, "width", v, "an integer 1..4096");
    if ((v = http_query(r, "height")) && ug_parse_int(v, 1, 4096, &q.height))
        return bad(r, "height", v, "an integer 1..4096");
    if ((v = http_query(r, "eye")) && api_parse_vec3d(v, eye))
        return bad(r, "eye", v, "x,y,z (finite numbers, metres)");
    if ((v = http_query(r, "target")) && api_parse_vec3d(v, target))
        return bad(r, "target", v, "x,y,z (finite numbers, metres)");
    if ((v = http_query(r, "fov")) && (ug_parse_float(v, &q.fov_y_deg) || !(q.fov_y_deg > 0.0f && q.fov_y_deg < 180.0f)))
        return bad(r, "fov", v, "degrees in (0, 180)");
    if ((v = http_query(r, "view")) &&
        (ug_parse_float(v, &q.view_distance) || !(q.view_distance >= 1.0f && q.view_distance <= 10000.0f)))
        return bad(r, "view", v, "a view distance in metres, 1..10000");
    if ((v = http_query(r, "lod")) &&
        (ug_parse_float(v, &q.lod_distance) || !(q.lod_distance >= 1.0f && q.lod_distance <= 1000.0f)))
        return bad(r, "lod", v, "a level-0 distance in metres, 1..1000");
    for (int i = 0; i < 3; i++) {
        double lim = i < 2 ? API_WORLD_MAX_XY : API_WORLD_MAX_Z;
        if (fabs(eye[i]) > lim || fabs(target[i]) > lim)
            return http_reply_error(r, 400, "bad_parameter",
                                    "eye and target: x and y within %g m, z within %g m", API_WORLD_MAX_XY,
                                    API_WORLD_MAX_Z);
    }
    double f[3] = {target[0] - eye[0], target[1] - eye[1], target[2] - eye[2]};
    double len2 = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
    if (!(len2 > 1e-12))
        return http_reply_error(r, 400, "bad_parameter", "eye (%.17g,%.17g,%.17g) and target must differ", eye[0],
                                eye[1], eye[2]);
    if (!(f[0] * f[0] + f[1] * f[1] > 1e-12 * len2))
        return http_reply_error(r, 400, "bad_parameter",
                                "the view from eye (%.17g,%.17g,%.17g) to target (%.17g,%.17g,%.17g) is vertical "
                                "(parallel to up +z): move eye or target sideways",
                                eye[0], eye[1], eye[2], target[0], target[1], target[2]);
    memcpy(q.eye, eye, sizeof eye);
    memcpy(q.target, target, sizeof target);
    char key[SVC_RENDER_KEY_MAX];
    svc_world_render_key(s, &q, key);
    char etag[40];
    http_etag_of(key, strlen(key), etag);
    svc_render_result res;
    if (svc_render_lookup(s, key, &res) == SVC_OK)
        return reply_png(r, etag, &res);
    /* a validator can be answered only once its picture exists (it names
     * the backend too) */
    if (http_etag_matches(r, etag)) {
        const char *inm = http_header(r, "If-None-Match");
        if (inm && !strchr(inm, '*'))
            return http_reply_not_modified(r, etag, API_CC_SHORT, 0);
    }
    world_wait *ww = calloc(1, sizeof *ww);
    if (!ww)
        return http_reply_error(r, 503, NULL, "out of memory");
    ww->w.fn = rendered;
    ww->w.user = ww;
    ww->r = r;
    ww->svc = s;
    memcpy(ww->etag, etag, sizeof etag);
    http_set_state(r, ww, wait_free);
    http_outcome o = http_suspend(r, resumed);
    svc_status st = svc_world_render_start(s, &q, key, &ww->w, &ww->wait, ww->msg);
    if (st != SVC_PENDING) {
        ww->wait = NULL;
        ww->refused = st;
        http_resume(r);
    }
    return o;
}

http_outcome api_world_render(http_req *r)
{
    return api_after_start(r, start);
}
