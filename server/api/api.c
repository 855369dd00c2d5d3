/* api.c - the API's shared state and its hooks into the HTTP layer (api.h). */
#include <stdlib.h>
#include <string.h>

#include "api.h"

struct api {
    svc *svc;
    http_server *http;
    api_static *statics;
    char openapi_etag[40];       /* of the embedded document */
    uint64_t upload_memory;      /* the HTTP layer's upload budget, for the memory figures */
};

api *api_create(const api_desc *d)
{
    api *a = calloc(1, sizeof *a);
    if (!a)
        return NULL;
    a->svc = d->svc;
    http_etag_of(srv_openapi_json, srv_openapi_json_len, a->openapi_etag);
    a->statics = api_static_create(d->web_root, d->vendor_root);
    if (!a->statics) {
        free(a);
        return NULL;
    }
    return a;
}

void api_destroy(api *a)
{
    if (!a)
        return;
    api_static_destroy(a->statics);
    free(a);
}

void api_set_http(api *a, http_server *h, uint64_t upload_memory)
{
    a->http = h;
    a->upload_memory = upload_memory;
}

svc *api_svc(const http_req *r)
{
    return ((api *)http_app(r))->svc;
}

api_static *api_statics(const http_req *r)
{
    return ((api *)http_app(r))->statics;
}

const char *api_openapi_etag(const http_req *r)
{
    return ((api *)http_app(r))->openapi_etag;
}

/* For health.c: is the server draining, how many requests in flight. */
int api_http_draining(const http_req *r)
{
    api *a = http_app(r);
    return a->http ? http_draining(a->http) : 0;
}

void api_http_figures(const http_req *r, svc_http_figures *f)
{
    api *a = http_app(r);
    memset(f, 0, sizeof *f);
    if (!a->http)
        return;
    f->inflight = http_inflight(a->http);
    int n = http_connections(a->http);
    f->connections = n > 0 ? (uint64_t)n : 0;
    f->connection_bytes = http_connection_bytes(a->http);
    int mc = http_max_connections(a->http);
    f->max_connections = mc > 0 ? (uint64_t)mc : 0;
    f->upload_bytes = http_upload_bytes(a->http);
    f->upload_limit = a->upload_memory;
}

size_t api_route_labels(const char **labels, size_t max)
{
    size_t n = 0;
    for (size_t i = 0; i < api_nroutes; i++) {
        size_t j = 0;
        while (j < n && strcmp(labels[j], api_routes[i].metric))
            j++;
        if (j == n && n < max)
            labels[n++] = api_routes[i].metric;
    }
    return n;
}

void api_on_done(void *app, const http_route *route, unsigned status, double seconds)
{
    api *a = app;
    svc_count_request(a->svc, route ? route->metric : NULL, status, seconds);
}

void api_on_body_rejected(void *app)
{
    api *a = app;
    svc_count_upload_rejected(a->svc);
}

/* ---- waiting for the service's start */

typedef struct start_wait {
    svc_waiter w;
    http_req *r;
    http_handler resume;
} start_wait;

static void start_ready(void *user)
{
    start_wait *sw = user;
    http_resume(sw->r);
}

static void start_wait_free(void *p)
{
    free(p);
}

/* Resumed: drop the wait, then the handler's own continuation. */
static http_outcome start_resumed(http_req *r)
{
    start_wait *sw = http_take_state(r);
    http_handler resume = sw->resume;
    free(sw);
    return resume(r);
}

http_outcome api_after_start(http_req *r, http_handler resume)
{
    svc *s = api_svc(r);
    if (svc_ready(s))
        return resume(r);
    start_wait *sw = calloc(1, sizeof *sw);
    if (!sw)
        return http_reply_error(r, 503, NULL, "out of memory");
    sw->w.fn = start_ready;
    sw->w.user = sw;
    sw->r = r;
    sw->resume = resume;
    http_set_state(r, sw, start_wait_free);
    http_outcome o = http_suspend(r, start_resumed);
    if (!svc_when_ready(s, &sw->w))
        http_resume(r);   /* became ready meanwhile */
    return o;
}

static const char *part_type(int part)
{
    if (part == SVC_PART_MANIFEST)
        return "application/json";
    if (part == UG_BLOB_HEIGHT_PNG)
        return "image/png";
    return "application/octet-stream";
}

void api_part_init(api_part *p, int part, const char *inputs, size_t len, int immutable)
{
    p->part = part;
    char t[40];
    http_etag_of(inputs, len, t);
    memcpy(p->plain, t, 40);
    http_etag_gz(t, p->gz);
    p->cache_control = immutable ? API_CC_IMMUTABLE : API_CC_SHORT;
}

int api_part_not_modified(http_req *r, const api_part *p, http_outcome *out)
{
    const char *inm = http_header(r, "If-None-Match");
    if (!inm || strchr(inm, '*') || !(http_etag_matches(r, p->plain) || http_etag_matches(r, p->gz)))
        return 0;
    int compressible = svc_part_compressible(p->part);
    *out = http_reply_not_modified(r, http_accepts_gzip(r) && compressible ? p->gz : p->plain, p->cache_control,
                                   compressible);
    return 1;
}

http_outcome api_part_reply(http_req *r, const api_part *p, svc_blob *blob, int is_gz)
{
    int compressible = svc_part_compressible(p->part);
    return http_reply(r, 200, &(http_body){
        .type = part_type(p->part), .data = svc_blob_data(blob), .len = svc_blob_len(blob),
        .mem = HTTP_MEM_SHARED, .release = svc_blob_unref, .release_cls = blob,
        .etag = is_gz ? p->gz : p->plain, .cache_control = p->cache_control,
        .vary = compressible && (is_gz || svc_blob_len(blob) >= HTTP_GZIP_MIN),
        .encoding = is_gz ? "gzip" : NULL});
}
