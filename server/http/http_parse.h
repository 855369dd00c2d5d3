/*
 * http_parse.h - the HTTP layer's parsers of request input, as functions of
 * strings (no connection), so that tests and fuzz targets drive them: the
 * request target (path segments, strict percent-decoding, query string) and
 * the If-None-Match and Accept-Encoding headers. The API's values (seeds,
 * numbers, vectors) are parsed by the generation library (ug_parse_*,
 * ug.h), the same parsers as the command line's.
 */
#ifndef HTTP_PARSE_H
#define HTTP_PARSE_H

#include "http.h"

/* A parsed request target: decoded path segments (no "", ".", "..", '/',
 * '\\', NUL or control characters in any), whether the path ended in '/',
 * and the query's key/value pairs (decoded; keys distinct). */
typedef struct http_target {
    char *segs[HTTP_MAX_SEGS];
    int nsegs;
    int trailing_slash;
    struct { char *key, *val; } query[HTTP_MAX_QUERY];
    int nquery;
} http_target;

/* Parse raw (NUL-terminated) into a zeroed *t (malloc'd strings: free with
 * http_target_free, also on failure). Returns 0, or an HTTP status (400,
 * 404 for more than HTTP_MAX_SEGS segments, 414) with *code ("bad_path" for
 * the path, "bad_parameter" for the query, "not_found")
 * and *why (a static reason) set. */
unsigned http_parse_target(const char *raw, http_target *t, const char **code, const char **why);
void http_target_free(http_target *t);
/* Query value by key, NULL when absent. */
const char *http_target_query(const http_target *t, const char *key);

/* Does an If-None-Match value (NULL = absent) match etag (a quoted strong
 * tag)? Weak comparison, "*" matches anything. */
int http_parse_etag_match(const char *if_none_match, const char *etag);
/* Does an Accept-Encoding value (NULL = absent) allow gzip (gzip, x-gzip or
 * "*" with q > 0; an explicit gzip;q=0 wins over "*", RFC 9110)? */
int http_parse_accepts_gzip(const char *accept_encoding);

#endif
