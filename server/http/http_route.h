/*
 * http_route.h - matching a parsed request target against a route table
 * (the pattern syntax is in http.h). Pure functions, for the server and its
 * tests.
 */
#ifndef HTTP_ROUTE_H
#define HTTP_ROUTE_H

#include <stddef.h>

#include "http.h"
#include "http_parse.h"

/* The captures of one match. Values are malloc'd (http_match_free). */
typedef struct http_match {
    const char *name[HTTP_MAX_PARAMS];   /* into the pattern: name_len[i] bytes */
    size_t name_len[HTTP_MAX_PARAMS];
    char *value[HTTP_MAX_PARAMS];
    int n;
} http_match;

/* The row for (target, method): the first row whose pattern matches and
 * whose method set has the method (HEAD counts as GET). *allowed receives
 * the union of the method sets of every row whose pattern matches (0: no
 * pattern matches -> 404), so a NULL result with *allowed != 0 is a 405.
 * m receives the captures of the returned row (zeroed first). */
const http_route *http_route_find(const http_route *routes, size_t n, const http_target *t,
                                  unsigned method, http_match *m, unsigned *allowed);
void http_match_free(http_match *m);
const char *http_match_get(const http_match *m, const char *name);

/* "GET, HEAD, POST, OPTIONS" for a method set (OPTIONS always added). */
void http_allow_text(unsigned methods, char *out, size_t size);

/* Is the pattern well formed (literal segments, {name}, {name}.ext, a last
 * {name+})? For the route tests; the server assumes its table is. */
int http_pattern_valid(const char *pattern);

#endif
