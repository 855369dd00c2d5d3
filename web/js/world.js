// world.js - the page's world mode (docs/web.md, "World mode"): which tiles
// the camera needs (the same selection as render/ur_wsel.c), streaming them
// from /v1/worlds/... within a tile and byte budget (requests that fall out
// of range are aborted, GL objects of dropped tiles deleted), and drawing
// them with the scene renderer's shaders, textures and models
// (docs/rendering.md, "Worlds": vertex-layout ground mesh, skirts, tiles
// placed camera-relative).
//
// Positions are JavaScript numbers (doubles): world metres are exact enough
// anywhere in the int32 tile range; the GPU sees only floats relative to
// the eye (drawing) and to an anchor near it (shading).

import { mat4 } from 'gl-matrix';
import { ApiError, fetchArrayBuffer, fetchJSON, sceneQuery } from './api.js';
import { floatTexture, makeProgram } from './gl.js';
import { LOD_MAX_PX, lodCellSums, lodGround, lodLeaf } from './lod.js';
import { KINDS, readManifest } from './scene.js';
import { SKY, TERRAIN_DEFINES } from './renderer.js';
import { SHADER_DEFINES } from './constants.js';
import { WalkCamera } from './walk.js';

const f32 = Math.fround;

/** Coarsest level (UG_WORLD_MAX_LEVEL). */
export const MAX_LEVEL = 8;
/** Anchors are multiples of this many level-0 tiles (UR_WORLD_ANCHOR_STEP). */
export const ANCHOR_STEP = 64;
/** Tiles one selection may hold (UR_WORLD_MAX_TILES). */
export const MAX_TILES = 1024;
const LEAF_MASK_MIN = f32(0.42);
/** Largest span, in sample cells, of one coarse cell of a tile (UR_WORLD_LOD_MAX_STEP). */
export const WORLD_LOD_MAX_STEP = 64;

/**
 * The page's defaults (docs/web.md): view distance and level-0 distance in
 * metres, and the budget: tiles held (loaded or loading), bytes of loaded
 * tiles, requests at once.
 */
export const WORLD_DEFAULTS = Object.freeze({ view: 160, lod: 8, maxTiles: 96, maxBytes: 128 << 20, maxInflight: 4 });

export const tileKey = (t) => `${t.level}/${t.tx}/${t.ty}`;

/** Anchor (level-0 tile index, multiples of ANCHOR_STEP) of level-0 tile (ex, ey), as ur_world_anchor. */
export function anchorOf(ex, ey) {
  return [Math.floor(ex / ANCHOR_STEP) * ANCHOR_STEP, Math.floor(ey / ANCHOR_STEP) * ANCHOR_STEP];
}

function axisGap(e, lo, hi) { return e < lo ? lo - e : (e > hi ? e - hi : 0); }

/** Horizontal distance from the eye (world metres) to the tile's square. */
export function tileHorizontalDistance(tileSize, eye, t) {
  const s = 2 ** t.level * tileSize, x0 = t.tx * s, y0 = t.ty * s;
  return Math.hypot(axisGap(eye[0], x0, x0 + s), axisGap(eye[1], y0, y0 + s));
}

/** 3D distance to the tile's square at z = 0 (ur_world_tile_distance). */
export function tileDistance(tileSize, eye, t) {
  return Math.hypot(tileHorizontalDistance(tileSize, eye, t), eye[2]);
}

const INT32_MIN = -2147483648, INT32_MAX = 2147483647;

/**
 * The tiles for a camera (ur_world_select without frustum culling): from
 * the coarsest level's tiles under the view disc, a tile of level L >= 1 is
 * replaced by its four children while the eye is nearer than
 * lod * 2^(L-1); tiles farther than view (horizontally) are dropped.
 * eye: world metres. Returns [{level, tx, ty}] in quadtree order, or null
 * when more than `max` would be needed.
 */
export function selectTiles({ tileSize, eye, view, lod, maxLevel = MAX_LEVEL, max = MAX_TILES }) {
  const out = [];
  const stride = 2 ** maxLevel, reach = view / tileSize;
  const gx = eye[0] / tileSize, gy = eye[1] / tileSize;
  const x0 = Math.floor(Math.floor(gx - reach) / stride), x1 = Math.floor(Math.floor(gx + reach) / stride);
  const y0 = Math.floor(Math.floor(gy - reach) / stride), y1 = Math.floor(Math.floor(gy + reach) / stride);
  let overflow = false;
  const visit = (t) => {
    if (overflow || tileHorizontalDistance(tileSize, eye, t) > view) return;
    if (t.level > 0 && tileDistance(tileSize, eye, t) < lod * 2 ** (t.level - 1)) {
      for (let b = 0; b < 2; b++) {
        for (let a = 0; a < 2; a++) {
          const cx = t.tx * 2 + a, cy = t.ty * 2 + b;
          if (cx < INT32_MIN || cx > INT32_MAX || cy < INT32_MIN || cy > INT32_MAX) continue;
          visit({ level: t.level - 1, tx: cx, ty: cy });
        }
      }
      return;
    }
    if (out.length >= max) { overflow = true; return; }
    out.push(t);
  };
  for (let ty = y0; ty <= y1; ty++) {
    for (let tx = x0; tx <= x1; tx++) {
      if (tx < INT32_MIN || tx > INT32_MAX || ty < INT32_MIN || ty > INT32_MAX) continue;
      visit({ level: maxLevel, tx, ty });
    }
  }
  return overflow ? null : out;
}

function linePos(a, n, size) {
  if (a <= 1) return 0;
  if (a >= n + 1) return f32(size);
  return f32((a - 1) * f32(f32(size) / n));
}

/**
 * Vertex lines kept along one axis of a tile's (n + 3)-line mesh
 * (ur_world_lod_lines, binary32 like the C code): skirt line 0, sample
 * lines 1 .. n + 1 thinned as lodLines does (power-of-two steps dividing
 * the sample index), skirt line n + 2.
 */
export function worldLodLines(n, size, eye, focalPx, maxPx, lines) {
  const last = n + 1, e = f32(eye), fp = f32(focalPx), mp = f32(maxPx);
  let k = 0, a = 1;
  lines[k++] = 0;
  lines[k++] = 1;
  while (a < last) {
    const m = a - 1;
    let s = WORLD_LOD_MAX_STEP;
    while (s > 1 && m % s !== 0) s >>= 1;
    for (; s > 1; s >>= 1) {
      const b = a + s < last ? a + s : last;
      const lo = linePos(a, n, size), hi = linePos(b, n, size);
      const d = e < lo ? f32(lo - e) : (e > hi ? f32(e - hi) : 0);
      if (f32(f32(hi - lo) * fp) <= f32(mp * d)) break;
    }
    a = a + s < last ? a + s : last;
    lines[k++] = a;
  }
  lines[k++] = n + 2;
  return k;
}

/** Ground height at (x, y) metres from a tile's corner (ug_tile_ground_height: the diagonal split). */
export function tileGroundHeight(tile, x, y) {
  const n = tile.cells, w = n + 1, h = tile.height;
  let fx = x / tile.spacing, fy = y / tile.spacing;
  fx = Math.min(Math.max(fx, 0), n);
  fy = Math.min(Math.max(fy, 0), n);
  let i = Math.min(Math.floor(fx), n - 1), j = Math.min(Math.floor(fy), n - 1);
  fx -= i;
  fy -= j;
  const h00 = h[j * w + i], h10 = h[j * w + i + 1], h01 = h[(j + 1) * w + i], h11 = h[(j + 1) * w + i + 1];
  if (fx >= fy) return h00 + (h10 - h00) * fx + (h11 - h10) * fy;
  return h00 + (h11 - h01) * fx + (h01 - h00) * fy;
}

// ------------------------------------------------------------------ loading

export function tileUrl(base, seed, level, tx, ty, map, recipe) {
  return `${base}/v1/worlds/${seed >>> 0}/tiles/${level}/${tx}/${ty}${sceneQuery(map, recipe)}`;
}

const littleEndian = new Uint8Array(new Uint32Array([1]).buffer)[0] === 1;
function floats(buf, n, what) {
  if (buf.byteLength !== n * 4) throw new ApiError(`${what}: expected ${n * 4} bytes, got ${buf.byteLength}`);
  const a = new Float32Array(buf);
  if (!littleEndian) {
    const dv = new DataView(buf);
    for (let i = 0; i < n; i++) a[i] = dv.getFloat32(i * 4, true);
  }
  return a;
}

/**
 * Fetch one tile: the manifest (docs/formats.md, "World tiles"), then its
 * three grids and the instances of each kind present at its level.
 * Resolves to {level, tx, ty, originTile, tileSize, size, spacing, cells,
 * height, variant, leaf, foliage: {kind: {count, matrices}}, bytes}.
 */
export async function loadTile(base, seed, t, map, recipe, { signal } = {}) {
  const mu = tileUrl(base, seed, t.level, t.tx, t.ty, map, recipe);
  const raw = await fetchJSON(mu, { signal });
  const man = readManifest(raw, new URL(mu, location.href).href);
  const bad = (m) => new ApiError(`The server sent an invalid tile manifest for ${tileKey(t)}: ${m}`);
  if (raw.layout !== 'vertex') throw bad(`layout is ${JSON.stringify(raw.layout)}, not "vertex"`);
  if (raw.level !== t.level || raw.tx !== t.tx || raw.ty !== t.ty) throw bad('level, tx, ty differ from the request');
  if (!Array.isArray(raw.origin_tile) || raw.origin_tile.length !== 2 || !raw.origin_tile.every(Number.isSafeInteger)) {
    throw bad('origin_tile must be two integers');
  }
  if (!(raw.tile_size > 0) || man.width !== man.height || man.width < 2) throw bad('tile_size or grid size');
  const n1 = man.width, cells = n1 * n1;
  const names = ['height.f32', 'variant.f32', 'leaf_layer.f32', ...KINDS.filter((k) => man.counts[k] > 0).map((k) => `instances/${k}.bin`)];
  const bufs = await Promise.all(names.map((name) => fetchArrayBuffer(man.urls[name], { signal })));
  const got = Object.fromEntries(names.map((name, i) => [name, bufs[i]]));
  const foliage = {};
  let bytes = 0;
  for (const k of KINDS) {
    const c = man.counts[k];
    foliage[k] = { count: c, matrices: c ? floats(got[`instances/${k}.bin`], c * 16, `instances/${k}.bin`) : new Float32Array(0) };
    bytes += c * 64;
  }
  bytes += cells * 12;
  return {
    level: t.level, tx: t.tx, ty: t.ty, key: tileKey(t),
    originTile: raw.origin_tile.slice(), tileSize: raw.tile_size, size: man.extent[0],
    cells: n1 - 1, spacing: man.extent[0] / (n1 - 1),
    height: floats(got['height.f32'], cells, 'height.f32'),
    variant: floats(got['variant.f32'], cells, 'variant.f32'),
    leaf: floats(got['leaf_layer.f32'], cells, 'leaf_layer.f32'),
    foliage, bytes,
  };
}

// ------------------------------------------------------------------ drawing

/** GLSL source with a line inserted after the #version line (as renderer.js). */
function withDefine(src, line) {
  const nl = src.indexOf('\n');
  return nl < 0 ? src : `${src.slice(0, nl + 1)}${line}\n${src.slice(nl + 1)}`;
}

/** Skirt depth of a tile: its height range plus one sample spacing (ur_world_skirt_depth). */
export function skirtDepth(height, spacing) {
  let lo = Infinity, hi = -Infinity;
  for (let i = 0; i < height.length; i++) { const v = height[i]; if (v < lo) lo = v; if (v > hi) hi = v; }
  return f32(f32(hi - lo) + f32(spacing));
}

/**
 * Tiles on the GPU, drawn with a Renderer's assets (renderer.js): its
 * foliage programs, materials and culling (through _drawKind over each
 * tile's matrices), its textures; the ground with terrain.vert's
 * UR_VERTEX_LAYOUT variant. Counts every GL object it makes and deletes
 * (glObjects) so tests can see that dropped tiles are released.
 */
export class WorldRenderer {
  constructor(renderer) {
    this.r = renderer;
    this.gl = renderer.gl;
    this.progs = null;
    this.meshes = new Map();        // cells -> vbo of (n+3)^2 grid indices
    this.glObjects = 0;             // textures, buffers, vertex arrays alive
    this.stats = { tiles: 0, triangles: 0, instances: {} };
    this.skirts = true;
    this.detail = 0;                // small foliage on tiles within this many metres (0: all), as ur_world_set_detail
  }

  async init(base) {
    const [vs, fs] = await Promise.all([
      fetchText(`${base}/assets/shaders/terrain.vert`), fetchText(`${base}/assets/shaders/terrain.frag`)]);
    const gl = this.gl;
    const vsw = withDefine(vs, SHADER_DEFINES.terrain_vert.world);
    const leafDefine = this.r.samples > 1 ? TERRAIN_DEFINES.leaf_layer_multisampled : TERRAIN_DEFINES.leaf_layer;
    this.progs = [
      makeProgram(gl, vsw, withDefine(fs, TERRAIN_DEFINES.ground), 'world terrain (ground)'),
      makeProgram(gl, vsw, withDefine(fs, leafDefine), 'world terrain (leaf layer)'),
    ];
  }

  _mesh(n) {
    let vbo = this.meshes.get(n);
    if (vbo) return vbo;
    const gl = this.gl, vw = n + 3;
    const grid = new Float32Array(vw * vw * 2);
    for (let b = 0; b < vw; b++) for (let a = 0; a < vw; a++) { grid[(b * vw + a) * 2] = a; grid[(b * vw + a) * 2 + 1] = b; }
    vbo = gl.createBuffer();
    this.glObjects++;
    gl.bindBuffer(gl.ARRAY_BUFFER, vbo);
    gl.bufferData(gl.ARRAY_BUFFER, grid, gl.STATIC_DRAW);
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
    this.meshes.set(n, vbo);
    this.idx = new Uint32Array(Math.max(this.idx ? this.idx.length : 0, (vw - 1) * (vw - 1) * 6));
    this.lines = new Uint32Array(Math.max(this.lines ? this.lines.length : 0, 2 * vw));
    return vbo;
  }

  /** Upload a loaded tile (loadTile): returns its GPU record. */
  upload(t) {
    const gl = this.gl, n = t.cells, n1 = n + 1;
    const vbo = this._mesh(n);
    const tex = [t.height, t.variant, t.leaf].map((d) => floatTexture(gl, d, n1, n1));
    const vao = [], ibo = [];
    for (let l = 0; l < 2; l++) {
      vao.push(gl.createVertexArray());
      ibo.push(gl.createBuffer());
      gl.bindVertexArray(vao[l]);
      gl.bindBuffer(gl.ARRAY_BUFFER, vbo);
      gl.enableVertexAttribArray(0);
      gl.vertexAttribPointer(0, 2, gl.FLOAT, false, 8, 0);
      gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, ibo[l]);
    }
    gl.bindVertexArray(null);
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
    this.glObjects += 3 + 4;
    // leaf cells: between mesh lines a .. a + 1; ring (skirt) cells never
    const flag = new Uint8Array((n1 + 1) * (n1 + 1));
    for (let b = 1; b < n1; b++) {
      for (let a = 1; a < n1; a++) {
        let on = 0;
        for (let k = 0; k < 4 && !on; k++) on = t.variant[(b - 1 + (k >> 1)) * n1 + a - 1 + (k & 1)] >= LEAF_MASK_MIN ? 1 : 0;
        flag[b * (n1 + 1) + a] = on;
      }
    }
    const leafSum = new Uint32Array((n1 + 2) * (n1 + 2));
    lodCellSums(flag, n1, n1, leafSum);
    const inst = {};
    let most = 0;
    for (const k of KINDS) { inst[k] = t.foliage[k]; most = Math.max(most, t.foliage[k].count); }
    if (!this.vis || this.vis.length < most * 16) { this.vis = new Float32Array(most * 16); this.far = new Float32Array(most * 16); }
    return {
      key: t.key, level: t.level, originTile: t.originTile, tileSize: t.tileSize, size: t.size, cells: n,
      spacing: f32(t.spacing), skirt: skirtDepth(t.height, t.spacing), tex, vao, ibo, count: [0, 0], leafSum, inst,
    };
  }

  release(g) {
    if (!g || !g.tex) return;
    const gl = this.gl;
    for (const t of g.tex) gl.deleteTexture(t);
    for (const v of g.vao) gl.deleteVertexArray(v);
    for (const b of g.ibo) gl.deleteBuffer(b);
    this.glObjects -= 7;
    g.tex = null;
  }

  _lists(g, eye, focal) {
    const gl = this.gl, n = g.cells;
    const xl = this.lines.subarray(0, n + 3), yl = this.lines.subarray(n + 3);
    const nx = worldLodLines(n, g.size, eye[0], focal, LOD_MAX_PX, xl);
    const ny = worldLodLines(n, g.size, eye[1], focal, LOD_MAX_PX, yl);
    let c = lodGround(xl, nx, yl, ny, n + 1, this.idx);
    gl.bindVertexArray(g.vao[0]);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, c ? this.idx.subarray(0, c) : new Uint32Array(1), gl.STREAM_DRAW);
    g.count[0] = c;
    const triangles = c / 3;
    c = lodLeaf(xl, nx, yl, ny, n + 1, g.leafSum, this.idx);
    gl.bindVertexArray(g.vao[1]);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, c ? this.idx.subarray(0, c) : new Uint32Array(1), gl.STREAM_DRAW);
    g.count[1] = c;
    gl.bindVertexArray(null);
    return triangles;
  }

  _ground(p, layer) {
    const g = p.g;
    if (!g.count[layer]) return;
    const gl = this.gl, prog = this.progs[layer], u = prog.uniforms, r = this.r;
    const textures = r.assets.textures;
    gl.useProgram(prog.program);
    gl.uniformMatrix4fv(u.u_view_proj, false, p.vp);
    gl.uniform2i(u.u_grid, g.cells + 1, g.cells + 1);
    gl.uniform1f(u.u_spacing, g.spacing);
    gl.uniform1f(u.u_skirt, this.skirts ? g.skirt : 0);
    gl.uniform2f(u.u_origin, p.o[0], p.o[1]);
    gl.uniform1i(u.u_height, 0);
    gl.uniform1i(u.u_variant, 1);
    gl.uniform1i(u.u_moss, 2);
    gl.uniform1i(u.u_soil, 3);
    gl.uniform1i(u.u_rock, 4);
    gl.uniform1i(u.u_leaf, 5);
    r._bindTex(0, layer ? g.tex[2] : g.tex[0]);
    r._bindTex(1, g.tex[1]);
    r._bindTex(2, textures.moss);
    r._bindTex(3, textures.soil);
    r._bindTex(4, textures.rock);
    r._bindTex(5, textures.leaf_bush);
    gl.bindVertexArray(g.vao[layer]);
    gl.drawElements(gl.TRIANGLES, g.count[layer], gl.UNSIGNED_INT, 0);
  }

  /** One kind over a tile's matrices, exactly as the scene draws it (renderer._drawKind). */
  _kind(p, kind, focal) {
    const inst = p.g.inst[kind];
    if (!inst || inst.count === 0) return;
    const f = this.r.foliageVaos[kind];
    const saved = [f.count, f.matrices, f.visible, f.visibleFar];
    f.count = inst.count;
    f.matrices = inst.matrices;
    f.visible = this.vis;
    f.visibleFar = this.far;
    try {
      this.r._drawKind(p.vp, kind, { eye: p.eye, world: true }, focal);
    } finally {
      [f.count, f.matrices, f.visible, f.visibleFar] = saved;
    }
    this.stats.instances[kind] += this.r.stats[kind] || 0;
  }

  /**
   * Draw the GPU tiles `tiles` seen from cam = {eye (world metres), target,
   * fov_y_deg, near_z, far_z} with shading anchored at `anchor` (level-0
   * tile index), passes as the scene's (docs/rendering.md). Returns true.
   */
  draw(tiles, cam, anchor, width, height) {
    const gl = this.gl, r = this.r;
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.viewport(0, 0, width, height);
    gl.disable(gl.BLEND);
    gl.disable(gl.SCISSOR_TEST);
    gl.disable(gl.STENCIL_TEST);
    gl.colorMask(true, true, true, true);
    gl.depthMask(true);
    gl.clearColor(SKY[0], SKY[1], SKY[2], 1);
    gl.clearDepth(1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    const stats = { tiles: tiles.length, triangles: 0, instances: Object.fromEntries(KINDS.map((k) => [k, 0])) };
    this.stats = stats;
    if (!this.progs || !r.assets || r.lost) return false;
    // view-projection at the eye (camera-relative), then each tile's offset in double
    const view = mat4.create(), proj = mat4.create(), vp = mat4.create();
    const dir = [cam.target[0] - cam.eye[0], cam.target[1] - cam.eye[1], cam.target[2] - cam.eye[2]];
    mat4.lookAt(view, [0, 0, 0], dir, [0, 0, 1]);
    mat4.perspectiveNO(proj, (cam.fov_y_deg * Math.PI) / 180, width / Math.max(1, height), cam.near_z, cam.far_z);
    mat4.multiply(vp, proj, view);
    const placed = tiles.map((g) => {
      const ox = g.originTile[0] * g.tileSize, oy = g.originTile[1] * g.tileSize;
      const rel = [ox - cam.eye[0], oy - cam.eye[1], -cam.eye[2]];
      const m = new Float32Array(16);
      for (let i = 0; i < 12; i++) m[i] = vp[i];
      for (let row = 0; row < 4; row++) m[12 + row] = vp[row] * rel[0] + vp[4 + row] * rel[1] + vp[8 + row] * rel[2] + vp[12 + row];
      const o = [(g.originTile[0] - anchor[0]) * g.tileSize, (g.originTile[1] - anchor[1]) * g.tileSize];
      const cx = rel[0] + g.size / 2, cy = rel[1] + g.size / 2;
      const gx = Math.max(0, rel[0], -rel[0] - g.size), gy = Math.max(0, rel[1], -rel[1] - g.size);
      const small = !(this.detail > 0) || Math.hypot(gx, gy, rel[2]) < this.detail;
      return { g, vp: m, o, eye: [-rel[0], -rel[1], -rel[2]], d2: cx * cx + cy * cy, small };
    }).sort((a, b) => a.d2 - b.d2);
    const focal = f32(height / (2 * Math.tan(f32(cam.fov_y_deg * 0.5 * f32(3.14159265) / 180))));
    const ms = r.samples > 1;
    gl.enable(gl.DEPTH_TEST);
    gl.depthFunc(gl.LESS);
    gl.frontFace(gl.CCW);
    gl.cullFace(gl.BACK);
    gl.disable(gl.SAMPLE_ALPHA_TO_COVERAGE);
    gl.enable(gl.CULL_FACE);
    for (const p of placed) {
      stats.triangles += this._lists(p.g, p.eye, focal);
      this._kind(p, 'tree', focal);
      if (p.small) this._kind(p, 'sapling', focal);
      this._ground(p, 0);
    }
    gl.disable(gl.CULL_FACE);
    gl.colorMask(true, true, true, false);
    if (ms) gl.enable(gl.SAMPLE_ALPHA_TO_COVERAGE);
    for (const p of placed) {
      this._ground(p, 1);
      if (!p.small) continue;
      this._kind(p, 'bush', focal);
      this._kind(p, 'shrub', focal);
    }
    gl.disable(gl.SAMPLE_ALPHA_TO_COVERAGE);
    gl.colorMask(true, true, true, true);
    gl.bindVertexArray(null);
    gl.useProgram(null);
    return true;
  }
}

async function fetchText(url) {
  const res = await fetch(url);
  if (!res.ok) throw new ApiError(`${url}: HTTP ${res.status}`);
  return res.text();
}

// ------------------------------------------------------------------ streaming

/**
 * Keeps the tiles around the camera on the GPU within a budget
 * (docs/web.md, "Streaming"):
 *  - wanted: selectTiles for the eye, nearest first;
 *  - requests: nearest wanted tiles first, at most maxInflight at once, and
 *    never more than maxTiles held (loaded + loading) or maxBytes loaded;
 *    a request whose tile is no longer wanted is aborted (AbortController);
 *  - drawn: a wanted tile when loaded, else its nearest loaded ancestor
 *    (then the wanted tiles inside that ancestor wait for it), else its
 *    loaded descendants: no hole while a level changes;
 *  - released: a loaded tile neither wanted nor needed as such a stand-in
 *    has its GL objects deleted at once.
 */
export class TileStreamer {
  constructor({ base = '', seed, map = 'default', recipe = 'default', world, tileSize = 15, budget = {}, onError }) {
    this.base = base;
    this.seed = seed >>> 0;
    this.map = map;
    this.recipe = recipe;
    this.world = world;
    this.tileSize = tileSize;
    this.budget = { ...WORLD_DEFAULTS, ...budget };
    this.onError = onError || (() => {});
    this.loaded = new Map();     // key -> GPU record (+ bytes)
    this.inflight = new Map();   // key -> {abort, tile}
    this.failed = new Map();     // key -> time of the failure (retried after a while)
    this.wanted = [];
    this.counters = { requested: 0, loaded: 0, aborted: 0, released: 0, failed: 0, maxInflight: 0, maxHeld: 0, maxBytes: 0 };
    this.bytes = 0;
    this.generation = 0;
    this.changed = true;         // tiles came or went since the last drawList (the page redraws then)
    this.eye = null;             // the eye of the last update
  }

  /** Drop everything (another seed, map or recipe). */
  reset(seed, map, recipe) {
    for (const r of this.inflight.values()) r.abort.abort();
    this.counters.aborted += this.inflight.size;
    this.inflight.clear();
    for (const g of this.loaded.values()) { this.world.release(g); this.counters.released++; }
    this.loaded.clear();
    this.failed.clear();
    this.bytes = 0;
    this.changed = true;
    this.seed = seed >>> 0;
    this.map = map;
    this.recipe = recipe;
    this.generation++;
  }

  _ancestor(t) {
    for (let l = t.level + 1; l <= MAX_LEVEL; l++) {
      const s = 2 ** (l - t.level);
      const g = this.loaded.get(`${l}/${Math.floor(t.tx / s)}/${Math.floor(t.ty / s)}`);
      if (g) return g;
    }
    return null;
  }

  _descendants(t) {
    const out = [];
    const s0 = 2 ** t.level;
    const x0 = t.tx * s0, y0 = t.ty * s0;
    for (const g of this.loaded.values()) {
      if (g.level >= t.level) continue;
      if (g.originTile[0] >= x0 && g.originTile[0] < x0 + s0 && g.originTile[1] >= y0 && g.originTile[1] < y0 + s0) out.push(g);
    }
    return out;
  }

  /** The GPU tiles to draw now (see the class comment). */
  drawList() {
    const standIns = new Set();
    const list = [];
    const missing = [];
    for (const t of this.wanted) {
      const g = this.loaded.get(t.key);
      if (!g) missing.push(t);
    }
    for (const t of missing) {
      const a = this._ancestor(t);
      if (a) standIns.add(a);
      else for (const d of this._descendants(t)) standIns.add(d);
    }
    // a stand-in ancestor hides the tiles inside it
    const hidden = (g) => {
      for (const s of standIns) {
        if (s.level <= g.level) continue;
        const S = 2 ** s.level;
        if (Math.floor(g.originTile[0] / S) * S === s.originTile[0] && Math.floor(g.originTile[1] / S) * S === s.originTile[1]) return true;
      }
      return false;
    };
    for (const t of this.wanted) {
      const g = this.loaded.get(t.key);
      if (g && !hidden(g)) list.push(g);
    }
    for (const s of standIns) if (!list.includes(s) && !hidden(s)) list.push(s);
    this.standIns = standIns;
    return list;
  }

  /** Recompute what is wanted for eye (world metres); start and abort requests; release tiles. */
  update(eye) {
    this.eye = eye.slice();
    const b = this.budget;
    let sel = selectTiles({ tileSize: this.tileSize, eye, view: b.view, lod: b.lod });
    if (!sel) {
      // more than MAX_TILES: say so once, and stream the nearest maxTiles of them meanwhile
      if (!this.tooMany) this.onError(new ApiError(`This view needs more than ${MAX_TILES} tiles: lower view= or raise lod= in the URL.`));
      this.tooMany = true;
      sel = selectTiles({ tileSize: this.tileSize, eye, view: b.view, lod: b.lod, maxLevel: MAX_LEVEL, max: MAX_TILES * 64 }) || [];
    } else {
      this.tooMany = false;
    }
    for (const t of sel) { t.key = tileKey(t); t.d = tileDistance(this.tileSize, eye, t); }
    sel.sort((a, c) => a.d - c.d);
    this.wanted = sel.slice(0, b.maxTiles);
    const want = new Set(this.wanted.map((t) => t.key));
    // abort requests out of range
    for (const [k, r] of this.inflight) {
      if (!want.has(k)) { r.abort.abort(); this.inflight.delete(k); this.counters.aborted++; }
    }
    // release loaded tiles neither wanted nor standing in
    this.drawList();
    for (const [k, g] of this.loaded) {
      if (!want.has(k) && !this.standIns.has(g)) {
        this.world.release(g);
        this.loaded.delete(k);
        this.bytes -= g.bytes;
        this.counters.released++;
        this.changed = true;
      }
    }
    // start requests, nearest first, within the budget
    const now = performance.now();
    for (const t of this.wanted) {
      if (this.inflight.size >= b.maxInflight) break;
      if (this.loaded.size + this.inflight.size >= b.maxTiles || this.bytes >= b.maxBytes) break;
      if (this.loaded.has(t.key) || this.inflight.has(t.key)) continue;
      const ft = this.failed.get(t.key);
      if (ft !== undefined && now - ft < 5000) continue;
      this._request(t);
    }
    this.counters.maxInflight = Math.max(this.counters.maxInflight, this.inflight.size);
    this.counters.maxHeld = Math.max(this.counters.maxHeld, this.loaded.size + this.inflight.size);
    this.counters.maxBytes = Math.max(this.counters.maxBytes, this.bytes);
  }

  _request(t) {
    const abort = new AbortController();
    const gen = this.generation;
    this.inflight.set(t.key, { abort, tile: t });
    this.counters.requested++;
    loadTile(this.base, this.seed, t, this.map, this.recipe, { signal: abort.signal }).then((data) => {
      if (gen !== this.generation || this.inflight.get(t.key)?.abort !== abort) return;   // aborted or reset
      this.inflight.delete(t.key);
      const g = this.world.upload(data);
      g.bytes = data.bytes;
      g.data = { height: data.height, cells: data.cells, spacing: data.spacing };   // for the walk camera's ground
      this.loaded.set(t.key, g);
      this.bytes += g.bytes;
      this.counters.loaded++;
      this.counters.maxBytes = Math.max(this.counters.maxBytes, this.bytes);
      this.changed = true;
      if (this.eye) this.update(this.eye);   // the next requests start now, not at the next frame
    }, (e) => {
      if (this.inflight.get(t.key)?.abort === abort) this.inflight.delete(t.key);
      if (e && e.name === 'AbortError') return;
      if (gen !== this.generation) return;
      this.failed.set(t.key, performance.now());
      this.counters.failed++;
      this.onError(e);
    });
  }

  /** Idle: every wanted tile loaded, nothing in flight. */
  get idle() {
    return this.inflight.size === 0 && this.wanted.every((t) => this.loaded.has(t.key));
  }

  /**
   * Ground height at world (x, y) from the finest loaded tile holding it
   * (the ground the page draws there), or null when none is loaded.
   */
  groundAt(x, y) {
    let best = null;
    for (const g of this.loaded.values()) {
      const s = g.size, ox = g.originTile[0] * g.tileSize, oy = g.originTile[1] * g.tileSize;
      if (x >= ox && x <= ox + s && y >= oy && y <= oy + s && (!best || g.level < best.g.level)) best = { g, ox, oy };
    }
    return best ? tileGroundHeight(best.g.data, x - best.ox, y - best.oy) : null;
  }
}

// ------------------------------------------------------------------ the mode

/**
 * World mode of the page: a walk camera, the tile streamer and the world
 * renderer over the page's Renderer. main.js creates it for ?world=1 and
 * calls draw() from its frame loop. The permalink keeps the camera:
 * ?world=1&x=&y=&z=&yaw=&pitch=&fly=1&view=&lod=.
 */
export class WorldMode {
  constructor({ base = '', renderer, params, seed, map, recipe, onError }) {
    const num = (k, d) => { const v = params && params.get(k); return v !== null && v !== undefined && v !== '' && Number.isFinite(Number(v)) ? Number(v) : d; };
    this.base = base;
    this.renderer = renderer;
    this.world = new WorldRenderer(renderer);
    const budget = {
      view: Math.min(Math.max(num('view', WORLD_DEFAULTS.view), 10), 4000),
      lod: Math.min(Math.max(num('lod', WORLD_DEFAULTS.lod), 1), 500),
      maxTiles: Math.min(Math.max(Math.round(num('tiles', WORLD_DEFAULTS.maxTiles)), 4), 512),
      maxBytes: Math.min(Math.max(num('mb', WORLD_DEFAULTS.maxBytes / 1048576), 8), 2048) * 1048576,
    };
    this.streamer = new TileStreamer({ base, seed, map, recipe, world: this.world, budget, onError });
    this.world.detail = budget.lod;   // small foliage near (docs/rendering.md, "Worlds")
    this.camera = new WalkCamera({
      eye: [num('x', 7.5), num('y', 7.5), num('z', 1.7)],
      yaw: num('yaw', Math.PI / 2), pitch: num('pitch', -0.12), walk: !(params && params.get('fly') === '1'),
    });
    this.anchor = null;
    this.last = null;
    this.frames = 0;
    this.ready = false;
    this.tileSize = 15;
  }

  /** Compile the world programs (after the renderer's assets) and learn the tile size from the recipe. */
  async start(recipeJson) {
    await this.world.init(this.base);
    this.setRecipe(recipeJson);
    this.ready = true;
  }

  setRecipe(recipeJson) {
    const e = recipeJson && recipeJson.extent;
    if (Array.isArray(e) && e[0] > 0) this.tileSize = e[0];
    this.streamer.tileSize = this.tileSize;
  }

  /** Another seed, map or recipe: every tile goes (GL objects deleted, requests aborted). */
  setSource(seed, map, recipe, recipeJson) {
    this.streamer.reset(seed, map, recipe);
    if (recipeJson) this.setRecipe(recipeJson);
    this.camera.grounded = false;
  }

  _anchorFor(eye) {
    const ex = Math.floor(eye[0] / this.tileSize), ey = Math.floor(eye[1] / this.tileSize);
    // kept while the eye stays within ANCHOR_STEP tiles of its cell
    if (!this.anchor || ex < this.anchor[0] - ANCHOR_STEP || ex >= this.anchor[0] + 2 * ANCHOR_STEP ||
        ey < this.anchor[1] - ANCHOR_STEP || ey >= this.anchor[1] + 2 * ANCHOR_STEP) {
      this.anchor = anchorOf(ex, ey);
    }
    return this.anchor;
  }

  /** One frame: move, stream, draw. dt from the frame clock, capped at 0.25 s (a slow frame is not a leap). */
  draw(now, width, height) {
    const dt = this.last === null ? 0 : Math.min(0.25, Math.max(0, (now - this.last) / 1000));
    this.last = now;
    const ground = (x, y) => this.streamer.groundAt(x, y);
    if (this.camera.moving) this.camera.step(dt, ground);
    else if (!this.camera.grounded) this.camera.settle(ground);
    return this.render(width, height);
  }

  /** Stream for the camera where it is and draw (no movement). */
  render(width, height) {
    const eye = this.camera.eye;
    this.streamer.update(eye);
    const list = this.streamer.drawList();
    this.streamer.changed = false;
    const cam = this.camera.camera(1.25 * Math.max(this.streamer.budget.view, 40));   // render.png's far plane
    if (!this.ready) return false;
    const ok = this.world.draw(list, cam, this._anchorFor(eye), width, height);
    if (ok) this.frames++;
    return ok && list.length > 0;
  }

  /** The permalink's camera keys. */
  urlParams(q) {
    const e = this.camera.eye, r = (v, d) => String(Math.round(v * 10 ** d) / 10 ** d);
    q.set('world', '1');
    q.set('x', r(e[0], 2));
    q.set('y', r(e[1], 2));
    if (!this.camera.walk) { q.set('z', r(e[2], 2)); q.set('fly', '1'); }
    q.set('yaw', r(this.camera.yaw, 3));
    q.set('pitch', r(this.camera.pitch, 3));
    // the budget when not the defaults
    const b = this.streamer.budget;
    if (b.view !== WORLD_DEFAULTS.view) q.set('view', String(b.view));
    if (b.lod !== WORLD_DEFAULTS.lod) q.set('lod', String(b.lod));
    if (b.maxTiles !== WORLD_DEFAULTS.maxTiles) q.set('tiles', String(b.maxTiles));
    if (b.maxBytes !== WORLD_DEFAULTS.maxBytes) q.set('mb', String(b.maxBytes / 1048576));
  }

  /** Move the camera by metres forward (along the heading when walking), as the keys do. */
  walk(forward, right = 0, up = 0) {
    this.camera.move(forward, right, up, (x, y) => this.streamer.groundAt(x, y));
  }

  /**
   * Test hook: draw now and read the frame back in the same task. Returns
   * {ok, ms (draw + finish), skyLow (share of sky pixels in the bottom 40 %
   * of the frame), skyTop (in the top 5 %), eye, ground (under the eye or
   * null), tiles drawn}.
   */
  probe(width, height) {
    const gl = this.renderer.gl;
    const t0 = performance.now();
    const ok = this.render(width, height);
    const px = new Uint8Array(width * height * 4);
    gl.readPixels(0, 0, width, height, gl.RGBA, gl.UNSIGNED_BYTE, px);
    const ms = performance.now() - t0;
    const sky = [SKY[0] * 255, SKY[1] * 255, SKY[2] * 255];
    const share = (r0, r1) => {   // rows counted from the bottom (GL order)
      let n = 0;
      for (let y = r0; y < r1; y++) {
        for (let x = 0; x < width; x++) {
          const i = (y * width + x) * 4;
          if (Math.abs(px[i] - sky[0]) <= 6 && Math.abs(px[i + 1] - sky[1]) <= 6 && Math.abs(px[i + 2] - sky[2]) <= 6) n++;
        }
      }
      return n / Math.max(1, (r1 - r0) * width);
    };
    const e = this.camera.eye;
    return {
      ok, ms, skyLow: share(0, Math.floor(height * 0.4)), skyTop: share(Math.ceil(height * 0.95), height),
      eye: e.slice(), ground: this.streamer.groundAt(e[0], e[1]), tiles: this.world.stats.tiles,
    };
  }

  /** For the overlay and the tests. */
  status() {
    const s = this.streamer;
    return {
      eye: this.camera.eye.slice(), walk: this.camera.walk, grounded: this.camera.grounded,
      loaded: s.loaded.size, inflight: s.inflight.size, wanted: s.wanted.length, bytes: s.bytes,
      idle: s.idle, counters: { ...s.counters }, budget: { ...s.budget }, glObjects: this.world.glObjects,
      drawn: { ...this.world.stats, instances: { ...this.world.stats.instances } }, frames: this.frames,
      anchor: this.anchor ? this.anchor.slice() : null,
    };
  }
}

/**
 * The page's World panel: the switch between scene and world mode (a
 * reload with or without ?world=1, keeping seed, map and recipe), and in
 * world mode the walk / fly choice. getWorld() gives the WorldMode or null.
 */
export function bindWorldPanel(getWorld, onChange = () => {}) {
  const on = document.getElementById('world-on'), walk = document.getElementById('world-walk');
  if (!on || !walk) return;
  const inWorld = new URLSearchParams(location.search).get('world') === '1';
  on.checked = inWorld;
  document.getElementById('world-walk-row').hidden = !inWorld;
  document.getElementById('world-hint').hidden = !inWorld;
  on.addEventListener('change', () => {
    const q = new URLSearchParams(location.search);
    const keep = new URLSearchParams();
    for (const k of ['seed', 'map', 'recipe']) if (q.has(k)) keep.set(k, q.get(k));
    if (on.checked) keep.set('world', '1');
    location.search = keep.toString();
  });
  walk.addEventListener('change', () => {
    const w = getWorld();
    if (!w) return;
    w.camera.walk = walk.checked;
    w.camera.grounded = false;
    onChange();
  });
  const w = getWorld();
  if (w) walk.checked = w.camera.walk;
}
