/*
 * http_internal.h - what the HTTP layer's own files share (http_server.c,
 * http_reply.c): the request and server structures. Not for handlers.
 */
#ifndef HTTP_INTERNAL_H
#define HTTP_INTERNAL_H

#include <microhttpd.h>
#include <stdatomic.h>

#include "http.h"
#include "http_parse.h"
#include "http_route.h"

#include <pthread.h>

/* One open connection, for the deadlines (http_server.c's watchdog). */
typedef struct http_conn {
    int fd;
    double since;                 /* start of what is awaited: a head, or a body */
    int state;                    /* CONN_HEAD, CONN_BODY, CONN_BUSY (handler/answer) */
    int partial;                  /* a request line arrived, its request is not over */
    unsigned answered;            /* status the watchdog wrote itself (408, 400), 0 = none */
    struct http_conn *prev, *next;
} http_conn;

enum { CONN_HEAD = 0, CONN_BODY, CONN_BUSY };

struct http_server {
    http_desc desc;
    struct MHD_Daemon *daemon;
    atomic_int inflight;          /* requests between first byte and completion */
    atomic_int draining;
    /* open connections and their deadlines */
    pthread_mutex_t conn_lock;
    http_conn *conns;
    int nconns;
    atomic_uint_fast64_t deadline_closes;
    atomic_uint_fast64_t upload_used;   /* bytes of bodies reserved (desc.upload_memory) */
    pthread_t watchdog;
    int watchdog_started;
    atomic_int stop_watchdog;
};

/* PHASE_DEFERRED: a request without a body, decided on libmicrohttpd's
 * final call (an answer queued on the first call would be "early" and
 * close the connection). */
enum { PHASE_NEW = 0, PHASE_DEFERRED, PHASE_BODY, PHASE_ANSWERED };

struct http_req {
    http_server *srv;
    struct MHD_Connection *conn;
    char *raw;                    /* request target as received */
    unsigned method;
    const char *method_name;
    http_target target;
    http_match match;
    const http_route *route;      /* NULL until routed (or when nothing matched) */
    unsigned status;              /* status queued (metrics, log) */
    double t0;
    int phase;
    /* body */
    uint8_t *body;
    size_t body_len, body_cap, body_limit;
    int body_too_large;
    int body_busy;                /* the upload budget could not take it: 503 at its end */
    size_t drained;
    size_t declared;              /* Content-Length, 0 when chunked */
    uint64_t reserved;            /* of srv->upload_used */
    /* handler state and suspension */
    void *state;
    void (*state_cleanup)(void *state);
    http_handler resume;          /* set while suspended */
    int resumed;
    http_conn *track;             /* the connection's deadline record */
};

/* Queue a response (takes nothing; does not destroy resp); records status. */
http_outcome http__queue(http_req *r, unsigned status, struct MHD_Response *resp);
void http__common_headers(struct MHD_Response *resp);
/* 405 with Allow. */
http_outcome http__reply_method(http_req *r, const char *allow, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
double http__now(void);

#endif
