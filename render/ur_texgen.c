/*
 * ur_texgen.c - procedural textures: moss, needle-covered soil, rock, bark,
 * berry-bush leaves and a shrub sprig (the last two with alpha masks).
 *
 * Every texture is painted into a float RGBA canvas from noise (hashed
 * lattice values, cellular noise) and simple shapes (anti-aliased segments
 * and leaf ellipses) drawn in a fixed order from a seeded generator, then
 * rounded to RGBA8. No libm: sqrt is not needed except through ur_sqrtf
 * (Newton iterations from a bit-level guess), sin/cos are ur_math.h's.
 */
#include <stdlib.h>
#include <string.h>

#include "ur_math.h"
#include "ur_texgen.h"

#define TEX_SIZE 512

static const char *const names[UR_TEXGEN_COUNT] = {"moss", "soil", "rock",
                                                   "bark", "leaf_bush", "leaf_shrub"};

const char *ur_texgen_name(int i)
{
    return i >= 0 && i < UR_TEXGEN_COUNT ? names[i] : NULL;
}

/* ------------------------------------------------------------ helpers */

typedef struct canvas {
    int w, h;
    float *px; /* w * h * 4, straight alpha */
} canvas;

/* Deterministic square root: IEEE sqrt is correctly rounded, so the
 * compiler's sqrtf (an instruction, not a libm series) gives the same bits
 * everywhere; we keep it behind one name. */
static float ur_sqrtf(float x)
{
    return x > 0.0f ? __builtin_sqrtf(x) : 0.0f;
}

static float quintic(float t)
{
    return t * t * t * (t * (t * 6.0f - 15.0f) + 10.0f);
}

/* Value noise in [-1, 1], lattice period `period` (so it tiles) when > 0. */
static float vnoise(float x, float y, uint32_t seed, int period)
{
    float fx = ur_floorf(x), fy = ur_floorf(y);
    int ix = (int)fx, iy = (int)fy;
    float tx = quintic(x - fx), ty = quintic(y - fy);
    int x1 = ix + 1, y1 = iy + 1;
    if (period > 0) {
        ix = ((ix % period) + period) % period;
        iy = ((iy % period) + period) % period;
        x1 = ((x1 % period) + period) % period;
        y1 = ((y1 % period) + period) % period;
    }
    float a = ur_unit(ur_hash3((uint32_t)ix, (uint32_t)iy, seed));
    float b = ur_unit(ur_hash3((uint32_t)x1, (uint32_t)iy, seed));
    float c = ur_unit(ur_hash3((uint32_t)ix, (uint32_t)y1, seed));
    float d = ur_unit(ur_hash3((uint32_t)x1, (uint32_t)y1, seed));
    float v = ur_mixf(ur_mixf(a, b, tx), ur_mixf(c, d, tx), ty);
    return v * 2.0f - 1.0f;
}

/* Fractal value noise over the unit square (u, v in [0, 1)), base frequency
 * `freq` lattice cells per texture, tiling. Roughly [-1, 1]. */
static float fbm(float u, float v, int freq, int octaves, uint32_t seed)
{
    float sum = 0.0f, amp = 0.5f, norm = 0.0f;
    for (int o = 0; o < octaves; o++) {
        sum += amp * vnoise(u * (float)freq, v * (float)freq, seed + (uint32_t)o * 7919u, freq);
        norm += amp;
        amp *= 0.5f;
        freq *= 2;
    }
    return sum / norm;
}

/* Cellular noise over the unit square with `freq` x `freq` cells (tiling;
 * y cells may be scaled by `yfreq`): distances (in cell units) to the
 * nearest and second-nearest feature points, and the nearest cell's hash. */
static void worley(float u, float v, int freq, int yfreq, uint32_t seed, float *f1, float *f2,
                   uint32_t *id)
{
    float x = u * (float)freq, y = v * (float)yfreq;
    float fx = ur_floorf(x), fy = ur_floorf(y);
    int ix = (int)fx, iy = (int)fy;
    float d1 = 1e9f, d2 = 1e9f;
    uint32_t best = 0;
    for (int dy = -1; dy <= 1; dy++)
        for (int dx = -1; dx <= 1; dx++) {
            int cx = ix + dx, cy = iy + dy;
            int wx = ((cx % freq) + freq) % freq, wy = ((cy % yfreq) + yfreq) % yfreq;
            uint32_t h = ur_hash3((uint32_t)wx, (uint32_t)wy, seed);
            float px = (float)cx + ur_unit(h);
            float py = (float)cy + ur_unit(ur_hash3(h, 17u, seed));
            float ex = px - x, ey = py - y;
            float d = ur_sqrtf(ex * ex + ey * ey);
            if (d < d1) {
                d2 = d1;
                d1 = d;
                best = h;
            } else if (d < d2) {
                d2 = d;
            }
        }
    *f1 = d1;
    *f2 = d2;
    if (id) *id = best;
}

static float *px_at(canvas *c, int x, int y)
{
    return c->px + ((size_t)y * (size_t)c->w + (size_t)x) * 4;
}

/* Blend colour col (rgb) with coverage k over pixel p (straight alpha). */
static void blend(float *p, const float col[3], float k)
{
    if (k <= 0.0f) return;
    if (k > 1.0f) k = 1.0f;
    float a = p[3];
    float na = k + a * (1.0f - k);
    for (int i = 0; i < 3; i++) {
        float premul = col[i] * k + p[i] * a * (1.0f - k);
        p[i] = na > 0.0f ? premul / na : col[i];
    }
    p[3] = na;
}

/* Multiply colour (not alpha) of a pixel towards dark by amount k. */
static void shade(float *p, float k, float amount)
{
    if (k <= 0.0f) return;
    if (k > 1.0f) k = 1.0f;
    float f = 1.0f - amount * k;
    p[0] *= f;
    p[1] *= f;
    p[2] *= f;
}

/* Anti-aliased segment from (x0,y0) to (x1,y1), half width hw0 at the start
 * and hw1 at the end, colour from a to b along it. mode 0 = paint,
 * mode 1 = darken by `dark` (a soft shadow). Clipped to the canvas. */
static void segment(canvas *c, float x0, float y0, float x1, float y1, float hw0, float hw1,
                    const float ca[3], const float cb[3], int mode, float dark)
{
    float m = (hw0 > hw1 ? hw0 : hw1) + 2.0f;
    int bx0 = (int)ur_floorf((x0 < x1 ? x0 : x1) - m), bx1 = (int)((x0 > x1 ? x0 : x1) + m);
    int by0 = (int)ur_floorf((y0 < y1 ? y0 : y1) - m), by1 = (int)((y0 > y1 ? y0 : y1) + m);
    if (bx0 < 0) bx0 = 0;
    if (by0 < 0) by0 = 0;
    if (bx1 > c->w - 1) bx1 = c->w - 1;
    if (by1 > c->h - 1) by1 = c->h - 1;
    float dx = x1 - x0, dy = y1 - y0;
    float len2 = dx * dx + dy * dy;
    if (len2 < 1e-6f) len2 = 1e-6f;
    for (int y = by0; y <= by1; y++)
        for (int x = bx0; x <= bx1; x++) {
            float qx = (float)x + 0.5f - x0, qy = (float)y + 0.5f - y0;
            float t = ur_clampf((qx * dx + qy * dy) / len2, 0.0f, 1.0f);
            float ex = qx - t * dx, ey = qy - t * dy;
            float d = ur_sqrtf(ex * ex + ey * ey);
            float hw = ur_mixf(hw0, hw1, t);
            float k = ur_clampf(hw + 0.5f - d, 0.0f, 1.0f);
            float *p = px_at(c, x, y);
            if (mode == 1) {
                shade(p, ur_clampf(hw + 1.5f - d, 0.0f, 1.0f), dark);
            } else {
                /* lighter along one edge: a round stem or needle */
                float side = (ex * -dy + ey * dx) / ur_sqrtf(len2);
                float lit = 1.0f + 0.25f * ur_clampf(side / (hw + 0.01f), -1.0f, 1.0f);
                float col[3];
                for (int i = 0; i < 3; i++) col[i] = ur_clampf(ur_mixf(ca[i], cb[i], t) * lit, 0.0f, 1.0f);
                blend(p, col, k);
            }
        }
}

/* A leaf: an ellipse with pointed ends, centre (cx, cy), half length a, half
 * width b, direction (ca, sa). Colour col, shaded like a leaf folded along its
 * vein; a soft shadow first darkens what lies under it. */
static void leaf(canvas *c, float cx, float cy, float a, float b, float cs, float sn,
                 const float col[3], float shadow)
{
    float m = a + 3.0f;
    int bx0 = (int)ur_floorf(cx - m), bx1 = (int)(cx + m);
    int by0 = (int)ur_floorf(cy - m), by1 = (int)(cy + m);
    if (bx0 < 0) bx0 = 0;
    if (by0 < 0) by0 = 0;
    if (bx1 > c->w - 1) bx1 = c->w - 1;
    if (by1 > c->h - 1) by1 = c->h - 1;
    for (int y = by0; y <= by1; y++)
        for (int x = bx0; x <= bx1; x++) {
            float qx = (float)x + 0.5f - cx, qy = (float)y + 0.5f - cy;
            float u = (qx * cs + qy * sn) / a;   /* along, [-1, 1] */
            float v = (-qx * sn + qy * cs) / b;  /* across */
            /* pointed ends: width shrinks as (1 - u^2)^0.75 ~ via sqrt mix */
            float wu = 1.0f - u * u;
            if (wu < 0.0f) wu = 0.0f;
            float width = ur_mixf(ur_sqrtf(wu), wu, 0.35f);
            float dist = (ur_fabsf(v) - width) * b;  /* pixels outside (approx) */
            if (ur_fabsf(u) > 1.0f) dist = (ur_fabsf(u) - 1.0f) * a + ur_fabsf(v) * b;
            float *p = px_at(c, x, y);
            /* shadow offset by (1.5, 1.5) pixels */
            if (shadow > 0.0f) {
                float su = ((qx - 1.5f) * cs + (qy - 1.5f) * sn) / a;
                float sv = (-(qx - 1.5f) * sn + (qy - 1.5f) * cs) / b;
                float swu = 1.0f - su * su;
                if (swu > 0.0f && ur_fabsf(sv) < ur_sqrtf(swu) + 0.3f) shade(p, 1.0f, shadow);
            }
            float k = ur_clampf(0.5f - dist, 0.0f, 1.0f);
            if (k <= 0.0f) continue;
            float fold = v > 0.0f ? 1.08f : 0.86f;
            float edge = 0.78f + 0.22f * ur_sqrtf(ur_clampf(1.0f - v * v / (width * width + 1e-4f), 0.0f, 1.0f));
            float vein = ur_fabsf(v) < 0.09f && ur_fabsf(u) < 0.85f ? 0.82f : 1.0f;
            float tip = 1.0f + 0.08f * u;
            float s = fold * edge * vein * tip;
            float cc[3] = {ur_clampf(col[0] * s, 0.0f, 1.0f), ur_clampf(col[1] * s, 0.0f, 1.0f),
                           ur_clampf(col[2] * s, 0.0f, 1.0f)};
            blend(p, cc, k);
        }
}

static void lerp3(float out[3], const float a[3], const float b[3], float t)
{
    for (int i = 0; i < 3; i++) out[i] = ur_mixf(a[i], b[i], t);
}

static int canvas_init(canvas *c, int w, int h)
{
    c->w = w;
    c->h = h;
    c->px = calloc((size_t)w * (size_t)h * 4, sizeof(float));
    return c->px ? 0 : -1;
}

static uint8_t to8(float v)
{
    v = ur_clampf(v, 0.0f, 1.0f);
    return (uint8_t)(v * 255.0f + 0.5f);
}

/* Fill with a colour at alpha 0 (so mipmaps of alpha-masked textures do not
 * bleed a foreign colour into leaf edges). */
static void canvas_fill(canvas *c, const float col[3], float alpha)
{
    size_t n = (size_t)c->w * (size_t)c->h;
    for (size_t i = 0; i < n; i++) {
        c->px[i * 4 + 0] = col[0];
        c->px[i * 4 + 1] = col[1];
        c->px[i * 4 + 2] = col[2];
        c->px[i * 4 + 3] = alpha;
    }
}

/* Fine per-pixel grain: multiply by 1 +- amount. */
static void grain(canvas *c, uint32_t seed, float amount)
{
    for (int y = 0; y < c->h; y++)
        for (int x = 0; x < c->w; x++) {
            float g = 1.0f + amount * (ur_unit(ur_hash3((uint32_t)x, (uint32_t)y, seed)) * 2.0f - 1.0f);
            float *p = px_at(c, x, y);
            p[0] *= g;
            p[1] *= g;
            p[2] *= g;
        }
}

/* Mix every pixel's colour towards its own luma by k (0 keeps it). */
static void desaturate(canvas *c, float k)
{
    size_t n = (size_t)c->w * (size_t)c->h;
    for (size_t i = 0; i < n; i++) {
        float *p = c->px + i * 4;
        float l = 0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2];
        for (int j = 0; j < 3; j++)
            p[j] += (l - p[j]) * k;
    }
}

/* ------------------------------------------------------------ textures */

/* Moss: a fine mat of shoots (two scales of cellular domes), near-black gaps,
 * green to yellow and brown patches, grey pebbles with shadows and a few pale
 * dry stalks. */
static void pebble(canvas *c, float cx, float cy, float rad, float elong, float ang, const float col[3])
{
    float cs = ur_cosf(ang), sn = ur_sinf(ang);
    int m = (int)(rad * elong) + 4;
    for (int y = (int)cy - m; y <= (int)cy + m; y++)
        for (int x = (int)cx - m; x <= (int)cx + m; x++) {
            if (x < 0 || y < 0 || x >= c->w || y >= c->h) continue;
            float qx = (float)x + 0.5f - cx, qy = (float)y + 0.5f - cy;
            float u = (qx * cs + qy * sn) / (rad * elong), v = (-qx * sn + qy * cs) / rad;
            float r = ur_sqrtf(u * u + v * v);
            float *p = px_at(c, x, y);
            /* contact shadow, offset down-right */
            float su = ((qx - 1.5f) * cs + (qy - 1.5f) * sn) / (rad * elong),
                  sv = (-(qx - 1.5f) * sn + (qy - 1.5f) * cs) / rad;
            if (su * su + sv * sv < 1.25f) shade(p, 1.0f, 0.45f);
            float k = ur_clampf((1.0f - r) * rad + 0.5f, 0.0f, 1.0f);
            if (k <= 0.0f) continue;
            /* lit from the top left, darker rim */
            float lit = 1.0f + 0.25f * ur_clampf(-(qx + qy) / (rad * 1.4f), -1.0f, 1.0f);
            float rim = 1.0f - 0.35f * r * r;
            float cc[3];
            for (int i = 0; i < 3; i++) cc[i] = ur_clampf(col[i] * lit * rim, 0.0f, 1.0f);
            blend(p, cc, k);
        }
}

static void gen_moss(canvas *c)
{
    const uint32_t seed = 0x6d6f7373u;
    const float gap[3] = {0.03f, 0.05f, 0.015f}, deep[3] = {0.12f, 0.20f, 0.04f}, mid[3] = {0.30f, 0.44f, 0.08f},
                bright[3] = {0.55f, 0.66f, 0.16f}, yellow[3] = {0.58f, 0.52f, 0.15f}, brown[3] = {0.36f, 0.28f, 0.11f};
    for (int y = 0; y < c->h; y++)
        for (int x = 0; x < c->w; x++) {
            float u = ((float)x + 0.5f) / (float)c->w, v = ((float)y + 0.5f) / (float)c->h;
            float patch = 0.5f + 0.5f * fbm(u, v, 3, 4, seed);                 /* large light/dark areas */
            float yel = ur_smoothstep(0.52f, 0.75f, 0.5f + 0.5f * fbm(u, v, 5, 3, seed + 5u));
            float brn = ur_smoothstep(0.6f, 0.8f, 0.5f + 0.5f * fbm(u, v, 6, 3, seed + 6u));
            float f1, f2, g1, g2, h1, h2;
            uint32_t id, id2, id3;
            /* domain-warped cells so the clumps do not read as a honeycomb */
            float wu = u + 0.012f * fbm(u, v, 16, 2, seed + 31u), wv = v + 0.012f * fbm(u, v, 16, 2, seed + 37u);
            worley(wu, wv, 40, 40, seed + 11u, &f1, &f2, &id);                 /* clumps ~1.5 cm */
            worley(wu, wv, 67, 67, seed + 13u, &h1, &h2, &id3);                /* smaller clumps */
            worley(u, v, 150, 150, seed + 23u, &g1, &g2, &id2);                /* shoots ~4 mm */
            float sel = ur_unit(ur_hash3(id, 9u, seed)) < 0.5f ? 1.0f : 0.0f;
            float d1 = ur_mixf(f1, h1, sel), d2 = ur_mixf(f2, h2, sel);
            float dome = 1.0f - ur_clampf(d1 * 1.05f, 0.0f, 1.0f);
            dome = dome * dome * (3.0f - 2.0f * dome);
            float seam = 0.45f + 0.55f * ur_smoothstep(0.0f, 0.25f, d2 - d1);
            float tip = 1.0f - ur_clampf(g1 * 1.3f, 0.0f, 1.0f);
            float tipseam = ur_smoothstep(0.0f, 0.25f, g2 - g1);
            float col[3];
            lerp3(col, mid, bright, ur_clampf(0.25f + 0.9f * tip * tipseam + 0.3f * (ur_unit(id2) - 0.5f), 0.0f, 1.0f));
            lerp3(col, col, yellow, yel * 0.7f * ur_unit(ur_hash3(id, 5u, seed)));
            lerp3(col, col, brown, brn * 0.8f);
            float lum = (0.25f + 0.75f * dome) * (0.35f + 0.65f * seam) * (0.55f + 0.6f * patch);
            float *p = px_at(c, x, y);
            float base[3];
            lerp3(base, gap, deep, ur_clampf(lum * 1.6f, 0.0f, 1.0f));
            for (int i = 0; i < 3; i++) p[i] = ur_mixf(base[i], col[i], ur_clampf(lum, 0.0f, 1.0f));
            p[3] = 1.0f;
        }
    ur_rng r = {seed};
    /* pale dry stalks and rootlets, curving */
    const float dry[3] = {0.70f, 0.68f, 0.56f}, dry2[3] = {0.50f, 0.46f, 0.34f};
    for (int i = 0; i < 9; i++) {
        float x = ur_rng_range(&r, 0, (float)c->w), y = ur_rng_range(&r, 0, (float)c->h);
        float ang = ur_rng_range(&r, 0.0f, 2.0f * UR_PI), turn = ur_rng_range(&r, -0.12f, 0.12f);
        int n = 8 + (int)(ur_rng_float(&r) * 14.0f);
        for (int k = 0; k < n; k++) {
            float nx = x + 8.0f * ur_cosf(ang), ny = y + 8.0f * ur_sinf(ang);
            segment(c, x + 1.0f, y + 1.0f, nx + 1.0f, ny + 1.0f, 0.9f, 0.9f, dry, dry2, 1, 0.35f);
            segment(c, x, y, nx, ny, 0.6f, 0.6f, dry, dry2, 0, 0.0f);
            x = nx;
            y = ny;
            ang += turn + ur_rng_range(&r, -0.15f, 0.15f);
        }
    }
    /* grey pebbles and pale bits */
    const float peb[3] = {0.50f, 0.53f, 0.55f}, peb2[3] = {0.66f, 0.67f, 0.66f}, pale[3] = {0.78f, 0.77f, 0.68f};
    for (int i = 0; i < 60; i++) {
        float col[3];
        lerp3(col, peb, peb2, ur_rng_float(&r));
        /* one draw per statement: the order in which a call's arguments are
         * evaluated is unspecified (gcc and clang differ) */
        float px = ur_rng_range(&r, 0, (float)c->w);
        float py = ur_rng_range(&r, 0, (float)c->h);
        float pr = ur_rng_range(&r, 2.5f, 6.5f);
        float pe = ur_rng_range(&r, 1.0f, 1.6f);
        float pa = ur_rng_range(&r, 0.0f, UR_PI);
        pebble(c, px, py, pr, pe, pa, col);
    }
    for (int i = 0; i < 120; i++) {
        float cx = ur_rng_range(&r, 0, (float)c->w), cy = ur_rng_range(&r, 0, (float)c->h);
        float rad = ur_rng_range(&r, 0.9f, 2.0f), ang = ur_rng_range(&r, 0.0f, 2.0f * UR_PI);
        leaf(c, cx, cy, rad * 1.8f, rad, ur_cosf(ang), ur_sinf(ang), pale, 0.3f);
    }
    grain(c, seed + 99u, 0.10f);
    /* the shade of moss under a canopy: muted, olive rather than lime (next
     * to the reference's ground, the full-saturation greens read as lurid) */
    desaturate(c, 0.3f);
}

/* Needle-covered soil: dark humus, then layers of pine needles, old dark
 * ones first and fresh tan ones on top, each casting a soft shadow. */
static void gen_soil(canvas *c)
{
    const uint32_t seed = 0x736f696cu;
    const float humus[3] = {0.16f, 0.11f, 0.07f}, humus2[3] = {0.28f, 0.20f, 0.12f};
    for (int y = 0; y < c->h; y++)
        for (int x = 0; x < c->w; x++) {
            float u = ((float)x + 0.5f) / (float)c->w, v = ((float)y + 0.5f) / (float)c->h;
            float n = 0.5f + 0.5f * fbm(u, v, 8, 5, seed);
            float f1, f2;
            worley(u, v, 64, 64, seed + 3u, &f1, &f2, NULL);
            float crumb = 1.0f - ur_clampf(f1 * 1.5f, 0.0f, 1.0f);
            float *p = px_at(c, x, y);
            for (int i = 0; i < 3; i++) p[i] = ur_mixf(humus[i], humus2[i], ur_clampf(n * 0.8f + crumb * 0.35f, 0.0f, 1.0f));
            p[3] = 1.0f;
        }
    ur_rng r = {seed};
    const float old_a[3] = {0.30f, 0.20f, 0.11f}, old_b[3] = {0.40f, 0.28f, 0.15f};
    const float fresh_a[3] = {0.62f, 0.42f, 0.21f}, fresh_b[3] = {0.78f, 0.58f, 0.32f};
    const float green_a[3] = {0.42f, 0.42f, 0.18f};
    const int layers = 4, per_layer = 900;
    for (int l = 0; l < layers; l++) {
        float age = (float)(layers - 1 - l) / (float)(layers - 1); /* 1 = old (bottom) */
        for (int i = 0; i < per_layer; i++) {
            float cx = ur_rng_range(&r, -20.0f, (float)c->w + 20.0f);
            float cy = ur_rng_range(&r, -20.0f, (float)c->h + 20.0f);
            float ang = ur_rng_range(&r, 0.0f, UR_PI);
            float len = ur_rng_range(&r, 16.0f, 34.0f);
            float hw = ur_rng_range(&r, 0.6f, 1.05f);
            float dx = 0.5f * len * ur_cosf(ang), dy = 0.5f * len * ur_sinf(ang);
            float t = ur_rng_float(&r), ca[3], cb[3], tmp[3];
            lerp3(tmp, fresh_a, fresh_b, t);
            lerp3(ca, tmp, old_a, age * ur_rng_range(&r, 0.6f, 1.0f));
            if (ur_rng_float(&r) < 0.08f) lerp3(ca, ca, green_a, 0.6f);
            lerp3(cb, ca, old_b, 0.35f);
            segment(c, cx - dx + 1.2f, cy - dy + 1.2f, cx + dx + 1.2f, cy + dy + 1.2f, hw, hw * 0.7f,
                    ca, cb, 1, 0.35f);
            segment(c, cx - dx, cy - dy, cx + dx, cy + dy, hw, hw * 0.6f, ca, cb, 0, 0.0f);
        }
    }
    /* a few small twigs and cone scales */
    const float twig[3] = {0.30f, 0.22f, 0.15f}, twig2[3] = {0.42f, 0.32f, 0.22f};
    for (int i = 0; i < 6; i++) {
        float cx = ur_rng_range(&r, 0, (float)c->w), cy = ur_rng_range(&r, 0, (float)c->h);
        float ang = ur_rng_range(&r, 0.0f, UR_PI), len = ur_rng_range(&r, 40.0f, 90.0f);
        float dx = 0.5f * len * ur_cosf(ang), dy = 0.5f * len * ur_sinf(ang);
        segment(c, cx - dx + 1.5f, cy - dy + 1.5f, cx + dx + 1.5f, cy + dy + 1.5f, 2.0f, 1.4f, twig, twig2, 1, 0.4f);
        segment(c, cx - dx, cy - dy, cx + dx, cy + dy, 1.8f, 1.1f, twig, twig2, 0, 0.0f);
    }
    grain(c, seed + 99u, 0.07f);
}

/* Rock: grey granite-like stone, mottled, with cracks, dark weathering and
 * pale lichen crusts. */
static void gen_rock(canvas *c)
{
    const uint32_t seed = 0x726f636bu;
    const float stone[3] = {0.44f, 0.45f, 0.46f}, stone2[3] = {0.60f, 0.61f, 0.61f},
                weather[3] = {0.24f, 0.25f, 0.24f}, lichen[3] = {0.74f, 0.76f, 0.68f},
                moss[3] = {0.28f, 0.36f, 0.10f};
    for (int y = 0; y < c->h; y++)
        for (int x = 0; x < c->w; x++) {
            float u = ((float)x + 0.5f) / (float)c->w, v = ((float)y + 0.5f) / (float)c->h;
            float n = 0.5f + 0.5f * fbm(u, v, 5, 6, seed);
            float w = 0.5f + 0.5f * fbm(u, v, 3, 4, seed + 1u);
            float f1, f2;
            worley(u + 0.05f * fbm(u, v, 6, 3, seed + 7u), v + 0.05f * fbm(u, v, 6, 3, seed + 8u), 4, 4, seed + 2u,
                   &f1, &f2, NULL);
            float crack = 1.0f - ur_smoothstep(0.0f, 0.03f, f2 - f1);
            float spk = 0.5f + 0.5f * fbm(u, v, 64, 2, seed + 3u);
            float lich = ur_smoothstep(0.64f, 0.70f, spk) * ur_smoothstep(0.45f, 0.6f, 0.5f + 0.5f * fbm(u, v, 6, 3, seed + 5u));
            float mossy = ur_smoothstep(0.64f, 0.78f, 0.5f + 0.5f * fbm(u, v, 5, 4, seed + 4u));
            float col[3];
            lerp3(col, stone, stone2, n);
            lerp3(col, col, weather, ur_smoothstep(0.4f, 0.85f, w) * 0.6f);
            lerp3(col, col, lichen, lich * 0.85f);
            lerp3(col, col, moss, mossy * 0.75f);
            float *p = px_at(c, x, y);
            for (int i = 0; i < 3; i++) p[i] = col[i] * (1.0f - 0.5f * crack);
            p[3] = 1.0f;
        }
    grain(c, seed + 99u, 0.14f);
}

/* Bark (u around the trunk, v up): vertically elongated plates separated by
 * deep furrows, grey-brown with pale flakes and lichen specks. */
static void gen_bark(canvas *c)
{
    const uint32_t seed = 0x6261726bu;
    const float plate[3] = {0.46f, 0.44f, 0.42f}, plate2[3] = {0.68f, 0.66f, 0.63f},
                furrow[3] = {0.10f, 0.09f, 0.085f}, flake[3] = {0.88f, 0.87f, 0.84f},
                brown[3] = {0.36f, 0.29f, 0.23f};
    for (int y = 0; y < c->h; y++)
        for (int x = 0; x < c->w; x++) {
            float u = ((float)x + 0.5f) / (float)c->w, v = ((float)y + 0.5f) / (float)c->h;
            float wob = 0.04f * fbm(u, v, 4, 3, seed + 9u);
            float f1, f2;
            uint32_t id;
            worley(u + wob, v, 12, 4, seed, &f1, &f2, &id);
            float edge = ur_smoothstep(0.01f, 0.10f, f2 - f1);
            float n = 0.5f + 0.5f * fbm(u, v, 16, 4, seed + 1u);
            float fl = ur_smoothstep(0.56f, 0.64f, 0.5f + 0.5f * fbm(u, v, 24, 3, seed + 2u));
            float col[3];
            lerp3(col, plate, plate2, ur_clampf(0.6f * n + 0.5f * ur_unit(id) - 0.1f, 0.0f, 1.0f));
            lerp3(col, col, brown, 0.35f * ur_unit(ur_hash3(id, 3u, seed)));
            lerp3(col, col, flake, fl * 0.75f);
            /* plates are lit on their upper part (rounded) */
            float lit = 0.75f + 0.25f * ur_clampf(1.0f - f1, 0.0f, 1.0f);
            float *p = px_at(c, x, y);
            for (int i = 0; i < 3; i++) p[i] = ur_mixf(furrow[i], col[i] * lit, edge);
            p[3] = 1.0f;
        }
    grain(c, seed + 99u, 0.12f);
}

/* Berry-bush leaves (bilberry/lingonberry-like): small oval leaves scattered
 * densely on transparency, mostly green, some yellowing and red-brown. */
static void gen_leaf_bush(canvas *c)
{
    const uint32_t seed = 0x6c656166u;
    const float bg[3] = {0.28f, 0.36f, 0.10f};
    canvas_fill(c, bg, 0.0f);
    ur_rng r = {seed};
    const float g0[3] = {0.24f, 0.34f, 0.08f}, g1[3] = {0.46f, 0.50f, 0.14f},
                yel[3] = {0.64f, 0.56f, 0.16f}, red[3] = {0.56f, 0.22f, 0.10f},
                brown[3] = {0.42f, 0.28f, 0.10f};
    const int cells = 22;
    float cs = (float)c->w / (float)cells;
    for (int pass = 0; pass < 2; pass++)
        for (int j = 0; j < cells; j++)
            for (int i = 0; i < cells; i++) {
                if (pass == 1 && ur_rng_float(&r) < 0.25f) continue;
                float cx = ((float)i + ur_rng_float(&r)) * cs, cy = ((float)j + ur_rng_float(&r)) * cs;
                float ang = ur_rng_range(&r, 0.0f, 2.0f * UR_PI);
                float a = ur_rng_range(&r, 9.0f, 13.5f), b = a * ur_rng_range(&r, 0.45f, 0.6f);
                float t = ur_rng_float(&r), col[3];
                lerp3(col, g0, g1, ur_rng_float(&r));
                if (t < 0.12f) lerp3(col, col, red, ur_rng_range(&r, 0.5f, 0.9f));
                else if (t < 0.32f) lerp3(col, col, yel, ur_rng_range(&r, 0.4f, 0.8f));
                else if (t < 0.42f) lerp3(col, col, brown, 0.7f);
                leaf(c, cx, cy, a, b, ur_cosf(ang), ur_sinf(ang), col, 0.35f);
            }
}

/* A shrub sprig (for vertical cross quads): stems fanning up from the bottom
 * centre, with small leaves; alpha mask. u across, v = 0 at the bottom
 * (the canvas is drawn top row first, so the base is the last row). */
static void gen_leaf_shrub(canvas *c)
{
    const uint32_t seed = 0x73687262u;
    const float bg[3] = {0.33f, 0.22f, 0.18f};
    canvas_fill(c, bg, 0.0f);
    ur_rng r = {seed};
    const float stem_a[3] = {0.30f, 0.17f, 0.16f}, stem_b[3] = {0.45f, 0.27f, 0.22f};
    const float l0[3] = {0.30f, 0.36f, 0.10f}, l1[3] = {0.50f, 0.46f, 0.15f},
                red[3] = {0.52f, 0.20f, 0.14f}, brown[3] = {0.45f, 0.30f, 0.15f};
    float W = (float)c->w, H = (float)c->h;
    const int stems = 13;
    for (int s = 0; s < stems; s++) {
        float bx = W * 0.5f + ur_rng_range(&r, -18.0f, 18.0f), by = H - 2.0f;
        float lean = ((float)s + 0.5f) / (float)stems * 2.0f - 1.0f;  /* -1 .. 1 */
        lean = lean * 0.95f + ur_rng_range(&r, -0.08f, 0.08f);
        float len = H * ur_rng_range(&r, 0.55f, 0.95f) * (1.0f - 0.25f * lean * lean);
        float ang = lean * 1.0f;            /* radians from vertical */
        float bend = ur_rng_range(&r, -0.5f, 0.5f) + lean * 0.35f;
        const int seg = 14;
        float x = bx, y = by;
        for (int k = 0; k < seg; k++) {
            float t0 = (float)k / (float)seg, t1 = (float)(k + 1) / (float)seg;
            float a = ang + bend * t1;
            float nx = x + len / (float)seg * ur_sinf(a), ny = y - len / (float)seg * ur_cosf(a);
            float hw0 = ur_mixf(3.2f, 0.8f, t0), hw1 = ur_mixf(3.2f, 0.8f, t1);
            segment(c, x, y, nx, ny, hw0, hw1, stem_a, stem_b, 0, 0.0f);
            /* leaves along the upper part, alternating sides */
            if (t0 > 0.25f) {
                for (int q = 0; q < 2; q++) {
                    if (ur_rng_float(&r) < 0.25f) continue;
                    float side = (k + q) % 2 ? 1.0f : -1.0f;
                    float la = a + side * ur_rng_range(&r, 0.5f, 1.1f);
                    float ll = ur_rng_range(&r, 8.0f, 13.0f) * (1.1f - 0.4f * t0);
                    float lx = x + (nx - x) * 0.5f * (float)q + ll * ur_sinf(la);
                    float ly = y + (ny - y) * 0.5f * (float)q - ll * ur_cosf(la);
                    float col[3], t = ur_rng_float(&r);
                    lerp3(col, l0, l1, ur_rng_float(&r));
                    if (t < 0.35f) lerp3(col, col, red, ur_rng_range(&r, 0.4f, 0.9f));
                    else if (t < 0.5f) lerp3(col, col, brown, 0.6f);
                    leaf(c, lx, ly, ll, ll * 0.42f, ur_sinf(la), -ur_cosf(la), col, 0.0f);
                }
            }
            x = nx;
            y = ny;
        }
    }
}

int ur_texgen(const char *name, int *width, int *height, uint8_t **rgba)
{
    *rgba = NULL;
    int idx = -1;
    for (int i = 0; i < UR_TEXGEN_COUNT; i++)
        if (name && !strcmp(name, names[i])) idx = i;
    if (idx < 0) return -1;
    canvas c;
    if (canvas_init(&c, TEX_SIZE, TEX_SIZE)) return -1;
    switch (idx) {
    case 0: gen_moss(&c); break;
    case 1: gen_soil(&c); break;
    case 2: gen_rock(&c); break;
    case 3: gen_bark(&c); break;
    case 4: gen_leaf_bush(&c); break;
    default: gen_leaf_shrub(&c); break;
    }
    size_t n = (size_t)c.w * (size_t)c.h;
    uint8_t *out = malloc(n * 4);
    if (!out) {
        free(c.px);
        return -1;
    }
    for (size_t i = 0; i < n * 4; i++) out[i] = to8(c.px[i]);
    free(c.px);
    *width = c.w;
    *height = c.h;
    *rgba = out;
    return 0;
}
