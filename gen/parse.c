/* parse.c - the text forms of inputs: seeds, integers, floats, vectors
 * (ug.h). One strict parser each, used by the command line, the server and
 * the viewer, so a value accepted by one is accepted by all. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ug.h"

int ug_parse_seed(const char *s, uint32_t *out)
{
    if (!s)
        return -1;
    size_t n = strlen(s);
    if (n == 0 || n > 10 || (n > 1 && s[0] == '0'))
        return -1;
    uint64_t v = 0;
    for (size_t i = 0; i < n; i++) {
        if (s[i] < '0' || s[i] > '9')
            return -1;
        v = v * 10 + (uint64_t)(s[i] - '0');
    }
    if (v > 4294967295u)
        return -1;
    *out = (uint32_t)v;
    return 0;
}

int ug_parse_int(const char *s, int lo, int hi, int *out)
{
    if (!s || !*s || strlen(s) > 9)
        return -1;
    long v = 0;
    for (const char *p = s; *p; p++) {
        if (*p < '0' || *p > '9')
            return -1;
        v = v * 10 + (*p - '0');
    }
    if (v < lo || v > hi)
        return -1;
    *out = (int)v;
    return 0;
}

int ug_parse_float(const char *s, float *out)
{
    if (!s || !*s)
        return -1;
    for (const char *p = s; *p; p++)
        if (!strchr("0123456789+-.eE", *p))
            return -1;
    char *end;
    float v = strtof(s, &end);
    if (*end || !isfinite(v))
        return -1;
    *out = v;
    return 0;
}

int ug_parse_vec3(const char *s, float v[3])
{
    char buf[128];
    if (!s || strlen(s) >= sizeof buf)
        return -1;
    strcpy(buf, s);
    float t[3];
    char *p = buf;
    for (int i = 0; i < 3; i++) {
        char *c = strchr(p, ',');
        if ((i < 2) != (c != NULL))
            return -1;
        if (c)
            *c = 0;
        if (ug_parse_float(p, &t[i]) != 0)
            return -1;
        p = c ? c + 1 : p;
    }
    memcpy(v, t, sizeof t);
    return 0;
}
