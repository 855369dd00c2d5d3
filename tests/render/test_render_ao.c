/* test_render_ao.c - the ground's ambient occlusion (render/ur_ao.c): open
 * flat ground is 1, a pit is darker at its bottom than on its rim, values
 * stay in [0, 1], instances darken only around their foot (trees more than
 * bushes, nothing beyond their radius), instances off the grid change
 * nothing, and the grid is deterministic.
 *
 * `test_render_ao --grid DIR W H EX EY OUT` reads DIR/height.f32 and
 * DIR/instances/<kind>.bin (as `understory generate` writes them) and writes
 * the occlusion grid to OUT (float32, little-endian, row-major): tests/web
 * compares web/js/ao.js with it bit for bit. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "ur.h"
#include "ur_ao.h"

enum { N = 64 };
static const float EXT = 8.0f;   /* 12.5 cm cells */

static void scene_of(ur_scene_data *s, float *hm)
{
    memset(s, 0, sizeof *s);
    s->width = s->height = N;
    s->extent[0] = s->extent[1] = EXT;
    s->height_map = s->variant_map = s->leaf_layer_map = hm;
}

static float at(const float *g, int i, int j) { return g[j * N + i]; }

static void test_flat_is_open(void)
{
    static float hm[N * N], ao[N * N];
    for (int i = 0; i < N * N; i++) hm[i] = 0.7f;
    ur_scene_data s;
    scene_of(&s, hm);
    CHECK(ur_ao_ground(&s, ao) == 0);
    for (int i = 0; i < N * N; i++) CHECK(ao[i] == 1.0f);
}

static void test_pit(void)
{
    static float hm[N * N], ao[N * N], again[N * N];
    for (int j = 0; j < N; j++)
        for (int i = 0; i < N; i++) {
            float dx = (float)(i - 32), dy = (float)(j - 32), r2 = dx * dx + dy * dy;
            hm[j * N + i] = r2 < 64.0f ? -0.5f * (1.0f - r2 / 64.0f) : 0.0f;   /* 1 m wide, 0.5 m deep */
        }
    ur_scene_data s;
    scene_of(&s, hm);
    CHECK(ur_ao_ground(&s, ao) == 0);
    float lo = 1.0f, hi = 0.0f;
    for (int i = 0; i < N * N; i++) {
        if (ao[i] < lo) lo = ao[i];
        if (ao[i] > hi) hi = ao[i];
    }
    CHECK(lo >= 0.0f && hi <= 1.0f);
    CHECK_MSG(at(ao, 32, 32) < 0.85f, "pit bottom %g", (double)at(ao, 32, 32));
    CHECK(at(ao, 32, 32) < at(ao, 36, 32) && at(ao, 36, 32) < at(ao, 41, 32));
    CHECK(at(ao, 2, 2) == 1.0f);   /* far from the pit: open */
    CHECK(ur_ao_ground(&s, again) == 0);
    CHECK(!memcmp(ao, again, sizeof ao));
}

static void test_contact(void)
{
    static float hm[N * N], ao[N * N];
    for (int i = 0; i < N * N; i++) hm[i] = 0.0f;
    /* a tree at (2, 2), a bush at (6, 6), scale 1; a bush far off the grid */
    static float tree[16], bush[32];
    for (int k = 0; k < 16; k++) tree[k] = bush[k] = bush[16 + k] = (k % 5 == 0) ? 1.0f : 0.0f;
    tree[12] = 2.0f; tree[13] = 2.0f;
    bush[12] = 6.0f; bush[13] = 6.0f;
    bush[16 + 12] = 50.0f; bush[16 + 13] = -40.0f;
    ur_scene_data s;
    scene_of(&s, hm);
    s.foliage[UG_TREE].count = 1;
    s.foliage[UG_TREE].matrices = tree;
    s.foliage[UG_BUSH].count = 2;
    s.foliage[UG_BUSH].matrices = bush;
    CHECK(ur_ao_ground(&s, ao) == 0);
    /* texel (i, j) centre: (i + 0.5) * 0.125 m */
    float foot_tree = at(ao, 15, 15), foot_bush = at(ao, 47, 47);
    CHECK_MSG(foot_tree < 0.8f && foot_bush < 0.9f && foot_tree < foot_bush, "tree %g bush %g",
              (double)foot_tree, (double)foot_bush);
    CHECK(at(ao, 15, 30) == 1.0f);    /* 1.9 m from the tree, off the bush */
    CHECK(at(ao, 47, 52) == 1.0f);    /* 0.6 m from the bush */
    int dark = 0;
    for (int i = 0; i < N * N; i++) dark += ao[i] < 1.0f;
    CHECK(dark > 20 && dark < 400);
}

static float *slurp_floats(const char *path, size_t n, int allow_short, size_t *got)
{
    FILE *f = fopen(path, "rb");
    float *d = malloc((n ? n : 1) * sizeof *d);
    *got = f && d ? fread(d, sizeof *d, n, f) : 0;
    if (f) fclose(f);
    if (!d || (!allow_short && *got != n)) {
        free(d);
        return NULL;
    }
    return d;
}

static int write_grid(char **a)
{
    int w = atoi(a[1]), h = atoi(a[2]);
    if (w < 1 || h < 1 || w > UG_MAX_GRID || h > UG_MAX_GRID) return 2;
    char path[4096];
    size_t got;
    snprintf(path, sizeof path, "%s/height.f32", a[0]);
    float *hm = slurp_floats(path, (size_t)w * (size_t)h, 0, &got);
    if (!hm) {
        fprintf(stderr, "cannot read %s\n", path);
        return 2;
    }
    ur_scene_data s;
    memset(&s, 0, sizeof s);
    s.width = w;
    s.height = h;
    s.extent[0] = strtof(a[3], NULL);
    s.extent[1] = strtof(a[4], NULL);
    s.height_map = s.variant_map = s.leaf_layer_map = hm;
    float *inst[UG_KIND_COUNT] = {0};
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        snprintf(path, sizeof path, "%s/instances/%s.bin", a[0], ug_kind_name((ug_kind)k));
        inst[k] = slurp_floats(path, (size_t)UG_MAX_INSTANCES * 16, 1, &got);
        s.foliage[k].count = (int)(got / 16);
        s.foliage[k].matrices = inst[k];
    }
    float *ao = malloc((size_t)w * (size_t)h * sizeof *ao);
    int rc = ao && ur_ao_ground(&s, ao) == 0 ? 0 : 1;
    FILE *f = rc ? NULL : fopen(a[5], "wb");
    if (!rc && (!f || fwrite(ao, sizeof *ao, (size_t)w * (size_t)h, f) != (size_t)w * (size_t)h)) rc = 1;
    if (f && fclose(f)) rc = 1;
    free(ao);
    free(hm);
    for (int k = 0; k < UG_KIND_COUNT; k++) free(inst[k]);
    return rc;
}

int main(int argc, char **argv)
{
    if (argc == 8 && !strcmp(argv[1], "--grid")) return write_grid(argv + 2);
    RUN(test_flat_is_open);
    RUN(test_pit);
    RUN(test_contact);
    return REPORT();
}
