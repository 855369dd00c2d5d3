// ao.js - the ground's ambient occlusion of render/ur_ao.c, line for line
// (docs/rendering.md, "Ambient occlusion"): computed once per scene on the
// CPU, uploaded as an R32F grid that terrain.vert and foliage.vert read.
// IEEE double arithmetic in the same order as the C code, rounded to
// binary32 at the end, so both give the same bits (tests/web/test_modules.mjs).

import { KINDS } from './scene.js';

// Cavity radii in texels and their weights (ao_radius, ao_weight).
const AO_RADIUS = [2, 5, 12, 28];
const AO_WEIGHT = [0.18, 0.22, 0.22, 0.18];

// Contact shadows per kind: strength, inner and outer radius in metres at
// scale 1 (ao_contact); their product is kept at or above AO_CONTACT_MIN.
const AO_CONTACT_MIN = 0.6;
const AO_CONTACT = {
  sapling: [0.15, 0.00, 0.06],
  bush: [0.25, 0.00, 0.22],
  shrub: [0.25, 0.00, 0.20],
  tree: [0.35, 0.30, 1.00],
};

const clamp01 = (v) => (v < 0 ? 0 : v > 1 ? 1 : v);
function smooth(e0, e1, v) {
  const t = clamp01((v - e0) / (e1 - e0));
  return t * t * (3 - 2 * t);
}

/**
 * The ambient occlusion grid (ur_ao_ground): a Float32Array of w * h values
 * in [0, 1], 1 = open. `heightMap` is the scene's height grid, `foliage`
 * {kind: {count, matrices}} its instances.
 */
export function aoGround(heightMap, w, h, extent, foliage) {
  const n = w * h, sw = w + 1;
  const sat = new Float64Array(sw * (h + 1));
  const ao = new Float64Array(n);
  for (let j = 0; j < h; j++) {
    let row = 0;
    sat[(j + 1) * sw] = 0;
    for (let i = 0; i < w; i++) {
      row += heightMap[j * w + i];
      sat[(j + 1) * sw + i + 1] = sat[j * sw + i + 1] + row;
    }
  }
  const cell = Math.fround(extent[0]) / w;
  for (let j = 0; j < h; j++) {
    for (let i = 0; i < w; i++) {
      const hc = heightMap[j * w + i];
      let occ = 0;
      for (let k = 0; k < AO_RADIUS.length; k++) {
        const r = AO_RADIUS[k];
        const i0 = Math.max(i - r, 0), i1 = Math.min(i + r, w - 1), j0 = Math.max(j - r, 0), j1 = Math.min(j + r, h - 1);
        const sum = sat[(j1 + 1) * sw + i1 + 1] - sat[j0 * sw + i1 + 1] - sat[(j1 + 1) * sw + i0] + sat[j0 * sw + i0];
        const count = (i1 - i0 + 1) * (j1 - j0 + 1);
        const d = sum / count - hc;
        const q = d > 0 ? (3 * d) / (r * cell) : 0;
        occ += AO_WEIGHT[k] * ((q * q) / (1 + q * q));
      }
      ao[j * w + i] = 1 - occ;
    }
  }
  const ex = Math.fround(extent[0]), ey = Math.fround(extent[1]);
  const contact = new Float64Array(n).fill(1);
  for (const kind of KINDS) {
    const fk = foliage && foliage[kind];
    if (!fk) continue;
    const [a, c0, c1] = AO_CONTACT[kind];
    const m = fk.matrices;
    for (let q = 0; q < fk.count; q++) {
      const o = q * 16;
      const x = m[o + 12], y = m[o + 13];
      const sc = Math.sqrt(m[o] * m[o] + m[o + 1] * m[o + 1] + m[o + 2] * m[o + 2]);
      const r0 = c0 * sc, r1 = c1 * sc;
      if (!(r1 > r0) || Number.isNaN(x) || Number.isNaN(y)) continue;
      const fi0 = ((x - r1) * w) / ex - 0.5, fi1 = ((x + r1) * w) / ex - 0.5;
      const fj0 = ((y - r1) * h) / ey - 0.5, fj1 = ((y + r1) * h) / ey - 0.5;
      if (fi1 < 0 || fj1 < 0 || fi0 > w - 1 || fj0 > h - 1) continue;
      const i0 = fi0 < 0 ? 0 : Math.trunc(fi0) + 1, i1 = fi1 > w - 1 ? w - 1 : Math.trunc(fi1);
      const j0 = fj0 < 0 ? 0 : Math.trunc(fj0) + 1, j1 = fj1 > h - 1 ? h - 1 : Math.trunc(fj1);
      for (let j = j0; j <= j1; j++) {
        const dy = ((j + 0.5) * ey) / h - y;
        for (let i = i0; i <= i1; i++) {
          const dx = ((i + 0.5) * ex) / w - x;
          const d = Math.sqrt(dx * dx + dy * dy);
          if (d >= r1) continue;
          contact[j * w + i] *= 1 - a * (1 - smooth(r0, r1, d));
        }
      }
    }
  }
  for (let k = 0; k < n; k++) ao[k] *= contact[k] > AO_CONTACT_MIN ? contact[k] : AO_CONTACT_MIN;
  return Float32Array.from(ao);
}
