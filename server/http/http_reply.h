/*
 * http_reply.h - the one way a handler answers (http.h): bodies with their
 * validators and caching headers, JSON errors, 304s, redirects of uploads.
 *
 * Every reply carries the CORS headers (Access-Control-Allow-Origin: *,
 * Access-Control-Expose-Headers). Once the server drains, every reply also
 * closes its connection. Each function queues the reply and returns
 * HTTP_DONE, or HTTP_FAILED when it could not be queued (the connection is
 * then dropped); handlers return that value as it is.
 */
#ifndef HTTP_REPLY_H
#define HTTP_REPLY_H

#include <stddef.h>

#include "http.h"

#define HTTP_GZIP_MIN 2048      /* bodies at least this large are gzip'd when allowed */

/* Who owns a body's bytes. */
typedef enum http_mem {
    HTTP_MEM_STATIC = 0,    /* lives as long as the server (embedded, precomputed) */
    HTTP_MEM_COPY,          /* copied now */
    HTTP_MEM_FREE,          /* malloc'd: the reply frees it (also on failure) */
    HTTP_MEM_SHARED,        /* someone else's: release(release_cls) once sent (also on failure) */
} http_mem;

typedef struct http_body {
    const char *type;             /* Content-Type (required) */
    const void *data;
    size_t len;
    http_mem mem;
    void (*release)(void *cls);   /* HTTP_MEM_SHARED */
    void *release_cls;
    const char *etag;             /* strong validator, quoted; a 200 whose etag
                                     If-None-Match names becomes a 304 */
    const char *cache_control;    /* NULL = "no-store" */
    int compress;                 /* gzip here when accepted and len >= HTTP_GZIP_MIN */
    int vary;                     /* Vary: Accept-Encoding for a body encoded beforehand */
    const char *encoding;         /* Content-Encoding of data as given ("gzip") or NULL */
    const char *location;         /* Location, or NULL */
    const char *extra_name;       /* one more header, or NULL (e.g. X-Render-Ms) */
    const char *extra_value;
} http_body;

http_outcome http_reply(http_req *r, unsigned status, const http_body *b);

/* A JSON text (malloc'd: taken, NULL = out of memory -> 500). */
http_outcome http_reply_json(http_req *r, unsigned status, char *json, const char *etag,
                             const char *cache_control);

/* {"error": {"status", "code", "message"}} with Cache-Control: no-store.
 * code NULL = the status's default (http_status_code). A 503 carries
 * Retry-After: 1, a 401 WWW-Authenticate. The message is cut to 1 KiB. */
http_outcome http_reply_error(http_req *r, unsigned status, const char *code, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

/* The same with the 503's Retry-After in seconds (0 = 1). */
http_outcome http_reply_error_retry(http_req *r, unsigned status, const char *code, unsigned retry_after,
                                    const char *fmt, ...) __attribute__((format(printf, 5, 6)));

/* 304 with the validator (and Vary when vary). */
http_outcome http_reply_not_modified(http_req *r, const char *etag, const char *cache_control,
                                     int vary);

/* The default error code of a status ("not_found" for 404, ...). */
const char *http_status_code(unsigned status);

/* The error codes the HTTP layer itself answers with (not via handlers),
 * NULL-terminated: for the docs test. */
extern const char *const http_layer_codes[];

/* "\"<32 hex>\"": the first 128 bits of SHA-256 of data. out: 40 bytes. */
void http_etag_of(const void *data, size_t len, char out[40]);
/* The gzip representation's validator of a plain one: "\"<hex>-gz\"". */
void http_etag_gz(const char plain[40], char out[48]);

#endif
