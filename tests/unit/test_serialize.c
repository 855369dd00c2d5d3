/* test_serialize.c - blob byte layouts (docs/formats.md), height.png
 * quantisation, the manifest, SHA-256, and golden digests of every blob and
 * the manifest of generated scenes (with and without the default map). */
#include <cjson/cJSON.h>
#include <png.h>
#include <stdint.h>

#include "check.h"
#include "ug.h"

static float f32le(const uint8_t *p)
{
    uint32_t u = (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
    float f;
    memcpy(&f, &u, 4);
    return f;
}

/* A hand-made 3 x 2 scene with two trees. */
static float hm[6] = {0.0f, 1.0f, 2.0f, -1.5f, 0.25f, 1e-3f};
static float vm[6] = {0.0f, 0.2f, 0.4f, 0.6f, 0.8f, 1.0f};
static float lm[6] = {0.1f, 1.1f, 2.1f, -1.4f, 0.35f, 0.101f};
static float mats[32];

static ug_scene small_scene(void)
{
    ug_scene s;
    memset(&s, 0, sizeof s);
    s.seed = 4000000000u;
    s.extent[0] = 15.0f;
    s.extent[1] = 10.0f;
    s.width = 3;
    s.height = 2;
    s.height_map = hm;
    s.variant_map = vm;
    s.leaf_layer_map = lm;
    s.height_min = -1.5f;
    s.height_max = 2.0f;
    for (int i = 0; i < 32; i++)
        mats[i] = (float)i * 0.5f - 3.0f;
    s.foliage[UG_TREE].count = 2;
    s.foliage[UG_TREE].matrices = mats;
    return s;
}

static void test_blob_names(void)
{
    CHECK_STR(ug_blob_name(UG_BLOB_HEIGHT_F32), "height.f32");
    CHECK_STR(ug_blob_name(UG_BLOB_VARIANT_F32), "variant.f32");
    CHECK_STR(ug_blob_name(UG_BLOB_LEAF_LAYER_F32), "leaf_layer.f32");
    CHECK_STR(ug_blob_name(UG_BLOB_HEIGHT_PNG), "height.png");
    CHECK_STR(ug_blob_name((ug_blob)(UG_BLOB_INSTANCES + UG_SAPLING)), "instances/sapling.bin");
    CHECK_STR(ug_blob_name((ug_blob)(UG_BLOB_INSTANCES + UG_TREE)), "instances/tree.bin");
    CHECK(ug_blob_name(UG_BLOB_COUNT) == NULL);
}

static void test_grid_and_instance_bytes(void)
{
    ug_scene s = small_scene();
    uint8_t *d = NULL;
    size_t n = 0;
    char err[UG_ERR_SIZE];
    CHECK(ug_scene_blob(&s, UG_BLOB_HEIGHT_F32, &d, &n, err) == UG_OK);
    CHECK(n == 6 * 4);
    /* 1.0f = 0x3f800000 little-endian at sample (1, 0) */
    static const uint8_t one[4] = {0x00, 0x00, 0x80, 0x3f};
    CHECK(d && !memcmp(d + 4, one, 4));
    /* -1.5f = 0xbfc00000 at sample (0, 1) = index 3 (row-major, j * width + i) */
    static const uint8_t m15[4] = {0x00, 0x00, 0xc0, 0xbf};
    CHECK(d && !memcmp(d + 12, m15, 4));
    for (int i = 0; d && i < 6; i++)
        CHECK(f32le(d + 4 * i) == hm[i]);
    free(d);
    CHECK(ug_scene_blob(&s, UG_BLOB_VARIANT_F32, &d, &n, err) == UG_OK);
    CHECK(n == 24 && f32le(d + 20) == 1.0f && f32le(d + 4) == 0.2f);
    free(d);
    CHECK(ug_scene_blob(&s, UG_BLOB_LEAF_LAYER_F32, &d, &n, err) == UG_OK);
    CHECK(n == 24 && f32le(d + 16) == 0.35f);
    free(d);
    CHECK(ug_scene_blob(&s, (ug_blob)(UG_BLOB_INSTANCES + UG_TREE), &d, &n, err) == UG_OK);
    CHECK(n == 2 * 64);
    for (int i = 0; d && i < 32; i++)
        CHECK(f32le(d + 4 * i) == mats[i]);
    free(d);
    /* empty instance set: zero bytes, still a valid pointer */
    CHECK(ug_scene_blob(&s, (ug_blob)(UG_BLOB_INSTANCES + UG_BUSH), &d, &n, err) == UG_OK);
    CHECK(n == 0 && d != NULL);
    free(d);
    /* bad arguments */
    CHECK(ug_scene_blob(NULL, UG_BLOB_HEIGHT_F32, &d, &n, err) == UG_ERR_INVALID);
    CHECK(ug_scene_blob(&s, UG_BLOB_COUNT, &d, &n, err) == UG_ERR_INVALID);
    s.foliage[UG_SHRUB].count = 3; /* no matrices */
    CHECK(ug_scene_blob(&s, (ug_blob)(UG_BLOB_INSTANCES + UG_SHRUB), &d, &n, err) ==
          UG_ERR_INVALID);
    CHECK(d == NULL && n == 0);
}

typedef struct rd {
    const uint8_t *d;
    size_t n, pos;
} rd;

static void rd_cb(png_structp png, png_bytep out, png_size_t n)
{
    rd *r = png_get_io_ptr(png);
    if (n > r->n - r->pos)
        png_error(png, "eof");
    memcpy(out, r->d + r->pos, n);
    r->pos += n;
}

/* Decode a 16-bit gray PNG into px (w*h, top row first) and its offset/scale text. */
static int read_gray16(const uint8_t *d, size_t n, uint16_t *px, int w, int h, double *offset,
                       double *scale)
{
    rd r = {d, n, 0};
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(png);
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_read_struct(&png, &info, NULL);
        return -1;
    }
    png_set_read_fn(png, &r, rd_cb);
    png_read_info(png, info);
    if ((int)png_get_image_width(png, info) != w || (int)png_get_image_height(png, info) != h ||
        png_get_bit_depth(png, info) != 16 || png_get_color_type(png, info) != PNG_COLOR_TYPE_GRAY)
        png_error(png, "layout");
    uint8_t row[2 * 2048];
    for (int y = 0; y < h; y++) {
        png_read_row(png, row, NULL);
        for (int x = 0; x < w; x++)
            px[y * w + x] = (uint16_t)(row[2 * x] << 8 | row[2 * x + 1]);
    }
    png_read_end(png, info);
    png_textp t = NULL;
    int nt = png_get_text(png, info, &t, NULL);
    int found = 0;
    for (int i = 0; i < nt; i++) {
        if (!strcmp(t[i].key, "understory:offset"))
            *offset = strtod(t[i].text, NULL), found |= 1;
        if (!strcmp(t[i].key, "understory:scale"))
            *scale = strtod(t[i].text, NULL), found |= 2;
    }
    png_destroy_read_struct(&png, &info, NULL);
    return found == 3 ? 0 : -2;
}

static void test_height_png(void)
{
    ug_scene s = small_scene();
    uint8_t *d = NULL;
    size_t n = 0;
    char err[UG_ERR_SIZE] = "";
    CHECK_MSG(ug_scene_blob(&s, UG_BLOB_HEIGHT_PNG, &d, &n, err) == UG_OK, "%s", err);
    uint16_t px[6];
    double off = 0, scale = 0;
    CHECK(read_gray16(d, n, px, 3, 2, &off, &scale) == 0);
    CHECK(off == -1.5);
    CHECK_NEAR(scale, 3.5 / 65535.0, 1e-12);
    /* PNG row 0 is the far edge: grid row j = 1 */
    CHECK(px[0] == 0);         /* -1.5 = min */
    CHECK(px[2 + 3] == 65535); /* 2.0 = max at grid (2, 0) */
    for (int r = 0; r < 2; r++)
        for (int i = 0; i < 3; i++) {
            double h = hm[(1 - r) * 3 + i];
            CHECK_NEAR(off + px[r * 3 + i] * scale, h, scale * 0.51);
        }
    free(d);
    /* A flat scene: scale 0, every sample 0, height = offset. */
    float flat[6] = {0.75f, 0.75f, 0.75f, 0.75f, 0.75f, 0.75f};
    s.height_map = flat;
    s.height_min = s.height_max = 0.75f;
    CHECK(ug_scene_blob(&s, UG_BLOB_HEIGHT_PNG, &d, &n, err) == UG_OK);
    CHECK(read_gray16(d, n, px, 3, 2, &off, &scale) == 0);
    CHECK(off == 0.75 && scale == 0.0);
    for (int i = 0; i < 6; i++)
        CHECK(px[i] == 0);
    free(d);
}

static void test_manifest(void)
{
    ug_scene s = small_scene();
    char *m = ug_manifest_json(&s, "default", "abc", "/v1/scenes/4000000000/", "?map=default");
    CHECK(m != NULL);
    cJSON *j = cJSON_Parse(m);
    CHECK(j != NULL);
    static const char *order[] = {"generator", "seed",   "map",     "recipe", "extent", "grids",
                                  "height_png", "foliage", "camera", "sky"};
    int k = 0;
    for (cJSON *c = j ? j->child : NULL; c; c = c->next, k++)
        CHECK_MSG(k < 10 && !strcmp(c->string, order[k]), "key %d is %s", k, c->string);
    CHECK(k == 10);
    CHECK_STR(cJSON_GetObjectItem(j, "generator")->valuestring, UG_GENERATOR_VERSION);
    CHECK(cJSON_GetObjectItem(j, "seed")->valuedouble == 4000000000.0);
    CHECK(strstr(m, "\"seed\":\t4000000000,") != NULL);
    CHECK_STR(cJSON_GetObjectItem(j, "map")->valuestring, "default");
    CHECK_STR(cJSON_GetObjectItem(j, "recipe")->valuestring, "abc");
    cJSON *ext = cJSON_GetObjectItem(j, "extent");
    CHECK(cJSON_GetArraySize(ext) == 2 && cJSON_GetArrayItem(ext, 1)->valuedouble == 10.0);
    cJSON *h = cJSON_GetObjectItem(cJSON_GetObjectItem(j, "grids"), "height");
    CHECK(cJSON_GetObjectItem(h, "width")->valueint == 3);
    CHECK(cJSON_GetObjectItem(h, "height")->valueint == 2);
    CHECK(cJSON_GetObjectItem(h, "bytes")->valueint == 24);
    CHECK_STR(cJSON_GetObjectItem(h, "format")->valuestring, "float32le");
    CHECK_STR(cJSON_GetObjectItem(h, "url")->valuestring,
              "/v1/scenes/4000000000/height.f32?map=default");
    cJSON *ll = cJSON_GetObjectItem(cJSON_GetObjectItem(j, "grids"), "leaf_layer");
    CHECK_STR(cJSON_GetObjectItem(ll, "url")->valuestring,
              "/v1/scenes/4000000000/leaf_layer.f32?map=default");
    cJSON *hp = cJSON_GetObjectItem(j, "height_png");
    CHECK(cJSON_GetObjectItem(hp, "bit_depth")->valueint == 16);
    CHECK(cJSON_GetObjectItem(hp, "offset")->valuedouble == -1.5);
    CHECK((float)cJSON_GetObjectItem(hp, "scale")->valuedouble == (float)(3.5 / 65535.0));
    cJSON *fol = cJSON_GetObjectItem(j, "foliage");
    CHECK(cJSON_GetArraySize(fol) == UG_KIND_COUNT);
    cJSON *tree = cJSON_GetArrayItem(fol, UG_TREE);
    CHECK_STR(cJSON_GetObjectItem(tree, "kind")->valuestring, "tree");
    CHECK(cJSON_GetObjectItem(tree, "count")->valueint == 2);
    CHECK(cJSON_GetObjectItem(tree, "stride")->valueint == 64);
    CHECK_STR(cJSON_GetObjectItem(tree, "url")->valuestring,
              "/v1/scenes/4000000000/instances/tree.bin?map=default");
    cJSON *cam = cJSON_GetObjectItem(j, "camera");
    CHECK(cJSON_GetArrayItem(cJSON_GetObjectItem(cam, "eye"), 2)->valuedouble == 2.0);
    CHECK((float)cJSON_GetArrayItem(cJSON_GetObjectItem(cam, "target"), 2)->valuedouble == 0.3f);
    CHECK(cJSON_GetObjectItem(cam, "fov_y_deg")->valuedouble == 65.0);
    CHECK(strstr(m, "\"near\":\t0.1,") != NULL);
    cJSON *bob = cJSON_GetObjectItem(cam, "bob");
    CHECK((float)cJSON_GetArrayItem(cJSON_GetObjectItem(bob, "frequency"), 1)->valuedouble ==
          0.33f);
    cJSON *sky = cJSON_GetObjectItem(j, "sky");
    CHECK(cJSON_GetArrayItem(sky, 0)->valueint == 186 && cJSON_GetArrayItem(sky, 2)->valueint == 222);
    cJSON_Delete(j);
    /* plain file urls */
    char *f = ug_manifest_json(&s, "default", "default", "", "");
    CHECK(f && strstr(f, "\"url\":\t\"instances/bush.bin\"") != NULL);
    CHECK(f && f[strlen(f) - 1] == '\n');
    free(f);
    /* the service's manifest: the same bytes up to "sky", then "glb" */
    char *sv = ug_manifest_json_served(&s, "default", "abc", "/v1/scenes/4000000000/", "?map=default");
    CHECK(sv != NULL);
    if (sv && m) {
        const char *at = strstr(m, "\t\"sky\":");
        size_t upto = at ? (size_t)(strchr(at, ']') - m) + 1 : 0;
        CHECK(upto > 0 && !strncmp(sv, m, upto));
        CHECK(!strcmp(sv + upto, ",\n\t\"glb\":\t{\n\t\t\"url\":\t\"/v1/scenes/4000000000/scene.glb?map=default\","
                                 "\n\t\t\"type\":\t\"model/gltf-binary\"\n\t}\n}\n"));
        cJSON *js = cJSON_Parse(sv);
        CHECK(js && !strcmp(js->child->string, "generator"));
        cJSON *last = js ? js->child : NULL;
        while (last && last->next) last = last->next;
        CHECK(last && !strcmp(last->string, "glb"));
        cJSON_Delete(js);
    }
    free(sv);
    free(m);
    CHECK(ug_manifest_json(NULL, "a", "b", "", "") == NULL);
    CHECK(ug_manifest_json_served(NULL, "a", "b", "", "") == NULL);
}

static void test_sha256(void)
{
    char h[65];
    ug_sha256_hex("", 0, h);
    CHECK_STR(h, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    ug_sha256_hex("abc", 3, h);
    CHECK_STR(h, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

/* ------------------------------------------------------------ golden */

typedef struct golden {
    uint32_t seed;
    int with_map;
    const char *digest[UG_BLOB_COUNT + 1]; /* blobs, then the manifest */
} golden;

#include "test_serialize_golden.h"

static void digests(uint32_t seed, int with_map, int threads, char out[UG_BLOB_COUNT + 1][65])
{
    ug_image map = {0};
    char err[UG_ERR_SIZE] = "";
    if (with_map) {
        size_t n = 0;
        const uint8_t *png = ug_default_map_png(&n);
        CHECK(ug_png_decode(png, n, &map, err) == UG_OK);
    }
    ug_generate_desc desc = {.seed = seed, .map = with_map ? &map : NULL, .threads = threads};
    ug_scene *s = NULL;
    CHECK_MSG(ug_scene_generate(&desc, &s, err) == UG_OK, "%s", err);
    for (int b = 0; s && b < UG_BLOB_COUNT; b++) {
        uint8_t *d = NULL;
        size_t n = 0;
        CHECK(ug_scene_blob(s, (ug_blob)b, &d, &n, err) == UG_OK);
        ug_sha256_hex(d, n, out[b]);
        free(d);
    }
    char *m = s ? ug_manifest_json(s, with_map ? "default" : "flat", "default", "", "") : NULL;
    ug_sha256_hex(m ? m : "", m ? strlen(m) : 0, out[UG_BLOB_COUNT]);
    free(m);
    ug_scene_destroy(s);
    ug_image_free(&map);
}

static void test_golden_digests(void)
{
    int print = getenv("UNDERSTORY_PRINT_GOLDEN") != NULL;
    for (size_t g = 0; g < sizeof goldens / sizeof goldens[0]; g++) {
        char d[UG_BLOB_COUNT + 1][65], d2[UG_BLOB_COUNT + 1][65];
        digests(goldens[g].seed, goldens[g].with_map, 1, d);
        digests(goldens[g].seed, goldens[g].with_map, 3, d2);
        if (print) {
            printf("    {%uu, %d, {\n", (unsigned)goldens[g].seed, goldens[g].with_map);
            for (int b = 0; b <= UG_BLOB_COUNT; b++)
                printf("        \"%s\",\n", d[b]);
            printf("    }},\n");
        }
        for (int b = 0; b <= UG_BLOB_COUNT; b++) {
            const char *name = b < UG_BLOB_COUNT ? ug_blob_name((ug_blob)b) : "manifest.json";
            CHECK_MSG(!strcmp(d[b], goldens[g].digest[b]),
                      "seed %u %s map: %s digest %s, golden %s", (unsigned)goldens[g].seed,
                      goldens[g].with_map ? "default" : "no", name, d[b], goldens[g].digest[b]);
            CHECK_MSG(!strcmp(d[b], d2[b]), "seed %u: %s differs with 3 threads",
                      (unsigned)goldens[g].seed, name);
        }
    }
}

int main(void)
{
    RUN(test_blob_names);
    RUN(test_grid_and_instance_bytes);
    RUN(test_height_png);
    RUN(test_manifest);
    RUN(test_sha256);
    RUN(test_golden_digests);
    return REPORT();
}
