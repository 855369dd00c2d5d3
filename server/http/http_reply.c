/* http_reply.c - the reply API (http_reply.h). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>
#include <openssl/sha.h>

#include "http_internal.h"
#include "http_reply.h"
#include "ug.h"

const char *const http_layer_codes[] = {
    "bad_path", "bad_parameter", "uri_too_long", "unknown_parameter", "not_found",
    "method_not_allowed", "unauthorized", "payload_too_large", "internal_error", "bad_request",
    "not_implemented", "unavailable", "request_timeout", NULL,
};

static const struct {
    unsigned status;
    const char *code;
} status_codes[] = {
    {400, "bad_request"},          {401, "unauthorized"},     {403, "forbidden"},
    {404, "not_found"},            {405, "method_not_allowed"}, {408, "request_timeout"},
    {411, "length_required"},
    {413, "payload_too_large"},    {414, "uri_too_long"},     {415, "unsupported_media_type"},
    {422, "unprocessable_entity"}, {500, "internal_error"},   {501, "not_implemented"},
    {503, "unavailable"},          {507, "insufficient_storage"},
};

const char *http_status_code(unsigned status)
{
    for (size_t i = 0; i < sizeof status_codes / sizeof status_codes[0]; i++)
        if (status_codes[i].status == status)
            return status_codes[i].code;
    return "error";
}

void http_etag_of(const void *data, size_t len, char out[40])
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

void http_etag_gz(const char plain[40], char out[48])
{
    size_t n = strlen(plain);
    if (n < 2 || n > 38) {
        snprintf(out, 48, "%s", plain);
        return;
    }
    snprintf(out, 48, "%.*s-gz\"", (int)(n - 1), plain);
}

void http__common_headers(struct MHD_Response *resp)
{
    MHD_add_response_header(resp, "Access-Control-Allow-Origin", "*");
    MHD_add_response_header(resp, "Access-Control-Expose-Headers",
                            "ETag, Content-Length, Content-Encoding, Retry-After");
}

http_outcome http__queue(http_req *r, unsigned status, struct MHD_Response *resp)
{
    r->status = status;
    r->phase = PHASE_ANSWERED;
    /* Draining (SIGTERM): the connection closes after this answer instead
     * of waiting idle for a next request that would race with the close.
     * Set on the request, since a response may be shared; libmicrohttpd
     * decides keep-alive from the request's Connection tokens and then
     * sends "Connection: close" itself. */
    if (atomic_load(&r->srv->draining))
        MHD_set_connection_value(r->conn, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONNECTION, "close");
    return MHD_queue_response(r->conn, status, resp) == MHD_YES ? HTTP_DONE : HTTP_FAILED;
}

/* Replace every byte that is not part of well-formed UTF-8 (RFC 3629: no
 * overlongs, surrogates or code points past U+10FFFF) by '?', in place:
 * messages quote request input, and a JSON body must be valid UTF-8. */
static void utf8_sanitize(char *s)
{
    unsigned char *p = (unsigned char *)s;
    while (*p) {
        unsigned c = *p;
        size_t n = c < 0x80 ? 1 : (c >= 0xc2 && c <= 0xdf) ? 2 : (c >= 0xe0 && c <= 0xef) ? 3
                                : (c >= 0xf0 && c <= 0xf4) ? 4 : 0;
        int ok = n > 0;
        for (size_t i = 1; ok && i < n; i++)
            ok = (p[i] & 0xc0) == 0x80;
        if (ok && n == 3)
            ok = !(c == 0xe0 && p[1] < 0xa0) && !(c == 0xed && p[1] > 0x9f);
        if (ok && n == 4)
            ok = !(c == 0xf0 && p[1] < 0x90) && !(c == 0xf4 && p[1] > 0x8f);
        if (!ok) {
            *p++ = '?';
            continue;
        }
        p += n;
    }
}

static http_outcome error_v(http_req *r, unsigned status, const char *code, const char *allow,
                            unsigned retry_after, const char *fmt, va_list ap)
{
    char msg[1024];
    vsnprintf(msg, sizeof msg, fmt, ap);
    utf8_sanitize(msg);
    cJSON *root = cJSON_CreateObject();
    cJSON *e = cJSON_AddObjectToObject(root, "error");
    cJSON_AddNumberToObject(e, "status", status);
    cJSON_AddStringToObject(e, "code", code ? code : http_status_code(status));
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
        return HTTP_FAILED;
    }
    http__common_headers(resp);
    MHD_add_response_header(resp, "Content-Type", "application/json");
    MHD_add_response_header(resp, "Cache-Control", "no-store");
    if (allow)
        MHD_add_response_header(resp, "Allow", allow);
    if (status == 503) {
        char ra[16];
        snprintf(ra, sizeof ra, "%u", retry_after ? retry_after : 1);
        MHD_add_response_header(resp, "Retry-After", ra);
    }
    if (status == 401)
        MHD_add_response_header(resp, "WWW-Authenticate", "Bearer realm=\"understory\"");
    http_outcome ret = http__queue(r, status, resp);
    MHD_destroy_response(resp);
    return ret;
}

http_outcome http_reply_error(http_req *r, unsigned status, const char *code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    http_outcome ret = error_v(r, status, code, NULL, 1, fmt, ap);
    va_end(ap);
    return ret;
}

http_outcome http_reply_error_retry(http_req *r, unsigned status, const char *code, unsigned retry_after,
                                    const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    http_outcome ret = error_v(r, status, code, NULL, retry_after, fmt, ap);
    va_end(ap);
    return ret;
}

http_outcome http__reply_method(http_req *r, const char *allow, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    http_outcome ret = error_v(r, 405, NULL, allow, 0, fmt, ap);
    va_end(ap);
    return ret;
}

http_outcome http_reply_not_modified(http_req *r, const char *etag, const char *cache_control,
                                     int vary)
{
    struct MHD_Response *resp = MHD_create_response_from_buffer(0, (void *)"", MHD_RESPMEM_PERSISTENT);
    if (!resp)
        return HTTP_FAILED;
    http__common_headers(resp);
    MHD_add_response_header(resp, "ETag", etag);
    if (cache_control)
        MHD_add_response_header(resp, "Cache-Control", cache_control);
    if (vary)
        MHD_add_response_header(resp, "Vary", "Accept-Encoding");
    http_outcome ret = http__queue(r, 304, resp);
    MHD_destroy_response(resp);
    return ret;
}

static void give_back(const http_body *b)
{
    if (b->mem == HTTP_MEM_FREE)
        free((void *)(uintptr_t)b->data);
    else if (b->mem == HTTP_MEM_SHARED && b->release)
        b->release(b->release_cls);
}

http_outcome http_reply(http_req *r, unsigned status, const http_body *b)
{
    int gzippable = b->compress && b->len >= HTTP_GZIP_MIN && !b->encoding;
    int vary = b->vary || gzippable;
    char gz_tag[48];
    if (b->etag && gzippable)
        http_etag_gz(b->etag, gz_tag);
    if (b->etag && status == 200 &&
        (http_etag_matches(r, b->etag) || (gzippable && http_etag_matches(r, gz_tag)))) {
        give_back(b);
        int gz = gzippable && http_accepts_gzip(r);
        return http_reply_not_modified(r, gz ? gz_tag : b->etag, b->cache_control, vary);
    }
    struct MHD_Response *resp = NULL;
    const char *encoding = b->encoding;
    /* HEAD is answered as GET would be (same encoding, length and validator);
     * libmicrohttpd leaves the body out. */
    if (gzippable && http_accepts_gzip(r)) {
        size_t zlen = 0;
        uint8_t *z = ug_gzip(b->data, b->len, 6, &zlen);
        if (z && zlen < b->len) {
            resp = MHD_create_response_from_buffer_with_free_callback(zlen, z, free);
            if (resp)
                encoding = "gzip";
            else
                free(z);
        } else {
            free(z);
        }
        if (resp)
            give_back(b);
    }
    if (!resp) {
        void *data = (void *)(uintptr_t)b->data;
        switch (b->mem) {
        case HTTP_MEM_FREE:
            resp = MHD_create_response_from_buffer_with_free_callback(b->len, data, free);
            break;
        case HTTP_MEM_SHARED:
            resp = MHD_create_response_from_buffer_with_free_callback_cls(b->len, data, b->release,
                                                                          b->release_cls);
            break;
        case HTTP_MEM_COPY:
            resp = MHD_create_response_from_buffer(b->len, data, MHD_RESPMEM_MUST_COPY);
            break;
        default:
            resp = MHD_create_response_from_buffer(b->len, data, MHD_RESPMEM_PERSISTENT);
            break;
        }
        if (!resp) {
            give_back(b);
            return http_reply_error(r, 500, NULL, "out of memory");
        }
    }
    http__common_headers(resp);
    MHD_add_response_header(resp, "Content-Type", b->type);
    MHD_add_response_header(resp, "Cache-Control", b->cache_control ? b->cache_control : "no-store");
    if (b->etag)   /* compressed here: the gzip representation's own validator */
        MHD_add_response_header(resp, "ETag", encoding && !b->encoding ? gz_tag : b->etag);
    if (vary)
        MHD_add_response_header(resp, "Vary", "Accept-Encoding");
    if (encoding)
        MHD_add_response_header(resp, "Content-Encoding", encoding);
    if (b->location)
        MHD_add_response_header(resp, "Location", b->location);
    if (b->extra_name && b->extra_value)
        MHD_add_response_header(resp, b->extra_name, b->extra_value);
    http_outcome ret = http__queue(r, status, resp);
    MHD_destroy_response(resp);
    return ret;
}

http_outcome http_reply_json(http_req *r, unsigned status, char *json, const char *etag,
                             const char *cache_control)
{
    if (!json)
        return http_reply_error(r, 500, NULL, "out of memory");
    return http_reply(r, status, &(http_body){.type = "application/json", .data = json,
                                              .len = strlen(json), .mem = HTTP_MEM_FREE,
                                              .etag = etag, .cache_control = cache_control,
                                              .compress = 1});
}
