/* test_render_lod.c - the terrain level of detail (render/ur_lod.c): line
 * selection (ends, order, alignment, the on-screen bound, greediness, no
 * LOD when disabled), the ground list (the full grid when every line is
 * kept, the whole area covered otherwise) and the leaf list (exactly the
 * coarse cells holding a flagged grid cell, against a brute-force count). */
#include <stdint.h>
#include "check.h"
#include "ur_lod.h"

enum { W = 256, VW = W + 2 };
static const float EXTENT = 15.0f;

static float vpos(uint32_t a)
{
    if (a == 0) return 0.0f;
    if (a >= W + 1) return EXTENT;
    return ((float)a - 0.5f) * (EXTENT / (float)W);
}

static float span_dist(float eye, uint32_t a, uint32_t b)
{
    float lo = vpos(a), hi = vpos(b);
    return eye < lo ? lo - eye : (eye > hi ? eye - hi : 0.0f);
}

static void test_disabled_keeps_every_line(void)
{
    uint32_t l[VW];
    CHECK(ur_lod_lines(W, EXTENT, 1.0f, 565.0f, 0.0f, l) == VW);
    for (uint32_t i = 0; i < VW; i++) CHECK(l[i] == i);
    /* an eye far away with LOD off: still every line */
    CHECK(ur_lod_lines(W, EXTENT, 1e4f, 565.0f, -1.0f, l) == VW);
}

static void check_lines(float eye, float focal, float max_px)
{
    uint32_t l[VW];
    int n = ur_lod_lines(W, EXTENT, eye, focal, max_px, l);
    CHECK(n >= 2 && n <= VW);
    CHECK(l[0] == 0 && l[n - 1] == W + 1);
    for (int i = 0; i + 1 < n; i++) {
        uint32_t a = l[i], b = l[i + 1], s = b - a;
        CHECK_MSG(b > a, "eye %g: lines %u %u not ascending", eye, a, b);
        uint32_t step = 1;
        while (step < s) step <<= 1;
        /* a power-of-two step dividing its start, or the last (clamped) span */
        CHECK_MSG((step == s && step <= UR_LOD_MAX_STEP && a % s == 0) || b == W + 1,
                  "eye %g: span %u..%u", eye, a, b);
        /* the on-screen bound of every coarse span */
        if (s > 1)
            CHECK_MSG((vpos(b) - vpos(a)) * focal <= max_px * span_dist(eye, a, b), "eye %g: span %u..%u too big",
                      eye, a, b);
        /* greedy: twice the step would have broken the bound (or alignment) */
        uint32_t s2 = s * 2, b2 = a + s2 > W + 1 ? W + 1 : a + s2;
        if (b < W + 1 && s2 <= UR_LOD_MAX_STEP && a % s2 == 0)
            CHECK_MSG(!((vpos(b2) - vpos(a)) * focal <= max_px * span_dist(eye, a, b2)),
                      "eye %g: span %u..%u could have been %u..%u", eye, a, b, a, b2);
    }
}

static void test_lines_properties(void)
{
    const float eyes[] = {1.0f, -3.0f, 0.0f, 7.5f, 14.9f, 15.0f, 22.0f, 1e5f, -1e5f};
    for (size_t i = 0; i < sizeof eyes / sizeof eyes[0]; i++)
        for (float px = 4.0f; px <= 64.0f; px *= 2.0f) check_lines(eyes[i], 565.0f, px);
}

static void test_lines_coarser_far_away(void)
{
    uint32_t l[VW];
    /* the reference camera's x (1 m), 720 px high, 65 degrees, 16 px */
    int n = ur_lod_lines(W, EXTENT, 1.0f, 565.2f, 16.0f, l);
    CHECK_MSG(n < VW * 2 / 3, "%d lines", n);
    /* fine around the eye: 1 m +- 0.5 m keeps every line */
    for (int i = 0; i + 1 < n; i++)
        if (vpos(l[i + 1]) < 1.5f) CHECK(l[i + 1] - l[i] == 1);
    /* 14 m away a 4-cell span is 14 px on screen, an 8-cell one 19 px */
    CHECK(l[n - 2] - l[n - 3] == 4);
    /* an eye far off the terrain: every span coarse */
    n = ur_lod_lines(W, EXTENT, 1e4f, 565.2f, 16.0f, l);
    CHECK(n == (W + UR_LOD_MAX_STEP - 1) / UR_LOD_MAX_STEP + 1 + (W % UR_LOD_MAX_STEP == 0));
}

static void test_ground_full_grid(void)
{
    uint32_t l[VW];
    int n = ur_lod_lines(W, EXTENT, 2.0f, 565.0f, 0.0f, l);
    size_t cap = (size_t)(W + 1) * (W + 1) * 6;
    uint32_t *idx = malloc(cap * sizeof *idx);
    CHECK(ur_lod_ground(l, n, l, n, W, idx) == cap);
    /* exactly the full grid's list (docs/rendering.md, terrain mesh) */
    size_t o = 0, bad = 0;
    for (uint32_t b = 0; b + 1 < VW; b++)
        for (uint32_t a = 0; a + 1 < VW; a++) {
            uint32_t v00 = b * VW + a, v10 = v00 + 1, v01 = v00 + VW, v11 = v01 + 1;
            uint32_t e[6] = {v00, v10, v11, v00, v11, v01};
            for (int k = 0; k < 6; k++) bad += idx[o++] != e[k];
        }
    CHECK(bad == 0);
    free(idx);
}

static void test_ground_covers_the_area(void)
{
    uint32_t xl[VW], yl[VW];
    int nx = ur_lod_lines(W, EXTENT, 1.2f, 565.0f, 16.0f, xl);
    int ny = ur_lod_lines(W, EXTENT, 9.0f, 565.0f, 16.0f, yl);
    uint32_t *idx = malloc((size_t)(W + 1) * (W + 1) * 6 * sizeof *idx);
    size_t n = ur_lod_ground(xl, nx, yl, ny, W, idx);
    CHECK(n == (size_t)(nx - 1) * (size_t)(ny - 1) * 6);
    /* twice the signed area, in vertex-index units, of all triangles: the
     * whole (W+1)^2 grid, every triangle counter-clockwise */
    int64_t area2 = 0;
    int cw = 0;
    for (size_t t = 0; t < n; t += 3) {
        int64_t ax = idx[t] % VW, ay = idx[t] / VW, bx = idx[t + 1] % VW, by = idx[t + 1] / VW;
        int64_t cx = idx[t + 2] % VW, cy = idx[t + 2] / VW;
        int64_t a2 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
        cw += a2 <= 0;
        area2 += a2;
    }
    CHECK(cw == 0);
    CHECK(area2 == 2 * (int64_t)(W + 1) * (W + 1));
    free(idx);
}

static void test_leaf_cells(void)
{
    size_t cells = (size_t)(W + 1) * (W + 1);
    uint8_t *flag = malloc(cells);
    uint32_t s = 99u;
    for (size_t i = 0; i < cells; i++) {
        s = s * 1664525u + 1013904223u;
        flag[i] = (s >> 24) < 6; /* sparse: about 2 % */
    }
    uint32_t *sum = malloc((size_t)VW * VW * sizeof *sum);
    ur_lod_cell_sums(flag, W, W, sum);
    CHECK(sum[(size_t)VW * VW - 1] > 0);
    uint32_t xl[VW], yl[VW];
    int nx = ur_lod_lines(W, EXTENT, 0.5f, 565.0f, 16.0f, xl);
    int ny = ur_lod_lines(W, EXTENT, 13.0f, 565.0f, 16.0f, yl);
    uint32_t *idx = malloc(cells * 6 * sizeof *idx);
    size_t n = ur_lod_leaf(xl, nx, yl, ny, W, sum, idx);
    /* brute force: the coarse cells holding a flagged cell, in order */
    size_t o = 0, bad = 0, want = 0;
    for (int j = 0; j + 1 < ny; j++)
        for (int i = 0; i + 1 < nx; i++) {
            int any = 0;
            for (uint32_t b = yl[j]; b < yl[j + 1] && !any; b++)
                for (uint32_t a = xl[i]; a < xl[i + 1] && !any; a++) any = flag[(size_t)b * (W + 1) + a];
            if (!any) continue;
            want += 6;
            if (o + 6 <= n) {
                bad += idx[o] != yl[j] * VW + xl[i] || idx[o + 2] != yl[j + 1] * VW + xl[i + 1];
                o += 6;
            }
        }
    CHECK_MSG(n == want, "%zu indices, want %zu", n, want);
    CHECK(bad == 0);
    /* no flags: no leaf cells */
    memset(flag, 0, cells);
    ur_lod_cell_sums(flag, W, W, sum);
    CHECK(ur_lod_leaf(xl, nx, yl, ny, W, sum, idx) == 0);
    free(idx);
    free(sum);
    free(flag);
}

static void test_small_grids(void)
{
    /* 1x1 and 3x2 texel grids: ends kept, spans ascending */
    uint32_t l[8];
    int n = ur_lod_lines(1, 1.0f, 100.0f, 565.0f, 16.0f, l);
    CHECK(n == 2 && l[0] == 0 && l[1] == 2);
    n = ur_lod_lines(3, 1.0f, 0.5f, 565.0f, 16.0f, l);
    CHECK(n >= 2 && l[0] == 0 && l[n - 1] == 4);
}

/* `test_render_lod --lines TEXELS EXTENT EYE FOCAL MAXPX`: print the lines
 * (one line of text, space-separated), for tests/web/test_modules.mjs, which
 * checks that web/js/lod.js picks the same ones. */
static int print_lines(char **argv)
{
    int texels = atoi(argv[0]);
    if (texels < 1 || texels > 4096) return 2;
    uint32_t *l = malloc(((size_t)texels + 2) * sizeof *l);
    int n = ur_lod_lines(texels, strtof(argv[1], NULL), strtof(argv[2], NULL), strtof(argv[3], NULL),
                         strtof(argv[4], NULL), l);
    for (int i = 0; i < n; i++) printf(i ? " %u" : "%u", l[i]);
    printf("\n");
    free(l);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc == 7 && !strcmp(argv[1], "--lines")) return print_lines(argv + 2);
    RUN(test_disabled_keeps_every_line);
    RUN(test_lines_properties);
    RUN(test_lines_coarser_far_away);
    RUN(test_ground_full_grid);
    RUN(test_ground_covers_the_area);
    RUN(test_leaf_cells);
    RUN(test_small_grids);
    return REPORT();
}
