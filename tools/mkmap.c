/* mkmap - the project's deterministic default scene-map generator.
 *
 *   mkmap OUTPUT.png            write the map
 *   mkmap --check FILE.png      exit 0 when FILE.png is byte-identical to what
 *                               mkmap would write, 1 otherwise
 *
 * Build-time tool only (never part of the library). It owns a small
 * integer-hash value noise; everything is IEEE double arithmetic (+, -, *, /,
 * sqrt: all correctly rounded) with no libm transcendentals, so the pixels are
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

/* Terraces: t in [0, 1] -> ledges joined by steep risers (each step is flat
 * for its first 70 % and climbs in the last 30 %), so the ground's walls show
 * rock faces (the renderer's triplanar rock needs slopes past ~50 degrees). */
static double mkmap_terrace(double t, int steps)
{
    double s = mkmap_clamp01(t) * steps;
    double k = mkmap_floor(s);
    if (k >= steps)
        return 1.0;
    return (k + mkmap_smooth(0.7, 1.0, s - k)) / steps;
}

/* Outcrops: flat-topped rocks with steep, ragged sides in the open middle
 * and far part of the square (centre x, centre y, radius, rise of red). */
static const double mkmap_crags[][4] = {
    {9.0, 6.2, 0.9, 0.30}, {6.2, 10.2, 1.1, 0.28}, {11.6, 8.4, 0.7, 0.26},
    {4.6, 8.0, 0.6, 0.24}, {8.4, 11.8, 0.8, 0.30}, {12.4, 3.6, 0.8, 0.28},
    {3.2, 12.6, 0.9, 0.28}, {6.0, 4.4, 0.55, 0.22}, {3.9, 6.1, 0.45, 0.20},
};

static double mkmap_crag(double x, double y)
{
    double best = 0.0;
    for (size_t i = 0; i < sizeof mkmap_crags / sizeof mkmap_crags[0]; i++) {
        double dx = x - mkmap_crags[i][0], dy = y - mkmap_crags[i][1];
        double d2 = dx * dx + dy * dy, r = mkmap_crags[i][2];
        if (d2 > 4.0 * r * r)
            continue;
        /* ragged outline: the radius varies with a noise field around it */
        double rr = r * (1.0 + 0.35 * mkmap_fbm(MKMAP_SEED + 7u + (uint32_t)i, x, y, 3, 1.3));
        double inner = 0.82 * rr;
        double h = mkmap_crags[i][3] * (1.0 - mkmap_smooth(inner * inner, rr * rr, d2));
        if (h > best)
            best = h;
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
            /* open clearing before the camera corner: 0 at the corner, 1 past ~6 m */
            double dist = x * x + y * y;
            double open = mkmap_smooth(2.5 * 2.5, 6.5 * 6.5, dist);
            /* far edges: 0 inside, 1 at x or y = 15, in terraces with a ragged
             * line (the walls behind the square show rock ledges) */
            double edge = (x > y ? x : y) + 0.5 * mkmap_fbm(MKMAP_SEED + 3u, x, y, 3, 0.9);
            double far = mkmap_terrace(mkmap_smooth(10.8, 14.4, edge), 3);

            /* red: gentle rolling ground, flat and lowest in the clearing,
             * rock outcrops in the open part, walls at the far edges. The
             * open ground stays low (R about 0.2, 8 cm) so that, with the
             * terrain's own rocks and detail, it straddles the renderer's
             * height darkening (it starts below 0.35 m): hollows shade
             * darker than mounds, as in the reference. */
            double roll = 0.2 + 0.25 * mkmap_fbm(MKMAP_SEED + 1u, x, y, 3, 0.16);
            double red = roll * open + 1.25 * mkmap_crag(x, y) * open;
            red = red + (1.0 - red) * far;

            /* green: patches of dense small foliage, thinned in the clearing */
            double gn = mkmap_fbm(MKMAP_SEED + 2u, x, y, 3, 0.24);
            double green = 0.1 + 0.9 * mkmap_smooth(0.0, 0.4, gn);
            green *= 0.1 + 0.9 * open;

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
