/* test_viewer_core.c - the viewer's window-free parts: manifest checks
 * (against the library's own ug_manifest_json), URL handling, HTTP error
 * messages, options and the camera. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "check.h"
#include "ug.h"
#include "vw_camera.h"
#include "vw_http.h"
#include "vw_loader.h"
#include "vw_manifest.h"
#include "vw_options.h"
#include "vw_scene.h"
#include "vw_world.h"

static ug_scene *small_scene(uint32_t seed)
{
    ug_recipe r;
    ug_recipe_default(&r);
    r.grid[0] = 24;
    r.grid[1] = 16;
    char err[UG_ERR_SIZE];
    ug_generate_desc d = {.seed = seed, .recipe = &r};
    ug_scene *s = NULL;
    if (ug_scene_generate(&d, &s, err) != UG_OK)
        fprintf(stderr, "generate: %s\n", err);
    return s;
}

/* The library's manifest parses, and every field the viewer needs matches. */
static void test_manifest_roundtrip(void)
{
    ug_scene *s = small_scene(77);
    CHECK(s != NULL);
    if (!s)
        return;
    char *json = ug_manifest_json(s, "default", "default", "/v1/scenes/77/",
                                  "?map=default&recipe=default");
    CHECK(json != NULL);
    vw_manifest m;
    char err[UG_ERR_SIZE] = "";
    int rc = vw_manifest_parse(json, strlen(json), &m, err);
    CHECK_MSG(rc == 0, "%s", err);
    if (rc == 0) {
        CHECK(m.seed == 77);
        CHECK(m.width == 24 && m.height == 16);
        CHECK_NEAR(m.extent[0], 15.0, 0.0);
        CHECK_STR(m.map, "default");
        CHECK_STR(m.generator, UG_GENERATOR_VERSION);
        for (int b = UG_BLOB_HEIGHT_F32; b <= UG_BLOB_LEAF_LAYER_F32; b++)
            CHECK(m.blob[b].bytes == 24u * 16u * 4u);
        for (int k = 0; k < UG_KIND_COUNT; k++) {
            CHECK(m.count[k] == s->foliage[k].count);
            CHECK(m.blob[UG_BLOB_INSTANCES + k].bytes == (size_t)s->foliage[k].count * 64u);
        }
        CHECK_STR(m.blob[UG_BLOB_HEIGHT_F32].url,
                  "/v1/scenes/77/height.f32?map=default&recipe=default");
        char url[VW_URL_MAX];
        CHECK(vw_manifest_resolve("http://127.0.0.1:8080/v1/scenes/77?map=default",
                                  m.blob[UG_BLOB_INSTANCES + UG_TREE].url, url, sizeof url) == 0);
        CHECK_STR(url, "http://127.0.0.1:8080/v1/scenes/77/instances/tree.bin?map=default&recipe=default");
    }
    free(json);
    ug_scene_destroy(s);
}

/* Parse the library's manifest, let `edit` change it, check it is refused
 * with a message containing `want`. */
static void expect_refused(const char *json, void (*edit)(cJSON *), const char *want)
{
    cJSON *doc = cJSON_Parse(json);
    CHECK(doc != NULL);
    if (!doc)
        return;
    edit(doc);
    char *t = cJSON_PrintUnformatted(doc);
    cJSON_Delete(doc);
    vw_manifest m;
    char err[UG_ERR_SIZE] = "";
    CHECK_MSG(vw_manifest_parse(t, strlen(t), &m, err) != 0, "accepted (want '%s')", want);
    CHECK_MSG(strstr(err, want) != NULL, "message '%s' lacks '%s'", err, want);
    free(t);
}

static cJSON *grid(cJSON *d, const char *g)
{
    return cJSON_GetObjectItem(cJSON_GetObjectItem(d, "grids"), g);
}
static cJSON *kind(cJSON *d, int k) { return cJSON_GetArrayItem(cJSON_GetObjectItem(d, "foliage"), k); }
static void set_num(cJSON *o, const char *key, double v)
{
    cJSON_ReplaceItemInObject(o, key, cJSON_CreateNumber(v));
}
static void e_bytes(cJSON *d) { set_num(grid(d, "variant"), "bytes", 24 * 16 * 4 + 4); }
static void e_grid_big(cJSON *d) { set_num(grid(d, "height"), "width", UG_MAX_GRID + 1); }
static void e_grid_mismatch(cJSON *d) { set_num(grid(d, "leaf_layer"), "width", 23); }
static void e_format(cJSON *d)
{
    cJSON_ReplaceItemInObject(grid(d, "height"), "format", cJSON_CreateString("float64le"));
}
static void e_stride(cJSON *d) { set_num(kind(d, UG_BUSH), "stride", 48); }
static void e_count(cJSON *d) { set_num(kind(d, UG_TREE), "count", UG_MAX_INSTANCES + 1); }
static void e_count_frac(cJSON *d) { set_num(kind(d, UG_SHRUB), "count", 2.5); }
static void e_kind_dup(cJSON *d)
{
    cJSON_ReplaceItemInObject(kind(d, UG_BUSH), "kind", cJSON_CreateString("sapling"));
}
static void e_no_url(cJSON *d) { cJSON_DeleteItemFromObject(kind(d, UG_SAPLING), "url"); }
static void e_seed(cJSON *d) { set_num(d, "seed", 4294967296.0); }
static void e_generator(cJSON *d)
{
    cJSON_ReplaceItemInObject(d, "generator", cJSON_CreateString("other-gen/1"));
}
static void e_extent(cJSON *d) { cJSON_ReplaceItemInObject(d, "extent", cJSON_CreateNumber(15)); }

/* Shapes over the limits, sizes that disagree with the shape and malformed
 * fields are refused, naming the field, before any blob is fetched. */
static void test_manifest_rejects(void)
{
    ug_scene *s = small_scene(5);
    if (!s) {
        CHECK(0);
        return;
    }
    char *json = ug_manifest_json(s, "default", "default", "", "");
    expect_refused(json, e_bytes, "grids.variant.bytes");
    expect_refused(json, e_grid_big, "grids.height");
    expect_refused(json, e_grid_mismatch, "grids.leaf_layer");
    expect_refused(json, e_format, "format");
    expect_refused(json, e_stride, "stride");
    expect_refused(json, e_count, "count");
    expect_refused(json, e_count_frac, "count");
    expect_refused(json, e_kind_dup, "twice");
    expect_refused(json, e_no_url, "url");
    expect_refused(json, e_seed, "seed");
    expect_refused(json, e_extent, "extent");
    expect_refused(json, e_generator, "generator");
    vw_manifest m;
    char err[UG_ERR_SIZE];
    CHECK(vw_manifest_parse("[]", 2, &m, err) != 0);
    CHECK(vw_manifest_parse("not json", 8, &m, err) != 0);
    free(json);
    ug_scene_destroy(s);
}

static void test_resolve(void)
{
    char out[256];
    CHECK(vw_manifest_resolve("http://h:1/v1/scenes/3?map=a", "/x/y.bin?q=1", out, sizeof out) == 0);
    CHECK_STR(out, "http://h:1/x/y.bin?q=1");
    CHECK(vw_manifest_resolve("http://h:1/v1/scenes/3/manifest.json", "height.f32", out, sizeof out) == 0);
    CHECK_STR(out, "http://h:1/v1/scenes/3/height.f32");
    CHECK(vw_manifest_resolve("http://h:1", "height.f32", out, sizeof out) == 0);
    CHECK_STR(out, "http://h:1/height.f32");
    CHECK(vw_manifest_resolve("http://h:1/a", "http://other/b", out, sizeof out) == 0);
    CHECK_STR(out, "http://other/b");
    CHECK(vw_manifest_resolve("http://h:1/a", "/bbbbbbbbbbbbbbbbbbbb", out, 8) != 0);
}

static void test_http_helpers(void)
{
    char out[64];
    CHECK(vw_http_escape("default", out, sizeof out) == 0);
    CHECK_STR(out, "default");
    CHECK(vw_http_escape("a b&c=d/é", out, sizeof out) == 0);
    CHECK_STR(out, "a%20b%26c%3Dd%2F%C3%A9");
    CHECK(vw_http_escape("abcdef", out, 4) != 0);
    const char *e1 = "{\"error\":\"map not found\"}";
    CHECK(vw_http_error_message(e1, strlen(e1), out, sizeof out) == 0);
    CHECK_STR(out, "map not found");
    const char *e2 = "{\"error\":{\"code\":404,\"message\":\"no such recipe\"}}";
    CHECK(vw_http_error_message(e2, strlen(e2), out, sizeof out) == 0);
    CHECK_STR(out, "no such recipe");
    CHECK(vw_http_error_message("<html>", 6, out, sizeof out) != 0);
}

/* Connection refused on a port nothing listens on: an error naming the URL. */
static void test_http_refused(void)
{
    char err[UG_ERR_SIZE];
    CHECK(vw_http_global_init(err) == 0);
    uint8_t *data = (uint8_t *)1;
    size_t len = 1;
    long status = -1;
    vw_http_desc d = {.connect_timeout_ms = 1000, .timeout_ms = 2000};
    int rc = vw_http_get(&d, "http://127.0.0.1:1/x", 100, &data, &len, &status, err);
    CHECK(rc != 0);
    CHECK(data == NULL && len == 0 && status == 0);
    CHECK(strstr(err, "http://127.0.0.1:1/x") != NULL);
    vw_http_global_cleanup();
}

static void test_options(void)
{
    vw_options o;
    char *a1[] = {"v", "--seed", "4294967295", "--server", "http://x:1", "--screenshot", "f.png",
                  "--width", "64", "--height", "36", "--t", "2.5", "--eye", "1,2,3", "--no-bob"};
    CHECK(vw_options_parse(&o, (int)(sizeof a1 / sizeof *a1), a1) == 0);
    CHECK(o.seed == 4294967295u);
    CHECK_STR(o.server, "http://x:1");
    CHECK(o.width == 64 && o.height == 36 && o.have_t && o.t == 2.5f && !o.bob);
    CHECK(o.have_eye && o.eye[0] == 1.0f && o.eye[1] == 2.0f && o.eye[2] == 3.0f);
    char *a2[] = {"v"};
    CHECK(vw_options_parse(&o, 1, a2) == 0);
    CHECK(o.seed == 13 && o.retries == 2 && o.frames == 1 && o.bob == 1);
    CHECK_STR(o.server, "http://127.0.0.1:8080");
    char *bad[][3] = {{"v", "--seed", "x"}, {"v", "--width", "0"}, {"v", "--eye", "1,2"},
                      {"v", "--frames", "-1"}, {"v", "--server", "ftp://x"}, {"v", "--nope", "1"},
                      {"v", "--server", "http://"}, {"v", "--server", "http://h:99999"},
                      {"v", "--server", "httpx://h"}};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++)
        CHECK_MSG(vw_options_parse(&o, 3, bad[i]) == 2, "%s %s accepted", bad[i][1], bad[i][2]);
    char *a3[] = {"v", "--seed"};
    CHECK(vw_options_parse(&o, 2, a3) == 2);
}

/* The camera starts as the reference camera (ground rule on) and flies
 * from where it was drawn (ground rule off). */
static void test_camera(void)
{
    vw_camera c;
    vw_camera_reset(&c);
    ur_camera ref, got;
    ur_camera_reference(&ref, 2.0f);
    vw_camera_get(&c, 2.0f, &got);
    CHECK(!memcmp(&ref, &got, sizeof ref));
    CHECK(got.fit == (UR_FIT_EYE | UR_FIT_TARGET));
    ref.eye[2] += 0.5f;   /* as if the ground rule had lifted it */
    vw_camera_input in = {.forward = 1.0f};
    vw_camera_update(&c, &in, 0.5f, &ref);
    CHECK(c.flying);
    vw_camera_get(&c, 2.0f, &got);
    CHECK(got.fit == 0);
    float dir[3], moved[3];
    float dl = 0, ml = 0;
    for (int i = 0; i < 3; i++) {
        dir[i] = ref.target[i] - ref.eye[i];
        moved[i] = got.eye[i] - ref.eye[i];
        dl += dir[i] * dir[i];
        ml += moved[i] * moved[i];
    }
    CHECK_NEAR(sqrt(ml), 1.0, 1e-4);  /* 2 m/s for 0.5 s */
    float dot = 0;
    for (int i = 0; i < 3; i++)
        dot += dir[i] * moved[i];
    CHECK_NEAR(dot / sqrt(dl * ml), 1.0, 1e-4);  /* along the view direction */
    vw_camera_reset(&c);
    CHECK(!c.flying);
}

/* The loader delivers only the newest request's result; assets when asked. */
static void test_loader_supersedes(void)
{
    ug_recipe r;
    ug_recipe_default(&r);
    r.grid[0] = r.grid[1] = 16;
    vw_loader_desc d = {.local = 1, .recipe_local = &r, .map_name = "m", .recipe_name = "r"};
    char err[UG_ERR_SIZE];
    vw_loader *l = vw_loader_create(&d, err);
    CHECK(l != NULL);
    if (!l)
        return;
    vw_loader_request(l, 1, 0);
    vw_loader_request(l, 2, 0);
    vw_loader_request(l, 3, 0);
    vw_load_result res;
    vw_loader_wait(l, &res);
    CHECK_MSG(res.seed == 3, "got seed %u", (unsigned)res.seed);
    CHECK(res.scene && res.scene->seed == 3 && res.scene->width == 16 && !res.assets);
    CHECK_STR(res.err, "");
    vw_scene_destroy(res.scene);
    while (vw_loader_busy(l))
        nanosleep(&(struct timespec){0, 1000000}, NULL);
    CHECK(vw_loader_poll(l, &res) == 0);  /* nothing older comes later */
    vw_loader_request(l, 4, 1);
    vw_loader_wait(l, &res);
    CHECK(res.seed == 4 && res.scene && res.assets);
    CHECK(res.assets && ur_assets_count(res.assets) > 0);
    vw_scene_destroy(res.scene);
    ur_assets_destroy(res.assets);
    vw_loader_request(l, 5, 0);  /* in flight at destroy: cancelled, freed */
    vw_loader_destroy(l);
}

/* --world options: defaults, doubles for far positions, ranges. */
static void test_world_options(void)
{
    vw_options o;
    char *a[] = {"v", "--world", "--at", "15000007.25,-14999992.5", "--yaw", "45", "--fly", "--view", "300",
                 "--lod", "12", "--tiles", "40", "--mb", "64"};
    CHECK(vw_options_parse(&o, (int)(sizeof a / sizeof *a), a) == 0);
    CHECK(o.world && o.fly && o.at[0] == 15000007.25 && o.at[1] == -14999992.5 && !o.have_at_z);
    CHECK(o.yaw == 45.0 && o.view == 300.0 && o.lod == 12.0 && o.max_tiles == 40 && o.max_mb == 64.0);
    char *d[] = {"v", "--world"};
    CHECK(vw_options_parse(&o, 2, d) == 0);
    CHECK(o.at[0] == 7.5 && o.at[1] == 7.5 && o.yaw == 90.0 && o.pitch == -7.0 && o.view == 160.0 && o.lod == 8.0 &&
          o.max_tiles == 96 && !o.fly);
    char *bad[][4] = {{"v", "--world", "--at", "1"}, {"v", "--world", "--at", "1,2,3,4"},
                      {"v", "--world", "--at", "2e13,0"}, {"v", "--world", "--view", "5"},
                      {"v", "--world", "--lod", "0"}, {"v", "--world", "--tiles", "2"},
                      {"v", "--world", "--pitch", "90"}, {"v", "--world", "--mb", "1"}};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++)
        CHECK_MSG(vw_options_parse(&o, 4, bad[i]) == 2, "%s %s accepted", bad[i][2], bad[i][3]);
}

static double slope_ground(void *user, double x, double y, int *known)
{
    (void)user;
    *known = 1;
    return 0.1 * x + 0.05 * y;
}

/* The walk camera: the page's (web/js/walk.js) speeds and ground rule. */
static void test_walk_camera(void)
{
    vw_walk c;
    double e[3] = {0.0, 0.0, 9.0};
    vw_walk_init(&c, e, M_PI / 2, -0.1, 1);
    vw_walk_settle(&c, slope_ground, NULL);
    CHECK_NEAR(c.eye[2], VW_WALK_HEIGHT, 1e-12);
    vw_walk_input in = {.forward = 1.0};
    vw_walk_update(&c, &in, 1.0, slope_ground, NULL);
    CHECK_NEAR(c.eye[1], VW_WALK_SPEED, 1e-9);
    CHECK_NEAR(c.eye[0], 0.0, 1e-9);
    CHECK_NEAR(c.eye[2], slope_ground(NULL, c.eye[0], c.eye[1], &(int){0}) + VW_WALK_HEIGHT, 1e-12);
    in.run = 1;
    vw_walk_update(&c, &in, 1.0, slope_ground, NULL);
    CHECK_NEAR(c.eye[1], VW_WALK_SPEED * (1.0 + VW_RUN_FACTOR), 1e-9);
    vw_walk_input left = {.right = -1.0};
    vw_walk_update(&c, &left, 0.5, slope_ground, NULL);
    CHECK_NEAR(c.eye[0], -0.7, 1e-9);   /* A: left, facing +y */
    /* fly: along the view, up, never below the ground */
    vw_walk f;
    double fe[3] = {0.0, 0.0, 10.0};
    vw_walk_init(&f, fe, 0.0, -M_PI / 4, 0);
    vw_walk_input fw = {.forward = 1.0};
    vw_walk_update(&f, &fw, 1.0, slope_ground, NULL);
    CHECK_NEAR(f.eye[0], VW_FLY_SPEED * M_SQRT1_2, 1e-9);
    CHECK_NEAR(f.eye[2], 10.0 - VW_FLY_SPEED * M_SQRT1_2, 1e-9);
    vw_walk_input down = {.up = -1.0};
    vw_walk_update(&f, &down, 100.0, slope_ground, NULL);
    CHECK(f.eye[2] >= slope_ground(NULL, f.eye[0], f.eye[1], &(int){0}) + 0.3 - 1e-9);
    /* the camera relative to an anchor, far away */
    vw_walk g;
    double ge[3] = {15000007.25, -14999992.5, 2.0};
    vw_walk_init(&g, ge, M_PI / 2, 0.0, 0);
    ur_world_camera cam;
    int64_t anchor[2] = {1000000, -1000000};
    vw_walk_camera(&g, anchor, 15.0, 200.0f, &cam);
    CHECK(cam.eye[0] == 7.25 && cam.eye[1] == 7.5 && cam.eye[2] == 2.0);
    CHECK(ur_world_camera_valid(&cam) && cam.target[1] > cam.eye[1]);
}

/* The streamer refuses bad descriptions (its streaming is the viewer.world
 * case: it needs a GL context for the uploads). */
static void test_world_desc_checks(void)
{
    char err[UG_ERR_SIZE];
    ug_recipe r;
    ug_recipe_default(&r);
    r.grid[0] = r.grid[1] = 16;
    vw_world_desc d = {.local = 1, .recipe_local = &r, .seed = 13, .tile_size = 15.0f, .view = 60.0f, .lod = 8.0f,
                       .max_tiles = 24, .max_bytes = 64u << 20, .max_inflight = 2};
    CHECK(vw_world_create(&d, NULL, err) == NULL);
    d.max_tiles = 0;
    CHECK(vw_world_create(&d, (ur_world *)1, err) == NULL);
}

int main(void)
{
    RUN(test_world_options);
    RUN(test_walk_camera);
    RUN(test_world_desc_checks);
    RUN(test_manifest_roundtrip);
    RUN(test_manifest_rejects);
    RUN(test_resolve);
    RUN(test_http_helpers);
    RUN(test_http_refused);
    RUN(test_options);
    RUN(test_camera);
    RUN(test_loader_supersedes);
    return REPORT();
}
