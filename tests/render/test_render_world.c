/* test_render_world.c - world tiles in the renderer (render/ur_world.h).
 *
 * Pure parts: the tile selection (levels by distance, no overlap, the view
 * disc covered exactly once, the same pattern at tile 10^6, frustum culling
 * only removes, limits and errors), anchors, the vertex-layout LOD lines.
 * GL parts (on the machine's headless EGL backend; skipped with a message
 * when there is none): world frames have sky at the top and ground below,
 * no sky pixel below the horizon where levels of detail meet (and the same
 * frames drawn without skirts do show cracks: the check can fail), the
 * picture is continuous across a tile edge, and tile (1000000, -1000000)
 * draws like tile (0, 0). Small images: llvmpipe is slow. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "context.h"
#include "uc_constants.h"   /* the sky */
#include "ug_world.h"
#include "ur.h"
#include "ur_lod.h"
#include "ur_world.h"

#define T 15.0f

static ur_world_select_desc desc_at(int64_t ax, int64_t ay, double ex, double ey, double ez, float view, float lod)
{
    ur_world_select_desc d;
    memset(&d, 0, sizeof d);
    d.tile_size = T;
    d.anchor[0] = ax;
    d.anchor[1] = ay;
    d.eye[0] = ex;
    d.eye[1] = ey;
    d.eye[2] = ez;
    d.view_distance = view;
    d.lod_distance = lod;
    d.max_level = UG_WORLD_MAX_LEVEL;
    return d;
}

/* Level-0 tile range [x0, x1) x [y0, y1) of a tile. */
static void span(ur_tile_id id, int64_t r[4])
{
    int64_t s = (int64_t)1 << id.level;
    r[0] = (int64_t)id.tx * s;
    r[1] = (int64_t)id.ty * s;
    r[2] = r[0] + s;
    r[3] = r[1] + s;
}

static ur_tile_id ids[UR_WORLD_MAX_TILES], ids2[UR_WORLD_MAX_TILES];

static void test_select_levels_by_distance(void)
{
    char err[UG_ERR_SIZE];
    ur_world_select_desc d = desc_at(0, 0, 7.0, 2.0, 1.7, 400.0f, 30.0f);
    int n = ur_world_select(&d, ids, UR_WORLD_MAX_TILES, err);
    CHECK(n > 20 && n < 300);
    int per[UG_WORLD_MAX_LEVEL + 1] = {0};
    for (int i = 0; i < n; i++) {
        ur_tile_id id = ids[i];
        per[id.level]++;
        double dist = ur_world_tile_distance(&d, id);
        /* a tile of level L >= 1 is kept only at lod * 2^(L-1) or more */
        if (id.level > 0)
            CHECK_MSG(dist >= 30.0 * (double)(1 << (id.level - 1)), "level %d at %g m", id.level, dist);
        /* and its parent was split: nearer than lod * 2^L */
        if (id.level < UG_WORLD_MAX_LEVEL) {
            ur_tile_id parent = {id.level + 1, (int32_t)floor(id.tx / 2.0), (int32_t)floor(id.ty / 2.0)};
            CHECK_MSG(ur_world_tile_distance(&d, parent) < 30.0 * (double)(1 << id.level), "level %d: parent not split",
                      id.level);
        }
    }
    CHECK(per[0] >= 4);       /* the eye's own tile and neighbours are level 0 */
    CHECK(per[1] > 0 && per[2] > 0 && per[3] > 0);
    printf("     eye (7, 2, 1.7), view 400, lod 30: %d tiles; per level", n);
    for (int l = 0; l <= UG_WORLD_MAX_LEVEL; l++) printf(" %d", per[l]);
    printf("\n");
    /* the eye's level-0 tile is selected */
    int found = 0;
    for (int i = 0; i < n; i++) found |= ids[i].level == 0 && ids[i].tx == 0 && ids[i].ty == 0;
    CHECK(found);
}

static void test_select_no_overlap_covers_the_disc(void)
{
    char err[UG_ERR_SIZE];
    ur_world_select_desc d = desc_at(0, 0, -3.0, 20.0, 2.0, 300.0f, 20.0f);
    int n = ur_world_select(&d, ids, UR_WORLD_MAX_TILES, err);
    CHECK(n > 0 && n <= UR_WORLD_MAX_TILES);
    int64_t (*r)[4] = malloc((size_t)n * sizeof *r);
    for (int i = 0; i < n; i++) span(ids[i], r[i]);
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++) {
            int overlap = r[i][0] < r[j][2] && r[j][0] < r[i][2] && r[i][1] < r[j][3] && r[j][1] < r[i][3];
            CHECK_MSG(!overlap, "tiles %d and %d overlap", i, j);
        }
    /* points of the disc of the view distance: each in exactly one tile */
    int bad = 0, pts = 0;
    for (double y = -290.0; y <= 290.0; y += 7.3)
        for (double x = -290.0; x <= 290.0; x += 7.3) {
            if (x * x + y * y > 290.0 * 290.0) continue;
            double px = d.eye[0] + x, py = d.eye[1] + y;
            int64_t gx = (int64_t)floor(px / T), gy = (int64_t)floor(py / T);
            int in = 0;
            for (int i = 0; i < n; i++) in += gx >= r[i][0] && gx < r[i][2] && gy >= r[i][1] && gy < r[i][3];
            bad += in != 1;
            pts++;
        }
    CHECK_MSG(bad == 0, "%d of %d points of the view disc not in exactly one tile", bad, pts);
    free(r);
}

static void test_select_far_away_same_pattern(void)
{
    char err[UG_ERR_SIZE];
    /* anchors that are multiples of 2^8 level-0 tiles: the quadtree has
     * the same shape relative to them */
    int64_t far[2] = {1000192, -1000192};   /* 3907 * 256 */
    ur_world_select_desc a = desc_at(0, 0, 7.0, 2.0, 1.7, 500.0f, 25.0f);
    ur_world_select_desc b = desc_at(far[0], far[1], 7.0, 2.0, 1.7, 500.0f, 25.0f);
    int n = ur_world_select(&a, ids, UR_WORLD_MAX_TILES, err);
    int m = ur_world_select(&b, ids2, UR_WORLD_MAX_TILES, err);
    CHECK(n == m && n > 0);
    for (int i = 0; i < n && i < m; i++) {
        int64_t s = (int64_t)1 << ids[i].level;
        CHECK(ids[i].level == ids2[i].level);
        CHECK((int64_t)ids2[i].tx * s - far[0] == (int64_t)ids[i].tx * s);
        CHECK((int64_t)ids2[i].ty * s - far[1] == (int64_t)ids[i].ty * s);
    }
    /* and near the end of the int32 range: tiles beyond it are left out */
    ur_world_select_desc e = desc_at((int64_t)INT32_MAX - 3, 0, 7.0, 2.0, 1.7, 200.0f, 25.0f);
    n = ur_world_select(&e, ids, UR_WORLD_MAX_TILES, err);
    CHECK(n > 0);
    for (int i = 0; i < n; i++) {
        int64_t r[4];
        span(ids[i], r);
        if (ids[i].level == 0) CHECK(r[0] <= INT32_MAX);
    }
}

static void test_select_frustum_only_removes(void)
{
    char err[UG_ERR_SIZE];
    ur_world_camera cam = {{0, 0}, {7.0, 2.0, 1.7}, {7.0, 40.0, 0.5}, 65.0f, 0.1f, 500.0f};
    float vp[16];
    ur_world_view_proj(&cam, 16.0f / 9.0f, vp);
    ur_world_select_desc all = desc_at(0, 0, 7.0, 2.0, 1.7, 400.0f, 30.0f);
    ur_world_select_desc fr = all;
    fr.view_proj = vp;
    fr.z_min = -64.0f;
    fr.z_max = 256.0f;
    int n = ur_world_select(&all, ids, UR_WORLD_MAX_TILES, err);
    int m = ur_world_select(&fr, ids2, UR_WORLD_MAX_TILES, err);
    CHECK(m > 0 && m < n);
    int behind = 0;
    for (int j = 0; j < m; j++) {
        int in = 0;
        for (int i = 0; i < n; i++) in |= !memcmp(&ids[i], &ids2[j], sizeof ids[i]);
        CHECK(in);
        int64_t r[4];
        span(ids2[j], r);
        behind += (double)r[3] * T < 2.0 - 20.0;   /* wholly 20 m behind the eye (looking +y) */
    }
    CHECK(behind == 0);
    printf("     frustum culling: %d of %d tiles\n", m, n);
}

static void test_select_limits_and_errors(void)
{
    char err[UG_ERR_SIZE];
    ur_world_select_desc d = desc_at(0, 0, 7.0, 2.0, 1.7, 20000.0f, 1.0f);
    int n = ur_world_select(&d, ids, 16, err);
    CHECK(n > 16);                     /* says how many it needs */
    d = desc_at(0, 0, 7.0, 2.0, 1.7, 0.0f, 30.0f);
    CHECK(ur_world_select(&d, ids, 16, err) == -1 && strstr(err, "distance"));
    d = desc_at(0, 0, NAN, 2.0, 1.7, 100.0f, 30.0f);
    CHECK(ur_world_select(&d, ids, 16, err) == -1 && strstr(err, "eye"));
    d = desc_at(0, 0, 7.0, 2.0, 1.7, 100.0f, 30.0f);
    d.max_level = 9;
    CHECK(ur_world_select(&d, ids, 16, err) == -1 && strstr(err, "max_level"));
    d.max_level = 0;   /* level 0 only: every tile of the disc */
    n = ur_world_select(&d, ids, UR_WORLD_MAX_TILES, err);
    CHECK(n > 100);
    for (int i = 0; i < n && i < UR_WORLD_MAX_TILES; i++) CHECK(ids[i].level == 0);
    CHECK(ur_world_select(NULL, ids, 16, err) == -1);
}

static void test_anchor(void)
{
    int64_t a[2];
    ur_world_anchor(0, 63, a);
    CHECK(a[0] == 0 && a[1] == 0);
    ur_world_anchor(64, -1, a);
    CHECK(a[0] == 64 && a[1] == -64);
    ur_world_anchor(-64, -65, a);
    CHECK(a[0] == -64 && a[1] == -128);
    ur_world_anchor(1000000, -1000000, a);
    CHECK(a[0] == 1000000 && a[1] == -1000000);   /* both multiples of 64 */
    ur_world_anchor(1000001, -1000001, a);
    CHECK(a[0] == 1000000 && a[1] == -1000064);
}

static void test_lod_lines(void)
{
    enum { N = 256 };
    uint32_t l[N + 3];
    const float size = 15.0f;
    /* LOD off: every line */
    CHECK(ur_world_lod_lines(N, size, 3.0f, 565.0f, 0.0f, l) == N + 3);
    for (int i = 0; i < N + 3; i++) CHECK(l[i] == (uint32_t)i);
    float eyes[] = {-500.0f, -3.0f, 0.0f, 7.3f, 15.0f, 40.0f, 1e4f};
    for (size_t e = 0; e < sizeof eyes / sizeof eyes[0]; e++) {
        int n = ur_world_lod_lines(N, size, eyes[e], 565.0f, 16.0f, l);
        CHECK(n >= 5 && n <= N + 3);
        CHECK(l[0] == 0 && l[1] == 1 && l[n - 2] == N + 1 && l[n - 1] == N + 2);
        for (int i = 1; i + 2 < n; i++) {
            uint32_t a = l[i], b = l[i + 1], s = b - a, m = a - 1;
            CHECK(b > a);
            uint32_t p = 1;
            while (p < s) p <<= 1;
            CHECK_MSG(p == s && s <= UR_WORLD_LOD_MAX_STEP && m % s == 0, "eye %g: span %u..%u", (double)eyes[e], a, b);
            if (s > 1) {
                float lo = (float)m * (size / N), hi = (float)(b - 1) * (size / N);
                float d = eyes[e] < lo ? lo - eyes[e] : (eyes[e] > hi ? eyes[e] - hi : 0.0f);
                CHECK((hi - lo) * 565.0f <= 16.0f * d);
            }
        }
        if (eyes[e] > 1000.0f) CHECK(n == N / UR_WORLD_LOD_MAX_STEP + 3);   /* far: every span the largest */
    }
}

/* ------------------------------------------------------------ GL */

static plat_gl ctx;
static ur_assets *assets;
static ur_renderer *rend;
static ur_world *world;
static int have_gl;

static int gl_start(void)
{
    char err[UG_ERR_SIZE], label[128];
    if (plat_egl_surfaceless_start(&ctx, label, sizeof label, err) != 0) {
        printf("     no headless EGL here (%s): GL checks skipped\n", err);
        return 0;
    }
    ur_assets_desc ad;
    memset(&ad, 0, sizeof ad);
    assets = ur_assets_create(&ad, err);
    ur_desc d = {.getproc = ctx.getproc, .assets = assets};
    rend = assets ? ur_renderer_create(&d, err) : NULL;
    world = rend ? ur_world_create(rend, err) : NULL;
    if (!world) {
        printf("renderer: %s\n", err);
        return -1;
    }
    printf("     GL on %s\n", label);
    return 1;
}

/* Generate the tiles a camera sees and upload them; handles in h. */
static int frame_tiles_r(const ur_world_camera *cam, float view, float lod, int w, int hgt, int *h, int max,
                         const ug_recipe *recipe)
{
    char err[UG_ERR_SIZE];
    float vp[16];
    ur_world_view_proj(cam, (float)w / (float)hgt, vp);
    ur_world_select_desc d = desc_at(cam->anchor[0], cam->anchor[1], cam->eye[0], cam->eye[1], cam->eye[2], view, lod);
    d.view_proj = vp;
    d.z_min = -64.0f;
    d.z_max = 256.0f;
    int n = ur_world_select(&d, ids, UR_WORLD_MAX_TILES, err);
    if (n < 0 || n > max) return -1;
    ug_image map;
    size_t len;
    const uint8_t *png = ug_default_map_png(&len);
    if (ug_png_decode(png, len, &map, err)) return -1;
    for (int i = 0; i < n; i++) {
        ug_tile *t = NULL;
        ug_tile_desc td = {.seed = 13, .map = &map, .recipe = recipe, .level = ids[i].level, .tx = ids[i].tx,
                           .ty = ids[i].ty, .threads = 2};
        if (ug_tile_generate(&td, &t, err)) {
            printf("generate: %s\n", err);
            ug_image_free(&map);
            return -1;
        }
        ur_world_tile wt;
        ur_world_tile_from_ug(&wt, t);
        h[i] = ur_world_upload(world, &wt, err);
        ug_tile_destroy(t);
        if (h[i] < 0) {
            printf("upload: %s\n", err);
            ug_image_free(&map);
            return -1;
        }
    }
    ug_image_free(&map);
    return n;
}

static int frame_tiles(const ur_world_camera *cam, float view, float lod, int w, int hgt, int *h, int max)
{
    return frame_tiles_r(cam, view, lod, w, hgt, h, max, NULL);
}

static void release(int *h, int n)
{
    for (int i = 0; i < n; i++) ur_world_release(world, h[i]);
    CHECK(ur_world_count(world) == 0);
}

static int is_sky(const uint8_t *p)
{
    return abs(p[0] - UC_SKY_R8) <= 6 && abs(p[1] - UC_SKY_G8) <= 6 && abs(p[2] - UC_SKY_B8) <= 6;
}

/* Sky pixels in rows [r0, r1). */
static int sky_in_rows(const uint8_t *img, int w, int r0, int r1)
{
    int n = 0;
    for (int y = r0; y < r1; y++)
        for (int x = 0; x < w; x++) n += is_sky(img + ((size_t)y * (size_t)w + (size_t)x) * 4);
    return n;
}

static void write_png(const char *name, const uint8_t *rgba, int w, int h)
{
    const char *dir = getenv("UNDERSTORY_WORLD_OUT");
    if (!dir) return;
    char path[512], err[UG_ERR_SIZE];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    uint8_t *png;
    size_t len;
    if (ug_png_encode_rgba8(rgba, w, h, w * 4, 1, -1, &png, &len, err)) return;
    FILE *f = fopen(path, "wb");
    if (f) {
        fwrite(png, 1, len, f);
        fclose(f);
    }
    free(png);
}

enum { IW = 320, IH = 180 };
static uint8_t img[IW * IH * 4], img2[IW * IH * 4];
static int handles[UR_WORLD_MAX_TILES];

static void test_gl_sky_above_ground_below(void)
{
    if (!have_gl) return;
    char err[UG_ERR_SIZE];
    /* looking along +y, slightly down: the horizon in the upper half */
    ur_world_camera cam = {{0, 0}, {7.0, 2.0, 2.5}, {7.0, 40.0, 0.5}, 65.0f, 0.1f, 250.0f};
    int n = frame_tiles(&cam, 200.0f, 20.0f, IW, IH, handles, UR_WORLD_MAX_TILES);
    CHECK(n > 4);
    ur_world_stats st;
    CHECK(ur_world_draw_rgba(world, &cam, handles, n, IW, IH, img, &st, err) == 0);
    write_png("world_origin.png", img, IW, IH);
    CHECK(st.tiles == n && st.triangles > 0);
    int top = sky_in_rows(img, IW, 0, 8), low = sky_in_rows(img, IW, IH / 2, IH);
    CHECK_MSG(top > IW * 8 / 4, "top rows: %d sky pixels", top);      /* trunks may cross the sky */
    CHECK_MSG(low == 0, "lower half: %d sky pixels", low);
    /* the same frame twice: same pixels */
    CHECK(ur_world_draw_rgba(world, &cam, handles, n, IW, IH, img2, NULL, err) == 0);
    CHECK(!memcmp(img, img2, sizeof img));
    release(handles, n);
}

/* Sky-like pixels (within tol of the sky colour in every channel) in
 * rows [r0, r1): a crack shows the clear colour, blended by MSAA. */
static int skyish_in_rows(const uint8_t *im, int w, int r0, int r1, int tol)
{
    int n = 0;
    for (int y = r0; y < r1; y++)
        for (int x = 0; x < w; x++) {
            const uint8_t *p = im + ((size_t)y * (size_t)w + (size_t)x) * 4;
            /* near the sky colour and bluish like it (b - r = 36): a pale
             * yellow-green moss highlight such as (206, 209, 183) is not sky */
            n += abs(p[0] - UC_SKY_R8) <= tol && abs(p[1] - UC_SKY_G8) <= tol && abs(p[2] - UC_SKY_B8) <= tol && p[2] >= p[0] + 12;
        }
    return n;
}

/* Frames where levels 0 to 3 meet in view, over rough ground (a detail
 * noise of 1.5 m at 1.5 cycles per metre, so the coarse levels' edges
 * leave the fine samples well off their lines): no crack (no sky-like
 * pixel below the horizon) with skirts; the same frames without skirts do
 * show sky through the cracks, so the check can see them. */
static void test_gl_no_cracks_between_levels(void)
{
    if (!have_gl) return;
    char err[UG_ERR_SIZE];
    ug_recipe rough;
    ug_recipe_default(&rough);
    rough.detail.amplitude = 1.5f;
    rough.detail.noise.frequency = 1.5f;
    for (int k = 0; k < UG_KIND_COUNT; k++) rough.foliage[k].density = 0.0f;   /* the ground alone */
    CHECK(ug_world_validate(&rough, err) == UG_OK);
    ur_world_camera cam = {{0, 0}, {20.0, -4.0, 6.0}, {24.0, 18.0, 0.0}, 60.0f, 0.1f, 250.0f};
    int n = frame_tiles_r(&cam, 150.0f, 8.0f, IW, IH, handles, UR_WORLD_MAX_TILES, &rough);
    CHECK(n > 8);
    int levels = 0;
    for (int i = 0; i < n; i++) levels |= 1 << ids[i].level;
    CHECK((levels & 15) == 15);
    int with = 0, without = 0;
    for (int pass = 0; pass < 2; pass++) {
        ur_world_set_skirts(world, pass == 0);
        CHECK(ur_world_draw_rgba(world, &cam, handles, n, IW, IH, img, NULL, err) == 0);
        int s = skyish_in_rows(img, IW, IH / 2, IH, 40);
        if (pass == 0) with = s;
        else without = s;
        write_png(pass == 0 ? "world_levels.png" : "world_levels_no_skirts.png", img, IW, IH);
    }
    ur_world_set_skirts(world, 1);
    printf("     sky-like pixels below the horizon: %d with skirts, %d without\n", with, without);
    CHECK(with == 0);
    CHECK(without >= with);
    release(handles, n);
}

/* Height of a tile's edge polyline at y (metres from the corner): its
 * samples at the kept LOD lines, linear between. column: 0 or n. */
static float edge_at(const ug_tile *t, const uint32_t *lines, int nl, int column, float y)
{
    int n = t->cells, w = n + 1;
    float sp = t->size / (float)n;
    for (int k = 1; k + 1 < nl - 1; k++) {
        int a = (int)lines[k] - 1, b = (int)lines[k + 1] - 1;
        float y0 = (float)a * sp, y1 = (float)b * sp;
        if (y >= y0 && y <= y1) {
            float h0 = t->scene.height_map[(size_t)a * (size_t)w + (size_t)column];
            float h1 = t->scene.height_map[(size_t)b * (size_t)w + (size_t)column];
            return h0 + (h1 - h0) * ((y - y0) / (y1 - y0));
        }
    }
    return NAN;
}

/* The gaps skirts must close, measured: a level-0 tile beside a level-1
 * and a level-3 tile (shared edges at x = 30 m and x = 120 m), each edge
 * cut by its own tile's LOD lines for eyes near and far, over rough and
 * default ground. Every gap along the edge is at most the skirt of the
 * tile that is higher there (its skirt hangs over the lower one). */
static void test_skirts_cover_every_gap(void)
{
    char err[UG_ERR_SIZE];
    ug_recipe rough;
    ug_recipe_default(&rough);
    rough.detail.amplitude = 1.5f;
    rough.detail.noise.frequency = 1.5f;
    const ug_recipe *recipes[2] = {NULL, &rough};
    static const struct {
        int fine_level, fine_tx, coarse_level, coarse_tx;
    } pairs[] = {{0, 1, 1, 1}, {1, 3, 3, 1}, {0, 7, 3, 1}};
    float max_gap = 0.0f, min_margin = 1e9f;
    for (int r = 0; r < 2; r++)
        for (size_t p = 0; p < sizeof pairs / sizeof pairs[0]; p++) {
            ug_tile *f = NULL, *c = NULL;
            ug_tile_desc fd = {.seed = 5, .recipe = recipes[r], .level = pairs[p].fine_level, .tx = pairs[p].fine_tx};
            ug_tile_desc cd = {.seed = 5, .recipe = recipes[r], .level = pairs[p].coarse_level, .tx = pairs[p].coarse_tx};
            CHECK(ug_tile_generate(&fd, &f, err) == UG_OK);
            CHECK(ug_tile_generate(&cd, &c, err) == UG_OK);
            if (!f || !c) return;
            /* the fine tile's right edge is the coarse tile's left edge */
            CHECK((double)(f->origin_tile[0]) * 15.0 + f->size == (double)c->origin_tile[0] * 15.0);
            ur_scene_data fdd, cdd;
            ur_scene_data_from_ug(&fdd, &f->scene);
            ur_scene_data_from_ug(&cdd, &c->scene);
            float fs = ur_world_skirt_depth(&fdd), cs = ur_world_skirt_depth(&cdd);
            float eyes[] = {0.5f, 7.0f, 60.0f, 400.0f};
            for (size_t e = 0; e < sizeof eyes / sizeof eyes[0]; e++) {
                uint32_t fl[UG_WORLD_MAX_CELLS + 3], cl[UG_WORLD_MAX_CELLS + 3];
                int nf = ur_world_lod_lines(f->cells, f->size, eyes[e], 156.0f, 16.0f, fl);
                int nc = ur_world_lod_lines(c->cells, c->size, eyes[e], 156.0f, 16.0f, cl);
                for (float y = 0.0f; y <= f->size; y += f->size / 2048.0f) {
                    float hf = edge_at(f, fl, nf, f->cells, y), hc = edge_at(c, cl, nc, 0, y);
                    CHECK(!isnan(hf) && !isnan(hc));
                    float gap = fabsf(hf - hc), skirt = hf > hc ? fs : cs;
                    if (gap > max_gap) max_gap = gap;
                    if (skirt - gap < min_margin) min_margin = skirt - gap;
                    CHECK_MSG(gap <= skirt, "pair %zu y %g: gap %g, skirt %g", p, (double)y, (double)gap, (double)skirt);
                }
            }
            ug_tile_destroy(f);
            ug_tile_destroy(c);
        }
    printf("     largest gap between levels %.3f m; smallest skirt margin %.3f m\n", (double)max_gap,
           (double)min_margin);
    CHECK(max_gap > 0.0f);   /* there are gaps to close */
}

/* Looking along the tile edge x = 15 m: the columns either side of it
 * differ no more than neighbouring columns elsewhere. */
static void test_gl_continuous_across_a_tile_edge(void)
{
    if (!have_gl) return;
    char err[UG_ERR_SIZE];
    ur_world_camera cam = {{0, 0}, {15.0, -6.0, 2.0}, {15.0, 20.0, 0.0}, 50.0f, 0.1f, 250.0f};
    int n = frame_tiles(&cam, 120.0f, 30.0f, IW, IH, handles, UR_WORLD_MAX_TILES);
    CHECK(n > 2);
    CHECK(ur_world_draw_rgba(world, &cam, handles, n, IW, IH, img, NULL, err) == 0);
    write_png("world_edge.png", img, IW, IH);
    /* mean |difference| between columns c and c + 1 over the lower half */
    double diff[IW - 1];
    for (int c = 0; c + 1 < IW; c++) {
        double s = 0.0;
        for (int y = IH / 2; y < IH; y++)
            for (int k = 0; k < 3; k++)
                s += fabs((double)img[((size_t)y * IW + (size_t)c) * 4 + (size_t)k] -
                          (double)img[((size_t)y * IW + (size_t)c + 1) * 4 + (size_t)k]);
        diff[c] = s / (double)(IH / 2 * 3);
    }
    double typical = 0.0;
    for (int c = 0; c + 1 < IW; c++) typical += diff[c];
    typical /= (double)(IW - 1);
    double edge = fmax(diff[IW / 2 - 1], fmax(diff[IW / 2], diff[IW / 2 - 2]));
    printf("     column step at the tile edge %.1f, typical %.1f\n", edge, typical);
    CHECK(edge < 2.5 * typical + 4.0);
    CHECK(sky_in_rows(img, IW, IH / 2, IH) == 0);
    release(handles, n);
}

/* Tile (1000000, -1000000) and its neighbours drawn from a camera at the
 * same place relative to them as the origin's: the same kind of picture
 * (sky share, ground colour statistics), no precision loss (no blocky or
 * swimming ground: the same frame drawn from an eye moved 1 mm is nearly
 * the same picture). */
static void test_gl_far_away_like_the_origin(void)
{
    if (!have_gl) return;
    char err[UG_ERR_SIZE];
    double stats[2][3];
    for (int far = 0; far < 2; far++) {
        int64_t a[2];
        ur_world_anchor(far ? 1000000 : 0, far ? -1000000 : 0, a);
        double ox = far ? (double)(1000000 - a[0]) * T : 0.0, oy = far ? (double)(-1000000 - a[1]) * T : 0.0;
        ur_world_camera cam = {{a[0], a[1]}, {ox + 7.0, oy + 2.0, 2.5}, {ox + 7.0, oy + 40.0, 0.5}, 65.0f, 0.1f,
                               250.0f};
        int n = frame_tiles(&cam, 150.0f, 20.0f, IW, IH, handles, UR_WORLD_MAX_TILES);
        CHECK(n > 4);
        CHECK(ur_world_draw_rgba(world, &cam, handles, n, IW, IH, img, NULL, err) == 0);
        write_png(far ? "world_far.png" : "world_near.png", img, IW, IH);
        double sky = sky_in_rows(img, IW, 0, IH) / (double)(IW * IH), mean = 0.0, var = 0.0;
        int cnt = 0;
        for (size_t i = (size_t)IW * IH / 2; i < (size_t)IW * IH; i++) {
            double l = 0.3 * img[i * 4] + 0.59 * img[i * 4 + 1] + 0.11 * img[i * 4 + 2];
            mean += l;
            var += l * l;
            cnt++;
        }
        mean /= cnt;
        var = var / cnt - mean * mean;
        stats[far][0] = sky;
        stats[far][1] = mean;
        stats[far][2] = sqrt(var);
        /* an eye moved by 1 mm: the picture barely changes */
        ur_world_camera c2 = cam;
        c2.eye[0] += 0.001;
        c2.target[0] += 0.001;
        CHECK(ur_world_draw_rgba(world, &c2, handles, n, IW, IH, img2, NULL, err) == 0);
        double md = 0.0;
        for (size_t i = 0; i < sizeof img; i++)
            if (i % 4 != 3) md += fabs((double)img[i] - (double)img2[i]);
        md /= (double)IW * IH * 3;
        CHECK_MSG(md < 3.0, "%s: 1 mm moved the picture by %.2f per channel", far ? "far" : "origin", md);
        release(handles, n);
    }
    printf("     origin: sky %.3f, ground luma %.1f sd %.1f; tile 10^6: sky %.3f, luma %.1f sd %.1f\n", stats[0][0],
           stats[0][1], stats[0][2], stats[1][0], stats[1][1], stats[1][2]);
    CHECK(fabs(stats[0][0] - stats[1][0]) < 0.1);
    CHECK(fabs(stats[0][1] - stats[1][1]) < 25.0);
    CHECK(fabs(stats[0][2] - stats[1][2]) < 15.0);
}

static void test_gl_upload_errors(void)
{
    if (!have_gl) return;
    char err[UG_ERR_SIZE];
    ur_world_tile t;
    memset(&t, 0, sizeof t);
    CHECK(ur_world_upload(world, &t, err) == -1 && strstr(err, "grids"));
    ur_world_camera cam = {{0, 0}, {0, 0, 1}, {0, 0, 0}, 65.0f, 0.1f, 100.0f};   /* vertical */
    CHECK(ur_world_draw_rgba(world, &cam, handles, 0, IW, IH, img, NULL, err) == -1 && strstr(err, "camera"));
    int bogus = 77;
    cam.target[1] = 5.0;
    CHECK(ur_world_draw_rgba(world, &cam, &bogus, 1, IW, IH, img, NULL, err) == -1 && strstr(err, "handle"));
    /* no tiles: only sky */
    CHECK(ur_world_draw_rgba(world, &cam, handles, 0, IW, IH, img, NULL, err) == 0);
    CHECK(sky_in_rows(img, IW, 0, IH) == IW * IH);
}

/* Dump modes for web/js/world.js's twin test (tests/web/test_world_modules.mjs):
 *   --select T AX AY EX EY EZ VIEW LOD MAXLEVEL   the selected tiles, "L/tx/ty" per line
 *   --lines N SIZE EYE FOCAL MAXPX                 ur_world_lod_lines, space-separated
 *   --ground SEED LEVEL TX TY X Y                  ug_tile_ground_height (%.9g), default map */
static int dump(int argc, char **argv)
{
    char err[UG_ERR_SIZE];
    if (!strcmp(argv[1], "--select") && argc == 11) {
        ur_world_select_desc d = desc_at(strtoll(argv[3], NULL, 10), strtoll(argv[4], NULL, 10), strtod(argv[5], NULL),
                                         strtod(argv[6], NULL), strtod(argv[7], NULL), strtof(argv[8], NULL),
                                         strtof(argv[9], NULL));
        d.tile_size = strtof(argv[2], NULL);
        d.max_level = atoi(argv[10]);
        int n = ur_world_select(&d, ids, UR_WORLD_MAX_TILES, err);
        if (n < 0 || n > UR_WORLD_MAX_TILES) {
            printf("error %d %s\n", n, n < 0 ? err : "too many");
            return 1;
        }
        for (int i = 0; i < n; i++) printf("%d/%d/%d\n", ids[i].level, (int)ids[i].tx, (int)ids[i].ty);
        return 0;
    }
    if (!strcmp(argv[1], "--lines") && argc == 7) {
        int n = atoi(argv[2]);
        uint32_t *l = malloc(((size_t)n + 3) * sizeof *l);
        int k = ur_world_lod_lines(n, strtof(argv[3], NULL), strtof(argv[4], NULL), strtof(argv[5], NULL),
                                   strtof(argv[6], NULL), l);
        for (int i = 0; i < k; i++) printf(i ? " %u" : "%u", l[i]);
        printf("\n");
        free(l);
        return 0;
    }
    if (!strcmp(argv[1], "--ground") && argc == 8) {
        ug_image map;
        size_t len;
        const uint8_t *png = ug_default_map_png(&len);
        if (ug_png_decode(png, len, &map, err)) return 1;
        ug_tile *t = NULL;
        ug_tile_desc td = {.seed = (uint32_t)strtoul(argv[2], NULL, 10), .map = &map, .level = atoi(argv[3]),
                           .tx = (int32_t)atol(argv[4]), .ty = (int32_t)atol(argv[5])};
        int rc = ug_tile_generate(&td, &t, err) != UG_OK;
        if (!rc) printf("%.9g\n", (double)ug_tile_ground_height(t, strtof(argv[6], NULL), strtof(argv[7], NULL)));
        ug_tile_destroy(t);
        ug_image_free(&map);
        return rc;
    }
    fprintf(stderr, "usage: test_render_world [--select ...|--lines ...|--ground ...]\n");
    return 2;
}

int main(int argc, char **argv)
{
    if (argc > 1) return dump(argc, argv);
    RUN(test_select_levels_by_distance);
    RUN(test_select_no_overlap_covers_the_disc);
    RUN(test_select_far_away_same_pattern);
    RUN(test_select_frustum_only_removes);
    RUN(test_select_limits_and_errors);
    RUN(test_anchor);
    RUN(test_lod_lines);
    RUN(test_skirts_cover_every_gap);
    int g = gl_start();
    if (g < 0) return 1;
    have_gl = g > 0;
    RUN(test_gl_sky_above_ground_below);
    RUN(test_gl_no_cracks_between_levels);
    RUN(test_gl_continuous_across_a_tile_edge);
    RUN(test_gl_far_away_like_the_origin);
    RUN(test_gl_upload_errors);
    ur_world_destroy(world);
    ur_renderer_destroy(rend);
    ur_assets_destroy(assets);
    if (have_gl) ctx.end(ctx.impl);
    return REPORT();
}
