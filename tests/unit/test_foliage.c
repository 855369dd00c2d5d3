/* test_foliage.c - instance scattering: the mean count matches the integral
 * of the density, the limit holds, brighter channels give more instances,
 * kinds are independent, instances stand on ug_ground_height, and yaw,
 * scale and stretch stay in their ranges. */
#include <stdint.h>

#include "check.h"
#include "foliage.h"
#include "noise.h"
#include "terrain.h"
#include "ug.h"

static ug_image make_map(int w, int h, uint8_t green, int gradient)
{
    ug_image m = {w, h, malloc((size_t)w * (size_t)h * 4)};
    for (int v = 0; v < h; v++)
        for (int u = 0; u < w; u++) {
            uint8_t *p = m.rgba + ((size_t)v * (size_t)w + (size_t)u) * 4;
            p[0] = (uint8_t)(v * 7);
            p[1] = (uint8_t)(gradient ? u * 255 / (w - 1) : green);
            p[2] = (uint8_t)(gradient ? v * 255 / (h - 1) : green);
            p[3] = 255;
        }
    return m;
}

static ug_scene *gen(uint32_t seed, const ug_image *map, const ug_recipe *r, int threads)
{
    char err[UG_ERR_SIZE];
    ug_scene *s = NULL;
    ug_generate_desc d = {.seed = seed, .map = map, .recipe = r, .threads = threads};
    ug_status st = ug_scene_generate(&d, &s, err);
    CHECK_MSG(st == UG_OK, "%s", err);
    return s;
}

/* The density of docs/reference.md, rebuilt here from the documented pieces and
 * integrated with a midpoint rule on a grid much finer than the chunks. */
static double density_integral(uint32_t seed, const ug_recipe *r, ug_kind k, const ug_image *map)
{
    const ug_foliage_recipe *f = &r->foliage[k];
    char name[32];
    snprintf(name, sizeof name, "foliage.%s", ug_kind_name(k));
    ug_octaves o;
    ug_octaves_init(&o, &f->noise, ug_subseed(ug_subseed(seed, name), "density"));
    const int N = 240;
    double dx = ((double)f->bounds[2] - f->bounds[0]) / N, dy = ((double)f->bounds[3] - f->bounds[1]) / N;
    double sum = 0;
    for (int j = 0; j < N; j++)
        for (int i = 0; i < N; i++) {
            float x = (float)(f->bounds[0] + (i + 0.5) * dx), y = (float)(f->bounds[1] + (j + 0.5) * dy);
            double d = f->density * (0.5 * ug_noise_perlin_fbm(&o, x, y) + 0.5);
            if (f->channel != UG_CH_NONE) {
                double c = ug_map_sample(map, f->channel, r->extent, x, y);
                d *= f->channel_gain * c * c + f->channel_bias;
            }
            sum += d;
        }
    return sum * dx * dy;
}

static void test_mean_count_matches_density_integral(void)
{
    ug_recipe r;
    ug_recipe_default(&r);
    r.grid[0] = r.grid[1] = 16;
    r.foliage[UG_TREE].limit = 0; /* unlimited, so its mean is the integral too */
    ug_image map = make_map(32, 32, 0, 1);
    const int seeds = 40;
    double count[UG_KIND_COUNT] = {0}, expect[UG_KIND_COUNT] = {0};
    for (int s = 0; s < seeds; s++) {
        uint32_t seed = (uint32_t)s * 2654435761u;
        ug_scene *sc = gen(seed, &map, &r, 1);
        if (!sc)
            return;
        for (int k = 0; k < UG_KIND_COUNT; k++) {
            count[k] += sc->foliage[k].count;
            expect[k] += density_integral(seed, &r, (ug_kind)k, &map);
        }
        ug_scene_destroy(sc);
    }
    /* Tolerance: the count is a sum of per-chunk floor(e + U), whose mean is
     * e and whose variance frac(e)(1 - frac(e)) is at most min(e, 1/4), so
     * the sampling s.d. is at most sqrt(min(total, chunks / 4)); the
     * chunk-centre rule differs from the fine integral by well under 0.5%
     * for noise of at most 1.6 cycles/m on 15 cm chunks. Allowed: 1% + 4 s.d. */
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        double tol = 0.01 * expect[k] + 4 * sqrt(fmin(expect[k], seeds * 1e4 / 4));
        printf("  %-8s mean count %9.2f, integral of the density %9.2f (%+.3f%%)\n", ug_kind_name((ug_kind)k),
               count[k] / seeds, expect[k] / seeds, 100 * (count[k] - expect[k]) / expect[k]);
        CHECK_NEAR(count[k], expect[k], tol);
    }
    free(map.rgba);
}

static void test_limit(void)
{
    ug_recipe r;
    ug_recipe_default(&r);
    r.grid[0] = r.grid[1] = 32;
    ug_image map = make_map(16, 16, 200, 0);
    ug_scene *a = gen(13, &map, &r, 1);
    r.foliage[UG_BUSH].limit = 25;
    ug_scene *b = gen(13, &map, &r, 1);
    if (a && b) {
        CHECK(a->foliage[UG_TREE].count == 60); /* default tree limit */
        CHECK(b->foliage[UG_BUSH].count == 25);
        CHECK(a->foliage[UG_BUSH].count > 25);
        /* the kept instances are a subset of the unlimited ones, in chunk order */
        int at = 0, found = 0;
        for (int i = 0; i < b->foliage[UG_BUSH].count; i++)
            for (; at < a->foliage[UG_BUSH].count; at++)
                if (!memcmp(a->foliage[UG_BUSH].matrices + 16 * at, b->foliage[UG_BUSH].matrices + 16 * i, 64)) {
                    found++;
                    at++;
                    break;
                }
        CHECK(found == 25);
        /* and they are spread over the bounds, not the first 25 chunks */
        float ymax = 0;
        for (int i = 0; i < 25; i++)
            ymax = fmaxf(ymax, b->foliage[UG_BUSH].matrices[16 * i + 13]);
        CHECK(ymax > 7.5f);
    }
    ug_scene_destroy(a);
    ug_scene_destroy(b);
    free(map.rgba);
}

static void test_brighter_channel_more_instances(void)
{
    ug_recipe r;
    ug_recipe_default(&r);
    r.grid[0] = r.grid[1] = 16;
    r.foliage[UG_TREE].limit = 0;
    ug_image dark = make_map(8, 8, 0, 0), mid = make_map(8, 8, 128, 0), bright = make_map(8, 8, 255, 0);
    ug_scene *a = gen(7, &dark, &r, 1), *b = gen(7, &mid, &r, 1), *c = gen(7, &bright, &r, 1);
    if (a && b && c) {
        for (int k = 0; k < UG_KIND_COUNT; k++) {
            int na = a->foliage[k].count, nb = b->foliage[k].count, nc = c->foliage[k].count;
            if (r.foliage[k].channel == UG_CH_NONE) {
                CHECK(na == nb && nb == nc); /* bush: no multiplier */
            } else {
                CHECK_MSG(na < nb && nb < nc, "%s: %d %d %d", ug_kind_name((ug_kind)k), na, nb, nc);
                /* multiplier 2 C^2 + 0.1: 0.1 -> 2.1 */
                CHECK(nc > 10 * na);
            }
        }
    }
    ug_scene_destroy(a); ug_scene_destroy(b); ug_scene_destroy(c);
    free(dark.rgba); free(mid.rgba); free(bright.rgba);
}

static int same_instances(const ug_instances *a, const ug_instances *b)
{
    return a->count == b->count && !memcmp(a->matrices, b->matrices, (size_t)a->count * 64);
}

static void test_kinds_are_independent(void)
{
    ug_recipe r;
    ug_recipe_default(&r);
    r.grid[0] = r.grid[1] = 64;
    ug_image map = make_map(16, 16, 0, 1);
    ug_scene *a = gen(99, &map, &r, 2);
    r.foliage[UG_BUSH].density = 3.0f;
    r.foliage[UG_BUSH].chunks[0] = 37;
    r.foliage[UG_SHRUB].scale[1] = 5.0f;
    r.foliage[UG_SHRUB].noise.octaves = 2;
    ug_scene *b = gen(99, &map, &r, 2);
    if (a && b) {
        CHECK(same_instances(&a->foliage[UG_SAPLING], &b->foliage[UG_SAPLING]));
        CHECK(same_instances(&a->foliage[UG_TREE], &b->foliage[UG_TREE]));
        CHECK(!same_instances(&a->foliage[UG_BUSH], &b->foliage[UG_BUSH]));
        CHECK(!same_instances(&a->foliage[UG_SHRUB], &b->foliage[UG_SHRUB]));
        CHECK(!memcmp(a->height_map, b->height_map, 64 * 64 * 4));
    }
    ug_scene *c = gen(100, &map, &r, 2);
    if (b && c)
        for (int k = 0; k < UG_KIND_COUNT; k++)
            CHECK(!same_instances(&b->foliage[k], &c->foliage[k])); /* another seed */
    ug_scene_destroy(a); ug_scene_destroy(b); ug_scene_destroy(c);
    free(map.rgba);
}

static void test_instances_on_ground_and_in_range(void)
{
    ug_recipe r;
    ug_recipe_default(&r);
    ug_image map = make_map(32, 32, 0, 1);
    ug_scene *s = gen(13, &map, &r, 2);
    if (!s)
        return;
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        const ug_foliage_recipe *f = &r.foliage[k];
        const ug_instances *in = &s->foliage[k];
        CHECK(in->count > 0);
        int bad = 0;
        double yaw_sum_c = 0, yaw_sum_s = 0;
        for (int i = 0; i < in->count; i++) {
            const float *m = in->matrices + 16 * i;
            float x = m[12], y = m[13], z = m[14];
            bad += z != ug_ground_height(s->height_map, s->width, s->height, s->extent, x, y);
            bad += !(x >= f->bounds[0] && x <= f->bounds[2] && y >= f->bounds[1] && y <= f->bounds[3]);
            float sc = sqrtf(m[0] * m[0] + m[1] * m[1]);
            bad += !(sc >= f->scale[0] * 0.99999f && sc <= f->scale[1] * 1.00001f);
            bad += fabsf(m[4] + m[1]) > 1e-6f || fabsf(m[5] - m[0]) > 1e-6f; /* rotation about z */
            float st = m[10] / sc;
            bad += !(st >= f->stretch[0] * 0.9999f && st <= f->stretch[1] * 1.0001f);
            bad += m[2] != 0 || m[3] != 0 || m[6] != 0 || m[7] != 0 || m[8] != 0 || m[9] != 0 || m[11] != 0 ||
                   m[15] != 1.0f;
            yaw_sum_c += m[0] / sc;
            yaw_sum_s += m[1] / sc;
        }
        CHECK_MSG(bad == 0, "%s: %d bad instances", ug_kind_name((ug_kind)k), bad);
        /* yaw uniform over the circle: the mean direction is near zero */
        if (in->count > 400)
            CHECK(hypot(yaw_sum_c, yaw_sum_s) / in->count < 0.1);
    }
    /* trees reach past the square to 22.5 m */
    float tmax = 0;
    for (int i = 0; i < s->foliage[UG_TREE].count; i++)
        tmax = fmaxf(tmax, fmaxf(s->foliage[UG_TREE].matrices[16 * i + 12], s->foliage[UG_TREE].matrices[16 * i + 13]));
    CHECK(tmax > 15.0f);
    ug_scene_destroy(s);
    free(map.rgba);
}

static void test_too_many_instances(void)
{
    ug_recipe r;
    ug_recipe_default(&r);
    r.grid[0] = r.grid[1] = 8;
    r.foliage[UG_SHRUB].density = 9000.0f;
    char err[UG_ERR_SIZE];
    ug_scene *s = (ug_scene *)1;
    ug_generate_desc d = {.seed = 1, .recipe = &r};
    CHECK(ug_scene_generate(&d, &s, err) == UG_ERR_LIMIT);
    CHECK(s == NULL);
    CHECK(strstr(err, "foliage.shrub") != NULL);
    printf("  message: %s\n", err);
    /* with a limit, more candidates than the limit are fine */
    r.foliage[UG_SHRUB].density = 300.0f;
    r.foliage[UG_SHRUB].limit = 1000;
    ug_scene *t = gen(1, NULL, &r, 2);
    if (t)
        CHECK(t->foliage[UG_SHRUB].count == 1000);
    ug_scene_destroy(t);

    /* the foliage module's own guard (below the recipe validation): counts
     * are bounded before anything is allocated from them */
    r.foliage[UG_SHRUB].density = 90000.0f;
    r.foliage[UG_SHRUB].limit = 0;
    const float hm[1] = {0.0f};
    ug_foliage_job j;
    CHECK(ug_foliage_begin(&j, UG_SHRUB, &r.foliage[UG_SHRUB], 1, NULL, r.extent, hm, 1, 1, err) == UG_OK);
    ug_foliage_count(&j, 0, 1);
    CHECK(ug_foliage_plan(&j, err) == UG_ERR_LIMIT);
    CHECK(strstr(err, "foliage.shrub") != NULL && j.out == NULL);
    printf("  message: %s\n", err);
    ug_foliage_end(&j);
}

int main(void)
{
    RUN(test_mean_count_matches_density_integral);
    RUN(test_limit);
    RUN(test_brighter_channel_more_instances);
    RUN(test_kinds_are_independent);
    RUN(test_instances_on_ground_and_in_range);
    RUN(test_too_many_instances);
    return REPORT();
}
