/* test_gltf_writer.c - the GLB writer (render/ur_gltf.h) without GL: the
 * container, every accessor against its bufferView, the ground mesh vertex
 * by vertex, the leaf layer's cells, EXT_mesh_gpu_instancing's accessors
 * (the validator does not check that extension: one count for all three,
 * float VEC3 / VEC4 / VEC3, unit quaternions about +Y, and T R S rebuilding
 * every instance matrix to 1e-5), the plain-node form, the camera, the
 * decomposition on its own, determinism (same inputs, same bytes; a golden
 * digest of a small synthetic scene with its own assets), and the errors.
 * The ground texture's JPEG encoder (render/ur_jpeg_encode.h): its fixed
 * settings read back from the file's markers (baseline, 4:2:0, JFIF, no
 * restarts), the pixels against the input, the same bytes twice, a row
 * stride wider than the row, its errors.
 * On the default scene (seed 13): every instance stands on the GLB's ground
 * mesh to 1e-5 m. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "ug.h"
#include "ur.h"
#include "ur_gltf.h"
#include "ur_image.h"
#include "ur_jpeg_encode.h"

/* Golden digests of the synthetic scene's GLB (instancing, plain nodes).
 * They change when the layout changes on purpose (bump UR_GLTF_FORMAT);
 * the test prints the new ones. They include the ground JPEG, so they also
 * hold the JPEG encoder's bytes to one libjpeg-turbo (2.1.5, Debian 12):
 * another version may encode otherwise (then they are printed anew). */
#define GOLDEN_INSTANCED "dba312a221b56d68d88fd6b23b8d1e63d9554ab85f4169961f6bb2e2a00023e8"
#define GOLDEN_PLAIN "45d4d12b50be4d1e3a270b5c75c391b97f01c9231f8fc86827a2d3765151b0ba"

/* ------------------------------------------------------------ GLB reading */

typedef struct glb {
    uint8_t *bytes;
    size_t len;
    cJSON *json;
    const uint8_t *bin;
    size_t bin_len;
} glb;

static uint32_t le32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

/* Parse the container; 0 on success (CHECKs on the way). */
static int glb_open(glb *g, uint8_t *bytes, size_t len)
{
    memset(g, 0, sizeof *g);
    g->bytes = bytes;
    g->len = len;
    CHECK(len >= 28);
    if (len < 28) return -1;
    CHECK(le32(bytes) == 0x46546C67u);   /* glTF */
    CHECK(le32(bytes + 4) == 2);
    CHECK(le32(bytes + 8) == len);
    size_t jl = le32(bytes + 12);
    CHECK(le32(bytes + 16) == 0x4E4F534Au);   /* JSON */
    CHECK(jl % 4 == 0 && 20 + jl + 8 <= len);
    if (!(jl % 4 == 0 && 20 + jl + 8 <= len)) return -1;
    g->json = cJSON_ParseWithLength((const char *)bytes + 20, jl);
    CHECK(g->json != NULL);
    const uint8_t *bc = bytes + 20 + jl;
    g->bin_len = le32(bc);
    CHECK(le32(bc + 4) == 0x004E4942u);   /* BIN */
    CHECK(g->bin_len % 4 == 0 && 20 + jl + 8 + g->bin_len == len);
    g->bin = bc + 8;
    /* the JSON chunk is padded with spaces */
    for (size_t i = jl; i > 0 && bytes[20 + i - 1] != '}'; i--) CHECK(bytes[20 + i - 1] == ' ');
    return g->json && 20 + jl + 8 + g->bin_len == len ? 0 : -1;
}

static void glb_close(glb *g)
{
    cJSON_Delete(g->json);
    free(g->bytes);
    memset(g, 0, sizeof *g);
}

static cJSON *arr(const glb *g, const char *name) { return cJSON_GetObjectItemCaseSensitive(g->json, name); }
static int geti(const cJSON *o, const char *k, int dflt)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, k);
    return cJSON_IsNumber(v) ? v->valueint : dflt;
}
static const char *gets_(const cJSON *o, const char *k)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, k);
    return cJSON_IsString(v) ? v->valuestring : NULL;
}

static int comps_of(const char *type)
{
    return !strcmp(type, "SCALAR") ? 1 : !strcmp(type, "VEC2") ? 2 : !strcmp(type, "VEC3") ? 3 : !strcmp(type, "VEC4") ? 4 : 0;
}
static int csize_of(int ct) { return ct == 5126 || ct == 5125 ? 4 : ct == 5123 ? 2 : 1; }

/* An accessor's data (tightly packed: the writer sets no byteStride). */
typedef struct acc {
    int count, ctype, comps, normalized;
    const char *type;
    const uint8_t *p;
    const cJSON *json;
} acc;

static acc accessor(const glb *g, int i)
{
    acc a;
    memset(&a, 0, sizeof a);
    const cJSON *ao = cJSON_GetArrayItem(arr(g, "accessors"), i);
    CHECK_MSG(ao != NULL, "accessor %d", i);
    if (!ao) return a;
    a.json = ao;
    a.count = geti(ao, "count", -1);
    a.ctype = geti(ao, "componentType", -1);
    a.type = gets_(ao, "type");
    a.comps = a.type ? comps_of(a.type) : 0;
    a.normalized = cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(ao, "normalized"));
    const cJSON *vo = cJSON_GetArrayItem(arr(g, "bufferViews"), geti(ao, "bufferView", -1));
    CHECK(vo != NULL);
    if (!vo) return a;
    size_t off = (size_t)geti(vo, "byteOffset", 0) + (size_t)geti(ao, "byteOffset", 0);
    size_t need = (size_t)a.count * (size_t)a.comps * (size_t)csize_of(a.ctype);
    CHECK(!cJSON_GetObjectItemCaseSensitive(vo, "byteStride"));
    CHECK(need <= (size_t)geti(vo, "byteLength", 0));
    CHECK(off + need <= g->bin_len && off % 4 == 0);
    a.p = g->bin + off;
    return a;
}

static float accf(const acc *a, int i, int c)
{
    float v;
    memcpy(&v, a->p + ((size_t)i * (size_t)a->comps + (size_t)c) * 4, 4);
    return v;
}
static uint32_t acci(const acc *a, int i)
{
    if (a->ctype == 5125) return le32(a->p + (size_t)i * 4);
    if (a->ctype == 5123) return (uint32_t)a->p[(size_t)i * 2] | (uint32_t)a->p[(size_t)i * 2 + 1] << 8;
    return a->p[i];
}

static const cJSON *node_named(const glb *g, const char *name)
{
    const cJSON *n;
    cJSON_ArrayForEach(n, arr(g, "nodes"))
    {
        const char *s = gets_(n, "name");
        if (s && !strcmp(s, name)) return n;
    }
    return NULL;
}

static int mesh_named(const glb *g, const char *name)
{
    int i = 0;
    const cJSON *m;
    cJSON_ArrayForEach(m, arr(g, "meshes"))
    {
        const char *s = gets_(m, "name");
        if (s && !strcmp(s, name)) return i;
        i++;
    }
    return -1;
}

static const cJSON *mesh_prim(const glb *g, int mesh)
{
    const cJSON *m = cJSON_GetArrayItem(arr(g, "meshes"), mesh);
    return m ? cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(m, "primitives"), 0) : NULL;
}
static int attr(const cJSON *prim, const char *name)
{
    return geti(cJSON_GetObjectItemCaseSensitive(prim, "attributes"), name, -1);
}

/* Every accessor in range, every bufferView inside the BIN chunk, aligned. */
static void check_all_accessors(const glb *g)
{
    const cJSON *v;
    cJSON_ArrayForEach(v, arr(g, "bufferViews"))
    {
        CHECK(geti(v, "buffer", -1) == 0);
        size_t off = (size_t)geti(v, "byteOffset", 0), n = (size_t)geti(v, "byteLength", -1);
        CHECK(off % 4 == 0 && off + n <= g->bin_len);
    }
    int n = cJSON_GetArraySize(arr(g, "accessors"));
    for (int i = 0; i < n; i++) {
        acc a = accessor(g, i);
        CHECK(a.count >= 1 && a.comps >= 1);
    }
    const cJSON *b = cJSON_GetArrayItem(arr(g, "buffers"), 0);
    CHECK((size_t)geti(b, "byteLength", -1) == g->bin_len);
    CHECK(cJSON_GetArraySize(arr(g, "buffers")) == 1);
}

/* ------------------------------------------------------------ scenes */

typedef struct synth {
    int w, h;
    float extent[2];
    float *hm, *var, *leaf;
    float *mat[UG_KIND_COUNT];
    int count[UG_KIND_COUNT];
    ur_scene_data d;
} synth;

/* T Rz(angle) S(s, s, s * stretch), column-major, as gen/foliage.c builds it */
static void trs_matrix(float m[16], float x, float y, float z, double angle, float s, float stretch)
{
    memset(m, 0, 16 * sizeof(float));
    float c = (float)cos(angle), sn = (float)sin(angle);
    m[0] = c * s;
    m[1] = sn * s;
    m[4] = -sn * s;
    m[5] = c * s;
    m[10] = s * stretch;
    m[12] = x;
    m[13] = y;
    m[14] = z;
    m[15] = 1.0f;
}

static void synth_make(synth *s)
{
    memset(s, 0, sizeof *s);
    s->w = 7;
    s->h = 5;
    s->extent[0] = 3.5f;
    s->extent[1] = 2.5f;
    size_t n = (size_t)s->w * (size_t)s->h;
    s->hm = malloc(n * sizeof(float));
    s->var = malloc(n * sizeof(float));
    s->leaf = malloc(n * sizeof(float));
    for (int j = 0; j < s->h; j++)
        for (int i = 0; i < s->w; i++) {
            size_t k = (size_t)j * (size_t)s->w + (size_t)i;
            s->hm[k] = 0.05f * (float)i + 0.02f * (float)(j * j) + (i == 3 && j == 2 ? 0.4f : 0.0f);
            s->var[k] = i >= 4 ? 0.3f + 0.1f * (float)j : 0.1f;   /* leaves on the x >= 4 side */
            s->leaf[k] = s->hm[k] + 0.03f;
        }
    static const double angles[] = {0.0, 1.5707963267948966, 3.141592653589793, -2.356194490192345, 6.2, -0.001};
    s->count[UG_SAPLING] = 2;
    s->count[UG_BUSH] = 0;
    s->count[UG_SHRUB] = 1;
    s->count[UG_TREE] = 6;
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        if (!s->count[k]) continue;
        s->mat[k] = malloc((size_t)s->count[k] * 16 * sizeof(float));
        for (int i = 0; i < s->count[k]; i++) {
            float x = 0.3f + 0.45f * (float)i + 0.1f * (float)k, y = 0.2f + 0.33f * (float)i;
            float z = ug_ground_height(s->hm, s->w, s->h, s->extent, x, y);
            trs_matrix(s->mat[k] + (size_t)i * 16, x, y, z, angles[(i + k) % 6], 0.5f + 0.25f * (float)i,
                       1.0f + 0.1f * (float)k);
        }
    }
    s->d.width = s->w;
    s->d.height = s->h;
    s->d.extent[0] = s->extent[0];
    s->d.extent[1] = s->extent[1];
    s->d.height_map = s->hm;
    s->d.variant_map = s->var;
    s->d.leaf_layer_map = s->leaf;
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        s->d.foliage[k].count = s->count[k];
        s->d.foliage[k].matrices = s->mat[k];
    }
}

static void synth_free(synth *s)
{
    free(s->hm);
    free(s->var);
    free(s->leaf);
    for (int k = 0; k < UG_KIND_COUNT; k++) free(s->mat[k]);
}

/* Test assets (fetch mode): small models and textures of our own, so the
 * golden digest does not follow the generated assets' look. */
static const char *const test_obj =
    "# test model\n"
    "v 0 0 0\nv 0.2 0 0\nv 0 0.2 0\nv 0 0 0.5\n"
    "vt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\n"
    "vn 0 0 -1\nvn 0.57735 0.57735 0.57735\nvn -1 0 0\nvn 0 -1 0\n"
    "f 1/1/1 3/3/1 2/2/1\nf 1/1/3 4/4/3 3/3/3\nf 1/1/4 2/2/4 4/4/4\nf 2/2/2 3/3/2 4/4/2\n";

static int fetch(void *user, const char *path, uint8_t **data, size_t *len, char *err)
{
    (void)user;
    if (!strncmp(path, "models/", 7)) {
        *len = strlen(test_obj);
        *data = malloc(*len);
        memcpy(*data, test_obj, *len);
        return 0;
    }
    if (!strncmp(path, "textures/", 9)) {
        uint8_t px[8 * 8 * 4];
        for (int i = 0; i < 64; i++) {
            px[i * 4 + 0] = (uint8_t)(path[9] * 3 + i);
            px[i * 4 + 1] = (uint8_t)(i * 4);
            px[i * 4 + 2] = (uint8_t)(255 - i);
            px[i * 4 + 3] = (uint8_t)(i % 3 ? 255 : 0);
        }
        return ug_png_encode_rgba8(px, 8, 8, 32, 6, -1, data, len, err) == UG_OK ? 0 : -1;
    }
    *len = 3;
    *data = malloc(3);
    memcpy(*data, "//\n", 3);
    return 0;
}

static ur_assets *test_assets(void)
{
    char err[UG_ERR_SIZE];
    ur_assets_desc ad = {.fetch = fetch};
    ur_assets *a = ur_assets_create(&ad, err);
    if (!a) fprintf(stderr, "test assets: %s\n", err);
    return a;
}

/* The test's "bake": smooth gradients (red along x, green along y: row 0
 * has green 0) and 64-texel blue squares, a picture a JPEG keeps close. */
static uint8_t *ground_image(int n)
{
    uint8_t *p = malloc((size_t)n * (size_t)n * 4);
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) {
            uint8_t *q = p + ((size_t)j * (size_t)n + (size_t)i) * 4;
            q[0] = (uint8_t)(i * 255 / (n - 1));
            q[1] = (uint8_t)(j * 255 / (n - 1));
            q[2] = ((i / 64 + j / 64) & 1) ? 200 : 60;
            q[3] = (uint8_t)(i & 255);   /* ignored */
        }
    return p;
}

/* Mean absolute difference per channel of two RGBA images (alpha ignored),
 * and the largest one. */
static void image_diff(const uint8_t *a, const uint8_t *b, size_t pixels, double mean[3], int *max)
{
    double sum[3] = {0, 0, 0};
    *max = 0;
    for (size_t i = 0; i < pixels; i++)
        for (int c = 0; c < 3; c++) {
            int d = abs((int)a[i * 4 + (size_t)c] - (int)b[i * 4 + (size_t)c]);
            sum[c] += d;
            if (d > *max) *max = d;
        }
    for (int c = 0; c < 3; c++) mean[c] = sum[c] / (double)pixels;
}

/* The JPEG's markers: SOI, JFIF APP0, baseline SOF0 with Y 2x2 and Cb, Cr
 * 1x1, no DRI (restarts), no progressive or arithmetic frame, EOI last. */
static void check_jpeg_markers(const uint8_t *p, size_t n, int width, int height)
{
    CHECK(n > 4 && p[0] == 0xFF && p[1] == 0xD8 && p[n - 2] == 0xFF && p[n - 1] == 0xD9);
    int sof0 = 0, other_sof = 0, dri = 0, jfif = 0, app_other = 0;
    size_t i = 2;
    while (i + 4 <= n && p[i] == 0xFF) {
        int m = p[i + 1];
        size_t l = (size_t)p[i + 2] << 8 | p[i + 3];
        if (m == 0xE0 && i + 9 <= n && !memcmp(p + i + 4, "JFIF\0", 5)) jfif = p[i + 9] == 1 && p[i + 10] == 1;
        else if (m >= 0xE0 && m <= 0xEF) app_other++;
        if (m == 0xFE) app_other++;   /* a comment */
        if (m == 0xDD) dri = 1;
        if (m == 0xC0 && i + 19 <= n) {
            sof0 = p[i + 4] == 8 && (p[i + 5] << 8 | p[i + 6]) == height && (p[i + 7] << 8 | p[i + 8]) == width &&
                   p[i + 9] == 3 && p[i + 11] == 0x22 && p[i + 14] == 0x11 && p[i + 17] == 0x11;
        } else if (m >= 0xC1 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC) {
            other_sof = 1;
        }
        if (m == 0xDA) break;   /* the scan: entropy-coded data follows */
        i += 2 + l;
    }
    CHECK_MSG(jfif, "JFIF 1.01 APP0");
    CHECK_MSG(sof0, "baseline SOF0, 8-bit, %dx%d, Y 2x2, Cb and Cr 1x1", width, height);
    CHECK_MSG(!other_sof && !dri && !app_other, "no other frame type, restarts, APPn or comment");
}

static void test_jpeg_encode(void)
{
    char err[UG_ERR_SIZE] = "";
    const int n = 512;
    uint8_t *img = ground_image(n), *a = NULL, *b = NULL;
    size_t la = 0, lb = 0;
    CHECK_MSG(ur_jpeg_encode_rgbx(img, n, n, (size_t)n * 4, UR_JPEG_GROUND_QUALITY, &a, &la, err) == UG_OK, "%s", err);
    CHECK(ur_jpeg_encode_rgbx(img, n, n, (size_t)n * 4, UR_JPEG_GROUND_QUALITY, &b, &lb, err) == UG_OK);
    CHECK_MSG(a && b && la == lb && !memcmp(a, b, la), "the same pixels twice: the same bytes");
    printf("  512x512 test picture at quality %d: %zu bytes\n", UR_JPEG_GROUND_QUALITY, la);
    if (a) check_jpeg_markers(a, la, n, n);
    ug_image dec;
    memset(&dec, 0, sizeof dec);
    CHECK_MSG(a && ur_jpeg_decode(a, la, &dec, err) == UG_OK, "%s", err);
    if (dec.rgba) {
        CHECK(dec.width == n && dec.height == n);
        double mean[3];
        int mx;
        image_diff(dec.rgba, img, (size_t)n * (size_t)n, mean, &mx);
        printf("  decoded: mean |difference| %.2f %.2f %.2f, max %d\n", mean[0], mean[1], mean[2], mx);
        CHECK_MSG(mean[0] < 1.5 && mean[1] < 1.5 && mean[2] < 3.0, "close to the input");
        /* the top row first: row 0 has green 0, the last row green 255 */
        CHECK(dec.rgba[1] < 8 && dec.rgba[((size_t)(n - 1) * (size_t)n) * 4 + 1] > 247);
        /* alpha is not kept */
        CHECK(dec.rgba[3] == 255 && dec.rgba[(size_t)100 * 4 + 3] == 255);
        ug_image_free(&dec);
    }
    /* a stride wider than the row: the same picture from inside a wider one */
    uint8_t *wide = calloc((size_t)n * (size_t)(n + 3) * 4, 1), *c = NULL;
    size_t lc = 0;
    for (int j = 0; j < n; j++) memcpy(wide + (size_t)j * (size_t)(n + 3) * 4, img + (size_t)j * (size_t)n * 4, (size_t)n * 4);
    CHECK(ur_jpeg_encode_rgbx(wide, n, n, (size_t)(n + 3) * 4, UR_JPEG_GROUND_QUALITY, &c, &lc, err) == UG_OK);
    CHECK_MSG(c && lc == la && !memcmp(a, c, la), "a wider stride: the same bytes");
    free(c);
    free(wide);
    /* quality changes the bytes and the size */
    c = NULL;
    CHECK(ur_jpeg_encode_rgbx(img, n, n, (size_t)n * 4, 50, &c, &lc, err) == UG_OK);
    CHECK(c && lc < la);
    free(c);
    /* odd sizes (partial MCUs) */
    c = NULL;
    CHECK(ur_jpeg_encode_rgbx(img, 17, 5, (size_t)n * 4, 90, &c, &lc, err) == UG_OK);
    if (c) check_jpeg_markers(c, lc, 17, 5);
    free(c);
    /* errors: nothing allocated, a message */
    static const struct { int w, h, q; size_t stride; const char *what; } bad[] = {
        {0, 8, 90, 2048, "width 0"},          {8, 0, 90, 2048, "height 0"},
        {UR_JPEG_ENCODE_MAX_DIM + 1, 1, 90, (size_t)(UR_JPEG_ENCODE_MAX_DIM + 1) * 4, "width over the limit"},
        {8, 8, 0, 32, "quality 0"},           {8, 8, 101, 32, "quality 101"},
        {8, 8, 90, 31, "stride below 4 x width"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        uint8_t *o = (uint8_t *)1;
        size_t lo = 1;
        err[0] = 0;
        CHECK_MSG(ur_jpeg_encode_rgbx(img, bad[k].w, bad[k].h, bad[k].stride, bad[k].q, &o, &lo, err) == UG_ERR_INVALID &&
                  o == NULL && lo == 0 && !strncmp(err, "jpeg: ", 6), "%s", bad[k].what);
    }
    uint8_t *o = NULL;
    size_t lo = 0;
    CHECK(ur_jpeg_encode_rgbx(NULL, 8, 8, 32, 90, &o, &lo, err) == UG_ERR_INVALID && o == NULL);
    free(a);
    free(b);
    free(img);
}

static ur_camera test_camera(void)
{
    ur_camera c;
    ur_camera_reference(&c, 0.0f);
    return c;
}

static ug_status write_glb(const ur_scene_data *d, const ur_assets *a, const uint8_t *ground, int plain,
                           const ur_camera *cam, uint8_t **out, size_t *len, char *err)
{
    ur_gltf_desc desc = {.scene = d, .seed = 77, .assets = a, .ground_rgba = ground,
                         .opt = {.texture = 512, .plain_nodes = plain, .map_id = NULL,
                                 .recipe_id = "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef",
                                 .camera = cam}};
    return ur_gltf_write(&desc, out, len, err);
}

/* +Y up back to z up: (X, Y, Z) = (x, z, -y) */
static void yup_to_zup(const double M[16], double m[16])
{
    /* m = C^T M C with C (x,y,z) -> (x, z, -y): C = [[1,0,0],[0,0,1],[0,-1,0]] */
    static const double C[9] = {1, 0, 0, 0, 0, 1, 0, -1, 0};   /* row-major */
    double full[16] = {0};
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++) {
            double s = 0.0;
            for (int a = 0; a < 4; a++)
                for (int b = 0; b < 4; b++) {
                    double ct_ra = r < 3 && a < 3 ? C[a * 3 + r] : (r == a ? 1.0 : 0.0);   /* C^T[r][a] */
                    double c_bc = b < 3 && c < 3 ? C[b * 3 + c] : (b == c ? 1.0 : 0.0);
                    s += ct_ra * M[b * 4 + a] * c_bc;   /* M column-major: M[col*4+row] */
                }
            full[c * 4 + r] = s;
        }
    memcpy(m, full, sizeof full);
}

/* T R S (glTF node order) as a column-major matrix */
static void compose(const float t[3], const float q[4], const float s[3], double M[16])
{
    double x = q[0], y = q[1], z = q[2], w = q[3];
    double R[9] = {1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w),
                   2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w),
                   2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)};   /* column-major */
    memset(M, 0, 16 * sizeof(double));
    for (int c = 0; c < 3; c++)
        for (int r = 0; r < 3; r++) M[c * 4 + r] = R[c * 3 + r] * s[c];
    M[12] = t[0];
    M[13] = t[1];
    M[14] = t[2];
    M[15] = 1.0;
}

/* Every instance of every kind rebuilt from the GLB's TRS to 1e-5. */
static void check_instances(const glb *g, const ur_scene_data *d, int plain)
{
    const cJSON *nodes = arr(g, "nodes");
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        const cJSON *n = node_named(g, ug_kind_name((ug_kind)k));
        int count = d->foliage[k].count;
        if (count == 0) {
            CHECK_MSG(n == NULL && mesh_named(g, ug_kind_name((ug_kind)k)) < 0, "%s: no instances, no node",
                      ug_kind_name((ug_kind)k));
            continue;
        }
        CHECK(n != NULL);
        if (!n) continue;
        const cJSON *ext = cJSON_GetObjectItemCaseSensitive(n, "extensions");
        double worst = 0.0;
        acc T = {0}, R = {0}, S = {0};
        const cJSON *children = cJSON_GetObjectItemCaseSensitive(n, "children");
        int mesh = geti(n, "mesh", -1);
        if (!plain) {
            const cJSON *at = cJSON_GetObjectItemCaseSensitive(
                cJSON_GetObjectItemCaseSensitive(ext, "EXT_mesh_gpu_instancing"), "attributes");
            CHECK(at != NULL && !children && mesh >= 0);
            if (!at) continue;
            T = accessor(g, geti(at, "TRANSLATION", -1));
            R = accessor(g, geti(at, "ROTATION", -1));
            S = accessor(g, geti(at, "SCALE", -1));
            CHECK(T.count == count && R.count == count && S.count == count);
            CHECK(T.ctype == 5126 && R.ctype == 5126 && S.ctype == 5126);
            CHECK_STR(T.type, "VEC3");
            CHECK_STR(R.type, "VEC4");
            CHECK_STR(S.type, "VEC3");
            CHECK(!T.normalized && !R.normalized && !S.normalized);
            if (T.count != count || R.count != count || S.count != count) continue;
        } else {
            CHECK(!ext && mesh < 0 && cJSON_GetArraySize(children) == count);
            if (cJSON_GetArraySize(children) != count) continue;
        }
        for (int i = 0; i < count; i++) {
            float t[3], q[4], s[3];
            if (!plain) {
                for (int c = 0; c < 3; c++) t[c] = accf(&T, i, c), s[c] = accf(&S, i, c);
                for (int c = 0; c < 4; c++) q[c] = accf(&R, i, c);
            } else {
                const cJSON *cn = cJSON_GetArrayItem(nodes, cJSON_GetArrayItem(children, i)->valueint);
                CHECK(geti(cn, "mesh", -2) == mesh_named(g, ug_kind_name((ug_kind)k)));
                const cJSON *jt = cJSON_GetObjectItemCaseSensitive(cn, "translation");
                const cJSON *jr = cJSON_GetObjectItemCaseSensitive(cn, "rotation");
                const cJSON *js = cJSON_GetObjectItemCaseSensitive(cn, "scale");
                CHECK(cJSON_GetArraySize(jt) == 3 && cJSON_GetArraySize(jr) == 4 && cJSON_GetArraySize(js) == 3);
                for (int c = 0; c < 3; c++) {
                    t[c] = (float)cJSON_GetArrayItem(jt, c)->valuedouble;
                    s[c] = (float)cJSON_GetArrayItem(js, c)->valuedouble;
                }
                for (int c = 0; c < 4; c++) q[c] = (float)cJSON_GetArrayItem(jr, c)->valuedouble;
            }
            double ql = sqrt((double)q[0] * q[0] + (double)q[1] * q[1] + (double)q[2] * q[2] + (double)q[3] * q[3]);
            CHECK_MSG(fabs(ql - 1.0) < 1e-6, "%s %d: |q| = %.9g", ug_kind_name((ug_kind)k), i, ql);
            CHECK_MSG(q[0] == 0.0f && q[2] == 0.0f, "%s %d: not a rotation about +Y", ug_kind_name((ug_kind)k), i);
            CHECK(s[0] > 0.0f && s[1] > 0.0f && s[2] > 0.0f);
            double M[16], m[16];
            compose(t, q, s, M);
            yup_to_zup(M, m);
            const float *orig = d->foliage[k].matrices + (size_t)i * 16;
            for (int e = 0; e < 16; e++) {
                double diff = fabs(m[e] - (double)orig[e]);
                if (diff > worst) worst = diff;
            }
        }
        CHECK_MSG(worst <= 1e-5, "%s: worst matrix element error %.3g", ug_kind_name((ug_kind)k), worst);
        printf("  %s: %d instances rebuilt, worst element error %.2g\n", ug_kind_name((ug_kind)k), count, worst);
    }
}


/* A grid mesh (ground, leaf layer) written as one or more primitives (bands
 * of rows with uint16 indices, sharing the rows where they meet) merged back
 * into one vertex list and one index list, as accessors over memory of our
 * own: every part's vertex 0 is found among the vertices merged so far (a
 * shared row) or starts new ones. Each part is checked on its own first:
 * one material, uint16 indices when there are several parts, indices in
 * range, POSITION min / max its own vertices'. */
typedef struct merged {
    acc P, N, U, C, I;
    int parts, u16, material;
    void *mem[5];
} merged;

static void merged_free(merged *m)
{
    for (int i = 0; i < 5; i++) free(m->mem[i]);
    memset(m, 0, sizeof *m);
}

static int merge_mesh(const glb *g, int mesh, merged *m)
{
    memset(m, 0, sizeof *m);
    const cJSON *ms = cJSON_GetArrayItem(arr(g, "meshes"), mesh);
    const cJSON *prims = cJSON_GetObjectItemCaseSensitive(ms, "primitives");
    int np = cJSON_GetArraySize(prims);
    CHECK(np >= 1 && np <= 4);
    if (np < 1) return -1;
    int tv = 0, ti = 0;
    const cJSON *pr;
    cJSON_ArrayForEach(pr, prims) {
        tv += accessor(g, attr(pr, "POSITION")).count;
        ti += accessor(g, geti(pr, "indices", -1)).count;
    }
    int has_c = attr(cJSON_GetArrayItem(prims, 0), "COLOR_0") >= 0;
    float *pos = malloc((size_t)tv * 12), *nrm = malloc((size_t)tv * 12), *uv = malloc((size_t)tv * 8);
    uint8_t *col = has_c ? malloc((size_t)tv * 4) : NULL;
    uint32_t *idx = malloc((size_t)(ti ? ti : 1) * 4);
    m->mem[0] = pos, m->mem[1] = nrm, m->mem[2] = uv, m->mem[3] = col, m->mem[4] = idx;
    if (!pos || !nrm || !uv || (has_c && !col) || !idx) return -1;
    int nv = 0, ni = 0;
    m->u16 = 1;
    m->material = geti(cJSON_GetArrayItem(prims, 0), "material", -1);
    cJSON_ArrayForEach(pr, prims) {
        acc P = accessor(g, attr(pr, "POSITION")), N = accessor(g, attr(pr, "NORMAL"));
        acc U = accessor(g, attr(pr, "TEXCOORD_0")), I = accessor(g, geti(pr, "indices", -1));
        acc C = has_c ? accessor(g, attr(pr, "COLOR_0")) : (acc){0};
        CHECK(geti(pr, "material", -1) == m->material && geti(pr, "mode", 4) == 4);
        CHECK(N.count == P.count && U.count == P.count && (!has_c || C.count == P.count));
        CHECK(P.ctype == 5126 && N.ctype == 5126 && U.ctype == 5126);
        if (I.ctype != 5123) m->u16 = 0;
        m->I.ctype = I.ctype;
        /* POSITION min / max: this part's vertices */
        float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
        for (int v = 0; v < P.count; v++)
            for (int c = 0; c < 3; c++) {
                float x = accf(&P, v, c);
                if (x < lo[c]) lo[c] = x;
                if (x > hi[c]) hi[c] = x;
            }
        const cJSON *mn = cJSON_GetObjectItemCaseSensitive(P.json, "min"), *mx = cJSON_GetObjectItemCaseSensitive(P.json, "max");
        for (int c = 0; c < 3; c++)
            CHECK(mn && mx && (float)cJSON_GetArrayItem(mn, c)->valuedouble == lo[c] &&
                  (float)cJSON_GetArrayItem(mx, c)->valuedouble == hi[c]);
        /* where this part's vertex 0 is among those merged so far */
        int base = nv;
        for (int k = nv - 1; k >= 0 && P.count > 0; k--)
            if (pos[k * 3] == accf(&P, 0, 0) && pos[k * 3 + 1] == accf(&P, 0, 1) && pos[k * 3 + 2] == accf(&P, 0, 2)) {
                base = k;
                break;
            }
        for (int v = 0; v < P.count; v++) {
            int o = base + v;
            if (o < nv) {   /* shared: the same vertex in both parts */
                CHECK(pos[o * 3] == accf(&P, v, 0) && pos[o * 3 + 1] == accf(&P, v, 1) && pos[o * 3 + 2] == accf(&P, v, 2));
                continue;
            }
            for (int c = 0; c < 3; c++) pos[o * 3 + c] = accf(&P, v, c), nrm[o * 3 + c] = accf(&N, v, c);
            for (int c = 0; c < 2; c++) uv[o * 2 + c] = accf(&U, v, c);
            if (has_c) memcpy(col + (size_t)o * 4, C.p + (size_t)v * 4, 4);
            nv = o + 1;
        }
        int bad = 0;
        for (int t = 0; t < I.count; t++) {
            uint32_t x = acci(&I, t);
            if (x >= (uint32_t)P.count) bad++;
            idx[ni++] = (uint32_t)base + x;
        }
        CHECK_MSG(bad == 0, "%d indices past their part's vertices", bad);
        m->parts++;
    }
    if (m->parts > 1) CHECK_MSG(m->u16, "a grid in %d parts has uint32 indices", m->parts);
    m->P = (acc){nv, 5126, 3, 0, "VEC3", (const uint8_t *)pos, NULL};
    m->N = (acc){nv, 5126, 3, 0, "VEC3", (const uint8_t *)nrm, NULL};
    m->U = (acc){nv, 5126, 2, 0, "VEC2", (const uint8_t *)uv, NULL};
    m->C = (acc){has_c ? nv : 0, 5121, 4, 1, "VEC4", col, NULL};
    int ictype = m->I.ctype;
    m->I = (acc){ni, 5125, 1, 0, "SCALAR", (const uint8_t *)idx, NULL};
    m->I.normalized = ictype;   /* (the written component type, for the caller) */
    return 0;
}

/* The ground mesh, vertex by vertex, against the renderer's grid. */
static void check_ground(const glb *g, const ur_scene_data *d)
{
    const cJSON *n = node_named(g, "ground");
    CHECK(n && geti(n, "mesh", -1) == 0);
    const cJSON *prim = mesh_prim(g, 0);
    CHECK(prim != NULL);
    if (!prim) return;
    int w = d->width, h = d->height, vw = w + 2, vh = h + 2;
    merged mg;
    if (merge_mesh(g, 0, &mg)) {
        merged_free(&mg);
        CHECK_MSG(0, "ground: out of memory");
        return;
    }
    acc P = mg.P, N = mg.N, U = mg.U, I = mg.I;
    CHECK(P.count == vw * vh && N.count == P.count && U.count == P.count);
    CHECK(I.count == (w + 1) * (h + 1) * 6);
    CHECK(attr(prim, "COLOR_0") < 0);
    /* uint16 parts while at most 4 of them do (65534 vertices each, a row
     * shared between neighbours), else one uint32 primitive */
    int rows_per_part = 65534 / vw - 1, parts_needed = vw * vh < 65535 ? 1 : (vh - 1 + rows_per_part - 1) / rows_per_part;
    CHECK_MSG(parts_needed <= 4 ? mg.parts == parts_needed && (int)I.normalized == 5123
                                : mg.parts == 1 && (int)I.normalized == 5125,
              "ground: %d parts, index type %d (%d vertices)", mg.parts, (int)I.normalized, vw * vh);
    printf("  ground: %d primitive(s), %d vertices\n", mg.parts, P.count);
    if (P.count != vw * vh || I.count != (w + 1) * (h + 1) * 6) {
        merged_free(&mg);
        return;
    }
    int bad_pos = 0, bad_n = 0, bad_uv = 0;
    float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
    for (int b = 0; b < vh; b++)
        for (int a = 0; a < vw; a++) {
            int v = b * vw + a;
            float x = a == 0 ? 0.0f : a == w + 1 ? d->extent[0] : ((float)a - 0.5f) * (d->extent[0] / (float)w);
            float y = b == 0 ? 0.0f : b == h + 1 ? d->extent[1] : ((float)b - 0.5f) * (d->extent[1] / (float)h);
            int i = a < 1 ? 0 : (a > w ? w - 1 : a - 1), j = b < 1 ? 0 : (b > h ? h - 1 : b - 1);
            float z = d->height_map[(size_t)j * (size_t)w + (size_t)i];
            if (accf(&P, v, 0) != x || accf(&P, v, 1) != z || accf(&P, v, 2) != -y) bad_pos++;
            double nx = accf(&N, v, 0), ny = accf(&N, v, 1), nz = accf(&N, v, 2);
            if (fabs(sqrt(nx * nx + ny * ny + nz * nz) - 1.0) > 1e-6 || !(ny > 0.0)) bad_n++;
            if (fabsf(accf(&U, v, 0) - x / d->extent[0]) > 1e-7f || fabsf(accf(&U, v, 1) - (1.0f - y / d->extent[1])) > 1e-7f)
                bad_uv++;
            for (int c = 0; c < 3; c++) {
                float p = accf(&P, v, c);
                if (p < lo[c]) lo[c] = p;
                if (p > hi[c]) hi[c] = p;
            }
        }
    CHECK_MSG(bad_pos == 0, "%d ground positions off the grid", bad_pos);
    CHECK_MSG(bad_n == 0, "%d ground normals not unit or not upward", bad_n);
    CHECK_MSG(bad_uv == 0, "%d ground uvs off", bad_uv);
    CHECK(lo[0] == 0.0f && hi[0] == d->extent[0] && lo[2] == -d->extent[1] && hi[2] == 0.0f);
    /* the renderer's split and winding: (a,b) (a+1,b) (a+1,b+1), (a,b) (a+1,b+1) (a,b+1) */
    int bad_idx = 0;
    for (int b = 0, t = 0; b <= h; b++)
        for (int a = 0; a <= w; a++, t += 6) {
            uint32_t v00 = (uint32_t)(b * vw + a), v10 = v00 + 1, v01 = v00 + (uint32_t)vw, v11 = v01 + 1;
            uint32_t want[6] = {v00, v10, v11, v00, v11, v01};
            for (int e = 0; e < 6; e++)
                if (acci(&I, t + e) != want[e]) bad_idx++;
        }
    CHECK_MSG(bad_idx == 0, "%d ground indices differ from the renderer's split", bad_idx);
    merged_free(&mg);
}

/* Heights of the GLB ground mesh under each instance: the triangle of its
 * cell, interpolated; equal to the instance's height to 1e-5 m. */
static void check_standing(const glb *g, const ur_scene_data *d, int plain)
{
    if (plain) return;
    merged mg;
    if (merge_mesh(g, 0, &mg)) {
        merged_free(&mg);
        CHECK_MSG(0, "ground: out of memory");
        return;
    }
    acc P = mg.P;
    int w = d->width, h = d->height, vw = w + 2;
    double worst = 0.0;
    int n_checked = 0;
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        const cJSON *n = node_named(g, ug_kind_name((ug_kind)k));
        const cJSON *at = cJSON_GetObjectItemCaseSensitive(
            cJSON_GetObjectItemCaseSensitive(cJSON_GetObjectItemCaseSensitive(n, "extensions"), "EXT_mesh_gpu_instancing"),
            "attributes");
        if (!at) continue;
        acc T = accessor(g, geti(at, "TRANSLATION", -1));
        for (int i = 0; i < T.count; i++) {
            double X = accf(&T, i, 0), Y = accf(&T, i, 1), Z = accf(&T, i, 2);
            double x = X, y = -Z;
            /* the cell: vertex columns a, a+1 around x */
            int a = 0, b = 0;
            while (a + 1 < w + 1 && accf(&P, a + 1, 0) <= x) a++;
            while (b + 1 < h + 1 && -accf(&P, (b + 1) * vw, 2) <= y) b++;
            double x0 = accf(&P, a, 0), x1 = accf(&P, a + 1, 0);
            double y0 = -accf(&P, b * vw, 2), y1 = -accf(&P, (b + 1) * vw, 2);
            double fx = (x - x0) / (x1 - x0), fy = (y - y0) / (y1 - y0);
            double h00 = accf(&P, b * vw + a, 1), h10 = accf(&P, b * vw + a + 1, 1);
            double h01 = accf(&P, (b + 1) * vw + a, 1), h11 = accf(&P, (b + 1) * vw + a + 1, 1);
            double z = fx >= fy ? h00 + (h10 - h00) * fx + (h11 - h10) * fy : h00 + (h11 - h01) * fx + (h01 - h00) * fy;
            double e = fabs(z - Y);
            if (e > worst) worst = e;
            n_checked++;
        }
    }
    CHECK_MSG(worst <= 1e-5, "an instance is %.3g m off the ground mesh", worst);
    printf("  %d instances on the ground mesh, worst %.2g m\n", n_checked, worst);
    merged_free(&mg);
}

static void check_leaf(const glb *g, const ur_scene_data *d)
{
    const cJSON *n = node_named(g, "leaf_layer");
    CHECK(n != NULL);
    int mesh = geti(n, "mesh", -1);
    CHECK(mesh == 1);
    if (mesh != 1) return;
    const cJSON *prim = mesh_prim(g, mesh);
    merged mg;
    if (merge_mesh(g, mesh, &mg)) {
        merged_free(&mg);
        CHECK_MSG(0, "leaf layer: out of memory");
        return;
    }
    acc P = mg.P, C = mg.C, U = mg.U, I = mg.I;
    CHECK(C.count == P.count && U.count == P.count && C.ctype == 5121 && C.normalized);
    CHECK_STR(C.type, "VEC4");
    CHECK(I.count % 6 == 0 && I.count > 0);
    int bad = 0;
    for (int t = 0; t < I.count; t++)
        if (acci(&I, t) >= (uint32_t)P.count) bad++;
    CHECK_MSG(bad == 0, "%d leaf indices out of range", bad);
    /* each vertex: at the leaf layer's height, uv = 1.6 (x, y), alpha <= the mask */
    int bad_v = 0;
    for (int v = 0; v < P.count; v++) {
        float x = accf(&P, v, 0), y = -accf(&P, v, 2), z = accf(&P, v, 1);
        int i = (int)floorf(x * (float)d->width / d->extent[0]), j = (int)floorf(y * (float)d->height / d->extent[1]);
        i = i < 0 ? 0 : (i >= d->width ? d->width - 1 : i);
        j = j < 0 ? 0 : (j >= d->height ? d->height - 1 : j);
        if (z != d->leaf_layer_map[(size_t)j * (size_t)d->width + (size_t)i]) bad_v++;
        if (fabsf(accf(&U, v, 0) - 1.6f * x) > 1e-5f || fabsf(accf(&U, v, 1) - 1.6f * y) > 1e-5f) bad_v++;
        float var = d->variant_map[(size_t)j * (size_t)d->width + (size_t)i];
        if (var <= 0.42f && C.p[v * 4 + 3] != 0) bad_v++;
    }
    CHECK_MSG(bad_v == 0, "%d leaf-layer vertices off", bad_v);
    const cJSON *mat = cJSON_GetArrayItem(arr(g, "materials"), geti(prim, "material", -1));
    CHECK_STR(gets_(mat, "alphaMode"), "MASK");
    CHECK_NEAR(cJSON_GetObjectItemCaseSensitive(mat, "alphaCutoff")->valuedouble, 0.6, 1e-7);
    CHECK(cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(mat, "doubleSided")));
    merged_free(&mg);
}

/* ------------------------------------------------------------ tests */

static void test_decompose(void)
{
    /* angles all round, non-uniform scales: T R S rebuilds M */
    for (int i = 0; i < 2000; i++) {
        double ang = -3.2 + 6.4 * (double)i / 1999.0;
        float m[16], t[3], q[4], s[3];
        trs_matrix(m, 1.0f + (float)i * 0.01f, -2.0f, 0.5f, ang, 0.2f + (float)(i % 7) * 0.3f, 0.5f + (float)(i % 5) * 0.4f);
        CHECK(ur_gltf_decompose(m, t, q, s) == 0);
        CHECK(q[0] == 0.0f && q[1] == 0.0f && q[3] >= 0.0f);
        CHECK(fabs(sqrt((double)q[2] * q[2] + (double)q[3] * q[3]) - 1.0) < 1e-7);
        double R[16];
        float qq[4] = {q[0], q[1], q[2], q[3]};
        compose(t, qq, s, R);
        for (int e = 0; e < 16; e++) CHECK_MSG(fabs(R[e] - (double)m[e]) <= 1e-6, "angle %g element %d", ang, e);
    }
    float m[16], t[3], q[4], s[3];
    trs_matrix(m, 0, 0, 0, 0.3, 1.0f, 1.0f);
    m[4] += 0.01f;   /* shear */
    CHECK(ur_gltf_decompose(m, t, q, s) == -1);
    trs_matrix(m, 0, 0, 0, 0.3, 1.0f, 1.0f);
    m[8] = 0.2f;   /* z axis tilted */
    CHECK(ur_gltf_decompose(m, t, q, s) == -1);
    trs_matrix(m, 0, 0, 0, 0.3, 1.0f, -1.0f);   /* mirrored */
    CHECK(ur_gltf_decompose(m, t, q, s) == -1);
    trs_matrix(m, 0, 0, 0, 0.3, 1.0f, 1.0f);
    m[3] = 0.5f;   /* projective */
    CHECK(ur_gltf_decompose(m, t, q, s) == -1);
    trs_matrix(m, 0, 0, 0, 0.3, 1.0f, 1.0f);
    m[13] = NAN;
    CHECK(ur_gltf_decompose(m, t, q, s) == -1);
    trs_matrix(m, 0, 0, 0, 0.3, 0.0f, 1.0f);   /* zero scale */
    CHECK(ur_gltf_decompose(m, t, q, s) == -1);
}

/* names: the scene's nodes in order (the meshes' names, then "camera") */
static void check_common(const glb *g, const ur_scene_data *d, int plain, const char *const *names, int expect_meshes)
{
    const cJSON *asset = arr(g, "asset");
    CHECK_STR(gets_(asset, "version"), "2.0");
    CHECK_STR(gets_(asset, "generator"), UG_GENERATOR_VERSION);
    const cJSON *ex = cJSON_GetObjectItemCaseSensitive(asset, "extras");
    CHECK_STR(gets_(ex, "format"), UR_GLTF_FORMAT);
    CHECK(geti(ex, "seed", -1) == 77);
    CHECK_STR(gets_(ex, "map"), "default");
    CHECK_STR(gets_(ex, "recipe"), "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef");
    CHECK(geti(ex, "instancing", -1) == !plain);
    CHECK(geti(ex, "texture", -1) == 512);
    const cJSON *sc = cJSON_GetArrayItem(arr(g, "scenes"), 0);
    CHECK(geti(g->json, "scene", -1) == 0);
    const cJSON *scn = cJSON_GetObjectItemCaseSensitive(sc, "nodes");
    CHECK(cJSON_GetArraySize(scn) == expect_meshes + 1);
    CHECK_STR(gets_(cJSON_GetObjectItemCaseSensitive(sc, "extras"), "format"), UR_GLTF_FORMAT);
    for (int i = 0; i <= expect_meshes; i++) {
        CHECK(cJSON_GetArrayItem(scn, i) && cJSON_GetArrayItem(scn, i)->valueint == i);
        CHECK_STR(gets_(cJSON_GetArrayItem(arr(g, "nodes"), i), "name"), names[i]);
        if (i < expect_meshes) {
            CHECK_STR(gets_(cJSON_GetArrayItem(arr(g, "meshes"), i), "name"), names[i]);
            CHECK_STR(gets_(cJSON_GetArrayItem(arr(g, "materials"), i), "name"), names[i]);
        }
    }
    const cJSON *used = arr(g, "extensionsUsed"), *req = arr(g, "extensionsRequired");
    if (plain) CHECK(!used && !req);
    else {
        CHECK(cJSON_GetArraySize(used) == 1 && cJSON_GetArraySize(req) == 1);
        CHECK_STR(cJSON_GetArrayItem(used, 0)->valuestring, "EXT_mesh_gpu_instancing");
    }
    CHECK(cJSON_GetArraySize(arr(g, "meshes")) == expect_meshes);
    CHECK(cJSON_GetArraySize(arr(g, "materials")) == expect_meshes);
    int nimages = cJSON_GetArraySize(arr(g, "images"));
    CHECK(cJSON_GetArraySize(arr(g, "textures")) == nimages);
    const cJSON *im;
    int ii = 0;
    cJSON_ArrayForEach(im, arr(g, "images"))
    {
        /* the ground a JPEG, the tile textures the assets' PNGs */
        CHECK_STR(gets_(im, "mimeType"), ii == 0 ? "image/jpeg" : "image/png");
        const cJSON *v = cJSON_GetArrayItem(arr(g, "bufferViews"), geti(im, "bufferView", -1));
        const uint8_t *p = g->bin + geti(v, "byteOffset", 0);
        CHECK(ii == 0 ? !memcmp(p, "\xFF\xD8\xFF", 3) : !memcmp(p, "\x89PNG\r\n\x1a\n", 8));
        ii++;
    }
    /* the ground image: the JPEG of the given 512 x 512 texels (settings as
     * ur_jpeg_encode.h says), decoding close to them */
    const cJSON *v0 = cJSON_GetArrayItem(arr(g, "bufferViews"), geti(cJSON_GetArrayItem(arr(g, "images"), 0), "bufferView", -1));
    const uint8_t *jp = g->bin + geti(v0, "byteOffset", 0);
    size_t jl = (size_t)geti(v0, "byteLength", 0);
    check_jpeg_markers(jp, jl, 512, 512);
    ug_image img;
    memset(&img, 0, sizeof img);
    char err[UG_ERR_SIZE];
    CHECK_MSG(ur_jpeg_decode(jp, jl, &img, err) == UG_OK, "%s", err);
    uint8_t *want = ground_image(512), *enc = NULL;
    size_t enc_len = 0;
    CHECK(ur_jpeg_encode_rgbx(want, 512, 512, 512 * 4, UR_JPEG_GROUND_QUALITY, &enc, &enc_len, err) == UG_OK);
    CHECK_MSG(enc && enc_len == jl && !memcmp(enc, jp, jl), "the ground image is ur_jpeg_encode_rgbx of the texels");
    free(enc);
    if (img.rgba) {
        CHECK(img.width == 512 && img.height == 512);
        double mean[3];
        int mx;
        image_diff(img.rgba, want, 512u * 512u, mean, &mx);
        CHECK_MSG(mean[0] < 1.5 && mean[1] < 1.5 && mean[2] < 3.0, "ground image: mean difference %.2f %.2f %.2f", mean[0],
                  mean[1], mean[2]);
    }
    free(want);
    ug_image_free(&img);
    /* every mesh: its material exists; every material metallic 0 roughness 1 */
    int nm = cJSON_GetArraySize(arr(g, "meshes"));
    for (int i = 0; i < nm; i++) {
        const cJSON *p = mesh_prim(g, i);
        CHECK(geti(p, "material", -1) == i);
        acc P = accessor(g, attr(p, "POSITION")), N = accessor(g, attr(p, "NORMAL")), I = accessor(g, geti(p, "indices", -1));
        CHECK(N.count == P.count && I.count % 3 == 0);
        for (int t = 0; t < I.count; t++) CHECK(acci(&I, t) < (uint32_t)P.count);
        for (int v = 0; v < N.count; v++) {
            double l = sqrt((double)accf(&N, v, 0) * accf(&N, v, 0) + (double)accf(&N, v, 1) * accf(&N, v, 1) +
                            (double)accf(&N, v, 2) * accf(&N, v, 2));
            CHECK(fabs(l - 1.0) < 1e-6);
        }
        const cJSON *pbr = cJSON_GetObjectItemCaseSensitive(cJSON_GetArrayItem(arr(g, "materials"), i), "pbrMetallicRoughness");
        CHECK(geti(pbr, "metallicFactor", -1) == 0 && geti(pbr, "roughnessFactor", -1) == 1);
    }
    /* the camera: at the eye, looking at the target */
    const cJSON *cam = node_named(g, "camera");
    CHECK(geti(cam, "camera", -1) == 0);
    ur_camera c = test_camera();   /* as the renderer draws it: after the camera rule */
    ur_camera_fit_ground(&c, d->height_map, d->width, d->height, d->extent);
    const cJSON *jt = cJSON_GetObjectItemCaseSensitive(cam, "translation"), *jr = cJSON_GetObjectItemCaseSensitive(cam, "rotation");
    CHECK((float)cJSON_GetArrayItem(jt, 0)->valuedouble == c.eye[0]);
    CHECK((float)cJSON_GetArrayItem(jt, 1)->valuedouble == c.eye[2]);
    CHECK((float)cJSON_GetArrayItem(jt, 2)->valuedouble == -c.eye[1]);
    float q[4], t0[3] = {0, 0, 0}, s1[3] = {1, 1, 1};
    for (int i = 0; i < 4; i++) q[i] = (float)cJSON_GetArrayItem(jr, i)->valuedouble;
    double R[16];
    compose(t0, q, s1, R);
    /* -Z of the camera, in z-up, along target - eye; +Y of the camera upward */
    double f[3] = {-R[8], R[10], -R[9]}, fw[3] = {c.target[0] - c.eye[0], c.target[1] - c.eye[1], c.target[2] - c.eye[2]};
    double fl = sqrt(fw[0] * fw[0] + fw[1] * fw[1] + fw[2] * fw[2]);
    for (int i = 0; i < 3; i++) CHECK_NEAR(f[i], fw[i] / fl, 1e-6);
    CHECK(R[5] > 0.0 && fabs(R[1]) < 1e-6);   /* camera +Y has positive world Y, camera +X level */
    const cJSON *persp = cJSON_GetObjectItemCaseSensitive(cJSON_GetArrayItem(arr(g, "cameras"), 0), "perspective");
    CHECK_NEAR(cJSON_GetObjectItemCaseSensitive(persp, "yfov")->valuedouble, 65.0 * 3.14159265358979 / 180.0, 1e-6);
    CHECK_NEAR(cJSON_GetObjectItemCaseSensitive(persp, "znear")->valuedouble, 0.1, 1e-7);
    CHECK_NEAR(cJSON_GetObjectItemCaseSensitive(persp, "zfar")->valuedouble, 50.0, 1e-7);
}

static void test_synthetic(void)
{
    synth s;
    synth_make(&s);
    ur_assets *a = test_assets();
    CHECK(a != NULL);
    if (!a) return;
    uint8_t *ground = ground_image(512);
    ur_camera cam = test_camera();
    char err[UG_ERR_SIZE] = "", hex[65];
    for (int plain = 0; plain <= 1; plain++) {
        uint8_t *out = NULL, *out2 = NULL;
        size_t len = 0, len2 = 0;
        CHECK_MSG(write_glb(&s.d, a, ground, plain, &cam, &out, &len, err) == UG_OK, "%s", err);
        CHECK(write_glb(&s.d, a, ground, plain, &cam, &out2, &len2, err) == UG_OK);
        CHECK_MSG(len == len2 && out && out2 && !memcmp(out, out2, len), "two writes differ");
        free(out2);
        /* camera NULL is the reference camera at t = 0 */
        out2 = NULL;
        CHECK(write_glb(&s.d, a, ground, plain, NULL, &out2, &len2, err) == UG_OK);
        CHECK_MSG(len == len2 && out && out2 && !memcmp(out, out2, len), "camera NULL is not the reference camera");
        free(out2);
        if (!out) continue;
        ug_sha256_hex(out, len, hex);
        const char *want = plain ? GOLDEN_PLAIN : GOLDEN_INSTANCED;
        CHECK_MSG(!strcmp(hex, want), "golden digest (%s): got %s", plain ? "plain" : "instancing", hex);
        glb g;
        if (glb_open(&g, out, len) == 0) {
            check_all_accessors(&g);
            /* meshes: ground, leaf layer, sapling, shrub, tree (no bushes) */
            static const char *const names[] = {"ground", "leaf_layer", "sapling", "shrub", "tree", "camera"};
            check_common(&g, &s.d, plain, names, 5);
            check_ground(&g, &s.d);
            check_leaf(&g, &s.d);
            check_instances(&g, &s.d, plain);
            check_standing(&g, &s.d, plain);
            /* materials: names, masks, sides */
            static const char *const mn[5] = {"ground", "leaf_layer", "sapling", "shrub", "tree"};
            for (int i = 0; i < 5; i++) {
                const cJSON *m = cJSON_GetArrayItem(arr(&g, "materials"), i);
                CHECK_STR(gets_(m, "name"), mn[i]);
                CHECK_STR(gets_(cJSON_GetArrayItem(arr(&g, "meshes"), i), "name"), mn[i]);
                int mask = i == 1 || i == 3;
                CHECK(mask == (gets_(m, "alphaMode") != NULL));
                CHECK(mask == cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(m, "doubleSided")));
            }
            const cJSON *shrub = cJSON_GetArrayItem(arr(&g, "materials"), 3);
            CHECK_NEAR(cJSON_GetObjectItemCaseSensitive(shrub, "alphaCutoff")->valuedouble, 0.5, 1e-9);
            /* the sapling: flat colour (92, 63, 83) decoded from sRGB, no texture coordinates */
            const cJSON *sap = cJSON_GetObjectItemCaseSensitive(cJSON_GetArrayItem(arr(&g, "materials"), 2), "pbrMetallicRoughness");
            const cJSON *bc = cJSON_GetObjectItemCaseSensitive(sap, "baseColorFactor");
            static const double srgb[3] = {92.0, 63.0, 83.0};
            for (int c = 0; c < 3; c++)
                CHECK_NEAR(cJSON_GetArrayItem(bc, c)->valuedouble, pow((srgb[c] / 255.0 + 0.055) / 1.055, 2.4), 1e-6);
            CHECK(attr(mesh_prim(&g, 2), "TEXCOORD_0") < 0);
            /* images: ground, leaf_bush (leaf layer), leaf_shrub, bark; samplers clamp then mirror */
            CHECK(cJSON_GetArraySize(arr(&g, "images")) == 4);
            CHECK(geti(cJSON_GetArrayItem(arr(&g, "samplers"), 0), "wrapS", 0) == 33071);
            CHECK(geti(cJSON_GetArrayItem(arr(&g, "samplers"), 1), "wrapS", 0) == 33648);
            int nodes = cJSON_GetArraySize(arr(&g, "nodes"));
            CHECK(nodes == 6 + (plain ? 2 + 1 + 6 : 0));
            glb_close(&g);
        } else {
            free(out);
        }
    }
    /* a scene without leaves: the leaf_layer node has no mesh */
    for (size_t i = 0; i < (size_t)s.w * (size_t)s.h; i++) s.var[i] = 0.2f;
    uint8_t *out = NULL;
    size_t len = 0;
    CHECK(write_glb(&s.d, a, ground, 0, &cam, &out, &len, err) == UG_OK);
    glb g;
    if (out && glb_open(&g, out, len) == 0) {
        CHECK(node_named(&g, "leaf_layer") == NULL && mesh_named(&g, "leaf_layer") < 0);
        CHECK(cJSON_GetArraySize(arr(&g, "meshes")) == 4);
        CHECK(cJSON_GetArraySize(arr(&g, "nodes")) == 5);
        CHECK(geti(node_named(&g, "tree"), "mesh", -1) == 3);
        CHECK(geti(node_named(&g, "camera"), "camera", -1) == 0);
        check_all_accessors(&g);
        check_instances(&g, &s.d, 0);
        glb_close(&g);
    }
    free(ground);
    ur_assets_destroy(a);
    synth_free(&s);
}

static void test_errors(void)
{
    synth s;
    synth_make(&s);
    ur_assets *a = test_assets();
    if (!a) return;
    uint8_t *ground = ground_image(512), *out = (uint8_t *)1;
    size_t len = 1;
    char err[UG_ERR_SIZE];
    ur_camera cam = test_camera();
    ur_gltf_desc d = {.scene = &s.d, .assets = a, .ground_rgba = ground, .opt = {.texture = 512}};
#define EXPECT(status, what)                                                                  \
    do {                                                                                      \
        err[0] = 0;                                                                           \
        CHECK_MSG(ur_gltf_write(&d, &out, &len, err) == (status) && out == NULL && len == 0,  \
                  "%s", what);                                                                \
        CHECK_MSG(err[0] != 0, "%s: no message", what);                                       \
        d = (ur_gltf_desc){.scene = &s.d, .assets = a, .ground_rgba = ground, .opt = {.texture = 512}}; \
    } while (0)
    d.opt.texture = 511;
    EXPECT(UG_ERR_INVALID, "texture 511");
    d.opt.texture = 4097;
    EXPECT(UG_ERR_INVALID, "texture 4097");
    d.opt.plain_nodes = 2;
    EXPECT(UG_ERR_INVALID, "plain_nodes 2");
    d.opt.map_id = "DEFAULT";
    EXPECT(UG_ERR_INVALID, "map id DEFAULT");
    d.opt.recipe_id = "abc\"";
    EXPECT(UG_ERR_INVALID, "recipe id with a quote");
    d.opt.map_id = "0123456789ABCDEF0123456789abcdef0123456789abcdef0123456789abcdef";
    EXPECT(UG_ERR_INVALID, "upper-case hex id");
    d.scene = NULL;
    EXPECT(UG_ERR_INVALID, "no scene");
    d.assets = NULL;
    EXPECT(UG_ERR_INVALID, "no assets");
    d.ground_rgba = NULL;
    EXPECT(UG_ERR_INVALID, "no ground");
    ur_camera bad = cam;
    bad.fov_y_deg = 0.0f;
    d.opt.camera = &bad;
    EXPECT(UG_ERR_INVALID, "bad camera");
    s.hm[3] = NAN;
    EXPECT(UG_ERR_INVALID, "NaN height");
    s.hm[3] = 0.0f;
    s.leaf[4] = INFINITY;
    EXPECT(UG_ERR_INVALID, "infinite leaf height");
    s.leaf[4] = 0.0f;
    s.mat[UG_TREE][4] += 0.2f;   /* shear */
    EXPECT(UG_ERR_INVALID, "sheared tree");
    CHECK(strstr(err, "tree instance 0") != NULL);
    s.mat[UG_TREE][4] -= 0.2f;
    s.d.foliage[UG_BUSH].count = 3;   /* no matrices */
    EXPECT(UG_ERR_INVALID, "count without matrices");
    s.d.foliage[UG_BUSH].count = UG_MAX_INSTANCES + 1;
    EXPECT(UG_ERR_INVALID, "too many instances");
    s.d.foliage[UG_BUSH].count = 0;
    s.d.width = 0;
    EXPECT(UG_ERR_INVALID, "grid 0");
    s.d.width = s.w;
    s.d.extent[0] = -1.0f;
    EXPECT(UG_ERR_INVALID, "negative extent");
    s.d.extent[0] = s.extent[0];
    CHECK(ur_gltf_write(NULL, &out, &len, err) == UG_ERR_INVALID);
    /* and it still works */
    CHECK(ur_gltf_write(&d, &out, &len, err) == UG_OK && out && len > 0);
    free(out);
#undef EXPECT
    free(ground);
    ur_assets_destroy(a);
    synth_free(&s);
}

/* The default scene (seed 13) with the generated assets. */
static void test_default_scene(void)
{
    char err[UG_ERR_SIZE];
    ug_scene *sc = NULL;
    ug_generate_desc gd = {.seed = 13, .threads = 2};
    size_t map_len;
    const uint8_t *png = ug_default_map_png(&map_len);
    ug_image map;
    CHECK(ug_png_decode(png, map_len, &map, err) == UG_OK);
    gd.map = &map;
    CHECK_MSG(ug_scene_generate(&gd, &sc, err) == UG_OK, "%s", err);
    ug_image_free(&map);
    ur_assets *a = ur_assets_create(NULL, err);
    CHECK_MSG(a != NULL, "%s", err);
    if (!sc || !a) {
        ug_scene_destroy(sc);
        ur_assets_destroy(a);
        return;
    }
    ur_scene_data d;
    ur_scene_data_from_ug(&d, sc);
    uint8_t *ground = ground_image(512);
    ur_camera cam = test_camera();
    for (int plain = 0; plain <= 1; plain++) {
        uint8_t *out = NULL;
        size_t len = 0;
        CHECK_MSG(write_glb(&d, a, ground, plain, &cam, &out, &len, err) == UG_OK, "%s", err);
        printf("  seed 13, %s: %zu bytes\n", plain ? "plain nodes" : "instancing", len);
        glb g;
        if (out && glb_open(&g, out, len) == 0) {
            check_all_accessors(&g);
            static const char *const names[] = {"ground", "leaf_layer", "sapling", "bush", "shrub", "tree", "camera"};
            check_common(&g, &d, plain, names, 6);
            check_ground(&g, &d);
            check_leaf(&g, &d);
            check_instances(&g, &d, plain);
            check_standing(&g, &d, plain);
            int total = 0;
            for (int k = 0; k < UG_KIND_COUNT; k++) total += d.foliage[k].count;
            CHECK(cJSON_GetArraySize(arr(&g, "nodes")) == 7 + (plain ? total : 0));
            glb_close(&g);
        }
    }
    free(ground);
    ur_assets_destroy(a);
    ug_scene_destroy(sc);
}

int main(void)
{
    RUN(test_jpeg_encode);
    RUN(test_decompose);
    RUN(test_synthetic);
    RUN(test_errors);
    RUN(test_default_scene);
    return REPORT();
}
