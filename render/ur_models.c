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
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

static const char *const model_names[4] = {"sapling", "bush", "shrub", "tree"};

const char *ur_model_name(int kind)
{
    return kind >= 0 && kind < 4 ? model_names[kind] : NULL;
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

/* Corner (position, texcoord, normal) -> vertex index, open addressing. */
typedef struct corner_map {
    size_t cap;          /* power of two */
    int32_t *keys;       /* 3 per slot; -1 = empty */
    uint32_t *vals;
} corner_map;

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
        uint32_t h = (uint32_t)m->keys[i * 3] * 0x9e3779b1u ^ (uint32_t)m->keys[i * 3 + 1] * 0x85ebca77u ^
                     (uint32_t)m->keys[i * 3 + 2] * 0xc2b2ae3du;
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

int ur_obj_parse(const char *text, size_t len, ur_mesh *out, char *err, size_t errsz)
{
    memset(out, 0, sizeof *out);
    size_t cap_v = 0, cap_t = 0, cap_n = 0, cap_d = 0, cap_i = 0;
    size_t nv = 0, nt = 0, nn = 0, nd = 0, ni = 0;
    float *V = NULL, *T = NULL, *N = NULL, *D = NULL;
    uint32_t *I = NULL;
    corner_map cm = {0};
    int ok = 1;
    size_t i = 0;
    int line = 0;
    char buf[256];
    while (i < len && ok) {
        size_t j = i;
        while (j < len && text[j] != '\n') j++;
        line++;
        size_t l = j - i;
        if (l >= sizeof buf) {
            snprintf(err, errsz, "OBJ line %d: too long", line);
            ok = 0;
            break;
        }
        memcpy(buf, text + i, l);
        buf[l] = 0;
        i = j + 1;
        if (l && buf[l - 1] == '\r') buf[l - 1] = 0;
        float a, b, c;
        if (!strncmp(buf, "v ", 2)) {
            if (sscanf(buf + 2, "%f %f %f", &a, &b, &c) != 3) goto bad;
            if (nv + 3 > cap_v) { cap_v = cap_v ? cap_v * 2 : 96; float *p = realloc(V, cap_v * sizeof *V); if (!p) goto nomem; V = p; }
            V[nv++] = a; V[nv++] = b; V[nv++] = c;
        } else if (!strncmp(buf, "vt ", 3)) {
            if (sscanf(buf + 3, "%f %f", &a, &b) != 2) goto bad;
            if (nt + 2 > cap_t) { cap_t = cap_t ? cap_t * 2 : 64; float *p = realloc(T, cap_t * sizeof *T); if (!p) goto nomem; T = p; }
            T[nt++] = a; T[nt++] = b;
        } else if (!strncmp(buf, "vn ", 3)) {
            if (sscanf(buf + 3, "%f %f %f", &a, &b, &c) != 3) goto bad;
            if (nn + 3 > cap_n) { cap_n = cap_n ? cap_n * 2 : 96; float *p = realloc(N, cap_n * sizeof *N); if (!p) goto nomem; N = p; }
            N[nn++] = a; N[nn++] = b; N[nn++] = c;
        } else if (!strncmp(buf, "f ", 2)) {
            int idx[3][3], used = 0, digits = 0;
            /* sscanf's %d is undefined beyond int (glibc wraps 4294967297 to 1):
             * an index of more than 9 digits is malformed */
            for (const char *t = buf + 2; *t; t++) {
                digits = *t >= '0' && *t <= '9' ? digits + 1 : 0;
                if (digits > 9) goto bad;
            }
            if (sscanf(buf + 2, "%d/%d/%d %d/%d/%d %d/%d/%d%n", &idx[0][0], &idx[0][1], &idx[0][2], &idx[1][0],
                       &idx[1][1], &idx[1][2], &idx[2][0], &idx[2][1], &idx[2][2], &used) != 9)
                goto bad;
            for (const char *t = buf + 2 + used; *t; t++)
                if (*t != ' ' && *t != '\t') goto bad; /* triangles only */
            if (ni + 3 > cap_i) { cap_i = cap_i ? cap_i * 2 : 96; uint32_t *p = realloc(I, cap_i * sizeof *I); if (!p) goto nomem; I = p; }
            for (int k = 0; k < 3 && ok; k++) {
                /* 1-based; <= 0 (INT_MIN included: no overflow) is out of range */
                int pv = idx[k][0] > 0 ? idx[k][0] - 1 : -1, pt = idx[k][1] > 0 ? idx[k][1] - 1 : -1,
                    pn = idx[k][2] > 0 ? idx[k][2] - 1 : -1;
                if (pv < 0 || (size_t)pv * 3 >= nv || pt < 0 || (size_t)pt * 2 >= nt || pn < 0 ||
                    (size_t)pn * 3 >= nn) {
                    snprintf(err, errsz, "OBJ line %d: index out of range", line);
                    ok = 0;
                    break;
                }
                if ((size_t)out->vertex_count * 2 + 2 > cm.cap && map_grow(&cm)) goto nomem;
                uint32_t h = (uint32_t)pv * 0x9e3779b1u ^ (uint32_t)pt * 0x85ebca77u ^ (uint32_t)pn * 0xc2b2ae3du;
                size_t slot = h & (cm.cap - 1);
                while (cm.keys[slot * 3] >= 0 && !(cm.keys[slot * 3] == pv && cm.keys[slot * 3 + 1] == pt &&
                                                   cm.keys[slot * 3 + 2] == pn))
                    slot = (slot + 1) & (cm.cap - 1);
                if (cm.keys[slot * 3] < 0) {
                    if (out->vertex_count >= UR_MESH_MAX_VERTICES) {
                        snprintf(err, errsz, "OBJ: more than %d vertices", UR_MESH_MAX_VERTICES);
                        ok = 0;
                        break;
                    }
                    if (nd + 8 > cap_d) { cap_d = cap_d ? cap_d * 2 : 8 * 64; float *p = realloc(D, cap_d * sizeof *D); if (!p) goto nomem; D = p; }
                    float *d = D + nd;
                    d[0] = V[pv * 3]; d[1] = V[pv * 3 + 1]; d[2] = V[pv * 3 + 2];
                    d[3] = N[pn * 3]; d[4] = N[pn * 3 + 1]; d[5] = N[pn * 3 + 2];
                    d[6] = T[pt * 2]; d[7] = T[pt * 2 + 1];
                    nd += 8;
                    cm.keys[slot * 3] = pv;
                    cm.keys[slot * 3 + 1] = pt;
                    cm.keys[slot * 3 + 2] = pn;
                    cm.vals[slot] = (uint32_t)out->vertex_count++;
                }
                I[ni++] = cm.vals[slot];
            }
        } else if (buf[0] == '#' || buf[0] == 0 || !strncmp(buf, "o ", 2) || !strncmp(buf, "g ", 2) ||
                   !strncmp(buf, "s ", 2)) {
            /* comment, empty, object/group/smoothing names: ignored */
        } else {
            snprintf(err, errsz, "OBJ line %d: unsupported statement", line);
            ok = 0;
        }
        continue;
    bad:
        snprintf(err, errsz, "OBJ line %d: malformed", line);
        ok = 0;
        continue;
    nomem:
        snprintf(err, errsz, "OBJ: out of memory");
        ok = 0;
    }
    free(V);
    free(T);
    free(N);
    free(cm.keys);
    free(cm.vals);
    if (ok && ni == 0) {
        snprintf(err, errsz, "OBJ: no triangles");
        ok = 0;
    }
    if (!ok) {
        free(D);
        free(I);
        memset(out, 0, sizeof *out);
        return -1;
    }
    out->data = D;
    out->indices = I;
    out->index_count = (int)ni;
    return 0;
}

void ur_mesh_free(ur_mesh *m)
{
    if (!m) return;
    free(m->data);
    free(m->indices);
    memset(m, 0, sizeof *m);
}
