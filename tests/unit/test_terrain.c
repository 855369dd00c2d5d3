/* test_terrain.c - the three grids: sample positions, scene-map orientation
 * and sampling, redder map -> higher ground, leaf layer 2-10 cm above the
 * ground, variant in [0, 1], rock patches, and the ground surface. */
#include <stdint.h>

#include "check.h"
#include "terrain.h"
#include "ug.h"

/* An in-memory map whose pixel (u, v) (v = 0 top row) is fn(u, v). */
static ug_image make_map(int w, int h, void (*fn)(int u, int v, uint8_t px[4]))
{
    ug_image m = {w, h, malloc((size_t)w * (size_t)h * 4)};
    for (int v = 0; v < h; v++)
        for (int u = 0; u < w; u++)
            fn(u, v, m.rgba + ((size_t)v * (size_t)w + (size_t)u) * 4);
    return m;
}

static void px_flat(int u, int v, uint8_t px[4]) { (void)u; (void)v; px[0] = px[1] = px[2] = 0; px[3] = 255; }
static void px_red(int u, int v, uint8_t px[4]) { (void)u; (void)v; px[0] = 255; px[1] = px[2] = 0; px[3] = 255; }
static void px_green(int u, int v, uint8_t px[4]) { (void)u; (void)v; px[1] = 255; px[0] = px[2] = 0; px[3] = 255; }
static void px_grad(int u, int v, uint8_t px[4])
{
    px[0] = (uint8_t)(255 - v * 255 / 31); /* red: 255 on the top row (far edge) */
    px[1] = (uint8_t)(u * 255 / 31);       /* green grows along +x */
    px[2] = (uint8_t)((u + v) & 0xff);
    px[3] = 255;
}

static ug_scene *gen(uint32_t seed, const ug_image *map, const ug_recipe *r)
{
    char err[UG_ERR_SIZE];
    ug_scene *s = NULL;
    ug_generate_desc d = {.seed = seed, .map = map, .recipe = r, .threads = 2};
    ug_status st = ug_scene_generate(&d, &s, err);
    CHECK_MSG(st == UG_OK, "%s", err);
    return s;
}

static void small_recipe(ug_recipe *r)
{
    ug_recipe_default(r);
    r->grid[0] = 80;
    r->grid[1] = 48;
    r->extent[1] = 10.0f;
    for (int k = 0; k < UG_KIND_COUNT; k++)
        r->foliage[k].chunks[0] = r->foliage[k].chunks[1] = 20;
}

static void test_grid_sample_positions(void)
{
    ug_recipe r;
    small_recipe(&r);
    ug_image map = make_map(32, 32, px_grad);
    ug_scene *s = gen(13, &map, &r);
    ug_terrain t;
    CHECK(ug_terrain_init(&t, &r, &map, 13) == 0);
    int bad = 0;
    for (int j = 0; s && j < s->height; j++)
        for (int i = 0; i < s->width; i++) {
            float x = ((float)i + 0.5f) * 15.0f / 80.0f, y = ((float)j + 0.5f) * 10.0f / 48.0f;
            size_t k = (size_t)j * 80 + (size_t)i;
            bad += s->height_map[k] != ug_terrain_height_at(&t, x, y);
            bad += s->variant_map[k] != ug_terrain_variant_at(&t, x, y);
            bad += s->leaf_layer_map[k] != ug_terrain_leaf_at(&t, x, y);
        }
    CHECK_MSG(bad == 0, "%d grid samples differ from the pointwise function at the texel centre", bad);
    CHECK(ug_terrain_row_y(&t, 0) == 0.5f * 10.0f / 48.0f);
    ug_terrain_free(&t);
    ug_scene_destroy(s);
    free(map.rgba);
}

static void test_map_sampling_orientation(void)
{
    /* 2x2 map: top-left red 10, top-right 20, bottom-left 30, bottom-right 40 */
    uint8_t px[16] = {10, 0, 0, 255, 20, 0, 0, 255, 30, 0, 0, 255, 40, 0, 0, 255};
    ug_image m = {2, 2, px};
    const float ext[2] = {4.0f, 4.0f};
    /* texel centres: column u at x = (u + 0.5) * 2, row v at y = 4 - (v + 0.5) * 2 */
    CHECK_NEAR(ug_map_sample(&m, UG_CH_RED, ext, 1.0f, 3.0f), 10.0 / 255, 1e-7); /* far-left */
    CHECK_NEAR(ug_map_sample(&m, UG_CH_RED, ext, 3.0f, 3.0f), 20.0 / 255, 1e-7);
    CHECK_NEAR(ug_map_sample(&m, UG_CH_RED, ext, 1.0f, 1.0f), 30.0 / 255, 1e-7); /* camera corner */
    CHECK_NEAR(ug_map_sample(&m, UG_CH_RED, ext, 3.0f, 1.0f), 40.0 / 255, 1e-7);
    CHECK_NEAR(ug_map_sample(&m, UG_CH_RED, ext, 2.0f, 2.0f), 25.0 / 255, 1e-6); /* bilinear centre */
    CHECK_NEAR(ug_map_sample(&m, UG_CH_RED, ext, 2.0f, 3.0f), 15.0 / 255, 1e-6);
    /* clamped to the edge, also far outside (trees reach 22.5 m) */
    CHECK_NEAR(ug_map_sample(&m, UG_CH_RED, ext, 0.0f, 4.0f), 10.0 / 255, 1e-7);
    CHECK_NEAR(ug_map_sample(&m, UG_CH_RED, ext, 50.0f, -9.0f), 40.0 / 255, 1e-7);
    CHECK(ug_map_sample(&m, UG_CH_GREEN, ext, 1.0f, 1.0f) == 0.0f);
    CHECK(ug_map_sample(&m, UG_CH_ALPHA, ext, 1.0f, 1.0f) == 1.0f);
    CHECK(ug_map_sample(&m, UG_CH_NONE, ext, 1.0f, 1.0f) == 0.0f);
    CHECK(ug_map_sample(NULL, UG_CH_RED, ext, 1.0f, 1.0f) == 0.0f);
}

static double mean(const float *v, size_t n)
{
    double s = 0;
    for (size_t i = 0; i < n; i++)
        s += v[i];
    return s / (double)n;
}

static void test_redder_map_higher_ground(void)
{
    ug_recipe r;
    small_recipe(&r);
    ug_image flat = make_map(8, 8, px_flat), red = make_map(8, 8, px_red), grad = make_map(32, 32, px_grad);
    ug_scene *a = gen(5, &flat, &r), *b = gen(5, &red, &r), *c = gen(5, &grad, &r), *n = gen(5, NULL, &r);
    size_t cells = 80 * 48;
    if (a && b && c && n) {
        /* base = 2 * R^2: full red lifts every sample by exactly 2 m (rocks and detail are the same) */
        double worst = 0;
        for (size_t i = 0; i < cells; i++)
            worst = fmax(worst, fabs((double)b->height_map[i] - a->height_map[i] - 2.0));
        CHECK(worst < 1e-5);
        CHECK(memcmp(a->height_map, n->height_map, cells * 4) == 0); /* NULL map = zeros */
        /* gradient map: red 255 on the top row = far edge y = extent: the far rows are higher */
        double near_rows = mean(c->height_map, 80 * 4), far_rows = mean(c->height_map + 80 * 44, 80 * 4);
        CHECK_MSG(far_rows > near_rows + 1.5, "near %g far %g", near_rows, far_rows);
        CHECK(c->height_min <= c->height_max);
        float lo = c->height_map[0], hi = lo;
        for (size_t i = 0; i < cells; i++) {
            lo = fminf(lo, c->height_map[i]);
            hi = fmaxf(hi, c->height_map[i]);
        }
        CHECK(lo == c->height_min && hi == c->height_max);
    }
    ug_scene_destroy(a); ug_scene_destroy(b); ug_scene_destroy(c); ug_scene_destroy(n);
    free(flat.rgba); free(red.rgba); free(grad.rgba);
}

static void test_leaf_layer_and_variant(void)
{
    ug_recipe r;
    small_recipe(&r);
    ug_image green = make_map(4, 4, px_green), flat = make_map(4, 4, px_flat);
    for (uint32_t seed = 0; seed < 6; seed++) {
        ug_scene *s = gen(seed * 1000003u, &green, &r), *f = gen(seed * 1000003u, &flat, &r);
        if (!s || !f)
            break;
        size_t cells = (size_t)s->width * (size_t)s->height;
        float dmin = 1, dmax = 0, vmin = 1, vmax = 0;
        for (size_t i = 0; i < cells; i++) {
            float d = s->leaf_layer_map[i] - s->height_map[i];
            dmin = fminf(dmin, d);
            dmax = fmaxf(dmax, d);
            vmin = fminf(vmin, fminf(s->variant_map[i], f->variant_map[i]));
            vmax = fmaxf(vmax, fmaxf(s->variant_map[i], f->variant_map[i]));
        }
        CHECK_MSG(dmin >= 0.02f - 1e-5f && dmax <= 0.10f + 1e-5f, "leaf offset [%g, %g]", (double)dmin, (double)dmax);
        CHECK(dmax - dmin > 0.01f); /* it does vary */
        CHECK(vmin >= 0.0f && vmax <= 1.0f);
        CHECK(mean(s->variant_map, cells) > mean(f->variant_map, cells) + 0.05); /* greener -> more soil */
        ug_scene_destroy(s);
        ug_scene_destroy(f);
    }
    free(green.rgba);
    free(flat.rgba);
}

static void test_rock_patches(void)
{
    /* rockiness masks the ridges in patches: some ground has rocks, most has none */
    ug_recipe r;
    ug_recipe_default(&r);
    ug_terrain t;
    CHECK(ug_terrain_init(&t, &r, NULL, 13) == 0);
    long rocky = 0, n = 0;
    float top = 0;
    for (int seed = 0; seed < 4; seed++) {
        ug_terrain_free(&t);
        CHECK(ug_terrain_init(&t, &r, NULL, (uint32_t)seed) == 0);
        for (int j = 0; j < 100; j++)
            for (int i = 0; i < 100; i++) {
                float v = ug_terrain_rocks_at(&t, (float)i * 0.15f, (float)j * 0.15f);
                CHECK(v >= 0.0f);
                rocky += v > 0.0f;
                top = fmaxf(top, v);
                n++;
            }
    }
    double frac = (double)rocky / (double)n;
    printf("  rocky fraction %.3f, highest rock term %.3f\n", frac, (double)top);
    CHECK(frac > 0.005 && frac < 0.6);
    CHECK(top > 0.02f && top < 0.4f); /* at most 0.2 * 2 (Worley L1 < 2) */
    ug_terrain_free(&t);
}

static void test_ground_height_surface(void)
{
    /* 3x2 grid over 6 x 4 m: texel centres at x = 1, 3, 5 and y = 1, 3 */
    const float hm[6] = {0, 1, 2, 10, 20, 40};
    const float ext[2] = {6.0f, 4.0f};
    CHECK(ug_ground_height(hm, 3, 2, ext, 1.0f, 1.0f) == 0.0f);
    CHECK(ug_ground_height(hm, 3, 2, ext, 5.0f, 3.0f) == 40.0f);
    CHECK(ug_ground_height(hm, 3, 2, ext, 3.0f, 3.0f) == 20.0f);
    /* cell (0,0)-(1,1), split on the diagonal (i,j)-(i+1,j+1):
     * below the diagonal (fx > fy) the triangle (0,0) (1,0) (1,1) */
    CHECK_NEAR(ug_ground_height(hm, 3, 2, ext, 2.5f, 1.5f), 0 + (1 - 0) * 0.75 + (20 - 1) * 0.25, 1e-5);
    /* above it (fx < fy) the triangle (0,0) (1,1) (0,1) */
    CHECK_NEAR(ug_ground_height(hm, 3, 2, ext, 1.5f, 2.5f), 0 + (20 - 10) * 0.25 + (10 - 0) * 0.75, 1e-5);
    /* on the diagonal both agree: the mean of the diagonal ends */
    CHECK_NEAR(ug_ground_height(hm, 3, 2, ext, 2.0f, 2.0f), 10.0, 1e-5);
    /* border ring: edge heights out to 0 and extent, and beyond */
    CHECK(ug_ground_height(hm, 3, 2, ext, 0.0f, 1.0f) == 0.0f);
    CHECK(ug_ground_height(hm, 3, 2, ext, 6.0f, 0.0f) == 2.0f);
    CHECK(ug_ground_height(hm, 3, 2, ext, 100.0f, 100.0f) == 40.0f);
    CHECK_NEAR(ug_ground_height(hm, 3, 2, ext, -5.0f, 2.0f), 5.0, 1e-5);
    /* continuity across cell edges */
    CHECK_NEAR(ug_ground_height(hm, 3, 2, ext, 2.9999f, 1.7f), ug_ground_height(hm, 3, 2, ext, 3.0001f, 1.7f), 1e-2);
    const float one = 7.0f;
    CHECK(ug_ground_height(&one, 1, 1, ext, 3.0f, 3.0f) == 7.0f);
}

int main(void)
{
    RUN(test_grid_sample_positions);
    RUN(test_map_sampling_orientation);
    RUN(test_redder_map_higher_ground);
    RUN(test_leaf_layer_and_variant);
    RUN(test_rock_patches);
    RUN(test_ground_height_surface);
    return REPORT();
}
