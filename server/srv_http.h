/*
 * srv_http.h - the HTTP layer on libmicrohttpd: request parsing (strict path
 * and query decoding), routing to the handlers, and the response helpers
 * every handler uses (JSON errors, ETag / If-None-Match, CORS, gzip).
 *
 * Request life: MHD's URI log callback allocates an srv_request holding the
 * raw request target; the access handler parses it, routes it, collects an
 * upload body (bounded, streamed) and calls the handler; the completion
 * callback records metrics and frees it.
 */
#ifndef SRV_HTTP_H
#define SRV_HTTP_H

#include <microhttpd.h>
#include <stddef.h>
#include <stdint.h>

#include "srv_server.h"

#define SRV_MAX_PATH 1024     /* raw path bytes (414 beyond) */
#define SRV_MAX_SEGS 32
#define SRV_MAX_QUERY 16
#define SRV_GZIP_MIN 2048
#define SRV_DRAIN_MAX (16u << 20)  /* body bytes read past a limit (chunked) before dropping */     /* bodies at least this large are gzip-compressed when accepted */

typedef enum srv_method { SRV_GET, SRV_HEAD, SRV_POST, SRV_OPTIONS, SRV_OTHER_METHOD } srv_method;

struct srv_render_job;

typedef struct srv_request {
    srv_server *srv;
    struct MHD_Connection *conn;
    char *raw;                  /* request target as received */
    srv_method method;
    const char *method_name;
    char *segs[SRV_MAX_SEGS];   /* decoded path segments */
    int nsegs;
    int trailing_slash;
    struct { char *key, *val; } query[SRV_MAX_QUERY];
    int nquery;
    srv_route route;
    unsigned status;            /* status queued (for metrics and logs) */
    double t0;
    int phase;                  /* 0 new, 1 receiving body, 2 answered */
    /* upload */
    uint8_t *body;
    size_t body_len, body_cap, body_limit;
    int body_too_large;
    size_t drained;
    /* render */
    struct srv_render_job *job;
    int suspended;
    int waiting_init;               /* suspended until the background init ends */
    struct srv_request *next_waiter;
} srv_request;

/* Start the daemon on cfg host/port; *port receives the bound port. */
int srv_http_start(srv_server *s, int *port, char *err);
/* Drain: stop accepting (the listening socket is closed), make every
 * further answer close its connection, and wait up to timeout for the
 * requests in flight and for the connections to close (or to sit idle with
 * nothing in flight for half a second). srv_http_settle waits up to max_s
 * for requests that came in on a connection still open since (e.g. while
 * the render threads stopped); srv_http_stop then closes what is left. */
void srv_http_quiesce(srv_server *s, int timeout_s);
void srv_http_settle(srv_server *s, double max_s);
void srv_http_stop(srv_server *s);

/* ---- helpers for handlers; each queues a response and returns MHD's result */

/* {"error":{"status","code","message"}}; printf-style message. */
enum MHD_Result srv_reply_error(srv_request *r, unsigned status, const char *code,
                                const char *fmt, ...) __attribute__((format(printf, 4, 5)));
/* 405 with Allow. */
enum MHD_Result srv_reply_method(srv_request *r, const char *allow);
/* Queue a response (adds nothing); records status. Does not destroy resp. */
enum MHD_Result srv_reply_response(srv_request *r, unsigned status, struct MHD_Response *resp);
/* A body copied (MUST_COPY) or borrowed for the process lifetime (PERSISTENT)
 * or taken (free()). gzip-compressed when the client accepts it and it is
 * large enough and `compressible`. etag may be NULL; cache_control NULL =
 * "no-store". Handles If-None-Match -> 304 when etag is given. */
typedef enum srv_body_mode { SRV_BODY_COPY, SRV_BODY_STATIC, SRV_BODY_FREE } srv_body_mode;
enum MHD_Result srv_reply_body(srv_request *r, unsigned status, const char *content_type,
                               void *data, size_t len, srv_body_mode mode, const char *etag,
                               const char *cache_control, int compressible);
/* JSON text (takes ownership of a malloc'd string). */
enum MHD_Result srv_reply_json(srv_request *r, unsigned status, char *json, const char *etag,
                               const char *cache_control);
/* 304 with the validators. */
enum MHD_Result srv_reply_not_modified(srv_request *r, const char *etag, const char *cache_control,
                                       int vary);

/* Headers every response gets (CORS). */
void srv_add_common_headers(struct MHD_Response *resp);
/* Does If-None-Match match etag (a quoted strong tag)? */
int srv_etag_matches(srv_request *r, const char *etag);
/* Does Accept-Encoding allow gzip? */
int srv_accepts_gzip(srv_request *r);
/* gzip (RFC 1952) of data, malloc'd; NULL on failure. */
uint8_t *srv_gzip(const void *data, size_t len, int level, size_t *out_len);
/* Query value by key, NULL when absent. */
const char *srv_query(const srv_request *r, const char *key);
/* 400 unless every query key is one of the NULL-terminated list. */
int srv_check_query(srv_request *r, const char *const *allowed);
/* "\"<32 hex>\"" from SHA-256 of a string. out: 40 bytes. */
void srv_etag_of(const void *data, size_t len, char out[40]);

/* Handlers (srv_api.c, srv_static.c). Called with the request fully read. */
enum MHD_Result srv_api_handle(srv_request *r);
/* Precomputed values of the API (call once before serving). */
void srv_api_init(srv_server *s);
/* Upload limits of a route before reading the body: 0 = no body accepted. */
size_t srv_api_body_limit(const srv_request *r);

#endif
