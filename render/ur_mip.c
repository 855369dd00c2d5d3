/*
 * ur_mip.c - CPU mip chains (ur_mip.h). The filter is the one the renderer
 * has always used for its textures (moved here unchanged so that asset packs
 * share it): the same bytes as before for the built-in textures.
 */
#include <stdlib.h>
#include <string.h>

#include "ur_mip.h"

static float coverage(const uint8_t *px, size_t n, float cut, float scale)
{
    size_t pass = 0;
    for (size_t i = 0; i < n; i++)
        if ((float)px[i * 4 + 3] * scale >= cut * 255.0f) pass++;
    return (float)pass / (float)n;
}

static void downsample(const uint8_t *src, int sw, int sh, uint8_t *dst, int dw, int dh)
{
    for (int y = 0; y < dh; y++)
        for (int x = 0; x < dw; x++) {
            float acc[4] = {0, 0, 0, 0}, plain[3] = {0, 0, 0};
            for (int k = 0; k < 4; k++) {
                int sx = x * 2 + (k & 1), sy = y * 2 + (k >> 1);
                if (sx >= sw) sx = sw - 1;
                if (sy >= sh) sy = sh - 1;
                const uint8_t *p = src + ((size_t)sy * (size_t)sw + (size_t)sx) * 4;
                float a = (float)p[3];
                for (int c = 0; c < 3; c++) {
                    acc[c] += (float)p[c] * a;
                    plain[c] += (float)p[c];
                }
                acc[3] += a;
            }
            uint8_t *d = dst + ((size_t)y * (size_t)dw + (size_t)x) * 4;
            for (int c = 0; c < 3; c++) {
                float v = acc[3] > 0.0f ? acc[c] / acc[3] : plain[c] * 0.25f;
                d[c] = (uint8_t)(v + 0.5f);
            }
            d[3] = (uint8_t)(acc[3] * 0.25f + 0.5f);
        }
}

/* Rescale the level's alpha so its coverage at `cut` is back to c0. */
static void keep_coverage(uint8_t *dst, size_t n, float cut, float c0)
{
    float lo = 1.0f, hi = 4.0f;
    if (coverage(dst, n, cut, 1.0f) >= c0) return;
    for (int it = 0; it < 12; it++) {
        float mid = 0.5f * (lo + hi);
        if (coverage(dst, n, cut, mid) < c0) lo = mid;
        else hi = mid;
    }
    for (size_t i = 0; i < n; i++) {
        float a = (float)dst[i * 4 + 3] * hi;
        dst[i * 4 + 3] = (uint8_t)(a > 255.0f ? 255.0f : a + 0.5f);
    }
}

int ur_mips_build(const uint8_t *rgba, int w, int h, int alpha_mask, ur_mips *out)
{
    memset(out, 0, sizeof *out);
    if (!rgba || w < 1 || h < 1 || w > 4096 || h > 4096) return -1;
    /* sizes first: one allocation for levels 1.. */
    size_t total = 0;
    int sw = w, sh = h, n = 1;
    while (sw > 1 || sh > 1) {
        sw = sw > 1 ? sw / 2 : 1;
        sh = sh > 1 ? sh / 2 : 1;
        total += (size_t)sw * (size_t)sh * 4;
        n++;
    }
    uint8_t *store = total ? malloc(total) : NULL;
    if (total && !store) return -1;
    out->storage = store;
    out->count = n;
    out->level[0] = (ur_mip_level){w, h, rgba};
    out->bytes = (size_t)w * (size_t)h * 4 + total;
    const float cut = 0.5f;
    float c0 = alpha_mask ? coverage(rgba, (size_t)w * (size_t)h, cut, 1.0f) : 0.0f;
    uint8_t *at = store;
    sw = w;
    sh = h;
    for (int l = 1; l < n; l++) {
        int dw = sw > 1 ? sw / 2 : 1, dh = sh > 1 ? sh / 2 : 1;
        downsample(out->level[l - 1].rgba, sw, sh, at, dw, dh);
        if (alpha_mask && c0 > 0.0f) keep_coverage(at, (size_t)dw * (size_t)dh, cut, c0);
        out->level[l] = (ur_mip_level){dw, dh, at};
        at += (size_t)dw * (size_t)dh * 4;
        sw = dw;
        sh = dh;
    }
    return 0;
}

void ur_mips_free(ur_mips *m)
{
    if (!m) return;
    free(m->storage);
    memset(m, 0, sizeof *m);
}
