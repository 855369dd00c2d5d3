/* mkmap - the project's deterministic default scene-map generator.
 *
 *   mkmap OUTPUT.png            write the map
 *   mkmap --check FILE.png      exit 0 when FILE.png is byte-identical to what
 *                               mkmap would write, 1 otherwise
 *
 * Build-time tool only (never part of the library). It owns a small
 * integer-hash value noise and cellular noise; everything is IEEE double
 * arithmetic (+, -, *, /, sqrt: all correctly rounded) with no libm
 * transcendentals, so the pixels are
 * identical on every machine and optimisation level. The algorithm and the
 * look of the result are described in docs/default-map.md.
 *
 * Scene-map convention (gen/ug.h): column u -> +x, top row -> y = extent,
 * bottom row -> y = 0; the camera corner (0, 0) is the image's bottom-left.
 *
 * tests/unit/test_defaultmap.c includes this file with MKMAP_NO_MAIN defined
 * and calls mkmap_render() / mkmap_encode() to check assets/default-map.png.
 */
#include <png.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MKMAP_SIZE 512          /* pixels per side */
#define MKMAP_EXTENT 15.0       /* metres per side */
#define MKMAP_SEED 0x5eedu      /* fixed: the map is one fixed picture */

/* ------------------------------------------------------------ noise */

static uint32_t mkmap_hash3(uint32_t a, uint32_t b, uint32_t c)
{
    /* lowbias32-style mixing of three words */
    uint32_t h = a * 0x9e3779b1u ^ b * 0x85ebca77u ^ c * 0xc2b2ae3du;
    h ^= h >> 16;
    h *= 0x7feb352du;
    h ^= h >> 15;
    h *= 0x846ca68bu;
    h ^= h >> 16;
    return h;
}

/* uniform in [0, 1) from a hash */
static double mkmap_unit(uint32_t h)
{
    return (double)(h >> 8) / 16777216.0;
}

static double mkmap_floor(double v)
{
    double t = (double)(long long)v;
    return t > v ? t - 1.0 : t;
}

static double mkmap_quintic(double t)
{
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

/* value noise in [-1, 1] */
static double mkmap_value(uint32_t seed, double x, double y)
{
    double fx = mkmap_floor(x), fy = mkmap_floor(y);
    double tx = mkmap_quintic(x - fx), ty = mkmap_quintic(y - fy);
    uint32_t ix = (uint32_t)(int32_t)(long long)fx, iy = (uint32_t)(int32_t)(long long)fy;
    double v00 = mkmap_unit(mkmap_hash3(seed, ix, iy));
    double v10 = mkmap_unit(mkmap_hash3(seed, ix + 1u, iy));
    double v01 = mkmap_unit(mkmap_hash3(seed, ix, iy + 1u));
    double v11 = mkmap_unit(mkmap_hash3(seed, ix + 1u, iy + 1u));
    double a = v00 + (v10 - v00) * tx;
    double b = v01 + (v11 - v01) * tx;
    return 2.0 * (a + (b - a) * ty) - 1.0;
}

/* fractal sum, normalised to roughly [-1, 1] */
static double mkmap_fbm(uint32_t seed, double x, double y, int octaves, double freq)
{
    double sum = 0.0, amp = 1.0, norm = 0.0;
    for (int o = 0; o < octaves; o++) {
        sum += amp * mkmap_value(mkmap_hash3(seed, (uint32_t)o, 0x0c7au), x * freq, y * freq);
        norm += amp;
        amp *= 0.5;
        freq *= 2.0;
    }
    return sum / norm;
}

static double mkmap_clamp01(double v)
{
    return v < 0.0 ? 0.0 : v > 1.0 ? 1.0 : v;
}

static double mkmap_smooth(double e0, double e1, double v)
{
    double t = mkmap_clamp01((v - e0) / (e1 - e0));
    return t * t * (3.0 - 2.0 * t);
}

/* ------------------------------------------------------------ trees */

typedef struct mkmap_disk {
    double x, y, r;
} mkmap_disk;

#define MKMAP_MAX_DISKS 256

/* Tree disks: clusters in the open middle and far half, plus a scattered
 * line along the two far edges; none within 5.5 m of the camera corner. */
static int mkmap_disks(mkmap_disk *d)
{
    static const double clusters[][3] = {
        /* centre x, centre y, number of trees */
        {10.5, 4.0, 7}, {7.0, 9.0, 9}, {12.0, 10.5, 8}, {4.0, 12.0, 7},
        {9.5, 13.0, 6}, {13.5, 6.5, 5}, {6.5, 5.5, 4},
    };
    int n = 0;
    uint32_t k = 0;
    for (size_t c = 0; c < sizeof clusters / sizeof clusters[0]; c++) {
        for (int t = 0; t < (int)clusters[c][2]; t++, k++) {
            double ox = (mkmap_unit(mkmap_hash3(MKMAP_SEED, k, 1u)) - 0.5) * 3.2;
            double oy = (mkmap_unit(mkmap_hash3(MKMAP_SEED, k, 2u)) - 0.5) * 3.2;
            double r = 0.22 + 0.2 * mkmap_unit(mkmap_hash3(MKMAP_SEED, k, 3u));
            double x = clusters[c][0] + ox, y = clusters[c][1] + oy;
            if (x * x + y * y < 5.5 * 5.5)
                continue;
            d[n++] = (mkmap_disk){x, y, r};
        }
    }
    for (int t = 0; t < 24; t++, k++) {
        /* along the far edges: t even -> top edge (y ~ 14), odd -> right edge */
        double along = 2.0 + 12.5 * mkmap_unit(mkmap_hash3(MKMAP_SEED, k, 4u));
        double across = 13.2 + 1.5 * mkmap_unit(mkmap_hash3(MKMAP_SEED, k, 5u));
        double r = 0.2 + 0.15 * mkmap_unit(mkmap_hash3(MKMAP_SEED, k, 6u));
        d[n++] = (t & 1) ? (mkmap_disk){across, along, r} : (mkmap_disk){along, across, r};
    }
    return n;
}

/* ------------------------------------------------------------ rock */

static double mkmap_sqrt(double v)
{
    return v > 0.0 ? __builtin_sqrt(v) : 0.0;
}

/* Boulders: masked Worley (cellular) noise. Each cell of a `cell`-metre
 * lattice holds one feature point; around it a boulder of radius rho
 * (0.35-1 of the cell's half width, from the cell's hash) rises as
 * 1 - (1 - t)^2, t = 1 - d / rho (d the distance to the point): steep at
 * the foot, rounded on top, so its flanks are steep enough for the
 * renderer's rock texture and its top carries moss. The result is the
 * largest boulder over the 3 x 3 cells around (x, y), each scaled by its
 * cell's weight in [0.4, 1]. */
static double mkmap_boulders(uint32_t seed, double x, double y, double cell)
{
    double gx = x / cell, gy = y / cell;
    double fx = mkmap_floor(gx), fy = mkmap_floor(gy);
    double best = 0.0;
    for (int dy = -1; dy <= 1; dy++)
        for (int dx = -1; dx <= 1; dx++) {
            double cx = fx + dx, cy = fy + dy;
            uint32_t ix = (uint32_t)(int32_t)(long long)cx, iy = (uint32_t)(int32_t)(long long)cy;
            uint32_t hsh = mkmap_hash3(seed, ix, iy);
            double px = cx + 0.15 + 0.7 * mkmap_unit(hsh), py = cy + 0.15 + 0.7 * mkmap_unit(mkmap_hash3(hsh, 1u, seed));
            double rho = 0.5 * (0.35 + 0.65 * mkmap_unit(mkmap_hash3(hsh, 2u, seed)));
            double wgt = 0.4 + 0.6 * mkmap_unit(mkmap_hash3(hsh, 3u, seed));
            double ex = gx - px, ey = gy - py;
            double d = mkmap_sqrt(ex * ex + ey * ey);
            if (d >= rho)
                continue;
            double t = 1.0 - d / rho;
            double b = wgt * (1.0 - (1.0 - t) * (1.0 - t));
            if (b > best)
                best = b;
        }
    return best;
}

/* ------------------------------------------------------------ map */

static uint8_t mkmap_byte(double v)
{
    return (uint8_t)(mkmap_clamp01(v) * 255.0 + 0.5);
}

/* Fill rgba (MKMAP_SIZE^2 * 4 bytes, top row first). */
static void mkmap_render(uint8_t *rgba)
{
    mkmap_disk disks[MKMAP_MAX_DISKS];
    int nd = mkmap_disks(disks);
    const double px = MKMAP_EXTENT / MKMAP_SIZE;
    for (int v = 0; v < MKMAP_SIZE; v++) {
        double y = MKMAP_EXTENT - (v + 0.5) * px;
        for (int u = 0; u < MKMAP_SIZE; u++) {
            double x = (u + 0.5) * px;
            /* open ground beyond the camera corner: 0 at the corner, 1 past ~5 m */
            double dist = x * x + y * y;
            double open = mkmap_smooth(1.5 * 1.5, 5.0 * 5.0, dist);
            /* far edges: 0 inside, 1 at x or y = 15, rising along a ragged line */
            double edge = (x > y ? x : y) + 0.8 * mkmap_fbm(MKMAP_SEED + 3u, x, y, 3, 0.45);
            double far = mkmap_smooth(10.0, 14.6, edge);

            /* red: rolling ground at three scales (mounds of 6-8 m, 2-3 m and
             * about 1 m) with hollows between them; boulders break through
             * on the crests and slopes (where the ground rises above its
             * mean) and on the far rise. Designed as a base height H in
             * metres (the default recipe's base = 2 R^2), then
             * R = sqrt(H / 2). */
            double m1 = mkmap_fbm(MKMAP_SEED + 1u, x, y, 3, 0.14);
            double m2 = mkmap_fbm(MKMAP_SEED + 4u, x, y, 3, 0.36);
            double m3 = mkmap_fbm(MKMAP_SEED + 6u, x, y, 2, 0.9);
            double roll = 0.45 + 1.05 * m1 + 0.42 * m2 + 0.08 * m3;
            double crest = mkmap_smooth(0.35, 0.75, roll);
            double rmask = mkmap_smooth(0.0, 0.3, mkmap_fbm(MKMAP_SEED + 5u, x, y, 3, 0.22));
            double rocky = mkmap_clamp01(rmask * (0.3 + 0.7 * crest) + 0.7 * far);
            double rock = 0.45 * rocky * mkmap_boulders(MKMAP_SEED + 8u, x, y, 1.8) +
                          0.18 * rocky * mkmap_boulders(MKMAP_SEED + 9u, x, y, 0.8);
            /* a soft floor: below 0.3 m the hollows keep sinking, ever more
             * gently (t^2 / (2t - roll): value and slope continuous at t),
             * never flat */
            const double t = 0.3;
            double hb = roll >= t ? roll : t * t / (2.0 * t - roll);
            hb = hb * (0.75 + 0.25 * open) + rock * open;
            hb = hb + (1.7 - hb) * far;
            hb += 0.35 * far * mkmap_boulders(MKMAP_SEED + 10u, x, y, 1.3);
            double red = mkmap_sqrt(mkmap_clamp01(hb * 0.5));

            /* green: patches of dense small foliage, thinned in the clearing */
            double gn = mkmap_fbm(MKMAP_SEED + 2u, x, y, 3, 0.33);
            /* two patches in the foreground of the reference camera */
            double p1 = (x - 3.4) * (x - 3.4) + (y - 2.1) * (y - 2.1), p2 = (x - 1.9) * (x - 1.9) + (y - 4.4) * (y - 4.4);
            gn += 0.7 * (1.0 - mkmap_smooth(0.3, 1.6, p1)) + 0.6 * (1.0 - mkmap_smooth(0.2, 1.2, p2));
            double green = 0.1 + 0.9 * mkmap_smooth(-0.3, 0.45, gn);

            /* blue: tree disks with a soft 12 cm rim */
            double blue = 0.0;
            for (int i = 0; i < nd; i++) {
                double dx = x - disks[i].x, dy = y - disks[i].y;
                double d2 = dx * dx + dy * dy;
                double r1 = disks[i].r + 0.12;
                if (d2 >= r1 * r1)
                    continue;
                double b = 1.0 - mkmap_smooth(disks[i].r * disks[i].r, r1 * r1, d2);
                if (b > blue)
                    blue = b;
            }
            blue *= open;

            uint8_t *p = rgba + ((size_t)v * MKMAP_SIZE + (size_t)u) * 4;
            p[0] = mkmap_byte(red);
            p[1] = mkmap_byte(green);
            p[2] = mkmap_byte(blue);
            p[3] = 255;
        }
    }
}

typedef struct mkmap_buf {
    uint8_t *data;
    size_t len, cap;
    int failed;
} mkmap_buf;

static void mkmap_write(png_structp png, png_bytep data, png_size_t len)
{
    mkmap_buf *b = png_get_io_ptr(png);
    if (b->failed)
        return;
    if (b->len + len > b->cap) {
        size_t cap = b->cap ? b->cap * 2 : 65536;
        while (cap < b->len + len)
            cap *= 2;
        uint8_t *n = realloc(b->data, cap);
        if (!n) {
            b->failed = 1;
            return;
        }
        b->data = n;
        b->cap = cap;
    }
    memcpy(b->data + b->len, data, len);
    b->len += len;
}

static void mkmap_flush(png_structp png)
{
    (void)png;
}

/* Encode with fixed settings (zlib level 9, filter "paeth" on every row, no
 * time or text chunks) so the bytes depend only on the pixels (and zlib). */
static int mkmap_encode(const uint8_t *rgba, uint8_t **out, size_t *out_len)
{
    mkmap_buf buf = {0};
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    if (!info) {
        png_destroy_write_struct(&png, NULL);
        return -1;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        free(buf.data);
        return -1;
    }
    png_set_write_fn(png, &buf, mkmap_write, mkmap_flush);
    png_set_compression_level(png, 9);
    png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_PAETH);
    png_set_IHDR(png, info, MKMAP_SIZE, MKMAP_SIZE, 8, PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_BASE, PNG_FILTER_TYPE_BASE);
    png_write_info(png, info);
    for (int v = 0; v < MKMAP_SIZE; v++)
        png_write_row(png, rgba + (size_t)v * MKMAP_SIZE * 4);
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    if (buf.failed) {
        free(buf.data);
        return -1;
    }
    *out = buf.data;
    *out_len = buf.len;
    return 0;
}

#ifndef MKMAP_NO_MAIN
int main(int argc, char **argv)
{
    int check = argc == 3 && !strcmp(argv[1], "--check");
    if (!(argc == 2 && argv[1][0] != '-') && !check) {
        fprintf(stderr, "usage: mkmap OUTPUT.png | mkmap --check FILE.png\n");
        return 2;
    }
    const char *path = argv[argc - 1];
    uint8_t *rgba = malloc((size_t)MKMAP_SIZE * MKMAP_SIZE * 4);
    uint8_t *png = NULL;
    size_t len = 0;
    if (!rgba) {
        fprintf(stderr, "mkmap: out of memory\n");
        return 1;
    }
    mkmap_render(rgba);
    if (mkmap_encode(rgba, &png, &len) != 0) {
        fprintf(stderr, "mkmap: PNG encoding failed\n");
        free(rgba);
        return 1;
    }
    free(rgba);
    int rc = 0;
    if (check) {
        FILE *f = fopen(path, "rb");
        if (!f) {
            perror(path);
            free(png);
            return 1;
        }
        uint8_t *have = malloc(len + 1);
        size_t n = have ? fread(have, 1, len + 1, f) : 0;
        fclose(f);
        if (n != len || memcmp(have, png, len) != 0) {
            fprintf(stderr, "mkmap: %s differs from the generated map (%zu vs %zu bytes)\n",
                    path, n, len);
            rc = 1;
        }
        free(have);
    } else {
        FILE *f = fopen(path, "wb");
        if (!f || fwrite(png, 1, len, f) != len || fclose(f) != 0) {
            perror(path);
            rc = 1;
        }
    }
    free(png);
    return rc;
}
#endif
