/* test_scene.c - ug_scene_generate: output independent of the thread count,
 * NULL map, timings, and errors for bad input. */
#include <stdint.h>

#include "check.h"
#include "ug.h"

static ug_image make_map(int w, int h)
{
    ug_image m = {w, h, malloc((size_t)w * (size_t)h * 4)};
    for (int v = 0; v < h; v++)
        for (int u = 0; u < w; u++) {
            uint8_t *p = m.rgba + ((size_t)v * (size_t)w + (size_t)u) * 4;
            p[0] = (uint8_t)((u * 13 + v * 7) & 0xff);
            p[1] = (uint8_t)((u * v) & 0xff);
            p[2] = (uint8_t)(255 - v * 255 / (h - 1));
            p[3] = 255;
        }
    return m;
}

static int same_scene(const ug_scene *a, const ug_scene *b)
{
    size_t cells = (size_t)a->width * (size_t)a->height * sizeof(float);
    if (a->width != b->width || a->height != b->height || memcmp(a->height_map, b->height_map, cells) ||
        memcmp(a->variant_map, b->variant_map, cells) || memcmp(a->leaf_layer_map, b->leaf_layer_map, cells) ||
        a->height_min != b->height_min || a->height_max != b->height_max)
        return 0;
    for (int k = 0; k < UG_KIND_COUNT; k++)
        if (a->foliage[k].count != b->foliage[k].count ||
            memcmp(a->foliage[k].matrices, b->foliage[k].matrices, (size_t)a->foliage[k].count * 64))
            return 0;
    return 1;
}

static void test_threads_invariance(void)
{
    ug_image map = make_map(64, 48);
    ug_recipe r;
    ug_recipe_default(&r);
    r.grid[0] = 250; /* not a multiple of the vector width or of the thread counts */
    r.grid[1] = 129;
    r.foliage[UG_BUSH].chunks[1] = 7; /* fewer chunk rows than some thread counts */
    const int threads[] = {1, 2, 3, 8};
    for (int m = 0; m < 2; m++) {
        ug_scene *ref = NULL;
        for (int t = 0; t < 4; t++) {
            char err[UG_ERR_SIZE];
            ug_scene *s = NULL;
            ug_generate_desc d = {.seed = 4242, .map = m ? &map : NULL, .recipe = &r, .threads = threads[t]};
            CHECK_MSG(ug_scene_generate(&d, &s, err) == UG_OK, "%s", err);
            if (!s)
                continue;
            if (!ref)
                ref = s;
            else {
                CHECK_MSG(same_scene(ref, s), "map %d: %d threads differ from 1", m, threads[t]);
                ug_scene_destroy(s);
            }
        }
        ug_scene_destroy(ref);
    }
    free(map.rgba);
}

static void test_default_and_null(void)
{
    char err[UG_ERR_SIZE];
    ug_scene *a = NULL, *b = NULL;
    ug_timings tm;
    memset(&tm, 0xff, sizeof tm);
    ug_generate_desc d = {.seed = 13, .timings = &tm}; /* NULL map, NULL recipe, 0 threads */
    CHECK(ug_scene_generate(&d, &a, err) == UG_OK);
    ug_recipe r;
    ug_recipe_default(&r);
    d.recipe = &r;
    d.timings = NULL;
    d.threads = 2;
    CHECK(ug_scene_generate(&d, &b, err) == UG_OK);
    if (a && b) {
        CHECK(same_scene(a, b));
        CHECK(a->seed == 13 && a->width == 256 && a->height == 256);
        CHECK(a->extent[0] == 15.0f && a->extent[1] == 15.0f);
        CHECK(a->foliage[UG_TREE].count <= 60); /* NULL map: multiplier 0.1, about 25 */
        for (int k = 0; k < UG_KIND_COUNT; k++)
            CHECK(a->foliage[k].count > 0 && a->foliage[k].matrices);
        CHECK(tm.height_ms >= 0 && tm.variant_ms >= 0 && tm.leaf_layer_ms >= 0);
        CHECK(tm.total_ms >= tm.height_ms && tm.total_ms < 60000);
        for (int k = 0; k < UG_KIND_COUNT; k++)
            CHECK(tm.foliage_ms[k] >= 0 && tm.foliage_ms[k] <= tm.total_ms);
    }
    /* another seed, another scene */
    ug_scene *c = NULL;
    d.seed = 14;
    CHECK(ug_scene_generate(&d, &c, err) == UG_OK);
    if (a && c)
        CHECK(memcmp(a->height_map, c->height_map, 256 * 256 * 4) != 0);
    ug_scene_destroy(a);
    ug_scene_destroy(b);
    ug_scene_destroy(c);
    ug_scene_destroy(NULL);
}

static void expect_error(const ug_generate_desc *d, ug_status want, const char *needle)
{
    char err[UG_ERR_SIZE] = "";
    ug_scene *s = (ug_scene *)&err; /* must be reset to NULL */
    ug_status st = ug_scene_generate(d, &s, err);
    CHECK_MSG(st == want, "status %d, want %d (%s)", st, want, err);
    CHECK(s == NULL);
    CHECK_MSG(strstr(err, needle) != NULL, "message '%s' lacks '%s'", err, needle);
}

static void test_errors(void)
{
    char err[UG_ERR_SIZE];
    CHECK(ug_scene_generate(NULL, NULL, err) == UG_ERR_INVALID);
    ug_scene *s = NULL;
    CHECK(ug_scene_generate(NULL, &s, err) == UG_ERR_INVALID && s == NULL);
    CHECK(ug_scene_generate(&(ug_generate_desc){0}, NULL, NULL) == UG_ERR_INVALID); /* NULL err is fine */

    ug_recipe r;
    ug_generate_desc d = {.seed = 1, .recipe = &r};
    ug_recipe_default(&r);
    r.grid[0] = 0;
    expect_error(&d, UG_ERR_INVALID, "grid");
    ug_recipe_default(&r);
    r.grid[1] = UG_MAX_GRID + 1;
    expect_error(&d, UG_ERR_INVALID, "grid");
    ug_recipe_default(&r);
    r.extent[0] = NAN;
    expect_error(&d, UG_ERR_INVALID, "extent");
    ug_recipe_default(&r);
    r.detail.noise.octaves = 13;
    expect_error(&d, UG_ERR_INVALID, "detail.noise.octaves");
    ug_recipe_default(&r);
    r.foliage[UG_TREE].bounds[2] = -1.0f;
    expect_error(&d, UG_ERR_INVALID, "foliage.tree.bounds");
    ug_recipe_default(&r);
    r.foliage[UG_BUSH].chunks[0] = 0;
    expect_error(&d, UG_ERR_INVALID, "foliage.bush.chunks");
    ug_recipe_default(&r);
    r.foliage[UG_SAPLING].limit = -1;
    expect_error(&d, UG_ERR_INVALID, "foliage.sapling.limit");
    ug_recipe_default(&r);
    r.foliage[UG_SHRUB].density = INFINITY;
    expect_error(&d, UG_ERR_INVALID, "foliage.shrub.density");

    ug_recipe_default(&r);
    ug_image bad = {0, 4, NULL};
    d.map = &bad;
    expect_error(&d, UG_ERR_INVALID, "map");
    uint8_t px[4] = {0};
    ug_image huge = {UG_MAP_MAX_DIM + 1, 1, px};
    d.map = &huge;
    expect_error(&d, UG_ERR_INVALID, "map");
    d.map = NULL;
    d.threads = -1;
    expect_error(&d, UG_ERR_INVALID, "threads");
}

int main(void)
{
    RUN(test_threads_invariance);
    RUN(test_default_and_null);
    RUN(test_errors);
    return REPORT();
}
