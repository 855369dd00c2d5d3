/*
 * ur_gltf.c - the scene as a binary glTF 2.0 file; the layout is specified in
 * ur_gltf.h and docs/formats.md ("Binary glTF").
 *
 * The BIN chunk is built first (bufferViews, each 4-byte aligned, in a fixed
 * order: ground, leaf layer, the kinds' meshes, the instances, the images),
 * then the JSON text by hand (names and ids are checked to need no
 * escaping; floats as the shortest %g text that reads back the same), then
 * the GLB container: 12-byte header, JSON chunk padded with spaces, BIN
 * chunk padded with zeros (glTF 2.0, "GLB File Format Specification").
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "uc_constants.h"   /* the sapling's colour (assets/constants.json) */
#include "ur_camera.h"
#include "ur_gltf.h"
#include "ur_jpeg_encode.h"
#include "ur_lod.h"
#include "ur_assetset_priv.h"
#include "ur_models.h"

#define FAIL(code, ...)                                 \
    do {                                                \
        ug_errf(err, __VA_ARGS__);                      \
        st = (code);                                    \
        goto done;                                      \
    } while (0)

/* glTF constants */
#define GL_ARRAY_BUFFER_T 34962
#define GL_ELEMENT_ARRAY_BUFFER_T 34963
#define CT_UBYTE 5121
#define CT_USHORT 5123
#define CT_UINT 5125
#define CT_FLOAT 5126
#define WRAP_CLAMP 33071
#define WRAP_MIRROR 33648
#define FILTER_LINEAR 9729
#define FILTER_LINEAR_MIPMAP_LINEAR 9987

/* The renderer's constants (shaders/terrain.frag, foliage.frag, ur_renderer.c). */
#define LEAF_MASK_MIN 0.42f       /* terrain.frag smoothstep(0.42, 0.62, variant); UR_LEAF_MASK_MIN */
#define LEAF_MASK_MAX 0.62f
#define LEAF_UV_SCALE 1.6f        /* terrain.frag: texture(u_leaf, 1.6 * xy) */
#define LEAF_LAYER_CUT 0.6f       /* terrain.frag ALPHA_CUT */
#define FOLIAGE_CUT 0.5f          /* foliage.frag ALPHA_CUT */

/* ------------------------------------------------------------ buffers */

typedef struct bytes {
    uint8_t *p;
    size_t n, cap;
    int oom;
} bytes;

static int bytes_reserve(bytes *b, size_t extra)
{
    if (b->oom) return -1;
    if (b->n + extra <= b->cap) return 0;
    size_t cap = b->cap ? b->cap : 4096;
    while (cap < b->n + extra) cap *= 2;
    uint8_t *p = realloc(b->p, cap);
    if (!p) {
        b->oom = 1;
        return -1;
    }
    b->p = p;
    b->cap = cap;
    return 0;
}

static void bytes_put(bytes *b, const void *data, size_t len)
{
    if (bytes_reserve(b, len)) return;
    if (len) memcpy(b->p + b->n, data, len);
    b->n += len;
}

static void text(bytes *b, const char *fmt, ...)
{
    char small[256];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(small, sizeof small, fmt, ap);
    va_end(ap);
    if (n < 0) {
        b->oom = 1;
        return;
    }
    if ((size_t)n < sizeof small) {
        bytes_put(b, small, (size_t)n);
        return;
    }
    if (bytes_reserve(b, (size_t)n + 1)) return;
    va_start(ap, fmt);
    vsnprintf((char *)b->p + b->n, (size_t)n + 1, fmt, ap);
    va_end(ap);
    b->n += (size_t)n;
}

/* The shortest of %.6g .. %.9g that reads back as the same float. */
static void text_float(bytes *b, float v)
{
    char s[32];
    if (v == 0.0f) v = 0.0f;   /* no "-0" */
    for (int prec = 6; prec <= 9; prec++) {
        snprintf(s, sizeof s, "%.*g", prec, (double)v);
        if (strtof(s, NULL) == v) break;
    }
    bytes_put(b, s, strlen(s));
}

static void text_floats(bytes *b, const float *v, int n)
{
    bytes_put(b, "[", 1);
    for (int i = 0; i < n; i++) {
        if (i) bytes_put(b, ",", 1);
        text_float(b, v[i]);
    }
    bytes_put(b, "]", 1);
}

/* ------------------------------------------------------------ glTF objects */

#define MAX_VIEWS 128
#define MAX_ACCESSORS 128

typedef struct view {
    size_t off, len;
    int target;   /* 0 = none */
} view;

typedef struct accessor {
    int view, ctype, count, normalized;
    const char *type;
    int minmax;
    float min[3], max[3];
} accessor;

typedef struct gltf {
    bytes bin;
    view views[MAX_VIEWS];
    int nviews;
    accessor acc[MAX_ACCESSORS];
    int nacc;
} gltf;

/* Append data as a new bufferView (4-byte aligned); its index or -1. */
static int add_view(gltf *g, const void *data, size_t len, int target)
{
    if (g->nviews >= MAX_VIEWS) return -1;
    static const uint8_t zero[4] = {0, 0, 0, 0};
    bytes_put(&g->bin, zero, (4 - g->bin.n % 4) % 4);
    view *v = &g->views[g->nviews];
    v->off = g->bin.n;
    v->len = len;
    v->target = target;
    bytes_put(&g->bin, data, len);
    if (g->bin.oom) return -1;
    return g->nviews++;
}

/* A tightly packed accessor over its own new bufferView; index or -1. */
static int add_accessor(gltf *g, const void *data, int count, int ctype, const char *type, int comps, int target,
                        int normalized, int minmax)
{
    if (g->nacc >= MAX_ACCESSORS || count < 1) return -1;
    size_t csize = ctype == CT_FLOAT || ctype == CT_UINT ? 4 : ctype == CT_USHORT ? 2 : 1;
    int vi = add_view(g, data, (size_t)count * (size_t)comps * csize, target);
    if (vi < 0) return -1;
    accessor *a = &g->acc[g->nacc];
    memset(a, 0, sizeof *a);
    a->view = vi;
    a->ctype = ctype;
    a->count = count;
    a->type = type;
    a->normalized = normalized;
    if (minmax && ctype == CT_FLOAT && comps == 3) {
        const float *f = data;
        a->minmax = 1;
        for (int c = 0; c < 3; c++) a->min[c] = a->max[c] = f[c];
        for (int i = 1; i < count; i++)
            for (int c = 0; c < 3; c++) {
                float x = f[(size_t)i * 3 + (size_t)c];
                if (x < a->min[c]) a->min[c] = x;
                if (x > a->max[c]) a->max[c] = x;
            }
    }
    return g->nacc++;
}

/* Indices as uint16 when every index fits below 65535 (the restart value
 * is not allowed), else uint32. */
static int add_indices(gltf *g, const uint32_t *idx, size_t n, uint32_t vertex_count)
{
    if (n > 0x7fffffff) return -1;
    if (vertex_count < 65535u) {
        uint16_t *s = malloc(n * sizeof *s);
        if (!s) return -1;
        for (size_t i = 0; i < n; i++) s[i] = (uint16_t)idx[i];
        int a = add_accessor(g, s, (int)n, CT_USHORT, "SCALAR", 1, GL_ELEMENT_ARRAY_BUFFER_T, 0, 0);
        free(s);
        return a;
    }
    return add_accessor(g, idx, (int)n, CT_UINT, "SCALAR", 1, GL_ELEMENT_ARRAY_BUFFER_T, 0, 0);
}

/* A mesh primitive's accessors (-1 = absent). */
typedef struct prim {
    int position, normal, texcoord, color, indices;
} prim;

/* A grid mesh (the ground or the leaf layer) as up to MAX_GRID_PARTS
 * primitives of one material with uint16 indices: its triangles, in order,
 * cut where the vertices they use would be 65535 or more (the largest uint16,
 * the restart value, is never an index) (the grid's
 * vertices are in row order, so each part is a band of rows, the rows where
 * two parts meet written in both). A grid needing more parts (grids over
 * about 500 cells a side) stays one primitive with uint32 indices. */
#define MAX_GRID_PARTS 4
typedef struct grid_prims {
    prim p[MAX_GRID_PARTS];
    int n;
} grid_prims;

typedef struct grid_mesh grid_mesh;
static int add_grid(gltf *g, const grid_mesh *m, grid_prims *out);

/* ------------------------------------------------------------ colour */

/* x^0.4 for x in [0, 1]: Newton on y^5 = x^2 from above (f convex, so the
 * iterates fall monotonically to the root); IEEE arithmetic only, so the
 * same on every machine. */
static double pow04(double x)
{
    if (!(x > 0.0)) return 0.0;
    double x2 = x * x, y = 1.0;
    for (int i = 0; i < 60; i++) {
        double y4 = (y * y) * (y * y);
        double ny = y - (y4 * y - x2) / (5.0 * y4);
        if (!(ny < y)) break;
        y = ny;
    }
    return y;
}

/* sRGB decoding (IEC 61966-2-1) of c in [0, 1]: the linear value a glTF
 * factor or vertex colour needs to match a gamma-space colour. */
static double srgb_to_linear(double c)
{
    if (c <= 0.04045) return c / 12.92;
    double x = (c + 0.055) / 1.055;
    return x * x * pow04(x);   /* x^2.4 */
}

static uint8_t unorm8(double v)
{
    if (!(v > 0.0)) return 0;
    if (v >= 1.0) return 255;
    return (uint8_t)(v * 255.0 + 0.5);
}

static float smoothstepf(float e0, float e1, float x)
{
    float t = (x - e0) / (e1 - e0);
    t = t < 0.0f ? 0.0f : (t > 1.0f ? 1.0f : t);
    return t * t * (3.0f - 2.0f * t);
}

/* ------------------------------------------------------------ grid meshes */

/* Vertex line a of the (texels + 2)-vertex grid (ur_lod.h, terrain.vert). */
static float grid_pos(int a, int texels, float extent)
{
    if (a <= 0) return 0.0f;
    if (a >= texels + 1) return extent;
    return ((float)a - 0.5f) * (extent / (float)texels);
}

static int clampi(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }

/* The renderer's vertex normal (terrain.vert): central differences of the
 * neighbouring texels, n = (-dz/dx, -dz/dy, 1), normalised; z-up. */
static void grid_normal(const float *hm, int w, int h, const float cell[2], int i, int j, double n[3])
{
    int l = i > 0 ? i - 1 : 0, r = i + 1 < w ? i + 1 : w - 1;
    int d = j > 0 ? j - 1 : 0, u = j + 1 < h ? j + 1 : h - 1;
    float dx = (float)(r - l) * cell[0], dy = (float)(u - d) * cell[1];
    if (dx < 1e-6f) dx = 1e-6f;
    if (dy < 1e-6f) dy = 1e-6f;
    size_t row = (size_t)j * (size_t)w;
    double nx = (double)((hm[row + (size_t)l] - hm[row + (size_t)r]) / dx);
    double ny = (double)((hm[(size_t)d * (size_t)w + (size_t)i] - hm[(size_t)u * (size_t)w + (size_t)i]) / dy);
    double len = sqrt(nx * nx + ny * ny + 1.0);
    n[0] = nx / len;
    n[1] = ny / len;
    n[2] = 1.0 / len;
}

typedef struct grid_mesh {
    float *pos, *nrm, *uv;
    uint8_t *col;      /* leaf layer only */
    uint32_t *idx;
    size_t nv, ni;
} grid_mesh;

static void grid_mesh_free(grid_mesh *m)
{
    free(m->pos);
    free(m->nrm);
    free(m->uv);
    free(m->col);
    free(m->idx);
    memset(m, 0, sizeof *m);
}

/* The ground (leaf == 0) or the leaf layer (leaf == 1, only the cells the
 * renderer draws leaves on, vertices renumbered in grid order). 0 or -1
 * (no memory). */
static int build_grid(const ur_scene_data *s, int leaf, grid_mesh *m)
{
    memset(m, 0, sizeof *m);
    int w = s->width, h = s->height;
    const float *hm = leaf ? s->leaf_layer_map : s->height_map;
    size_t vw = (size_t)w + 2, vh = (size_t)h + 2, nvg = vw * vh;
    size_t cells = ((size_t)w + 1) * ((size_t)h + 1);
    float cell[2] = {s->extent[0] / (float)w, s->extent[1] / (float)h};
    uint32_t *all = malloc(cells * 6 * sizeof(uint32_t));
    uint32_t *remap = leaf ? malloc(nvg * sizeof(uint32_t)) : NULL;
    if (!all || (leaf && !remap)) goto oom;
    /* triangles: every cell (ur_lod_ground with every line), or the leaf cells */
    size_t ni = 0;
    for (size_t b = 0; b + 1 < vh; b++)
        for (size_t a = 0; a + 1 < vw; a++) {
            if (leaf) {
                float mx = 0.0f;
                for (int k = 0; k < 4; k++) {
                    int i = clampi((int)a + (k & 1) - 1, 0, w - 1), j = clampi((int)b + (k >> 1) - 1, 0, h - 1);
                    float v = s->variant_map[(size_t)j * (size_t)w + (size_t)i];
                    if (v > mx) mx = v;
                }
                if (!(mx >= LEAF_MASK_MIN)) continue;
            }
            uint32_t v00 = (uint32_t)(b * vw + a), v10 = v00 + 1;
            uint32_t v01 = (uint32_t)((b + 1) * vw + a), v11 = v01 + 1;
            uint32_t *o = all + ni;
            o[0] = v00; o[1] = v10; o[2] = v11;
            o[3] = v00; o[4] = v11; o[5] = v01;
            ni += 6;
        }
    size_t nv = nvg;
    if (leaf) {
        for (size_t i = 0; i < nvg; i++) remap[i] = UINT32_MAX;
        for (size_t i = 0; i < ni; i++) remap[all[i]] = 0;
        nv = 0;
        for (size_t i = 0; i < nvg; i++)
            if (remap[i] == 0) remap[i] = (uint32_t)nv++;
        for (size_t i = 0; i < ni; i++) all[i] = remap[all[i]];
    }
    m->idx = all;
    all = NULL;
    m->ni = ni;
    m->nv = nv;
    if (nv == 0) {
        free(remap);
        return 0;
    }
    m->pos = malloc(nv * 3 * sizeof(float));
    m->nrm = malloc(nv * 3 * sizeof(float));
    m->uv = malloc(nv * 2 * sizeof(float));
    if (leaf) m->col = malloc(nv * 4);
    if (!m->pos || !m->nrm || !m->uv || (leaf && !m->col)) goto oom;
    size_t o = 0;
    for (size_t b = 0; b < vh; b++)
        for (size_t a = 0; a < vw; a++) {
            size_t gi = b * vw + a;
            if (leaf && remap[gi] == UINT32_MAX) continue;
            int i = clampi((int)a - 1, 0, w - 1), j = clampi((int)b - 1, 0, h - 1);
            float x = grid_pos((int)a, w, s->extent[0]), y = grid_pos((int)b, h, s->extent[1]);
            float z = hm[(size_t)j * (size_t)w + (size_t)i];
            double n[3];
            grid_normal(hm, w, h, cell, i, j, n);
            /* +Y up: (x, y, z) -> (x, z, -y) */
            m->pos[o * 3 + 0] = x;
            m->pos[o * 3 + 1] = z;
            m->pos[o * 3 + 2] = -y;
            m->nrm[o * 3 + 0] = (float)n[0];
            m->nrm[o * 3 + 1] = (float)n[2];
            m->nrm[o * 3 + 2] = (float)-n[1];
            if (leaf) {
                m->uv[o * 2 + 0] = LEAF_UV_SCALE * x;
                m->uv[o * 2 + 1] = LEAF_UV_SCALE * y;
                /* terrain.frag: alpha = top weight of |n|^8 * leaf mask;
                 * colour = height darkening */
                double w8[3];
                for (int c = 0; c < 3; c++) {
                    double q = n[c] * n[c];
                    q *= q;
                    w8[c] = q * q;
                }
                double top = w8[2] / (w8[0] + w8[1] + w8[2]);
                float var = s->variant_map[(size_t)j * (size_t)w + (size_t)i];
                var = var < 0.0f ? 0.0f : (var > 1.0f ? 1.0f : var);
                double alpha = top * (double)smoothstepf(LEAF_MASK_MIN, LEAF_MASK_MAX, var);
                float k = 0.3f + 2.0f * z;
                k = k < 0.0f ? 0.0f : (k > 1.0f ? 1.0f : k);
                uint8_t kl = unorm8(srgb_to_linear((double)k));
                m->col[o * 4 + 0] = kl;
                m->col[o * 4 + 1] = kl;
                m->col[o * 4 + 2] = kl;
                m->col[o * 4 + 3] = unorm8(alpha);
            } else {
                m->uv[o * 2 + 0] = x / s->extent[0];
                m->uv[o * 2 + 1] = 1.0f - y / s->extent[1];
            }
            o++;
        }
    free(remap);
    return 0;
oom:
    free(all);
    free(remap);
    grid_mesh_free(m);
    return -1;
}

static int add_grid(gltf *g, const grid_mesh *m, grid_prims *out)
{
    out->n = 0;
    size_t ntri = m->ni / 3, t0[MAX_GRID_PARTS + 1], lo[MAX_GRID_PARTS], hi[MAX_GRID_PARTS];
    int parts = 0, one = 0;
    for (size_t t = 0; t < ntri && !one; t++) {
        const uint32_t *v = m->idx + t * 3;
        uint32_t a = v[0] < v[1] ? v[0] : v[1], b = v[0] < v[1] ? v[1] : v[0];
        if (v[2] < a) a = v[2];
        if (v[2] > b) b = v[2];
        if (parts > 0 && (size_t)b - (a < lo[parts - 1] ? a : lo[parts - 1]) < 65534u &&
            (size_t)(b > hi[parts - 1] ? b : hi[parts - 1]) - (a < lo[parts - 1] ? a : lo[parts - 1]) < 65534u) {
            if (a < lo[parts - 1]) lo[parts - 1] = a;
            if (b > hi[parts - 1]) hi[parts - 1] = b;
            continue;
        }
        if (parts == MAX_GRID_PARTS) {
            one = 1;
            break;
        }
        t0[parts] = t;
        lo[parts] = a;
        hi[parts] = b;
        parts++;
    }
    t0[parts] = ntri;
    if (one || parts == 0) {   /* one primitive over every vertex */
        parts = 1;
        t0[0] = 0;
        t0[1] = ntri;
        lo[0] = 0;
        hi[0] = m->nv ? m->nv - 1 : 0;
    }
    for (int q = 0; q < parts; q++) {
        prim *p = &out->p[q];
        int nv = (int)(hi[q] - lo[q] + 1);
        size_t ni = (t0[q + 1] - t0[q]) * 3;
        uint32_t *idx = malloc((ni ? ni : 1) * sizeof *idx);
        if (!idx) return -1;
        for (size_t i = 0; i < ni; i++) idx[i] = m->idx[t0[q] * 3 + i] - (uint32_t)lo[q];
        p->position = add_accessor(g, m->pos + lo[q] * 3, nv, CT_FLOAT, "VEC3", 3, GL_ARRAY_BUFFER_T, 0, 1);
        p->normal = add_accessor(g, m->nrm + lo[q] * 3, nv, CT_FLOAT, "VEC3", 3, GL_ARRAY_BUFFER_T, 0, 0);
        p->texcoord = add_accessor(g, m->uv + lo[q] * 2, nv, CT_FLOAT, "VEC2", 2, GL_ARRAY_BUFFER_T, 0, 0);
        p->color = m->col ? add_accessor(g, m->col + lo[q] * 4, nv, CT_UBYTE, "VEC4", 4, GL_ARRAY_BUFFER_T, 1, 0) : -1;
        p->indices = add_indices(g, idx, ni, (uint32_t)nv);
        free(idx);
        if (p->position < 0 || p->normal < 0 || p->texcoord < 0 || (m->col && p->color < 0) || p->indices < 0)
            return -1;
        out->n++;
    }
    return 0;
}

/* ------------------------------------------------------------ instances */

int ur_gltf_decompose(const float m[16], float t[3], float q[4], float s[3])
{
    for (int i = 0; i < 16; i++)
        if (!isfinite(m[i])) return -1;
    double a = m[0], b = m[1], c = m[4], d = m[5];
    double sx = sqrt(a * a + b * b), sy = sqrt(c * c + d * d), sz = m[10];
    if (!(sx > 0.0 && sy > 0.0 && sz > 0.0)) return -1;
    double big = sx > sy ? sx : sy;
    if (sz > big) big = sz;
    double tol = 1e-5 * big;
    double cs = a / sx, sn = b / sx;
    /* column 1 is sy (-sin, cos, 0); columns 0 and 1 have no z, column 2 only z */
    if (fabs(c + sn * sy) > tol || fabs(d - cs * sy) > tol) return -1;
    if (fabs((double)m[2]) > tol || fabs((double)m[6]) > tol || fabs((double)m[8]) > tol ||
        fabs((double)m[9]) > tol)
        return -1;
    if (m[3] != 0.0f || m[7] != 0.0f || m[11] != 0.0f || m[15] != 1.0f) return -1;
    /* half angle without trigonometry: qw = cos(theta/2), qz = sin(theta/2) */
    double qw, qz;
    if (cs >= 0.0) {
        qw = sqrt(0.5 * (1.0 + cs));
        qz = sn / (2.0 * qw);
    } else {
        qz = sqrt(0.5 * (1.0 - cs));
        if (sn < 0.0) qz = -qz;
        qw = sn / (2.0 * qz);
    }
    double ql = sqrt(qw * qw + qz * qz);
    t[0] = m[12];
    t[1] = m[13];
    t[2] = m[14];
    q[0] = 0.0f;
    q[1] = 0.0f;
    q[2] = (float)(qz / ql);
    q[3] = (float)(qw / ql);
    s[0] = (float)sx;
    s[1] = (float)sy;
    s[2] = (float)sz;
    return 0;
}

/* ------------------------------------------------------------ the writer */

static int valid_id(const char *id)
{
    if (!strcmp(id, "default")) return 1;
    if (strlen(id) != 64) return 0;
    for (const char *p = id; *p; p++)
        if (!((*p >= '0' && *p <= '9') || (*p >= 'a' && *p <= 'f'))) return 0;
    return 1;
}

static int grid_finite(const float *v, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(v[i])) return 0;
    return 1;
}

static void put_le32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

/* Quaternion (x, y, z, w) of a rotation matrix given by its columns. */
static void quat_from_columns(const double X[3], const double Y[3], const double Z[3], double q[4])
{
    double m00 = X[0], m10 = X[1], m20 = X[2], m01 = Y[0], m11 = Y[1], m21 = Y[2], m02 = Z[0], m12 = Z[1],
           m22 = Z[2];
    double tr = m00 + m11 + m22, s;
    if (tr > 0.0) {
        s = sqrt(tr + 1.0) * 2.0;
        q[3] = 0.25 * s;
        q[0] = (m21 - m12) / s;
        q[1] = (m02 - m20) / s;
        q[2] = (m10 - m01) / s;
    } else if (m00 > m11 && m00 > m22) {
        s = sqrt(1.0 + m00 - m11 - m22) * 2.0;
        q[3] = (m21 - m12) / s;
        q[0] = 0.25 * s;
        q[1] = (m01 + m10) / s;
        q[2] = (m02 + m20) / s;
    } else if (m11 > m22) {
        s = sqrt(1.0 + m11 - m00 - m22) * 2.0;
        q[3] = (m02 - m20) / s;
        q[0] = (m01 + m10) / s;
        q[1] = 0.25 * s;
        q[2] = (m12 + m21) / s;
    } else {
        s = sqrt(1.0 + m22 - m00 - m11) * 2.0;
        q[3] = (m10 - m01) / s;
        q[0] = (m02 + m20) / s;
        q[1] = (m12 + m21) / s;
        q[2] = 0.25 * s;
    }
    double l = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int i = 0; i < 4; i++) q[i] /= l;
}

static void normalize3d(double v[3])
{
    double l = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int i = 0; i < 3; i++) v[i] /= l;
}

/* The ground texture is a JPEG (ur_jpeg_encode.h: baseline, 4:2:0, the
 * integer DCT, optimised Huffman tables, quality UR_JPEG_GROUND_QUALITY):
 * the bake is texel-level detail that no PNG encoding gets under 7.2 MB at
 * 2048 (docs/formats.md, "Binary glTF"), the JPEG is 1.2 MB at 37 dB. */
static const char *const tex_asset[3] = {"textures/leaf_bush.png", "textures/leaf_shrub.png", "textures/bark.png"};
enum { TA_LEAF_BUSH, TA_LEAF_SHRUB, TA_BARK };
static const char *const tex_slot[3] = {"leaf_bush", "leaf_shrub", "bark"};   /* their asset-pack slots */

ug_status ur_gltf_write(const ur_gltf_desc *d, uint8_t **glb, size_t *len, char *err)
{
    ug_status st = UG_OK;
    gltf g;
    memset(&g, 0, sizeof g);
    bytes js = {0};
    grid_mesh ground = {0}, leaf = {0};
    ur_mesh model[UG_KIND_COUNT];
    memset(model, 0, sizeof model);
    uint8_t *pack_png[3] = {0};   /* textures of an asset pack, PNG-encoded here */
    size_t pack_png_len[3] = {0};
    float *trs[UG_KIND_COUNT] = {0};
    uint8_t *ground_jpg = NULL;
    size_t ground_jpg_len = 0;
    if (glb) *glb = NULL;
    if (len) *len = 0;

    /* ---- inputs */
    if (!d || !glb || !len) FAIL(UG_ERR_INVALID, "gltf: no description or output");
    const ur_scene_data *s = d->scene;
    const ur_gltf_options *o = &d->opt;
    if (!s || !d->assets || !d->ground_rgba) FAIL(UG_ERR_INVALID, "gltf: scene, assets and ground texture are required");
    int tex = o->texture ? o->texture : UR_GLTF_TEXTURE_DEFAULT;
    if (tex < UR_GLTF_TEXTURE_MIN || tex > UR_GLTF_TEXTURE_MAX)
        FAIL(UG_ERR_INVALID, "gltf: texture %d outside %d..%d", tex, UR_GLTF_TEXTURE_MIN, UR_GLTF_TEXTURE_MAX);
    if (o->plain_nodes != 0 && o->plain_nodes != 1) FAIL(UG_ERR_INVALID, "gltf: plain_nodes must be 0 or 1");
    const char *map_id = o->map_id ? o->map_id : "default", *recipe_id = o->recipe_id ? o->recipe_id : "default";
    if (!valid_id(map_id) || !valid_id(recipe_id))
        FAIL(UG_ERR_INVALID, "gltf: map and recipe ids must be \"default\" or 64 lowercase hex digits");
    ur_camera cam;
    if (o->camera) cam = *o->camera;
    else ur_camera_reference(&cam, 0.0f);
    if (!ur_camera_valid(&cam)) FAIL(UG_ERR_INVALID, "gltf: invalid camera");
    const ur_assetset *pack = o->pack && !ur_pack_is_empty(ur_assetset_pack(o->pack)) ? o->pack : NULL;
    int w = s->width, h = s->height;
    if (w < 1 || h < 1 || w > UG_MAX_GRID || h > UG_MAX_GRID)
        FAIL(UG_ERR_INVALID, "gltf: grid %dx%d outside 1..%d", w, h, UG_MAX_GRID);
    if (!(s->extent[0] > 0.0f && s->extent[1] > 0.0f && isfinite(s->extent[0]) && isfinite(s->extent[1])))
        FAIL(UG_ERR_INVALID, "gltf: the extent must be positive");
    if (!s->height_map || !s->variant_map || !s->leaf_layer_map) FAIL(UG_ERR_INVALID, "gltf: scene grids missing");
    size_t cells = (size_t)w * (size_t)h;
    if (!grid_finite(s->height_map, cells) || !grid_finite(s->variant_map, cells) ||
        !grid_finite(s->leaf_layer_map, cells))
        FAIL(UG_ERR_INVALID, "gltf: a grid value is not finite");
    /* the camera as the renderer draws it: the camera rule (its UR_FIT_* bits;
     * docs/rendering.md) keeps the reference eye above this scene's ground */
    ur_camera_fit_ground(&cam, s->height_map, w, h, s->extent);
    size_t instances = 0;
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        int n = s->foliage[k].count;
        if (n < 0 || n > UG_MAX_INSTANCES || (n > 0 && !s->foliage[k].matrices))
            FAIL(UG_ERR_INVALID, "gltf: %s instance count %d outside 0..%d", ug_kind_name((ug_kind)k), n,
                 UG_MAX_INSTANCES);
        instances += (size_t)n;
    }
    /* the limit, before anything sized by the input is allocated: two grid
     * meshes (36 bytes a vertex, 24 a cell), 40 bytes of accessors or at
     * most 200 bytes of JSON an instance, the texture's raw RGB size (well
     * above its JPEG) */
    {
        size_t nv = ((size_t)w + 2) * ((size_t)h + 2), nc = ((size_t)w + 1) * ((size_t)h + 1);
        size_t est = 2 * (nv * 36 + nc * 24) + instances * (o->plain_nodes ? 200u : 40u) +
                     (size_t)tex * (size_t)tex * 3 + (1u << 20);
        if (est > UR_GLTF_MAX_BYTES)
            FAIL(UG_ERR_LIMIT, "gltf: the file would exceed %zu bytes", (size_t)UR_GLTF_MAX_BYTES);
    }

    /* ---- the ground texture first: then the BIN chunk's size is known
     * closely and its buffer is allocated once (no growth, no copies) */
    {
        char perr[UG_ERR_SIZE] = "";
        ug_status je = ur_jpeg_encode_rgbx(d->ground_rgba, tex, tex, (size_t)tex * 4, UR_JPEG_GROUND_QUALITY,
                                           &ground_jpg, &ground_jpg_len, perr);
        if (je != UG_OK) FAIL(je == UG_ERR_NOMEM ? UG_ERR_NOMEM : UG_ERR_INVALID, "gltf: ground texture: %.200s", perr);
        size_t nv = ((size_t)w + 2) * ((size_t)h + 2), nc = ((size_t)w + 1) * ((size_t)h + 1);
        size_t want = 64 * 1024 + ground_jpg_len + 2 * (nv * 36 + nc * 24) + instances * (o->plain_nodes ? 0u : 40u);
        for (int t = 0; t < 3; t++) {
            const uint8_t *png;
            size_t plen;
            ug_image im;
            /* an asset pack's texture: its decoded texels as a PNG (what the renderer samples) */
            if (pack && ur_assetset_image(pack, ur_pack_texture_index(tex_slot[t]), &im)) {
                if (ug_png_encode_rgba8(im.rgba, im.width, im.height, im.width * 4, 6, -1, &pack_png[t],
                                        &pack_png_len[t], perr) != UG_OK)
                    FAIL(UG_ERR_NOMEM, "gltf: textures.%s: %.200s", tex_slot[t], perr);
                want += pack_png_len[t] + 4;
            } else if (!ur_assets_file(d->assets, tex_asset[t], &png, &plen, NULL)) {
                want += plen + 4;
            }
        }
        for (int k = 0; k < UG_KIND_COUNT && pack; k++) {
            const ur_mesh *pm = ur_assetset_mesh(pack, ur_pack_model_index(ur_model_name(k)));
            if (pm) want += (size_t)pm->vertex_count * 32 + (size_t)pm->index_count * 4;
        }
        if (bytes_reserve(&g.bin, want)) FAIL(UG_ERR_NOMEM, "gltf: out of memory for %zu bytes", want);
    }

    /* ---- ground and leaf layer */
    if (build_grid(s, 0, &ground) || build_grid(s, 1, &leaf)) FAIL(UG_ERR_NOMEM, "gltf: out of memory for the grid");
    grid_prims pg, pl = {.n = 0};
    if (add_grid(&g, &ground, &pg)) FAIL(UG_ERR_NOMEM, "gltf: out of memory for the ground");
    int have_leaf = leaf.ni > 0;
    if (have_leaf && add_grid(&g, &leaf, &pl)) FAIL(UG_ERR_NOMEM, "gltf: out of memory for the leaf layer");
    grid_mesh_free(&ground);
    grid_mesh_free(&leaf);

    /* ---- the kinds' models, in the +Y-up frame */
    prim pk[UG_KIND_COUNT];
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        pk[k] = (prim){-1, -1, -1, -1, -1};
        if (s->foliage[k].count == 0) continue;
        char path[64], perr[UG_ERR_SIZE];
        snprintf(path, sizeof path, "models/%s.obj", ur_model_name(k));
        /* an asset pack's model as the renderer draws it, else the built-in one */
        const ur_mesh *m = pack ? ur_assetset_mesh(pack, ur_pack_model_index(ur_model_name(k))) : NULL;
        if (m) {
            snprintf(path, sizeof path, "models.%s of the asset pack", ur_model_name(k));
        } else {
            const uint8_t *obj;
            size_t obj_len;
            if (ur_assets_file(d->assets, path, &obj, &obj_len, NULL)) FAIL(UG_ERR_INVALID, "gltf: %s missing from the assets", path);
            if (ur_obj_parse((const char *)obj, obj_len, &model[k], perr, sizeof perr))
                FAIL(UG_ERR_INVALID, "gltf: %s: %.180s", path, perr);
            m = &model[k];
        }
        size_t nv = (size_t)m->vertex_count;
        float *p = malloc(nv * 8 * sizeof(float));
        if (!p) FAIL(UG_ERR_NOMEM, "gltf: out of memory for %s", path);
        float *pos = p, *nrm = p + nv * 3, *uv = p + nv * 6;
        for (size_t v = 0; v < nv; v++) {
            const float *src = m->data + v * 8;
            double n[3] = {src[3], src[5], -(double)src[4]};
            double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            if (!(l > 0.0)) {
                free(p);
                FAIL(UG_ERR_INVALID, "gltf: %s: vertex %zu has a zero normal", path, v);
            }
            pos[v * 3 + 0] = src[0];
            pos[v * 3 + 1] = src[2];
            pos[v * 3 + 2] = -src[1];
            for (int c = 0; c < 3; c++) nrm[v * 3 + (size_t)c] = (float)(n[c] / l);
            uv[v * 2 + 0] = src[6];
            uv[v * 2 + 1] = 1.0f - src[7];
        }
        pk[k].position = add_accessor(&g, pos, (int)nv, CT_FLOAT, "VEC3", 3, GL_ARRAY_BUFFER_T, 0, 1);
        pk[k].normal = add_accessor(&g, nrm, (int)nv, CT_FLOAT, "VEC3", 3, GL_ARRAY_BUFFER_T, 0, 0);
        /* the sapling's material is a flat colour: no texture coordinates */
        if (k != UG_SAPLING)
            pk[k].texcoord = add_accessor(&g, uv, (int)nv, CT_FLOAT, "VEC2", 2, GL_ARRAY_BUFFER_T, 0, 0);
        pk[k].indices = add_indices(&g, m->indices, (size_t)m->index_count, (uint32_t)nv);
        free(p);
        if (pk[k].position < 0 || pk[k].normal < 0 || (k != UG_SAPLING && pk[k].texcoord < 0) || pk[k].indices < 0)
            FAIL(UG_ERR_NOMEM, "gltf: out of memory for %s", path);
    }

    /* ---- instances: T, R, S per kind in the +Y-up frame */
    int inst_acc[UG_KIND_COUNT][3];
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        int n = s->foliage[k].count;
        inst_acc[k][0] = inst_acc[k][1] = inst_acc[k][2] = -1;
        if (n == 0) continue;
        trs[k] = malloc((size_t)n * 10 * sizeof(float));
        if (!trs[k]) FAIL(UG_ERR_NOMEM, "gltf: out of memory for %d instances", n);
        float *T = trs[k], *R = T + (size_t)n * 3, *S = T + (size_t)n * 7;
        for (int i = 0; i < n; i++) {
            float t[3], q[4], sc[3];
            if (ur_gltf_decompose(s->foliage[k].matrices + (size_t)i * 16, t, q, sc))
                FAIL(UG_ERR_INVALID, "gltf: %s instance %d is not a rotation about z times a positive scale",
                     ug_kind_name((ug_kind)k), i);
            float *tt = T + (size_t)i * 3, *rr = R + (size_t)i * 4, *ss = S + (size_t)i * 3;
            tt[0] = t[0];
            tt[1] = t[2];
            tt[2] = t[1] == 0.0f ? 0.0f : -t[1];
            rr[0] = 0.0f;
            rr[1] = q[2];
            rr[2] = 0.0f;
            rr[3] = q[3];
            ss[0] = sc[0];
            ss[1] = sc[2];
            ss[2] = sc[1];
        }
        if (!o->plain_nodes) {
            inst_acc[k][0] = add_accessor(&g, T, n, CT_FLOAT, "VEC3", 3, 0, 0, 0);
            inst_acc[k][1] = add_accessor(&g, R, n, CT_FLOAT, "VEC4", 4, 0, 0, 0);
            inst_acc[k][2] = add_accessor(&g, S, n, CT_FLOAT, "VEC3", 3, 0, 0, 0);
            if (inst_acc[k][0] < 0 || inst_acc[k][1] < 0 || inst_acc[k][2] < 0)
                FAIL(UG_ERR_NOMEM, "gltf: out of memory for the instances");
        }
    }

    /* ---- images: the ground, then the assets' textures that are used */
    int use_tex[3] = {have_leaf || s->foliage[UG_BUSH].count > 0, s->foliage[UG_SHRUB].count > 0,
                      s->foliage[UG_TREE].count > 0};
    int image_view[4], tex_index[3] = {-1, -1, -1}, nimages = 1;
    image_view[0] = add_view(&g, ground_jpg, ground_jpg_len, 0);
    if (image_view[0] < 0) FAIL(UG_ERR_NOMEM, "gltf: out of memory for the ground texture");
    free(ground_jpg);
    ground_jpg = NULL;
    for (int t = 0; t < 3; t++) {
        if (!use_tex[t]) continue;
        const uint8_t *png = pack_png[t];
        size_t plen = pack_png_len[t];
        if (!png && ur_assets_file(d->assets, tex_asset[t], &png, &plen, NULL))
            FAIL(UG_ERR_INVALID, "gltf: %s missing from the assets", tex_asset[t]);
        image_view[nimages] = add_view(&g, png, plen, 0);
        if (image_view[nimages] < 0) FAIL(UG_ERR_NOMEM, "gltf: out of memory for %s", tex_asset[t]);
        tex_index[t] = nimages++;
    }
    if (g.bin.oom) FAIL(UG_ERR_NOMEM, "gltf: out of memory");

    /* ---- JSON */
    /* extras: what the file is */
    bytes ex = {0};
    text(&ex, "{\"format\":\"%s\",\"seed\":%u,\"map\":\"%s\",\"recipe\":\"%s\",", UR_GLTF_FORMAT,
         (unsigned)d->seed, map_id, recipe_id);
    if (pack) text(&ex, "\"assets\":\"%s\",", ur_assetset_id(pack));
    text(&ex, "\"extent\":");
    text_floats(&ex, s->extent, 2);
    text(&ex, ",\"grid\":[%d,%d],\"texture\":%d,\"instancing\":%d}", w, h, tex, o->plain_nodes ? 0 : 1);
    bytes_put(&ex, "", 1);
    if (ex.oom) {
        free(ex.p);
        FAIL(UG_ERR_NOMEM, "gltf: out of memory");
    }
    text(&js, "{\"asset\":{\"version\":\"2.0\",\"generator\":\"%s\",\"extras\":%s}", UG_GENERATOR_VERSION,
         (const char *)ex.p);
    if (!o->plain_nodes)
        text(&js, ",\"extensionsUsed\":[\"EXT_mesh_gpu_instancing\"],"
                  "\"extensionsRequired\":[\"EXT_mesh_gpu_instancing\"]");

    /* meshes and materials, one each: ground, leaf layer, the present kinds */
    int mesh_of_kind[UG_KIND_COUNT], nmeshes = 0;
    int mesh_leaf = -1;
    nmeshes = 1;
    if (have_leaf) mesh_leaf = nmeshes++;
    for (int k = 0; k < UG_KIND_COUNT; k++) mesh_of_kind[k] = s->foliage[k].count > 0 ? nmeshes++ : -1;

    /* nodes: ground, leaf_layer, the present kinds, camera (the scene's
     * nodes), then (plain) the instances; absent things have no node */
    int top_nodes = nmeshes + 1;
    text(&js, ",\"scene\":0,\"scenes\":[{\"name\":\"understory\",\"nodes\":[");
    for (int i = 0; i < top_nodes; i++) text(&js, i ? ",%d" : "%d", i);
    text(&js, "],\"extras\":%s}]", (const char *)ex.p);
    free(ex.p);

    text(&js, ",\"nodes\":[{\"name\":\"ground\",\"mesh\":0}");
    if (have_leaf) text(&js, ",{\"name\":\"leaf_layer\",\"mesh\":%d}", mesh_leaf);
    int next_instance = top_nodes;
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        const char *name = ug_kind_name((ug_kind)k);
        int n = s->foliage[k].count;
        if (n == 0) continue;
        if (!o->plain_nodes) {
            text(&js,
                 ",{\"name\":\"%s\",\"mesh\":%d,\"extensions\":{\"EXT_mesh_gpu_instancing\":{\"attributes\":"
                 "{\"TRANSLATION\":%d,\"ROTATION\":%d,\"SCALE\":%d}}}}",
                 name, mesh_of_kind[k], inst_acc[k][0], inst_acc[k][1], inst_acc[k][2]);
        } else {
            text(&js, ",{\"name\":\"%s\",\"children\":[", name);
            for (int i = 0; i < n; i++) text(&js, i ? ",%d" : "%d", next_instance + i);
            text(&js, "]}");
            next_instance += n;
        }
    }
    {
        const ur_camera *c = &cam;
        /* +Y up: (x, y, z) -> (x, z, -y) */
        double eye[3] = {c->eye[0], c->eye[2], -(double)c->eye[1]};
        double tgt[3] = {c->target[0], c->target[2], -(double)c->target[1]};
        double up[3] = {c->up[0], c->up[2], -(double)c->up[1]};
        double f[3] = {tgt[0] - eye[0], tgt[1] - eye[1], tgt[2] - eye[2]};
        normalize3d(f);
        double r[3] = {f[1] * up[2] - f[2] * up[1], f[2] * up[0] - f[0] * up[2], f[0] * up[1] - f[1] * up[0]};
        normalize3d(r);
        double u[3] = {r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]};
        double back[3] = {-f[0], -f[1], -f[2]};
        double q[4];
        quat_from_columns(r, u, back, q);   /* glTF cameras look down their -Z, +Y up */
        float ft[3] = {(float)eye[0], (float)eye[1], (float)eye[2]};
        float fq[4] = {(float)q[0], (float)q[1], (float)q[2], (float)q[3]};
        text(&js, ",{\"name\":\"camera\",\"camera\":0,\"translation\":");
        text_floats(&js, ft, 3);
        text(&js, ",\"rotation\":");
        text_floats(&js, fq, 4);
        text(&js, "}");
    }
    if (o->plain_nodes)
        for (int k = 0; k < UG_KIND_COUNT; k++) {
            int n = s->foliage[k].count;
            if (n == 0) continue;
            const float *T = trs[k], *R = T + (size_t)n * 3, *S = T + (size_t)n * 7;
            for (int i = 0; i < n; i++) {
                text(&js, ",{\"mesh\":%d,\"translation\":", mesh_of_kind[k]);
                text_floats(&js, T + (size_t)i * 3, 3);
                text(&js, ",\"rotation\":");
                text_floats(&js, R + (size_t)i * 4, 4);
                text(&js, ",\"scale\":");
                text_floats(&js, S + (size_t)i * 3, 3);
                text(&js, "}");
            }
        }
    text(&js, "]");

    {
        const ur_camera *c = &cam;
        float yfov = (float)((double)c->fov_y_deg * (3.14159265358979323846 / 180.0));
        text(&js, ",\"cameras\":[{\"name\":\"camera\",\"type\":\"perspective\",\"perspective\":{\"yfov\":");
        text_float(&js, yfov);
        text(&js, ",\"znear\":");
        text_float(&js, c->near_z);
        text(&js, ",\"zfar\":");
        text_float(&js, c->far_z);
        text(&js, "}}]");
    }

    /* meshes */
    text(&js, ",\"meshes\":[");
    const prim *mp[2 + UG_KIND_COUNT];
    int mparts[2 + UG_KIND_COUNT];
    const char *mname[2 + UG_KIND_COUNT];
    int nm = 0;
    mp[nm] = pg.p;
    mparts[nm] = pg.n;
    mname[nm++] = "ground";
    if (have_leaf) {
        mp[nm] = pl.p;
        mparts[nm] = pl.n;
        mname[nm++] = "leaf_layer";
    }
    for (int k = 0; k < UG_KIND_COUNT; k++)
        if (mesh_of_kind[k] >= 0) {
            mp[nm] = &pk[k];
            mparts[nm] = 1;
            mname[nm++] = ug_kind_name((ug_kind)k);
        }
    for (int i = 0; i < nm; i++) {
        text(&js, "%s{\"name\":\"%s\",\"primitives\":[", i ? "," : "", mname[i]);
        for (int q = 0; q < mparts[i]; q++) {
            const prim *pp = &mp[i][q];
            text(&js, "%s{\"attributes\":{\"POSITION\":%d,\"NORMAL\":%d", q ? "," : "", pp->position, pp->normal);
            if (pp->texcoord >= 0) text(&js, ",\"TEXCOORD_0\":%d", pp->texcoord);
            if (pp->color >= 0) text(&js, ",\"COLOR_0\":%d", pp->color);
            text(&js, "},\"indices\":%d,\"material\":%d,\"mode\":4}", pp->indices, i);
        }
        text(&js, "]}");
    }
    text(&js, "]");

    /* materials, in the meshes' order */
    text(&js, ",\"materials\":[");
    for (int i = 0; i < nm; i++) {
        const char *n = mname[i];
        text(&js, "%s{\"name\":\"%s\",\"pbrMetallicRoughness\":{", i ? "," : "", n);
        int t = -1, mask = 0, two = 0;
        float cut = 0.0f;
        if (!strcmp(n, "ground")) t = 0;
        else if (!strcmp(n, "leaf_layer")) t = tex_index[TA_LEAF_BUSH], mask = two = 1, cut = LEAF_LAYER_CUT;
        else if (!strcmp(n, "bush")) t = tex_index[TA_LEAF_BUSH], mask = two = 1, cut = FOLIAGE_CUT;
        else if (!strcmp(n, "shrub")) t = tex_index[TA_LEAF_SHRUB], mask = two = 1, cut = FOLIAGE_CUT;
        else if (!strcmp(n, "tree")) t = tex_index[TA_BARK];
        if (t >= 0) {
            text(&js, "\"baseColorTexture\":{\"index\":%d},", t);
        } else {
            /* the sapling's flat colour (92, 63, 83) / 255 (assets/constants.json),
             * decoded from sRGB */
            float c[4] = {(float)srgb_to_linear(UC_MATERIAL_SAPLING_R8 / 255.0),
                          (float)srgb_to_linear(UC_MATERIAL_SAPLING_G8 / 255.0),
                          (float)srgb_to_linear(UC_MATERIAL_SAPLING_B8 / 255.0), 1.0f};
            text(&js, "\"baseColorFactor\":");
            text_floats(&js, c, 4);
            text(&js, ",");
        }
        text(&js, "\"metallicFactor\":0,\"roughnessFactor\":1}");
        if (mask) {
            text(&js, ",\"alphaMode\":\"MASK\",\"alphaCutoff\":");
            text_float(&js, cut);
        }
        if (two) text(&js, ",\"doubleSided\":true");
        text(&js, "}");
    }
    text(&js, "]");

    /* textures, samplers (0: the ground, clamped; 1: tiled, mirrored), images */
    text(&js, ",\"textures\":[{\"sampler\":0,\"source\":0}");
    for (int i = 1; i < nimages; i++) text(&js, ",{\"sampler\":1,\"source\":%d}", i);
    text(&js, "],\"samplers\":[{\"magFilter\":%d,\"minFilter\":%d,\"wrapS\":%d,\"wrapT\":%d}", FILTER_LINEAR,
         FILTER_LINEAR_MIPMAP_LINEAR, WRAP_CLAMP, WRAP_CLAMP);
    if (nimages > 1)
        text(&js, ",{\"magFilter\":%d,\"minFilter\":%d,\"wrapS\":%d,\"wrapT\":%d}", FILTER_LINEAR,
             FILTER_LINEAR_MIPMAP_LINEAR, WRAP_MIRROR, WRAP_MIRROR);
    text(&js, "],\"images\":[");
    static const char *const image_name[3] = {"leaf_bush", "leaf_shrub", "bark"};
    text(&js, "{\"name\":\"ground\",\"mimeType\":\"image/jpeg\",\"bufferView\":%d}", image_view[0]);
    for (int t = 0; t < 3; t++)
        if (tex_index[t] >= 0)
            text(&js, ",{\"name\":\"%s\",\"mimeType\":\"image/png\",\"bufferView\":%d}", image_name[t],
                 image_view[tex_index[t]]);
    text(&js, "]");

    /* accessors, bufferViews, the buffer */
    text(&js, ",\"accessors\":[");
    for (int i = 0; i < g.nacc; i++) {
        const accessor *a = &g.acc[i];
        text(&js, "%s{\"bufferView\":%d,\"componentType\":%d,%s\"count\":%d,\"type\":\"%s\"", i ? "," : "", a->view,
             a->ctype, a->normalized ? "\"normalized\":true," : "", a->count, a->type);
        if (a->minmax) {
            text(&js, ",\"min\":");
            text_floats(&js, a->min, 3);
            text(&js, ",\"max\":");
            text_floats(&js, a->max, 3);
        }
        text(&js, "}");
    }
    text(&js, "],\"bufferViews\":[");
    for (int i = 0; i < g.nviews; i++) {
        const view *v = &g.views[i];
        text(&js, "%s{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu", i ? "," : "", v->off, v->len);
        if (v->target) text(&js, ",\"target\":%d", v->target);
        text(&js, "}");
    }
    size_t bin_len = (g.bin.n + 3) & ~(size_t)3;
    text(&js, "],\"buffers\":[{\"byteLength\":%zu}]}", bin_len);
    if (js.oom || g.bin.oom) FAIL(UG_ERR_NOMEM, "gltf: out of memory");

    /* ---- GLB */
    {
        size_t json_len = (js.n + 3) & ~(size_t)3;
        size_t total = 12 + 8 + json_len + 8 + bin_len;
        if (total > UR_GLTF_MAX_BYTES)
            FAIL(UG_ERR_LIMIT, "gltf: the file would be %zu bytes, over %zu", total, (size_t)UR_GLTF_MAX_BYTES);
        /* in place: the BIN chunk's buffer grows to the file and its
         * contents move up behind the header and the JSON chunk */
        if (bytes_reserve(&g.bin, total - g.bin.n)) FAIL(UG_ERR_NOMEM, "gltf: out of memory for %zu bytes", total);
        uint8_t *out = g.bin.p;
        size_t bin_at = 20 + json_len + 8;
        memmove(out + bin_at, out, g.bin.n);
        memset(out + bin_at + g.bin.n, 0, bin_len - g.bin.n);
        put_le32(out, 0x46546C67u);   /* "glTF" */
        put_le32(out + 4, 2);
        put_le32(out + 8, (uint32_t)total);
        put_le32(out + 12, (uint32_t)json_len);
        put_le32(out + 16, 0x4E4F534Au);   /* "JSON" */
        memcpy(out + 20, js.p, js.n);
        memset(out + 20 + js.n, ' ', json_len - js.n);
        put_le32(out + 20 + json_len, (uint32_t)bin_len);
        put_le32(out + 24 + json_len, 0x004E4942u);   /* "BIN\0" */
        g.bin.p = NULL;   /* now the caller's */
        *glb = out;
        *len = total;
    }
done:
    free(js.p);
    free(g.bin.p);
    free(ground_jpg);
    for (int t = 0; t < 3; t++) free(pack_png[t]);
    grid_mesh_free(&ground);
    grid_mesh_free(&leaf);
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        ur_mesh_free(&model[k]);
        free(trs[k]);
    }
    return st;
}
