// test_modules.mjs - the page's pure modules under node, no browser:
// OBJ parser, mip chain, manifest reader, camera and its ground rule,
// ambient occlusion. Fast; label `web`.
// Where the server is available (UNDERSTORY_BIN), the real models and
// manifest are parsed too; with UNDERSTORY_CAMERA_BIN / UNDERSTORY_AO_BIN
// (tests/render), the camera rule and the occlusion grid of real scenes are
// compared bit for bit with the C renderer's.

import { check, startServer } from './lib.mjs';
import { parseObj, ObjError } from '../../web/js/obj.js';
import { mipChain } from '../../web/js/mips.js';
import { readManifest, KINDS } from '../../web/js/scene.js';
import { FIT_EYE, FIT_TARGET, bobOffset, cameraFromManifest, fitGround, groundHeight, matrices, referenceAt } from '../../web/js/camera.js';
import { aoGround } from '../../web/js/ao.js';
import { boundingSphere, cullInstances } from '../../web/js/renderer.js';
import { LOD_MAX_STEP, lodCellSums, lodGround, lodLeaf, lodLines } from '../../web/js/lod.js';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import pngjs from 'pngjs';
import os from 'node:os';
import path from 'node:path';

const { PNG } = pngjs;

let failed = 0, passed = 0;
async function t(name, fn) {
  try { await fn(); passed++; } catch (e) { failed++; console.log(`not ok - ${name}: ${e.stack || e}`); }
}
const throws = (fn, re, what) => {
  try { fn(); } catch (e) { check(re.test(e.message), `${what}: "${e.message}"`); return; }
  check(false, `${what}: expected an error`);
};

await t('obj', () => {
  const m = parseObj('# c\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\nf -3/-2/-1 4/2/1 -2/3/1\n');
  check(m.vertexCount === 6 && m.triangleCount === 2, 'two triangles, six vertices, negative indices');
  check(m.vertices.length === 48, '8 floats per vertex');
  check(m.vertices[8 + 0] === 1 && m.vertices[8 + 6] === 1 && m.vertices[8 + 5] === 1, 'second vertex: position 1,0,0, normal z, uv 1,0');
  const q = parseObj('v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n');
  check(q.triangleCount === 2, 'a quad is split into a fan of 2 triangles');
  check(q.vertices[3] === 0 && q.vertices[4] === 0 && q.vertices[5] === 1, 'missing normals = face normal (0,0,1)');
  throws(() => parseObj('v 0 0 0\nf 1 2 3\n'), /index 2 out of range/, 'out-of-range index');
  throws(() => parseObj('v 0 0 x\n'), /line 1: bad vertex/, 'bad number');
  throws(() => parseObj('v 0 0 0\nf 1 1\n'), /fewer than 3/, 'short face');
  throws(() => parseObj('v 0 0 0\nf 0 1 1\n'), /bad vertex index "0"/, 'zero index');
  throws(() => parseObj('# nothing\n'), /no faces/, 'no faces');
  check(ObjError.prototype instanceof Error, 'ObjError is an Error');
});

await t('lod', () => {
  // every line kept with the bound off; ends, order and power-of-two steps otherwise
  const l = new Uint32Array(258);
  check(lodLines(256, 15, 1, 565, 0, l) === 258 && l[257] === 257, 'bound 0 keeps all 258 lines');
  const n = lodLines(256, 15, 1.08, 565.09, 16, l);
  check(n > 2 && n < 258 && l[0] === 0 && l[n - 1] === 257, `reference camera: ${n} lines, ends kept`);
  for (let i = 0; i + 1 < n; i++) {
    const s = l[i + 1] - l[i];
    check(s >= 1 && s <= LOD_MAX_STEP && ((s & (s - 1)) === 0 || l[i + 1] === 257), `step ${s} at ${l[i]}`);
  }
  // tensor grid: (nx-1)(ny-1) cells; leaf cells from prefix sums
  const idx = new Uint32Array(257 * 257 * 6);
  check(lodGround(l, n, l, n, 256, idx) === (n - 1) * (n - 1) * 6, 'ground index count');
  const flag = new Uint8Array(257 * 257); flag[3 * 257 + 5] = 1;
  const sum = new Uint32Array(258 * 258);
  lodCellSums(flag, 256, 256, sum);
  check(lodLeaf(l, n, l, n, 256, sum, idx) === 6, 'one flagged cell: one coarse leaf cell');
  check(idx[0] <= 3 * 258 + 5 && idx[2] >= 4 * 258 + 6, 'the coarse cell encloses the flagged one');
  // the same lines as render/ur_lod.c (binary32 arithmetic on both sides)
  const bin = process.env.UNDERSTORY_LOD_BIN;
  if (bin) {
    const cases = [[256, 15, 1.0841471, 565.0883, 16], [256, 15, 1.0272790, 565.0883, 16], [256, 15, -3, 800, 8],
      [256, 15, 7.5, 300, 32], [256, 15, 20, 1131.2, 16], [100, 3.7, 0.3, 565, 16], [1, 1, 5, 565, 16],
      [512, 15, 14.99, 2000, 12]];
    for (const c of cases) {
      const want = execFileSync(bin, ['--lines', ...c.map(String)], { encoding: 'utf8' }).trim();
      const buf = new Uint32Array(c[0] + 2);
      const got = Array.from(buf.subarray(0, lodLines(c[0], c[1], c[2], c[3], c[4], buf))).join(' ');
      check(got === want, `lodLines(${c.join(', ')}) = ur_lod_lines: ${got.slice(0, 60)}... vs ${want.slice(0, 60)}...`);
    }
  }
});

await t('mips', () => {
  // 2x2 -> 1x1: alpha-weighted colour, mean alpha
  const a = new Uint8Array([255, 0, 0, 255, 0, 0, 255, 0, 0, 255, 0, 255, 0, 0, 0, 0]);
  const l = mipChain(a, 2, 2, false);
  check(l.length === 1 && l[0].width === 1 && l[0].height === 1, '2x2 has one more level, 1x1');
  check(l[0].data[0] === 128 && l[0].data[1] === 128 && l[0].data[2] === 0 && l[0].data[3] === 128,
    `alpha-weighted: transparent blue does not bleed (${Array.from(l[0].data)})`);
  const z = mipChain(new Uint8Array([10, 20, 30, 0, 30, 40, 50, 0, 50, 60, 70, 0, 70, 80, 90, 0]), 2, 2, false);
  check(Array.from(z[0].data).join() === '40,50,60,0', 'fully transparent block takes the plain mean');
  const c = mipChain(new Uint8Array(8 * 4 * 4).fill(200), 8, 4, false);
  check(c.map((x) => `${x.width}x${x.height}`).join(' ') === '4x2 2x1 1x1', 'non-square chain 8x4 -> 4x2 2x1 1x1');
  // alpha mask: one opaque texel in each 2x2 block (25 % pass the cut). Plain
  // averaging gives alpha 64 everywhere below level 0 (nothing passes); the
  // masked chain rescales alpha so at least 25 % still pass at every level.
  const n = 16, img = new Uint8Array(n * n * 4);
  for (let y = 0; y < n; y++) for (let x = 0; x < n; x++) img.set([0, 200, 0, x % 2 === 0 && y % 2 === 0 ? 255 : 0], (y * n + x) * 4);
  const plain = mipChain(img, n, n, false), masked = mipChain(img, n, n, true);
  const pass = (lv) => { let p = 0; for (let i = 0; i < lv.width * lv.height; i++) if (lv.data[i * 4 + 3] >= 127.5) p++; return p / (lv.width * lv.height); };
  check(plain[0].data[3] === 64 && pass(plain[0]) === 0, 'plain: level 1 alpha 64, nothing passes the cut');
  check(masked.every((lv) => pass(lv) >= 0.25), `masked: coverage kept at every level (${masked.map(pass).join(',')})`);
  check(masked[0].data[1] === 200 && masked[0].data[0] === 0, 'masked: colour from the opaque texel only');
});

await t('manifest', () => {
  const base = 'http://h/v1/scenes/13';
  const grid = (u) => ({ width: 4, height: 2, format: 'float32le', bytes: 32, url: u });
  const m = {
    extent: [15, 15],
    grids: { height: grid('/a/h'), variant: grid('v'), leaf_layer: grid('/a/l') },
    foliage: KINDS.map((k, i) => ({ kind: k, count: i * 3, stride: 64, url: `/i/${k}` })),
    camera: { eye: [1, 1, 2], target: [3.5, 3.5, 0.3], up: [0, 0, 1], fov_y_deg: 65, near: 0.1, far: 50 },
  };
  const r = readManifest(m, base);
  check(r.width === 4 && r.height === 2 && r.extent[0] === 15, 'grid size and extent');
  check(r.urls['height.f32'] === 'http://h/a/h' && r.urls['variant.f32'] === 'http://h/v1/scenes/v', 'urls resolve against the manifest url');
  check(r.counts.tree === 9 && r.urls['instances/tree.bin'] === 'http://h/i/tree', 'counts and instance urls');
  const bad = (mut, re, what) => { const c = structuredClone(m); mut(c); throws(() => readManifest(c, base), re, what); };
  bad((c) => { delete c.extent; }, /extent/, 'no extent');
  bad((c) => { c.grids.variant.width = 5; }, /variant is 5x2/, 'grid size mismatch');
  bad((c) => { c.grids.height.width = 4096; }, /width must be an integer in \[1, 2048\]/, 'grid over the limit');
  bad((c) => { c.foliage[1].count = -1; }, /bush count/, 'negative count');
  bad((c) => { c.foliage[3].count = 1e9; }, /tree count/, 'count over UG_MAX_INSTANCES');
  bad((c) => { c.foliage.pop(); }, /no foliage entry for tree/, 'missing kind');
  bad((c) => { c.foliage[0].kind = 'fern'; }, /unknown foliage kind "fern"/, 'unknown kind');
  bad((c) => { c.grids.height.format = 'float16'; }, /not float32le/, 'wrong format');
  throws(() => readManifest([], base), /not a JSON object/, 'array manifest');
});

await t('camera', () => {
  const f = Math.fround;
  const o = bobOffset(0);
  check(o[0] === f(f(0.1) * f(Math.sin(1))) && o[2] === f(f(0.05) * f(Math.sin(3))), 'bob at t=0 = amplitude * sin(phase) in float32');
  const c = cameraFromManifest({ camera: { eye: [2, 2, 3], near: 0.5, bob: { amplitude: [0, 0, 0] } } });
  check(c.eye[0] === 2 && c.near_z === 0.5 && c.far_z === 50 && c.fov_y_deg === 65, 'manifest camera fields override, others default');
  const r = referenceAt(c, 7, true);
  check(r.eye[0] === 2 && r.eye[2] === 3, 'zero amplitude: no bob');
  const ref = referenceAt(cameraFromManifest(null), 0, false);
  const { viewProj } = matrices(ref, 1280, 720);
  // the target projects to the centre of the screen
  const p = [3.5, 3.5, 0.3, 1], q = [0, 0, 0, 0];
  for (let row = 0; row < 4; row++) for (let k = 0; k < 4; k++) q[row] += viewProj[k * 4 + row] * p[k];
  check(Math.abs(q[0] / q[3]) < 1e-6 && Math.abs(q[1] / q[3]) < 1e-6, 'the target projects to the screen centre');
});

await t('camera rule', () => {
  const f = Math.fround;
  // a flat grid at 3 m: eye and target raised to 3 + 1.2 and 3 + 0.1
  const hm = new Float32Array(16 * 16).fill(3);
  const ref = referenceAt(cameraFromManifest(null), 0, true);
  check(ref.fit === (FIT_EYE | FIT_TARGET), 'the reference camera has both ground-rule bits');
  const c = fitGround(ref, hm, 16, 16, [15, 15]);
  check(c.eye[2] === f(3 + f(1.2)) && c.target[2] === f(3 + f(0.1)), `raised to the clearances (${c.eye[2]}, ${c.target[2]})`);
  check(c.eye[0] === ref.eye[0] && c.target[1] === ref.target[1] && ref.eye[2] !== c.eye[2], 'x, y kept; the input untouched');
  const explicit = fitGround({ ...ref, fit: 0 }, hm, 16, 16, [15, 15]);
  check(explicit.eye[2] === ref.eye[2] && explicit.target[2] === ref.target[2], 'fit 0: as given');
  const low = fitGround(ref, new Float32Array(256).fill(-5), 16, 16, [15, 15]);
  check(low.eye[2] === ref.eye[2] && low.target[2] === ref.target[2], 'low ground: nothing moves');
  // the mesh's triangles: on a slope along x the height is linear
  const slope = new Float32Array(16 * 16);
  for (let j = 0; j < 16; j++) for (let i = 0; i < 16; i++) slope[j * 16 + i] = 0.5 * i;
  const g = groundHeight(slope, 16, 16, [16, 16], 4.5, 7.25);
  check(Math.abs(g - 2.0) < 1e-6, `ground on a slope ${g}`);
  // the same bits as ur_camera_fit_ground on real scenes (default map, a red = 1 map)
  const bin = process.env.UNDERSTORY_CAMERA_BIN, us = process.env.UNDERSTORY_BIN;
  if (!bin || !us) { console.log('(no UNDERSTORY_CAMERA_BIN: C comparison skipped)'); return; }
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'ur-fit-'));
  try {
    execFileSync(us, ['generate', '--seed', '13', '--out', path.join(tmp, 'def')]);
    // a map whose red channel is 1 everywhere: 2 m of base height under the eye
    const png = new PNG({ width: 16, height: 16 });
    for (let i = 0; i < 256; i++) png.data.set([255, 128, 40, 255], i * 4);
    fs.writeFileSync(path.join(tmp, 'red.png'), PNG.sync.write(png));
    execFileSync(us, ['generate', '--seed', '13', '--map', path.join(tmp, 'red.png'), '--out', path.join(tmp, 'red')]);
    const dirs = ['def', 'red'];
    for (const d of dirs) {
      const buf = fs.readFileSync(path.join(tmp, d, 'height.f32'));
      const h = new Float32Array(buf.buffer, buf.byteOffset, buf.length / 4);
      const cams = [
        [ref.eye, ref.target, 3], [[1, 1, -3], [3.5, 3.5, -1], 3], [[1, 1, -3], [3.5, 3.5, -1], 1],
        [[14.2, 13.9, 0.1], [7.3, 7.7, -2], 2], [[-2, 20, 0], [7.5, 7.5, 0], 3], [[0.03, 7.41, 1.7], [14.99, 0.01, 0.2], 3],
      ];
      for (const [eye, target, fit] of cams) {
        const want = execFileSync(bin, ['--fit', path.join(tmp, d, 'height.f32'), '256', '256', '15', '15',
          ...eye.map(String), ...target.map(String), String(fit)], { encoding: 'utf8' }).trim();
        const got = fitGround({ eye: eye.map(f), target: target.map(f), fit }, h, 256, 256, [15, 15]);
        const gs = [...got.eye, ...got.target].map((v) => Number(f(v).toPrecision(9))).join(' ');
        const ws = want.split(' ').map((v) => Number(Number(v).toPrecision(9))).join(' ');
        check(gs === ws, `fitGround = ur_camera_fit_ground for ${JSON.stringify([eye, target, fit])}: ${gs} vs ${ws}`);
      }
    }
  } finally {
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});

await t('ambient occlusion', () => {
  // flat ground is open; a pit is darker at its bottom
  const n = 32, flat = new Float32Array(n * n).fill(0.4);
  const a = aoGround(flat, n, n, [4, 4], {});
  check(a.every((v) => v === 1), 'flat ground: 1 everywhere');
  const pit = new Float32Array(n * n);
  for (let j = 0; j < n; j++) for (let i = 0; i < n; i++) { const r2 = (i - 16) ** 2 + (j - 16) ** 2; pit[j * n + i] = r2 < 36 ? -0.4 * (1 - r2 / 36) : 0; }
  const p = aoGround(pit, n, n, [4, 4], {});
  check(p[16 * n + 16] < p[16 * n + 20] && p[16 * n + 20] < 1 && p[2 * n + 2] === 1, 'pit: darker at the bottom, open far away');
  // the same bits as render/ur_ao.c on a real scene
  const bin = process.env.UNDERSTORY_AO_BIN, us = process.env.UNDERSTORY_BIN;
  if (!bin || !us) { console.log('(no UNDERSTORY_AO_BIN: C comparison skipped)'); return; }
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'ur-ao-'));
  try {
    for (const seed of ['13', '14']) {
      const dir = path.join(tmp, seed);
      execFileSync(us, ['generate', '--seed', seed, '--out', dir]);
      execFileSync(bin, ['--grid', dir, '256', '256', '15', '15', path.join(dir, 'ao.f32')]);
      const rd = (name) => { const b = fs.readFileSync(path.join(dir, name)); return new Float32Array(b.buffer.slice(b.byteOffset, b.byteOffset + b.length)); };
      const foliage = {};
      for (const k of KINDS) { const m = rd(`instances/${k}.bin`); foliage[k] = { count: m.length / 16, matrices: m }; }
      const want = rd('ao.f32');
      const got = aoGround(rd('height.f32'), 256, 256, [15, 15], foliage);
      let diff = 0, first = -1;
      for (let i = 0; i < want.length; i++) if (want[i] !== got[i]) { diff++; if (first < 0) first = i; }
      check(want.length === 65536 && diff === 0, `seed ${seed}: aoGround = ur_ao_ground (${diff} of ${want.length} differ, first ${first}: ${got[first]} vs ${want[first]})`);
      let lo = 1; for (const v of got) lo = Math.min(lo, v);
      check(lo < 0.8 && lo >= 0, `seed ${seed}: occlusion reaches ${lo.toFixed(3)}`);
    }
  } finally {
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});

await t('culling', () => {
  // a unit tent: bounding sphere around its box centre
  const tri = new Float32Array([-0.5, 0, 0, 0, 0, 1, 0, 0, 0.5, 0, 0, 0, 0, 1, 1, 0, 0, 0, 1, 0, 0, 1, 0.5, 1]);
  const sp = boundingSphere(tri, 3);
  check(sp.center[0] === 0 && sp.center[2] === 0.5 && sp.radius > 0.7 && sp.radius < 0.73, `sphere ${JSON.stringify(sp)}`);
  // instances: in front of the reference camera, behind it, far to the side, in front again (scaled 3x)
  const at = (x, y, s = 1) => [s, 0, 0, 0, 0, s, 0, 0, 0, 0, s, 0, x, y, 0, 1];
  const m = new Float32Array([...at(3, 3), ...at(-5, -5), ...at(30, -20), ...at(4, 2, 3)]);
  const { viewProj } = matrices(referenceAt(cameraFromManifest(null), 0, false), 1280, 720);
  const out = new Float32Array(m.length);
  const n = cullInstances(m, 4, sp, viewProj, out);
  check(n === 2 && out[12] === 3 && out[16 + 12] === 4 && out[16] === 3, `keeps the two in view, in order (${n})`);
  // an instance just outside the left edge but within its radius is kept
  const edge = cullInstances(new Float32Array(at(0.2, 4.9)), 1, sp, viewProj, out);
  check(edge === 1, 'an instance whose centre is just outside the left plane (ndc x -1.12) but whose sphere is not is kept');
  const gone = cullInstances(new Float32Array(at(-1.2, 6)), 1, sp, viewProj, out);
  check(gone === 0, 'one further out (ndc x -1.85, > radius from the plane) is dropped');
  // level of detail: with lod {eye, k}, instances farther than k * scale go to lod.out, in order
  const cam = referenceAt(cameraFromManifest(null), 0, false);
  const lm = new Float32Array([...at(3, 3), ...at(8, 8), ...at(4, 2, 3), ...at(9, 6)]);
  const lod = { eye: cam.eye, k: 5, out: new Float32Array(lm.length), count: 0 };
  const near = cullInstances(lm, 4, sp, viewProj, out, lod);
  // distances from the eye (about 1.08, 1.03, 2.06): 3.4, 10, 3.6, 9.3; the scaled one is "near" up to 15
  check(near === 2 && out[12] === 3 && out[16 + 12] === 4, `near: the two within 5 m per unit of scale (${near})`);
  check(lod.count === 2 && lod.out[12] === 8 && lod.out[16 + 12] === 9, `far: the other two, in order (${lod.count})`);
});

await t('server models and manifest', async () => {
  if (!process.env.UNDERSTORY_BIN) { console.log('(no UNDERSTORY_BIN: server part skipped)'); return; }
  const s = await startServer(['--render-backend', 'none']);
  try {
    for (const k of KINDS) {
      const m = parseObj(await (await fetch(`${s.url}/assets/models/${k}.obj`)).text());
      const h = m.bounds.max[2] - m.bounds.min[2];
      check(m.triangleCount > 0 && h > 0, `models/${k}.obj: ${m.triangleCount} triangles, ${h.toFixed(2)} m tall`);
    }
    const mu = `${s.url}/v1/scenes/13`;
    const r = readManifest(await (await fetch(mu)).json(), mu);
    check(r.width === 256 && r.height === 256 && KINDS.every((k) => r.counts[k] >= 0), 'the served manifest reads');
  } finally {
    await s.stop();
  }
});

console.log(`${passed} passed, ${failed} failed`);
process.exitCode = failed ? 1 : 0;
