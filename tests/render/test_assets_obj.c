/* test_assets_obj.c - the OBJ parser on models as Blender exports them
 * (render/ur_models.h): quads and n-gons triangulated (fans for convex,
 * ear clipping for concave, windings kept), o/g/s/usemtl/mtllib/l lines
 * tolerated, v//vn, v/vt and bare v corners, negative indices, degenerate
 * triangles dropped and counted, the limits and errors (naming the line),
 * and ur_mesh_orient's Y-up to Z-up turn and scale. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "ur_models.h"

static int parse(const char *text, ur_mesh *m, ur_obj_info *info, char *err)
{
    return ur_obj_parse_ex(text, strlen(text), m, info, err, 256);
}

static const float *pos(const ur_mesh *m, int corner)
{
    return m->data + (size_t)m->indices[corner] * 8;
}

/* z of the cross product of triangle t (its winding seen from +z). */
static float winding_z(const ur_mesh *m, int t)
{
    const float *a = pos(m, t * 3), *b = pos(m, t * 3 + 1), *c = pos(m, t * 3 + 2);
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

/* Sum of the triangles' areas in the xy plane (|cross| / 2). */
static float area_xy(const ur_mesh *m)
{
    float s = 0.0f;
    for (int t = 0; t < m->index_count / 3; t++) s += fabsf(winding_z(m, t)) * 0.5f;
    return s;
}

/* A Blender 4 export of a unit quad and a pentagon, with the statements the
 * exporter writes around the geometry. */
static const char *blender =
    "# Blender 4.0.2\n"
    "# www.blender.org\n"
    "mtllib sapling.mtl\n"
    "o Plane\n"
    "v -1.000000 0.000000 1.000000\n"
    "v 1.000000 0.000000 1.000000\n"
    "v -1.000000 0.000000 -1.000000\n"
    "v 1.000000 0.000000 -1.000000\n"
    "vn -0.0000 1.0000 -0.0000\n"
    "vt 0.000000 0.000000\n"
    "vt 1.000000 0.000000\n"
    "vt 1.000000 1.000000\n"
    "vt 0.000000 1.000000\n"
    "s 0\n"
    "usemtl Material.001\n"
    "f 1/1/1 2/2/1 4/3/1 3/4/1\n"
    "o Pentagon\n"
    "g leaves\n"
    "v 0 0 0\r\n"
    "v 1 0 0\r\n"
    "v 1.3 1 0\r\n"
    "v 0.5 1.6 0\r\n"
    "v -0.3 1 0\r\n"
    "vn 0 0 1\n"
    "s 1\n"
    "usemtl Bark\n"
    "f -5//-1 -4//-1 -3//-1 -2//-1 -1//-1\n"
    "l 1 2\n";

static void test_blender_export(void)
{
    ur_mesh m;
    ur_obj_info info;
    char err[256] = "";
    CHECK_MSG(parse(blender, &m, &info, err) == 0, "%s", err);
    CHECK(info.positions == 9 && info.texcoords == 4 && info.normals == 2 && info.faces == 2);
    CHECK_MSG(info.triangles == 2 + 3 && m.index_count == 15, "%d triangles", info.triangles);
    CHECK(info.ignored == 9 && info.degenerate == 0 && info.concave == 0);
    CHECK(info.missing_texcoords == 9 && info.flat_normals == 0);   /* per corner of a triangle */
    CHECK(m.vertex_count == 4 + 5);
    /* the quad: a fan from its first corner keeps its winding (normal +y:
     * seen from +y it is counter-clockwise) */
    for (int t = 0; t < 2; t++) {
        const float *a = pos(&m, t * 3), *b = pos(&m, t * 3 + 1), *c = pos(&m, t * 3 + 2);
        float ny = (b[2] - a[2]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[2] - a[2]);
        CHECK_MSG(ny > 0.0f, "quad triangle %d faces %g", t, (double)ny);
    }
    /* the pentagon (negative indices): area kept, counter-clockwise */
    float s = 0.0f;
    for (int t = 2; t < 5; t++) {
        CHECK(winding_z(&m, t) > 0.0f);
        s += winding_z(&m, t) * 0.5f;
    }
    CHECK_NEAR(s, 1.78, 1e-5);   /* the shoelace formula */
    /* texcoords and normals follow their corners */
    for (int c = 0; c < 6; c++) CHECK(m.data[(size_t)m.indices[c] * 8 + 4] == 1.0f);
    ur_mesh_free(&m);
}

/* An L-shaped hexagon (concave at (1, 1)): ear clipping covers exactly its
 * area (3 unit squares) with 4 triangles, all counter-clockwise; a fan from
 * the first corner would not. */
static void test_concave(void)
{
    const char *l = "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\nf 1 2 3 4 5 6\n";
    ur_mesh m;
    ur_obj_info info;
    char err[256] = "";
    CHECK_MSG(parse(l, &m, &info, err) == 0, "%s", err);
    CHECK(info.concave == 1 && m.index_count == 12);
    CHECK_NEAR(area_xy(&m), 3.0, 1e-5);
    for (int t = 0; t < 4; t++) CHECK(winding_z(&m, t) > 0.0f);
    /* no normals in the file: the face normal (+z here), shared within the face */
    CHECK(info.flat_normals == 12 && m.vertex_count == 6);
    for (int v = 0; v < m.vertex_count; v++) CHECK(m.data[v * 8 + 5] == 1.0f);
    ur_mesh_free(&m);
    /* the same outline clockwise: triangles clockwise too, normal -z */
    const char *cw = "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\nf 6 5 4 3 2 1\n";
    CHECK(parse(cw, &m, &info, err) == 0 && info.concave == 1);
    CHECK_NEAR(area_xy(&m), 3.0, 1e-5);
    for (int t = 0; t < 4; t++) CHECK(winding_z(&m, t) < 0.0f);
    CHECK(m.data[5] == -1.0f);
    ur_mesh_free(&m);
    /* a convex octagon in the xz plane: a fan of 6 */
    char oct[1024];
    int o = 0;
    static const float c8[8][2] = {{1, 0}, {0.7f, 0.7f}, {0, 1}, {-0.7f, 0.7f}, {-1, 0}, {-0.7f, -0.7f}, {0, -1}, {0.7f, -0.7f}};
    for (int i = 0; i < 8; i++) o += snprintf(oct + o, sizeof oct - (size_t)o, "v %g 0 %g\n", (double)c8[i][0], (double)c8[i][1]);
    o += snprintf(oct + o, sizeof oct - (size_t)o, "vt 0.5 0.5\nf 1/1 2/1 3/1 4/1 5/1 6/1 7/1 8/1\n");
    CHECK(parse(oct, &m, &info, err) == 0 && info.concave == 0 && m.index_count == 18);
    ur_mesh_free(&m);
}

static void test_degenerate_dropped(void)
{
    /* a quad with a repeated corner (one zero-area triangle), a sliver,
     * a triangle on one line, and one good triangle */
    const char *t = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 2 0 0\nv 1 1e-9 0\n"
                    "f 1 2 2 3\n"
                    "f 1 4 5\n"
                    "f 1 2 4\n"
                    "f 1 2 3\n";
    ur_mesh m;
    ur_obj_info info;
    char err[256] = "";
    CHECK_MSG(parse(t, &m, &info, err) == 0, "%s", err);
    CHECK_MSG(info.degenerate == 3 && info.triangles == 2 && m.index_count == 6, "%d degenerate, %d kept",
              info.degenerate, info.triangles);
    /* only kept triangles make vertices: 3 corners in each of the two faces
     * (no vn: each face has its own flat normal, so no sharing) */
    CHECK(m.vertex_count == 6);
    ur_mesh_free(&m);
    /* nothing left: an error that says why */
    CHECK(parse("v 0 0 0\nv 1 1 1\nv 2 2 2\nf 1 2 3\n", &m, &info, err) == -1);
    CHECK_MSG(strstr(err, "no triangles") && strstr(err, "degenerate"), "%s", err);
    CHECK(m.data == NULL && m.indices == NULL && m.vertex_count == 0);
}

static void test_errors(void)
{
    static const struct { const char *text, *want; } bad[] = {
        {"v 0 0 0\nv 1 0 0\nf 1 2 3\n", "line 3: v index 3 out of range"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", "line 4: v index -4 out of range"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "index 0"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n", "vt index 1 out of range"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2//1 3//1\n", "vn index 1 out of range"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 1234567890\n", "too long"},
        {"v 0 0 0\nv 1 0 0\nf 1 2\n", "at least 3 corners"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/ 2 3\n", "malformed"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1/ 2 3\n", "malformed"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3x\n", "malformed"},
        {"v 0 0\n", "line 1: v needs 3 numbers"},
        {"v 0 0 nan\n", "out of range"},
        {"v 0 0 inf\n", "out of range"},
        {"v 0 0 1e7\n", "out of range"},
        {"v 0 0 1.0.0\n", "malformed number"},
        {"v 1 2 3 4 5 6 7 8\n", "at most 7"},
        {"vn 0 0\n", "vn needs 3"},
        {"vt\n", "vt needs 1"},
        {"# ok\nvp 0.5 0.5\n", "line 2: unsupported statement \"vp\""},
        {"curv 0 1 2\n", "unsupported statement"},
        {"v 0 0 0\n\0v 1 1 1\n", "NUL"},
        {"", "no triangles"},
        {"# only a comment\n", "no triangles"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        ur_mesh m;
        char err[256] = "";
        size_t len = strlen(bad[i].text);
        if (strstr(bad[i].want, "NUL")) len = 17;
        int rc = ur_obj_parse_ex(bad[i].text, len, &m, NULL, err, sizeof err);
        CHECK_MSG(rc == -1 && strstr(err, bad[i].want), "case %zu: rc %d, \"%s\" (want \"%s\")", i, rc, err,
                  bad[i].want);
        CHECK(m.data == NULL && m.index_count == 0);
    }
}

static void test_limits(void)
{
    ur_mesh m;
    char err[256] = "";
    /* a line of UR_OBJ_MAX_LINE bytes */
    char *line = malloc(UR_OBJ_MAX_LINE + 16);
    memset(line, ' ', UR_OBJ_MAX_LINE + 8);
    memcpy(line, "# ", 2);
    line[UR_OBJ_MAX_LINE] = '\n';
    line[UR_OBJ_MAX_LINE + 1] = 0;
    CHECK(ur_obj_parse(line, strlen(line), &m, err, sizeof err) == -1 && strstr(err, "longer than 4095"));
    free(line);
    /* more corners than UR_OBJ_MAX_FACE_CORNERS */
    size_t cap = 300 * 32;
    char *t = malloc(cap);
    size_t o = 0;
    for (int i = 0; i < 300; i++) o += (size_t)snprintf(t + o, cap - o, "v %d %d 0\n", i % 7, i / 7);
    o += (size_t)snprintf(t + o, cap - o, "f");
    for (int i = 0; i < 257 && o + 8 < cap; i++) o += (size_t)snprintf(t + o, cap - o, " %d", i + 1);
    CHECK(ur_obj_parse(t, o, &m, err, sizeof err) == -1 && strstr(err, "more than 256 corners"));
    free(t);
    /* a concave polygon over UR_OBJ_MAX_EAR_CORNERS: refused with advice */
    cap = 80 * 40;
    t = malloc(cap);
    o = 0;
    for (int i = 0; i < 70; i++)   /* a comb: zig-zag top edge */
        o += (size_t)snprintf(t + o, cap - o, "v %d %d 0\n", i, i % 2 ? 5 : 3);
    o += (size_t)snprintf(t + o, cap - o, "v 69 0 0\nv 0 0 0\nf");
    for (int i = 71; i >= 0; i--) o += (size_t)snprintf(t + o, cap - o, " %d", i + 1);
    CHECK_MSG(ur_obj_parse(t, o, &m, err, sizeof err) == -1 && strstr(err, "concave polygon of 72"), "%s", err);
    free(t);
    /* the file size */
    CHECK(ur_obj_parse("v", (size_t)UR_OBJ_MAX_BYTES + 1, &m, err, sizeof err) == -1 && strstr(err, "limit"));
}

static void test_orient_scale(void)
{
    /* a 1 x 2 x 3 box corner set, Y-up: height 2 along y */
    const char *y = "v 0 0 0\nv 1 0 0\nv 1 2 0\nvn 0 1 0\nf 1//1 2//1 3//1\n";
    ur_mesh m;
    char err[256] = "";
    CHECK(ur_obj_parse(y, strlen(y), &m, err, sizeof err) == 0);
    ur_mesh_orient(&m, 1, 0.5f);
    float lo[3], hi[3];
    ur_mesh_bounds(&m, lo, hi);
    CHECK(lo[0] == 0.0f && hi[0] == 0.5f && lo[2] == 0.0f && hi[2] == 1.0f && lo[1] == 0.0f && hi[1] == 0.0f);
    /* normal +y (up in Y-up) becomes +z; winding seen from the new +y side
     * (the old -z side) is unchanged: a rotation */
    for (int v = 0; v < m.vertex_count; v++) {
        CHECK(m.data[v * 8 + 3] == 0.0f && m.data[v * 8 + 5] == 1.0f);
        CHECK(m.data[v * 8 + 4] == 0.0f || m.data[v * 8 + 4] == -0.0f);
    }
    ur_mesh_free(&m);
    /* (x, y, z) -> (x, -z, y) */
    const char *p = "v 1 2 3\nv 2 2 3\nv 1 3 4\nf 1 2 3\n";
    CHECK(ur_obj_parse(p, strlen(p), &m, err, sizeof err) == 0);
    ur_mesh_orient(&m, 1, 2.0f);
    CHECK(m.data[0] == 2.0f && m.data[1] == -6.0f && m.data[2] == 4.0f);
    ur_mesh_free(&m);
    ur_mesh_bounds(NULL, lo, hi);
    CHECK(lo[0] == 0.0f && hi[2] == 0.0f);
}

/* The built-in models parse to exactly what they always did: the files'
 * own triangles in order (test_render_assets checks counts and sizes). */
static void test_builtin_unchanged(void)
{
    static const int tris[4] = {27, 6, 6, 24};
    for (int k = 0; k < 4; k++) {
        size_t len;
        char *obj = ur_model_obj(k, &len);
        ur_mesh m;
        ur_obj_info info;
        char err[256];
        CHECK(obj && ur_obj_parse_ex(obj, len, &m, &info, err, sizeof err) == 0);
        CHECK(info.triangles == tris[k] && info.degenerate == 0 && info.concave == 0 && info.flat_normals == 0);
        ur_mesh_free(&m);
        free(obj);
    }
}

int main(void)
{
    RUN(test_blender_export);
    RUN(test_concave);
    RUN(test_degenerate_dropped);
    RUN(test_errors);
    RUN(test_limits);
    RUN(test_orient_scale);
    RUN(test_builtin_unchanged);
    return REPORT();
}
