/* wmap.h - the scene map in a world (internal to understory_gen;
 * docs/generation.md, "The scene map in a world").
 *
 * The map covers world [0, ex] x [0, ey] (recipe world.map.extent, 0 = the
 * recipe's extent), with the scene's convention (ug.h): column u along +x,
 * the top row at the far edge y = ey, bilinear at texel centres, channel
 * value / 255. Texel coordinates are world lattices of W / ex and H / ey
 * texels per metre (wcoord.h), so the texel index is exact anywhere.
 * Outside the map (recipe world.map.outside):
 *   clamp       the edge texels continue outwards (the scene's rule);
 *   repeat      the map tiles the plane (texel index mod W, H);
 *   mirror      the map tiles the plane mirrored every other period (mod 2W,
 *               reflected), so the channels are continuous across edges;
 *   procedural  channels r, g, b become clamp(mean + amplitude * fbm, 0, 1),
 *               a value fbm per channel (seeds "world.map.red", ".green",
 *               ".blue"), blended from the clamped edge value over `blend`
 *               metres: weight = fade(min(1, d / blend)), d the (Euclidean)
 *               distance from the map rectangle (weight 1 wherever d > 0 when
 *               blend = 0). Alpha keeps the clamped edge value.
 * A NULL map reads 0 in every channel inside (and outside, except where the
 * procedural noise takes over).
 */
#ifndef UG_WMAP_H
#define UG_WMAP_H

#include "noise.h"
#include "ug.h"
#include "wcoord.h"
#include "wnoise.h"

typedef struct ug_wmap {
    const ug_image *img;
    int outside;       /* ug_outside */
    int w, h;          /* texels (1 x 1 for a NULL map) */
    double tile;       /* level-0 tile side, m */
    double ex, ey;     /* map extent, m */
    float blend;
    ug_wlat lx, ly;    /* texels per metre along x and y */
    ug_octaves noise[3];
    float mean[3], amp[3];
} ug_wmap;

/* Recipe validated (ug_world_validate). */
void ug_wmap_init(ug_wmap *m, const ug_recipe *r, const ug_image *img, uint32_t seed);

typedef struct ug_wmap_axis {
    int32_t i0, i1; /* texel columns (x) or rows from the top (y) */
    float w;        /* weight of i1 */
    double dist;    /* metres outside [0, extent] along this axis, 0 inside */
} ug_wmap_axis;

void ug_wmap_axis_x(const ug_wmap *m, int64_t t, double local, ug_wlat_memo *memo, ug_wmap_axis *a);
void ug_wmap_axis_y(const ug_wmap *m, int64_t t, double local, ug_wlat_memo *memo, ug_wmap_axis *a);

/* Map lookups along a line of positions (wnoise.h), with the procedural
 * noise lines when the outside is procedural. */
typedef struct ug_wmap_line {
    const ug_wmap *m;
    int n, lat_need, has_noise;
    ug_wmap_axis *ax;
    ug_wline noise[3];
} ug_wmap_line;

typedef struct ug_wmap_row {
    ug_wmap_axis ay;
    ug_wrow noise[3];
} ug_wmap_row;

int ug_wmap_line_init(ug_wmap_line *l, const ug_wmap *m, const int64_t *t, const double *local, int n); /* 0/-1 */
void ug_wmap_line_free(ug_wmap_line *l);
void ug_wmap_row_init(const ug_wmap_line *l, int64_t t, double local, ug_wmap_row *r);
/* out[i] = channel ch in [0, 1] at position i of the line on row r. tmp: n
 * floats; lat: 2 * lat_need floats. UG_CH_NONE reads 0. */
void ug_wmap_row_eval(const ug_wmap_line *l, ug_channel ch, const ug_wmap_row *r, float *out, float *tmp,
                      float *lat);

#endif
