/*
 * imgcmp - compare two PNGs for the viewer tests (tests/viewer).
 *
 *   imgcmp A.png [B.png] [--size WxH] [--min-nonsky F] [--max-mad X] [--min-ssim Y]
 *
 * Prints one line of figures and exits 0 when every given check passes, 1
 * when one fails, 2 on bad usage or unreadable files:
 *   size     A's size must be W x H
 *   nonsky   fraction of A's pixels farther than 8 (any channel) from the sky
 *            colour (186, 219, 222): guards against comparing two empty pictures
 *   mad      mean absolute difference of luma (Y = 0.299 R + 0.587 G + 0.114 B,
 *            0..255) between A and B
 *   ssim     mean SSIM of luma over 8x8 windows, stride 4 (C1 = (0.01 * 255)^2,
 *            C2 = (0.03 * 255)^2)
 *   maxdiff  largest per-channel difference, over16: fraction of pixels with a
 *            channel differing by more than 16 (reported, not checked)
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "uc_constants.h"   /* the sky */
#include "ug.h"

static double luma(const uint8_t *p) { return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]; }

static double ssim_luma(const ug_image *a, const ug_image *b)
{
    const int win = 8, stride = 4;
    const double c1 = (0.01 * 255) * (0.01 * 255), c2 = (0.03 * 255) * (0.03 * 255);
    double sum = 0.0;
    long n = 0;
    for (int y0 = 0; y0 + win <= a->height; y0 += stride)
        for (int x0 = 0; x0 + win <= a->width; x0 += stride) {
            double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
            for (int y = y0; y < y0 + win; y++)
                for (int x = x0; x < x0 + win; x++) {
                    size_t i = ((size_t)y * (size_t)a->width + (size_t)x) * 4u;
                    double la = luma(a->rgba + i), lb = luma(b->rgba + i);
                    sa += la;
                    sb += lb;
                    saa += la * la;
                    sbb += lb * lb;
                    sab += la * lb;
                }
            double m = win * win;
            double ma = sa / m, mb = sb / m;
            double va = saa / m - ma * ma, vb = sbb / m - mb * mb, cov = sab / m - ma * mb;
            sum += ((2 * ma * mb + c1) * (2 * cov + c2)) /
                   ((ma * ma + mb * mb + c1) * (va + vb + c2));
            n++;
        }
    return n ? sum / (double)n : 1.0;
}

int main(int argc, char **argv)
{
    const char *pa = NULL, *pb = NULL;
    int want_w = 0, want_h = 0;
    double min_nonsky = -1, max_mad = -1, min_ssim = -2;
    for (int i = 1; i < argc; i++) {
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(argv[i], "--size") && v) {
            if (sscanf(v, "%dx%d", &want_w, &want_h) != 2) {
                fprintf(stderr, "imgcmp: bad --size %s\n", v);
                return 2;
            }
            i++;
        } else if (!strcmp(argv[i], "--min-nonsky") && v) {
            min_nonsky = atof(v);
            i++;
        } else if (!strcmp(argv[i], "--max-mad") && v) {
            max_mad = atof(v);
            i++;
        } else if (!strcmp(argv[i], "--min-ssim") && v) {
            min_ssim = atof(v);
            i++;
        } else if (argv[i][0] == '-') {
            fprintf(stderr, "usage: imgcmp A.png [B.png] [--size WxH] [--min-nonsky F] "
                            "[--max-mad X] [--min-ssim Y]\n");
            return 2;
        } else if (!pa) {
            pa = argv[i];
        } else if (!pb) {
            pb = argv[i];
        } else {
            fprintf(stderr, "imgcmp: too many files\n");
            return 2;
        }
    }
    if (!pa || ((max_mad >= 0 || min_ssim > -2) && !pb)) {
        fprintf(stderr, "imgcmp: need A.png (and B.png for --max-mad / --min-ssim)\n");
        return 2;
    }
    char err[UG_ERR_SIZE];
    ug_image a = {0}, b = {0};
    if (ug_png_load(pa, &a, err) != UG_OK) {
        fprintf(stderr, "imgcmp: %s: %s\n", pa, err);
        return 2;
    }
    if (pb && ug_png_load(pb, &b, err) != UG_OK) {
        fprintf(stderr, "imgcmp: %s: %s\n", pb, err);
        ug_image_free(&a);
        return 2;
    }
    int fail = 0;
    printf("%s: %dx%d", pa, a.width, a.height);
    if (want_w && (a.width != want_w || a.height != want_h)) {
        printf(" (expected %dx%d: FAIL)", want_w, want_h);
        fail = 1;
    }
    size_t npx = (size_t)a.width * (size_t)a.height;
    size_t nonsky = 0;
    static const int sky[3] = UC_SKY_RGB8;
    for (size_t i = 0; i < npx; i++) {
        const uint8_t *p = a.rgba + 4 * i;
        for (int c = 0; c < 3; c++)
            if (abs((int)p[c] - sky[c]) > 8) {
                nonsky++;
                break;
            }
    }
    double fnonsky = npx ? (double)nonsky / (double)npx : 0.0;
    printf(" nonsky=%.4f", fnonsky);
    if (min_nonsky >= 0 && fnonsky < min_nonsky) {
        printf(" (< %.4f: FAIL)", min_nonsky);
        fail = 1;
    }
    if (pb) {
        if (a.width != b.width || a.height != b.height) {
            printf(" vs %s: %dx%d: sizes differ: FAIL\n", pb, b.width, b.height);
            ug_image_free(&a);
            ug_image_free(&b);
            return 1;
        }
        double mad = 0.0;
        int maxdiff = 0;
        size_t over16 = 0;
        for (size_t i = 0; i < npx; i++) {
            const uint8_t *p = a.rgba + 4 * i, *q = b.rgba + 4 * i;
            double d = luma(p) - luma(q);
            mad += d < 0 ? -d : d;
            int big = 0;
            for (int c = 0; c < 4; c++) {
                int dc = abs((int)p[c] - (int)q[c]);
                if (dc > maxdiff)
                    maxdiff = dc;
                big |= dc > 16;
            }
            over16 += (size_t)big;
        }
        mad = npx ? mad / (double)npx : 0.0;
        double ssim = ssim_luma(&a, &b);
        printf(" vs %s: mad=%.4f ssim=%.5f maxdiff=%d over16=%.5f", pb, mad, ssim, maxdiff,
               npx ? (double)over16 / (double)npx : 0.0);
        if (max_mad >= 0 && mad > max_mad) {
            printf(" (mad > %.4f: FAIL)", max_mad);
            fail = 1;
        }
        if (min_ssim > -2 && ssim < min_ssim) {
            printf(" (ssim < %.5f: FAIL)", min_ssim);
            fail = 1;
        }
    }
    printf("%s\n", fail ? " FAIL" : " ok");
    ug_image_free(&a);
    ug_image_free(&b);
    return fail;
}
