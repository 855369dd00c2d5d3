/* ur_lod.h - screen-space level of detail for the terrain grid
 * (docs/rendering.md, "Terrain level of detail"). Pure C, no GL: the
 * renderer builds its per-frame index lists with it, web/js/lod.js is the
 * same algorithm line for line. */
#ifndef UR_LOD_H
#define UR_LOD_H

#include <stddef.h>
#include <stdint.h>

/* Largest span, in grid cells, that one coarse cell may cover. */
#define UR_LOD_MAX_STEP 8

/* Vertex lines kept along one axis of the (texels + 2)-vertex grid.
 * Vertex a sits at 0 (a = 0), (a - 0.5) * extent / texels (1..texels) or
 * extent (a = texels + 1). Starting at line 0, each next line is the
 * farthest a + s, s a power of two <= UR_LOD_MAX_STEP dividing a (so lines
 * far away do not move when the eye does), whose span [x(a), x(a + s)]
 * projects to at most max_px pixels at its nearest point along this axis:
 *   (x(a + s) - x(a)) * focal_px <= max_px * distance(eye, span).
 * The axis distance is a lower bound of the true distance, so a span is
 * never coarser than its on-screen size allows. max_px <= 0 keeps every
 * line. Writes at most texels + 2 lines, ascending, first 0, last
 * texels + 1; returns their count. */
int ur_lod_lines(int texels, float extent, float eye, float focal_px, float max_px, uint32_t *lines);

/* Ground triangles of the tensor grid xl x yl: for each cell between
 * consecutive lines, (a0,b0) (a1,b0) (a1,b1) and (a0,b0) (a1,b1) (a0,b1),
 * vertex index b * (w + 2) + a, the split and winding of the full grid.
 * Writes (nx - 1)(ny - 1) * 6 indices; returns that count. */
size_t ur_lod_ground(const uint32_t *xl, int nx, const uint32_t *yl, int ny, int w, uint32_t *idx);

/* Prefix sums over the (w + 1) x (h + 1) grid cells of a flag per cell
 * (1 = the cell shows leaves): sum is (w + 2) x (h + 2), sum[0][*] =
 * sum[*][0] = 0. */
void ur_lod_cell_sums(const uint8_t *cell_flag, int w, int h, uint32_t *sum);

/* Leaf-layer triangles: the cells of ur_lod_ground that contain at least
 * one flagged grid cell. Returns the index count. */
size_t ur_lod_leaf(const uint32_t *xl, int nx, const uint32_t *yl, int ny, int w, const uint32_t *sum,
                   uint32_t *idx);

#endif
