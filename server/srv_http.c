/* srv_http.c - libmicrohttpd glue: strict request-target parsing, body
 * collection with limits, response helpers (srv_http.h). */
#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>
#include <openssl/sha.h>
#include <zlib.h>

#include "srv_http.h"
#include "srv_parse.h"

double srv_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* The request target is parsed by srv_parse_target (srv_parse.c). */

static srv_route classify(const srv_request *r)
{
    char *const *s = r->segs;
    int n = r->nsegs;
    if (n == 0)
        return SRV_ROUTE_ROOT;
    if (!strcmp(s[0], "web"))
        return SRV_ROUTE_WEB;
    if (!strcmp(s[0], "vendor"))
        return SRV_ROUTE_VENDOR;
    if (!strcmp(s[0], "assets"))
        return SRV_ROUTE_ASSETS;
    if (n == 1 && !strcmp(s[0], "healthz"))
        return SRV_ROUTE_HEALTHZ;
    if (n == 1 && !strcmp(s[0], "readyz"))
        return SRV_ROUTE_READYZ;
    if (n == 1 && !strcmp(s[0], "metrics"))
        return SRV_ROUTE_METRICS;
    if (n == 1 && !strcmp(s[0], "openapi.json"))
        return SRV_ROUTE_OPENAPI;
    if (n >= 2 && !strcmp(s[0], "v1")) {
        if (!strcmp(s[1], "maps"))
            return n == 2 ? SRV_ROUTE_MAPS : SRV_ROUTE_MAP;
        if (!strcmp(s[1], "recipes"))
            return n == 2 ? SRV_ROUTE_RECIPES : SRV_ROUTE_RECIPE;
        if (!strcmp(s[1], "scenes")) {
            if (n == 3)
                return SRV_ROUTE_SCENE;
            if (n == 4 && !strcmp(s[3], "render.png"))
                return SRV_ROUTE_RENDER;
            return SRV_ROUTE_BLOB;
        }
    }
    return SRV_ROUTE_OTHER;
}

/* ------------------------------------------------------------ helpers */

void srv_add_common_headers(struct MHD_Response *resp)
{
    MHD_add_response_header(resp, "Access-Control-Allow-Origin", "*");
    MHD_add_response_header(resp, "Access-Control-Expose-Headers",
                            "ETag, Content-Length, Content-Encoding, Retry-After");
}

enum MHD_Result srv_reply_response(srv_request *r, unsigned status, struct MHD_Response *resp)
{
    r->status = status;
    r->phase = 2;
    /* Draining (SIGTERM): the connection closes after this answer instead
     * of waiting idle for a next request that would race with the close.
     * Set on the request, since the response may be a cached, shared one;
     * libmicrohttpd decides keep-alive from the request's Connection
     * tokens and then sends "Connection: close" itself. */
    if (atomic_load(&r->srv->stopping))
        MHD_set_connection_value(r->conn, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONNECTION, "close");
    return MHD_queue_response(r->conn, status, resp);
}

static const char *status_code_name(unsigned status)
{
    switch (status) {
    case 400: return "bad_request";
    case 401: return "unauthorized";
    case 403: return "forbidden";
    case 404: return "not_found";
    case 405: return "method_not_allowed";
    case 411: return "length_required";
    case 413: return "payload_too_large";
    case 414: return "uri_too_long";
    case 415: return "unsupported_media_type";
    case 422: return "unprocessable_entity";
    case 500: return "internal_error";
    case 503: return "unavailable";
    case 507: return "insufficient_storage";
    default: return "error";
    }
}

static enum MHD_Result reply_error_v(srv_request *r, unsigned status, const char *code,
                                     const char *allow, const char *retry_after, const char *fmt,
                                     va_list ap)
{
    char msg[1024];
    vsnprintf(msg, sizeof msg, fmt, ap);
    cJSON *root = cJSON_CreateObject();
    cJSON *e = cJSON_AddObjectToObject(root, "error");
    cJSON_AddNumberToObject(e, "status", status);
    cJSON_AddStringToObject(e, "code", code ? code : status_code_name(status));
    cJSON_AddStringToObject(e, "message", msg);
    char *json = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    size_t len = json ? strlen(json) : 0;
    struct MHD_Response *resp;
    if (json) {
        char *body = realloc(json, len + 2);
        if (body) {
            json = body;
            json[len++] = '\n';
            json[len] = 0;
        }
        resp = MHD_create_response_from_buffer_with_free_callback(len, json, free);
    } else {
        resp = MHD_create_response_from_buffer(0, (void *)"", MHD_RESPMEM_PERSISTENT);
    }
    if (!resp) {
        free(json);
        return MHD_NO;
    }
    srv_add_common_headers(resp);
    MHD_add_response_header(resp, "Content-Type", "application/json");
    MHD_add_response_header(resp, "Cache-Control", "no-store");
    if (allow)
        MHD_add_response_header(resp, "Allow", allow);
    if (retry_after)
        MHD_add_response_header(resp, "Retry-After", retry_after);
    if (status == 401)
        MHD_add_response_header(resp, "WWW-Authenticate", "Bearer realm=\"understory\"");
    enum MHD_Result ret = srv_reply_response(r, status, resp);
    MHD_destroy_response(resp);
    return ret;
}

enum MHD_Result srv_reply_error(srv_request *r, unsigned status, const char *code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    const char *retry = status == 503 ? "1" : NULL;
    enum MHD_Result ret = reply_error_v(r, status, code, NULL, retry, fmt, ap);
    va_end(ap);
    return ret;
}

static enum MHD_Result reply_error_allow(srv_request *r, const char *allow, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    enum MHD_Result ret = reply_error_v(r, 405, NULL, allow, NULL, fmt, ap);
    va_end(ap);
    return ret;
}

enum MHD_Result srv_reply_method(srv_request *r, const char *allow)
{
    return reply_error_allow(r, allow, "method %s not allowed on %s (allowed: %s)", r->method_name,
                             srv_route_name(r->route), allow);
}

void srv_etag_of(const void *data, size_t len, char out[40])
{
    unsigned char md[SHA256_DIGEST_LENGTH];
    SHA256(data, len, md);
    static const char hx[] = "0123456789abcdef";
    out[0] = '"';
    for (int i = 0; i < 16; i++) {
        out[1 + 2 * i] = hx[md[i] >> 4];
        out[2 + 2 * i] = hx[md[i] & 15];
    }
    out[33] = '"';
    out[34] = 0;
}

int srv_etag_matches(srv_request *r, const char *etag)
{
    const char *inm = MHD_lookup_connection_value(r->conn, MHD_HEADER_KIND, "If-None-Match");
    return srv_parse_etag_match(inm, etag);
}

int srv_accepts_gzip(srv_request *r)
{
    const char *ae = MHD_lookup_connection_value(r->conn, MHD_HEADER_KIND, "Accept-Encoding");
    return srv_parse_accepts_gzip(ae);
}

uint8_t *srv_gzip(const void *data, size_t len, int level, size_t *out_len)
{
    z_stream zs;
    memset(&zs, 0, sizeof zs);
    if (deflateInit2(&zs, level, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
        return NULL;
    uLong bound = deflateBound(&zs, (uLong)len);
    uint8_t *out = malloc(bound);
    if (!out) {
        deflateEnd(&zs);
        return NULL;
    }
    zs.next_in = (Bytef *)data;
    zs.avail_in = (uInt)len;
    zs.next_out = out;
    zs.avail_out = (uInt)bound;
    int rc = deflate(&zs, Z_FINISH);
    *out_len = zs.total_out;
    deflateEnd(&zs);
    if (rc != Z_STREAM_END) {
        free(out);
        return NULL;
    }
    return out;
}

enum MHD_Result srv_reply_not_modified(srv_request *r, const char *etag, const char *cache_control,
                                       int vary)
{
    struct MHD_Response *resp = MHD_create_response_from_buffer(0, (void *)"", MHD_RESPMEM_PERSISTENT);
    if (!resp)
        return MHD_NO;
    srv_add_common_headers(resp);
    MHD_add_response_header(resp, "ETag", etag);
    if (cache_control)
        MHD_add_response_header(resp, "Cache-Control", cache_control);
    if (vary)
        MHD_add_response_header(resp, "Vary", "Accept-Encoding");
    enum MHD_Result ret = srv_reply_response(r, 304, resp);
    MHD_destroy_response(resp);
    return ret;
}

enum MHD_Result srv_reply_body(srv_request *r, unsigned status, const char *content_type,
                               void *data, size_t len, srv_body_mode mode, const char *etag,
                               const char *cache_control, int compressible)
{
    int vary = compressible && len >= SRV_GZIP_MIN;
    if (etag && status == 200 && srv_etag_matches(r, etag)) {
        if (mode == SRV_BODY_FREE)
            free(data);
        return srv_reply_not_modified(r, etag, cache_control, vary);
    }
    struct MHD_Response *resp = NULL;
    int gz = 0;
    if (vary && r->method != SRV_HEAD && srv_accepts_gzip(r)) {
        size_t zlen;
        uint8_t *z = srv_gzip(data, len, 6, &zlen);
        if (z && zlen < len) {
            resp = MHD_create_response_from_buffer_with_free_callback(zlen, z, free);
            gz = 1;
        } else {
            free(z);
        }
    }
    if (resp) {
        if (mode == SRV_BODY_FREE)
            free(data);
    } else if (mode == SRV_BODY_FREE) {
        resp = MHD_create_response_from_buffer_with_free_callback(len, data, free);
        if (!resp)
            free(data);
    } else {
        resp = MHD_create_response_from_buffer(len, data, mode == SRV_BODY_STATIC
                                                              ? MHD_RESPMEM_PERSISTENT
                                                              : MHD_RESPMEM_MUST_COPY);
    }
    if (!resp)
        return srv_reply_error(r, 500, NULL, "out of memory");
    srv_add_common_headers(resp);
    MHD_add_response_header(resp, "Content-Type", content_type);
    MHD_add_response_header(resp, "Cache-Control", cache_control ? cache_control : "no-store");
    if (etag)
        MHD_add_response_header(resp, "ETag", etag);
    if (vary)
        MHD_add_response_header(resp, "Vary", "Accept-Encoding");
    if (gz)
        MHD_add_response_header(resp, "Content-Encoding", "gzip");
    enum MHD_Result ret = srv_reply_response(r, status, resp);
    MHD_destroy_response(resp);
    return ret;
}

enum MHD_Result srv_reply_json(srv_request *r, unsigned status, char *json, const char *etag,
                               const char *cache_control)
{
    if (!json)
        return srv_reply_error(r, 500, NULL, "out of memory");
    return srv_reply_body(r, status, "application/json", json, strlen(json), SRV_BODY_FREE, etag,
                          cache_control, 1);
}

const char *srv_query(const srv_request *r, const char *key)
{
    for (int i = 0; i < r->nquery; i++)
        if (!strcmp(r->query[i].key, key))
            return r->query[i].val;
    return NULL;
}

int srv_check_query(srv_request *r, const char *const *allowed)
{
    for (int i = 0; i < r->nquery; i++) {
        int ok = 0;
        for (const char *const *a = allowed; a && *a; a++)
            if (!strcmp(*a, r->query[i].key))
                ok = 1;
        if (!ok) {
            char list[256] = "";
            size_t o = 0;
            for (const char *const *a = allowed; a && *a; a++)
                o += (size_t)snprintf(list + o, o < sizeof list ? sizeof list - o : 0, "%s%s",
                                      o ? ", " : "", *a);
            srv_reply_error(r, 400, "unknown_parameter", "unknown query parameter '%.64s' (allowed: %s)",
                            r->query[i].key, allowed && *allowed ? list : "none");
            return 0;
        }
    }
    return 1;
}

/* ------------------------------------------------------------ MHD glue */

static void *on_uri(void *cls, const char *uri, struct MHD_Connection *conn)
{
    srv_server *s = cls;
    srv_request *r = calloc(1, sizeof *r);
    if (!r)
        return NULL;
    r->srv = s;
    r->conn = conn;
    r->raw = strdup(uri ? uri : "");
    r->t0 = srv_now();
    r->route = SRV_ROUTE_OTHER;
    atomic_fetch_add(&s->inflight, 1);
    return r;
}

static void request_free(srv_request *r)
{
    for (int i = 0; i < r->nsegs; i++)
        free(r->segs[i]);
    for (int i = 0; i < r->nquery; i++) {
        free(r->query[i].key);
        free(r->query[i].val);
    }
    free(r->body);
    free(r->raw);
    free(r);
}

void srv_api_request_done(srv_request *r);   /* srv_api.c: releases render state */

static void on_completed(void *cls, struct MHD_Connection *conn, void **req_cls,
                         enum MHD_RequestTerminationCode toe)
{
    srv_server *s = cls;
    (void)conn;
    srv_request *r = *req_cls;
    if (!r)
        return;
    *req_cls = NULL;
    double dt = srv_now() - r->t0;
    unsigned status = r->status ? r->status : 0;
    if (toe != MHD_REQUEST_TERMINATED_COMPLETED_OK && !status)
        status = 499;   /* client went away (or the server gave up) before an answer */
    srv_metrics_request(s->metrics, r->route, status, dt);
    if (s->cfg.log_requests)
        fprintf(stderr, "HTTP: %s %.200s %u %.2fms%s\n", r->method_name ? r->method_name : "-",
                r->raw ? r->raw : "", status, dt * 1e3,
                toe == MHD_REQUEST_TERMINATED_COMPLETED_OK ? "" : " (incomplete)");
    srv_api_request_done(r);
    request_free(r);
    atomic_fetch_sub(&s->inflight, 1);
}

static int token_ok(srv_server *s, struct MHD_Connection *conn)
{
    if (!s->cfg.token)
        return 1;
    const char *h = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, "Authorization");
    if (!h || strncmp(h, "Bearer ", 7) != 0)
        return 0;
    h += 7;
    size_t a = strlen(h), b = strlen(s->cfg.token);
    unsigned diff = (unsigned)(a ^ b);
    for (size_t i = 0; i < a && i < b; i++)
        diff |= (unsigned)(h[i] ^ s->cfg.token[i]);
    return diff == 0 && a == b;
}

enum MHD_Result srv_api_resume(srv_request *r);   /* srv_api.c */

static enum MHD_Result on_request(void *cls, struct MHD_Connection *conn, const char *url,
                                  const char *method, const char *version, const char *upload_data,
                                  size_t *upload_data_size, void **req_cls)
{
    srv_server *s = cls;
    (void)url;
    (void)version;
    srv_request *r = *req_cls;
    if (!r)
        return MHD_NO;   /* allocation failed in on_uri: drop the connection */
    r->conn = conn;
    if (r->phase == 0) {
        r->method_name = method;
        r->method = !strcmp(method, "GET")       ? SRV_GET
                    : !strcmp(method, "HEAD")    ? SRV_HEAD
                    : !strcmp(method, "POST")    ? SRV_POST
                    : !strcmp(method, "OPTIONS") ? SRV_OPTIONS
                                                 : SRV_OTHER_METHOD;
        const char *why = NULL;
        unsigned st = srv_parse_target(r, &why);
        if (st) {
            r->route = SRV_ROUTE_OTHER;
            return srv_reply_error(r, st, st == 414 ? "uri_too_long" : "bad_path", "%s", why);
        }
        r->route = classify(r);
        if (r->method == SRV_POST) {
            size_t limit = srv_api_body_limit(r);
            if (limit) {
                if (!token_ok(s, conn))
                    return srv_reply_error(r, 401, NULL,
                                           "this server requires 'Authorization: Bearer <token>' "
                                           "on uploads");
                const char *cl = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, "Content-Length");
                if (cl) {
                    char *end;
                    errno = 0;
                    unsigned long long n = strtoull(cl, &end, 10);
                    if (errno || *end || n > limit) {
                        srv_metrics_upload_rejected(s->metrics);
                        return srv_reply_error(r, 413, NULL,
                                               "body of %s bytes exceeds the limit of %zu bytes", cl,
                                               limit);
                    }
                }
                r->body_limit = limit;
                r->phase = 1;
                return MHD_YES;
            }
        }
        /* A body this route does not take: answer now (405, 404, ...) without
         * reading it; MHD then closes the connection. */
        const char *cl = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, "Content-Length");
        const char *te = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, "Transfer-Encoding");
        if ((cl && strcmp(cl, "0")) || te) {
            r->phase = 2;
            return srv_api_handle(r);
        }
        /* Answer on the next call, once MHD has the whole request: a response
         * queued now would be "early" and MHD would close the connection. */
        r->phase = 1;
        return MHD_YES;
    }
    if (r->phase == 1) {
        if (*upload_data_size) {
            size_t n = *upload_data_size;
            *upload_data_size = 0;
            if (r->body_too_large) {
                /* libmicrohttpd cannot answer in the middle of a body: drain
                 * (never buffering) up to SRV_DRAIN_MAX more, then drop. */
                r->drained += n;
                return r->drained > r->body_limit + SRV_DRAIN_MAX ? MHD_NO : MHD_YES;
            }
            if (!r->body_limit || r->body_len + n > r->body_limit) {
                r->body_too_large = 1;
                r->drained = r->body_len + n;
                free(r->body);
                r->body = NULL;
                r->body_len = r->body_cap = 0;
                srv_metrics_upload_rejected(s->metrics);
                return MHD_YES;
            }
            if (r->body_len + n > r->body_cap) {
                size_t nc = r->body_cap ? r->body_cap : 65536;
                while (nc < r->body_len + n)
                    nc *= 2;
                if (nc > r->body_limit)
                    nc = r->body_limit;
                uint8_t *nb = realloc(r->body, nc);
                if (!nb)
                    return srv_reply_error(r, 500, NULL, "out of memory receiving the body");
                r->body = nb;
                r->body_cap = nc;
            }
            memcpy(r->body + r->body_len, upload_data, n);
            r->body_len += n;
            return MHD_YES;
        }
        if (r->body_too_large) {
            if (!r->body_limit)
                return srv_reply_error(r, 413, NULL, "this route takes no request body");
            return srv_reply_error(r, 413, NULL, "body exceeds the limit of %zu bytes", r->body_limit);
        }
        r->phase = 2;
        return srv_api_handle(r);
    }
    /* phase 2: answered already, or resumed after a render */
    if (*upload_data_size) {
        *upload_data_size = 0;
        return MHD_YES;
    }
    if (r->suspended) {
        r->suspended = 0;
        return srv_api_resume(r);
    }
    return MHD_YES;
}

static void on_log(void *cls, const char *fmt, va_list ap)
{
    (void)cls;
    char buf[512];
    vsnprintf(buf, sizeof buf, fmt, ap);
    size_t n = strlen(buf);
    while (n && (buf[n - 1] == '\n' || buf[n - 1] == '\r'))
        buf[--n] = 0;
    fprintf(stderr, "HTTP: libmicrohttpd: %s\n", buf);
}

int srv_http_start(srv_server *s, int *port, char *err)
{
    struct sockaddr_in6 a6;
    struct sockaddr_in a4;
    struct sockaddr *sa;
    unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_AUTO | MHD_ALLOW_SUSPEND_RESUME |
                     MHD_USE_ITC | MHD_USE_ERROR_LOG;
    memset(&a4, 0, sizeof a4);
    memset(&a6, 0, sizeof a6);
    if (inet_pton(AF_INET, s->cfg.host, &a4.sin_addr) == 1) {
        a4.sin_family = AF_INET;
        a4.sin_port = htons((uint16_t)s->cfg.port);
        sa = (struct sockaddr *)&a4;
    } else if (inet_pton(AF_INET6, s->cfg.host, &a6.sin6_addr) == 1) {
        a6.sin6_family = AF_INET6;
        a6.sin6_port = htons((uint16_t)s->cfg.port);
        sa = (struct sockaddr *)&a6;
        flags |= MHD_USE_IPv6;
    } else if (!strcmp(s->cfg.host, "localhost")) {
        inet_pton(AF_INET, "127.0.0.1", &a4.sin_addr);
        a4.sin_family = AF_INET;
        a4.sin_port = htons((uint16_t)s->cfg.port);
        sa = (struct sockaddr *)&a4;
    } else {
        snprintf(err, UG_ERR_SIZE, "--host '%.100s': expected a numeric IPv4/IPv6 address or localhost",
                 s->cfg.host);
        return -1;
    }
    struct MHD_OptionItem opts[] = {
        {MHD_OPTION_SOCK_ADDR, 0, sa},
        {MHD_OPTION_THREAD_POOL_SIZE, s->cfg.threads, NULL},
        {MHD_OPTION_CONNECTION_TIMEOUT, s->cfg.connection_timeout, NULL},
        {MHD_OPTION_CONNECTION_LIMIT, s->cfg.max_connections, NULL},
        {MHD_OPTION_CONNECTION_MEMORY_LIMIT, (intptr_t)s->cfg.connection_memory, NULL},
        {MHD_OPTION_LISTEN_BACKLOG_SIZE, 511, NULL},
        {MHD_OPTION_SIGPIPE_HANDLED_BY_APP, 1, NULL},
        {MHD_OPTION_END, 0, NULL},
    };
    s->daemon = MHD_start_daemon(flags, 0, NULL, NULL, on_request, s,
                                 MHD_OPTION_EXTERNAL_LOGGER, on_log, s,
                                 MHD_OPTION_URI_LOG_CALLBACK, on_uri, s,
                                 MHD_OPTION_NOTIFY_COMPLETED, on_completed, s,
                                 MHD_OPTION_ARRAY, opts, MHD_OPTION_END);
    if (!s->daemon) {
        snprintf(err, UG_ERR_SIZE, "cannot listen on %.100s:%d: %s", s->cfg.host, s->cfg.port,
                 errno ? strerror(errno) : "libmicrohttpd failed to start");
        return -1;
    }
    const union MHD_DaemonInfo *info = MHD_get_daemon_info(s->daemon, MHD_DAEMON_INFO_BIND_PORT);
    *port = info ? info->port : s->cfg.port;
    return 0;
}

static unsigned open_connections(srv_server *s)
{
    const union MHD_DaemonInfo *i = MHD_get_daemon_info(s->daemon, MHD_DAEMON_INFO_CURRENT_CONNECTIONS);
    return i ? i->num_connections : 0;
}

/* Drain, in order:
 * 1. no new connections (the listening socket is closed);
 * 2. every answer from now on closes its connection (srv_reply_response),
 *    so a keep-alive connection carries at most one more request;
 * 3. wait until no connection is open, or until no request has been in
 *    flight for SRV_DRAIN_QUIET_S (what is left are idle keep-alive
 *    connections, closed by srv_http_stop: a proxy resends a request that
 *    crosses that close), or until timeout_s. */
#define SRV_DRAIN_QUIET_S 0.5

void srv_http_quiesce(srv_server *s, int timeout_s)
{
    if (!s->daemon)
        return;
    atomic_store(&s->stopping, 1);
    MHD_socket ls = MHD_quiesce_daemon(s->daemon);
    if (ls != MHD_INVALID_SOCKET)
        close(ls);
    double now = srv_now(), deadline = now + timeout_s, quiet_since = now;
    for (;;) {
        if (atomic_load(&s->inflight) > 0)
            quiet_since = now;
        else if (open_connections(s) == 0 || now - quiet_since >= SRV_DRAIN_QUIET_S)
            break;
        if (now >= deadline)
            break;
        struct timespec ts = {0, 10 * 1000 * 1000};
        nanosleep(&ts, NULL);
        now = srv_now();
    }
    int left = atomic_load(&s->inflight);
    if (left > 0)
        fprintf(stderr, "HTTP: %d request(s) still in flight after %d s, closing them\n", left, timeout_s);
}

void srv_http_settle(srv_server *s, double max_s)
{
    if (!s->daemon)
        return;
    double deadline = srv_now() + max_s;
    while (atomic_load(&s->inflight) > 0 && srv_now() < deadline) {
        struct timespec ts = {0, 5 * 1000 * 1000};
        nanosleep(&ts, NULL);
    }
}

void srv_http_stop(srv_server *s)
{
    if (!s->daemon)
        return;
    MHD_stop_daemon(s->daemon);
    s->daemon = NULL;
}
