/* world_params.c - the text forms of the world routes' inputs (api.h):
 * tile coordinates (canonical int64) and world positions (doubles). Plain
 * functions with no HTTP, so tests/fuzz/fuzz_request.c runs them on every
 * target it makes. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "world_params.h"

int api_parse_i64(const char *s, int64_t *out)
{
    if (!s || !*s)
        return -1;
    const char *p = s;
    int neg = *p == '-';
    if (neg)
        p++;
    size_t n = strlen(p);
    if (n == 0 || n > 19 || (p[0] == '0' && (n > 1 || neg)))
        return -1;
    uint64_t v = 0;
    for (size_t i = 0; i < n; i++) {
        if (p[i] < '0' || p[i] > '9')
            return -1;
        v = v * 10 + (uint64_t)(p[i] - '0');
    }
    if (v > (uint64_t)INT64_MAX + (neg ? 1u : 0u))
        return -1;
    *out = neg ? (int64_t)(0 - v) : (int64_t)v;
    return 0;
}

int api_parse_f64(const char *s, double *out)
{
    if (!s || !*s || strlen(s) > 40)
        return -1;
    for (const char *p = s; *p; p++)
        if (!strchr("0123456789+-.eE", *p))
            return -1;
    char *end;
    double v = strtod(s, &end);
    if (*end || !isfinite(v))
        return -1;
    *out = v;
    return 0;
}

int api_parse_vec3d(const char *s, double v[3])
{
    char buf[128];
    if (!s || strlen(s) >= sizeof buf)
        return -1;
    strcpy(buf, s);
    double t[3];
    char *p = buf;
    for (int i = 0; i < 3; i++) {
        char *c = strchr(p, ',');
        if ((i < 2) != (c != NULL))
            return -1;
        if (c)
            *c = 0;
        if (api_parse_f64(p, &t[i]) != 0)
            return -1;
        p = c ? c + 1 : p;
    }
    memcpy(v, t, sizeof t);
    return 0;
}
