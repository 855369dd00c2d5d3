/*
 * ur_models.c - the four foliage models, generated as OBJ text (triangles
 * only; `v`, `vt`, `vn`, `f a/b/c`), deterministic (ur_math.h sin/cos, fixed
 * "random" tables). Sizes follow the reference (docs/assets.md):
 *   tree    24 tris, 6.7 m tall, trunk radius 0.3 m at the foot, bark UVs
 *   sapling 27 tris, 0.7 m, a bent stem (radius 7.5 mm at the foot), three twigs and
 *            three leaves, two flat colours (stem u = 0, leaves u = 1)
 *   bush     6 tris, a low hexagonal dome 0.32 m across and 0.09 m high, top-down UVs
 *   shrub    6 tris, three vertical quads 0.3 m wide, 0.2 m tall, sprig UVs
 * Model space: z up, the base at z = 0 (the tree sinks 0.4 m below to hide
 * the gap on slopes). OBJ vt v = 0 is the image's bottom row.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "uc_constants.h"
#include "ur_math.h"
#include "ur_models.h"

#define MAXV 128
#define MAXT 64

typedef struct mesh {
    int nv, nt;
    float p[MAXV][3], n[MAXV][3], t[MAXV][2];
    int tri[MAXT][3];
} mesh;

static float len3(const float v[3])
{
    return __builtin_sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

static int vert(mesh *m, float x, float y, float z, float nx, float ny, float nz, float u, float v)
{
    float n[3] = {nx, ny, nz};
    float l = len3(n);
    if (l <= 0.0f) l = 1.0f;
    int i = m->nv++;
    m->p[i][0] = x;
    m->p[i][1] = y;
    m->p[i][2] = z;
    m->n[i][0] = nx / l;
    m->n[i][1] = ny / l;
    m->n[i][2] = nz / l;
    m->t[i][0] = u;
    m->t[i][1] = v;
    return i;
}

static void tri(mesh *m, int a, int b, int c)
{
    int i = m->nt++;
    m->tri[i][0] = a;
    m->tri[i][1] = b;
    m->tri[i][2] = c;
}

/* Tapered prism from ring (z0, r0) to ring (z1, r1) around axis point
 * base + dir * s, `sides` sides; returns first vertex of ring pair. */
static void tree(mesh *m)
{
    const int sides = 6;
    const float rz[3] = {-0.4f, 0.5f, 6.7f}, rr[3] = {0.36f, 0.27f, 0.10f};
    int ring[3];
    for (int k = 0; k < 3; k++) {
        ring[k] = m->nv;
        float slope = k == 0 ? (rr[0] - rr[1]) / (rz[1] - rz[0]) : (rr[1] - rr[2]) / (rz[2] - rz[1]);
        for (int s = 0; s <= sides; s++) {
            float a = 2.0f * UR_PI * (float)s / (float)sides;
            float c = ur_cosf(a), sn = ur_sinf(a);
            /* u: three bark repeats around the trunk; v: one per 0.8 m */
            vert(m, rr[k] * c, rr[k] * sn, rz[k], c, sn, slope, 3.0f * (float)s / (float)sides,
                 rz[k] / 0.8f);
        }
    }
    for (int k = 0; k < 2; k++)
        for (int s = 0; s < sides; s++) {
            int a = ring[k] + s, b = ring[k] + s + 1, c = ring[k + 1] + s + 1, d = ring[k + 1] + s;
            tri(m, a, b, c);
            tri(m, a, c, d);
        }
}

/* Cone (3 sides) from a ring of radius r around point b along unit dir d to
 * the tip b + d * len. The ring is perpendicular to d. */
static void cone(mesh *m, const float b[3], const float d[3], float r, float len)
{
    float ref[3] = {0.0f, 0.0f, 1.0f};
    if (d[2] > 0.9f) {
        ref[0] = 1.0f;
        ref[2] = 0.0f;
    }
    /* e1 = normalize(ref x d), e2 = d x e1 */
    float e1[3] = {ref[1] * d[2] - ref[2] * d[1], ref[2] * d[0] - ref[0] * d[2], ref[0] * d[1] - ref[1] * d[0]};
    float l = len3(e1);
    for (int i = 0; i < 3; i++) e1[i] /= l;
    float e2[3] = {d[1] * e1[2] - d[2] * e1[1], d[2] * e1[0] - d[0] * e1[2], d[0] * e1[1] - d[1] * e1[0]};
    int first = m->nv;
    for (int s = 0; s < 3; s++) {
        float a = 2.0f * UR_PI * (float)s / 3.0f;
        float c = ur_cosf(a), sn = ur_sinf(a);
        float o[3];
        for (int i = 0; i < 3; i++) o[i] = c * e1[i] + sn * e2[i];
        vert(m, b[0] + r * o[0], b[1] + r * o[1], b[2] + r * o[2], o[0], o[1], o[2], 0.5f, 0.5f);
    }
    int tip = vert(m, b[0] + d[0] * len, b[1] + d[1] * len, b[2] + d[2] * len, d[0], d[1], d[2], 0.5f, 0.5f);
    for (int s = 0; s < 3; s++) tri(m, first + s, first + (s + 1) % 3, tip);
}

/* A horizontal ring of 3 vertices around centre c (radius r, texture u),
 * for a stem that bends only slightly (so horizontal rings stay closed). */
static void ring3(mesh *m, const float c[3], float r, float u, int *first)
{
    *first = m->nv;
    for (int s = 0; s < 3; s++) {
        float a = 2.0f * UR_PI * (float)s / 3.0f;
        float cs = ur_cosf(a), sn = ur_sinf(a);
        vert(m, c[0] + r * cs, c[1] + r * sn, c[2], cs, sn, 0.0f, u, 0.5f);
    }
}

static void prism(mesh *m, int r0, int r1)
{
    for (int s = 0; s < 3; s++) {
        int a = r0 + s, b = r0 + (s + 1) % 3, c = r1 + (s + 1) % 3, d = r1 + s;
        tri(m, a, b, c);
        tri(m, a, c, d);
    }
}

static void sapling(mesh *m)
{
    /* stem: a 3-sided prism bending away from +z along +x in two segments
     * (rings at 0, 0.26 and 0.47 m), then a cone to the tip at 0.7 m, 16 cm
     * off the vertical:
     * UR_SAPLING_STEM_TRIANGLES = 15 triangles, first in the file (distant
     * saplings draw only these). u = 0 everywhere on stem and twigs (the
     * material's stem colour), u = 1 on the leaves (its leaf colour). */
    static const float rc[3][4] = {
        /* centre x, y, z, radius */
        {0.000f, 0.000f, 0.00f, 0.0075f},
        {0.026f, 0.006f, 0.26f, 0.0058f},
        {0.080f, 0.016f, 0.47f, 0.0042f},
    };
    int ring[3];
    for (int k = 0; k < 3; k++) ring3(m, rc[k], rc[k][3], 0.0f, &ring[k]);
    prism(m, ring[0], ring[1]);
    prism(m, ring[1], ring[2]);
    {
        float tip[3] = {0.165f, 0.030f, 0.70f};
        int t = vert(m, tip[0], tip[1], tip[2], 0.3f, 0.0f, 1.0f, 0.0f, 0.5f);
        for (int s = 0; s < 3; s++) tri(m, ring[2] + s, ring[2] + (s + 1) % 3, t);
    }
    /* three side twigs (cones from the stem, leaning up and out): height on
     * the stem, azimuth (turns), elevation from horizontal, length */
    static const float tw[3][4] = {
        {0.30f, 0.58f, 0.55f, 0.16f}, {0.42f, 0.15f, 0.70f, 0.13f}, {0.55f, 0.84f, 0.80f, 0.11f},
    };
    float tips[3][3];
    for (int i = 0; i < 3; i++) {
        float az = 2.0f * UR_PI * tw[i][1], el = tw[i][2];
        float d[3] = {ur_cosf(el) * ur_cosf(az), ur_cosf(el) * ur_sinf(az), ur_sinf(el)};
        /* the stem's centre at that height (linear between its rings) */
        float z = tw[i][0], t = z < 0.26f ? z / 0.26f : (z - 0.26f) / 0.21f;
        const float *a = z < 0.26f ? rc[0] : rc[1], *b = z < 0.26f ? rc[1] : rc[2];
        float base[3] = {ur_mixf(a[0], b[0], t), ur_mixf(a[1], b[1], t), z};
        cone(m, base, d, 0.0026f, tw[i][3]);
        for (int k = 0; k < 3; k++) tips[i][k] = base[k] + d[k] * tw[i][3];
    }
    for (int k = 0; k < m->nv; k++) m->t[k][0] = 0.0f;   /* cone() writes u = 0.5 */
    /* a leaf at each twig's end: one triangle facing up and out (seen from
     * above, as the camera sees the floor), about 6 cm long */
    for (int i = 0; i < 3; i++) {
        float az = 2.0f * UR_PI * tw[i][1];
        float ox = ur_cosf(az), oy = ur_sinf(az);
        float *p = tips[i];
        float n[3] = {0.35f * ox, 0.35f * oy, 1.0f};
        int a = vert(m, p[0], p[1], p[2], n[0], n[1], n[2], 1.0f, 0.5f);
        int b = vert(m, p[0] + 0.060f * ox - 0.014f * oy, p[1] + 0.060f * oy + 0.014f * ox, p[2] - 0.010f, n[0], n[1],
                     n[2], 1.0f, 0.5f);
        int c = vert(m, p[0] + 0.035f * ox + 0.022f * oy, p[1] + 0.035f * oy - 0.022f * ox, p[2] - 0.004f, n[0], n[1],
                     n[2], 1.0f, 0.5f);
        /* counter-clockwise seen from above */
        float e1x = m->p[b][0] - m->p[a][0], e1y = m->p[b][1] - m->p[a][1];
        float e2x = m->p[c][0] - m->p[a][0], e2y = m->p[c][1] - m->p[a][1];
        if (e1x * e2y - e1y * e2x > 0.0f) tri(m, a, b, c);
        else tri(m, a, c, b);
    }
}

static void bush(mesh *m)
{
    /* A low dome of leaves: a hexagonal cone, rim of radius 0.16 m on the
     * ground, apex 0.09 m up, 6 triangles; round from above, and its rim
     * meets the ground, so neighbours merge into a carpet where bushes are
     * dense. Normals point away from a centre below the ground (a soft
     * dome); UVs are top-down at 1.6 texture repeats per metre (as the
     * leaf layer), offset so they stay positive. */
    const float r = 0.16f, h = 0.09f;
    int apex = vert(m, 0.0f, 0.0f, h, 0.0f, 0.0f, 1.0f, r * 1.6f, r * 1.6f);
    int rim[6];
    for (int i = 0; i < 6; i++) {
        float a = 2.0f * UR_PI * (float)i / 6.0f;
        float x = r * ur_cosf(a), y = r * ur_sinf(a);
        rim[i] = vert(m, x, y, 0.0f, x, y, 0.16f, (x + r) * 1.6f, (y + r) * 1.6f);
    }
    for (int i = 0; i < 6; i++) tri(m, rim[i], rim[(i + 1) % 6], apex);   /* CCW seen from above */
}

static void shrub(mesh *m)
{
    /* Three vertical quads through the z axis at 0, 60 and 120 degrees, each
     * 0.3 m wide and 0.2 m tall, showing the whole sprig texture (u across,
     * v up). Normals lean upwards so the sprigs are lit like foliage. */
    const float hw = 0.15f, h = 0.2f;
    for (int q = 0; q < 3; q++) {
        float a = UR_PI * (float)q / 3.0f;
        float c = ur_cosf(a), s = ur_sinf(a);
        float nx = -s, ny = c; /* quad normal, horizontal */
        int v0 = vert(m, -hw * c, -hw * s, 0.0f, nx, ny, 1.2f, 0.0f, 0.0f);
        int v1 = vert(m, hw * c, hw * s, 0.0f, nx, ny, 1.2f, 1.0f, 0.0f);
        int v2 = vert(m, hw * c, hw * s, h, nx, ny, 1.2f, 1.0f, 1.0f);
        int v3 = vert(m, -hw * c, -hw * s, h, nx, ny, 1.2f, 0.0f, 1.0f);
        tri(m, v0, v1, v2);
        tri(m, v0, v2, v3);
    }
}

static const char *const model_names[UC_KIND_COUNT] = UC_KIND_NAMES;   /* assets/constants.json */

const char *ur_model_name(int kind)
{
    return kind >= 0 && kind < UC_KIND_COUNT ? model_names[kind] : NULL;
}

char *ur_model_obj(int kind, size_t *len)
{
    mesh *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    switch (kind) {
    case 0: sapling(m); break;
    case 1: bush(m); break;
    case 2: shrub(m); break;
    case 3: tree(m); break;
    default: free(m); return NULL;
    }
    size_t cap = 256 + (size_t)m->nv * 3 * 48 + (size_t)m->nt * 48;
    char *s = malloc(cap);
    if (!s) {
        free(m);
        return NULL;
    }
    size_t o = 0;
    o += (size_t)snprintf(s + o, cap - o, "# understory %s model: %d vertices, %d triangles (docs/assets.md)\n",
                          model_names[kind], m->nv, m->nt);
    for (int i = 0; i < m->nv; i++)
        o += (size_t)snprintf(s + o, cap - o, "v %.5f %.5f %.5f\n", (double)m->p[i][0], (double)m->p[i][1],
                              (double)m->p[i][2]);
    for (int i = 0; i < m->nv; i++)
        o += (size_t)snprintf(s + o, cap - o, "vt %.5f %.5f\n", (double)m->t[i][0], (double)m->t[i][1]);
    for (int i = 0; i < m->nv; i++)
        o += (size_t)snprintf(s + o, cap - o, "vn %.5f %.5f %.5f\n", (double)m->n[i][0], (double)m->n[i][1],
                              (double)m->n[i][2]);
    for (int i = 0; i < m->nt; i++)
        o += (size_t)snprintf(s + o, cap - o, "f %d/%d/%d %d/%d/%d %d/%d/%d\n", m->tri[i][0] + 1, m->tri[i][0] + 1,
                              m->tri[i][0] + 1, m->tri[i][1] + 1, m->tri[i][1] + 1, m->tri[i][1] + 1,
                              m->tri[i][2] + 1, m->tri[i][2] + 1, m->tri[i][2] + 1);
    free(m);
    *len = o;
    return s;
}

/* ------------------------------------------------------------ parser */

/* Corner (position, texcoord, normal) -> vertex index, open addressing.
 * texcoord -1: none; normal < 0: the face normal of face -2 - normal. */
typedef struct corner_map {
    size_t cap;          /* power of two */
    int32_t *keys;       /* 3 per slot; keys[3i] = -1: empty */
    uint32_t *vals;
} corner_map;

static uint32_t corner_hash(int32_t pv, int32_t pt, int32_t pn)
{
    return (uint32_t)pv * 0x9e3779b1u ^ (uint32_t)pt * 0x85ebca77u ^ (uint32_t)pn * 0xc2b2ae3du;
}

static int map_grow(corner_map *m)
{
    size_t cap = m->cap ? m->cap * 2 : 256;
    int32_t *k = malloc(cap * 3 * sizeof *k);
    uint32_t *v = malloc(cap * sizeof *v);
    if (!k || !v) {
        free(k);
        free(v);
        return -1;
    }
    for (size_t i = 0; i < cap * 3; i++) k[i] = -1;
    for (size_t i = 0; i < m->cap; i++) {
        if (m->keys[i * 3] < 0) continue;
        uint32_t h = corner_hash(m->keys[i * 3], m->keys[i * 3 + 1], m->keys[i * 3 + 2]);
        size_t j = h & (cap - 1);
        while (k[j * 3] >= 0) j = (j + 1) & (cap - 1);
        memcpy(k + j * 3, m->keys + i * 3, 3 * sizeof *k);
        v[j] = m->vals[i];
    }
    free(m->keys);
    free(m->vals);
    m->keys = k;
    m->vals = v;
    m->cap = cap;
    return 0;
}

/* A growable float array of at most `limit` tuples of `n`. */
typedef struct farr {
    float *p;
    size_t len, cap;     /* floats */
} farr;

static int farr_push(farr *a, const float *v, size_t n)
{
    if (a->len + n > a->cap) {
        size_t cap = a->cap ? a->cap * 2 : 96;
        while (cap < a->len + n) cap *= 2;
        float *q = realloc(a->p, cap * sizeof *q);
        if (!q) return -1;
        a->p = q;
        a->cap = cap;
    }
    memcpy(a->p + a->len, v, n * sizeof *v);
    a->len += n;
    return 0;
}

typedef struct obj_parser {
    farr V, T, N;                /* positions (3), texcoords (2), normals (3) */
    farr D;                      /* output vertices, 8 floats each */
    uint32_t *I;                 /* output indices */
    size_t ni, cap_i;
    corner_map cm;
    int vertex_count;
    int line;
    ur_obj_info info;
    char *err;
    size_t errsz;
} obj_parser;

static int fail(obj_parser *p, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static int fail(obj_parser *p, const char *fmt, ...)
{
    char m[192];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(m, sizeof m, fmt, ap);
    va_end(ap);
    if (p->line > 0) snprintf(p->err, p->errsz, "OBJ line %d: %s", p->line, m);
    else snprintf(p->err, p->errsz, "OBJ: %s", m);
    return -1;
}

static int is_ws(char c)
{
    return c == ' ' || c == '\t';
}

static const char *skip_ws(const char *s)
{
    while (is_ws(*s)) s++;
    return s;
}

/* One number of a v / vt / vn statement: 1 read, 0 none left, -1 error. */
static int read_float(obj_parser *p, const char **s, float *out)
{
    const char *t = skip_ws(*s);
    if (!*t) return 0;
    char *end;
    float v = strtof(t, &end);
    if (end == t || (*end && !is_ws(*end))) return fail(p, "malformed number");
    if (!(v >= -UR_OBJ_MAX_COORD && v <= UR_OBJ_MAX_COORD))
        return fail(p, "number out of range (finite, |x| <= %g)", (double)UR_OBJ_MAX_COORD);
    *out = v;
    *s = end;
    return 1;
}

/* `min`..`max` numbers, the rest of the statement; returns the count or -1. */
static int read_floats(obj_parser *p, const char *s, float *out, int min, int max, const char *what)
{
    int n = 0;
    for (;;) {
        float v = 0.0f;
        int r = read_float(p, &s, &v);
        if (r < 0) return -1;
        if (r == 0) break;
        if (n == max) return fail(p, "%s takes at most %d numbers", what, max);
        out[n++] = v;
    }
    if (n < min) return fail(p, "%s needs %d numbers", what, min);
    return n;
}

/* A face index (1-based, or negative: relative to the elements so far) ->
 * 0-based, or -1 with a message. Up to 9 digits (no overflow). */
static int read_index(obj_parser *p, const char **s, size_t count, const char *what, int32_t *out)
{
    const char *t = *s;
    int neg = 0;
    if (*t == '-') {
        neg = 1;
        t++;
    }
    if (*t < '0' || *t > '9') return fail(p, "malformed face corner");
    int32_t v = 0;
    int digits = 0;
    while (*t >= '0' && *t <= '9') {
        if (++digits > 9) return fail(p, "%s index too long", what);
        v = v * 10 + (*t - '0');
        t++;
    }
    if (v == 0) return fail(p, "%s index 0 (indices start at 1, or -1 for the last)", what);
    if ((size_t)v > count)
        return fail(p, "%s index %s%d out of range (%zu %s statements so far)", what, neg ? "-" : "", (int)v, count,
                    what);
    *out = neg ? (int32_t)count - v : v - 1;
    *s = t;
    return 0;
}

static float dot3(const float a[3], const float b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void sub3(const float a[3], const float b[3], float o[3])
{
    o[0] = a[0] - b[0];
    o[1] = a[1] - b[1];
    o[2] = a[2] - b[2];
}

static void cross3(const float a[3], const float b[3], float o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

/* Degenerate: two corners at the same position, or |cross| at most 1e-6 of
 * the longest edge squared (zero area, or a sliver a millionth as wide as it
 * is long: nothing that can show). */
static int degenerate(const float *a, const float *b, const float *c, int32_t ia, int32_t ib, int32_t ic)
{
    if (ia == ib || ib == ic || ia == ic) return 1;
    float e0[3], e1[3], e2[3], n[3];
    sub3(b, a, e0);
    sub3(c, a, e1);
    sub3(c, b, e2);
    cross3(e0, e1, n);
    float l = dot3(e0, e0);
    if (dot3(e1, e1) > l) l = dot3(e1, e1);
    if (dot3(e2, e2) > l) l = dot3(e2, e2);
    float n2 = dot3(n, n);
    return !(l > 0.0f) || n2 <= 1e-12f * l * l;
}

typedef struct corner {
    int32_t v, t, n;     /* 0-based; t -1 none; n -1 none */
} corner;

static int emit_corner(obj_parser *p, const corner *c, int face, const float fn[3])
{
    int32_t pn = c->n;
    if (pn >= 0) {
        const float *q = p->N.p + (size_t)pn * 3;
        if (!(dot3(q, q) > 0.0f)) pn = -1;   /* a zero normal: the face's */
    }
    if (pn < 0) {
        p->info.flat_normals++;
        pn = -2 - face;
    }
    if (c->t < 0) p->info.missing_texcoords++;
    if ((size_t)p->vertex_count * 2 + 2 > p->cm.cap && map_grow(&p->cm)) return fail(p, "out of memory");
    corner_map *m = &p->cm;
    size_t slot = corner_hash(c->v, c->t, pn) & (m->cap - 1);
    while (m->keys[slot * 3] >= 0 &&
           !(m->keys[slot * 3] == c->v && m->keys[slot * 3 + 1] == c->t && m->keys[slot * 3 + 2] == pn))
        slot = (slot + 1) & (m->cap - 1);
    if (m->keys[slot * 3] < 0) {
        if (p->vertex_count >= UR_MESH_MAX_VERTICES)
            return fail(p, "more than %d distinct vertices", UR_MESH_MAX_VERTICES);
        float d[8];
        memcpy(d, p->V.p + (size_t)c->v * 3, 3 * sizeof(float));
        if (pn >= 0) memcpy(d + 3, p->N.p + (size_t)pn * 3, 3 * sizeof(float));
        else memcpy(d + 3, fn, 3 * sizeof(float));
        if (c->t >= 0) memcpy(d + 6, p->T.p + (size_t)c->t * 2, 2 * sizeof(float));
        else d[6] = d[7] = 0.0f;
        if (farr_push(&p->D, d, 8)) return fail(p, "out of memory");
        m->keys[slot * 3] = c->v;
        m->keys[slot * 3 + 1] = c->t;
        m->keys[slot * 3 + 2] = pn;
        m->vals[slot] = (uint32_t)p->vertex_count++;
    }
    if (p->ni + 1 > p->cap_i) {
        size_t cap = p->cap_i ? p->cap_i * 2 : 96;
        uint32_t *q = realloc(p->I, cap * sizeof *q);
        if (!q) return fail(p, "out of memory");
        p->I = q;
        p->cap_i = cap;
    }
    p->I[p->ni++] = m->vals[slot];
    return 0;
}

static int emit_triangle(obj_parser *p, const corner *a, const corner *b, const corner *c, int face,
                         const float fn[3])
{
    const float *pa = p->V.p + (size_t)a->v * 3, *pb = p->V.p + (size_t)b->v * 3, *pc = p->V.p + (size_t)c->v * 3;
    if (degenerate(pa, pb, pc, a->v, b->v, c->v)) {
        p->info.degenerate++;
        return 0;
    }
    if (p->info.triangles >= UR_OBJ_MAX_TRIANGLES) return fail(p, "more than %d triangles", UR_OBJ_MAX_TRIANGLES);
    p->info.triangles++;
    if (emit_corner(p, a, face, fn) || emit_corner(p, b, face, fn) || emit_corner(p, c, face, fn)) return -1;
    return 0;
}

/* Twice the signed area of the 2D triangle a b c (projected corners). */
static float cross2(const float *a, const float *b, const float *c)
{
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

/* q inside or on the edges of the counter-clockwise 2D triangle a b c. */
static int in_triangle(const float *q, const float *a, const float *b, const float *c)
{
    return cross2(a, b, q) >= 0.0f && cross2(b, c, q) >= 0.0f && cross2(c, a, q) >= 0.0f;
}

/* Triangulate one polygon (n corners, n >= 3): a triangle as is; a convex
 * polygon as a fan from its first corner; a concave one (up to
 * UR_OBJ_MAX_EAR_CORNERS corners) by ear clipping in the plane of its
 * Newell normal. The triangles keep the polygon's winding. */
static int polygon(obj_parser *p, const corner *c, int n, int face)
{
    /* Newell normal (area-weighted, robust for non-planar quads) */
    float nn[3] = {0, 0, 0};
    for (int i = 0; i < n; i++) {
        const float *a = p->V.p + (size_t)c[i].v * 3, *b = p->V.p + (size_t)c[(i + 1) % n].v * 3;
        nn[0] += (a[1] - b[1]) * (a[2] + b[2]);
        nn[1] += (a[2] - b[2]) * (a[0] + b[0]);
        nn[2] += (a[0] - b[0]) * (a[1] + b[1]);
    }
    float l = __builtin_sqrtf(dot3(nn, nn));
    if (!(l > 0.0f)) {   /* no area at all: every triangle would be degenerate */
        p->info.degenerate += n - 2;
        return 0;
    }
    float fn[3] = {nn[0] / l, nn[1] / l, nn[2] / l};
    if (n == 3) return emit_triangle(p, &c[0], &c[1], &c[2], face, fn);
    /* project: drop the dominant axis, keep (u, v) right-handed about it,
     * and flip v when the normal points down that axis, so the polygon is
     * counter-clockwise in 2D */
    int ax = 0;
    if (__builtin_fabsf(nn[1]) > __builtin_fabsf(nn[ax])) ax = 1;
    if (__builtin_fabsf(nn[2]) > __builtin_fabsf(nn[ax])) ax = 2;
    int u = (ax + 1) % 3, v = (ax + 2) % 3;
    float sign = nn[ax] > 0.0f ? 1.0f : -1.0f;
    float q[UR_OBJ_MAX_FACE_CORNERS][2];
    for (int i = 0; i < n; i++) {
        const float *a = p->V.p + (size_t)c[i].v * 3;
        q[i][0] = a[u];
        q[i][1] = a[v] * sign;
    }
    int convex = 1;
    for (int i = 0; i < n && convex; i++)
        if (cross2(q[(i + n - 1) % n], q[i], q[(i + 1) % n]) < 0.0f) convex = 0;
    if (convex) {
        for (int i = 1; i + 1 < n; i++)
            if (emit_triangle(p, &c[0], &c[i], &c[i + 1], face, fn)) return -1;
        return 0;
    }
    if (n > UR_OBJ_MAX_EAR_CORNERS)
        return fail(p, "concave polygon of %d corners (at most %d are triangulated): export with triangulated "
                       "faces",
                    n, UR_OBJ_MAX_EAR_CORNERS);
    p->info.concave++;
    int rem[UR_OBJ_MAX_EAR_CORNERS], m = n;
    for (int i = 0; i < n; i++) rem[i] = i;
    while (m > 3) {
        int found = -1;
        for (int t = 0; t < m && found < 0; t++) {
            int ia = rem[(t + m - 1) % m], ib = rem[t], ic = rem[(t + 1) % m];
            if (cross2(q[ia], q[ib], q[ic]) <= 0.0f) continue;   /* reflex or flat corner */
            int ear = 1;
            for (int k = 0; k < m && ear; k++) {
                int iq = rem[k];
                if (iq == ia || iq == ib || iq == ic) continue;
                const float *z = q[iq];
                if ((z[0] == q[ia][0] && z[1] == q[ia][1]) || (z[0] == q[ib][0] && z[1] == q[ib][1]) ||
                    (z[0] == q[ic][0] && z[1] == q[ic][1]))
                    continue;
                if (in_triangle(z, q[ia], q[ib], q[ic])) ear = 0;
            }
            if (ear) found = t;
        }
        if (found < 0) {
            /* no ear: a self-intersecting outline; the rest becomes a fan */
            for (int i = 1; i + 1 < m; i++)
                if (emit_triangle(p, &c[rem[0]], &c[rem[i]], &c[rem[i + 1]], face, fn)) return -1;
            return 0;
        }
        int ia = rem[(found + m - 1) % m], ib = rem[found], ic = rem[(found + 1) % m];
        if (emit_triangle(p, &c[ia], &c[ib], &c[ic], face, fn)) return -1;
        memmove(rem + found, rem + found + 1, (size_t)(m - found - 1) * sizeof *rem);
        m--;
    }
    return emit_triangle(p, &c[rem[0]], &c[rem[1]], &c[rem[2]], face, fn);
}

static int face_statement(obj_parser *p, const char *s)
{
    corner c[UR_OBJ_MAX_FACE_CORNERS];
    int n = 0;
    size_t nv = p->V.len / 3, nt = p->T.len / 2, nn = p->N.len / 3;
    for (;;) {
        s = skip_ws(s);
        if (!*s) break;
        if (n == UR_OBJ_MAX_FACE_CORNERS) return fail(p, "a face has more than %d corners", UR_OBJ_MAX_FACE_CORNERS);
        corner *k = &c[n];
        k->t = k->n = -1;
        if (read_index(p, &s, nv, "v", &k->v)) return -1;
        if (*s == '/') {
            s++;
            if (*s != '/' && read_index(p, &s, nt, "vt", &k->t)) return -1;
            if (*s == '/') {
                s++;
                if (read_index(p, &s, nn, "vn", &k->n)) return -1;
            }
        }
        if (*s && !is_ws(*s)) return fail(p, "malformed face corner");
        n++;
    }
    if (n < 3) return fail(p, "a face needs at least 3 corners, this one has %d", n);
    int face = p->info.faces++;
    return polygon(p, c, n, face);
}

static int keyword_is(const char *s, size_t n, const char *kw)
{
    return strlen(kw) == n && !memcmp(s, kw, n);
}

int ur_obj_parse_ex(const char *text, size_t len, ur_mesh *out, ur_obj_info *info, char *err, size_t errsz)
{
    memset(out, 0, sizeof *out);
    if (info) memset(info, 0, sizeof *info);
    obj_parser *p = calloc(1, sizeof *p);
    char *buf = malloc(UR_OBJ_MAX_LINE);
    if (!p || !buf) {
        snprintf(err, errsz, "OBJ: out of memory");
        free(p);
        free(buf);
        return -1;
    }
    p->err = err;
    p->errsz = errsz;
    int ok = 1;
    if (!text && len) ok = !fail(p, "no input");
    if (ok && len > UR_OBJ_MAX_BYTES) ok = !fail(p, "file is %zu bytes, the limit is %u", len, (unsigned)UR_OBJ_MAX_BYTES);
    for (size_t i = 0; ok && i < len;) {
        size_t j = i;
        while (j < len && text[j] != '\n') j++;
        p->line++;
        size_t l = j - i;
        if (l && text[i + l - 1] == '\r') l--;
        if (l >= UR_OBJ_MAX_LINE) {
            ok = !fail(p, "longer than %d bytes", UR_OBJ_MAX_LINE - 1);
            break;
        }
        if (memchr(text + i, 0, l)) {
            ok = !fail(p, "NUL byte");
            break;
        }
        memcpy(buf, text + i, l);
        buf[l] = 0;
        i = j + 1;
        const char *s = skip_ws(buf);
        const char *kw = s;
        while (*s && !is_ws(*s)) s++;
        size_t kl = (size_t)(s - kw);
        float f[7];
        int r = 0;
        if (kl == 0 || kw[0] == '#') {
            /* empty or comment */
        } else if (keyword_is(kw, kl, "v")) {
            if (p->V.len / 3 >= UR_OBJ_MAX_ELEMENTS) r = fail(p, "more than %d v statements", UR_OBJ_MAX_ELEMENTS);
            else if (read_floats(p, s, f, 3, 7, "v") < 0) r = -1;   /* x y z [w] or x y z r g b */
            else if (farr_push(&p->V, f, 3)) r = fail(p, "out of memory");
            if (!r) p->info.positions++;
        } else if (keyword_is(kw, kl, "vt")) {
            f[1] = 0.0f;
            if (p->T.len / 2 >= UR_OBJ_MAX_ELEMENTS) r = fail(p, "more than %d vt statements", UR_OBJ_MAX_ELEMENTS);
            else if (read_floats(p, s, f, 1, 3, "vt") < 0) r = -1;  /* u [v [w]] */
            else if (farr_push(&p->T, f, 2)) r = fail(p, "out of memory");
            if (!r) p->info.texcoords++;
        } else if (keyword_is(kw, kl, "vn")) {
            if (p->N.len / 3 >= UR_OBJ_MAX_ELEMENTS) r = fail(p, "more than %d vn statements", UR_OBJ_MAX_ELEMENTS);
            else if (read_floats(p, s, f, 3, 3, "vn") < 0) r = -1;
            else if (farr_push(&p->N, f, 3)) r = fail(p, "out of memory");
            if (!r) p->info.normals++;
        } else if (keyword_is(kw, kl, "f")) {
            r = face_statement(p, s);
        } else if (keyword_is(kw, kl, "o") || keyword_is(kw, kl, "g") || keyword_is(kw, kl, "s") ||
                   keyword_is(kw, kl, "usemtl") || keyword_is(kw, kl, "mtllib") || keyword_is(kw, kl, "l") ||
                   keyword_is(kw, kl, "p")) {
            p->info.ignored++;   /* names, smoothing groups, materials, loose edges and points */
        } else {
            r = fail(p, "unsupported statement \"%.*s\"", (int)(kl > 16 ? 16 : kl), kw);
        }
        if (r) ok = 0;
    }
    p->line = 0;
    if (ok && p->ni == 0) {
        if (p->info.degenerate) fail(p, "no triangles (%d degenerate ones dropped)", p->info.degenerate);
        else fail(p, "no triangles");
        ok = 0;
    }
    free(p->V.p);
    free(p->T.p);
    free(p->N.p);
    free(p->cm.keys);
    free(p->cm.vals);
    free(buf);
    if (!ok) {
        free(p->D.p);
        free(p->I);
        free(p);
        return -1;
    }
    out->data = p->D.p;
    out->vertex_count = p->vertex_count;
    out->indices = p->I;
    out->index_count = (int)p->ni;
    if (info) *info = p->info;
    free(p);
    return 0;
}

int ur_obj_parse(const char *text, size_t len, ur_mesh *out, char *err, size_t errsz)
{
    return ur_obj_parse_ex(text, len, out, NULL, err, errsz);
}

void ur_mesh_free(ur_mesh *m)
{
    if (!m) return;
    free(m->data);
    free(m->indices);
    memset(m, 0, sizeof *m);
}

void ur_mesh_orient(ur_mesh *m, int up_y, float scale)
{
    for (int i = 0; m && i < m->vertex_count; i++) {
        float *d = m->data + (size_t)i * 8;
        if (up_y) {
            /* Y up, -Z forward (Blender's OBJ axes) -> Z up: (x, y, z) -> (x, -z, y) */
            float y = d[1], z = d[2], ny = d[4], nz = d[5];
            d[1] = -z;
            d[2] = y;
            d[4] = -nz;
            d[5] = ny;
        }
        d[0] *= scale;
        d[1] *= scale;
        d[2] *= scale;
    }
}

void ur_mesh_bounds(const ur_mesh *m, float lo[3], float hi[3])
{
    for (int c = 0; c < 3; c++) lo[c] = hi[c] = 0.0f;
    for (int i = 0; m && i < m->vertex_count; i++)
        for (int c = 0; c < 3; c++) {
            float x = m->data[(size_t)i * 8 + (size_t)c];
            if (i == 0 || x < lo[c]) lo[c] = x;
            if (i == 0 || x > hi[c]) hi[c] = x;
        }
}
