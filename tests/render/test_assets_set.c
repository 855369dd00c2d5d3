/* test_assets_set.c - asset sets and their cache, without GL
 * (render/ur_assetset.h, ur_asset_cache.h): files fetched by id through the
 * callback from an in-memory store made here (textures and models generated
 * by the test), fallback to the built-in slots, every slot rule and failure
 * with its status and the slot named, the model warnings (size, origin,
 * floating, buried, Y-up, degenerate), the upload check, and the cache:
 * sharing between sets, byte and entry bounds with LRU eviction, entries in
 * use never evicted, idle expiry, one decode under concurrent builds. */
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "check.h"
#include "jpeg_enc.h"
#include "ug.h"
#include "ur_assetset.h"

/* ------------------------------------------------------------ a store */

#define STORE_MAX 64
static struct {
    char id[65];
    uint8_t *data;
    size_t len;
} store[STORE_MAX];
static int nstore;
static int fetches, fetch_down, fetch_delay_ms;
static pthread_mutex_t fetch_lock = PTHREAD_MUTEX_INITIALIZER;

static const char *put(const void *data, size_t len)
{
    char id[65];
    ug_sha256_hex(data, len, id);
    for (int i = 0; i < nstore; i++)
        if (!strcmp(store[i].id, id)) return store[i].id;
    memcpy(store[nstore].id, id, 65);
    store[nstore].data = malloc(len);
    memcpy(store[nstore].data, data, len);
    store[nstore].len = len;
    return store[nstore++].id;
}

static int fetch(void *user, const char *id, uint8_t **data, size_t *len, char *err)
{
    (void)user;
    pthread_mutex_lock(&fetch_lock);
    fetches++;
    int down = fetch_down;
    pthread_mutex_unlock(&fetch_lock);
    if (fetch_delay_ms) usleep((useconds_t)fetch_delay_ms * 1000);
    if (down) {
        snprintf(err, 256, "store unavailable");
        return -1;
    }
    for (int i = 0; i < nstore; i++)
        if (!strcmp(store[i].id, id)) {
            *data = malloc(store[i].len);
            memcpy(*data, store[i].data, store[i].len);
            *len = store[i].len;
            return 0;
        }
    return 1;
}

/* ------------------------------------------------------------ files */

/* A w x h PNG: colour (r, g, b) with alpha `a`, or a checkerboard of
 * alpha 255 / 0 when a < 0 (a leaf mask: half transparent). */
static const char *png(int w, int h, int r, int g, int b, int a)
{
    uint8_t *px = malloc((size_t)w * (size_t)h * 4);
    for (int i = 0; i < w * h; i++) {
        px[i * 4] = (uint8_t)r;
        px[i * 4 + 1] = (uint8_t)g;
        px[i * 4 + 2] = (uint8_t)b;
        px[i * 4 + 3] = (uint8_t)(a >= 0 ? a : (((i % w) / 2 + (i / w) / 2) % 2 ? 255 : 0));
    }
    uint8_t *out;
    size_t len;
    char err[UG_ERR_SIZE];
    CHECK(ug_png_encode_rgba8(px, w, h, w * 4, 6, -1, &out, &len, err) == UG_OK);
    const char *id = put(out, len);
    free(out);
    free(px);
    return id;
}

static const char *jpeg(int w, int h)
{
    unsigned char *px = malloc((size_t)w * (size_t)h * 3);
    memset(px, 120, (size_t)w * (size_t)h * 3);
    size_t len;
    unsigned char *j = jpeg_encode(px, w, h, NULL, &len);
    const char *id = put(j, len);
    free(j);
    free(px);
    return id;
}

/* An axis-aligned box x0..x1, y0..y1, z0..z1 as 6 quads (+ extra lines). */
static const char *box(float x0, float x1, float y0, float y1, float z0, float z1, const char *extra)
{
    char t[2048];
    int o = snprintf(t, sizeof t, "o Box\nusemtl Bark\n");
    for (int i = 0; i < 8; i++)
        o += snprintf(t + o, sizeof t - (size_t)o, "v %g %g %g\n", (double)(i & 1 ? x1 : x0), (double)(i & 2 ? y1 : y0),
                      (double)(i & 4 ? z1 : z0));
    o += snprintf(t + o, sizeof t - (size_t)o,
                  "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                  "f 1/1 3/2 4/3 2/4\nf 5/1 6/2 8/3 7/4\nf 1/1 2/2 6/3 5/4\n"
                  "f 3/1 7/2 8/3 4/4\nf 1/1 5/2 7/3 3/4\nf 2/1 4/2 8/3 6/4\n%s",
                  extra ? extra : "");
    return put(t, (size_t)o);
}

static void set_id(char dst[65], const char *id)
{
    memcpy(dst, id, 65);
}

static int build(ur_asset_cache *cache, const ur_pack *p, ur_assetset **s, ur_assetset_report *rep, char *err)
{
    ur_assetset_desc d = {.pack = p, .fetch = fetch, .cache = cache};
    return ur_assetset_create(&d, s, rep, err);
}

/* ------------------------------------------------------------ tests */

static void test_fallback(void)
{
    ur_pack p;
    ur_pack_init(&p);
    set_id(p.texture[3], png(8, 8, 255, 0, 0, 255));
    set_id(p.model[3].file, box(-0.3f, 0.3f, -0.3f, 0.3f, -0.4f, 6.5f, NULL));
    ur_assetset *s = NULL;
    ur_assetset_report rep;
    char err[UG_ERR_SIZE] = "";
    CHECK_MSG(build(NULL, &p, &s, &rep, err) == UR_ASSET_OK, "%s", err);
    if (!s) return;
    char id[65];
    CHECK(ur_pack_id(&p, id) == 0);
    CHECK_STR(ur_assetset_id(s), id);
    ug_image img;
    CHECK(ur_assetset_image(s, 3, &img) == 1 && img.width == 8 && img.rgba[0] == 255 && img.rgba[1] == 0);
    for (int i = 0; i < UR_PACK_TEXTURES; i++)
        if (i != 3) CHECK_MSG(ur_assetset_image(s, i, &img) == 0 && !img.rgba, "texture %d not built-in", i);
    const float *v;
    const uint32_t *ix;
    int nv, ni;
    CHECK(ur_assetset_model(s, 3, &v, &nv, &ix, &ni) == 1 && ni == 36 && nv > 0);
    for (int k = 0; k < 3; k++) CHECK(ur_assetset_model(s, k, NULL, NULL, NULL, NULL) == 0);
    CHECK(rep.texture[3].kind == UR_FILE_PNG && rep.texture[3].width == 8 && rep.texture[0].kind == UR_FILE_UNKNOWN);
    CHECK(rep.model[3].triangles == 12 && rep.model[3].vertices == 24);   /* 6 faces x 4 corners (flat normals) */
    CHECK_MSG(rep.warning_count == 0, "%d warnings: %s", rep.warning_count, rep.warning[0].message);
    CHECK(rep.cache_misses == 2 && rep.cache_hits == 0);
    CHECK(ur_assetset_retain(s) == s);
    ur_assetset_release(s);
    CHECK_STR(ur_assetset_id(s), id);   /* still alive: one reference left */
    ur_assetset_release(s);
    ur_assetset_release(NULL);
    /* the empty pack needs no fetch */
    ur_pack e;
    ur_pack_init(&e);
    ur_assetset_desc d = {.pack = &e};
    CHECK(ur_assetset_create(&d, &s, NULL, err) == UR_ASSET_OK && s);
    CHECK(ur_assetset_image(s, 0, NULL) == 0);
    ur_assetset_release(s);
}

static void expect_fail(const ur_pack *p, int status, const char *slot, const char *msg)
{
    ur_assetset *s = (ur_assetset *)1;
    ur_assetset_report rep;
    char err[UG_ERR_SIZE] = "";
    int st = build(NULL, p, &s, &rep, err);
    CHECK_MSG(st == status && s == NULL && strstr(err, msg), "status %d (want %d), \"%s\" (want \"%s\")", st, status,
              err, msg);
    CHECK_MSG(!strcmp(rep.failed_slot, slot), "failed slot \"%s\", want \"%s\"", rep.failed_slot, slot);
}

static void test_slot_rules(void)
{
    ur_pack p;
    ur_pack_init(&p);
    set_id(p.texture[4], jpeg(16, 16));
    expect_fail(&p, UR_ASSET_BAD_FILE, "textures.leaf_bush", "JPEG, which has no alpha");
    set_id(p.texture[4], png(16, 16, 0, 200, 0, 255));
    expect_fail(&p, UR_ASSET_BAD_FILE, "textures.leaf_bush", "0.0% of the texels are transparent");
    ur_pack_init(&p);
    set_id(p.texture[5], png(16, 16, 0, 200, 0, 0));
    expect_fail(&p, UR_ASSET_BAD_FILE, "textures.leaf_shrub", "100.0% of the texels are transparent");
    ur_pack_init(&p);
    set_id(p.texture[0], box(0, 1, 0, 1, 0, 1, NULL));
    expect_fail(&p, UR_ASSET_BAD_FILE, "textures.moss", "not a PNG or JPEG image");
    ur_pack_init(&p);
    set_id(p.model[1].file, png(4, 4, 1, 2, 3, 255));
    expect_fail(&p, UR_ASSET_BAD_FILE, "models.bush", "is a PNG image, not an OBJ model");
    set_id(p.model[1].file, put("v 0 0 0\nv 1 0 0\nf 1 2 3\n", 24));
    expect_fail(&p, UR_ASSET_BAD_FILE, "models.bush", "OBJ line 3: v index 3 out of range");
    set_id(p.model[1].file, "0000000000000000000000000000000000000000000000000000000000000000");
    expect_fail(&p, UR_ASSET_MISSING, "models.bush", "no file with id 0000");
    set_id(p.model[1].file, box(-0.1f, 0.1f, -0.1f, 0.1f, 0, 0.1f, NULL));
    fetch_down = 1;
    expect_fail(&p, UR_ASSET_UNAVAILABLE, "models.bush", "store unavailable");
    fetch_down = 0;
    p.model[1].scale = 0.0f;
    expect_fail(&p, UR_ASSET_INVALID, "", "models.bush.scale");
    p.model[1].scale = 1.0f;
    ur_assetset_desc nofetch = {.pack = &p};
    ur_assetset *s;
    char err[UG_ERR_SIZE];
    CHECK(ur_assetset_create(&nofetch, &s, NULL, err) == UR_ASSET_INVALID && strstr(err, "fetch"));
    /* what passes: a half-transparent leaf, a JPEG on an opaque slot, a PNG
     * with alpha on an opaque slot (alpha ignored: forced opaque) */
    ur_pack_init(&p);
    set_id(p.texture[4], png(16, 16, 0, 200, 0, -1));
    set_id(p.texture[1], jpeg(20, 10));
    set_id(p.texture[2], png(8, 8, 90, 90, 90, 10));
    ur_assetset_report rep;
    CHECK_MSG(build(NULL, &p, &s, &rep, err) == UR_ASSET_OK, "%s", err);
    ug_image img;
    CHECK(ur_assetset_image(s, 2, &img) == 1 && img.rgba[3] == 255 && img.rgba[0] == 90);
    CHECK(ur_assetset_image(s, 4, &img) == 1 && (img.rgba[3] == 0 || img.rgba[3] == 255));
    CHECK(rep.texture[1].kind == UR_FILE_JPEG && rep.texture[1].width == 20 && rep.texture[1].height == 10);
    ur_assetset_release(s);
}

static int warnings_of(const char *obj_id, int up_y, float scale, int k, ur_assetset_report *rep)
{
    ur_pack p;
    ur_pack_init(&p);
    set_id(p.model[k].file, obj_id);
    p.model[k].up_y = up_y;
    p.model[k].scale = scale;
    ur_assetset *s;
    char err[UG_ERR_SIZE] = "";
    int st = build(NULL, &p, &s, rep, err);
    CHECK_MSG(st == UR_ASSET_OK, "%s", err);
    ur_assetset_release(s);
    return rep->warning_count;
}

static int has_warning(const ur_assetset_report *rep, const char *text)
{
    for (int i = 0; i < rep->warning_count; i++)
        if (strstr(rep->warning[i].message, text)) return 1;
    return 0;
}

static void test_model_warnings(void)
{
    ur_assetset_report rep;
    const char *tree = box(-0.25f, 0.25f, -0.25f, 0.25f, -0.3f, 7.0f, NULL);
    CHECK_MSG(warnings_of(tree, 0, 1.0f, 3, &rep) == 0, "%s", rep.warning[0].message);
    CHECK(warnings_of(tree, 0, 10.0f, 3, &rep) == 1 && has_warning(&rep, "check \"scale\""));
    CHECK_STR(rep.warning[0].slot, "models.tree");
    CHECK(warnings_of(tree, 0, 0.1f, 3, &rep) == 1 && has_warning(&rep, "the built-in tree is 7.1"));
    /* the same tree lying along y, as Blender exports it */
    const char *yup = box(-0.25f, 0.25f, -0.3f, 7.0f, -0.25f, 0.25f, NULL);
    CHECK(warnings_of(yup, 0, 1.0f, 3, &rep) == 1 && has_warning(&rep, "try \"up\": \"y\""));
    CHECK_MSG(warnings_of(yup, 1, 1.0f, 3, &rep) == 0, "%s", rep.warning[0].message);
    CHECK(rep.model[3].lo[2] < 0.0f && rep.model[3].hi[2] > 6.9f);   /* turned: tall along z */
    /* origin away from the footprint, floating, buried */
    const char *off = box(10.0f, 10.5f, -0.25f, 0.25f, 0.0f, 7.0f, NULL);
    CHECK(warnings_of(off, 0, 1.0f, 3, &rep) == 1 && has_warning(&rep, "origin is outside"));
    const char *floating = box(-0.1f, 0.1f, -0.1f, 0.1f, 0.05f, 0.15f, NULL);
    CHECK(warnings_of(floating, 0, 1.0f, 1, &rep) == 1 && has_warning(&rep, "floats above the ground"));
    const char *buried = box(-0.1f, 0.1f, -0.1f, 0.1f, -0.2f, 0.05f, NULL);
    CHECK(warnings_of(buried, 0, 1.0f, 2, &rep) == 1 && has_warning(&rep, "is buried"));
    /* degenerate triangles dropped */
    const char *deg = box(-0.1f, 0.1f, -0.1f, 0.1f, 0.0f, 0.2f, "f 1 1 2\nf 1 2 3 3\n");
    CHECK(warnings_of(deg, 0, 1.0f, 2, &rep) == 1 && has_warning(&rep, "2 degenerate triangles"));
    CHECK(rep.model[2].degenerate == 2);
}

static void test_file_check(void)
{
    ur_file_info info;
    char err[UG_ERR_SIZE] = "";
    const char *pid = png(6, 5, 1, 2, 3, -1), *jid = jpeg(9, 7),
               *oid = box(0, 1, 0, 1, 0, 1, "f 1 1 2\n");
    const uint8_t *pd = NULL, *jd = NULL, *od = NULL;
    size_t pl = 0, jl = 0, ol = 0;
    for (int i = 0; i < nstore; i++) {
        if (store[i].id == pid) pd = store[i].data, pl = store[i].len;
        if (store[i].id == jid) jd = store[i].data, jl = store[i].len;
        if (store[i].id == oid) od = store[i].data, ol = store[i].len;
    }
    CHECK(ur_asset_file_check(pd, pl, "image/png", &info, err) == UR_ASSET_OK && info.kind == UR_FILE_PNG &&
          info.width == 6 && info.height == 5 && info.transparent_permille > 300);
    CHECK(ur_asset_file_check(jd, jl, "Image/JPEG; q=1", &info, err) == UR_ASSET_OK && info.kind == UR_FILE_JPEG &&
          info.width == 9 && info.transparent_permille == 0);
    CHECK(ur_asset_file_check(od, ol, "model/obj", &info, err) == UR_ASSET_OK && info.kind == UR_FILE_OBJ &&
          info.triangles == 12 && info.degenerate == 1 && info.polygons == 7 && info.hi[2] == 1.0f);
    CHECK(ur_asset_file_check(pd, pl, "image/jpeg", &info, err) == UR_ASSET_BAD_FILE &&
          strstr(err, "is a PNG file, but the Content-Type says image/jpeg"));
    CHECK(ur_asset_file_check(od, ol, "image/png", &info, err) == UR_ASSET_BAD_FILE && strstr(err, "not a PNG"));
    CHECK(ur_asset_file_check(jd, jl, "model/obj", &info, err) == UR_ASSET_BAD_FILE && strstr(err, "JPEG image"));
    CHECK(ur_asset_file_check(pd, pl, "image/gif", &info, err) == UR_ASSET_INVALID && strstr(err, "image/gif"));
    CHECK(ur_asset_file_check(pd, pl, NULL, &info, err) == UR_ASSET_INVALID);
    CHECK(ur_asset_file_check(jd, jl / 2, "image/jpeg", &info, err) == UR_ASSET_BAD_FILE && strstr(err, "truncated"));
    CHECK(ur_asset_file_check("f 1 2 3\n", 8, "model/obj", &info, err) == UR_ASSET_BAD_FILE && strstr(err, "line 1"));
}

static void test_cache_shared(void)
{
    ur_asset_cache *c = ur_asset_cache_create(NULL);
    const char *bark = png(32, 32, 100, 60, 30, 255), *tree = box(-0.3f, 0.3f, -0.3f, 0.3f, 0, 7, NULL),
               *tree2 = box(-0.2f, 0.2f, -0.2f, 0.2f, 0, 6, NULL);
    ur_pack a, b;
    ur_pack_init(&a);
    set_id(a.texture[3], bark);
    set_id(a.model[3].file, tree);
    b = a;
    set_id(b.model[3].file, tree2);
    ur_assetset *sa, *sb, *sa2;
    ur_assetset_report rep;
    char err[UG_ERR_SIZE];
    int f0 = fetches;
    CHECK(build(c, &a, &sa, &rep, err) == UR_ASSET_OK && rep.cache_misses == 2 && rep.cache_hits == 0);
    CHECK(build(c, &b, &sb, &rep, err) == UR_ASSET_OK && rep.cache_misses == 1 && rep.cache_hits == 1);
    CHECK(build(c, &a, &sa2, &rep, err) == UR_ASSET_OK && rep.cache_misses == 0 && rep.cache_hits == 2);
    CHECK(fetches - f0 == 3);   /* a file is fetched once, on its miss */
    /* the same decoded image in both sets */
    ug_image x, y;
    CHECK(ur_assetset_image(sa, 3, &x) && ur_assetset_image(sb, 3, &y) && x.rgba == y.rgba);
    /* the same model at another scale is another entry */
    b.model[3].scale = 2.0f;
    ur_assetset *sc;
    CHECK(build(c, &b, &sc, &rep, err) == UR_ASSET_OK && rep.cache_misses == 1);
    CHECK(rep.model[3].hi[2] == 12.0f);
    ur_asset_cache_stats st;
    ur_asset_cache_get_stats(c, &st);
    CHECK(st.entries == 4 && st.in_use == 4 && st.hits == 4 && st.misses == 4);
    ur_assetset_release(sa);
    ur_assetset_release(sb);
    ur_assetset_release(sa2);
    ur_assetset_release(sc);
    ur_asset_cache_get_stats(c, &st);
    CHECK(st.entries == 4 && st.in_use == 0 && st.bytes > 32 * 32 * 4);
    ur_asset_cache_destroy(c);
}

/* The generic cache: values of `bytes` bytes counted by a loader. */
static int loads;
static int load_n(void *user, void **value, size_t *bytes, char *err)
{
    (void)err;
    loads++;
    *value = malloc(8);
    *bytes = (size_t)(uintptr_t)user;
    return 0;
}
static int load_fail(void *user, void **value, size_t *bytes, char *err)
{
    (void)user;
    (void)value;
    (void)bytes;
    snprintf(err, 256, "no such thing");
    return 7;
}

static int cached(ur_asset_cache *c, const char *key)
{
    int hit = 0, st;
    char err[256];
    ur_cache_entry *e = ur_asset_cache_acquire(c, key, load_fail, free, NULL, &hit, &st, err);
    ur_asset_cache_release(c, e);
    return e != NULL && hit;
}

static void touch(ur_asset_cache *c, const char *key, size_t bytes)
{
    int st;
    char err[256];
    ur_cache_entry *e = ur_asset_cache_acquire(c, key, load_n, free, (void *)(uintptr_t)bytes, NULL, &st, err);
    CHECK(e != NULL);
    ur_asset_cache_release(c, e);
}

static void test_cache_bounds(void)
{
    ur_asset_cache_desc d = {.max_bytes = 10000};
    ur_asset_cache *c = ur_asset_cache_create(&d);
    touch(c, "A", 3000);
    touch(c, "B", 3000);
    touch(c, "C", 3000);
    touch(c, "A", 3000);   /* A is now the most recent */
    touch(c, "D", 3000);   /* over 10000: B, the least recent, goes */
    ur_asset_cache_stats st;
    ur_asset_cache_get_stats(c, &st);
    CHECK_MSG(st.entries == 3 && st.bytes <= 10000 && st.evictions == 1, "%zu entries, %zu bytes", st.entries, st.bytes);
    CHECK(!cached(c, "B") && cached(c, "A") && cached(c, "C") && cached(c, "D"));
    /* a failed load is not cached and says why */
    int hit, status;
    char err[256];
    CHECK(ur_asset_cache_acquire(c, "E", load_fail, free, NULL, &hit, &status, err) == NULL && status == 7 &&
          !strcmp(err, "no such thing"));
    /* entries in use are never evicted: three pinned entries over budget */
    ur_cache_entry *pin[3];
    for (int i = 0; i < 3; i++) {
        char key[8];
        snprintf(key, sizeof key, "P%d", i);
        pin[i] = ur_asset_cache_acquire(c, key, load_n, free, (void *)(uintptr_t)6000, NULL, &status, err);
        CHECK(pin[i] != NULL);
    }
    ur_asset_cache_get_stats(c, &st);
    CHECK_MSG(st.in_use == 3 && st.in_use_bytes > 18000 && st.bytes > 10000 && st.entries == 3,
              "%zu in use, %zu entries, %zu bytes", st.in_use, st.entries, st.bytes);
    for (int i = 0; i < 3; i++) CHECK(ur_cache_entry_value(pin[i]) != NULL);
    for (int i = 0; i < 3; i++) ur_asset_cache_release(c, pin[i]);
    ur_asset_cache_get_stats(c, &st);
    CHECK_MSG(st.bytes <= 10000 && st.in_use == 0, "%zu bytes after release", st.bytes);
    ur_asset_cache_destroy(c);
    /* the entry count bound */
    ur_asset_cache_desc e = {.max_entries = 2};
    c = ur_asset_cache_create(&e);
    touch(c, "x", 1);
    touch(c, "y", 1);
    touch(c, "z", 1);
    ur_asset_cache_get_stats(c, &st);
    CHECK(st.entries == 2 && !cached(c, "x") && st.max_entries == 2);
    CHECK(ur_asset_cache_acquire(c, NULL, load_n, free, NULL, NULL, &status, err) == NULL && status == -1);
    ur_asset_cache_destroy(c);
    ur_asset_cache_destroy(NULL);
    /* idle expiry: a pack used once does not stay, however large the budget */
    ur_asset_cache_desc idle = {.max_idle_s = 0.05};
    c = ur_asset_cache_create(&idle);
    ur_pack p;
    ur_pack_init(&p);
    set_id(p.texture[0], png(64, 64, 10, 120, 10, 255));
    ur_assetset *s;
    CHECK(build(c, &p, &s, NULL, err) == UR_ASSET_OK);
    usleep(100 * 1000);
    ur_asset_cache_trim(c);
    ur_asset_cache_get_stats(c, &st);
    CHECK(st.entries == 1);   /* in use: kept */
    ur_assetset_release(s);
    ur_asset_cache_get_stats(c, &st);
    CHECK(st.entries == 1);   /* just used: not idle yet */
    usleep(100 * 1000);
    ur_asset_cache_trim(c);
    ur_asset_cache_get_stats(c, &st);
    CHECK_MSG(st.entries == 0 && st.bytes == 0 && st.expirations == 1, "%zu entries after idle", st.entries);
    ur_asset_cache_destroy(c);
}

/* Eight threads build the same pack at once (a slow store): every build
 * succeeds and each file is fetched and decoded once. */
static ur_asset_cache *shared;
static ur_pack concurrent_pack;
static void *builder(void *arg)
{
    int *ok = arg;
    ur_assetset *s = NULL;
    char err[UG_ERR_SIZE];
    *ok = build(shared, &concurrent_pack, &s, NULL, err) == UR_ASSET_OK;
    ug_image img;
    if (*ok) *ok = ur_assetset_image(s, 0, &img) && img.width == 128;
    ur_assetset_release(s);
    return NULL;
}

static void test_concurrent(void)
{
    shared = ur_asset_cache_create(NULL);
    ur_pack_init(&concurrent_pack);
    set_id(concurrent_pack.texture[0], png(128, 128, 30, 140, 40, 255));
    set_id(concurrent_pack.texture[5], png(64, 64, 30, 140, 40, -1));
    set_id(concurrent_pack.model[0].file, box(-0.01f, 0.01f, -0.01f, 0.01f, 0, 0.7f, NULL));
    fetch_delay_ms = 30;
    int f0 = fetches;
    pthread_t th[8];
    int ok[8];
    for (int i = 0; i < 8; i++) pthread_create(&th[i], NULL, builder, &ok[i]);
    for (int i = 0; i < 8; i++) pthread_join(th[i], NULL);
    fetch_delay_ms = 0;
    for (int i = 0; i < 8; i++) CHECK_MSG(ok[i], "builder %d", i);
    ur_asset_cache_stats st;
    ur_asset_cache_get_stats(shared, &st);
    CHECK_MSG(st.misses == 3 && st.hits == 21 && fetches - f0 == 3, "%llu misses, %llu hits, %d fetches",
              (unsigned long long)st.misses, (unsigned long long)st.hits, fetches - f0);
    ur_asset_cache_destroy(shared);
}

int main(void)
{
    RUN(test_fallback);
    RUN(test_slot_rules);
    RUN(test_model_warnings);
    RUN(test_file_check);
    RUN(test_cache_shared);
    RUN(test_cache_bounds);
    RUN(test_concurrent);
    for (int i = 0; i < nstore; i++) free(store[i].data);
    return REPORT();
}
