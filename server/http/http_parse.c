/* http_parse.c - parsers of request input as functions of strings
 * (http_parse.h): the request target, If-None-Match, Accept-Encoding. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "http_parse.h"

/* ------------------------------------------------------------ request target */

static int hexval(int c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* Percent-decode [s, s+n) strictly into a new string. Rejects bad escapes,
 * NUL and control characters; `slash_ok` = 0 also rejects a decoded '/'. */
static char *pct_decode(const char *s, size_t n, int slash_ok, const char **why)
{
    char *out = malloc(n + 1);
    if (!out) {
        *why = "out of memory";
        return NULL;
    }
    size_t o = 0;
    for (size_t i = 0; i < n; i++) {
        int c = (unsigned char)s[i];
        if (c == '%') {
            int h1 = i + 1 < n ? hexval((unsigned char)s[i + 1]) : -1;
            int h2 = i + 2 < n ? hexval((unsigned char)s[i + 2]) : -1;
            if (h1 < 0 || h2 < 0) {
                *why = "malformed percent-escape";
                free(out);
                return NULL;
            }
            c = h1 * 16 + h2;
            i += 2;
        }
        if (c == 0) {
            *why = "NUL byte in request target";
            free(out);
            return NULL;
        }
        if (c < 0x20 || c == 0x7f) {
            *why = "control character in request target";
            free(out);
            return NULL;
        }
        if (c == '/' && !slash_ok) {
            *why = "encoded '/' in a path segment";
            free(out);
            return NULL;
        }
        if (c == '\\' && !slash_ok) {
            *why = "backslash in a path segment";
            free(out);
            return NULL;
        }
        out[o++] = (char)c;
    }
    out[o] = 0;
    return out;
}

/* Returns 0, or an HTTP status with *why set. */
unsigned http_parse_target(const char *raw, http_target *r, const char **code, const char **why)
{
    *code = "bad_path";
    if (!raw || raw[0] != '/') {
        *why = "request target must start with '/'";
        return 400;
    }
    const char *q = strchr(raw, '?');
    size_t plen = q ? (size_t)(q - raw) : strlen(raw);
    if (plen > HTTP_MAX_PATH) {
        *why = "path longer than 1024 bytes";
        return 414;
    }
    if (q && strlen(q + 1) > HTTP_MAX_QUERY_BYTES) {
        *why = "query longer than 4096 bytes";
        return 414;
    }
    if (strchr(raw, '#')) {
        *why = "fragment in request target";
        return 400;
    }
    for (const unsigned char *b = (const unsigned char *)raw; *b; b++)
        if (*b >= 0x80) {
            *why = "raw non-ASCII byte in request target (percent-encode it)";
            return 400;
        }
    /* segments */
    size_t i = 1;
    while (i < plen) {
        size_t j = i;
        while (j < plen && raw[j] != '/')
            j++;
        if (j == i) {
            if (j == plen)
                break;
            *why = "empty path segment ('//')";
            return 400;
        }
        if (r->nsegs >= HTTP_MAX_SEGS) {
            /* no route has that many: not found (the path is not long) */
            *code = "not_found";
            *why = "no such resource (no route has more than 32 path segments)";
            return 404;
        }
        char *seg = pct_decode(raw + i, j - i, 0, why);
        if (!seg)
            return 400;
        r->segs[r->nsegs++] = seg;
        if (!strcmp(seg, ".") || !strcmp(seg, "..")) {
            *why = "'.' or '..' path segment";
            return 400;
        }
        if (j == plen - 1 && raw[j] == '/')
            r->trailing_slash = 1;
        i = j + 1;
    }
    if (plen > 1 && raw[plen - 1] == '/')
        r->trailing_slash = 1;
    /* query */
    if (q) {
        *code = "bad_parameter";
        const char *p = q + 1;
        while (*p) {
            const char *amp = strchr(p, '&');
            size_t n = amp ? (size_t)(amp - p) : strlen(p);
            if (n) {
                if (r->nquery >= HTTP_MAX_QUERY) {
                    *why = "too many query parameters";
                    return 400;
                }
                const char *eq = memchr(p, '=', n);
                size_t kn = eq ? (size_t)(eq - p) : n;
                char *k = pct_decode(p, kn, 1, why);
                if (!k)
                    return 400;
                char *v = eq ? pct_decode(eq + 1, n - kn - 1, 1, why) : strdup("");
                if (!v) {
                    free(k);
                    if (!eq)
                        *why = "out of memory";
                    return 400;
                }
                for (int t = 0; t < r->nquery; t++)
                    if (!strcmp(r->query[t].key, k)) {
                        free(k);
                        free(v);
                        *why = "repeated query parameter";
                        return 400;
                    }
                r->query[r->nquery].key = k;
                r->query[r->nquery].val = v;
                r->nquery++;
            }
            if (!amp)
                break;
            p = amp + 1;
        }
    }
    return 0;
}

/* ------------------------------------------------------------ headers */

int http_parse_etag_match(const char *inm, const char *etag)
{
    if (!inm || !etag)
        return 0;
    size_t el = strlen(etag);
    const char *p = inm;
    while (*p) {
        while (*p == ' ' || *p == '\t' || *p == ',')
            p++;
        if (!*p)
            break;
        if (*p == '*')
            return 1;
        if (p[0] == 'W' && p[1] == '/')
            p += 2;   /* If-None-Match uses the weak comparison */
        const char *start = p;
        if (*p == '"') {
            p++;
            while (*p && *p != '"')
                p++;
            if (*p == '"')
                p++;
        } else {
            while (*p && *p != ',' && *p != ' ')
                p++;
        }
        if ((size_t)(p - start) == el && !memcmp(start, etag, el))
            return 1;
        while (*p && *p != ',')
            p++;
    }
    return 0;
}

int http_parse_accepts_gzip(const char *ae)
{
    if (!ae)
        return 0;
    /* RFC 9110 12.5.3: an explicit gzip (or x-gzip) entry decides; "*" only
     * speaks for codings not named ("*;q=1, gzip;q=0" refuses gzip). */
    int named = -1, star = -1;   /* -1 = not present, else q > 0 */
    const char *p = ae;
    while (*p) {
        while (*p == ' ' || *p == '\t' || *p == ',')
            p++;
        const char *tok = p;
        while (*p && *p != ',' && *p != ';' && *p != ' ')
            p++;
        size_t tl = (size_t)(p - tok);
        int is_gzip = (tl == 4 && !strncasecmp(tok, "gzip", 4)) ||
                      (tl == 6 && !strncasecmp(tok, "x-gzip", 6));
        int is_star = tl == 1 && *tok == '*';
        double qv = 1.0;
        while (*p && *p != ',') {
            if (*p == ';') {
                p++;
                while (*p == ' ')
                    p++;
                if ((*p == 'q' || *p == 'Q') && p[1] == '=') {
                    qv = strtod(p + 2, NULL);
                }
            } else {
                p++;
            }
        }
        if (is_gzip && named != 1)
            named = qv > 0.0;
        else if (is_star && star != 1)
            star = qv > 0.0;
    }
    return named >= 0 ? named : star > 0;
}

void http_target_free(http_target *t)
{
    for (int i = 0; i < t->nsegs; i++)
        free(t->segs[i]);
    for (int i = 0; i < t->nquery; i++) {
        free(t->query[i].key);
        free(t->query[i].val);
    }
    memset(t, 0, sizeof *t);
}

const char *http_target_query(const http_target *t, const char *key)
{
    for (int i = 0; i < t->nquery; i++)
        if (!strcmp(t->query[i].key, key))
            return t->query[i].val;
    return NULL;
}
