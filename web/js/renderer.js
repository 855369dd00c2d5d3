// renderer.js - the WebGL2 twin of render/ (the C renderer): same shader
// files (fetched from /assets/shaders/), same textures and models (from
// /assets/), same passes, uniforms, attribute layouts and GL state as
// docs/rendering.md describes. MSAA comes from the context (antialias: true).

import { matrices } from './camera.js';
import { fetchArrayBuffer, fetchText } from './api.js';
import { GLError, decodePng, floatTexture, makeProgram, solidTexture, textureFromBitmap } from './gl.js';
import { OBJ_FLOATS_PER_VERTEX, parseObj } from './obj.js';
import { KINDS } from './scene.js';

export const SKY = [186 / 255, 219 / 255, 222 / 255];

const TEXTURES = ['moss', 'soil', 'rock', 'bark', 'leaf_bush', 'leaf_shrub'];
const SHADERS = ['terrain.vert', 'terrain.frag', 'foliage.vert', 'foliage.frag'];

// Per kind, as draw_kind in render/ur_renderer.c (docs/rendering.md):
// albedo texture (null = 1x1 white), colour, alpha test, uv shift by world xy.
const KIND_LOOK = {
  sapling: { model: 'sapling', texture: null, color: [92 / 255, 63 / 255, 83 / 255, 1], alphaTest: 0, uvWorld: 0 },
  bush: { model: 'bush', texture: 'leaf_bush', color: [1, 1, 1, 1], alphaTest: 1, uvWorld: 1.6 },
  shrub: { model: 'shrub', texture: 'leaf_shrub', color: [1, 1, 1, 1], alphaTest: 1, uvWorld: 0 },
  tree: { model: 'tree', texture: 'bark', color: [1, 1, 1, 1], alphaTest: 0, uvWorld: 0 },
};

// Attribute locations (docs/rendering.md).
const LOC = { position: 0, normal: 1, uv: 2, model: 3 /* 3..6: mat4 columns */ };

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
    this.assets = null;
    this.scene = null;
    canvas.addEventListener('webglcontextlost', (e) => { e.preventDefault(); this.lost = true; });
  }

  /** Fetch shaders, textures and models once. onProgress(done, total). */
  async loadAssets(base, onProgress) {
    const gl = this.gl;
    const total = SHADERS.length + TEXTURES.length + KINDS.length;
    let done = 0;
    const step = (x) => { done++; onProgress && onProgress(done, total); return x; };
    const shaderSrc = {};
    const texBytes = {};
    const objText = {};
    await Promise.all([
      ...SHADERS.map(async (s) => { shaderSrc[s] = step(await fetchText(`${base}/assets/shaders/${s}`)); }),
      ...TEXTURES.map(async (t) => { texBytes[t] = step(await decodePng(await fetchArrayBuffer(`${base}/assets/textures/${t}.png`), t)); }),
      ...KINDS.map(async (k) => { objText[k] = step(await fetchText(`${base}/assets/models/${KIND_LOOK[k].model}.obj`)); }),
    ]);
    const progs = {
      terrain: makeProgram(gl, shaderSrc['terrain.vert'], shaderSrc['terrain.frag'], 'terrain'),
      foliage: makeProgram(gl, shaderSrc['foliage.vert'], shaderSrc['foliage.frag'], 'foliage'),
    };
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
      models[k] = { vbo, vertexCount: m.vertexCount, bounds: m.bounds };
    }
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
    this.white = solidTexture(gl, [255, 255, 255, 255]);
    this.assets = { progs, textures, models };
    this.foliageVaos = {};
    for (const k of KINDS) this.foliageVaos[k] = this._foliageVao(k);
  }

  _foliageVao(kind) {
    const gl = this.gl;
    const vao = gl.createVertexArray();
    const inst = gl.createBuffer();
    gl.bindVertexArray(vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.assets.models[kind].vbo);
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
    return { vao, inst, count: 0 };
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
    const idx = new Uint32Array((nx - 1) * (ny - 1) * 6);
    let k = 0;
    for (let b = 0; b + 1 < ny; b++) {
      for (let a = 0; a + 1 < nx; a++) {
        const v00 = b * nx + a, v10 = v00 + 1, v11 = v00 + nx + 1, v01 = v00 + nx;
        idx[k++] = v00; idx[k++] = v10; idx[k++] = v11;   // below the diagonal (a,b)-(a+1,b+1)
        idx[k++] = v00; idx[k++] = v11; idx[k++] = v01;   // above it
      }
    }
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    const vbo = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, vbo);
    gl.bufferData(gl.ARRAY_BUFFER, grid, gl.STATIC_DRAW);
    gl.enableVertexAttribArray(LOC.position);
    gl.vertexAttribPointer(LOC.position, 2, gl.FLOAT, false, 8, 0);
    const ibo = gl.createBuffer();
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, ibo);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, idx, gl.STATIC_DRAW);
    gl.bindVertexArray(null);
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
    return { vao, vbo, ibo, indexCount: idx.length, w, h, ex, ey };
  }

  /** Upload a scene (grids to R32F textures, instances to buffers). */
  setScene(s) {
    const gl = this.gl;
    const old = this.scene;
    let mesh = old && old.mesh;
    if (!mesh || mesh.w !== s.width || mesh.h !== s.height || mesh.ex !== s.extent[0] || mesh.ey !== s.extent[1]) {
      if (mesh) { gl.deleteVertexArray(mesh.vao); gl.deleteBuffer(mesh.vbo); gl.deleteBuffer(mesh.ibo); }
      mesh = this._terrainMesh(s.width, s.height, s.extent[0], s.extent[1]);
    }
    const tex = old ? old.tex : {};
    tex.height = floatTexture(gl, s.height_map, s.width, s.height, tex.height);
    tex.variant = floatTexture(gl, s.variant_map, s.width, s.height, tex.variant);
    tex.leaf = floatTexture(gl, s.leaf_layer_map, s.width, s.height, tex.leaf);
    for (const k of KINDS) {
      const f = this.foliageVaos[k];
      gl.bindBuffer(gl.ARRAY_BUFFER, f.inst);
      gl.bufferData(gl.ARRAY_BUFFER, s.foliage[k].matrices, gl.STATIC_DRAW);
      f.count = s.foliage[k].count;
    }
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
    this.scene = { mesh, tex, width: s.width, height: s.height, extent: s.extent.slice() };
  }

  _bindTex(unit, tex) {
    const gl = this.gl;
    gl.activeTexture(gl.TEXTURE0 + unit);
    gl.bindTexture(gl.TEXTURE_2D, tex);
  }

  _drawTerrain(viewProj, layer, a2c) {
    const gl = this.gl;
    const sc = this.scene;
    const { progs, textures } = this.assets;
    const u = progs.terrain.uniforms;
    gl.useProgram(progs.terrain.program);
    gl.uniformMatrix4fv(u.u_view_proj, false, viewProj);
    gl.uniform2i(u.u_grid, sc.width, sc.height);
    gl.uniform2f(u.u_extent, sc.extent[0], sc.extent[1]);
    gl.uniform1i(u.u_height, 0);
    gl.uniform1i(u.u_variant, 1);
    gl.uniform1i(u.u_moss, 2);
    gl.uniform1i(u.u_soil, 3);
    gl.uniform1i(u.u_rock, 4);
    gl.uniform1i(u.u_leaf, 5);
    gl.uniform1i(u.u_layer, layer);
    gl.uniform1i(u.u_alpha_to_coverage, a2c);
    this._bindTex(0, layer ? sc.tex.leaf : sc.tex.height);
    this._bindTex(1, sc.tex.variant);
    this._bindTex(2, textures.moss);
    this._bindTex(3, textures.soil);
    this._bindTex(4, textures.rock);
    this._bindTex(5, textures.leaf_bush);
    gl.bindVertexArray(sc.mesh.vao);
    gl.drawElements(gl.TRIANGLES, sc.mesh.indexCount, gl.UNSIGNED_INT, 0);
  }

  _drawKind(viewProj, kind, a2c) {
    const f = this.foliageVaos[kind];
    if (f.count <= 0) return;
    const gl = this.gl;
    const { progs, textures, models } = this.assets;
    const look = KIND_LOOK[kind];
    const u = progs.foliage.uniforms;
    gl.useProgram(progs.foliage.program);
    gl.uniformMatrix4fv(u.u_view_proj, false, viewProj);
    gl.uniform1f(u.u_uv_world, look.uvWorld);
    gl.uniform1i(u.u_albedo, 0);
    gl.uniform4fv(u.u_color, look.color);
    gl.uniform1i(u.u_alpha_test, look.alphaTest);
    gl.uniform1i(u.u_alpha_to_coverage, a2c && look.alphaTest ? 1 : 0);
    this._bindTex(0, look.texture ? textures[look.texture] : this.white);
    gl.bindVertexArray(f.vao);
    gl.drawArraysInstanced(gl.TRIANGLES, 0, models[kind].vertexCount, f.count);
  }

  /**
   * Draw one frame, pass for pass as draw_frame in render/ur_renderer.c:
   * clear to the sky; opaque trees and saplings (no culling); the ground
   * (back faces culled, CCW front); then with alpha writes off and
   * SAMPLE_ALPHA_TO_COVERAGE on: the leaf layer, bushes, shrubs.
   * Returns true when it was a complete frame (assets and scene present).
   */
  draw(cam, width, height) {
    const gl = this.gl;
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

    gl.disable(gl.CULL_FACE);
    this._drawKind(viewProj, 'tree', 0);
    this._drawKind(viewProj, 'sapling', 0);
    gl.enable(gl.CULL_FACE);
    this._drawTerrain(viewProj, 0, 0);
    gl.disable(gl.CULL_FACE);
    gl.colorMask(true, true, true, false);
    if (ms) gl.enable(gl.SAMPLE_ALPHA_TO_COVERAGE);
    this._drawTerrain(viewProj, 1, ms);
    this._drawKind(viewProj, 'bush', ms);
    this._drawKind(viewProj, 'shrub', ms);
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

