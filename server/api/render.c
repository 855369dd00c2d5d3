/* render.c - what the render threads make: /v1/scenes/{seed}/render.png
 * (docs/rendering.md) and /v1/scenes/{seed}/scene.glb (docs/formats.md,
 * "Binary glTF"); api.h.
 *
 * The bytes are cached by their key (scene, size, camera, backend; or
 * scene, texture, instancing, backend); a request for bytes being made
 * joins that job. A request that must wait is suspended (no worker thread
 * waits) and answered when the render thread calls back. Both answer alike:
 * ETag from the generator version and the key, Cache-Control public,
 * max-age=60 (the bytes are the machine's renderer's), X-Render-Ms. */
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
    const char *type;             /* Content-Type of the answer */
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

static http_outcome reply_bytes(http_req *r, const char *type, const char *etag, const svc_render_result *res)
{
    char ms[32];
    snprintf(ms, sizeof ms, "%.1f", res->ms);
    return http_reply(r, 200, &(http_body){
        .type = type, .data = svc_blob_data(res->png), .len = svc_blob_len(res->png),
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
    return reply_bytes(r, rw->type, rw->etag, &res);
}

/* What the two routes share once their query is checked: the cached bytes,
 * a 304, or a job started (or joined) through start() and the request
 * suspended until it ends. */
typedef svc_status (*job_start)(svc *s, const void *q, const char *key, svc_waiter *w, svc_render_wait **wait,
                                char *err);

static http_outcome answer(http_req *r, const char *type, const char *key, const void *q, job_start start_fn)
{
    svc *s = api_svc(r);
    char tagin[SVC_RENDER_KEY_MAX + 64], etag[40];
    int n = snprintf(tagin, sizeof tagin, "%s|%s", UG_GENERATOR_VERSION, key);
    http_etag_of(tagin, (size_t)n, etag);
    svc_render_result res;
    if (svc_render_lookup(s, key, &res) == SVC_OK)
        return reply_bytes(r, type, etag, &res);
    /* The validator names these inputs on this backend: a client holding
     * it holds these bytes (a "*" proves nothing: the map may not exist). */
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
    rw->type = type;
    memcpy(rw->etag, etag, sizeof etag);
    http_set_state(r, rw, wait_free);
    /* Suspend before the job may call back (it can, before start returns). */
    http_outcome o = http_suspend(r, resumed);
    svc_status st = start_fn(s, q, key, &rw->w, &rw->wait, rw->msg);
    if (st != SVC_PENDING) {
        /* Not started (no renderer, unknown map, ...): the request is
         * suspended already, so resume it to an answer with the error. */
        rw->wait = NULL;
        rw->refused = st;
        http_resume(r);
    }
    return o;
}

static svc_status start_png(svc *s, const void *q, const char *key, svc_waiter *w, svc_render_wait **wait,
                            char *err)
{
    return svc_render_start(s, q, key, w, wait, err);
}

static svc_status start_glb(svc *s, const void *q, const char *key, svc_waiter *w, svc_render_wait **wait,
                            char *err)
{
    return svc_glb_start(s, q, key, w, wait, err);
}

/* The request's scene, size and camera, validated (0), or answered. */
#define REFUSE(...)                                 \
    do {                                            \
        *answered = http_reply_error(__VA_ARGS__);  \
        return -1;                                  \
    } while (0)
static int render_request(http_req *r, svc_render_req *q_out, http_outcome *answered)
{
    svc *s = api_svc(r);
    svc_render_req q;
    memset(&q, 0, sizeof q);
    http_outcome out;
    if (api_scene_ref(r, &q.ref, &out)) {
        *answered = out;
        return -1;
    }
    /* assets=<pack id>: the pack's textures and models (docs/assets.md). */
    if (api_assets_param(r, &q.assets, &out)) {
        *answered = out;
        return -1;
    }
    q.width = 1280;
    q.height = 720;
    q.ao = 1;
    float t = 0.0f, fov = 0.0f, eye[3], target[3];
    int have_eye = 0, have_target = 0;
    const char *v;
    if ((v = http_query(r, "ao")) && ug_parse_int(v, 0, 1, &q.ao))
        REFUSE(r, 400, "bad_parameter", "ao '%.40s': expected 0 or 1", v);
    if ((v = http_query(r, "width")) && ug_parse_int(v, 1, 4096, &q.width))
        REFUSE(r, 400, "bad_parameter", "width '%.40s': expected an integer 1..4096", v);
    if ((v = http_query(r, "height")) && ug_parse_int(v, 1, 4096, &q.height))
        REFUSE(r, 400, "bad_parameter", "height '%.40s': expected an integer 1..4096", v);
    if ((v = http_query(r, "t")) && ug_parse_float(v, &t))
        REFUSE(r, 400, "bad_parameter", "t '%.40s': expected a finite number (seconds)", v);
    if ((v = http_query(r, "eye")) && (have_eye = 1, ug_parse_vec3(v, eye)))
        REFUSE(r, 400, "bad_parameter", "eye '%.60s': expected x,y,z (finite numbers)", v);
    if ((v = http_query(r, "target")) && (have_target = 1, ug_parse_vec3(v, target)))
        REFUSE(r, 400, "bad_parameter", "target '%.60s': expected x,y,z (finite numbers)",
                                v);
    if ((v = http_query(r, "fov")) && (ug_parse_float(v, &fov) || !(fov > 0.0f && fov < 180.0f)))
        REFUSE(r, 400, "bad_parameter", "fov '%.40s': expected degrees in (0, 180)", v);
    /* The camera checks of `understory render`: both refuse the same
     * cameras (eye == target, a vertical view, ...). */
    char err[UG_ERR_SIZE] = "";
    if (plat_camera(&q.camera, t, have_eye ? eye : NULL, have_target ? target : NULL, fov, err)) {
        *answered = http_reply_error(r, 400, "bad_parameter", "camera: %s", err);
        return -1;
    }
    /* the pixel budget is a parameter check too: before waiting for the render threads */
    uint64_t pixels = (uint64_t)q.width * (uint64_t)q.height;
    if (pixels > svc_max_render_pixels(s)) {
        *answered = http_reply_error(r, 422, "render_too_large",
                                     "a %dx%d render is %llu pixels, over this server's budget of %llu pixels "
                                     "(--max-render-pixels)", q.width, q.height, (unsigned long long)pixels,
                                     (unsigned long long)svc_max_render_pixels(s));
        return -1;
    }
    *q_out = q;
    return 0;
}
#undef REFUSE

static http_outcome start(http_req *r)
{
    svc *s = api_svc(r);
    svc_render_req q;
    http_outcome out;
    if (render_request(r, &q, &out))
        return out;
    char key[SVC_RENDER_KEY_MAX];
    svc_render_key(s, &q, key);
    return answer(r, "image/png", key, &q, start_png);
}

static http_outcome start_scene_glb(http_req *r)
{
    svc *s = api_svc(r);
    svc_glb_req q = {0};
    http_outcome out;
    if (api_scene_ref(r, &q.ref, &out))
        return out;
    if (api_assets_param(r, &q.assets, &out))
        return out;
    q.texture = UR_GLTF_TEXTURE_DEFAULT;
    q.instancing = 1;
    const char *v;
    if ((v = http_query(r, "texture")) && ug_parse_int(v, UR_GLTF_TEXTURE_MIN, UR_GLTF_TEXTURE_MAX, &q.texture))
        return http_reply_error(r, 400, "bad_parameter", "texture '%.40s': expected an integer %d..%d", v,
                                UR_GLTF_TEXTURE_MIN, UR_GLTF_TEXTURE_MAX);
    if ((v = http_query(r, "instancing")) && ug_parse_int(v, 0, 1, &q.instancing))
        return http_reply_error(r, 400, "bad_parameter",
                                "instancing '%.40s': expected 1 (EXT_mesh_gpu_instancing) or 0 (a node per instance)",
                                v);
    char key[SVC_RENDER_KEY_MAX];
    svc_glb_key(s, &q, key);
    return answer(r, "model/gltf-binary", key, &q, start_glb);
}

http_outcome api_scene_glb(http_req *r)
{
    /* The bake needs the assets and the render threads. */
    return api_after_start(r, start_scene_glb);
}

http_outcome api_render(http_req *r)
{
    /* Parameters first, then rendering, which needs the assets and the
     * render threads (waited for). */
    svc_render_req q;
    http_outcome out;
    if (render_request(r, &q, &out))
        return out;
    return api_after_start(r, start);
}
