/* wmap.c - the scene map in a world (wmap.h). */
#include <stdlib.h>
#include <string.h>

#include "fmath.h"
#include "wmap.h"

static const char *const noise_names[3] = {"world.map.red", "world.map.green", "world.map.blue"};

void ug_wmap_init(ug_wmap *m, const ug_recipe *r, const ug_image *img, uint32_t seed)
{
    memset(m, 0, sizeof *m);
    m->img = img;
    m->outside = r->world.map.outside;
    m->w = img ? img->width : 1;
    m->h = img ? img->height : 1;
    m->tile = (double)r->extent[0];
    m->ex = r->world.map.extent[0] > 0.0f ? (double)r->world.map.extent[0] : (double)r->extent[0];
    m->ey = r->world.map.extent[1] > 0.0f ? (double)r->world.map.extent[1] : (double)r->extent[1];
    m->blend = r->world.map.blend;
    ug_wlat_init(&m->lx, m->tile, (double)m->w / m->ex);
    ug_wlat_init(&m->ly, m->tile, (double)m->h / m->ey);
    for (int c = 0; c < 3; c++) {
        ug_octaves_init(&m->noise[c], &r->world.map.noise, ug_subseed(seed, noise_names[c]));
        m->mean[c] = r->world.map.mean[c];
        m->amp[c] = r->world.map.amplitude[c];
    }
}

/* Texel index k of an axis of n texels under the outside rule. */
static int32_t resolve(const ug_wmap *m, int64_t k, int32_t n)
{
    switch (m->outside) {
    case UG_OUTSIDE_REPEAT:
        return (int32_t)ug_mod64(k, n);
    case UG_OUTSIDE_MIRROR: {
        int64_t r = ug_mod64(k, 2 * (int64_t)n);
        return (int32_t)(r < n ? r : 2 * (int64_t)n - 1 - r);
    }
    default: /* clamp, procedural */
        return (int32_t)(k < 0 ? 0 : (k > n - 1 ? n - 1 : k));
    }
}

static double outside_dist(double x, double extent)
{
    return x < 0.0 ? -x : (x > extent ? x - extent : 0.0);
}

void ug_wmap_axis_x(const ug_wmap *m, int64_t t, double local, ug_wlat_memo *memo, ug_wmap_axis *a)
{
    int64_t k;
    float w;
    ug_wlat_coord(&m->lx, t, local, -0.5, memo, &k, &w); /* texel centres */
    a->i0 = resolve(m, k, m->w);
    a->i1 = resolve(m, k + 1, m->w);
    a->w = w;
    a->dist = outside_dist((double)t * m->tile + local, m->ex);
}

void ug_wmap_axis_y(const ug_wmap *m, int64_t t, double local, ug_wlat_memo *memo, ug_wmap_axis *a)
{
    /* the row from the top: (ey - y) * H / ey - 0.5 = (H - 1 - c) + (0.5 - f)
     * with y * H / ey = c + f */
    int64_t c;
    double f;
    ug_wlat_coord_d(&m->ly, t, local, 0.0, memo, &c, &f);
    int64_t row = (int64_t)m->h - 1 - c;
    double rem = 0.5 - f; /* (-0.5, 0.5] */
    if (rem < 0.0) {
        row -= 1;
        rem += 1.0;
    }
    float w = (float)rem;
    if (w >= 1.0f) {
        w = 0.0f;
        row += 1;
    }
    a->i0 = resolve(m, row, m->h);
    a->i1 = resolve(m, row + 1, m->h);
    a->w = w;
    a->dist = outside_dist((double)t * m->tile + local, m->ey);
}

int ug_wmap_line_init(ug_wmap_line *l, const ug_wmap *m, const int64_t *t, const double *local, int n)
{
    memset(l, 0, sizeof *l);
    l->m = m;
    l->n = n;
    l->lat_need = UG_VW;
    l->ax = malloc(((size_t)n + 1) * sizeof *l->ax);
    if (!l->ax)
        return -1;
    ug_wlat_memo memo = {0};
    for (int i = 0; i < n; i++)
        ug_wmap_axis_x(m, t[i], local[i], &memo, &l->ax[i]);
    if (m->outside == UG_OUTSIDE_PROCEDURAL) {
        l->has_noise = 1;
        for (int c = 0; c < 3; c++) {
            if (ug_wline_init(&l->noise[c], &m->noise[c], m->tile, t, local, n) != 0) {
                ug_wmap_line_free(l);
                return -1;
            }
            l->lat_need = l->noise[c].lat_need > l->lat_need ? l->noise[c].lat_need : l->lat_need;
        }
    }
    return 0;
}

void ug_wmap_line_free(ug_wmap_line *l)
{
    for (int c = 0; c < 3; c++)
        ug_wline_free(&l->noise[c]);
    free(l->ax);
    l->ax = NULL;
}

void ug_wmap_row_init(const ug_wmap_line *l, int64_t t, double local, ug_wmap_row *r)
{
    ug_wmap_axis_y(l->m, t, local, NULL, &r->ay);
    if (l->has_noise)
        for (int c = 0; c < 3; c++)
            ug_wline_row(&l->noise[c], t, local, &r->noise[c]);
}

void ug_wmap_row_eval(const ug_wmap_line *l, ug_channel ch, const ug_wmap_row *r, float *out, float *tmp,
                      float *lat)
{
    const ug_wmap *m = l->m;
    const int n = l->n;
    if (ch <= UG_CH_NONE || ch > UG_CH_ALPHA) {
        for (int i = 0; i < n; i++)
            out[i] = 0.0f;
        return;
    }
    const ug_wmap_axis *ay = &r->ay;
    if (m->img) {
        const size_t stride = (size_t)m->w * 4, c = (size_t)(ch - UG_CH_RED);
        const uint8_t *p0 = m->img->rgba + (size_t)ay->i0 * stride + c;
        const uint8_t *p1 = m->img->rgba + (size_t)ay->i1 * stride + c;
        const float wy = ay->w;
        for (int i = 0; i < n; i++) {
            const ug_wmap_axis *ax = &l->ax[i];
            size_t a = (size_t)ax->i0 * 4, b = (size_t)ax->i1 * 4;
            float t00 = p0[a], t01 = p0[b], t10 = p1[a], t11 = p1[b];
            out[i] = ug_lerp(ug_lerp(t00, t01, ax->w), ug_lerp(t10, t11, ax->w), wy) / 255.0f;
        }
    } else {
        for (int i = 0; i < n; i++)
            out[i] = 0.0f;
    }
    if (!l->has_noise || ch == UG_CH_ALPHA)
        return;
    /* procedural outside: blend weight per position */
    const int c = (int)(ch - UG_CH_RED);
    int any = 0;
    for (int i = 0; i < n && !any; i++)
        any = l->ax[i].dist > 0.0 || ay->dist > 0.0;
    if (!any)
        return;
    ug_wvalue_row(&l->noise[c], &r->noise[c], tmp, lat, NULL);
    const float mean = m->mean[c], amp = m->amp[c];
    for (int i = 0; i < n; i++) {
        double dx = l->ax[i].dist, dy = ay->dist;
        if (!(dx > 0.0 || dy > 0.0))
            continue;
        double d = __builtin_sqrt(dx * dx + dy * dy); /* IEEE sqrt: correctly rounded */
        float nz = ug_clampf(mean + amp * tmp[i], 0.0f, 1.0f);
        double s = m->blend > 0.0f ? d / (double)m->blend : 1.0;
        if (s >= 1.0)
            out[i] = nz;
        else
            out[i] = ug_lerp(out[i], nz, ug_fade((float)s));
    }
}
