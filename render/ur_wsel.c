/* ur_wsel.c - which world tiles a camera needs, and the terrain LOD lines
 * of a vertex-layout tile (ur_world.h; docs/rendering.md, "Worlds").
 * Pure C, no GL: web/js/world.js is the same algorithm. */
#include <math.h>
#include <stdio.h>

#include "ur_lod.h"
#include "ur_world.h"

static int64_t floor_div(int64_t a, int64_t b)
{
    int64_t q = a / b;
    return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}

void ur_world_anchor(int64_t ex, int64_t ey, int64_t anchor[2])
{
    anchor[0] = floor_div(ex, UR_WORLD_ANCHOR_STEP) * UR_WORLD_ANCHOR_STEP;
    anchor[1] = floor_div(ey, UR_WORLD_ANCHOR_STEP) * UR_WORLD_ANCHOR_STEP;
}

/* The tile's square relative to the anchor's corner, metres. */
static void tile_rect(const ur_world_select_desc *d, ur_tile_id id, double *x0, double *y0, double *size)
{
    int64_t stride = (int64_t)1 << id.level;
    double T = (double)d->tile_size;
    *x0 = (double)((int64_t)id.tx * stride - d->anchor[0]) * T;
    *y0 = (double)((int64_t)id.ty * stride - d->anchor[1]) * T;
    *size = (double)stride * T;
}

static double axis_gap(double e, double lo, double hi)
{
    return e < lo ? lo - e : (e > hi ? e - hi : 0.0);
}

static double horizontal_distance(const ur_world_select_desc *d, ur_tile_id id)
{
    double x0, y0, s;
    tile_rect(d, id, &x0, &y0, &s);
    double dx = axis_gap(d->eye[0], x0, x0 + s), dy = axis_gap(d->eye[1], y0, y0 + s);
    return sqrt(dx * dx + dy * dy);
}

double ur_world_tile_distance(const ur_world_select_desc *d, ur_tile_id id)
{
    double h = horizontal_distance(d, id);
    return sqrt(h * h + d->eye[2] * d->eye[2]);
}

/* Outside the frustum: some plane has the whole box behind it. */
static int culled(const ur_world_select_desc *d, ur_tile_id id)
{
    if (!d->view_proj)
        return 0;
    double x0, y0, s;
    tile_rect(d, id, &x0, &y0, &s);
    double lo[3] = {x0 - d->eye[0], y0 - d->eye[1], (double)d->z_min - d->eye[2]};
    double hi[3] = {x0 + s - d->eye[0], y0 + s - d->eye[1], (double)d->z_max - d->eye[2]};
    const float *m = d->view_proj;
    for (int p = 0; p < 6; p++) {
        int axis = p >> 1;
        double sign = (p & 1) ? -1.0 : 1.0;
        double pl[4];
        for (int i = 0; i < 4; i++)
            pl[i] = (double)m[i * 4 + 3] + sign * (double)m[i * 4 + axis];
        double v = pl[3];
        for (int i = 0; i < 3; i++)
            v += pl[i] * (pl[i] >= 0.0 ? hi[i] : lo[i]);
        if (v < 0.0)
            return 1;
    }
    return 0;
}

typedef struct walk {
    const ur_world_select_desc *d;
    ur_tile_id *out;
    int max, n;
} walk;

static void visit(walk *w, ur_tile_id id)
{
    const ur_world_select_desc *d = w->d;
    if (horizontal_distance(d, id) > (double)d->view_distance || culled(d, id))
        return;
    if (id.level > 0 && ur_world_tile_distance(d, id) < (double)d->lod_distance * (double)(1 << (id.level - 1))) {
        for (int b = 0; b < 2; b++)
            for (int a = 0; a < 2; a++) {
                int64_t cx = (int64_t)id.tx * 2 + a, cy = (int64_t)id.ty * 2 + b;
                if (cx < INT32_MIN || cx > INT32_MAX || cy < INT32_MIN || cy > INT32_MAX)
                    continue;   /* beyond the int32 range of the finer level: no such tile */
                visit(w, (ur_tile_id){id.level - 1, (int32_t)cx, (int32_t)cy});
            }
        return;
    }
    if (w->n < w->max)
        w->out[w->n] = id;
    w->n++;
}

int ur_world_select(const ur_world_select_desc *d, ur_tile_id *out, int max, char *err)
{
    if (!d || (!out && max > 0) || max < 0) {
        ug_errf(err, "world select: no description or output");
        return -1;
    }
    if (!(d->tile_size > 0.0f) || !isfinite(d->tile_size)) {
        ug_errf(err, "world select: tile size must be positive");
        return -1;
    }
    if (!(d->view_distance > 0.0f && d->view_distance <= 1e6f) || !(d->lod_distance > 0.0f && d->lod_distance <= 1e6f)) {
        ug_errf(err, "world select: view and lod distances must be in (0, 1e6] m");
        return -1;
    }
    if (d->max_level < 0 || d->max_level > UG_WORLD_MAX_LEVEL) {
        ug_errf(err, "world select: max_level must be in [0, %d]", UG_WORLD_MAX_LEVEL);
        return -1;
    }
    for (int i = 0; i < 3; i++)
        if (!isfinite(d->eye[i]) || fabs(d->eye[i]) > 1e12) {
            ug_errf(err, "world select: eye must be finite, within 1e12 m of the anchor");
            return -1;
        }
    /* roots: the coarsest level's tiles under the disc of the view distance */
    double T = (double)d->tile_size;
    int64_t stride = (int64_t)1 << d->max_level;
    double reach = (double)d->view_distance / T;
    double gx = (double)d->anchor[0] + d->eye[0] / T, gy = (double)d->anchor[1] + d->eye[1] / T;
    double lim = 4.0e18;
    if (!(fabs(gx) + reach < lim && fabs(gy) + reach < lim)) {
        ug_errf(err, "world select: the eye is outside the world");
        return -1;
    }
    int64_t x0 = floor_div((int64_t)floor(gx - reach), stride), x1 = floor_div((int64_t)floor(gx + reach), stride);
    int64_t y0 = floor_div((int64_t)floor(gy - reach), stride), y1 = floor_div((int64_t)floor(gy + reach), stride);
    walk w = {d, out, max, 0};
    for (int64_t ty = y0; ty <= y1; ty++)
        for (int64_t tx = x0; tx <= x1; tx++) {
            if (tx < INT32_MIN || tx > INT32_MAX || ty < INT32_MIN || ty > INT32_MAX)
                continue;
            visit(&w, (ur_tile_id){d->max_level, (int32_t)tx, (int32_t)ty});
        }
    return w.n;
}

/* Position of line a of an (n + 3)-line tile mesh (skirts at the ends). */
static float line_pos(int a, int n, float size)
{
    if (a <= 1) return 0.0f;
    if (a >= n + 1) return size;
    return (float)(a - 1) * (size / (float)n);
}

int ur_world_lod_lines(int n, float size, float eye, float focal_px, float max_px, uint32_t *lines)
{
    int last = n + 1, k = 0, a = 1;
    lines[k++] = 0;
    lines[k++] = 1;
    while (a < last) {
        int m = a - 1, s = UR_WORLD_LOD_MAX_STEP;
        while (s > 1 && m % s != 0) s >>= 1;
        for (; s > 1; s >>= 1) {
            int b = a + s < last ? a + s : last;
            float lo = line_pos(a, n, size), hi = line_pos(b, n, size);
            float dd = eye < lo ? lo - eye : (eye > hi ? eye - hi : 0.0f);
            if ((hi - lo) * focal_px <= max_px * dd) break;
        }
        a = a + s < last ? a + s : last;
        lines[k++] = (uint32_t)a;
    }
    lines[k++] = (uint32_t)(n + 2);
    return k;
}
