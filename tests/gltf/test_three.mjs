// test_three.mjs - three.js (npm three, GLTFLoader) loads the GLB served by
// `understory serve` (GET /v1/scenes/13/scene.glb?texture=1024, fetched by
// the page across origins: the route's CORS) in headless Chromium
// (SwiftShader WebGL2) and draws it from the file's camera node (the
// reference camera at t = 0); the served file is first checked to be the
// bytes of `understory generate --glb`; the picture is compared with
// `understory render` of the same scene.
//
// The two pictures share the layout, not the pixels: three.js lights the
// meshes physically (linear colour, its own mipmaps without the renderer's
// alpha-coverage levels, no per-fragment height darkening on the foliage,
// both faces of a leaf lit as opposites), the renderer shades in gamma space.
// So the test compares what the layout decides, with these tolerances:
//   sky:    pixels within 6 of the sky colour (186, 219, 222) in every
//           channel; the masks' IoU >= SKY_IOU, the top rows' sky share
//           within 0.15 of each other, no sky in the lower half of either;
//   trunks: the pixels that change when the trees are left out (three.js:
//           the tree node hidden; the server: the same seed with a recipe of
//           tree density 0, which changes no other kind), summed channel
//           difference > 20; the masks' IoU >= TREE_IOU;
//   light:  mean luma of 40 x 40 px blocks; correlation >= BLOCK_CORR and
//           mean absolute difference <= BLOCK_MAD (0..255).
// Measured on the default scene (seed 13, 640x360): sky IoU 0.98, trunks IoU
// 0.89, blocks r 0.97 and difference 19.5 (understory-gen/4; 6 before it):
// render.png darkens bush undersides, sapling and trunk feet with the
// foliage's ambient occlusion, which a glTF file does not carry (only the
// ground's occlusion is baked into its texture), so three.js's picture is
// lighter where the foliage is dense; hence BLOCK_MAD 24. A control run compares three.js with
// the server's picture mirrored left to right: it must fail the trunk and
// block checks, so the checks can tell a wrong frame or camera apart.

import fs from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import { spawnSync } from 'node:child_process';
import { ROOT, launchBrowser, loadDeps, newPage, startServer } from '../web/lib.mjs';

const SKY_IOU = 0.75, TREE_IOU = 0.6, BLOCK_CORR = 0.85, BLOCK_MAD = 24;
const W = 640, H = 360, SKY = [186, 219, 222];

let passed = 0, failed = 0;
function check(cond, msg) {
  if (cond) { passed++; console.log(`ok - ${msg}`); } else { failed++; console.log(`not ok - ${msg}`); }
}

await loadDeps();   // exit 77 without Chromium or playwright-core
let PNG;
try { ({ PNG } = await import('pngjs')); } catch (e) { console.log(`SKIP: pngjs missing: ${e.message}`); process.exit(77); }
const BIN = process.env.UNDERSTORY_BIN;
if (!BIN || !fs.existsSync(BIN)) throw new Error(`UNDERSTORY_BIN is not the understory binary (${BIN})`);
const OUT = process.env.UNDERSTORY_GLTF_OUT;
const TMP = fs.mkdtempSync(path.join(os.tmpdir(), 'understory-three-'));

function run(args) {
  const r = spawnSync(BIN, args, { encoding: 'utf8' });
  if (r.status !== 0) throw new Error(`understory ${args.join(' ')} -> ${r.status}: ${r.stderr}`);
}

/* A static server for the page and three's modules (the GLB comes from the
 * understory server, another origin). */
function serve(files) {
  const srv = http.createServer((req, res) => {
    const u = new URL(req.url, 'http://x');
    let f = files[u.pathname];
    if (!f && u.pathname.startsWith('/three/') && !u.pathname.includes('..'))
      f = path.join(ROOT, 'node_modules', u.pathname);
    if (u.pathname === '/favicon.ico') { res.writeHead(204); res.end(); return; }
    if (!f || !fs.existsSync(f)) { res.writeHead(404); res.end(); return; }
    const type = f.endsWith('.js') ? 'text/javascript' : f.endsWith('.html') ? 'text/html' : 'model/gltf-binary';
    res.writeHead(200, { 'content-type': type });
    fs.createReadStream(f).pipe(res);
  });
  return new Promise((resolve) => srv.listen(0, '127.0.0.1', () => resolve(srv)));
}

const rgb = (img) => {
  const n = img.width * img.height, o = new Int16Array(n * 3);
  for (let i = 0; i < n; i++) for (let c = 0; c < 3; c++) o[i * 3 + c] = img.data[i * 4 + c];
  return o;
};
const mirror = (a) => {
  const o = new Int16Array(a.length);
  for (let y = 0; y < H; y++) for (let x = 0; x < W; x++) for (let c = 0; c < 3; c++)
    o[(y * W + x) * 3 + c] = a[(y * W + (W - 1 - x)) * 3 + c];
  return o;
};
const skyMask = (a) => {
  const m = new Uint8Array(W * H);
  for (let i = 0; i < W * H; i++)
    m[i] = Math.abs(a[i * 3] - SKY[0]) <= 6 && Math.abs(a[i * 3 + 1] - SKY[1]) <= 6 && Math.abs(a[i * 3 + 2] - SKY[2]) <= 6;
  return m;
};
const diffMask = (a, b) => {
  const m = new Uint8Array(W * H);
  for (let i = 0; i < W * H; i++)
    m[i] = Math.abs(a[i * 3] - b[i * 3]) + Math.abs(a[i * 3 + 1] - b[i * 3 + 1]) + Math.abs(a[i * 3 + 2] - b[i * 3 + 2]) > 20;
  return m;
};
const iou = (a, b) => { let i = 0, u = 0; for (let k = 0; k < a.length; k++) { i += a[k] & b[k]; u += a[k] | b[k]; } return u ? i / u : 1; };
const share = (m, y0, y1) => { let s = 0; for (let i = y0 * W; i < y1 * W; i++) s += m[i]; return s / ((y1 - y0) * W); };
const blocks = (a) => {
  const o = [];
  for (let by = 0; by < H / 40; by++) for (let bx = 0; bx < W / 40; bx++) {
    let s = 0;
    for (let y = by * 40; y < by * 40 + 40; y++) for (let x = bx * 40; x < bx * 40 + 40; x++) {
      const i = (y * W + x) * 3;
      s += 0.299 * a[i] + 0.587 * a[i + 1] + 0.114 * a[i + 2];
    }
    o.push(s / 1600);
  }
  return o;
};
const corr = (a, b) => {
  const n = a.length, ma = a.reduce((s, x) => s + x, 0) / n, mb = b.reduce((s, x) => s + x, 0) / n;
  let sab = 0, saa = 0, sbb = 0;
  for (let i = 0; i < n; i++) { sab += (a[i] - ma) * (b[i] - mb); saa += (a[i] - ma) ** 2; sbb += (b[i] - mb) ** 2; }
  return sab / Math.sqrt(saa * sbb + 1e-30);
};
const mad = (a, b) => a.reduce((s, x, i) => s + Math.abs(x - b[i]), 0) / a.length;

let browser = null, srv = null, us = null;
try {
  // the scene, its GLB, the server's pictures with and without trees
  const glb = path.join(TMP, 'scene.glb'), dir = path.join(TMP, 'scene'), notree = path.join(TMP, 'notree.json');
  fs.writeFileSync(notree, JSON.stringify({ foliage: { tree: { density: 0 } } }));
  run(['generate', '--seed', '13', '--glb', glb, '--texture', '1024', '--out', dir]);
  const manifest = JSON.parse(fs.readFileSync(path.join(dir, 'manifest.json'), 'utf8'));
  const size = ['--width', String(W), '--height', String(H)];
  run(['render', '--seed', '13', '--out', path.join(TMP, 'server.png'), ...size]);
  run(['render', '--seed', '13', '--recipe', notree, '--out', path.join(TMP, 'server_notree.png'), ...size]);
  const server = rgb(PNG.sync.read(fs.readFileSync(path.join(TMP, 'server.png'))));
  const serverNoTree = rgb(PNG.sync.read(fs.readFileSync(path.join(TMP, 'server_notree.png'))));

  // the file as the server answers it: the CLI's bytes
  us = await startServer(['--render-threads', '1']);
  const glbUrl = `${us.url}/v1/scenes/13/scene.glb?texture=1024`;
  const served = await fetch(glbUrl);
  const servedBytes = Buffer.from(await served.arrayBuffer());
  if (served.status === 503) {
    console.log(`SKIP: the server cannot render here: ${servedBytes.toString('utf8')}`);
    await us.stop();
    fs.rmSync(TMP, { recursive: true, force: true });
    process.exit(77);
  }
  check(served.status === 200 && servedBytes.equals(fs.readFileSync(glb)),
    `GET ${glbUrl.replace(us.url, '')}: ${served.status}, the bytes of understory generate --glb (${servedBytes.length})`);

  srv = await serve({ '/page.html': path.join(ROOT, 'tests', 'gltf', 'three.html') });
  const base = `http://127.0.0.1:${srv.address().port}`;
  browser = await launchBrowser();
  const draw = async (hide) => {
    const { context, page, errors } = await newPage(browser, { width: W, height: H });
    await page.goto(`${base}/page.html?glb=${encodeURIComponent(glbUrl)}&w=${W}&h=${H}${hide ? `&hide=${hide}` : ''}`);
    const info = await page.evaluate(() => window.result);
    await context.close();
    const png = Buffer.from(info.dataUrl.split(',')[1], 'base64');
    return { info, png, img: PNG.sync.read(png), errors };
  };
  const full = await draw(null), noTree = await draw('tree');
  if (OUT) {
    fs.mkdirSync(OUT, { recursive: true });
    fs.writeFileSync(path.join(OUT, 'three.png'), full.png);
    fs.copyFileSync(path.join(TMP, 'server.png'), path.join(OUT, 'server.png'));
  }
  check(full.errors.length === 0 && noTree.errors.length === 0, `the page loads without errors ${JSON.stringify(full.errors.slice(0, 3))}`);
  const info = full.info;
  // three.js makes one Mesh per glTF primitive: the ground is in uint16 parts (docs/formats.md)
  const gj = (() => { const b = fs.readFileSync(glb); return JSON.parse(b.subarray(20, 20 + b.readUInt32LE(12)).toString('utf8')); })();
  const prims = gj.meshes.reduce((n, m) => n + m.primitives.length, 0);
  check(info.cameras === 1 && gj.meshes.length === 6 && info.meshes === prims,
    `GLTFLoader: ${info.meshes} meshes for the file's ${gj.meshes.length} meshes of ${prims} primitives, ${info.cameras} camera`);
  const counts = Object.fromEntries(manifest.foliage.map((f) => [f.kind, f.count]));
  check(info.instanced === 4 && Object.entries(counts).every(([k, n]) => info.instances[k] === n),
    `EXT_mesh_gpu_instancing as InstancedMesh: ${JSON.stringify(info.instances)}`);
  check(full.img.width === W && full.img.height === H, `three.js picture ${full.img.width}x${full.img.height}`);

  const three = rgb(full.img), threeNoTree = rgb(noTree.img);
  const compare = (srvImg, srvNoTree, label) => {
    const sa = skyMask(three), sb = skyMask(srvImg);
    const ta = diffMask(three, threeNoTree), tb = diffMask(srvImg, srvNoTree);
    const ba = blocks(three), bb = blocks(srvImg);
    const r = {
      sky: iou(sa, sb), topA: share(sa, 0, 10), topB: share(sb, 0, 10), lowA: share(sa, H / 2, H), lowB: share(sb, H / 2, H),
      trees: iou(ta, tb), treeA: share(ta, 0, H), treeB: share(tb, 0, H), corr: corr(ba, bb), mad: mad(ba, bb),
    };
    console.log(`  ${label}: sky IoU ${r.sky.toFixed(3)} (top rows ${r.topA.toFixed(2)} / ${r.topB.toFixed(2)}), ` +
      `trunks IoU ${r.trees.toFixed(3)} (${(100 * r.treeA).toFixed(1)} % / ${(100 * r.treeB).toFixed(1)} %), ` +
      `blocks r ${r.corr.toFixed(3)} difference ${r.mad.toFixed(1)}`);
    return r;
  };
  const r = compare(server, serverNoTree, 'three.js vs render.png');
  check(r.sky >= SKY_IOU, `sky where the server has sky: IoU ${r.sky.toFixed(3)} >= ${SKY_IOU}`);
  check(r.topA > 0.2 && r.topB > 0.2 && Math.abs(r.topA - r.topB) <= 0.15 && r.lowA === 0 && r.lowB === 0,
    'sky at the top, ground below in both');
  check(r.trees >= TREE_IOU, `trunks where the server draws them: IoU ${r.trees.toFixed(3)} >= ${TREE_IOU}`);
  check(r.corr >= BLOCK_CORR && r.mad <= BLOCK_MAD,
    `light and dark in the same places: block r ${r.corr.toFixed(3)} >= ${BLOCK_CORR}, difference ${r.mad.toFixed(1)} <= ${BLOCK_MAD}`);
  const m = compare(mirror(server), mirror(serverNoTree), 'control, server mirrored');
  check(m.trees < TREE_IOU && m.corr < BLOCK_CORR, 'the control (a mirrored layout) fails the trunk and block checks');
} finally {
  if (browser) await browser.close().catch(() => {});
  if (srv) srv.close();
  if (us) await us.stop();
  fs.rmSync(TMP, { recursive: true, force: true });
}
console.log(`${passed} passed, ${failed} failed`);
process.exitCode = failed ? 1 : 0;
