/* render.c - /v1/scenes/{seed}/render.png (api.h, docs/rendering.md).
 *
 * The picture is cached by its key (scene, size, camera, backend); a
 * request for a picture being rendered joins that render. A request that
 * must wait is suspended (no worker thread waits) and answered when the
 * render thread calls back. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api.h"
#include "headless.h"

int api_scene_ref(http_req *r, svc_scene_ref *ref, http_outcome *out);   /* scenes.c */

/* One request's wait for a render. */
typedef struct render_wait {
    svc_waiter w;
    http_req *r;
    svc *svc;
    svc_render_wait *wait;        /* NULL when the render could not start */
    svc_status refused;           /* then: why */
    char msg[UG_ERR_SIZE];
    char etag[40];
} render_wait;

static void wait_free(void *p)
{
    render_wait *rw = p;
    svc_render_leave(rw->svc, rw->wait);
    free(rw);
}

static void rendered(void *user)
{
    render_wait *rw = user;
    http_resume(rw->r);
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
    render_wait *rw = http_state(r);
    if (!rw->wait)
        return api_fail(r, rw->refused, rw->msg);
    svc_render_result res;
    char err[UG_ERR_SIZE] = "";
    svc_status st = svc_render_outcome(rw->svc, rw->wait, &res, err);
    if (st != SVC_OK)
        return api_fail(r, st, err);   /* the wait is left when the request ends */
    return reply_png(r, rw->etag, &res);
}

static http_outcome start(http_req *r)
{
    svc *s = api_svc(r);
    svc_render_req q = {0};
    http_outcome out;
    if (api_scene_ref(r, &q.ref, &out))
        return out;
    /* assets=<pack id>: the pack's textures and models (docs/assets.md). */
    if (api_assets_param(r, &q.assets, &out))
        return out;
    q.width = 1280;
    q.height = 720;
    float t = 0.0f, fov = 0.0f, eye[3], target[3];
    int have_eye = 0, have_target = 0;
    const char *v;
    if ((v = http_query(r, "width")) && ug_parse_int(v, 1, 4096, &q.width))
        return http_reply_error(r, 400, "bad_parameter", "width '%.40s': expected an integer 1..4096", v);
    if ((v = http_query(r, "height")) && ug_parse_int(v, 1, 4096, &q.height))
        return http_reply_error(r, 400, "bad_parameter", "height '%.40s': expected an integer 1..4096", v);
    if ((v = http_query(r, "t")) && ug_parse_float(v, &t))
        return http_reply_error(r, 400, "bad_parameter", "t '%.40s': expected a finite number (seconds)", v);
    if ((v = http_query(r, "eye")) && (have_eye = 1, ug_parse_vec3(v, eye)))
        return http_reply_error(r, 400, "bad_parameter", "eye '%.60s': expected x,y,z (finite numbers)", v);
    if ((v = http_query(r, "target")) && (have_target = 1, ug_parse_vec3(v, target)))
        return http_reply_error(r, 400, "bad_parameter", "target '%.60s': expected x,y,z (finite numbers)",
                                v);
    if ((v = http_query(r, "fov")) && (ug_parse_float(v, &fov) || !(fov > 0.0f && fov < 180.0f)))
        return http_reply_error(r, 400, "bad_parameter", "fov '%.40s': expected degrees in (0, 180)", v);
    /* The camera checks of `understory render`: both refuse the same
     * cameras (eye == target, a vertical view, ...). */
    char err[UG_ERR_SIZE] = "";
    if (plat_camera(&q.camera, t, have_eye ? eye : NULL, have_target ? target : NULL, fov, err))
        return http_reply_error(r, 400, "bad_parameter", "camera: %s", err);
    char key[SVC_RENDER_KEY_MAX];
    svc_render_key(s, &q, key);
    char tagin[SVC_RENDER_KEY_MAX + 64], etag[40];
    int n = snprintf(tagin, sizeof tagin, "%s|%s", UG_GENERATOR_VERSION, key);
    http_etag_of(tagin, (size_t)n, etag);
    svc_render_result res;
    if (svc_render_lookup(s, key, &res) == SVC_OK)
        return reply_png(r, etag, &res);
    /* The picture must be the one rendered for this key: a validator the
     * client has can be answered only once it exists (etag depends on the
     * backend too). */
    if (http_etag_matches(r, etag)) {
        const char *inm = http_header(r, "If-None-Match");
        if (inm && !strchr(inm, '*'))
            return http_reply_not_modified(r, etag, API_CC_SHORT, 0);
    }
    render_wait *rw = calloc(1, sizeof *rw);
    if (!rw)
        return http_reply_error(r, 503, NULL, "out of memory");
    rw->w.fn = rendered;
    rw->w.user = rw;
    rw->r = r;
    rw->svc = s;
    memcpy(rw->etag, etag, sizeof etag);
    http_set_state(r, rw, wait_free);
    /* Suspend before the render may call back (it can, before start returns). */
    http_outcome o = http_suspend(r, resumed);
    svc_status st = svc_render_start(s, &q, key, &rw->w, &rw->wait, rw->msg);
    if (st != SVC_PENDING) {
        /* Not started (no renderer, unknown map, ...): the request is
         * suspended already, so resume it to an answer with the error. */
        rw->wait = NULL;
        rw->refused = st;
        http_resume(r);
    }
    return o;
}

http_outcome api_render(http_req *r)
{
    /* Rendering needs the assets and the render threads. */
    return api_after_start(r, start);
}
