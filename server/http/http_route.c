/* http_route.c - route patterns against request targets (http_route.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "http_route.h"

/* One pattern segment: [s, s + n). */
typedef struct pseg {
    const char *s;
    size_t n;
} pseg;

static int split(const char *pattern, pseg *out, int max)
{
    int k = 0;
    const char *p = pattern;
    if (*p != '/')
        return -1;
    p++;
    while (*p) {
        const char *e = strchr(p, '/');
        size_t n = e ? (size_t)(e - p) : strlen(p);
        if (n == 0 || k >= max)
            return -1;
        out[k].s = p;
        out[k].n = n;
        k++;
        p += n;
        if (*p == '/')
            p++;
    }
    return k;
}

/* Kinds of pattern segment. */
enum { SEG_LITERAL, SEG_CAPTURE, SEG_CAPTURE_EXT, SEG_REST };

static int seg_kind(const pseg *g, size_t *name_len, const char **ext, size_t *ext_len)
{
    if (g->s[0] != '{')
        return SEG_LITERAL;
    const char *close = memchr(g->s, '}', g->n);
    if (!close)
        return -1;
    size_t inner = (size_t)(close - g->s) - 1;
    size_t tail = g->n - (size_t)(close - g->s) - 1;
    if (inner == 0)
        return -1;
    if (g->s[inner] == '+') {
        if (tail)
            return -1;
        *name_len = inner - 1;
        return *name_len ? SEG_REST : -1;
    }
    *name_len = inner;
    if (!tail)
        return SEG_CAPTURE;
    *ext = close + 1;
    *ext_len = tail;
    return SEG_CAPTURE_EXT;
}

int http_pattern_valid(const char *pattern)
{
    pseg g[HTTP_MAX_SEGS];
    if (!pattern)
        return 0;
    if (!strcmp(pattern, "/"))
        return 1;
    int k = split(pattern, g, HTTP_MAX_SEGS);
    if (k <= 0)
        return 0;
    int caps = 0;
    for (int i = 0; i < k; i++) {
        size_t nl = 0, el = 0;
        const char *ext = NULL;
        int kind = seg_kind(&g[i], &nl, &ext, &el);
        if (kind < 0 || (kind == SEG_REST && i != k - 1))
            return 0;
        if (kind == SEG_LITERAL && (memchr(g[i].s, '{', g[i].n) || memchr(g[i].s, '}', g[i].n)))
            return 0;
        if (kind == SEG_CAPTURE_EXT && (ext[0] != '.' || memchr(ext, '{', el)))
            return 0;
        if (kind != SEG_LITERAL && ++caps > HTTP_MAX_PARAMS)
            return 0;
    }
    return 1;
}

void http_match_free(http_match *m)
{
    for (int i = 0; i < m->n; i++)
        free(m->value[i]);
    memset(m, 0, sizeof *m);
}

const char *http_match_get(const http_match *m, const char *name)
{
    size_t n = strlen(name);
    for (int i = 0; i < m->n; i++)
        if (m->name_len[i] == n && !memcmp(m->name[i], name, n))
            return m->value[i];
    return NULL;
}

static int capture(http_match *m, const char *name, size_t name_len, const char *v, size_t vn)
{
    if (m->n >= HTTP_MAX_PARAMS)
        return -1;
    char *c = malloc(vn + 1);
    if (!c)
        return -1;
    memcpy(c, v, vn);
    c[vn] = 0;
    m->name[m->n] = name;
    m->name_len[m->n] = name_len;
    m->value[m->n] = c;
    m->n++;
    return 0;
}

/* Does the pattern match the target? Captures into m (freed on mismatch). */
static int match(const char *pattern, const http_target *t, http_match *m)
{
    memset(m, 0, sizeof *m);
    if (t->trailing_slash)
        return 0;
    if (!strcmp(pattern, "/"))
        return t->nsegs == 0;
    pseg g[HTTP_MAX_SEGS];
    int k = split(pattern, g, HTTP_MAX_SEGS);
    if (k <= 0)
        return 0;
    int i = 0;
    for (; i < k; i++) {
        size_t nl = 0, el = 0;
        const char *ext = NULL;
        int kind = seg_kind(&g[i], &nl, &ext, &el);
        if (kind == SEG_REST) {
            if (i >= t->nsegs)
                goto no;
            size_t len = 0;
            for (int j = i; j < t->nsegs; j++)
                len += strlen(t->segs[j]) + 1;
            char *joined = malloc(len);
            if (!joined)
                goto no;
            size_t o = 0;
            for (int j = i; j < t->nsegs; j++) {
                size_t sl = strlen(t->segs[j]);
                if (o)
                    joined[o++] = '/';
                memcpy(joined + o, t->segs[j], sl);
                o += sl;
            }
            joined[o] = 0;
            int rc = capture(m, g[i].s + 1, nl, joined, o);
            free(joined);
            if (rc)
                goto no;
            return 1;
        }
        if (i >= t->nsegs)
            goto no;
        const char *seg = t->segs[i];
        size_t sl = strlen(seg);
        if (kind == SEG_LITERAL) {
            if (sl != g[i].n || memcmp(seg, g[i].s, sl))
                goto no;
        } else if (kind == SEG_CAPTURE) {
            if (capture(m, g[i].s + 1, nl, seg, sl))
                goto no;
        } else if (kind == SEG_CAPTURE_EXT) {
            if (sl <= el || memcmp(seg + sl - el, ext, el))
                goto no;
            if (capture(m, g[i].s + 1, nl, seg, sl - el))
                goto no;
        } else {
            goto no;
        }
    }
    if (i == t->nsegs)
        return 1;
no:
    http_match_free(m);
    return 0;
}

const http_route *http_route_find(const http_route *routes, size_t n, const http_target *t,
                                  unsigned method, http_match *m, unsigned *allowed)
{
    unsigned want = method == HTTP_HEAD ? HTTP_GET : method;
    const http_route *found = NULL;
    *allowed = 0;
    memset(m, 0, sizeof *m);
    for (size_t i = 0; i < n; i++) {
        http_match mm;
        if (!match(routes[i].pattern, t, &mm))
            continue;
        unsigned set = routes[i].methods;
        if (set & HTTP_GET)
            set |= HTTP_HEAD;
        *allowed |= set;
        if (!found && (routes[i].methods & want)) {
            found = &routes[i];
            *m = mm;
        } else {
            http_match_free(&mm);
        }
    }
    return found;
}

void http_allow_text(unsigned methods, char *out, size_t size)
{
    static const struct {
        unsigned bit;
        const char *name;
    } names[] = {{HTTP_GET, "GET"}, {HTTP_HEAD, "HEAD"}, {HTTP_POST, "POST"}};
    if (methods & HTTP_GET)
        methods |= HTTP_HEAD;
    size_t o = 0;
    out[0] = 0;
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (methods & names[i].bit) {
            int w = snprintf(out + o, o < size ? size - o : 0, "%s%s", o ? ", " : "", names[i].name);
            if (w > 0)
                o += (size_t)w;
        }
    snprintf(out + (o < size ? o : size - 1), o < size ? size - o : 1, "%sOPTIONS", o ? ", " : "");
}
