/*
 * http.h - the HTTP layer: a libmicrohttpd daemon serving a route table.
 *
 * It knows nothing of scenes: the program hands it a table of routes (data:
 * method set, path pattern, allowed query keys, body limit, whether the
 * bearer token is needed, the metrics label and the handler) and an opaque
 * application pointer. For every request it
 *   1. parses the request target strictly (http_parse.h: 400 / 414),
 *   2. finds the route: no pattern matches -> 404; OPTIONS -> the CORS
 *      preflight (204) with the methods of the matching rows; a method no
 *      matching row takes -> 405 with Allow,
 *   3. checks the query keys against the row (400 unknown_parameter), the
 *      token (401) and the declared body size (413) before reading a byte
 *      of the body, collects the body within the row's limit,
 *   4. calls the row's handler, which answers through the reply API
 *      (http_reply.h) or suspends the request (http_suspend) until some
 *      other thread calls http_resume,
 *   5. reports (route, status, seconds) to the desc's on_done hook.
 * Handlers never see libmicrohttpd.
 *
 * Path patterns are literal segments, "{name}" (one whole segment),
 * "{name}.ext" (a segment ending in ".ext"; name = what precedes it) and a
 * final "{name+}" (one or more remaining segments, joined by '/'). "/" is
 * the root. A trailing slash matches nothing. The first row whose pattern
 * and method match wins, so specific rows go before catch-alls.
 *
 * Threads: handlers run on the daemon's worker threads; http_resume may be
 * called from any thread. No globals: several servers may run in a process.
 */
#ifndef HTTP_H
#define HTTP_H

#include <stddef.h>
#include <stdint.h>

/* Methods as bits of a route's method set. A row with HTTP_GET also takes
 * HEAD (answered like GET, without the body). */
enum {
    HTTP_GET = 1u << 0,
    HTTP_HEAD = 1u << 1,
    HTTP_POST = 1u << 2,
    HTTP_OPTIONS = 1u << 3,
    HTTP_OTHER = 1u << 4,   /* any other method: never in a route's set */
};

#define HTTP_MAX_SEGS 32        /* path segments (404 beyond: no route has more) */
#define HTTP_MAX_QUERY 16       /* query parameters (400 beyond) */
#define HTTP_MAX_PATH 1024      /* raw path bytes (414 beyond) */
#define HTTP_MAX_QUERY_BYTES 4096
#define HTTP_MAX_PARAMS 8       /* captures of one pattern */

typedef struct http_req http_req;

/* What a handler returns: HTTP_DONE once it has queued its reply (every
 * http_reply* function returns it, or HTTP_FAILED when even the reply could
 * not be queued: the connection is then closed), HTTP_SUSPENDED from
 * http_suspend. */
typedef enum http_outcome { HTTP_DONE = 0, HTTP_SUSPENDED = 1, HTTP_FAILED = -1 } http_outcome;

typedef http_outcome (*http_handler)(http_req *r);

typedef struct http_route {
    unsigned methods;             /* HTTP_GET, HTTP_POST, ... */
    const char *pattern;          /* "/v1/scenes/{seed}/instances/{kind}.bin" */
    http_handler handler;
    const char *metric;           /* label of the request metrics ("scene") */
    const char *const *query;     /* allowed query keys, NULL-terminated; NULL = none;
                                     http_any_query = any (the page's own permalink) */
    size_t body_limit;            /* bytes; 0 = the route takes no body */
    int auth;                     /* 1 = needs "Authorization: Bearer <token>" when a token is set */
    const void *arg;              /* a constant for the handler (http_route_arg) */
    const char *summary;          /* one line, for docs and the route test */
} http_route;

/* A route's query list that allows every key. */
extern const char *const http_any_query[];

typedef struct http_desc {
    const char *host;             /* numeric IPv4 / IPv6 or "localhost" */
    int port;                     /* 0 = any free port */
    int threads;                  /* worker threads, >= 1 */
    int connection_timeout;       /* idle seconds */
    int max_connections;
    int per_ip_connections;       /* connections from one address; 0 = no limit */
    double head_timeout;          /* seconds for a request head to arrive completely
                                     (from the connection's start or its last answer);
                                     0 = only connection_timeout */
    double body_timeout;          /* seconds for a whole request body; 0 = none */
    size_t connection_memory;     /* per-connection buffer (request head) */
    uint64_t upload_memory;       /* bytes of request bodies being received at once
                                     (503 beyond); 0 = no limit */
    const char *token;            /* NULL = no route needs one */
    const http_route *routes;     /* borrowed for the server's life */
    size_t nroutes;
    void *app;                    /* http_app(r) */
    /* Optional hooks, on the worker threads. route is NULL when no row matched. */
    void (*on_done)(void *app, const http_route *route, unsigned status, double seconds);
    void (*on_body_rejected)(void *app);   /* an upload refused with 413 */
    int log_requests;             /* one stderr line per request */
} http_desc;

typedef struct http_server http_server;

/* Listen and serve. *port receives the bound port. NULL with err
 * (UG_ERR_SIZE bytes, NULL allowed) when the address is unusable or taken. */
http_server *http_start(const http_desc *desc, int *port, char *err);
/* Drain: close the listening socket, make every further answer close its
 * connection, and wait up to timeout_s for the requests in flight and for
 * the connections to close (or to sit idle with nothing in flight for half
 * a second). */
void http_quiesce(http_server *s, int timeout_s);
/* Wait up to max_s for requests that came in on a connection still open
 * since http_quiesce (e.g. while the render threads stopped). */
void http_settle(http_server *s, double max_s);
/* Close every connection and free the server. NULL ok. */
void http_stop(http_server *s);
/* Requests between their first byte and their completion. */
int http_inflight(const http_server *s);
/* The libmicrohttpd version in use ("1.0.1"). */
const char *http_library_version(void);
/* Connections open now, and those closed for missing their deadline. */
int http_connections(const http_server *s);
/* Bytes of request bodies reserved now (against upload_memory). */
uint64_t http_upload_bytes(const http_server *s);
/* What one connection may hold: the connection memory and libmicrohttpd's
 * and this layer's state for it (HTTP_CONNECTION_OVERHEAD). */
#define HTTP_CONNECTION_OVERHEAD 4096u
uint64_t http_connection_bytes(const http_server *s);
int http_max_connections(const http_server *s);
uint64_t http_deadline_closes(const http_server *s);
/* 1 once http_quiesce has begun. */
int http_draining(const http_server *s);

/* ---- the request, for handlers */

void *http_app(const http_req *r);
const http_route *http_route_of(const http_req *r);
const void *http_route_arg(const http_req *r);
unsigned http_method(const http_req *r);          /* one HTTP_* bit */
const char *http_method_name(const http_req *r);  /* as received */
/* A path capture of the route's pattern by name; NULL when absent. */
const char *http_param(const http_req *r, const char *name);
/* A query value by key (percent-decoded), NULL when absent. */
const char *http_query(const http_req *r, const char *key);
/* A request header, NULL when absent. */
const char *http_header(const http_req *r, const char *name);
/* The collected body (NULL, 0 when none). */
const uint8_t *http_request_body(const http_req *r, size_t *len);
/* Does If-None-Match match this strong etag (quoted)? */
int http_etag_matches(const http_req *r, const char *etag);
/* Does Accept-Encoding allow gzip? */
int http_accepts_gzip(const http_req *r);

/* Handler state that outlives one handler call (a suspended request):
 * cleanup(state) runs when the request ends, however it ends. */
void http_set_state(http_req *r, void *state, void (*cleanup)(void *state));
void *http_state(const http_req *r);
/* Take the state back without its cleanup running. */
void *http_take_state(http_req *r);

/* Park the request: the handler returns what this returns. After some
 * thread calls http_resume(r), `resume` is called on a worker thread with
 * the same request and answers it (or suspends it again). Call it before
 * handing r to the thread that will resume it (http_resume on a request
 * not yet suspended is not allowed). */
http_outcome http_suspend(http_req *r, http_handler resume);
void http_resume(http_req *r);

#endif
