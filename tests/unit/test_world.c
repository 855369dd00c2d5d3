/* test_world.c - world tiles (gen/ug_world.h): seams bit for bit between
 * neighbours and between levels, instances independent of the order and the
 * process that asks, each instance in exactly one tile, the same statistics
 * far from the origin, exact world lattices (wcoord.h), the scene map's
 * outside rules, limits and bad input, the world recipe fields.
 *
 * usage: test_world            run the tests
 *        test_world --union    print the digest of the union of four tiles'
 *                              instances (the child process of
 *                              test_union_order_and_process) */
#include <spawn.h>
#include <stdint.h>
#include <sys/wait.h>
#include <unistd.h>

#include "check.h"
#include "ug.h"
#include "ug_world.h"
#include "wcoord.h"
#include "wmap.h"

extern char **environ;

static const ug_image *default_map(void)
{
    static ug_image m;
    static int loaded;
    if (!loaded) {
        size_t len = 0;
        const uint8_t *png = ug_default_map_png(&len);
        char err[UG_ERR_SIZE];
        if (ug_png_decode(png, len, &m, err) != UG_OK) {
            fprintf(stderr, "default map: %s\n", err);
            exit(1);
        }
        loaded = 1;
    }
    return &m;
}

static ug_tile *tile_of(const ug_recipe *r, const ug_image *map, uint32_t seed, int level, int32_t tx, int32_t ty,
                        int threads)
{
    char err[UG_ERR_SIZE] = "";
    ug_tile *t = NULL;
    ug_tile_desc d = {.seed = seed, .map = map, .recipe = r, .level = level, .tx = tx, .ty = ty, .threads = threads};
    ug_status st = ug_tile_generate(&d, &t, err);
    CHECK_MSG(st == UG_OK && t, "tile %d/%d/%d: %s", level, (int)tx, (int)ty, err);
    return t;
}

static const float *grid(const ug_tile *t, int g)
{
    return g == 0 ? t->scene.height_map : g == 1 ? t->scene.variant_map : t->scene.leaf_layer_map;
}

/* Sample (i, j) of grid g. */
static float at(const ug_tile *t, int g, int i, int j) { return grid(t, g)[(size_t)j * (size_t)t->scene.width + (size_t)i]; }

static int same_bits(float a, float b) { return !memcmp(&a, &b, sizeof a); }

/* ------------------------------------------------------------ seams */

static void test_edges_3x3(void)
{
    ug_tile *t[3][3];
    for (int b = 0; b < 3; b++)
        for (int a = 0; a < 3; a++)
            t[b][a] = tile_of(NULL, default_map(), 13, 0, a - 1, b - 1, 2);
    int bad = 0, checked = 0;
    for (int b = 0; b < 3; b++)
        for (int a = 0; a < 3; a++) {
            const ug_tile *c = t[b][a];
            if (!c)
                continue;
            const int n = c->cells;
            CHECK(c->scene.width == n + 1 && c->scene.height == n + 1);
            for (int g = 0; g < 3; g++)
                for (int k = 0; k <= n; k++) {
                    if (a + 1 < 3 && t[b][a + 1]) { /* right edge = the right neighbour's left edge */
                        bad += !same_bits(at(c, g, n, k), at(t[b][a + 1], g, 0, k));
                        checked++;
                    }
                    if (b + 1 < 3 && t[b + 1][a]) { /* top edge = the upper neighbour's bottom edge */
                        bad += !same_bits(at(c, g, k, n), at(t[b + 1][a], g, k, 0));
                        checked++;
                    }
                }
        }
    CHECK_MSG(bad == 0, "%d of %d shared edge samples differ", bad, checked);
    CHECK(checked == 3 * 12 * 257);
    /* the centre tile is not flat and the neighbours are not copies */
    if (t[1][1] && t[1][2]) {
        CHECK(t[1][1]->scene.height_max > t[1][1]->scene.height_min + 0.1f);
        CHECK(memcmp(t[1][1]->scene.height_map, t[1][2]->scene.height_map, 257 * 257 * 4) != 0);
    }
    for (int b = 0; b < 3; b++)
        for (int a = 0; a < 3; a++)
            ug_tile_destroy(t[b][a]);
}

/* Every sample of the coarse tile (level L, cx, cy) equals the fine tiles'
 * (level L - 1) sample at the same place, bit for bit. */
static void check_levels(const ug_recipe *r, const ug_image *map, int level, int32_t cx, int32_t cy)
{
    ug_tile *c = tile_of(r, map, 7, level, cx, cy, 2), *f[2][2];
    for (int b = 0; b < 2; b++)
        for (int a = 0; a < 2; a++)
            f[b][a] = tile_of(r, map, 7, level - 1, 2 * cx + a, 2 * cy + b, 1);
    int bad = 0, checked = 0;
    if (c) {
        const int n = c->cells;
        for (int g = 0; g < 3; g++)
            for (int j = 0; j <= n; j++)
                for (int i = 0; i <= n; i++) {
                    int fi = 2 * i, fj = 2 * j, a = fi > n ? 1 : 0, b = fj > n ? 1 : 0;
                    const ug_tile *ft = f[b][a];
                    if (!ft)
                        continue;
                    bad += !same_bits(at(c, g, i, j), at(ft, g, fi - a * n, fj - b * n));
                    checked++;
                }
        CHECK(checked == 3 * (n + 1) * (n + 1));
    }
    CHECK_MSG(bad == 0, "level %d tile (%d, %d): %d of %d samples differ from level %d", level, (int)cx, (int)cy,
              bad, checked, level - 1);
    ug_tile_destroy(c);
    for (int b = 0; b < 2; b++)
        for (int a = 0; a < 2; a++)
            ug_tile_destroy(f[b][a]);
}

static void test_levels_meet(void)
{
    check_levels(NULL, default_map(), 1, 0, 0);   /* the map's corner */
    check_levels(NULL, default_map(), 2, -1, 0);  /* procedural outside, negative x */
    check_levels(NULL, NULL, 5, 3, -2);
    check_levels(NULL, NULL, 8, -1, 3);
    check_levels(NULL, NULL, 8, INT32_MIN / 2, INT32_MAX / 2); /* children at the int32 ends */
    ug_recipe r;
    ug_recipe_default(&r);
    r.grid[0] = r.grid[1] = 100; /* not a power of two: level samples straddle level-0 tiles */
    r.world.map.outside = UG_OUTSIDE_MIRROR;
    check_levels(&r, default_map(), 3, 1, -1);
}

/* ------------------------------------------------------------ instances */

typedef struct rec {
    double x, y;   /* world position */
    float z, m[4]; /* ground, rotation-scale (m[0], m[1], m[4], m[10]) */
    int kind;
} rec;

static int rec_cmp(const void *pa, const void *pb)
{
    const rec *a = pa, *b = pb;
    if (a->kind != b->kind)
        return a->kind - b->kind;
    if (a->x != b->x)
        return a->x < b->x ? -1 : 1;
    if (a->y != b->y)
        return a->y < b->y ? -1 : 1;
    return memcmp(a->m, b->m, sizeof a->m);
}

static int rec_cmp_m(const void *pa, const void *pb)
{
    const rec *a = pa, *b = pb;
    int c = memcmp(a->m, b->m, sizeof a->m);
    return c ? c : rec_cmp(pa, pb);
}

/* Append a tile's instances (kind filter: -1 all) in world coordinates. */
static size_t collect(const ug_tile *t, int kind, rec **out, size_t n)
{
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        if (kind >= 0 && k != kind)
            continue;
        const ug_instances *in = &t->scene.foliage[k];
        *out = realloc(*out, (n + (size_t)in->count + 1) * sizeof **out);
        for (int q = 0; q < in->count; q++) {
            const float *m = in->matrices + (size_t)q * 16;
            rec *r = &(*out)[n++];
            memset(r, 0, sizeof *r);
            r->kind = k;
            r->x = t->origin[0] + (double)m[12];
            r->y = t->origin[1] + (double)m[13];
            r->z = m[14];
            r->m[0] = m[0];
            r->m[1] = m[1];
            r->m[2] = m[4];
            r->m[3] = m[10];
        }
    }
    return n;
}

/* SHA-256 of the sorted union of the instances of tiles (0,0), (1,0),
 * (0,1), (1,1) generated in the given order, with other tiles between. */
static void union_digest(const int order[4], int threads, char hex[65])
{
    static const int32_t xy[4][2] = {{0, 0}, {1, 0}, {0, 1}, {1, 1}};
    rec *all = NULL;
    size_t n = 0;
    for (int q = 0; q < 4; q++) {
        ug_tile *junk = tile_of(NULL, default_map(), 21, 0, order[q] * 3 - 7, 5, 1); /* unrelated work */
        ug_tile_destroy(junk);
        ug_tile *t = tile_of(NULL, default_map(), 21, 0, xy[order[q]][0], xy[order[q]][1], threads);
        if (t)
            n = collect(t, -1, &all, n);
        ug_tile_destroy(t);
    }
    qsort(all, n, sizeof *all, rec_cmp);
    ug_sha256_hex(all ? (const void *)all : "", n * sizeof *all, hex);
    free(all);
}

static int child_union(void)
{
    static const int order[4] = {2, 0, 3, 1};
    char hex[65];
    union_digest(order, 3, hex);
    printf("%s\n", hex);
    return 0;
}

static void test_union_order_and_process(void)
{
    static const int a[4] = {0, 1, 2, 3}, b[4] = {3, 2, 1, 0};
    char ha[65], hb[65], hc[65] = "";
    union_digest(a, 1, ha);
    union_digest(b, 2, hb);
    CHECK_STR(ha, hb);
    /* another process: this binary again, a fresh image (posix_spawn) */
    int fd[2];
    CHECK(pipe(fd) == 0);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, fd[1], 1);
    posix_spawn_file_actions_addclose(&fa, fd[0]);
    char *argv[] = {"test_world", "--union", NULL};
    pid_t pid;
    int rc = posix_spawn(&pid, "/proc/self/exe", &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    close(fd[1]);
    CHECK_MSG(rc == 0, "posix_spawn: %d", rc);
    if (rc == 0) {
        FILE *f = fdopen(fd[0], "r");
        CHECK(f && fgets(hc, sizeof hc, f));
        if (f)
            fclose(f);
        int status = 0;
        waitpid(pid, &status, 0);
        CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    } else {
        close(fd[0]);
    }
    CHECK_STR(ha, hc);
}

/* Each instance in exactly one tile: positions inside [0, size), no
 * duplicates in the union of a 3x3 block, the trees' minimum distance
 * across tile edges, and a level-1 tile holding exactly the union of its
 * four level-0 tiles' instances that survive at level 1. */
static void test_instances_one_tile(void)
{
    ug_recipe r;
    ug_recipe_default(&r);
    rec *all = NULL;
    size_t n = 0;
    int outside = 0;
    for (int b = -1; b <= 1; b++)
        for (int a = -1; a <= 1; a++) {
            ug_tile *t = tile_of(&r, default_map(), 5, 0, a, b, 2);
            if (!t)
                continue;
            for (int k = 0; k < UG_KIND_COUNT; k++)
                for (int q = 0; q < t->scene.foliage[k].count; q++) {
                    const float *m = t->scene.foliage[k].matrices + (size_t)q * 16;
                    outside += !(m[12] >= 0.0f && m[12] < t->size && m[13] >= 0.0f && m[13] < t->size);
                    outside += !same_bits(m[14], ug_tile_ground_height(t, m[12], m[13]));
                }
            n = collect(t, -1, &all, n);
            ug_tile_destroy(t);
        }
    CHECK_MSG(outside == 0, "%d instances outside their tile or off the ground", outside);
    qsort(all, n, sizeof *all, rec_cmp);
    int dups = 0;
    for (size_t i = 1; i < n; i++)
        dups += all[i].kind == all[i - 1].kind && all[i].x == all[i - 1].x && all[i].y == all[i - 1].y;
    CHECK_MSG(dups == 0, "%d duplicate instances", dups);
    /* trees: the spacing rule across tile edges */
    size_t t0 = 0, t1 = 0;
    while (t0 < n && all[t0].kind != UG_TREE)
        t0++;
    t1 = t0;
    while (t1 < n && all[t1].kind == UG_TREE)
        t1++;
    CHECK_MSG(t1 - t0 > 60, "%zu trees in 45 x 45 m", t1 - t0);
    double dmin = 1e9;
    for (size_t i = t0; i < t1; i++)
        for (size_t j = i + 1; j < t1; j++) {
            double dx = all[i].x - all[j].x, dy = all[i].y - all[j].y;
            double d = dx * dx + dy * dy;
            dmin = d < dmin ? d : dmin;
        }
    dmin = sqrt(dmin);
    CHECK_MSG(dmin >= r.world.foliage[UG_TREE].min_distance - 1e-4, "trees %.4f m apart", dmin);
    free(all);

    /* level 1 = the union of its level-0 tiles' survivors (trees and
     * saplings), matched by position (float rounding of the two origins) and
     * bit-equal rotation-scale */
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        if (k != UG_TREE && k != UG_SAPLING)
            continue;
        ug_tile *c = tile_of(&r, default_map(), 5, 1, -1, 0, 2);
        rec *fine = NULL, *coarse = NULL;
        size_t nf = 0, nc = 0;
        float thr = r.world.lod_min_samples * (c ? c->spacing : 0.0f);
        for (int b = 0; b < 2; b++)
            for (int a = 0; a < 2; a++) {
                ug_tile *t = tile_of(&r, default_map(), 5, 0, -2 + a, b, 1);
                if (t)
                    nf = collect(t, k, &fine, nf);
                ug_tile_destroy(t);
            }
        size_t keep = 0; /* the level-1 survival rule on the level-0 instances:
                          * size * (scale * stretch) >= min_samples * spacing, m[10] = scale * stretch */
        for (size_t i = 0; i < nf; i++)
            if (r.world.foliage[k].size * fine[i].m[3] >= thr)
                fine[keep++] = fine[i];
        nf = keep;
        if (c)
            nc = collect(c, k, &coarse, 0);
        CHECK_MSG(nc == nf, "%s: level 1 has %zu, its level-0 tiles %zu survivors", ug_kind_name((ug_kind)k), nc,
                  nf);
        /* matched by their rotation-scale bits (the same draws at both
         * levels; the positions differ by the rounding of two origins, which
         * could swap two instances in a position order) */
        qsort(fine, nf, sizeof *fine, rec_cmp_m);
        qsort(coarse, nc, sizeof *coarse, rec_cmp_m);
        int mismatch = 0;
        for (size_t i = 0; i < nf && i < nc; i++)
            mismatch += fabs(fine[i].x - coarse[i].x) > 1e-4 || fabs(fine[i].y - coarse[i].y) > 1e-4 ||
                        memcmp(fine[i].m, coarse[i].m, sizeof fine[i].m) != 0;
        CHECK_MSG(mismatch == 0, "%s: %d level-1 instances differ from level 0", ug_kind_name((ug_kind)k), mismatch);
        CHECK(nc > 0);
        free(fine);
        free(coarse);
        ug_tile_destroy(c);
    }
}

/* ------------------------------------------------------------ precision */

typedef struct hstats {
    double mean, sd, rough, flat;
} hstats;

/* mean and sd of every sample; roughness = mean |h(i+1, j) - h(i, j)|;
 * flat = fraction of those differences that are exactly 0 */
static void add_stats(const ug_tile *t, double acc[5])
{
    const int w = t->scene.width;
    const float *h = t->scene.height_map;
    for (int j = 0; j < w; j++)
        for (int i = 0; i < w; i++) {
            double v = h[(size_t)j * (size_t)w + (size_t)i];
            acc[0] += v;
            acc[1] += v * v;
            acc[2] += 1.0;
            if (i + 1 < w) {
                float d = h[(size_t)j * (size_t)w + (size_t)i + 1] - h[(size_t)j * (size_t)w + (size_t)i];
                acc[3] += fabs((double)d);
                acc[4] += d == 0.0f;
            }
        }
}

static hstats stats_of(const double acc[5], double ndiff)
{
    hstats s;
    s.mean = acc[0] / acc[2];
    s.sd = sqrt(acc[1] / acc[2] - s.mean * s.mean);
    s.rough = acc[3] / ndiff;
    s.flat = acc[4] / ndiff;
    return s;
}

static void test_far_statistics(void)
{
    /* A stationary world (no map, clamp): the statistics of the ground at
     * tiles (-1, -1) and (1000000, -1000000) equal those at (0, 0) within
     * 5 %. One 15 m tile is too small a sample of the ground's 5 m features
     * for its mean and sd to agree within 5 % even between two tiles next
     * to each other, so mean and sd are taken over the level-4 tile (240 m,
     * the same field's samples every 94 cm) containing each of the three,
     * and the roughness over the 4 x 4 block of level-0 tiles (60 m, full
     * detail) starting at each. */
    ug_recipe r;
    ug_recipe_default(&r);
    r.world.map.outside = UG_OUTSIDE_CLAMP;
    static const int32_t where[3][2] = {{0, 0}, {-1, -1}, {1000000, -1000000}};
    hstats s[3], q[3];
    for (int k = 0; k < 3; k++) {
        double acc[5] = {0};
        ug_tile *t = tile_of(&r, NULL, 99, 4, (int32_t)ug_floor_div64(where[k][0], 16),
                             (int32_t)ug_floor_div64(where[k][1], 16), 2);
        if (t) {
            add_stats(t, acc);
            s[k] = stats_of(acc, (double)t->scene.width * (t->scene.width - 1));
        }
        ug_tile_destroy(t);
        double acc0[5] = {0}, nd = 0;
        for (int b = 0; b < 4; b++)
            for (int a = 0; a < 4; a++) {
                int32_t tx = where[k][0] < 0 ? where[k][0] - a : where[k][0] + a;
                int32_t ty = where[k][1] < 0 ? where[k][1] - b : where[k][1] + b;
                ug_tile *u = tile_of(&r, NULL, 99, 0, tx, ty, 2);
                if (u) {
                    add_stats(u, acc0);
                    nd += (double)u->scene.width * (u->scene.width - 1);
                }
                ug_tile_destroy(u);
            }
        q[k] = stats_of(acc0, nd);
        printf("     tile (%d, %d): mean %.4f m, sd %.4f m (level 4); roughness %.6f m, flat steps %.4f %% "
               "(level 0)\n",
               (int)where[k][0], (int)where[k][1], s[k].mean, s[k].sd, q[k].rough, 100.0 * q[k].flat);
    }
    for (int k = 1; k < 3; k++) {
        CHECK_MSG(fabs(s[k].mean / s[0].mean - 1.0) <= 0.05, "mean %g vs %g", s[k].mean, s[0].mean);
        CHECK_MSG(fabs(s[k].sd / s[0].sd - 1.0) <= 0.05, "sd %g vs %g", s[k].sd, s[0].sd);
        CHECK_MSG(fabs(q[k].rough / q[0].rough - 1.0) <= 0.05, "roughness %g vs %g", q[k].rough, q[0].rough);
        /* lost precision shows as stair steps: equal neighbours */
        CHECK_MSG(q[k].flat <= q[0].flat + 0.001, "%.4f of steps flat (%.4f at the origin)", q[k].flat, q[0].flat);
    }
}

/* The exact split of t * p against a 128-bit reference, and continuity of
 * lattice coordinates across tile edges far away. */
static void test_wcoord_exact(void)
{
    static const float freqs[] = {0.2f, 0.8f, 7.2f, 0.013f, 123.456f, 1.0f / 3.0f};
    static const int64_t ts[] = {0, 1, -1, 7, -7, 1000000, -1000000, 2147483647, -2147483648LL,
                                 549755813888LL, -549755813888LL, 123456789012LL};
    int bad = 0;
    for (size_t fi = 0; fi < sizeof freqs / sizeof freqs[0]; fi++)
        for (size_t ti = 0; ti < sizeof ts / sizeof ts[0]; ti++) {
            ug_wlat a;
            ug_wlat_init(&a, 15.0, (double)freqs[fi]);
            int64_t ip;
            double fp;
            ug_wlat_tile(&a, ts[ti], &ip, &fp);
            /* reference: p = m 2^e; t * p in long double pieces */
            __extension__ __int128 prod = (__int128)ts[ti] * (__int128)a.m;
            long double exact = (long double)prod;
            for (int e = a.e; e < 0; e++)
                exact /= 2.0L;
            for (int e = a.e; e > 0; e--)
                exact *= 2.0L;
            long double want_ip = floorl(exact);
            long double want_fp = exact - want_ip;
            /* long double has 64 bits: compare the fraction where it can */
            long double tol = fabsl(exact) * 0x1p-63L + 1e-15L;
            bad += !(fabsl((long double)ip - want_ip) <= 1.0L);
            bad += !(fabsl(((long double)ip + (long double)fp) - exact) <= tol + 1e-12L);
            bad += !(fp >= 0.0 && fp < 1.0);
            (void)want_fp;
        }
    CHECK_MSG(bad == 0, "%d tile splits off", bad);
    /* far away, the last sample of tile t and the first of tile t + 1 are
     * one sample spacing apart in lattice units, as near the origin */
    ug_wlat a;
    ug_wlat_init(&a, 15.0, 7.2);
    const double dt = 15.0 / 256.0;
    for (size_t ti = 0; ti < sizeof ts / sizeof ts[0]; ti++) {
        int64_t c0, c1;
        double f0, f1;
        ug_wlat_coord_d(&a, ts[ti], 255.0 * dt, 0.0, NULL, &c0, &f0);
        ug_wlat_coord_d(&a, ts[ti] + 1, 0.0, 0.0, NULL, &c1, &f1);
        double step = (double)(c1 - c0) + (f1 - f0);
        CHECK_MSG(fabs(step - dt * a.f) < 1e-9, "t = %lld: step %.12f, want %.12f", (long long)ts[ti], step, dt * a.f);
    }
}

/* ------------------------------------------------------------ the map outside */

/* Texel position of an axis lookup: i0 + w (i1 - i0). */
static double texel_pos(const ug_wmap_axis *a) { return (double)a->i0 + (double)a->w * (double)(a->i1 - a->i0); }

/* Channel ch of map m at (tx, lx) x (ty, ly) under recipe r. */
static float channel_at(const ug_recipe *r, const ug_image *m, ug_channel ch, int64_t tx, double lx, int64_t ty,
                        double ly)
{
    ug_wmap wm;
    ug_wmap_init(&wm, r, m, 1);
    ug_wmap_line ml;
    float out[1] = {0}, tmp[1];
    if (ug_wmap_line_init(&ml, &wm, &tx, &lx, 1) != 0)
        return -1.0f;
    float *lat = malloc(2 * (size_t)ml.lat_need * sizeof *lat);
    ug_wmap_row row;
    ug_wmap_row_init(&ml, ty, ly, &row);
    ug_wmap_row_eval(&ml, ch, &row, out, tmp, lat);
    free(lat);
    ug_wmap_line_free(&ml);
    return out[0];
}

static void test_map_outside(void)
{
    ug_image m = {8, 4, malloc(8 * 4 * 4)};
    for (int v = 0; v < 4; v++)
        for (int u = 0; u < 8; u++) {
            uint8_t *p = m.rgba + (v * 8 + u) * 4;
            p[0] = (uint8_t)(u * 30 + v * 3);
            p[1] = (uint8_t)(200 - u * 20);
            p[2] = (uint8_t)(v * 60);
            p[3] = 255;
        }
    ug_recipe r;
    ug_recipe_default(&r);
    r.world.map.extent[0] = 15.0f; /* one level-0 tile: 8 / 15 texels per metre */
    r.world.map.extent[1] = 15.0f;
    const double T = 15.0;
    /* repeat: (t, local) and (t + k, local) read the same texel position */
    r.world.map.outside = UG_OUTSIDE_REPEAT;
    ug_wmap wm;
    ug_wmap_init(&wm, &r, &m, 1);
    int bad = 0;
    for (int i = 0; i < 50; i++) {
        double local = (double)i * 0.3;
        ug_wmap_axis a, b;
        ug_wmap_axis_x(&wm, 0, local, NULL, &a);
        ug_wmap_axis_x(&wm, 1000003, local, NULL, &b);
        bad += fabs(texel_pos(&a) - texel_pos(&b)) > 1e-6 && fabs(fabs(texel_pos(&a) - texel_pos(&b)) - 7.0) > 1e-6;
        ug_wmap_axis_y(&wm, -2, local, NULL, &a);
        ug_wmap_axis_y(&wm, 0, local, NULL, &b);
        bad += fabs(texel_pos(&a) - texel_pos(&b)) > 1e-6 && fabs(fabs(texel_pos(&a) - texel_pos(&b)) - 3.0) > 1e-6;
        bad += a.dist != 30.0 - local && local > 0.0;
    }
    CHECK_MSG(bad == 0, "repeat: %d lookups differ", bad);
    /* mirror: texel centre u of tile 0 is seen again at the mirrored place
     * in tiles 1 and -1 */
    r.world.map.outside = UG_OUTSIDE_MIRROR;
    ug_wmap_init(&wm, &r, &m, 1);
    bad = 0;
    for (int u = 0; u < 8; u++) {
        ug_wmap_axis a, b, c;
        ug_wmap_axis_x(&wm, 0, ((double)u + 0.5) * T / 8.0, NULL, &a);
        ug_wmap_axis_x(&wm, 1, ((double)(7 - u) + 0.5) * T / 8.0, NULL, &b);
        ug_wmap_axis_x(&wm, -1, ((double)(7 - u) + 0.5) * T / 8.0, NULL, &c);
        bad += fabs(texel_pos(&a) - u) > 1e-6 || fabs(texel_pos(&b) - u) > 1e-6 || fabs(texel_pos(&c) - u) > 1e-6;
    }
    CHECK_MSG(bad == 0, "mirror: %d lookups wrong", bad);
    float e0 = channel_at(&r, &m, UG_CH_RED, 0, 14.999, 0, 5.0), e1 = channel_at(&r, &m, UG_CH_RED, 1, 0.001, 0, 5.0);
    CHECK_MSG(fabsf(e0 - e1) < 1e-3f, "mirror: %g | %g across the edge", (double)e0, (double)e1);
    /* clamp: past the edges, the edge texels */
    r.world.map.outside = UG_OUTSIDE_CLAMP;
    ug_wmap_init(&wm, &r, &m, 1);
    ug_wmap_axis a;
    ug_wmap_axis_x(&wm, 5, 3.0, NULL, &a);
    CHECK(a.i0 == 7 && a.i1 == 7 && fabs(a.dist - 63.0) < 1e-9);
    ug_wmap_axis_x(&wm, -5, 3.0, NULL, &a);
    CHECK(a.i0 == 0 && a.i1 == 0 && fabs(a.dist - 72.0) < 1e-9);
    ug_wmap_axis_y(&wm, 0, 0.0, NULL, &a); /* y = 0: the bottom row */
    CHECK(a.i0 == 3 && a.i1 == 3 && a.dist == 0.0);
    ug_wmap_axis_y(&wm, 0, 14.99, NULL, &a); /* near the far edge: the top row */
    CHECK(a.i0 == 0 && a.i1 == 0);
    CHECK(channel_at(&r, &m, UG_CH_GREEN, -1000000, 1.0, 3, 1.0) == 200.0f / 255.0f); /* texel (0, 0) */
    /* procedural: the map inside; the noise far away, in [0, 1] and
     * varying; continuous across the edge */
    r.world.map.outside = UG_OUTSIDE_PROCEDURAL;
    float lo = 1.0f, hi = 0.0f;
    for (int i = 0; i < 40; i++) {
        float v = channel_at(&r, &m, UG_CH_RED, 1000 + i * 3, 2.0, -7000, 3.0);
        CHECK(v >= 0.0f && v <= 1.0f);
        lo = v < lo ? v : lo;
        hi = v > hi ? v : hi;
    }
    CHECK_MSG(hi - lo > 0.1f, "procedural red does not vary: [%g, %g]", (double)lo, (double)hi);
    ug_recipe rc = r;
    rc.world.map.outside = UG_OUTSIDE_CLAMP;
    CHECK(same_bits(channel_at(&r, &m, UG_CH_RED, 0, 7.0, 0, 7.0), channel_at(&rc, &m, UG_CH_RED, 0, 7.0, 0, 7.0)));
    e0 = channel_at(&r, &m, UG_CH_RED, 0, 14.999, 0, 5.0);
    e1 = channel_at(&r, &m, UG_CH_RED, 1, 0.001, 0, 5.0);
    CHECK_MSG(fabsf(e0 - e1) < 1e-3f, "procedural: %g | %g across the edge", (double)e0, (double)e1);
    /* alpha is not procedural: the clamped edge */
    CHECK(channel_at(&r, &m, UG_CH_ALPHA, 500, 1.0, 500, 1.0) == 1.0f);
    /* a NULL map: 0 inside, the noise outside */
    CHECK(channel_at(&r, NULL, UG_CH_RED, 0, 7.0, 0, 7.0) == 0.0f);
    CHECK(channel_at(&r, NULL, UG_CH_NONE, 90, 7.0, 0, 7.0) == 0.0f);
    free(m.rgba);
}

/* ------------------------------------------------------------ limits */

static void test_limits(void)
{
    char err[UG_ERR_SIZE];
    CHECK(ug_tile_check(9, 0, 0, err) == UG_ERR_INVALID);
    CHECK_STR(err, "level: expected an integer in [0, 8], got 9");
    CHECK(ug_tile_check(-1, 0, 0, err) == UG_ERR_INVALID);
    CHECK(ug_tile_check(0, 2147483648LL, 0, err) == UG_ERR_INVALID);
    CHECK_STR(err, "tx: expected an integer in [-2147483648, 2147483647], got 2147483648");
    CHECK(ug_tile_check(0, 0, -2147483649LL, err) == UG_ERR_INVALID);
    CHECK_STR(err, "ty: expected an integer in [-2147483648, 2147483647], got -2147483649");
    CHECK(ug_tile_check(8, INT32_MIN, INT32_MAX, err) == UG_OK);
    ug_tile *t = (ug_tile *)1;
    ug_tile_desc d = {.seed = 1, .level = 9};
    CHECK(ug_tile_generate(&d, &t, err) == UG_ERR_INVALID && t == NULL);
    CHECK(ug_tile_generate(NULL, &t, err) == UG_ERR_INVALID);
    d.level = 0;
    d.threads = -1;
    CHECK(ug_tile_generate(&d, &t, err) == UG_ERR_INVALID);
    ug_tile_destroy(NULL);
    /* the corners of the int32 range, at level 0 and 8: finite, seamless */
    static const int levels[2] = {0, 8};
    for (int li = 0; li < 2; li++) {
        int L = levels[li];
        ug_tile *a = tile_of(NULL, default_map(), 3, L, INT32_MAX - 1, INT32_MIN, 2);
        ug_tile *b = tile_of(NULL, default_map(), 3, L, INT32_MAX, INT32_MIN, 2);
        ug_tile *c = tile_of(NULL, default_map(), 3, L, INT32_MIN, INT32_MAX, 2);
        ug_tile *e = tile_of(NULL, default_map(), 3, L, INT32_MIN, INT32_MAX - 1, 2);
        if (a && b && c && e) {
            int bad = 0, nonfinite = 0;
            const int n = a->cells;
            for (int k = 0; k <= n; k++) {
                bad += !same_bits(at(a, 0, n, k), at(b, 0, 0, k));
                bad += !same_bits(at(e, 0, k, n), at(c, 0, k, 0));
            }
            const ug_tile *all[4] = {a, b, c, e};
            for (int q = 0; q < 4; q++)
                for (int g = 0; g < 3; g++)
                    for (size_t i = 0; i < (size_t)(n + 1) * (size_t)(n + 1); i++)
                        nonfinite += !isfinite(grid(all[q], g)[i]);
            CHECK_MSG(bad == 0 && nonfinite == 0, "level %d: %d seam samples differ, %d not finite", L, bad,
                      nonfinite);
            CHECK(b->origin_tile[0] == (int64_t)INT32_MAX * (1 << L));
            CHECK(c->origin_tile[0] == (int64_t)INT32_MIN * (1 << L));
            CHECK(a->scene.height_max > a->scene.height_min);
            if (L == 0)
                CHECK(a->scene.foliage[UG_BUSH].count > 100);
        }
        ug_tile_destroy(a);
        ug_tile_destroy(b);
        ug_tile_destroy(c);
        ug_tile_destroy(e);
    }
}

static void expect_world(const ug_recipe *r, ug_status want, const char *msg)
{
    char err[UG_ERR_SIZE] = "";
    ug_status st = ug_world_validate(r, err);
    CHECK_MSG(st == want, "status %d, want %d (%s)", st, want, err);
    CHECK_MSG(strstr(err, msg) != NULL, "message \"%s\" lacks \"%s\"", err, msg);
}

static void test_validate(void)
{
    char err[UG_ERR_SIZE] = "";
    ug_recipe r;
    ug_recipe_default(&r);
    CHECK_MSG(ug_world_validate(&r, err) == UG_OK, "%s", err);
    r.extent[1] = 20.0f;
    expect_world(&r, UG_ERR_INVALID, "extent: world tiles are squares");
    ug_recipe_default(&r);
    r.grid[1] = 128;
    expect_world(&r, UG_ERR_INVALID, "grid: world tiles are squares");
    r.grid[0] = r.grid[1] = 2048;
    expect_world(&r, UG_ERR_LIMIT, "grid: world tiles have at most 2047 cells per side");
    ug_recipe_default(&r);
    r.world.foliage[UG_TREE].min_distance = 3.0f;
    expect_world(&r, UG_ERR_INVALID, "world.foliage.tree.min_distance: expected at most");
    ug_recipe_default(&r);
    r.detail.noise.octaves = 12;
    r.detail.noise.lacunarity = 4.0f;
    expect_world(&r, UG_ERR_LIMIT, "height.detail.noise: octave 11 has");
    ug_recipe_default(&r);
    r.foliage[UG_SAPLING].density = 200.0f;
    expect_world(&r, UG_ERR_LIMIT, "foliage.sapling: a level-1 tile could draw up to");
    ug_recipe_default(&r);
    r.world.lod_min_samples = 1.0f; /* saplings survive to level 2: 16 level-0 tiles' worth */
    expect_world(&r, UG_ERR_LIMIT, "foliage.sapling: a level-2 tile");
    ug_recipe_default(&r);
    r.world.foliage[UG_TREE].spacing = 0.1f; /* 150 x 150 cells at level 0, more above */
    r.world.foliage[UG_TREE].min_distance = 0.05f;
    expect_world(&r, UG_ERR_LIMIT, "jittered-grid cells per tile");
    ug_recipe_default(&r);
    r.world.map.extent[0] = 0.001f;
    expect_world(&r, UG_ERR_LIMIT, "world.map.extent[0]: 0.001 m is too small");
    ug_recipe_default(&r);
    r.world.map.outside = 7;
    expect_world(&r, UG_ERR_INVALID, "world.map.outside: expected one of clamp, repeat, mirror, procedural");
    ug_tile *t = NULL;
    ug_recipe_default(&r);
    r.extent[0] = 16.0f;
    ug_tile_desc d = {.seed = 1, .recipe = &r};
    CHECK(ug_tile_generate(&d, &t, err) == UG_ERR_INVALID && !t);
    /* levels per kind with the defaults (docs/generation.md) */
    ug_recipe_default(&r);
    CHECK(ug_world_kind_max_level(&r, UG_BUSH) == 0);
    CHECK(ug_world_kind_max_level(&r, UG_SAPLING) == 1);
    CHECK(ug_world_kind_max_level(&r, UG_SHRUB) == 1);
    CHECK(ug_world_kind_max_level(&r, UG_TREE) == 4);
    r.foliage[UG_TREE].density = 0.0f;
    CHECK(ug_world_kind_max_level(&r, UG_TREE) == -1);
}

/* ------------------------------------------------------------ recipes */

static void test_recipe_world_fields(void)
{
    ug_recipe r, p;
    char err[UG_ERR_SIZE] = "";
    ug_recipe_default(&r);
    char *j = ug_recipe_to_json(&r, 0);
    CHECK(j && !strstr(j, "world"));
    free(j);
    /* nor does the documented form, which says where they are listed */
    j = ug_recipe_to_json(&r, 1);
    CHECK(j && !strstr(j, "\"world\"") && strstr(j, "World-only fields (world.*) appear when set"));
    free(j);
    const char *doc = "{\"world\": {\"map\": {\"extent\": [300, 200], \"outside\": \"mirror\"},"
                      " \"lod\": {\"min_samples\": 3}, \"foliage\": {\"tree\": {\"spacing\": 4}}}}";
    CHECK_MSG(ug_recipe_parse(doc, strlen(doc), &p, err) == UG_OK, "%s", err);
    CHECK(p.world.map.extent[0] == 300.0f && p.world.map.outside == UG_OUTSIDE_MIRROR);
    CHECK(p.world.lod_min_samples == 3.0f && p.world.foliage[UG_TREE].spacing == 4.0f);
    j = ug_recipe_to_json(&p, 0);
    CHECK(j && strstr(j, "\"world\":{\"map\":{\"extent\":[300, 200],\"outside\":\"mirror\"},\"lod\":"
                         "{\"min_samples\":3},\"foliage\":{\"tree\":{\"spacing\":4}}}"));
    ug_recipe back;
    CHECK(j && ug_recipe_parse(j, strlen(j), &back, err) == UG_OK && !memcmp(&back, &p, sizeof p));
    free(j);
    j = ug_recipe_to_json(&p, 1); /* documented: the set fields with their comments */
    CHECK(j && strstr(j, "\"outside\":\t\"mirror\"") && strstr(j, "outside: string clamp, repeat, mirror, procedural;"));
    CHECK(j && ug_recipe_parse(j, strlen(j), &back, err) == UG_OK && !memcmp(&back, &p, sizeof p));
    free(j);
    char a[65], b[65];
    ug_recipe_id(&r, a);
    /* the default recipe's id from before the world fields existed: stored
     * recipes and every id stay valid */
    CHECK_STR(a, "d8ede278064d1a69170b3242c9b42b86f281a4fa8f80dfc5ad10a431f64233ed");
    ug_recipe_id(&p, b);
    CHECK(strcmp(a, b) != 0);
    /* naming a default explicitly keeps the id */
    const char *same = "{\"world\": {\"map\": {\"outside\": \"procedural\", \"blend\": 15}}}";
    CHECK(ug_recipe_parse(same, strlen(same), &p, err) == UG_OK);
    ug_recipe_id(&p, b);
    CHECK_STR(a, b);
    const char *bad = "{\"world\": {\"map\": {\"outside\": \"wrap\"}}}";
    CHECK(ug_recipe_parse(bad, strlen(bad), &p, err) == UG_ERR_INVALID);
    CHECK_STR(err, "world.map.outside: expected one of clamp, repeat, mirror, procedural, got \"wrap\"");
    bad = "{\"world\": {\"map\": {\"extent\": [-1, 5]}}}";
    CHECK(ug_recipe_parse(bad, strlen(bad), &p, err) == UG_ERR_INVALID);
    CHECK_STR(err, "world.map.extent[0]: expected a number in [0, 10000000], got -1");
    bad = "{\"world\": {\"foliage\": {\"tree\": {\"limit\": 5}}}}";
    CHECK(ug_recipe_parse(bad, strlen(bad), &p, err) == UG_ERR_INVALID);
    CHECK_STR(err, "world.foliage.tree.limit: unknown key");
}

/* ------------------------------------------------------------ misc */

static void test_threads_and_repeat(void)
{
    ug_recipe r;
    ug_recipe_default(&r);
    r.grid[0] = r.grid[1] = 77; /* not a multiple of the vector width or the thread counts */
    ug_tile *ref = tile_of(&r, default_map(), 8, 1, -3, 2, 1);
    static const int threads[] = {2, 3, 8};
    for (int q = 0; q < 3 && ref; q++) {
        ug_tile *t = tile_of(&r, default_map(), 8, 1, -3, 2, threads[q]);
        if (!t)
            continue;
        int same = !memcmp(ref->scene.height_map, t->scene.height_map, 78 * 78 * 4) &&
                   !memcmp(ref->scene.variant_map, t->scene.variant_map, 78 * 78 * 4) &&
                   !memcmp(ref->scene.leaf_layer_map, t->scene.leaf_layer_map, 78 * 78 * 4);
        for (int k = 0; k < UG_KIND_COUNT; k++)
            same &= ref->scene.foliage[k].count == t->scene.foliage[k].count &&
                    !memcmp(ref->scene.foliage[k].matrices, t->scene.foliage[k].matrices,
                            (size_t)t->scene.foliage[k].count * 64);
        CHECK_MSG(same, "%d threads differ from 1", threads[q]);
        ug_tile_destroy(t);
    }
    ug_tile_destroy(ref);
    /* a world tile is not a scene: scenes are unchanged (golden.digests) */
}

static void test_manifest_and_blobs(void)
{
    ug_tile *t = tile_of(NULL, default_map(), 13, 2, -1000000, 3, 2);
    if (!t)
        return;
    char *m = ug_tile_manifest_json(t, "default", "default", "/v1/worlds/13/tiles/2/-1000000/3/", "?map=default");
    CHECK(m != NULL);
    if (m) {
        CHECK(strstr(m, "\"world\":\t\"" UG_WORLD_VERSION "\"") != NULL);
        CHECK(strstr(m, "\"level\":\t2,") != NULL);
        CHECK(strstr(m, "\"tx\":\t-1000000,") != NULL);
        CHECK(strstr(m, "\"origin\":\t[-60000000, 180]") != NULL);
        CHECK(strstr(m, "\"origin_tile\":\t[-4000000, 12]") != NULL);
        CHECK(strstr(m, "\"extent\":\t[60, 60]") != NULL);
        CHECK(strstr(m, "\"layout\":\t\"vertex\"") != NULL);
        CHECK(strstr(m, "\"width\":\t257") != NULL);
        CHECK(strstr(m, "\"url\":\t\"/v1/worlds/13/tiles/2/-1000000/3/instances/tree.bin?map=default\"") != NULL);
        CHECK(strstr(m, "\"max_level\":\t4") != NULL);
        CHECK(m[strlen(m) - 1] == '\n');
    }
    free(m);
    for (int b = 0; b < UG_BLOB_COUNT; b++) {
        uint8_t *blob = NULL;
        size_t len = 0;
        char err[UG_ERR_SIZE];
        CHECK(ug_tile_blob(t, (ug_blob)b, &blob, &len, err) == UG_OK);
        if (b < UG_BLOB_HEIGHT_PNG)
            CHECK(len == 257 * 257 * 4);
        else if (b >= UG_BLOB_INSTANCES)
            CHECK(len == (size_t)t->scene.foliage[b - UG_BLOB_INSTANCES].count * 64);
        else
            CHECK(len > 8 && !memcmp(blob, "\x89PNG", 4));
        free(blob);
    }
    /* level 2: trees only (defaults), positions relative to the corner */
    CHECK(t->scene.foliage[UG_SAPLING].count == 0 && t->scene.foliage[UG_BUSH].count == 0);
    CHECK(t->scene.foliage[UG_TREE].count > 100);
    ug_tile_destroy(t);
    CHECK(ug_tile_manifest_json(NULL, "default", "default", "", "") == NULL);
}

int main(int argc, char **argv)
{
    if (argc > 1 && !strcmp(argv[1], "--union"))
        return child_union();
    RUN(test_wcoord_exact);
    RUN(test_edges_3x3);
    RUN(test_levels_meet);
    RUN(test_union_order_and_process);
    RUN(test_instances_one_tile);
    RUN(test_far_statistics);
    RUN(test_map_outside);
    RUN(test_limits);
    RUN(test_validate);
    RUN(test_recipe_world_fields);
    RUN(test_threads_and_repeat);
    RUN(test_manifest_and_blobs);
    return REPORT();
}
