/* terrain.c - scene-map sampling and the grids (terrain.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmath.h"
#include "rng.h"
#include "terrain.h"

static void axis(int n, float f, ug_map_axis *a)
{
    if (!(f >= 0.0f)) /* also NaN */
        f = 0.0f;
    if (f > (float)(n - 1))
        f = (float)(n - 1);
    int32_t i0 = (int32_t)f;
    a->i0 = i0;
    a->i1 = i0 + 1 < n ? i0 + 1 : n - 1;
    a->w = f - (float)i0;
}

void ug_map_axis_x(const ug_image *map, float extent_x, float x, ug_map_axis *a)
{
    int n = map ? map->width : 1;
    axis(n, x * (float)n / extent_x - 0.5f, a);
}

void ug_map_axis_y(const ug_image *map, float extent_y, float y, ug_map_axis *a)
{
    int n = map ? map->height : 1;
    axis(n, (extent_y - y) * (float)n / extent_y - 0.5f, a); /* top row = far edge */
}

float ug_map_value(const ug_image *map, ug_channel ch, const ug_map_axis *ax, const ug_map_axis *ay)
{
    if (!map || ch <= UG_CH_NONE || ch > UG_CH_ALPHA)
        return 0.0f;
    const size_t c = (size_t)(ch - UG_CH_RED), w = (size_t)map->width;
    const uint8_t *p = map->rgba;
    float t00 = p[((size_t)ay->i0 * w + (size_t)ax->i0) * 4 + c];
    float t01 = p[((size_t)ay->i0 * w + (size_t)ax->i1) * 4 + c];
    float t10 = p[((size_t)ay->i1 * w + (size_t)ax->i0) * 4 + c];
    float t11 = p[((size_t)ay->i1 * w + (size_t)ax->i1) * 4 + c];
    return ug_lerp(ug_lerp(t00, t01, ax->w), ug_lerp(t10, t11, ax->w), ay->w) / 255.0f;
}

float ug_map_sample(const ug_image *map, ug_channel ch, const float extent[2], float x, float y)
{
    ug_map_axis ax, ay;
    ug_map_axis_x(map, extent[0], x, &ax);
    ug_map_axis_y(map, extent[1], y, &ay);
    return ug_map_value(map, ch, &ax, &ay);
}

ug_status ug_map_top_down(const ug_image *map, ug_axes axes, ug_image *out, char *err)
{
    if (out)
        memset(out, 0, sizeof *out);
    if (!map || !out || !map->rgba || map->width < 1 || map->height < 1 || map->width > UG_MAP_MAX_DIM ||
        map->height > UG_MAP_MAX_DIM || (axes != UG_AXES_TOP_DOWN && axes != UG_AXES_ROW_X)) {
        ug_errf(err, "map: no image or unknown axes");
        return UG_ERR_INVALID;
    }
    const size_t w = (size_t)map->width, h = (size_t)map->height;
    uint8_t *px = malloc(w * h * 4);
    if (!px) {
        ug_errf(err, "out of memory for a %zux%zu map", w, h);
        return UG_ERR_NOMEM;
    }
    if (axes == UG_AXES_TOP_DOWN) {
        memcpy(px, map->rgba, w * h * 4);
        out->width = map->width;
        out->height = map->height;
    } else {
        /* out is h wide and w high: out(u, v) = in(column w - 1 - v, row u) */
        for (size_t v = 0; v < w; v++)
            for (size_t u = 0; u < h; u++)
                memcpy(px + (v * h + u) * 4, map->rgba + (u * w + (w - 1 - v)) * 4, 4);
        out->width = map->height;
        out->height = map->width;
    }
    out->rgba = px;
    return UG_OK;
}

/* ug_map_value for a whole grid row (same float operations, so the same bits):
 * out[i] = channel at (xs[i], y) through the precomputed column lookups. */
static void map_row(const ug_terrain *t, ug_channel ch, const ug_map_axis *ay, float *restrict out)
{
    const ug_image *map = t->map;
    if (!map || ch <= UG_CH_NONE || ch > UG_CH_ALPHA) {
        for (int i = 0; i < t->w; i++)
            out[i] = 0.0f;
        return;
    }
    const size_t stride = (size_t)map->width * 4;
    const uint8_t *p0 = map->rgba + (size_t)ay->i0 * stride + (size_t)(ch - UG_CH_RED);
    const uint8_t *p1 = map->rgba + (size_t)ay->i1 * stride + (size_t)(ch - UG_CH_RED);
    const float wy = ay->w;
    for (int i = 0; i < t->w; i++) {
        const ug_map_axis *ax = &t->cols[i];
        size_t a = (size_t)ax->i0 * 4, b = (size_t)ax->i1 * 4;
        float t00 = p0[a], t01 = p0[b], t10 = p1[a], t11 = p1[b];
        out[i] = ug_lerp(ug_lerp(t00, t01, ax->w), ug_lerp(t10, t11, ax->w), wy) / 255.0f;
    }
}

int ug_terrain_init(ug_terrain *t, const ug_recipe *r, const ug_image *map, uint32_t seed)
{
    memset(t, 0, sizeof *t);
    t->r = r;
    t->map = map;
    t->w = r->grid[0];
    t->h = r->grid[1];
    t->ex = r->extent[0];
    t->ey = r->extent[1];
    t->xs = malloc((size_t)t->w * sizeof *t->xs);
    t->cols = malloc((size_t)t->w * sizeof *t->cols);
    if (!t->xs || !t->cols) {
        ug_terrain_free(t);
        return -1;
    }
    for (int i = 0; i < t->w; i++) {
        t->xs[i] = ((float)i + 0.5f) * t->ex / (float)t->w;
        ug_map_axis_x(map, t->ex, t->xs[i], &t->cols[i]);
    }
    ug_octaves_init(&t->detail, &r->detail.noise, ug_subseed(seed, "height.detail"));
    ug_octaves_init(&t->variant, &r->variant.noise, ug_subseed(seed, "variant"));
    ug_octaves_init(&t->leaf, &r->leaf_layer.noise, ug_subseed(seed, "leaf_layer"));
    ug_octaves rocks;
    ug_octaves_init(&rocks, &r->rocks.octaves, 0);
    int ok = ug_noise_plan_init(&t->detail_plan, &t->detail, t->xs, t->w) == 0;
    ok &= ug_noise_plan_init(&t->variant_plan, &t->variant, t->xs, t->w) == 0;
    ok &= ug_noise_plan_init(&t->leaf_plan, &t->leaf, t->xs, t->w) == 0;
    t->rock_count = rocks.count;
    uint32_t mask_seed = ug_subseed(seed, "height.rocks.mask");
    for (int o = 0; o < rocks.count; o++) {
        char name[40];
        snprintf(name, sizeof name, "height.rocks.octave%d", o);
        t->rock_freq[o] = rocks.freq[o];
        t->rock_amp[o] = rocks.amp[o];
        t->rock_seed[o] = ug_subseed(seed, name);
        ug_fbm m = r->rocks.mask;
        m.frequency = m.frequency * rocks.freq[o]; /* the mask lives in rock space */
        ug_octaves_init(&t->mask[o], &m, ug_seed_index(mask_seed, (uint32_t)o));
        ok &= ug_noise_plan_init(&t->mask_plan[o], &t->mask[o], t->xs, t->w) == 0;
        float rest = 0.0f;
        for (int q = t->mask[o].count - 1; q >= 0; q--) {
            t->mask_rest[o][q] = rest;
            rest += t->mask[o].amp[q];
        }
    }
    if (!ok) {
        ug_terrain_free(t);
        return -1;
    }
    t->lat_need = t->detail_plan.lat_need;
    const ug_noise_plan *plans[3] = {&t->variant_plan, &t->leaf_plan, NULL};
    for (int i = 0; plans[i]; i++)
        t->lat_need = plans[i]->lat_need > t->lat_need ? plans[i]->lat_need : t->lat_need;
    for (int o = 0; o < t->rock_count; o++)
        t->lat_need = t->mask_plan[o].lat_need > t->lat_need ? t->mask_plan[o].lat_need : t->lat_need;
    return 0;
}

void ug_terrain_free(ug_terrain *t)
{
    ug_noise_plan_free(&t->detail_plan);
    ug_noise_plan_free(&t->variant_plan);
    ug_noise_plan_free(&t->leaf_plan);
    for (int o = 0; o < UG_FBM_MAX_OCTAVES; o++)
        ug_noise_plan_free(&t->mask_plan[o]);
    free(t->xs);
    free(t->cols);
    t->xs = NULL;
    t->cols = NULL;
}

int ug_terrain_scratch_init(ug_terrain_scratch *s, const ug_terrain *t)
{
    memset(s, 0, sizeof *s);
    s->lat = malloc(2 * (size_t)t->lat_need * sizeof *s->lat);
    s->a = malloc((size_t)t->w * sizeof *s->a);
    s->b = malloc((size_t)t->w * sizeof *s->b);
    s->idx = malloc((size_t)t->w * sizeof *s->idx);
    s->wx = malloc((size_t)t->w * sizeof *s->wx);
    s->wd = malloc((size_t)t->w * sizeof *s->wd);
    int ok = ug_noise_cache_init(&s->detail_cache, &t->detail_plan) == 0;
    ok &= ug_noise_cache_init(&s->variant_cache, &t->variant_plan) == 0;
    ok &= ug_noise_cache_init(&s->leaf_cache, &t->leaf_plan) == 0;
    for (int o = 0; o < t->rock_count; o++)
        ok &= ug_noise_cache_init(&s->mask_cache[o], &t->mask_plan[o]) == 0;
    if (!ok || !s->lat || !s->a || !s->b || !s->idx || !s->wx || !s->wd) {
        ug_terrain_scratch_free(s);
        return -1;
    }
    return 0;
}

void ug_terrain_scratch_free(ug_terrain_scratch *s)
{
    ug_noise_cache_free(&s->detail_cache);
    ug_noise_cache_free(&s->variant_cache);
    ug_noise_cache_free(&s->leaf_cache);
    for (int o = 0; o < UG_FBM_MAX_OCTAVES; o++)
        ug_noise_cache_free(&s->mask_cache[o]);
    free(s->lat);
    free(s->a);
    free(s->b);
    free(s->idx);
    free(s->wx);
    free(s->wd);
    s->lat = s->a = s->b = s->wx = s->wd = NULL;
    s->idx = NULL;
}

float ug_terrain_row_y(const ug_terrain *t, int j)
{
    return ((float)j + 0.5f) * t->ey / (float)t->h;
}

/* One rock octave's contribution at one point, given its mask value. */
static inline float rock_term(const ug_terrain *t, int o, float mask, float x, float y)
{
    const ug_recipe *r = t->r;
    float rk = r->rocks.mask_gain * (mask - r->rocks.mask_threshold);
    if (!(rk > 0.0f))
        return 0.0f;
    rk = rk < 1.0f ? rk : 1.0f;
    float d = ug_noise_worley(t->rock_seed[o], x * t->rock_freq[o], y * t->rock_freq[o]);
    return t->rock_amp[o] * (r->rocks.rock_gain * rk * d);
}

static inline float height_of(const ug_terrain *t, float c, float rocks, float detail)
{
    const ug_recipe *r = t->r;
    float base = r->base.amplitude * (c * c);
    return base + r->rocks.amplitude * rocks + (r->detail.amplitude * detail + r->detail.offset);
}

/* Slack for the early exit below: far above the rounding of a sum of at most
 * 12 terms of magnitude <= 1. */
#define UG_MASK_SLACK 1e-4f

void ug_terrain_height_row(const ug_terrain *t, int j, float *out, ug_terrain_scratch *s)
{
    const int w = t->w;
    const float y = ug_terrain_row_y(t, j);
    const float thr = t->r->rocks.mask_threshold, gain = t->r->rocks.mask_gain;
    float *restrict rocks = s->a, *restrict acc = s->b;
    int32_t *restrict idx = s->idx;
    for (int i = 0; i < w; i++)
        rocks[i] = 0.0f;
    for (int o = 0; o < t->rock_count; o++) {
        /* The mask fbm, octave by octave, only where it can still exceed the
         * threshold: once partial + (weight of the octaves left) < threshold,
         * rockiness is 0 whatever follows. The kept sums are the full fbm,
         * bit for bit, so this changes no output. */
        const ug_noise_plan *p = &t->mask_plan[o];
        for (int i = 0; i < w; i++)
            acc[i] = 0.0f;
        ug_noise_value_plan_octave(p, 0, y, NULL, w, acc, s->lat, &s->mask_cache[o]);
        int cnt = 0;
        for (int i = 0; i < w; i++) {
            idx[cnt] = i;
            acc[cnt] = acc[i];
            cnt += acc[i] + t->mask_rest[o][0] + UG_MASK_SLACK > thr;
        }
        for (int q = 1; q < p->count && cnt > 0; q++) {
            ug_noise_value_plan_octave(p, q, y, idx, cnt, acc, s->lat, &s->mask_cache[o]);
            int keep = 0;
            for (int c = 0; c < cnt; c++) {
                idx[keep] = idx[c];
                acc[keep] = acc[c];
                keep += acc[c] + t->mask_rest[o][q] + UG_MASK_SLACK > thr;
            }
            cnt = keep;
        }
        /* rockiness > 0: Worley (four points at a time), as rock_term() */
        int nr = 0;
        const float f = t->rock_freq[o];
        for (int c = 0; c < cnt; c++) {
            float rk = gain * (acc[c] - thr);
            if (rk > 0.0f) {
                idx[nr] = idx[c];
                acc[nr] = rk < 1.0f ? rk : 1.0f;
                s->wx[nr] = t->xs[idx[c]] * f;
                nr++;
            }
        }
        ug_noise_worley_row(t->rock_seed[o], s->wx, y * f, nr, s->wd);
        for (int c = 0; c < nr; c++)
            rocks[idx[c]] += t->rock_amp[o] * (t->r->rocks.rock_gain * acc[c] * s->wd[c]);
    }
    ug_noise_value_plan_row(&t->detail_plan, y, out, s->lat, &s->detail_cache); /* detail fbm */
    ug_map_axis ay;
    ug_map_axis_y(t->map, t->ey, y, &ay);
    map_row(t, t->r->base.channel, &ay, acc);
    for (int i = 0; i < w; i++)
        out[i] = height_of(t, acc[i], rocks[i], out[i]);
}

float ug_terrain_rocks_at(const ug_terrain *t, float x, float y)
{
    float rocks = 0.0f;
    for (int o = 0; o < t->rock_count; o++) {
        float m = ug_noise_value_fbm(&t->mask[o], x, y);
        if (t->r->rocks.mask_gain * (m - t->r->rocks.mask_threshold) > 0.0f)
            rocks += rock_term(t, o, m, x, y);
    }
    return rocks;
}

float ug_terrain_height_at(const ug_terrain *t, float x, float y)
{
    float rocks = ug_terrain_rocks_at(t, x, y);
    float detail = ug_noise_value_fbm(&t->detail, x, y);
    float c = ug_map_sample(t->map, t->r->base.channel, (const float[2]){t->ex, t->ey}, x, y);
    return height_of(t, c, rocks, detail);
}

static inline float variant_of(const ug_terrain *t, float g, float n)
{
    const ug_recipe *r = t->r;
    float v = r->variant.channel_gain * (g * g) + r->variant.noise_amp * n + r->variant.offset;
    v = ug_clampf(v, 0.0f, 1.0f);
    return v * v;
}

void ug_terrain_variant_row(const ug_terrain *t, int j, float *out, ug_terrain_scratch *s)
{
    const float y = ug_terrain_row_y(t, j);
    ug_noise_value_plan_row(&t->variant_plan, y, out, s->lat, &s->variant_cache);
    ug_map_axis ay;
    ug_map_axis_y(t->map, t->ey, y, &ay);
    map_row(t, t->r->variant.channel, &ay, s->a);
    for (int i = 0; i < t->w; i++)
        out[i] = variant_of(t, s->a[i], out[i]);
}

float ug_terrain_variant_at(const ug_terrain *t, float x, float y)
{
    float g = ug_map_sample(t->map, t->r->variant.channel, (const float[2]){t->ex, t->ey}, x, y);
    return variant_of(t, g, ug_noise_value_fbm(&t->variant, x, y));
}

static inline float leaf_of(const ug_terrain *t, float h, float n)
{
    return h + (t->r->leaf_layer.min + t->r->leaf_layer.range * (0.5f * n + 0.5f));
}

void ug_terrain_leaf_row(const ug_terrain *t, int j, const float *height_row, float *out,
                         ug_terrain_scratch *s)
{
    const float y = ug_terrain_row_y(t, j);
    ug_noise_value_plan_row(&t->leaf_plan, y, out, s->lat, &s->leaf_cache);
    for (int i = 0; i < t->w; i++)
        out[i] = leaf_of(t, height_row[i], out[i]);
}

float ug_terrain_leaf_at(const ug_terrain *t, float x, float y)
{
    return leaf_of(t, ug_terrain_height_at(t, x, y), ug_noise_value_fbm(&t->leaf, x, y));
}
