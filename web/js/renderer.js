// renderer.js - the WebGL2 twin of render/ (the C renderer): same shader
// files (fetched from /assets/shaders/), same textures and models (from
// /assets/), same passes, uniforms, attribute layouts and GL state as
// docs/rendering.md describes. MSAA comes from the context (antialias: true).

import { aoGround } from './ao.js';
import { fitGround, matrices } from './camera.js';
import { fetchArrayBuffer, fetchText } from './api.js';
import { GLError, decodePng, floatTexture, makeProgram, solidTexture, textureFromBitmap } from './gl.js';
import { OBJ_FLOATS_PER_VERTEX, parseObj } from './obj.js';
import { KINDS } from './scene.js';
import { MATERIALS, SHADER_DEFINES, SKY_RGB8 } from './constants.js';
import { LOD_MAX_PX, lodCellSums, lodGround, lodLeaf, lodLines } from './lod.js';

export const SKY = SKY_RGB8.map((c) => c / 255);   // assets/constants.json

const TEXTURES = ['moss', 'soil', 'rock', 'bark', 'leaf_bush', 'leaf_shrub'];
const SHADERS = ['terrain.vert', 'terrain.frag', 'foliage.vert', 'foliage.frag'];

// Per kind, as draw_kind in render/ur_renderer.c (docs/rendering.md), from
// assets/constants.json's "materials": albedo texture (null: untextured),
// colour (and the flat material's second colour, where the model's u is
// 1), foliage.frag variant (alpha tested leaves use the alpha-to-coverage
// variant when multisampled), uv shift by world xy, ambient occlusion (foot
// darkening, fade height in m, share of the ground's occlusion kept at the
// top), far level of detail (null: none; the sapling's stem).
export const KIND_LOOK = Object.freeze(Object.fromEntries(KINDS.map((k) => {
  const m = MATERIALS[k];
  return [k, Object.freeze({ model: k, texture: m.texture, color: [...m.color_rgb8.map((c) => c / 255), 1],
    color2: [...m.color2_rgb8.map((c) => c / 255), 1], variant: m.variant, uvWorld: m.uv_world, ao: m.ao, lod: m.lod })];
})));

// Foliage level of detail (UR_FOLIAGE_LOD_PX, UR_SAPLING_STEM_TRIANGLES and
// UR_SAPLING_TWIG_WIDTH in ur_renderer.c): a distant sapling, whose twigs
// (5.2 mm across times its scale) would be under half a pixel wide, draws
// only its stem, the model's first 15 triangles.
const FOLIAGE_LOD_PX = 0.5;

// The compile-time variants of the shaders (fp_defines and the terrain
// defines in ur_renderer.c; assets/constants.json's "shader_defines"),
// inserted after the #version line.
export const FOLIAGE_DEFINES = SHADER_DEFINES.foliage_frag;
export const TERRAIN_DEFINES = SHADER_DEFINES.terrain_frag;

// Leaf-layer cells drawn: those with a corner variant >= this (the start of
// terrain.frag's smoothstep(0.55, 0.75, variant) mask; UR_LEAF_MASK_MIN in
// ur_renderer.c). Elsewhere the layer is fully transparent.
const LEAF_MASK_MIN = Math.fround(0.55);

/** Pixels per unit of tangent: drawing-buffer height / (2 tan(fov_y / 2)), as focal_px in ur_renderer.c. */
function focalPx(cam, height) {
  return Math.fround(height / (2 * Math.tan(Math.fround(cam.fov_y_deg * 0.5 * Math.fround(3.14159265) / 180))));
}

/** GLSL source with a line inserted after the #version line. */
function withDefine(src, line) {
  const nl = src.indexOf('\n');
  return nl < 0 ? src : `${src.slice(0, nl + 1)}${line}\n${src.slice(nl + 1)}`;
}

/**
 * Model-space bounding sphere of a mesh as ur_renderer.c computes it: centre
 * of the bounding box, radius to the farthest vertex * 1.01 + 1 mm.
 */
export function boundingSphere(vertices, count) {
  const f = Math.fround;
  const lo = [1e30, 1e30, 1e30], hi = [-1e30, -1e30, -1e30];
  for (let v = 0; v < count; v++) {
    for (let c = 0; c < 3; c++) {
      const x = vertices[v * OBJ_FLOATS_PER_VERTEX + c];
      if (x < lo[c]) lo[c] = x;
      if (x > hi[c]) hi[c] = x;
    }
  }
  const center = [0, 1, 2].map((c) => f(0.5 * f(lo[c] + hi[c])));
  let r2 = 0;
  for (let v = 0; v < count; v++) {
    let d2 = 0;
    for (let c = 0; c < 3; c++) { const d = vertices[v * OBJ_FLOATS_PER_VERTEX + c] - center[c]; d2 += d * d; }
    if (d2 > r2) r2 = d2;
  }
  return { center, radius: f(Math.sqrt(r2) * 1.01 + 1e-3) };
}

/**
 * Frustum culling (Gribb & Hartmann planes of the view-projection matrix):
 * copy the matrices of the instances whose bounding sphere touches the
 * frustum into `out`, in their original order, and return how many. Only
 * instances that cannot be seen are dropped: the picture is unchanged.
 */
export function cullInstances(matrices, count, sphere, vp, out, lod = null) {
  const pl = [];
  for (let p = 0; p < 6; p++) {
    const axis = p >> 1, sign = p & 1 ? -1 : 1;
    const q = [0, 1, 2, 3].map((i) => vp[i * 4 + 3] + sign * vp[i * 4 + axis]);
    const l = Math.hypot(q[0], q[1], q[2]);
    pl.push(l > 0 ? q.map((x) => x / l) : q);
  }
  const [cx, cy, cz] = sphere.center;
  let n = 0;
  for (let k = 0; k < count; k++) {
    const o = k * 16;
    const a = matrices;
    const x = a[o] * cx + a[o + 4] * cy + a[o + 8] * cz + a[o + 12];
    const y = a[o + 1] * cx + a[o + 5] * cy + a[o + 9] * cz + a[o + 13];
    const z = a[o + 2] * cx + a[o + 6] * cy + a[o + 10] * cz + a[o + 14];
    let s2 = 0;
    for (let col = 0; col < 3; col++) {
      const l2 = a[o + col * 4] ** 2 + a[o + col * 4 + 1] ** 2 + a[o + col * 4 + 2] ** 2;
      if (l2 > s2) s2 = l2;
    }
    const rad = sphere.radius * Math.sqrt(s2);
    let inside = true;
    for (let p = 0; p < 6 && inside; p++) {
      if (pl[p][0] * x + pl[p][1] * y + pl[p][2] * z + pl[p][3] < -rad) inside = false;
    }
    if (!inside) continue;
    if (lod) {
      const dx = a[o + 12] - lod.eye[0], dy = a[o + 13] - lod.eye[1], dz = a[o + 14] - lod.eye[2];
      const detail = lod.k * Math.sqrt(s2);
      if (detail * detail < dx * dx + dy * dy + dz * dz) { lod.out.set(a.subarray(o, o + 16), 16 * lod.count++); continue; }
    }
    out.set(a.subarray(o, o + 16), 16 * n++);
  }
  return n;
}

// Attribute locations (docs/rendering.md).
const LOC = { position: 0, normal: 1, uv: 2, model: 3 /* 3..6: mat4 columns */ };

/**
 * Fetch and decode the shared assets: no GL needed, so this can run while
 * the WebGL context is being created. onProgress(done, total).
 * Resolves to {shaderSrc, texBytes (ImageBitmaps), objText}.
 */
export async function fetchAssets(base, onProgress) {
  const total = SHADERS.length + TEXTURES.length + KINDS.length;
  let done = 0;
  const step = (x) => { done++; onProgress && onProgress(done, total); return x; };
  const shaderSrc = {}, texBytes = {}, objText = {};
  await Promise.all([
    ...SHADERS.map(async (s) => { shaderSrc[s] = step(await fetchText(`${base}/assets/shaders/${s}`)); }),
    ...TEXTURES.map(async (t) => { texBytes[t] = step(await decodePng(await fetchArrayBuffer(`${base}/assets/textures/${t}.png`), t)); }),
    ...KINDS.map(async (k) => { objText[k] = step(await fetchText(`${base}/assets/models/${KIND_LOOK[k].model}.obj`)); }),
  ]);
  return { shaderSrc, texBytes, objText };
}

export class Renderer {
  constructor(canvas) {
    this.canvas = canvas;
    const gl = canvas.getContext('webgl2', {
      antialias: true, alpha: false, depth: true, stencil: false,
      premultipliedAlpha: false, preserveDrawingBuffer: false, powerPreference: 'high-performance',
    });
    if (!gl) throw new GLError('This browser has no WebGL2: Understory needs it to draw the scene.');
    this.gl = gl;
    this.samples = gl.getParameter(gl.SAMPLES);   // 4 with antialias: true (browser-chosen)
    this.stats = {};                              // instances drawn per kind in the last frame
    this.aoOn = true;                             // ambient occlusion (setAo)
    this.assets = null;
    this.scene = null;
    canvas.addEventListener('webglcontextlost', (e) => { e.preventDefault(); this.lost = true; });
  }

  /** Fetch shaders, textures and models once (fetchAssets), then upload them. */
  async loadAssets(files) {
    const gl = this.gl;
    const { shaderSrc, texBytes, objText } = await files;
    // Compile-time variants, as the C renderer builds them: the ground
    // (UR_GROUND: no discard, early depth test), the leaf layer (alpha to
    // coverage when multisampled), one foliage program per material kind.
    const leafDefine = this.samples > 1 ? TERRAIN_DEFINES.leaf_layer_multisampled : TERRAIN_DEFINES.leaf_layer;
    const progs = {
      ground: makeProgram(gl, shaderSrc['terrain.vert'], withDefine(shaderSrc['terrain.frag'], TERRAIN_DEFINES.ground), 'terrain (ground)'),
      leaf: makeProgram(gl, shaderSrc['terrain.vert'], withDefine(shaderSrc['terrain.frag'], leafDefine), 'terrain (leaf layer)'),
      foliage: {},
    };
    for (const [v, def] of Object.entries(FOLIAGE_DEFINES)) {
      progs.foliage[v] = makeProgram(gl, shaderSrc['foliage.vert'], withDefine(shaderSrc['foliage.frag'], def), `foliage (${v})`);
    }
    const textures = {};
    for (const t of TEXTURES) {
      textures[t] = textureFromBitmap(gl, texBytes[t], { alphaMask: t === 'leaf_bush' || t === 'leaf_shrub' }).texture;
      texBytes[t].close();
    }
    const models = {};
    for (const k of KINDS) {
      const m = parseObj(objText[k]);
      const vbo = gl.createBuffer();
      gl.bindBuffer(gl.ARRAY_BUFFER, vbo);
      gl.bufferData(gl.ARRAY_BUFFER, m.vertices, gl.STATIC_DRAW);
      models[k] = { vbo, vertexCount: m.vertexCount, bounds: m.bounds, sphere: boundingSphere(m.vertices, m.vertexCount),
        lod: KIND_LOOK[k].lod || null };
    }
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
    this.white = solidTexture(gl, [255, 255, 255, 255]);
    this.assets = { progs, textures, models };
    this.foliageVaos = {};
    for (const k of KINDS) {
      const inst = gl.createBuffer();
      this.foliageVaos[k] = { vao: this._foliageVao(models[k].vbo, inst), inst, count: 0 };
      models[k].vao = this.foliageVaos[k].vao;
    }
    this.active = { textures, models };   // what draw uses: the built-in assets or a pack's (usePack)
  }

  /**
   * Draw with an asset pack from the next frame on (packs.js uploadPack;
   * null: the built-in assets), as ur_renderer_use_assets: the slots the
   * pack names replace the built-in textures and models, the others stay.
   * A pack's sapling has no stem-first layout, so no far level of detail.
   */
  usePack(gpu) {
    const b = this.assets;
    const textures = { ...b.textures }, models = { ...b.models };
    if (gpu) {
      Object.assign(textures, gpu.textures);
      for (const [k, m] of Object.entries(gpu.models)) {
        if (!m.vao) {
          m.vao = this._foliageVao(m.vbo, this.foliageVaos[k].inst);
          m.sphere = boundingSphere(m.vertices, m.vertexCount);
          m.lod = null;
        }
        models[k] = m;
      }
    }
    this.active = { textures, models };
    this.pack = gpu;
  }

  /** A model's vertex array: its vertices (attributes 0-2) and the kind's instance buffer (3-6). */
  _foliageVao(vbo, inst) {
    const gl = this.gl;
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, vbo);
    const stride = OBJ_FLOATS_PER_VERTEX * 4;
    gl.enableVertexAttribArray(LOC.position);
    gl.vertexAttribPointer(LOC.position, 3, gl.FLOAT, false, stride, 0);
    gl.enableVertexAttribArray(LOC.normal);
    gl.vertexAttribPointer(LOC.normal, 3, gl.FLOAT, false, stride, 12);
    gl.enableVertexAttribArray(LOC.uv);
    gl.vertexAttribPointer(LOC.uv, 2, gl.FLOAT, false, stride, 24);
    gl.bindBuffer(gl.ARRAY_BUFFER, inst);
    for (let c = 0; c < 4; c++) {
      gl.enableVertexAttribArray(LOC.model + c);
      gl.vertexAttribPointer(LOC.model + c, 4, gl.FLOAT, false, 64, c * 16);
      gl.vertexAttribDivisor(LOC.model + c, 1);
    }
    gl.bindVertexArray(null);
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
    return vao;
  }

  /**
   * The terrain mesh of the contract (ug_ground_height in gen/ug.h): a vertex
   * at every texel centre plus a border ring at 0 and extent, each cell split
   * along the diagonal (i, j)-(i+1, j+1). The vertex attribute is the grid
   * index (a, b), 0..W+1 x 0..H+1; terrain.vert turns it into world x, y and
   * fetches the height (docs/rendering.md).
   */
  _terrainMesh(w, h, ex, ey) {
    const gl = this.gl;
    const nx = w + 2, ny = h + 2;
    const grid = new Float32Array(nx * ny * 2);
    for (let b = 0; b < ny; b++) for (let a = 0; a < nx; a++) { grid[(b * nx + a) * 2] = a; grid[(b * nx + a) * 2 + 1] = b; }
    // index lists are built per frame (_terrainLists): the full grid's cells,
    // coarser where they are small on screen
    const idx = new Uint32Array((nx - 1) * (ny - 1) * 6);
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    const vbo = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, vbo);
    gl.bufferData(gl.ARRAY_BUFFER, grid, gl.STATIC_DRAW);
    gl.enableVertexAttribArray(LOC.position);
    gl.vertexAttribPointer(LOC.position, 2, gl.FLOAT, false, 8, 0);
    const ibo = gl.createBuffer();
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, ibo);
    // the leaf layer: same vertices, its own index buffer
    const leafVao = gl.createVertexArray();
    gl.bindVertexArray(leafVao);
    gl.bindBuffer(gl.ARRAY_BUFFER, vbo);
    gl.enableVertexAttribArray(LOC.position);
    gl.vertexAttribPointer(LOC.position, 2, gl.FLOAT, false, 8, 0);
    const leafIbo = gl.createBuffer();
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, leafIbo);
    gl.bindVertexArray(null);
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
    return {
      vao, vbo, ibo, indexCount: 0, leafVao, leafIbo, leafIndexCount: 0, w, h, ex, ey,
      idx, lines: new Uint32Array(nx + ny), leafSum: new Uint32Array(nx * ny),
    };
  }

  /**
   * Leaf-layer cells: those where some corner (clamped to the grid) has
   * variant >= LEAF_MASK_MIN, as leaf_cells() in ur_renderer.c, kept as
   * prefix sums (lodCellSums) so each frame's coarse cells test in O(1).
   * Skipped cells would be fully transparent.
   */
  _leafCells(mesh, variant, w, h) {
    const flag = new Uint8Array((w + 1) * (h + 1));
    for (let b = 0; b <= h; b++) {
      for (let a = 0; a <= w; a++) {
        let mx = 0;
        for (let k = 0; k < 4; k++) {
          const i = Math.min(Math.max(a + (k & 1) - 1, 0), w - 1);
          const j = Math.min(Math.max(b + (k >> 1) - 1, 0), h - 1);
          const v = variant[j * w + i];
          if (v > mx) mx = v;
        }
        flag[b * (w + 1) + a] = mx >= LEAF_MASK_MIN ? 1 : 0;
      }
    }
    lodCellSums(flag, w, h, mesh.leafSum);
  }

  /**
   * This frame's ground and leaf-layer index lists (terrain_lists in
   * ur_renderer.c): the tensor grid of the lines lodLines keeps along x and
   * y for this eye and focal length in pixels (focalPx).
   */
  _terrainLists(cam, focal) {
    const gl = this.gl;
    const sc = this.scene, mesh = sc.mesh, w = sc.width, h = sc.height;
    const xl = mesh.lines.subarray(0, w + 2), yl = mesh.lines.subarray(w + 2);
    const nx = lodLines(w, sc.extent[0], cam.eye[0], focal, LOD_MAX_PX, xl);
    const ny = lodLines(h, sc.extent[1], cam.eye[1], focal, LOD_MAX_PX, yl);
    let n = lodGround(xl, nx, yl, ny, w, mesh.idx);
    gl.bindVertexArray(mesh.vao);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, n ? mesh.idx.subarray(0, n) : new Uint32Array(1), gl.STREAM_DRAW);
    mesh.indexCount = n;
    n = lodLeaf(xl, nx, yl, ny, w, mesh.leafSum, mesh.idx);
    gl.bindVertexArray(mesh.leafVao);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, n ? mesh.idx.subarray(0, n) : new Uint32Array(1), gl.STREAM_DRAW);
    mesh.leafIndexCount = n;
    gl.bindVertexArray(null);
  }

  /** Upload a scene (grids to R32F textures, instances to buffers). */
  setScene(s) {
    const gl = this.gl;
    const old = this.scene;
    let mesh = old && old.mesh;
    if (!mesh || mesh.w !== s.width || mesh.h !== s.height || mesh.ex !== s.extent[0] || mesh.ey !== s.extent[1]) {
      if (mesh) {
        gl.deleteVertexArray(mesh.vao); gl.deleteVertexArray(mesh.leafVao);
        gl.deleteBuffer(mesh.vbo); gl.deleteBuffer(mesh.ibo); gl.deleteBuffer(mesh.leafIbo);
      }
      mesh = this._terrainMesh(s.width, s.height, s.extent[0], s.extent[1]);
    }
    const tex = old ? old.tex : {};
    tex.height = floatTexture(gl, s.height_map, s.width, s.height, tex.height);
    tex.variant = floatTexture(gl, s.variant_map, s.width, s.height, tex.variant);
    tex.leaf = floatTexture(gl, s.leaf_layer_map, s.width, s.height, tex.leaf);
    tex.ao = floatTexture(gl, aoGround(s.height_map, s.width, s.height, s.extent, s.foliage), s.width, s.height, tex.ao);
    this._leafCells(mesh, s.variant_map, s.width, s.height);
    for (const k of KINDS) {
      // kept on the CPU: each frame uploads the instances in view (cullInstances)
      const f = this.foliageVaos[k];
      f.count = s.foliage[k].count;
      f.matrices = s.foliage[k].matrices;
      f.visible = new Float32Array(f.count * 16);
      f.visibleFar = new Float32Array(KIND_LOOK[k].lod ? f.count * 16 : 0);   // far LOD only for the built-in sapling
    }
    this.scene = { mesh, tex, width: s.width, height: s.height, extent: s.extent.slice(), heightMap: s.height_map };
  }

  /** Ambient occlusion on or off for the next frames (ur_renderer_set_ao). */
  setAo(on) {
    this.aoOn = !!on;
  }

  /**
   * The camera as draw() uses it (ur_renderer_camera): the ground rule of its
   * `fit` bits applied to the scene on the GPU (fitGround); the camera itself
   * when there is no scene.
   */
  camera(cam) {
    const sc = this.scene;
    if (!sc || !cam.fit) return cam;
    return fitGround(cam, sc.heightMap, sc.width, sc.height, sc.extent);
  }

  _bindTex(unit, tex) {
    const gl = this.gl;
    gl.activeTexture(gl.TEXTURE0 + unit);
    gl.bindTexture(gl.TEXTURE_2D, tex);
  }

  _drawTerrain(viewProj, layer) {
    const gl = this.gl;
    const sc = this.scene;
    const { progs } = this.assets;
    const { textures } = this.active;
    if (layer === 1 && sc.mesh.leafIndexCount === 0) return;
    const prog = layer ? progs.leaf : progs.ground;
    const u = prog.uniforms;
    gl.useProgram(prog.program);
    gl.uniformMatrix4fv(u.u_view_proj, false, viewProj);
    gl.uniform2i(u.u_grid, sc.width, sc.height);
    gl.uniform2f(u.u_extent, sc.extent[0], sc.extent[1]);
    gl.uniform1i(u.u_height, 0);
    gl.uniform1i(u.u_variant, 1);
    gl.uniform1i(u.u_moss, 2);
    gl.uniform1i(u.u_soil, 3);
    gl.uniform1i(u.u_rock, 4);
    gl.uniform1i(u.u_leaf, 5);
    gl.uniform1i(u.u_ao, 6);
    gl.uniform1f(u.u_ao_on, this.aoOn ? 1 : 0);
    this._bindTex(6, sc.tex.ao);
    this._bindTex(0, layer ? sc.tex.leaf : sc.tex.height);
    this._bindTex(1, sc.tex.variant);
    this._bindTex(2, textures.moss);
    this._bindTex(3, textures.soil);
    this._bindTex(4, textures.rock);
    this._bindTex(5, textures.leaf_bush);
    gl.bindVertexArray(layer ? sc.mesh.leafVao : sc.mesh.vao);
    gl.drawElements(gl.TRIANGLES, layer ? sc.mesh.leafIndexCount : sc.mesh.indexCount, gl.UNSIGNED_INT, 0);
  }

  _instanceOffset(first) {
    const gl = this.gl;
    for (let c = 0; c < 4; c++) gl.vertexAttribPointer(LOC.model + c, 4, gl.FLOAT, false, 64, first * 64 + c * 16);
  }

  _drawKind(viewProj, kind, cam, focal) {
    const f = this.foliageVaos[kind];
    this.stats[kind] = 0;
    if (f.count <= 0) return;
    const gl = this.gl;
    const { progs } = this.assets;
    const { textures, models } = this.active;
    const look = KIND_LOOK[kind];
    const model = models[kind];
    const lod = model.lod ? { eye: cam.eye, k: model.lod.detail * focal / FOLIAGE_LOD_PX, out: f.visibleFar, count: 0 } : null;
    const visible = cullInstances(f.matrices, f.count, model.sphere, viewProj, f.visible, lod);
    const far = lod ? lod.count : 0;
    this.stats[kind] = visible + far;
    if (visible + far === 0) return;
    // one upload: the near instances, then the far ones
    if (far) f.visible.set(f.visibleFar.subarray(0, far * 16), visible * 16);
    gl.bindBuffer(gl.ARRAY_BUFFER, f.inst);
    gl.bufferData(gl.ARRAY_BUFFER, f.visible.subarray(0, (visible + far) * 16), gl.STREAM_DRAW);
    const variant = look.variant === 'alpha_test' && this.samples > 1 ? 'alpha_to_coverage' : look.variant;
    const prog = progs.foliage[variant];
    const u = prog.uniforms;
    gl.useProgram(prog.program);
    gl.uniformMatrix4fv(u.u_view_proj, false, viewProj);
    gl.uniform1f(u.u_uv_world, look.uvWorld);
    gl.uniform1i(u.u_albedo, 0);
    gl.uniform4fv(u.u_color, look.color);
    gl.uniform4fv(u.u_color2, look.color2);
    gl.uniform1i(u.u_ao, 1);
    // world tiles (world.js, no scene) have no ambient-occlusion grid: off, as in C (ur_rhook_draw_instances)
    const sc = this.scene && !cam.world ? this.scene : null;
    gl.uniform1f(u.u_ao_on, this.aoOn && sc ? 1 : 0);
    gl.uniform3fv(u.u_ao_kind, look.ao);
    gl.uniform2i(u.u_grid, sc ? sc.width : 1, sc ? sc.height : 1);
    gl.uniform2f(u.u_extent, sc ? sc.extent[0] : 1, sc ? sc.extent[1] : 1);
    this._bindTex(1, sc ? sc.tex.ao : this.white);
    this._bindTex(0, look.texture ? textures[look.texture] : this.white);
    gl.bindVertexArray(model.vao);
    if (visible) gl.drawArraysInstanced(gl.TRIANGLES, 0, model.vertexCount, visible);
    if (far) {
      // no base instance in WebGL2: point the instance attributes past the near ones
      this._instanceOffset(visible);
      gl.drawArraysInstanced(gl.TRIANGLES, 0, model.lod.triangles * 3, far);
      this._instanceOffset(0);
    }
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
  }

  /**
   * Draw one frame, pass for pass as draw_frame in render/ur_renderer.c:
   * clear to the sky; this frame's terrain lists; with back faces culled
   * (CCW front) the opaque trees, saplings and the ground; then, culling
   * off, alpha writes off and SAMPLE_ALPHA_TO_COVERAGE on: the leaf layer,
   * bushes, shrubs.
   * Returns true when it was a complete frame (assets and scene present).
   */
  draw(camIn, width, height) {
    const gl = this.gl;
    const cam = this.camera(camIn);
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
    if (!this.assets || !this.scene || this.lost) return false;
    const { viewProj } = matrices(cam, width, height);
    const ms = this.samples > 1 ? 1 : 0;
    gl.enable(gl.DEPTH_TEST);
    gl.depthFunc(gl.LESS);
    gl.frontFace(gl.CCW);
    gl.cullFace(gl.BACK);
    gl.disable(gl.SAMPLE_ALPHA_TO_COVERAGE);

    const focal = focalPx(cam, height);
    this._terrainLists(cam, focal);
    gl.enable(gl.CULL_FACE);
    this._drawKind(viewProj, 'tree', cam, focal);
    this._drawKind(viewProj, 'sapling', cam, focal);
    this._drawTerrain(viewProj, 0);
    gl.disable(gl.CULL_FACE);
    gl.colorMask(true, true, true, false);
    if (ms) gl.enable(gl.SAMPLE_ALPHA_TO_COVERAGE);
    this._drawTerrain(viewProj, 1);
    this._drawKind(viewProj, 'bush', cam, focal);
    this._drawKind(viewProj, 'shrub', cam, focal);
    gl.disable(gl.SAMPLE_ALPHA_TO_COVERAGE);
    gl.colorMask(true, true, true, true);
    gl.bindVertexArray(null);
    gl.useProgram(null);
    return true;
  }

  /** Wait for the GPU to finish (for timings). */
  finish() {
    const px = new Uint8Array(4);
    this.gl.readPixels(0, 0, 1, 1, this.gl.RGBA, this.gl.UNSIGNED_BYTE, px);
  }
}

