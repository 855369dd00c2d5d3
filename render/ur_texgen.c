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

/* The texture's grade: every pixel's colour mixed towards its own luma by
 * `desat` (0 keeps it), then multiplied by `gain` (clamped when rounded).
 * The renderer's light, height darkening and ambient occlusion take
 * about 40 % off the ground, so the albedos are kept bright. */
static void grade(canvas *c, float desat, float gain)
{
    size_t n = (size_t)c->w * (size_t)c->h;
    for (size_t i = 0; i < n; i++) {
        float *p = c->px + i * 4;
        float l = 0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2];
        for (int j = 0; j < 3; j++)
            p[j] = (p[j] + (l - p[j]) * desat) * gain;
    }
}

/* ------------------------------------------------------------ textures */

/* Value noise with separate tiling periods along u and v (lattice cells per
 * texture), for stretched patterns (bark furrows). Roughly [-1, 1]. */
static float vnoise2(float x, float y, uint32_t seed, int px, int py)
{
    float fx = ur_floorf(x), fy = ur_floorf(y);
    int ix = (int)fx, iy = (int)fy;
    float tx = quintic(x - fx), ty = quintic(y - fy);
    int x0 = ((ix % px) + px) % px, x1 = ((ix + 1) % px + px) % px;
    int y0 = ((iy % py) + py) % py, y1 = ((iy + 1) % py + py) % py;
    float a = ur_unit(ur_hash3((uint32_t)x0, (uint32_t)y0, seed));
    float b = ur_unit(ur_hash3((uint32_t)x1, (uint32_t)y0, seed));
    float c = ur_unit(ur_hash3((uint32_t)x0, (uint32_t)y1, seed));
    float d = ur_unit(ur_hash3((uint32_t)x1, (uint32_t)y1, seed));
    return ur_mixf(ur_mixf(a, b, tx), ur_mixf(c, d, tx), ty) * 2.0f - 1.0f;
}

/* fbm of vnoise2: base periods fu x fv, doubled per octave. */
static float fbm2(float u, float v, int fu, int fv, int octaves, uint32_t seed)
{
    float sum = 0.0f, amp = 0.5f, norm = 0.0f;
    for (int o = 0; o < octaves; o++) {
        sum += amp * vnoise2(u * (float)fu, v * (float)fv, seed + (uint32_t)o * 7919u, fu, fv);
        norm += amp;
        amp *= 0.5f;
        fu *= 2;
        fv *= 2;
    }
    return sum / norm;
}

/* A small flat stone: an ellipse lit from the top left with a darker rim
 * and a contact shadow down-right. */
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
            float su = ((qx - 1.2f) * cs + (qy - 1.2f) * sn) / (rad * elong),
                  sv = (-(qx - 1.2f) * sn + (qy - 1.2f) * cs) / rad;
            if (su * su + sv * sv < 1.2f) shade(p, 1.0f, 0.4f);
            float k = ur_clampf((1.0f - r) * rad + 0.5f, 0.0f, 1.0f);
            if (k <= 0.0f) continue;
            float lit = 1.0f + 0.2f * ur_clampf(-(qx + qy) / (rad * 1.4f), -1.0f, 1.0f);
            float rim = 1.0f - 0.3f * r * r;
            float cc[3];
            for (int i = 0; i < 3; i++) cc[i] = ur_clampf(col[i] * lit * rim, 0.0f, 1.0f);
            blend(p, cc, k);
        }
}

/* A thin curving line (pale rootlet, dry stalk) from (x, y) in n steps. */
static void strand(canvas *c, ur_rng *r, float x, float y, int n, float step, float hw, const float ca[3],
                   const float cb[3], float shadow)
{
    float ang = ur_rng_range(r, 0.0f, 2.0f * UR_PI), turn = ur_rng_range(r, -0.15f, 0.15f);
    for (int k = 0; k < n; k++) {
        float nx = x + step * ur_cosf(ang), ny = y + step * ur_sinf(ang);
        if (shadow > 0.0f) segment(c, x + 1.0f, y + 1.0f, nx + 1.0f, ny + 1.0f, hw + 0.3f, hw + 0.3f, ca, cb, 1, shadow);
        segment(c, x, y, nx, ny, hw, hw, ca, cb, 0, 0.0f);
        x = nx;
        y = ny;
        ang += turn + ur_rng_range(r, -0.25f, 0.25f);
    }
}

/* Moss: a mat of small shoots (cellular noise, about 5 mm) with bright tips
 * and near-black gaps, grouped in domed clumps (about 2 cm) of green,
 * olive or yellow moss; large light and dark patches and dry brown areas
 * (several scales of variation); many pale flat pebbles and rootlets
 * (the reference's speckle). */
static void gen_moss(canvas *c)
{
    const uint32_t seed = 0x6d6f7373u;
    const float gap[3] = {0.045f, 0.045f, 0.02f};
    const float green[3] = {0.33f, 0.50f, 0.15f}, olive[3] = {0.435f, 0.465f, 0.175f}, yellow[3] = {0.54f, 0.52f, 0.22f},
                brown[3] = {0.36f, 0.28f, 0.14f}, deep[3] = {0.16f, 0.18f, 0.07f};
    for (int y = 0; y < c->h; y++)
        for (int x = 0; x < c->w; x++) {
            float u = ((float)x + 0.5f) / (float)c->w, v = ((float)y + 0.5f) / (float)c->h;
            /* light / dark areas and dry patches within one repeat (0.6 m);
             * larger ones come from the shader, which does not repeat */
            float patch = 0.5f + 0.5f * fbm(u, v, 4, 3, seed);
            float dry = ur_smoothstep(0.62f, 0.8f, 0.5f + 0.5f * fbm(u, v, 6, 3, seed + 6u));
            float wu = u + 0.022f * fbm(u, v, 12, 3, seed + 31u), wv = v + 0.022f * fbm(u, v, 12, 3, seed + 37u);
            float f1, f2, g1, g2;
            uint32_t id, id2;
            worley(wu, wv, 28, 28, seed + 11u, &f1, &f2, &id);              /* clumps, about 2 cm */
            worley(u, v, 110, 110, seed + 23u, &g1, &g2, &id2);             /* shoots, about 6 mm */
            float dome = 1.0f - ur_clampf(f1 * 0.95f, 0.0f, 1.0f);
            dome = dome * dome * (3.0f - 2.0f * dome);
            float seam = 0.35f + 0.65f * ur_smoothstep(0.0f, 0.14f, f2 - f1);
            float tip = 1.0f - ur_clampf(g1 * 1.25f, 0.0f, 1.0f);
            float tipseam = ur_smoothstep(0.0f, 0.22f, g2 - g1);
            /* the clump's moss: green, olive or yellow */
            float hsel = ur_unit(ur_hash3(id, 9u, seed));
            float col[3];
            if (hsel < 0.33f) lerp3(col, green, olive, hsel / 0.33f * 0.6f);
            else if (hsel < 0.8f) lerp3(col, olive, yellow, (hsel - 0.33f) / 0.47f);
            else lerp3(col, yellow, green, (hsel - 0.8f) / 0.2f * 0.5f);
            lerp3(col, col, brown, dry * (0.5f + 0.5f * ur_unit(ur_hash3(id, 5u, seed))));
            /* shoot tips bright, their gaps dark; clumps domed, seams dark */
            float lum = (0.30f + 0.85f * tip * (0.55f + 0.45f * tipseam)) * (0.45f + 0.55f * dome) * (0.35f + 0.65f * seam);
            lum *= 0.72f + 0.56f * patch;
            lum *= 0.85f + 0.3f * ur_unit(id2);
            float *p = px_at(c, x, y);
            float base[3];
            lerp3(base, gap, deep, ur_clampf(lum * 1.4f, 0.0f, 1.0f));
            float k = ur_clampf(lum, 0.0f, 1.3f);
            for (int i = 0; i < 3; i++) p[i] = k <= 1.0f ? ur_mixf(base[i], col[i], k) : col[i] * (1.0f + (k - 1.0f) * 0.8f);
            p[3] = 1.0f;
        }
    ur_rng r = {seed};
    /* pale rootlets and dry stalks */
    const float root[3] = {0.78f, 0.77f, 0.70f}, root2[3] = {0.60f, 0.58f, 0.50f};
    for (int i = 0; i < 22; i++) {
        float x = ur_rng_range(&r, 0, (float)c->w), y = ur_rng_range(&r, 0, (float)c->h);
        int n = 6 + (int)(ur_rng_float(&r) * 16.0f);
        strand(c, &r, x, y, n, 6.0f, 0.55f, root, root2, 0.3f);
    }
    /* pale flat pebbles, blue-grey to white, and crumbs */
    const float peb[3] = {0.48f, 0.51f, 0.55f}, peb2[3] = {0.66f, 0.68f, 0.70f};
    for (int i = 0; i < 420; i++) {
        float col[3];
        lerp3(col, peb, peb2, ur_rng_float(&r));
        /* one draw per statement: the order in which a call's arguments are
         * evaluated is unspecified (gcc and clang differ) */
        float px = ur_rng_range(&r, 0, (float)c->w);
        float py = ur_rng_range(&r, 0, (float)c->h);
        float pr = ur_rng_range(&r, 1.8f, 5.0f);
        float pe = ur_rng_range(&r, 1.0f, 1.8f);
        float pa = ur_rng_range(&r, 0.0f, UR_PI);
        pebble(c, px, py, pr, pe, pa, col);
    }
    grain(c, seed + 99u, 0.12f);
    grade(c, 0.2f, 1.62f);
}

/* Needle litter: dark humus under layers of pine needles, old grey-brown
 * ones first, fresh tan and yellow-brown ones on top, each with a soft
 * shadow; a few twigs and moss crumbs. */
static void gen_soil(canvas *c)
{
    const uint32_t seed = 0x736f696cu;
    const float humus[3] = {0.13f, 0.10f, 0.06f}, humus2[3] = {0.26f, 0.20f, 0.12f};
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
    const float old_a[3] = {0.36f, 0.30f, 0.20f}, old_b[3] = {0.46f, 0.38f, 0.26f};
    const float fresh_a[3] = {0.66f, 0.50f, 0.26f}, fresh_b[3] = {0.80f, 0.66f, 0.38f};
    const float green_a[3] = {0.46f, 0.46f, 0.20f};
    const int layers = 4, per_layer = 1000;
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
    /* a few small twigs */
    const float twig[3] = {0.30f, 0.22f, 0.15f}, twig2[3] = {0.42f, 0.32f, 0.22f};
    for (int i = 0; i < 6; i++) {
        float cx = ur_rng_range(&r, 0, (float)c->w), cy = ur_rng_range(&r, 0, (float)c->h);
        float ang = ur_rng_range(&r, 0.0f, UR_PI), len = ur_rng_range(&r, 40.0f, 90.0f);
        float dx = 0.5f * len * ur_cosf(ang), dy = 0.5f * len * ur_sinf(ang);
        segment(c, cx - dx + 1.5f, cy - dy + 1.5f, cx + dx + 1.5f, cy + dy + 1.5f, 2.0f, 1.4f, twig, twig2, 1, 0.4f);
        segment(c, cx - dx, cy - dy, cx + dx, cy + dy, 1.8f, 1.1f, twig, twig2, 0, 0.0f);
    }
    grain(c, seed + 99u, 0.08f);
    grade(c, 0.2f, 1.6f);
}

/* Rock: pale grey stone, softly mottled at two scales, with dark cracks and
 * weathering streaks, pale and yellow-grey lichen rosettes and moss in the
 * hollows. */
static void gen_rock(canvas *c)
{
    const uint32_t seed = 0x726f636bu;
    const float stone[3] = {0.46f, 0.47f, 0.47f}, stone2[3] = {0.66f, 0.67f, 0.66f},
                weather[3] = {0.30f, 0.31f, 0.30f}, lichen[3] = {0.78f, 0.80f, 0.74f},
                lichen2[3] = {0.64f, 0.64f, 0.46f}, moss[3] = {0.34f, 0.38f, 0.16f};
    for (int y = 0; y < c->h; y++)
        for (int x = 0; x < c->w; x++) {
            float u = ((float)x + 0.5f) / (float)c->w, v = ((float)y + 0.5f) / (float)c->h;
            float n = 0.5f + 0.5f * fbm(u, v, 4, 6, seed);
            float w = 0.5f + 0.5f * fbm2(u, v, 6, 2, 4, seed + 1u);     /* streaks down the face */
            float f1, f2;
            worley(u + 0.05f * fbm(u, v, 6, 3, seed + 7u), v + 0.05f * fbm(u, v, 6, 3, seed + 8u), 4, 4, seed + 2u,
                   &f1, &f2, NULL);
            float crack = (1.0f - ur_smoothstep(0.0f, 0.04f, f2 - f1)) * (0.4f + 0.6f * ur_smoothstep(0.3f, 0.7f, n));
            float lmask = ur_smoothstep(0.42f, 0.6f, 0.5f + 0.5f * fbm(u, v, 5, 3, seed + 5u));
            float spk = 0.5f + 0.5f * fbm(u, v, 40, 3, seed + 3u);
            float rosette = ur_smoothstep(0.58f, 0.66f, spk) * lmask;
            float lsel = 0.5f + 0.5f * fbm(u, v, 7, 2, seed + 6u);
            float mossy = ur_smoothstep(0.62f, 0.80f, 0.5f + 0.5f * fbm(u, v, 4, 4, seed + 4u));
            float col[3], lc[3];
            lerp3(col, stone, stone2, n);
            lerp3(col, col, weather, ur_smoothstep(0.45f, 0.9f, w) * 0.55f);
            lerp3(lc, lichen, lichen2, lsel);
            lerp3(col, col, lc, rosette * 0.8f);
            lerp3(col, col, moss, mossy * 0.7f);
            float *p = px_at(c, x, y);
            for (int i = 0; i < 3; i++) p[i] = col[i] * (1.0f - 0.45f * crack);
            p[3] = 1.0f;
        }
    grain(c, seed + 99u, 0.12f);
}

/* Bark (u around the trunk, v up): rough, vertically furrowed. A ridged
 * noise stretched along v makes long ridges and deep furrows that wander
 * and merge; the ridges are pale grey, broken across into short plates by
 * a second noise; grey-brown in the furrows' walls, near black at their
 * bottom; lichen-pale flecks. No outlines: every edge is a gradient. */
static void gen_bark(canvas *c)
{
    const uint32_t seed = 0x6261726bu;
    const float ridge_c[3] = {0.41f, 0.39f, 0.36f}, ridge2[3] = {0.58f, 0.56f, 0.52f},
                wall[3] = {0.26f, 0.22f, 0.19f}, furrow[3] = {0.09f, 0.08f, 0.07f},
                fleck[3] = {0.86f, 0.86f, 0.82f}, algae[3] = {0.40f, 0.50f, 0.26f};
    for (int y = 0; y < c->h; y++)
        for (int x = 0; x < c->w; x++) {
            float u = ((float)x + 0.5f) / (float)c->w, v = ((float)y + 0.5f) / (float)c->h;
            float wob = 0.04f * fbm2(u, v, 4, 3, 3, seed + 9u);
            float rn = fbm2(u + wob, v, 18, 4, 4, seed);               /* along u: ~18 furrows */
            float rn2 = fbm2(u + wob, v, 40, 8, 2, seed + 5u);         /* finer, shallower ones */
            float ridge = ur_smoothstep(0.01f, 0.22f, ur_fabsf(rn));    /* 0 in the furrows */
            ridge = ridge * (0.6f + 0.4f * ur_smoothstep(0.0f, 0.2f, ur_fabsf(rn2)));
            float plates = 0.5f + 0.5f * fbm2(u, v, 14, 20, 3, seed + 1u);  /* across-breaks */
            float rough = 0.5f + 0.5f * fbm(u, v, 64, 3, seed + 2u);
            float h = ridge * (0.55f + 0.45f * ur_smoothstep(0.3f, 0.6f, plates)) * (0.8f + 0.4f * rough);
            float fl = ur_smoothstep(0.60f, 0.68f, 0.5f + 0.5f * fbm(u, v, 48, 2, seed + 3u));
            float col[3];
            if (h < 0.35f) lerp3(col, furrow, wall, ur_smoothstep(0.0f, 0.35f, h));
            else lerp3(col, wall, ridge_c, ur_smoothstep(0.35f, 0.75f, h));
            lerp3(col, col, ridge2, ur_smoothstep(0.7f, 1.0f, h) * rough);
            lerp3(col, col, fleck, fl * 0.55f * ur_smoothstep(0.4f, 0.8f, h));
            /* green algae and lichen on the plates, in patches */
            float alg = ur_smoothstep(0.5f, 0.66f, 0.5f + 0.5f * fbm2(u, v, 16, 10, 4, seed + 4u)) *
                        (0.4f + 0.6f * rough);
            lerp3(col, col, algae, alg * 0.6f * ur_smoothstep(0.3f, 0.7f, h));
            float *p = px_at(c, x, y);
            float shadeu = 0.85f + 0.3f * rough;
            for (int i = 0; i < 3; i++) p[i] = col[i] * shadeu;
            p[3] = 1.0f;
        }
    grain(c, seed + 99u, 0.10f);
    grade(c, -0.3f, 1.5f);
}

/* Berry-bush leaves (bilberry/lingonberry-like): small oval leaves scattered
 * densely on transparency: olive and yellow-green, many brown, some red-brown
 * (the reference's carpet reads olive-brown). */
static void gen_leaf_bush(canvas *c)
{
    const uint32_t seed = 0x6c656166u;
    const float bg[3] = {0.30f, 0.30f, 0.13f};
    canvas_fill(c, bg, 0.0f);
    ur_rng r = {seed};
    const float g0[3] = {0.25f, 0.34f, 0.10f}, g1[3] = {0.40f, 0.51f, 0.15f},
                yel[3] = {0.62f, 0.54f, 0.18f}, red[3] = {0.50f, 0.22f, 0.10f},
                brown[3] = {0.40f, 0.28f, 0.12f};
    const int cells = 24;
    float cs = (float)c->w / (float)cells;
    for (int pass = 0; pass < 2; pass++)
        for (int j = 0; j < cells; j++)
            for (int i = 0; i < cells; i++) {
                if (pass == 1 && ur_rng_float(&r) < 0.3f) continue;
                float cx = ((float)i + ur_rng_float(&r)) * cs, cy = ((float)j + ur_rng_float(&r)) * cs;
                float ang = ur_rng_range(&r, 0.0f, 2.0f * UR_PI);
                float a = ur_rng_range(&r, 8.0f, 12.5f), b = a * ur_rng_range(&r, 0.45f, 0.6f);
                float t = ur_rng_float(&r), col[3];
                lerp3(col, g0, g1, ur_rng_float(&r));
                if (t < 0.10f) lerp3(col, col, red, ur_rng_range(&r, 0.5f, 0.9f));
                else if (t < 0.28f) lerp3(col, col, yel, ur_rng_range(&r, 0.4f, 0.8f));
                else if (t < 0.44f) lerp3(col, col, brown, ur_rng_range(&r, 0.5f, 0.85f));
                leaf(c, cx, cy, a, b, ur_cosf(ang), ur_sinf(ang), col, 0.35f);
            }
    grade(c, 0.25f, 1.45f);
}

/* A shrub sprig (for vertical cross quads): many thin twiggy stems fanning
 * up from the bottom centre, branching, red-brown to grey-brown, with a few
 * small leaves; alpha mask. u across, v = 0 at the bottom (the canvas is
 * drawn top row first, so the base is the last row). */
static void gen_leaf_shrub(canvas *c)
{
    const uint32_t seed = 0x73687262u;
    const float bg[3] = {0.33f, 0.24f, 0.18f};
    canvas_fill(c, bg, 0.0f);
    ur_rng r = {seed};
    const float stem_a[3] = {0.28f, 0.17f, 0.15f}, stem_b[3] = {0.46f, 0.32f, 0.26f};
    const float l0[3] = {0.34f, 0.36f, 0.12f}, l1[3] = {0.52f, 0.46f, 0.16f},
                red[3] = {0.50f, 0.22f, 0.14f}, brown[3] = {0.46f, 0.32f, 0.16f};
    float W = (float)c->w, H = (float)c->h;
    const int stems = 17;
    for (int s = 0; s < stems; s++) {
        float bx = W * 0.5f + ur_rng_range(&r, -24.0f, 24.0f), by = H - 2.0f;
        float lean = ((float)s + 0.5f) / (float)stems * 2.0f - 1.0f;  /* -1 .. 1 */
        lean = lean * 0.95f + ur_rng_range(&r, -0.08f, 0.08f);
        float len = H * ur_rng_range(&r, 0.55f, 0.95f) * (1.0f - 0.25f * lean * lean);
        float ang = lean * 1.05f;            /* radians from vertical */
        float bend = ur_rng_range(&r, -0.5f, 0.5f) + lean * 0.35f;
        const int seg = 14;
        float x = bx, y = by;
        for (int k = 0; k < seg; k++) {
            float t0 = (float)k / (float)seg, t1 = (float)(k + 1) / (float)seg;
            float a = ang + bend * t1 + ur_rng_range(&r, -0.12f, 0.12f);
            float nx = x + len / (float)seg * ur_sinf(a), ny = y - len / (float)seg * ur_cosf(a);
            float hw0 = ur_mixf(3.0f, 0.7f, t0), hw1 = ur_mixf(3.0f, 0.7f, t1);
            segment(c, x, y, nx, ny, hw0, hw1, stem_a, stem_b, 0, 0.0f);
            /* side twigs, alternating */
            if (t0 > 0.2f && ur_rng_float(&r) < 0.55f) {
                float side = k % 2 ? 1.0f : -1.0f;
                float ta = a + side * ur_rng_range(&r, 0.5f, 1.0f);
                float tl = ur_rng_range(&r, 14.0f, 34.0f) * (1.1f - 0.5f * t0);
                float tx = x + tl * ur_sinf(ta), ty = y - tl * ur_cosf(ta);
                segment(c, x, y, tx, ty, hw0 * 0.55f, 0.5f, stem_a, stem_b, 0, 0.0f);
                if (ur_rng_float(&r) < 0.5f) {
                    float col[3], t = ur_rng_float(&r);
                    lerp3(col, l0, l1, ur_rng_float(&r));
                    if (t < 0.4f) lerp3(col, col, red, ur_rng_range(&r, 0.4f, 0.9f));
                    else if (t < 0.7f) lerp3(col, col, brown, 0.7f);
                    float ll = ur_rng_range(&r, 6.0f, 10.0f);
                    leaf(c, tx, ty, ll, ll * 0.45f, ur_sinf(ta), -ur_cosf(ta), col, 0.0f);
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
