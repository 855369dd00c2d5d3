/* http_server.c - the libmicrohttpd daemon and the life of a request:
 * target parsing, routing from the table, checks from the row, body
 * collection, the handler call, suspension, completion (http.h). */
#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "http_internal.h"
#include "http_reply.h"
#include "ug.h"

#define HTTP_DRAIN_MAX (16u << 20)   /* body bytes read past a limit before dropping */

double http__now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* ------------------------------------------------------------ accessors */

void *http_app(const http_req *r) { return r->srv->desc.app; }
const http_route *http_route_of(const http_req *r) { return r->route; }
const void *http_route_arg(const http_req *r) { return r->route ? r->route->arg : NULL; }
unsigned http_method(const http_req *r) { return r->method; }
const char *http_method_name(const http_req *r) { return r->method_name ? r->method_name : "-"; }
const char *http_param(const http_req *r, const char *name) { return http_match_get(&r->match, name); }
const char *http_query(const http_req *r, const char *key) { return http_target_query(&r->target, key); }

const char *http_header(const http_req *r, const char *name)
{
    return MHD_lookup_connection_value(r->conn, MHD_HEADER_KIND, name);
}

const uint8_t *http_request_body(const http_req *r, size_t *len)
{
    *len = r->body_len;
    return r->body;
}

int http_etag_matches(const http_req *r, const char *etag)
{
    return http_parse_etag_match(http_header(r, "If-None-Match"), etag);
}

int http_accepts_gzip(const http_req *r)
{
    return http_parse_accepts_gzip(http_header(r, "Accept-Encoding"));
}

void http_set_state(http_req *r, void *state, void (*cleanup)(void *state))
{
    r->state = state;
    r->state_cleanup = cleanup;
}

void *http_state(const http_req *r) { return r->state; }

void *http_take_state(http_req *r)
{
    void *s = r->state;
    r->state = NULL;
    r->state_cleanup = NULL;
    return s;
}

http_outcome http_suspend(http_req *r, http_handler resume)
{
    r->resume = resume;
    r->resumed = 0;
    MHD_suspend_connection(r->conn);
    return HTTP_SUSPENDED;
}

void http_resume(http_req *r)
{
    /* r may be answered and freed by a worker thread as soon as this returns */
    MHD_resume_connection(r->conn);
}

int http_inflight(const http_server *s) { return atomic_load(&((http_server *)s)->inflight); }
const char *http_library_version(void) { return MHD_get_version(); }
uint64_t http_deadline_closes(const http_server *s)
{
    return (uint64_t)atomic_load(&((http_server *)s)->deadline_closes);
}

uint64_t http_upload_bytes(const http_server *s)
{
    return (uint64_t)atomic_load(&((http_server *)s)->upload_used);
}

uint64_t http_connection_bytes(const http_server *s)
{
    return (uint64_t)s->desc.connection_memory + HTTP_CONNECTION_OVERHEAD;
}

int http_max_connections(const http_server *s)
{
    return s->desc.max_connections;
}

/* Take n more bytes of the upload budget for r: 0, or -1 when they do not fit. */
static int upload_reserve(http_req *r, uint64_t n)
{
    http_server *s = r->srv;
    if (!s->desc.upload_memory) {
        atomic_fetch_add(&s->upload_used, n);
        r->reserved += n;
        return 0;
    }
    uint_fast64_t cur = atomic_load(&s->upload_used);
    do {
        if (cur + n > s->desc.upload_memory)
            return -1;
    } while (!atomic_compare_exchange_weak(&s->upload_used, &cur, cur + n));
    r->reserved += n;
    return 0;
}

int http_connections(const http_server *s)
{
    http_server *m = (http_server *)s;
    pthread_mutex_lock(&m->conn_lock);
    int n = m->nconns;
    pthread_mutex_unlock(&m->conn_lock);
    return n;
}

/* ---------------------------------------------------------- deadlines
 *
 * libmicrohttpd's connection timeout restarts with every byte, so a client
 * trickling one header line every few seconds would hold its slot for ever
 * (slowloris). Every connection is tracked from its start: a request head
 * must be complete within head_timeout of the connection's start or of its
 * last answer, a body within body_timeout of its head. Once more than half
 * the connection slots are taken, heads get one second at most, so slow
 * clients cannot crowd out quick ones. A connection past its deadline is
 * shut down (shutdown(2): libmicrohttpd then sees the end of the stream and
 * closes it in its own thread). */

static void conn_set(http_server *s, http_conn *c, int state)
{
    if (!c)
        return;
    pthread_mutex_lock(&s->conn_lock);
    c->state = state;
    c->since = http__now();
    pthread_mutex_unlock(&s->conn_lock);
}

static void on_connection(void *cls, struct MHD_Connection *conn, void **socket_context,
                          enum MHD_ConnectionNotificationCode toe)
{
    http_server *s = cls;
    if (toe == MHD_CONNECTION_NOTIFY_STARTED) {
        http_conn *c = calloc(1, sizeof *c);
        if (!c)
            return;
        const union MHD_ConnectionInfo *ci = MHD_get_connection_info(conn, MHD_CONNECTION_INFO_CONNECTION_FD);
        c->fd = ci ? ci->connect_fd : -1;
        c->since = http__now();
        c->state = CONN_HEAD;
        pthread_mutex_lock(&s->conn_lock);
        c->next = s->conns;
        if (s->conns)
            s->conns->prev = c;
        s->conns = c;
        s->nconns++;
        pthread_mutex_unlock(&s->conn_lock);
        *socket_context = c;
    } else if (toe == MHD_CONNECTION_NOTIFY_CLOSED) {
        http_conn *c = *socket_context;
        if (!c)
            return;
        pthread_mutex_lock(&s->conn_lock);
        if (c->prev)
            c->prev->next = c->next;
        else
            s->conns = c->next;
        if (c->next)
            c->next->prev = c->prev;
        s->nconns--;
        pthread_mutex_unlock(&s->conn_lock);
        free(c);
        *socket_context = NULL;
    }
}

/* Answer a request the watchdog ends itself, straight on the socket: only
 * while libmicrohttpd is still receiving it (CONN_HEAD with a request line
 * in, or CONN_BODY), so no byte of another answer has been written. The
 * JSON error of http_reply.c, with its CORS headers and Connection: close. */
static void watchdog_answer(http_conn *c, unsigned status, const char *reason, const char *code,
                            const char *message)
{
    char date[64] = "";
    time_t now = time(NULL);
    struct tm tm;
    if (gmtime_r(&now, &tm))
        strftime(date, sizeof date, "%a, %d %b %Y %H:%M:%S GMT", &tm);
    char body[512], msg[1024];
    int bn = snprintf(body, sizeof body, "{\"error\":{\"status\":%u,\"code\":\"%s\",\"message\":\"%s\"}}\n",
                      status, code, message);
    if (bn < 0 || (size_t)bn >= sizeof body)
        return;
    int n = snprintf(msg, sizeof msg,
                     "HTTP/1.1 %u %s\r\nDate: %s\r\nConnection: close\r\n"
                     "Access-Control-Allow-Origin: *\r\n"
                     "Access-Control-Expose-Headers: ETag, Content-Length, Content-Encoding, Retry-After\r\n"
                     "Content-Type: application/json\r\nCache-Control: no-store\r\n"
                     "Content-Length: %d\r\n\r\n%s",
                     status, reason, date, bn, body);
    if (n < 0 || (size_t)n >= sizeof msg)
        return;
    /* The socket is non-blocking and nothing was written on it: the whole
     * answer fits its send buffer. */
    if (send(c->fd, msg, (size_t)n, MSG_NOSIGNAL | MSG_DONTWAIT) == n)
        c->answered = status;
}

/* The client closed its sending side with a body still incomplete: the
 * body can never arrive. (libmicrohttpd sees that end of stream only when
 * more data comes.) A peek sees it once libmicrohttpd has read the rest. */
static int peer_finished(int fd)
{
    char b;
    return recv(fd, &b, 1, MSG_PEEK | MSG_DONTWAIT) == 0;
}

static void *watchdog_main(void *arg)
{
    http_server *s = arg;
    const double head = s->desc.head_timeout, body = s->desc.body_timeout;
    while (!atomic_load(&s->stop_watchdog)) {
        struct timespec ts = {0, 100 * 1000 * 1000};
        nanosleep(&ts, NULL);
        double now = http__now();
        pthread_mutex_lock(&s->conn_lock);
        int pressure = s->nconns * 2 > s->desc.max_connections;
        double head_limit = pressure && (head <= 0 || head > 1.0) ? 1.0 : head;
        for (http_conn *c = s->conns; c; c = c->next) {
            if (c->fd < 0 || (c->state != CONN_HEAD && c->state != CONN_BODY))
                continue;
            double limit = c->state == CONN_HEAD ? head_limit : body;
            int late = limit > 0 && now - c->since > limit;
            int cut = c->state == CONN_BODY && !late && peer_finished(c->fd);
            if (!late && !cut)
                continue;
            if (cut) {
                watchdog_answer(c, 400, "Bad Request", "bad_request",
                                "the client closed its side of the connection before the request body "
                                "was complete");
            } else if (c->state == CONN_BODY || c->partial) {
                char m[160];
                snprintf(m, sizeof m, "the request %s did not arrive within %g s",
                         c->state == CONN_BODY ? "body" : "head", limit);
                watchdog_answer(c, 408, "Request Timeout", "request_timeout", m);
                atomic_fetch_add(&s->deadline_closes, 1);
            } else {
                atomic_fetch_add(&s->deadline_closes, 1);   /* idle: closed without a word */
            }
            /* libmicrohttpd then reads the end of the stream and closes the
             * connection on its own thread. */
            shutdown(c->fd, SHUT_RDWR);
            c->state = CONN_BUSY;   /* once */
        }
        pthread_mutex_unlock(&s->conn_lock);
    }
    return NULL;
}
int http_draining(const http_server *s) { return atomic_load(&((http_server *)s)->draining); }

/* ------------------------------------------------------------ request life */

static void *on_uri(void *cls, const char *uri, struct MHD_Connection *conn)
{
    http_server *s = cls;
    http_req *r = calloc(1, sizeof *r);
    if (!r)
        return NULL;
    r->srv = s;
    r->conn = conn;
    r->raw = strdup(uri ? uri : "");
    r->t0 = http__now();
    const union MHD_ConnectionInfo *ci = MHD_get_connection_info(conn, MHD_CONNECTION_INFO_SOCKET_CONTEXT);
    r->track = ci ? ci->socket_context : NULL;
    if (r->track) {
        pthread_mutex_lock(&s->conn_lock);
        r->track->partial = 1;   /* a deadline now answers 408 */
        pthread_mutex_unlock(&s->conn_lock);
    }
    atomic_fetch_add(&s->inflight, 1);
    return r;
}

static void request_free(http_req *r)
{
    if (r->reserved)
        atomic_fetch_sub(&r->srv->upload_used, r->reserved);
    if (r->state && r->state_cleanup)
        r->state_cleanup(r->state);
    http_target_free(&r->target);
    http_match_free(&r->match);
    free(r->body);
    free(r->raw);
    free(r);
}

static void on_completed(void *cls, struct MHD_Connection *conn, void **req_cls,
                         enum MHD_RequestTerminationCode toe)
{
    http_server *s = cls;
    (void)conn;
    http_req *r = *req_cls;
    if (!r)
        return;
    *req_cls = NULL;
    double dt = http__now() - r->t0;
    unsigned status = r->status;
    int dying = 0;
    if (r->track) {
        pthread_mutex_lock(&s->conn_lock);
        if (!status && r->track->answered)
            status = r->track->answered;   /* the watchdog's 408 or 400 */
        dying = r->track->answered != 0;
        r->track->partial = 0;
        pthread_mutex_unlock(&s->conn_lock);
    }
    if (toe != MHD_REQUEST_TERMINATED_COMPLETED_OK && !status)
        status = 499;   /* client went away (or the server gave up) before an answer */
    if (s->desc.on_done)
        s->desc.on_done(s->desc.app, r->route, status, dt);
    if (s->desc.log_requests)
        fprintf(stderr, "HTTP: %s %.200s %u %.2fms%s\n", http_method_name(r), r->raw ? r->raw : "",
                status, dt * 1e3, toe == MHD_REQUEST_TERMINATED_COMPLETED_OK ? "" : " (incomplete)");
    if (!dying)
        conn_set(s, r->track, CONN_HEAD);   /* the next request's head is awaited from now */
    request_free(r);
    atomic_fetch_sub(&s->inflight, 1);
}

/* "Authorization: Bearer <token>": the scheme is case-insensitive (RFC
 * 9110 11.1), one or more spaces before the token; libmicrohttpd has
 * stripped the value's surrounding whitespace. Compared in constant time. */
static int token_ok(const http_server *s, const http_req *r)
{
    const char *want = s->desc.token;
    if (!want)
        return 1;
    const char *h = http_header(r, "Authorization");
    if (!h || strncasecmp(h, "Bearer ", 7) != 0)
        return 0;
    h += 7;
    while (*h == ' ')
        h++;
    size_t a = strlen(h), b = strlen(want);
    unsigned diff = (unsigned)(a ^ b);
    for (size_t i = 0; i < a && i < b; i++)
        diff |= (unsigned)(h[i] ^ want[i]);
    return diff == 0 && a == b;
}

/* RFC 9110 5.6.2: tchar, the characters of a method or a field name. */
static int is_token(const char *p, size_t n)
{
    if (!n)
        return 0;
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)p[i];
        if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
              (c && strchr("!#$%&'*+-.^_`|~", c))))
            return 0;
    }
    return 1;
}

static unsigned method_bit(const char *m)
{
    return !strcmp(m, "GET")       ? HTTP_GET
           : !strcmp(m, "HEAD")    ? HTTP_HEAD
           : !strcmp(m, "POST")    ? HTTP_POST
           : !strcmp(m, "OPTIONS") ? HTTP_OPTIONS
                                   : HTTP_OTHER;
}

static http_outcome preflight(http_req *r, unsigned allowed)
{
    char allow[64];
    http_allow_text(allowed, allow, sizeof allow);
    struct MHD_Response *resp = MHD_create_response_from_buffer(0, (void *)"", MHD_RESPMEM_PERSISTENT);
    if (!resp)
        return HTTP_FAILED;
    http__common_headers(resp);
    MHD_add_response_header(resp, "Access-Control-Allow-Methods", allow);
    MHD_add_response_header(resp, "Access-Control-Allow-Headers",
                            "Authorization, Content-Type, If-None-Match");
    MHD_add_response_header(resp, "Access-Control-Max-Age", "86400");
    MHD_add_response_header(resp, "Allow", allow);
    http_outcome ret = http__queue(r, 204, resp);
    MHD_destroy_response(resp);
    return ret;
}

/* 400 unless every query key is one the route allows. */
const char *const http_any_query[] = {"*", NULL};

static int query_ok(http_req *r)
{
    const char *const *allowed = r->route->query;
    if (allowed == http_any_query)
        return 1;
    for (int i = 0; i < r->target.nquery; i++) {
        int ok = 0;
        for (const char *const *a = allowed; a && *a; a++)
            if (!strcmp(*a, r->target.query[i].key))
                ok = 1;
        if (ok)
            continue;
        char list[256] = "";
        size_t o = 0;
        for (const char *const *a = allowed; a && *a; a++) {
            int w = snprintf(list + o, o < sizeof list ? sizeof list - o : 0, "%s%s", o ? ", " : "", *a);
            if (w > 0)
                o += (size_t)w;
        }
        http_reply_error(r, 400, "unknown_parameter", "unknown query parameter '%.64s' (allowed: %s)",
                         r->target.query[i].key, o ? list : "none");
        return 0;
    }
    return 1;
}

static enum MHD_Result result(http_outcome o)
{
    return o == HTTP_FAILED ? MHD_NO : MHD_YES;
}

static http_outcome call_handler(http_req *r)
{
    conn_set(r->srv, r->track, CONN_BUSY);
    r->phase = PHASE_ANSWERED;
    return r->route->handler(r);
}

/* ---- framing: what libmicrohttpd 0.9.75 lets through */

typedef struct head_scan {
    int content_length;        /* Content-Length fields */
    int transfer_encoding;
    int host, authorization;
    int bad_cl, bad_te, bad_bytes, bad_name;
} head_scan;

static int bad_byte(const char *p, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)p[i];
        if ((c < 0x20 && c != '\t') || c == 0x7f)
            return 1;
    }
    return 0;
}

static enum MHD_Result scan_header(void *cls, enum MHD_ValueKind kind, const char *key, size_t key_size,
                                   const char *value, size_t value_size)
{
    head_scan *h = cls;
    (void)kind;
    if (!key || !value)
        return MHD_YES;
    /* a NUL inside shows as a size beyond the C string */
    if (strlen(key) != key_size || strlen(value) != value_size || bad_byte(key, key_size) ||
        bad_byte(value, value_size))
        h->bad_bytes = 1;
    else if (!is_token(key, key_size))
        h->bad_name = 1;
    if (!strcasecmp(key, "Content-Length")) {
        h->content_length++;
        int digits = value_size > 0 && value_size <= 15;
        for (size_t i = 0; digits && i < value_size; i++)
            digits = value[i] >= '0' && value[i] <= '9';
        if (!digits)
            h->bad_cl = 1;
    } else if (!strcasecmp(key, "Transfer-Encoding")) {
        h->transfer_encoding++;
        if (strcasecmp(value, "chunked"))
            h->bad_te = 1;
    } else if (!strcasecmp(key, "Host")) {
        h->host++;
    } else if (!strcasecmp(key, "Authorization")) {
        h->authorization++;
    }
    return MHD_YES;
}

/* Refuse what a proxy in front could read differently (RFC 9112 6.1-6.3):
 * two Content-Length fields, Content-Length with Transfer-Encoding, a
 * Content-Length that is not plain digits, a transfer coding other than
 * chunked (501), Transfer-Encoding in HTTP/1.0 (6.1: faulty framing); a
 * method or field name that is not a token, control or NUL bytes in a
 * field; HTTP/1.1 without exactly one Host; two Authorization fields. The
 * answer closes the connection: what follows on it cannot be trusted to
 * start a request. 0 = answered. */
static int framing_ok(http_req *r, const char *version, http_outcome *out)
{
    head_scan h;
    memset(&h, 0, sizeof h);
    MHD_get_connection_values_n(r->conn, MHD_HEADER_KIND, scan_header, &h);
    unsigned st = 0;
    const char *code = "bad_request", *why = NULL;
    if (!is_token(r->method_name, strlen(r->method_name))) {
        st = 400;
        why = "the method is not a token (RFC 9110 9.1)";
    } else if (h.bad_bytes) {
        st = 400;
        why = "control or NUL byte in a header field";
    } else if (h.bad_name) {
        st = 400;
        why = "a header field name that is not a token (RFC 9110 5.1)";
    } else if (h.bad_te) {
        st = 501;
        code = "not_implemented";
        why = "unsupported Transfer-Encoding (only chunked is accepted)";
    } else if (h.transfer_encoding > 1) {
        st = 400;
        why = "more than one Transfer-Encoding field";
    } else if (h.content_length && h.transfer_encoding) {
        st = 400;
        why = "both Content-Length and Transfer-Encoding";
    } else if (h.content_length > 1) {
        st = 400;
        why = "more than one Content-Length field";
    } else if (h.bad_cl) {
        st = 400;
        why = "Content-Length must be a decimal number of bytes";
    } else if (h.transfer_encoding && version && !strcmp(version, "HTTP/1.0")) {
        st = 400;
        why = "Transfer-Encoding in an HTTP/1.0 request (RFC 9112 6.1)";
    } else if (version && !strcmp(version, "HTTP/1.1") && h.host != 1) {
        st = 400;
        why = h.host ? "more than one Host field" : "HTTP/1.1 request without Host";
    } else if (h.authorization > 1) {
        st = 400;
        why = "more than one Authorization field";
    }
    if (!st)
        return 1;
    MHD_set_connection_value(r->conn, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONNECTION, "close");
    *out = http_reply_error(r, st, code, "%s", why);
    return 0;
}

/* First call: everything decided from the request head. */
static enum MHD_Result on_head(http_server *s, http_req *r, const char *version)
{
    http_outcome framing;
    if (!framing_ok(r, version, &framing))
        return result(framing);
    const char *code = NULL, *why = NULL;
    unsigned st = http_parse_target(r->raw, &r->target, &code, &why);
    if (st) {
        if (st == 414)   /* as for a head too large: this client is not worth keeping */
            MHD_set_connection_value(r->conn, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONNECTION, "close");
        return result(http_reply_error(r, st, st == 414 ? "uri_too_long" : code, "%s", why));
    }
    unsigned allowed = 0;
    r->route = http_route_find(s->desc.routes, s->desc.nroutes, &r->target, r->method, &r->match,
                               &allowed);
    if (!allowed)
        return result(http_reply_error(r, 404, NULL, "no such resource (see /openapi.json)"));
    if (!r->route) {
        /* OPTIONS or a method no row takes: counted under the path's first row */
        http_match m;
        unsigned dummy;
        r->route = http_route_find(s->desc.routes, s->desc.nroutes, &r->target,
                                   allowed & HTTP_GET ? HTTP_GET : HTTP_POST, &m, &dummy);
        http_match_free(&m);
        if (r->method == HTTP_OPTIONS)
            return result(preflight(r, allowed));
        char allow[64];
        http_allow_text(allowed, allow, sizeof allow);
        return result(http__reply_method(r, allow, "method %s not allowed on %.200s (allowed: %s)",
                                         http_method_name(r), r->raw, allow));
    }
    if (!query_ok(r))
        return MHD_YES;
    const char *cl = http_header(r, "Content-Length");
    const char *te = http_header(r, "Transfer-Encoding");
    if (r->route->body_limit) {
        if (r->route->auth && !token_ok(s, r))
            return result(http_reply_error(r, 401, NULL,
                                           "this server requires 'Authorization: Bearer <token>' "
                                           "on uploads"));
        if (cl) {
            char *end;
            errno = 0;
            unsigned long long n = strtoull(cl, &end, 10);
            if (errno || *end || n > r->route->body_limit) {
                if (s->desc.on_body_rejected)
                    s->desc.on_body_rejected(s->desc.app);
                return result(http_reply_error(r, 413, NULL,
                                               "body of %.40s bytes exceeds the limit of %zu bytes",
                                               cl, r->route->body_limit));
            }
            /* the whole body's room, before a byte of it is read */
            r->declared = (size_t)n;
            if (upload_reserve(r, n))
                return result(http_reply_error(r, 503, NULL,
                                               "the server is receiving as many uploads as it takes at "
                                               "once (--upload-memory-mb); retry"));
        }
        r->body_limit = r->route->body_limit;
        r->phase = PHASE_BODY;
        return MHD_YES;
    }
    /* A body this route does not take: answer now without reading it;
     * libmicrohttpd then closes the connection. */
    if ((cl && strcmp(cl, "0")) || te)
        return result(call_handler(r));
    /* Answer on the next call, once libmicrohttpd has the whole request: a
     * response queued now would be "early" and close the connection. */
    r->phase = PHASE_BODY;
    return MHD_YES;
}

static enum MHD_Result on_body(http_server *s, http_req *r, const char *data, size_t *size)
{
    if (*size) {
        size_t n = *size;
        *size = 0;
        if (r->body_too_large || r->body_busy) {
            /* libmicrohttpd cannot answer in the middle of a body: drain
             * (never buffering) up to HTTP_DRAIN_MAX more, then drop. */
            r->drained += n;
            return r->drained > r->body_limit + HTTP_DRAIN_MAX ? MHD_NO : MHD_YES;
        }
        if (!r->body_limit || r->body_len + n > r->body_limit) {
            r->body_too_large = 1;
            r->drained = r->body_len + n;
            free(r->body);
            r->body = NULL;
            r->body_len = r->body_cap = 0;
            if (r->body_limit && s->desc.on_body_rejected)
                s->desc.on_body_rejected(s->desc.app);
            return MHD_YES;
        }
        if (r->body_len + n > r->body_cap) {
            size_t nc = r->body_cap ? r->body_cap : 65536;
            while (nc < r->body_len + n)
                nc *= 2;
            if (nc > r->body_limit)
                nc = r->body_limit;
            if (r->declared && nc > r->declared)
                nc = r->declared;   /* exactly what was reserved */
            if (nc > r->reserved && upload_reserve(r, nc - r->reserved)) {
                /* a chunked body the upload budget cannot take now */
                r->body_busy = 1;
                r->drained = r->body_len + n;
                free(r->body);
                r->body = NULL;
                r->body_len = r->body_cap = 0;
                return MHD_YES;
            }
            uint8_t *nb = realloc(r->body, nc);
            if (!nb)
                return result(http_reply_error(r, 503, NULL, "out of memory receiving the body"));
            r->body = nb;
            r->body_cap = nc;
        }
        memcpy(r->body + r->body_len, data, n);
        r->body_len += n;
        return MHD_YES;
    }
    if (r->body_busy)
        return result(http_reply_error(r, 503, NULL, "the server is receiving as many uploads as it takes "
                                       "at once (--upload-memory-mb); retry"));
    if (r->body_too_large) {
        if (!r->body_limit)
            return result(http_reply_error(r, 413, NULL, "this route takes no request body"));
        return result(http_reply_error(r, 413, NULL, "body exceeds the limit of %zu bytes",
                                       r->body_limit));
    }
    return result(call_handler(r));
}

/* Does the head announce a body (a Content-Length other than 0, or a
 * Transfer-Encoding)? */
static int announces_body(const http_req *r)
{
    const char *cl = http_header(r, "Content-Length");
    return (cl && strcmp(cl, "0")) || http_header(r, "Transfer-Encoding") != NULL;
}

static enum MHD_Result on_request(void *cls, struct MHD_Connection *conn, const char *url,
                                  const char *method, const char *version, const char *upload_data,
                                  size_t *upload_data_size, void **req_cls)
{
    http_server *s = cls;
    (void)url;
    http_req *r = *req_cls;
    if (!r)
        return MHD_NO;   /* allocation failed in on_uri: drop the connection */
    r->conn = conn;
    if (r->phase == PHASE_NEW) {
        r->method_name = method;
        r->method = method_bit(method);
        if (!announces_body(r)) {
            /* Decided on the final call: answered then, a keep-alive
             * connection stays open (a 404 is not "early"). */
            r->phase = PHASE_DEFERRED;
            conn_set(s, r->track, CONN_BUSY);
            return MHD_YES;
        }
        enum MHD_Result ret = on_head(s, r, version);
        conn_set(s, r->track, r->phase == PHASE_BODY && r->body_limit ? CONN_BODY : CONN_BUSY);
        return ret;
    }
    if (r->phase == PHASE_DEFERRED) {
        *upload_data_size = 0;   /* none was announced */
        r->phase = PHASE_NEW;
        enum MHD_Result ret = on_head(s, r, version);
        if (r->phase != PHASE_BODY)
            return ret;
        size_t none = 0;
        return on_body(s, r, NULL, &none);
    }
    if (r->phase == PHASE_BODY)
        return on_body(s, r, upload_data, upload_data_size);
    /* answered already (a body drained), or resumed after a suspension */
    if (*upload_data_size) {
        *upload_data_size = 0;
        return MHD_YES;
    }
    if (r->resume) {
        http_handler fn = r->resume;
        r->resume = NULL;
        return result(fn(r));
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

/* ------------------------------------------------------------ the daemon */

http_server *http_start(const http_desc *d, int *port, char *err)
{
    struct sockaddr_in6 a6;
    struct sockaddr_in a4;
    struct sockaddr *sa;
    unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_AUTO | MHD_ALLOW_SUSPEND_RESUME |
                     MHD_USE_ITC | MHD_USE_ERROR_LOG;
    memset(&a4, 0, sizeof a4);
    memset(&a6, 0, sizeof a6);
    const char *host = d->host ? d->host : "127.0.0.1";
    if (inet_pton(AF_INET, host, &a4.sin_addr) == 1) {
        a4.sin_family = AF_INET;
        a4.sin_port = htons((uint16_t)d->port);
        sa = (struct sockaddr *)&a4;
    } else if (inet_pton(AF_INET6, host, &a6.sin6_addr) == 1) {
        a6.sin6_family = AF_INET6;
        a6.sin6_port = htons((uint16_t)d->port);
        sa = (struct sockaddr *)&a6;
        flags |= MHD_USE_IPv6;
    } else if (!strcmp(host, "localhost")) {
        inet_pton(AF_INET, "127.0.0.1", &a4.sin_addr);
        a4.sin_family = AF_INET;
        a4.sin_port = htons((uint16_t)d->port);
        sa = (struct sockaddr *)&a4;
    } else {
        ug_errf(err, "--host '%.100s': expected a numeric IPv4/IPv6 address or localhost", host);
        return NULL;
    }
    http_server *s = calloc(1, sizeof *s);
    if (!s) {
        ug_errf(err, "out of memory");
        return NULL;
    }
    s->desc = *d;
    atomic_init(&s->inflight, 0);
    atomic_init(&s->draining, 0);
    atomic_init(&s->deadline_closes, 0);
    atomic_init(&s->upload_used, 0);
    atomic_init(&s->stop_watchdog, 0);
    pthread_mutex_init(&s->conn_lock, NULL);
    struct MHD_OptionItem opts[16];
    size_t no = 0;
    opts[no++] = (struct MHD_OptionItem){MHD_OPTION_SOCK_ADDR, 0, sa};
    /* one thread: the internal polling thread alone (libmicrohttpd warns
     * about a pool of one) */
    if (d->threads > 1)
        opts[no++] = (struct MHD_OptionItem){MHD_OPTION_THREAD_POOL_SIZE, d->threads, NULL};
    opts[no++] = (struct MHD_OptionItem){MHD_OPTION_CONNECTION_TIMEOUT, d->connection_timeout, NULL};
    opts[no++] = (struct MHD_OptionItem){MHD_OPTION_CONNECTION_LIMIT, d->max_connections, NULL};
    opts[no++] = (struct MHD_OptionItem){MHD_OPTION_PER_IP_CONNECTION_LIMIT, d->per_ip_connections, NULL};
    opts[no++] = (struct MHD_OptionItem){MHD_OPTION_CONNECTION_MEMORY_LIMIT, (intptr_t)d->connection_memory,
                                         NULL};
    opts[no++] = (struct MHD_OptionItem){MHD_OPTION_LISTEN_BACKLOG_SIZE, 511, NULL};
    opts[no++] = (struct MHD_OptionItem){MHD_OPTION_SIGPIPE_HANDLED_BY_APP, 1, NULL};
#if MHD_VERSION >= 0x00097701
    /* "more strict protocol interpretation, within the limits set by RFCs
     * for HTTP servers": for public servers, says its manual */
    opts[no++] = (struct MHD_OptionItem){MHD_OPTION_CLIENT_DISCIPLINE_LVL, 1, NULL};
#endif
    opts[no++] = (struct MHD_OptionItem){MHD_OPTION_END, 0, NULL};
    s->daemon = MHD_start_daemon(flags, 0, NULL, NULL, on_request, s,
                                 MHD_OPTION_EXTERNAL_LOGGER, on_log, s,
                                 MHD_OPTION_URI_LOG_CALLBACK, on_uri, s,
                                 MHD_OPTION_NOTIFY_COMPLETED, on_completed, s,
                                 MHD_OPTION_NOTIFY_CONNECTION, on_connection, s,
                                 MHD_OPTION_ARRAY, opts, MHD_OPTION_END);
    if (!s->daemon) {
        ug_errf(err, "cannot listen on %.100s:%d: %s", host, d->port,
                errno ? strerror(errno) : "libmicrohttpd failed to start");
        pthread_mutex_destroy(&s->conn_lock);
        free(s);
        return NULL;
    }
    if ((d->head_timeout > 0 || d->body_timeout > 0) &&
        pthread_create(&s->watchdog, NULL, watchdog_main, s) == 0)
        s->watchdog_started = 1;
    const union MHD_DaemonInfo *info = MHD_get_daemon_info(s->daemon, MHD_DAEMON_INFO_BIND_PORT);
    *port = info ? info->port : d->port;
    return s;
}

static unsigned open_connections(http_server *s)
{
    const union MHD_DaemonInfo *i = MHD_get_daemon_info(s->daemon, MHD_DAEMON_INFO_CURRENT_CONNECTIONS);
    return i ? i->num_connections : 0;
}

/* Drain, in order:
 * 1. no new connections (the listening socket is closed);
 * 2. every answer from now on closes its connection (http__queue), so a
 *    keep-alive connection carries at most one more request;
 * 3. wait until no connection is open, or until no request has been in
 *    flight for DRAIN_QUIET_S (what is left are idle keep-alive
 *    connections, closed by http_stop: a proxy resends a request that
 *    crosses that close), or until timeout_s. */
#define DRAIN_QUIET_S 0.5

void http_quiesce(http_server *s, int timeout_s)
{
    if (!s)
        return;
    atomic_store(&s->draining, 1);
    MHD_socket ls = MHD_quiesce_daemon(s->daemon);
    if (ls != MHD_INVALID_SOCKET)
        close(ls);
    double now = http__now(), deadline = now + timeout_s, quiet_since = now;
    for (;;) {
        if (atomic_load(&s->inflight) > 0)
            quiet_since = now;
        else if (open_connections(s) == 0 || now - quiet_since >= DRAIN_QUIET_S)
            break;
        if (now >= deadline)
            break;
        struct timespec ts = {0, 10 * 1000 * 1000};
        nanosleep(&ts, NULL);
        now = http__now();
    }
    int left = atomic_load(&s->inflight);
    if (left > 0)
        fprintf(stderr, "HTTP: %d request(s) still in flight after %d s, closing them\n", left, timeout_s);
}

void http_settle(http_server *s, double max_s)
{
    if (!s)
        return;
    double deadline = http__now() + max_s;
    while (atomic_load(&s->inflight) > 0 && http__now() < deadline) {
        struct timespec ts = {0, 5 * 1000 * 1000};
        nanosleep(&ts, NULL);
    }
}

void http_stop(http_server *s)
{
    if (!s)
        return;
    if (s->watchdog_started) {
        atomic_store(&s->stop_watchdog, 1);
        pthread_join(s->watchdog, NULL);
    }
    MHD_stop_daemon(s->daemon);
    pthread_mutex_destroy(&s->conn_lock);
    free(s);
}
