/* scenes.c - /v1/scenes/{seed} (the manifest) and its blobs (api.h,
 * docs/formats.md). Validators depend on the inputs only (generator
 * version, seed, map and recipe ids, part), so a revalidation is answered
 * without generating anything. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api.h"

/* Seed and map/recipe of a scene route. 0, or answered (*out). */
int api_scene_ref(http_req *r, svc_scene_ref *ref, http_outcome *out)
{
    memset(ref, 0, sizeof *ref);
    const char *seed = http_param(r, "seed");
    if (ug_parse_seed(seed, &ref->seed) != 0) {
        *out = http_reply_error(r, 400, "bad_seed",
                                "seed '%.40s': expected a decimal integer 0..4294967295 without sign, "
                                "spaces or leading zeros", seed);
        return -1;
    }
    ref->map = http_query(r, "map");
    ref->recipe = http_query(r, "recipe");
    if ((ref->map && !ref->map[0]) || (ref->recipe && !ref->recipe[0])) {
        *out = http_reply_error(r, 400, "bad_parameter", "%s= is empty: name 'default' or a 64-hex id, "
                                "or leave the key out", ref->map && !ref->map[0] ? "map" : "recipe");
        return -1;
    }
    char err[UG_ERR_SIZE] = "";
    svc_status st = svc_resolve(api_svc(r), ref, err);
    if (st != SVC_OK) {
        *out = api_fail(r, st, err);
        return -1;
    }
    return 0;
}

/* The part's validators and Cache-Control, from its inputs. */
static void part_of(const svc_scene_ref *ref, int part, api_part *p)
{
    char in[400];
    int n;
    if (part == SVC_PART_MANIFEST)
        n = snprintf(in, sizeof in, "%s|seed=%u|map=%s|recipe=%s|manifest|variant=%d",
                     UG_GENERATOR_VERSION, (unsigned)ref->seed, ref->map_id, ref->recipe_id,
                     ref->variant);
    else
        n = snprintf(in, sizeof in, "%s|seed=%u|map=%s|recipe=%s|blob=%s", UG_GENERATOR_VERSION,
                     (unsigned)ref->seed, ref->map_id, ref->recipe_id, ug_blob_name((ug_blob)part));
    api_part_init(p, part, in, n > 0 ? (size_t)n : 0, ref->variant == 0);
}

/* A scene request waiting for its generation (suspended: no worker
 * thread waits). */
typedef struct part_wait {
    svc_waiter w;
    http_req *r;
    svc *svc;
    svc_scene_ref ref;            /* map/recipe point into the request's query */
    int part;
    svc_scene_wait *wait;         /* NULL when the scene came at once or was refused */
    svc_scene *scene;
    svc_status st;
    char msg[UG_ERR_SIZE];
} part_wait;

static void part_wait_free(void *p)
{
    part_wait *pw = p;
    svc_scene_leave(pw->svc, pw->wait, &pw->w);
    svc_scene_release(pw->svc, pw->scene);
    free(pw);
}

static void part_ready(void *user)
{
    part_wait *pw = user;
    http_resume(pw->r);
}

/* The scene is there (or refused): answer with the part. */
static http_outcome send_part(http_req *r, const svc_scene_ref *ref, int part, svc_scene *sc)
{
    svc *s = api_svc(r);
    api_part p;
    part_of(ref, part, &p);
    char prefix[64], suffix[200], err[UG_ERR_SIZE] = "";
    snprintf(prefix, sizeof prefix, "/v1/scenes/%u/", (unsigned)ref->seed);
    snprintf(suffix, sizeof suffix, "?map=%s&recipe=%s", ref->map, ref->recipe);
    svc_blob *blob = NULL;
    int is_gz = 0;
    svc_status st = svc_scene_part(s, sc, ref, part, http_accepts_gzip(r), prefix, suffix, &blob, &is_gz, err);
    if (st != SVC_OK)
        return api_fail(r, st, err);
    return api_part_reply(r, &p, blob, is_gz);
}

static http_outcome part_resumed(http_req *r)
{
    part_wait *pw = http_state(r);
    if (pw->wait) {
        pw->st = svc_scene_outcome(pw->svc, pw->wait, &pw->scene, pw->msg);
        svc_scene_leave(pw->svc, pw->wait, &pw->w);
        pw->wait = NULL;
    }
    if (pw->st != SVC_OK)
        return api_fail(r, pw->st, pw->msg);
    return send_part(r, &pw->ref, pw->part, pw->scene);   /* the scene is released with the state */
}

static http_outcome serve_part(http_req *r, int part)
{
    svc *s = api_svc(r);
    svc_scene_ref ref;
    http_outcome out;
    if (api_scene_ref(r, &ref, &out))
        return out;
    /* A validator we gave out: no need to touch the scene. "*" proves
     * nothing about this scene (its map may not exist): look it up. */
    api_part p;
    part_of(&ref, part, &p);
    if (api_part_not_modified(r, &p, &out))
        return out;
    svc_scene *sc = NULL;
    if (svc_scene_lookup(s, &ref, &sc) == SVC_OK) {
        http_outcome sent = send_part(r, &ref, part, sc);   /* cached: at once, no suspension */
        svc_scene_release(s, sc);
        return sent;
    }
    part_wait *pw = calloc(1, sizeof *pw);
    if (!pw)
        return http_reply_error(r, 503, NULL, "out of memory");
    pw->w.fn = part_ready;
    pw->w.user = pw;
    pw->r = r;
    pw->svc = s;
    pw->ref = ref;
    pw->part = part;
    http_set_state(r, pw, part_wait_free);
    /* A cached scene is answered now; a scene being made parks the request
     * until its generation thread calls back (suspend first: it may call
     * back before svc_scene_start returns). */
    http_outcome o = http_suspend(r, part_resumed);
    svc_status st = svc_scene_start(s, &ref, &pw->w, &sc, &pw->wait, pw->msg);
    if (st != SVC_PENDING) {
        pw->st = st;
        pw->scene = sc;
        http_resume(r);   /* answered on the resumed call, from this worker */
    }
    return o;
}

http_outcome api_scene_part(http_req *r)
{
    return serve_part(r, *(const int *)http_route_arg(r));
}

http_outcome api_scene_instances(http_req *r)
{
    const char *kind = http_param(r, "kind");
    for (int k = 0; k < UG_KIND_COUNT; k++)
        if (!strcmp(kind, ug_kind_name((ug_kind)k)))
            return serve_part(r, UG_BLOB_INSTANCES + k);
    return http_reply_error(r, 404, "unknown_kind", "no foliage kind '%.60s' (sapling, bush, shrub, tree)",
                            kind);
}
