/*
 * vw_http.h - the viewer's HTTP client: one blocking GET with a size limit,
 * on top of libcurl. Used for the manifest, the blobs and /assets/<path>.
 *
 * Errors are written as one line that names the URL, the reason (curl's
 * message or the HTTP status) and, when the server answered with a JSON error
 * body, the server's message, e.g.
 *   "GET http://127.0.0.1:8080/v1/scenes/13?map=x: HTTP 404: map not found"
 */
#ifndef VW_HTTP_H
#define VW_HTTP_H

#include <stddef.h>
#include <stdint.h>

/* Process-wide libcurl setup; call once before any request (not thread safe). */
int vw_http_global_init(char *err);
void vw_http_global_cleanup(void);

typedef struct vw_http_desc {
    long connect_timeout_ms;  /* 0 = 3000 */
    long timeout_ms;          /* whole request, 0 = 60000 */
    /* NULL, or a flag another thread may set to abort requests in flight
     * (checked at least once a second; the request fails with "cancelled"). */
    const _Atomic int *cancel;
} vw_http_desc;

/* GET `url`; on success (HTTP 2xx, body <= max_bytes) returns 0 with the body
 * in *data (malloc'd, NUL-terminated one byte past *len; caller frees) and
 * *len. On failure returns -1, *data = NULL, and err (UG_ERR_SIZE bytes) holds
 * the message. http_status (may be NULL) receives the HTTP status, 0 when no
 * answer came (connection refused, timeout). A body larger than max_bytes is
 * an error ("larger than the N byte limit") and is never fully read. */
int vw_http_get(const vw_http_desc *desc, const char *url, size_t max_bytes, uint8_t **data,
                size_t *len, long *http_status, char *err);

/* The message of a JSON error body: {"error": "msg"}, {"error": {"message":
 * "msg"}} or {"message": "msg"}; writes at most size-1 bytes into out and
 * returns 0, or -1 when body is not such a document. */
int vw_http_error_message(const char *body, size_t len, char *out, size_t size);

/* Percent-encode a query value (RFC 3986 unreserved kept). Returns 0, or -1
 * when it does not fit in size bytes. */
int vw_http_escape(const char *in, char *out, size_t size);

#endif
