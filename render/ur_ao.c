/* ur_ao.c - ambient occlusion of the ground (ur_ao.h). web/js/ao.js is the
 * same computation line for line: change both together. */
#include <stdlib.h>

#include "ur_ao.h"

/* Cavity radii in texels and their weights (the sum is the darkest the
 * cavity term gets: 1 - 0.8). */
static const int ao_radius[UR_AO_RADII] = {2, 5, 12, 28};
static const double ao_weight[UR_AO_RADII] = {0.18, 0.22, 0.22, 0.18};

/* Contact shadows per kind (ug_kind order): strength, inner and outer
 * radius in metres at scale 1 (the model's footprint, docs/assets.md).
 * Overlapping ones multiply, down to UR_AO_CONTACT_MIN (a dense carpet of
 * bushes is not a black hole). */
#define UR_AO_CONTACT_MIN 0.6
static const double ao_contact[UG_KIND_COUNT][3] = {
    /* sapling */ {0.15, 0.00, 0.06},
    /* bush    */ {0.25, 0.00, 0.22},
    /* shrub   */ {0.25, 0.00, 0.20},
    /* tree    */ {0.35, 0.30, 1.00},
};

static double clamp01(double v)
{
    return v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v);
}

static double smooth(double e0, double e1, double v)
{
    double t = clamp01((v - e0) / (e1 - e0));
    return t * t * (3.0 - 2.0 * t);
}

static int imin(int a, int b) { return a < b ? a : b; }
static int imax(int a, int b) { return a > b ? a : b; }

int ur_ao_ground(const ur_scene_data *s, float *out)
{
    const int w = s->width, h = s->height;
    const size_t n = (size_t)w * (size_t)h;
    const size_t sw = (size_t)w + 1;
    double *sat = malloc(sw * ((size_t)h + 1) * sizeof *sat);
    double *ao = malloc(n * sizeof *ao), *contact = malloc(n * sizeof *contact);
    if (!sat || !ao || !contact) {
        free(sat);
        free(ao);
        free(contact);
        for (size_t k = 0; k < n; k++) out[k] = 1.0f;
        return -1;
    }
    /* summed-area table: sat[(j + 1) * sw + i + 1] = sum of heights [0..i] x [0..j] */
    for (size_t i = 0; i < sw; i++) sat[i] = 0.0;
    for (int j = 0; j < h; j++) {
        double row = 0.0;
        sat[((size_t)j + 1) * sw] = 0.0;
        for (int i = 0; i < w; i++) {
            row += (double)s->height_map[(size_t)j * (size_t)w + (size_t)i];
            sat[((size_t)j + 1) * sw + (size_t)i + 1] = sat[(size_t)j * sw + (size_t)i + 1] + row;
        }
    }
    const double cell = (double)s->extent[0] / (double)w;
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            double hc = (double)s->height_map[(size_t)j * (size_t)w + (size_t)i];
            double occ = 0.0;
            for (int k = 0; k < UR_AO_RADII; k++) {
                int r = ao_radius[k];
                int i0 = imax(i - r, 0), i1 = imin(i + r, w - 1), j0 = imax(j - r, 0), j1 = imin(j + r, h - 1);
                double sum = sat[((size_t)j1 + 1) * sw + (size_t)i1 + 1] - sat[(size_t)j0 * sw + (size_t)i1 + 1] -
                             sat[((size_t)j1 + 1) * sw + (size_t)i0] + sat[(size_t)j0 * sw + (size_t)i0];
                double count = (double)((i1 - i0 + 1) * (j1 - j0 + 1));
                double d = sum / count - hc;
                double q = d > 0.0 ? 3.0 * d / ((double)r * cell) : 0.0;
                occ += ao_weight[k] * (q * q / (1.0 + q * q));
            }
            ao[(size_t)j * (size_t)w + (size_t)i] = 1.0 - occ;
        }
    free(sat);
    /* contact shadows of the instances */
    for (size_t k = 0; k < n; k++) contact[k] = 1.0;
    const double ex = (double)s->extent[0], ey = (double)s->extent[1];
    for (int kind = 0; kind < UG_KIND_COUNT; kind++) {
        const double a = ao_contact[kind][0];
        for (int q = 0; q < s->foliage[kind].count; q++) {
            const float *m = s->foliage[kind].matrices + (size_t)q * 16;
            double x = (double)m[12], y = (double)m[13];
            double sc = __builtin_sqrt((double)m[0] * (double)m[0] + (double)m[1] * (double)m[1] +
                                       (double)m[2] * (double)m[2]);
            double r0 = ao_contact[kind][1] * sc, r1 = ao_contact[kind][2] * sc;
            if (!(r1 > r0) || !(x == x) || !(y == y)) continue;
            /* texels whose centre may lie within r1: (i + 0.5) * ex / w in [x - r1, x + r1] */
            double fi0 = (x - r1) * (double)w / ex - 0.5, fi1 = (x + r1) * (double)w / ex - 0.5;
            double fj0 = (y - r1) * (double)h / ey - 0.5, fj1 = (y + r1) * (double)h / ey - 0.5;
            if (fi1 < 0.0 || fj1 < 0.0 || fi0 > (double)(w - 1) || fj0 > (double)(h - 1)) continue;
            int i0 = fi0 < 0.0 ? 0 : (int)fi0 + 1, i1 = fi1 > (double)(w - 1) ? w - 1 : (int)fi1;
            int j0 = fj0 < 0.0 ? 0 : (int)fj0 + 1, j1 = fj1 > (double)(h - 1) ? h - 1 : (int)fj1;
            for (int j = j0; j <= j1; j++) {
                double dy = ((double)j + 0.5) * ey / (double)h - y;
                for (int i = i0; i <= i1; i++) {
                    double dx = ((double)i + 0.5) * ex / (double)w - x;
                    double d = __builtin_sqrt(dx * dx + dy * dy);
                    if (d >= r1) continue;
                    contact[(size_t)j * (size_t)w + (size_t)i] *= 1.0 - a * (1.0 - smooth(r0, r1, d));
                }
            }
        }
    }
    for (size_t k = 0; k < n; k++)
        out[k] = (float)(ao[k] * (contact[k] > UR_AO_CONTACT_MIN ? contact[k] : UR_AO_CONTACT_MIN));
    free(ao);
    free(contact);
    return 0;
}
