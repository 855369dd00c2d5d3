/*
 * srv_parse.h - the server's parsers of request input as functions of
 * strings (no libmicrohttpd connection), so that tests/fuzz can drive them:
 * the request target (path segments, percent-decoding, query string), the
 * If-None-Match and Accept-Encoding headers, and the API's values (seed,
 * integers, floats, x,y,z vectors). srv_http.c and srv_api.c call them.
 */
#ifndef SRV_PARSE_H
#define SRV_PARSE_H

#include <stdint.h>

#include "srv_http.h"

/* Parse r->raw (the request target, NUL-terminated) into r->segs / nsegs /
 * trailing_slash / query / nquery (malloc'd strings, which the caller frees,
 * also on failure). Returns 0, or an HTTP status (400, 414) with *why set. */
unsigned srv_parse_target(srv_request *r, const char **why);
/* Does an If-None-Match value (NULL = absent) match etag (a quoted strong
 * tag)? Weak comparison, "*" matches anything. */
int srv_parse_etag_match(const char *if_none_match, const char *etag);
/* Does an Accept-Encoding value (NULL = absent) allow gzip (gzip, x-gzip or
 * "*" with q > 0)? */
int srv_parse_accepts_gzip(const char *accept_encoding);
/* Decimal uint32: digits only, no sign, no leading zero (except "0"). 0 / -1. */
int srv_parse_seed(const char *s, uint32_t *out);
/* Finite float, plain decimal (strtof syntax without hex/inf/nan). 0 / -1. */
int srv_parse_float(const char *s, float *out);
/* Decimal integer of 1..9 digits (no sign) in [lo, hi]. 0 / -1. */
int srv_parse_int(const char *s, int lo, int hi, int *out);
/* "x,y,z", three srv_parse_float values, shorter than 128 bytes. 0 / -1. */
int srv_parse_vec3(const char *s, float v[3]);

#endif
