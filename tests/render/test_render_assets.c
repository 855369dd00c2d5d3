/* test_render_assets.c - the renderer's assets: every file present, PNGs
 * decode at the documented size, models parse with the documented triangle
 * counts and sizes, shaders are GLSL ES 3.00, generated textures are
 * deterministic (golden digests), --textures overrides by name, fetch mode. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "check.h"
#include "ug.h"
#include "ur_assets.h"
#include "ur_assets_priv.h"
#include "ur_models.h"
#include "ur_texgen.h"

static const char *const expected[] = {
    "textures/moss.png", "textures/soil.png", "textures/rock.png", "textures/bark.png",
    "textures/leaf_bush.png", "textures/leaf_shrub.png", "models/sapling.obj", "models/bush.obj",
    "models/shrub.obj", "models/tree.obj", "shaders/terrain.vert", "shaders/terrain.frag",
    "shaders/foliage.vert", "shaders/foliage.frag",
};
#define NEXPECTED (sizeof expected / sizeof expected[0])

static ur_assets *assets;

static void test_all_files_present(void)
{
    CHECK(ur_assets_count(assets) == NEXPECTED);
    for (size_t i = 0; i < NEXPECTED; i++) {
        const uint8_t *d = NULL;
        size_t len = 0;
        const char *ct = NULL;
        CHECK_MSG(ur_assets_file(assets, expected[i], &d, &len, &ct) == 0, "%s", expected[i]);
        CHECK_MSG(d && len > 0 && ct, "%s", expected[i]);
        int listed = 0;
        for (size_t j = 0; j < ur_assets_count(assets); j++)
            if (!strcmp(ur_assets_path(assets, j), expected[i])) listed = 1;
        CHECK_MSG(listed, "%s not listed", expected[i]);
    }
    CHECK(ur_assets_file(assets, "textures/nope.png", NULL, NULL, NULL) == -1);
    CHECK(ur_assets_file(assets, "../textures/moss.png", NULL, NULL, NULL) == -1);
    CHECK(ur_assets_path(assets, NEXPECTED) == NULL);
}

static void test_pngs_decode(void)
{
    for (int i = 0; i < 6; i++) {
        const uint8_t *d;
        size_t len;
        const char *ct;
        CHECK(ur_assets_file(assets, expected[i], &d, &len, &ct) == 0);
        CHECK_STR(ct, "image/png");
        ug_image img = {0};
        char err[UG_ERR_SIZE];
        CHECK_MSG(ug_png_decode(d, len, &img, err) == UG_OK, "%s: %s", expected[i], err);
        CHECK(img.width == 512 && img.height == 512);
        /* the decoded file equals the pixels the renderer uploads */
        const ur_texture *t = ur_assets_texture(assets, ur_texgen_name(i));
        CHECK(t && t->width == img.width && t->height == img.height);
        if (t && img.rgba) CHECK(memcmp(t->rgba, img.rgba, (size_t)img.width * (size_t)img.height * 4) == 0);
        /* alpha: opaque ground/bark textures, masked leaves with both states */
        size_t n = (size_t)img.width * (size_t)img.height, transparent = 0, opaque = 0;
        for (size_t p = 0; p < n; p++) {
            if (img.rgba[p * 4 + 3] == 0) transparent++;
            if (img.rgba[p * 4 + 3] == 255) opaque++;
        }
        if (i < 4) CHECK_MSG(opaque == n, "%s should be opaque", expected[i]);
        else CHECK_MSG(transparent > n / 10 && opaque > n / 20, "%s should have an alpha mask", expected[i]);
        ug_image_free(&img);
    }
}

static void test_models(void)
{
    static const struct { const char *path; int tris; float zmax, zmin, xy; } m[] = {
        {"models/sapling.obj", 27, 0.7f, 0.0f, 0.19f},
        {"models/bush.obj", 6, 0.09f, 0.0f, 0.16f},
        {"models/shrub.obj", 6, 0.2f, 0.0f, 0.15f},
        {"models/tree.obj", 24, 6.7f, -0.4f, 0.36f},
    };
    for (int k = 0; k < 4; k++) {
        const uint8_t *d;
        size_t len;
        const char *ct;
        CHECK(ur_assets_file(assets, m[k].path, &d, &len, &ct) == 0);
        CHECK_STR(ct, "model/obj");
        ur_mesh mesh;
        char err[256];
        CHECK_MSG(ur_obj_parse((const char *)d, len, &mesh, err, sizeof err) == 0, "%s: %s", m[k].path, err);
        CHECK_MSG(mesh.index_count == m[k].tris * 3, "%s: %d indices", m[k].path, mesh.index_count);
        CHECK(mesh.vertex_count > 0 && mesh.vertex_count <= mesh.index_count);
        for (int q = 0; q < mesh.index_count; q++) CHECK(mesh.indices[q] < (uint32_t)mesh.vertex_count);
        float zmax = -1e9f, zmin = 1e9f, xy = 0.0f;
        for (int v = 0; v < mesh.vertex_count; v++) {
            const float *p = mesh.data + v * 8;
            if (p[2] > zmax) zmax = p[2];
            if (p[2] < zmin) zmin = p[2];
            if (fabsf(p[0]) > xy) xy = fabsf(p[0]);
            if (fabsf(p[1]) > xy) xy = fabsf(p[1]);
            float nl = p[3] * p[3] + p[4] * p[4] + p[5] * p[5];
            CHECK_NEAR(nl, 1.0, 1e-3);
        }
        CHECK_NEAR(zmax, m[k].zmax, 0.01);
        CHECK_NEAR(zmin, m[k].zmin, 0.01);
        CHECK_MSG(xy <= m[k].xy + 0.01f && xy >= m[k].xy * 0.5f, "%s: half width %g", m[k].path, (double)xy);
        ur_mesh_free(&mesh);
    }
    /* polygons are triangulated (more in test_assets_obj.c); the parser
     * refuses what it does not know */
    ur_mesh bad;
    char err[256];
    const char *quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1 4/1/1\n";
    CHECK(ur_obj_parse(quad, strlen(quad), &bad, err, sizeof err) == 0 && bad.index_count == 6);
    ur_mesh_free(&bad);
    const char *curve = "v 0 0 0\nvp 0.5\n";
    CHECK(ur_obj_parse(curve, strlen(curve), &bad, err, sizeof err) == -1 && strstr(err, "line 2"));
    const char *oob = "v 0 0 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 1/1/1\n";
    CHECK(ur_obj_parse(oob, strlen(oob), &bad, err, sizeof err) == -1);
    CHECK(ur_obj_parse("", 0, &bad, err, sizeof err) == -1);
}

/* The far level of detail draws the sapling's first UR_SAPLING_STEM_TRIANGLES
 * triangles: they must be the whole stem (within its 7.5 mm radius of the
 * bent centre line, from the foot to the 0.7 m tip) and no twig, and every
 * later triangle a twig or a leaf (some vertex off the centre line by more
 * than the stem radius). */
static void stem_centre(float z, float c[2])
{
    static const float line[4][3] = {{0.0f, 0.0f, 0.0f}, {0.026f, 0.006f, 0.26f}, {0.080f, 0.016f, 0.47f},
                                     {0.165f, 0.030f, 0.70f}};
    int k = z < 0.26f ? 0 : (z < 0.47f ? 1 : 2);
    float t = (z - line[k][2]) / (line[k + 1][2] - line[k][2]);
    if (t < 0.0f) t = 0.0f;
    if (t > 1.0f) t = 1.0f;
    c[0] = line[k][0] + (line[k + 1][0] - line[k][0]) * t;
    c[1] = line[k][1] + (line[k + 1][1] - line[k][1]) * t;
}

static void test_sapling_stem_first(void)
{
    size_t len = 0;
    char *obj = ur_model_obj(0, &len);
    CHECK(obj != NULL && !strcmp(ur_model_name(0), "sapling"));
    ur_mesh m;
    char err[256];
    CHECK(obj && ur_obj_parse(obj, len, &m, err, sizeof err) == 0);
    if (!obj) return;
    CHECK(m.index_count == 27 * 3 && m.index_count > UR_SAPLING_STEM_TRIANGLES * 3);
    float top = 0.0f;
    int stem_bad = 0, twig_bad = 0, leaf_u = 0;
    for (int t = 0; t < m.index_count / 3; t++) {
        float rmax = 0.0f;
        for (int k = 0; k < 3; k++) {
            const float *p = m.data + (size_t)m.indices[t * 3 + k] * 8;
            float c[2];
            stem_centre(p[2], c);
            float r2 = (p[0] - c[0]) * (p[0] - c[0]) + (p[1] - c[1]) * (p[1] - c[1]);
            if (r2 > rmax) rmax = r2;
            if (t < UR_SAPLING_STEM_TRIANGLES && p[2] > top) top = p[2];
            /* u: 0 on stem and twigs (stem colour), 1 on the leaves */
            if (t < UR_SAPLING_STEM_TRIANGLES) CHECK(p[6] == 0.0f);
            leaf_u += p[6] == 1.0f;
        }
        if (t < UR_SAPLING_STEM_TRIANGLES) stem_bad += rmax > 0.0081f * 0.0081f;
        else twig_bad += rmax <= 0.0081f * 0.0081f;
    }
    CHECK_MSG(stem_bad == 0, "%d of the first %d triangles leave the stem", stem_bad, UR_SAPLING_STEM_TRIANGLES);
    CHECK_MSG(twig_bad == 0, "%d later triangles stay on the stem", twig_bad);
    CHECK_MSG(leaf_u == 9, "%d leaf corners (u = 1), want 3 leaves", leaf_u);
    CHECK_NEAR(top, 0.7, 1e-4);
    ur_mesh_free(&m);
    free(obj);
}

static void test_shaders(void)
{
    for (size_t i = 10; i < NEXPECTED; i++) {
        const uint8_t *d;
        size_t len;
        CHECK(ur_assets_file(assets, expected[i], &d, &len, NULL) == 0);
        CHECK_MSG(len > 16 && !memcmp(d, "#version 300 es\n", 16), "%s", expected[i]);
    }
}

/* Golden digests of the generated textures: the same bytes on every run,
 * machine, compiler and optimisation level (integer hashing, no libm). */
static void test_texture_determinism(void)
{
    static const char *const golden[6] = {
        "6c428b2b335c346bbb677a3397270ffe0896e91d3450ad66ebab2aab833ab974",
        "1eb41b67522fc5132365142ccfa92123e187ec25f88064181ae63b1f49fe92f5",
        "a3b6c2b29a0af34ec918aa73a6e4b4bfd40b28c9fb12dfd164610a667e97fab5",
        "33ddd15cb5de0120fdf853b053ff1fa50440020e8559d6e4c4fdf6b3f20d73c6",
        "393fde3db7f7bdb2dc455c4525984ecea61d5d8ca5b6bdbb228b4b2268a673eb",
        "b26676183207323f36fb9904dddb957fcf623fbb624a72a1a9b4ff7fe0804561",
    };
    for (int i = 0; i < UR_TEXGEN_COUNT; i++) {
        int w, h;
        uint8_t *a = NULL, *b = NULL;
        CHECK(ur_texgen(ur_texgen_name(i), &w, &h, &a) == 0);
        CHECK(ur_texgen(ur_texgen_name(i), &w, &h, &b) == 0);
        if (!a || !b) continue;
        CHECK(memcmp(a, b, (size_t)w * (size_t)h * 4) == 0);
        char hex[65];
        ug_sha256_hex(a, (size_t)w * (size_t)h * 4, hex);
        if (getenv("PRINT_DIGESTS")) printf("%s %s\n", ur_texgen_name(i), hex);
        CHECK_MSG(!strcmp(hex, golden[i]), "%s digest %s", ur_texgen_name(i), hex);
        free(a);
        free(b);
    }
    int w, h;
    uint8_t *none = NULL;
    CHECK(ur_texgen("nope", &w, &h, &none) == -1 && none == NULL);
}

static void test_texture_dir_override(void)
{
    char dir[] = "/tmp/ur-tex-XXXXXX";
    CHECK(mkdtemp(dir) != NULL);
    uint8_t px[4 * 4 * 4];
    for (int i = 0; i < 16; i++) {
        px[i * 4] = 200;
        px[i * 4 + 1] = 10;
        px[i * 4 + 2] = 10;
        px[i * 4 + 3] = 255;
    }
    uint8_t *png = NULL;
    size_t len = 0;
    char err[UG_ERR_SIZE], path[256];
    CHECK(ug_png_encode_rgba8(px, 4, 4, 16, 6, -1, &png, &len, err) == UG_OK);
    snprintf(path, sizeof path, "%s/moss.png", dir);
    FILE *f = fopen(path, "wb");
    CHECK(f && fwrite(png, 1, len, f) == len);
    if (f) fclose(f);
    ur_assets_desc d = {.texture_dir = dir};
    ur_assets *a = ur_assets_create(&d, err);
    CHECK_MSG(a != NULL, "%s", err);
    if (a) {
        const uint8_t *got;
        size_t glen;
        CHECK(ur_assets_file(a, "textures/moss.png", &got, &glen, NULL) == 0);
        CHECK(glen == len && !memcmp(got, png, len));
        const ur_texture *t = ur_assets_texture(a, "moss");
        CHECK(t && t->width == 4 && t->height == 4 && t->rgba[0] == 200);
        /* the others are still generated */
        const uint8_t *soil, *soil0;
        size_t sl, sl0;
        CHECK(ur_assets_file(a, "textures/soil.png", &soil, &sl, NULL) == 0);
        CHECK(ur_assets_file(assets, "textures/soil.png", &soil0, &sl0, NULL) == 0);
        CHECK(sl == sl0 && !memcmp(soil, soil0, sl));
        ur_assets_destroy(a);
    }
    /* a file that is not a PNG is an error naming it */
    f = fopen(path, "wb");
    if (f) {
        fputs("not a png", f);
        fclose(f);
    }
    a = ur_assets_create(&d, err);
    CHECK(a == NULL && strstr(err, "moss.png") != NULL);
    ur_assets_destroy(a);
    unlink(path);
    rmdir(dir);
    free(png);
}

static int fetch_from(void *user, const char *path, uint8_t **data, size_t *len, char *err)
{
    const uint8_t *d;
    size_t l;
    if (ur_assets_file(user, path, &d, &l, NULL)) {
        snprintf(err, 256, "404 %s", path);
        return 1;
    }
    *data = malloc(l);
    memcpy(*data, d, l);
    *len = l;
    return 0;
}

static int fetch_fail(void *user, const char *path, uint8_t **data, size_t *len, char *err)
{
    (void)user; (void)data; (void)len;
    snprintf(err, 256, "refused %s", path);
    return 1;
}

static void test_fetch_mode(void)
{
    char err[UG_ERR_SIZE];
    ur_assets_desc d = {.fetch = fetch_from, .fetch_user = assets};
    ur_assets *a = ur_assets_create(&d, err);
    CHECK_MSG(a != NULL, "%s", err);
    for (size_t i = 0; a && i < NEXPECTED; i++) {
        const uint8_t *x, *y;
        size_t lx, ly;
        CHECK(ur_assets_file(a, expected[i], &x, &lx, NULL) == 0);
        CHECK(ur_assets_file(assets, expected[i], &y, &ly, NULL) == 0);
        CHECK(lx == ly && !memcmp(x, y, lx));
    }
    ur_assets_destroy(a);
    ur_assets_desc f = {.fetch = fetch_fail};
    CHECK(ur_assets_create(&f, err) == NULL && strstr(err, "refused") != NULL);
    ur_assets_destroy(NULL);
}

int main(void)
{
    char err[UG_ERR_SIZE];
    assets = ur_assets_create(NULL, err);
    if (!assets) {
        fprintf(stderr, "ur_assets_create: %s\n", err);
        return 1;
    }
    RUN(test_all_files_present);
    RUN(test_pngs_decode);
    RUN(test_models);
    RUN(test_sapling_stem_first);
    RUN(test_shaders);
    RUN(test_texture_determinism);
    RUN(test_texture_dir_override);
    RUN(test_fetch_mode);
    ur_assets_destroy(assets);
    return REPORT();
}
