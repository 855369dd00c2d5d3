/* fuzz_request.c - libFuzzer target for the server's request parsing
 * (server/http/http_parse.h): the request target (path segments,
 * percent-decoding, query string), the If-None-Match and Accept-Encoding
 * headers, the API values taken from it (ug_parse_*: seed, width/height, t,
 * eye/target, fov), and route matching (http_route.h) of the target.
 *
 * Input: "TARGET\nIF-NONE-MATCH\nACCEPT-ENCODING" (later parts optional).
 * Properties: no crash, leak or undefined behaviour; a rejected target has a
 * status 400/404/414 (404: more than HTTP_MAX_SEGS segments), a code and a
 * reason; an accepted one has at most HTTP_MAX_SEGS
 * non-empty segments without '/', '\\', control characters, "." or "..", at
 * most HTTP_MAX_QUERY distinct keys, and written back fully percent-encoded
 * it parses to the same segments and query; an accepted seed is the
 * canonical decimal of its value and every canonical decimal is accepted;
 * accepted integers, floats and vectors are in range and finite. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "http_parse.h"
#include "http_route.h"
#include "world_params.h"
#include "ug.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static const char ETAG[] = "\"0123456789abcdef0123456789abcdef\"";

static int plain_text(const char *s)
{
    for (const unsigned char *p = (const unsigned char *)s; *p; p++)
        if (*p < 0x20 || *p == 0x7f)
            return 0;
    return 1;
}

/* Patterns of every kind the route table uses. */
static http_outcome no_handler(http_req *r)
{
    (void)r;
    return HTTP_DONE;
}
static const http_route routes[] = {
    {HTTP_GET, "/", no_handler, "root", NULL, 0, 0, NULL, NULL},
    {HTTP_GET, "/v1/scenes/{seed}", no_handler, "scene", NULL, 0, 0, NULL, NULL},
    {HTTP_POST, "/v1/maps", no_handler, "maps", NULL, 1, 1, NULL, NULL},
    {HTTP_GET, "/v1/scenes/{seed}/instances/{kind}.bin", no_handler, "blob", NULL, 0, 0, NULL, NULL},
    {HTTP_GET, "/vendor/{package}/{path+}", no_handler, "vendor", NULL, 0, 0, NULL, NULL},
    {HTTP_GET, "/web/{path+}", no_handler, "web", NULL, 0, 0, NULL, NULL},
    {HTTP_GET, "/v1/worlds/{seed}/tiles/{level}/{tx}/{ty}", no_handler, "tile", NULL, 0, 0, NULL, NULL},
    {HTTP_GET, "/v1/worlds/{seed}/tiles/{level}/{tx}/{ty}/instances/{kind}.bin", no_handler, "tile_blob", NULL, 0,
     0, NULL, NULL},
};

/* Tile coordinates as the world routes read them (api/world_params.c,
 * before ug_tile_check's ranges): canonical int64 text only, so whatever
 * parses prints back as the same text. */
static void check_tile_int(const char *s)
{
    int64_t v = 0;
    if (api_parse_i64(s, &v) != 0)
        return;
    char back[32];
    snprintf(back, sizeof back, "%lld", (long long)v);
    if (strcmp(back, s))
        abort();
}

static void check_route(const http_target *t)
{
    for (size_t i = 0; i < sizeof routes / sizeof routes[0]; i++)
        if (!http_pattern_valid(routes[i].pattern))
            abort();
    static const unsigned methods[] = {HTTP_GET, HTTP_HEAD, HTTP_POST, HTTP_OPTIONS};
    for (size_t k = 0; k < 4; k++) {
        http_match m;
        unsigned allowed = 0;
        const http_route *rt = http_route_find(routes, sizeof routes / sizeof routes[0], t, methods[k],
                                               &m, &allowed);
        if (rt && (!allowed || t->trailing_slash))
            abort();
        if (rt) {
            /* every capture is non-empty and free of what the parser refuses */
            for (int i = 0; i < m.n; i++)
                if (!m.value[i][0] || !plain_text(m.value[i]))
                    abort();
            const char *kind = http_match_get(&m, "kind");
            if (kind && strchr(kind, '/'))
                abort();
            static const char *const tile_caps[] = {"level", "tx", "ty"};
            for (int c = 0; c < 3; c++) {
                const char *v = http_match_get(&m, tile_caps[c]);
                if (v)
                    check_tile_int(v);
            }
        }
        http_match_free(&m);
    }
}


/* Percent-encode everything but RFC 3986 unreserved characters. */
static size_t encode(char *out, size_t o, size_t cap, const char *s)
{
    static const char hex[] = "0123456789ABCDEF";
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        int keep = (*p >= 'A' && *p <= 'Z') || (*p >= 'a' && *p <= 'z') ||
                   (*p >= '0' && *p <= '9') || *p == '-' || *p == '_' || *p == '.' || *p == '~';
        if (o + 4 >= cap)
            return cap;
        if (keep) {
            out[o++] = (char)*p;
        } else {
            out[o++] = '%';
            out[o++] = hex[*p >> 4];
            out[o++] = hex[*p & 15];
        }
    }
    return o;
}

static void check_seed(const char *s)
{
    uint32_t v = 0;
    int ok = ug_parse_seed(s, &v) == 0;
    size_t n = strlen(s);
    int canonical = n >= 1 && n <= 10 && (n == 1 || s[0] != '0');
    for (size_t i = 0; canonical && i < n; i++)
        canonical = s[i] >= '0' && s[i] <= '9';
    if (canonical && strtoull(s, NULL, 10) > 4294967295ull)
        canonical = 0;
    if (ok != canonical)
        abort();
    if (ok) {
        char back[16];
        snprintf(back, sizeof back, "%u", (unsigned)v);
        if (strcmp(back, s))
            abort();
    }
}

static void check_values(const char *s)
{
    check_seed(s);
    int iv = -1;
    if (ug_parse_int(s, 1, 4096, &iv) == 0 &&
        (iv < 1 || iv > 4096 || (long)iv != strtol(s, NULL, 10)))
        abort();
    float f = NAN;
    if (ug_parse_float(s, &f) == 0 && (!isfinite(f) || strspn(s, "0123456789+-.eE") != strlen(s)))
        abort();
    check_tile_int(s);
    double d = NAN, dv[3] = {NAN, NAN, NAN};
    if (api_parse_f64(s, &d) == 0 && (!isfinite(d) || strspn(s, "0123456789+-.eE") != strlen(s)))
        abort();
    if (api_parse_vec3d(s, dv) == 0 && (!isfinite(dv[0]) || !isfinite(dv[1]) || !isfinite(dv[2])))
        abort();
    float v[3] = {NAN, NAN, NAN};
    if (ug_parse_vec3(s, v) == 0) {
        int commas = 0;
        for (const char *p = s; *p; p++)
            commas += *p == ',';
        if (commas != 2 || !isfinite(v[0]) || !isfinite(v[1]) || !isfinite(v[2]))
            abort();
    }
}

static void check_target(const char *target)
{
    http_target r, back;
    memset(&r, 0, sizeof r);
    const char *why = NULL, *code = NULL;
    unsigned st = http_parse_target(target, &r, &code, &why);
    if (st != 0) {
        if ((st != 400 && st != 404 && st != 414) || !why || !why[0] || !code)
            abort();
        http_target_free(&r);
        return;
    }
    if (r.nsegs < 0 || r.nsegs > HTTP_MAX_SEGS || r.nquery < 0 || r.nquery > HTTP_MAX_QUERY)
        abort();
    check_route(&r);
    for (int i = 0; i < r.nsegs; i++) {
        const char *s = r.segs[i];
        if (!s[0] || strchr(s, '/') || strchr(s, '\\') || !plain_text(s) || !strcmp(s, ".") ||
            !strcmp(s, ".."))
            abort();
        check_values(s);
    }
    for (int i = 0; i < r.nquery; i++) {
        if (!plain_text(r.query[i].key) || !plain_text(r.query[i].val))
            abort();
        for (int j = 0; j < i; j++)
            if (!strcmp(r.query[i].key, r.query[j].key))
                abort();
        check_values(r.query[i].val);
    }
    /* the same values at the API: the render endpoint's queries */
    int w;
    float fov;
    const char *v;
    if ((v = http_target_query(&r, "width")) && ug_parse_int(v, 1, 4096, &w) == 0 && (w < 1 || w > 4096))
        abort();
    if ((v = http_target_query(&r, "fov")) && ug_parse_float(v, &fov) == 0 && !isfinite(fov))
        abort();

    /* written back percent-encoded: the same request */
    char path[HTTP_MAX_PATH * 4], query[8192];
    size_t o = 0;
    path[o++] = '/';
    for (int i = 0; i < r.nsegs; i++) {
        if (i)
            path[o++] = '/';
        o = encode(path, o, sizeof path, r.segs[i]);
        if (o >= sizeof path - 2)
            break;
    }
    if (o < sizeof path - 2 && r.nsegs && r.trailing_slash)
        path[o++] = '/';
    size_t qo = 0;
    for (int i = 0; i < r.nquery && qo < sizeof query - 2; i++) {
        if (i)
            query[qo++] = '&';
        qo = encode(query, qo, sizeof query, r.query[i].key);
        if (qo < sizeof query - 2)
            query[qo++] = '=';
        if (qo < sizeof query - 2)
            qo = encode(query, qo, sizeof query, r.query[i].val);
    }
    if (o <= HTTP_MAX_PATH && qo <= 4096 && o < sizeof path - 2 && qo < sizeof query - 2) {
        char again[HTTP_MAX_PATH + 4096 + 4];
        snprintf(again, sizeof again, "%.*s%s%.*s", (int)o, path, r.nquery ? "?" : "", (int)qo,
                 query);
        memset(&back, 0, sizeof back);
        if (http_parse_target(again, &back, &code, &why) != 0 || back.nsegs != r.nsegs ||
            back.nquery != r.nquery || back.trailing_slash != (r.nsegs ? r.trailing_slash : 0))
            abort();
        for (int i = 0; i < r.nsegs; i++)
            if (strcmp(back.segs[i], r.segs[i]))
                abort();
        for (int i = 0; i < r.nquery; i++)
            if (strcmp(back.query[i].key, r.query[i].key) ||
                strcmp(back.query[i].val, r.query[i].val))
                abort();
        http_target_free(&back);
    }
    http_target_free(&r);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 16384)
        return 0;
    char *buf = malloc(size + 1);
    if (!buf)
        return 0;
    memcpy(buf, data, size);
    buf[size] = 0;
    /* NUL-terminated parts split on '\n' (an embedded NUL ends a part early,
     * as it would in a C string from libmicrohttpd) */
    char *part[3] = {buf, NULL, NULL};
    for (int k = 1; k < 3; k++) {
        char *nl = strchr(part[k - 1], '\n');
        if (!nl)
            break;
        *nl = 0;
        part[k] = nl + 1;
    }
    check_target(part[0]);
    check_values(part[0]);

    const char *inm = part[1];
    int m = http_parse_etag_match(inm, ETAG);
    if (inm && !strcmp(inm, ETAG) && !m)
        abort();
    if (inm && !strcmp(inm, "*") && !m)
        abort();
    if (http_parse_etag_match(NULL, ETAG) || !http_parse_etag_match(ETAG, ETAG))
        abort();
    if (inm && inm[0] == '"' && strchr(inm + 1, '"'))
        (void)http_parse_etag_match(ETAG, inm);

    const char *ae = part[2];
    int gz = http_parse_accepts_gzip(ae);
    if (ae && (!strcmp(ae, "gzip") || !strcmp(ae, "x-gzip")) && !gz)
        abort();
    if (ae && !strcmp(ae, "identity") && gz)
        abort();
    if (http_parse_accepts_gzip(NULL))
        abort();
    free(buf);
    return 0;
}
