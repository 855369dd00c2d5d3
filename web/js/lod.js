// lod.js - the terrain level of detail of render/ur_lod.c, line for line
// (docs/rendering.md, "Terrain level of detail"): per frame, the vertex
// lines kept along x and y, the ground's and the leaf layer's index lists
// of the tensor grid they make. Arithmetic in binary32 (Math.fround) as the C
// code does it, so both pick the same lines.

const f = Math.fround;

/** Largest span, in grid cells, one coarse cell may cover (UR_LOD_MAX_STEP). */
export const LOD_MAX_STEP = 8;
/** Largest on-screen size of a cell span, pixels (UR_LOD_MAX_PX). */
export const LOD_MAX_PX = 16;

function vertexPos(a, texels, extent) {
  if (a <= 0) return 0;
  if (a >= texels + 1) return f(extent);
  return f(f(a - 0.5) * f(f(extent) / texels));
}

/**
 * Vertex lines kept along one axis (ur_lod_lines): from line 0, each next
 * line is the farthest a + s (s a power of two <= LOD_MAX_STEP dividing a)
 * whose span projects to at most maxPx pixels at its nearest point along
 * the axis. maxPx <= 0 keeps every line. Writes into `lines`, returns the count.
 */
export function lodLines(texels, extent, eye, focalPx, maxPx, lines) {
  const last = texels + 1;
  const e = f(eye), fp = f(focalPx), mp = f(maxPx);
  let n = 0, a = 0;
  lines[n++] = 0;
  while (a < last) {
    let s = LOD_MAX_STEP;
    while (s > 1 && a % s !== 0) s >>= 1;
    for (; s > 1; s >>= 1) {
      const b = a + s < last ? a + s : last;
      const lo = vertexPos(a, texels, extent), hi = vertexPos(b, texels, extent);
      const d = e < lo ? f(lo - e) : (e > hi ? f(e - hi) : 0);
      if (f(f(hi - lo) * fp) <= f(mp * d)) break;
    }
    a = a + s < last ? a + s : last;
    lines[n++] = a;
  }
  return n;
}

// The tensor grid's cells, two triangles each; with `sum`, only the cells
// holding at least one flagged grid cell (cells in C's static cells()).
function cells(xl, nx, yl, ny, w, sum, idx) {
  const vw = w + 2, sw = w + 2;
  let o = 0;
  for (let j = 0; j + 1 < ny; j++) {
    for (let i = 0; i + 1 < nx; i++) {
      if (sum && sum[yl[j + 1] * sw + xl[i + 1]] - sum[yl[j] * sw + xl[i + 1]]
        - sum[yl[j + 1] * sw + xl[i]] + sum[yl[j] * sw + xl[i]] === 0) continue;
      const v00 = yl[j] * vw + xl[i], v10 = yl[j] * vw + xl[i + 1];
      const v01 = yl[j + 1] * vw + xl[i], v11 = yl[j + 1] * vw + xl[i + 1];
      idx[o++] = v00; idx[o++] = v10; idx[o++] = v11;
      idx[o++] = v00; idx[o++] = v11; idx[o++] = v01;
    }
  }
  return o;
}

/** Ground triangles of the tensor grid (ur_lod_ground); returns the index count. */
export function lodGround(xl, nx, yl, ny, w, idx) {
  return cells(xl, nx, yl, ny, w, null, idx);
}

/** Prefix sums of a flag per grid cell, (w + 2) x (h + 2) (ur_lod_cell_sums). */
export function lodCellSums(flag, w, h, sum) {
  const cw = w + 1, sw = w + 2;
  sum.fill(0, 0, sw);
  for (let b = 1; b <= h + 1; b++) {
    let row = 0;
    sum[b * sw] = 0;
    for (let a = 1; a <= cw; a++) {
      row += flag[(b - 1) * cw + (a - 1)] ? 1 : 0;
      sum[b * sw + a] = sum[(b - 1) * sw + a] + row;
    }
  }
}

/** Leaf-layer triangles: the coarse cells holding a flagged cell (ur_lod_leaf). */
export function lodLeaf(xl, nx, yl, ny, w, sum, idx) {
  return cells(xl, nx, yl, ny, w, sum, idx);
}
