// test_route.mjs - GET /v1/scenes/{seed}/scene.glb of a real `understory
// serve` (one render thread on the machine's headless backend, llvmpipe in
// CI), black-box over HTTP:
//  - the bytes equal `understory generate --glb` for the same inputs: the
//    default scene (texture 2048), an uploaded test-made map with a partial
//    recipe at texture 512, instancing 0 at texture 1024;
//  - each served file through Khronos glTF-Validator (0 errors, 0 warnings)
//    and assimp (mesh, material, texture, camera and node counts);
//  - headers: model/gltf-binary, strong ETag, Cache-Control public,
//    max-age=60, CORS, X-Render-Ms; the ETag changes with texture,
//    instancing, map and recipe (and "default" versus the same id named);
//    If-None-Match gives 304 with no body, also before the file is made;
//    HEAD answers GET's headers without a body;
//  - the manifest lists the route ("glb": url, type) and its url answers the
//    same file;
//  - identical concurrent requests share one export (metrics);
//  - bad input: texture out of range or not an integer, instancing not 0/1,
//    unknown query keys, a repeated key, a bad seed, a map or recipe that
//    does not exist, malformed ids: 4xx JSON errors; the server keeps
//    serving;
//  - a server whose rendering is off answers 503 render_unavailable with
//    Retry-After (never another file).
// Exit 77 (skipped) when node_modules lacks gltf-validator or pngjs, or when
// no render backend starts here.

import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import { ROOT, startServer } from '../web/lib.mjs';

const require = createRequire(path.join(ROOT, 'package.json'));
let validator, PNG;
try {
  validator = require('gltf-validator');
  ({ PNG } = require('pngjs'));
} catch (e) {
  console.log(`SKIP: node_modules lacks gltf-validator or pngjs (npm ci in ${ROOT}): ${e.message}`);
  process.exit(77);
}
const BIN = process.env.UNDERSTORY_BIN;
if (!BIN || !fs.existsSync(BIN)) throw new Error(`UNDERSTORY_BIN is not the understory binary (${BIN})`);

let passed = 0, failed = 0;
function check(cond, msg) {
  if (cond) { passed++; console.log(`ok - ${msg}`); } else { failed++; console.log(`not ok - ${msg}`); }
}

const TMP = fs.mkdtempSync(path.join(os.tmpdir(), 'understory-glb-route-'));
function cli(args) {
  const r = spawnSync(BIN, args, { encoding: 'utf8', maxBuffer: 1 << 26 });
  if (r.status !== 0) throw new Error(`understory ${args.join(' ')} -> ${r.status}: ${r.stderr}`);
}

/* One request on a connection of its own (no keep-alive: the server closes
 * idle connections after its head timeout, and a client reusing one just
 * then would see a reset that says nothing about the route). */
function get(url, { method = 'GET', headers = {}, body = null } = {}) {
  return new Promise((resolve, reject) => {
    const req = http.request(url, { method, headers, agent: false }, (res) => {
      const chunks = [];
      res.on('data', (d) => chunks.push(d));
      res.on('end', () => resolve({ status: res.statusCode, headers: { get: (k) => res.headers[k.toLowerCase()] ?? null },
        body: Buffer.concat(chunks) }));
      res.on('error', reject);
    });
    req.on('error', reject);
    req.end(body ?? undefined);
  });
}
function jsonError(r) {
  try {
    const j = JSON.parse(r.body.toString('utf8'));
    return j.error && j.error.status === r.status && typeof j.error.code === 'string' && typeof j.error.message === 'string' ? j.error : null;
  } catch { return null; }
}
async function validate(bytes) {
  const report = await validator.validateBytes(new Uint8Array(bytes), { maxIssues: 0 });
  return report.issues;
}
function assimpCounts(bytes, name) {
  const f = path.join(TMP, `${name}.glb`);
  fs.writeFileSync(f, bytes);
  const ai = spawnSync('assimp', ['info', f], { encoding: 'utf8', maxBuffer: 1 << 26 });
  const field = (k) => { const m = (ai.stdout || '').match(new RegExp(`^${k}:\\s+(\\d+)`, 'm')); return m ? Number(m[1]) : -1; };
  return { ok: ai.status === 0, meshes: field('Meshes'), materials: field('Materials'), textures: field('Textures \\(embed\\.\\)'),
    cameras: field('Cameras'), nodes: field('Nodes') };
}
function glbJson(bytes) {
  if (bytes.length < 20 || bytes.readUInt32LE(0) !== 0x46546c67) return null;
  return JSON.parse(bytes.subarray(20, 20 + bytes.readUInt32LE(12)).toString('utf8'));
}
const metric = (text, name) => { const m = text.match(new RegExp(`^${name} (\\d+)$`, 'm')); return m ? Number(m[1]) : -1; };

let server = null, off = null;
try {
  server = await startServer(['--render-threads', '1', '--render-queue', '8', '--threads', '4', '--cache-mb', '256']);
  const U = server.url;
  const probe = await get(`${U}/v1/scenes/13/scene.glb?texture=512`);
  if (probe.status === 503 && jsonError(probe)?.code === 'render_unavailable') {
    console.log(`SKIP: no render backend here: ${probe.body.toString('utf8')}`);
    process.exitCode = 77;
  } else {
    check(probe.status === 200, `a first request waits for the render threads and answers ${probe.status}`);

    // ---- inputs: a test-made map and a partial recipe, uploaded and as files
    const W = 72, H = 64, png = new PNG({ width: W, height: H });
    for (let y = 0; y < H; y++)
      for (let x = 0; x < W; x++) {
        const i = (y * W + x) * 4;
        png.data[i] = Math.hypot(x - 40, y - 20) < 14 ? 255 : Math.round(90 * x / W);
        png.data[i + 1] = Math.round(255 * y / H);
        png.data[i + 2] = (x * 5 + y * 3) & 255;
        png.data[i + 3] = 255;
      }
    const mapBytes = PNG.sync.write(png), recipeText = JSON.stringify({ grid: [96, 80], foliage: { bush: { density: 0 } } });
    const mapFile = path.join(TMP, 'map.png'), recipeFile = path.join(TMP, 'recipe.json');
    fs.writeFileSync(mapFile, mapBytes);
    fs.writeFileSync(recipeFile, recipeText);
    const map = JSON.parse((await get(`${U}/v1/maps`, { method: 'POST', headers: { 'Content-Type': 'image/png' }, body: mapBytes })).body);
    const recipe = JSON.parse((await get(`${U}/v1/recipes`, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: recipeText })).body);
    check(/^[0-9a-f]{64}$/.test(map.id) && /^[0-9a-f]{64}$/.test(recipe.id), 'a map and a recipe uploaded');

    const cases = [
      { name: 'default scene', q: '', seed: 13, cli: ['--seed', '13'], meshes: 6, textures: 4, instancing: 1 },
      { name: 'uploaded map + partial recipe, texture 512', seed: 5, q: `?map=${map.id}&recipe=${recipe.id}&texture=512`,
        cli: ['--seed', '5', '--map', mapFile, '--recipe', recipeFile, '--texture', '512'], meshes: 5, textures: 4, instancing: 1 },
      { name: 'instancing 0, texture 1024', seed: 13, q: '?instancing=0&texture=1024', cli: ['--seed', '13', '--instancing', '0', '--texture', '1024'],
        meshes: 6, textures: 4, instancing: 0 },
    ];
    const etags = new Set();
    for (const c of cases) {
      const r = await get(`${U}/v1/scenes/${c.seed}/scene.glb${c.q}`);
      c.r = r;
      check(r.status === 200, `${c.name}: 200 (${r.body.length} bytes, X-Render-Ms ${r.headers.get('x-render-ms')})`);
      if (r.status !== 200) continue;
      const file = path.join(TMP, `cli_${c.seed}_${cases.indexOf(c)}.glb`);
      cli(['generate', ...c.cli, '--glb', file]);
      check(fs.readFileSync(file).equals(r.body), `${c.name}: the bytes of understory generate ${c.cli.join(' ')} --glb`);
      check(r.headers.get('content-type') === 'model/gltf-binary' && r.headers.get('cache-control') === 'public, max-age=60' &&
        r.headers.get('access-control-allow-origin') === '*' && /^"[0-9a-f]{32}"$/.test(r.headers.get('etag') || '') &&
        Number(r.headers.get('content-length')) === r.body.length && !r.headers.get('content-encoding') &&
        /^[0-9.]+$/.test(r.headers.get('x-render-ms') || ''),
      `${c.name}: model/gltf-binary, ETag ${r.headers.get('etag')}, ${r.headers.get('cache-control')}, CORS, no encoding`);
      etags.add(r.headers.get('etag'));
      const is = await validate(r.body);
      const stray = is.messages.filter((m) => !(m.code === 'UNSUPPORTED_EXTENSION' || m.code === 'UNUSED_OBJECT'));
      check(is.numErrors === 0 && is.numWarnings === 0 && stray.length === 0,
        `${c.name}: glTF-Validator: ${is.numErrors} errors, ${is.numWarnings} warnings, ${is.numInfos} infos (unsupported extension / its accessors only)`);
      const j = glbJson(r.body);
      const total = j.nodes.filter((n) => n.extensions?.EXT_mesh_gpu_instancing).length ? 0 : j.nodes.length - (c.meshes + 1);
      const a = assimpCounts(r.body, `served_${cases.indexOf(c)}`);
      const nodes = 1 + c.meshes + 1 + (c.instancing ? 0 : total);
      check(a.ok && a.meshes === c.meshes && a.materials === c.meshes && a.textures === c.textures && a.cameras === 1 && a.nodes === nodes,
        `${c.name}: assimp: ${a.meshes} meshes, ${a.materials} materials, ${a.textures} textures, ${a.cameras} camera, ${a.nodes} nodes`);
      check(j.asset.extras.seed === c.seed && j.asset.extras.instancing === c.instancing &&
        j.images[0].mimeType === 'image/jpeg' && j.asset.extras.format === 'understory-glb/3',
      `${c.name}: extras seed ${j.asset.extras.seed}, map ${j.asset.extras.map.slice(0, 12)}, texture ${j.asset.extras.texture}, a JPEG ground`);
    }
    check(etags.size === 3, 'three files, three ETags');

    // ---- the ETag names every input
    const tag = async (q, seed = 13) => (await get(`${U}/v1/scenes/${seed}/scene.glb${q}`, { method: 'HEAD' })).headers.get('etag');
    const t0 = cases[0].r.headers.get('etag');
    check(await tag('?texture=2048&instancing=1&map=default&recipe=default') === t0, 'explicit defaults: the same ETag (and the cached file)');
    check(await tag('?texture=512') !== t0 && await tag('?texture=512') === probe.headers.get('etag'), 'texture changes the ETag');

    // ---- 304 and HEAD
    const inm = await get(`${U}/v1/scenes/13/scene.glb`, { headers: { 'If-None-Match': t0 } });
    check(inm.status === 304 && inm.body.length === 0 && inm.headers.get('etag') === t0, 'If-None-Match: 304, no body, the ETag');
    const inmList = await get(`${U}/v1/scenes/13/scene.glb`, { headers: { 'If-None-Match': `"nope", W/${t0}` } });
    check(inmList.status === 304, 'If-None-Match with a list and a weak form: 304');
    const star = await get(`${U}/v1/scenes/13/scene.glb?texture=512`, { headers: { 'If-None-Match': '*' } });
    check(star.status === 200 || star.status === 304, `If-None-Match: * on an existing file: ${star.status}`);
    const other = await get(`${U}/v1/scenes/13/scene.glb`, { headers: { 'If-None-Match': '"0123"' } });
    check(other.status === 200 && other.body.equals(cases[0].r.body), 'If-None-Match mismatch: 200 with the file');
    const head = await get(`${U}/v1/scenes/13/scene.glb`, { method: 'HEAD' }), headBody = head.body;
    check(head.status === 200 && headBody.length === 0 && head.headers.get('etag') === t0 &&
      Number(head.headers.get('content-length')) === cases[0].r.body.length && head.headers.get('content-type') === 'model/gltf-binary',
    `HEAD: 200, GET's ETag and Content-Length ${head.headers.get('content-length')}, no body`);
    // a validator of a file not made yet on this server (the same inputs and
    // backend give the same ETag): 304 without making it
    const before = (await get(`${U}/metrics`)).body.toString('utf8');
    const cold = await get(`${U}/v1/scenes/99/scene.glb?texture=640`, { method: 'HEAD' });
    const coldTag = cold.headers.get('etag');
    const again = await get(`${U}/v1/scenes/99/scene.glb?texture=640`, { headers: { 'If-None-Match': coldTag } });
    check(cold.status === 200 && again.status === 304, 'HEAD of a new file makes it; its ETag then gives 304');
    const after = (await get(`${U}/metrics`)).body.toString('utf8');
    check(metric(after, 'understory_glb_exports_total') === metric(before, 'understory_glb_exports_total') + 1,
      `one export for the HEAD and the 304 (${metric(before, 'understory_glb_exports_total')} -> ${metric(after, 'understory_glb_exports_total')})`);

    // ---- the manifest names the route
    const man = JSON.parse((await get(`${U}/v1/scenes/13`)).body);
    check(man.glb && man.glb.type === 'model/gltf-binary' && man.glb.url === '/v1/scenes/13/scene.glb?map=default&recipe=default',
      `the manifest's glb: ${JSON.stringify(man.glb)}`);
    const viaManifest = await get(`${U}${man.glb.url}`);
    check(viaManifest.status === 200 && viaManifest.body.equals(cases[0].r.body) && viaManifest.headers.get('etag') === t0,
      'the manifest\'s glb url answers the same file');
    const manU = JSON.parse((await get(`${U}/v1/scenes/5?map=${map.id}&recipe=${recipe.id}`)).body);
    check(manU.glb?.url === `/v1/scenes/5/scene.glb?map=${map.id}&recipe=${recipe.id}`, 'the manifest of uploaded inputs: their ids in the glb url');
    const glbU = await get(`${U}${manU.glb.url}&texture=512`);
    check(glbU.status === 200 && glbU.body.equals(cases[1].r.body), 'that url (with texture=512) answers the uploaded case\'s file');

    // ---- identical concurrent requests: one export
    const m0 = metric((await get(`${U}/metrics`)).body.toString('utf8'), 'understory_glb_exports_total');
    const same = await Promise.all([1, 2, 3, 4].map(() => get(`${U}/v1/scenes/31/scene.glb?texture=768&instancing=0`)));
    const m1 = metric((await get(`${U}/metrics`)).body.toString('utf8'), 'understory_glb_exports_total');
    check(same.every((r) => r.status === 200 && r.body.equals(same[0].body)), '4 identical concurrent requests: 200, the same bytes');
    check(m1 === m0 + 1, `4 identical concurrent requests: one export (${m0} -> ${m1})`);

    // ---- an asset pack (docs/assets.md): a pure red bark texture replaces the
    // built-in bark in the file, the extras name the pack, and the bytes are
    // those of `understory generate --glb --assets` over the same files
    {
      const side = 64, bark = new PNG({ width: side, height: side });
      for (let i = 0; i < side * side; i++) bark.data.set([255, 0, 0, 255], i * 4);
      const barkBytes = PNG.sync.write(bark);
      const packDir = path.join(TMP, 'pack');
      fs.mkdirSync(packDir, { recursive: true });
      fs.writeFileSync(path.join(packDir, 'red-bark.png'), barkBytes);
      const file = JSON.parse((await get(`${U}/v1/assets/files`, { method: 'POST', headers: { 'Content-Type': 'image/png' }, body: barkBytes })).body);
      const packText = JSON.stringify({ textures: { bark: file.id } });
      fs.writeFileSync(path.join(packDir, 'pack.json'), packText);
      const pr = await get(`${U}/v1/assets/packs`, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: packText });
      const pack = JSON.parse(pr.body);
      check((pr.status === 201 || pr.status === 200) && /^[0-9a-f]{64}$/.test(pack.id), `a pack with a red bark uploaded (${pr.status})`);
      const plain = await get(`${U}/v1/scenes/13/scene.glb?texture=512`);
      const withPack = await get(`${U}/v1/scenes/13/scene.glb?texture=512&assets=${pack.id}`);
      check(withPack.status === 200 && plain.status === 200 && !withPack.body.equals(plain.body) &&
        withPack.headers.get('etag') !== plain.headers.get('etag'), `scene.glb?assets=: 200, another file and another ETag (${withPack.body.length} bytes)`);
      const j = glbJson(withPack.body), jp = glbJson(plain.body);
      check(j && j.asset.extras.assets === pack.id && jp && jp.asset.extras.assets === undefined, 'the extras name the pack (and only with one)');
      // the bark image: the material of the tree mesh, its base colour texture's image
      const image = (jj, bytes) => {
        const tree = jj.meshes.findIndex((m) => m.name === 'tree');
        const mat = jj.materials[jj.meshes[tree].primitives[0].material];
        const img = jj.images[jj.textures[mat.pbrMetallicRoughness.baseColorTexture.index].source];
        const bv = jj.bufferViews[img.bufferView], bin = 20 + bytes.readUInt32LE(12) + 8;
        return PNG.sync.read(bytes.subarray(bin + (bv.byteOffset || 0), bin + (bv.byteOffset || 0) + bv.byteLength));
      };
      const red = image(j, withPack.body), builtin = image(jp, plain.body);
      let allRed = true;
      for (let i = 0; i < red.width * red.height; i++) if (red.data[i * 4] !== 255 || red.data[i * 4 + 1] !== 0 || red.data[i * 4 + 2] !== 0) allRed = false;
      check(allRed && red.width === side && builtin.width !== side, `the tree's texture is the pack's red bark (${red.width}x${red.height}), not the built-in one (${builtin.width})`);
      const out = path.join(TMP, 'pack.glb');
      cli(['generate', '--seed', '13', '--texture', '512', '--assets', path.join(packDir, 'pack.json'), '--glb', out]);
      check(fs.readFileSync(out).equals(withPack.body), 'the bytes of understory generate --glb --assets pack.json');
      const missing = await get(`${U}/v1/scenes/13/scene.glb?assets=${'e'.repeat(64)}`);
      check(missing.status === 404 && jsonError(missing), `an unknown pack: ${missing.status} ${jsonError(missing)?.code}`);
      const empty = await get(`${U}/v1/scenes/13/scene.glb?assets=`);
      check(empty.status === 400 && jsonError(empty)?.code === 'bad_parameter', `an empty assets=: ${empty.status} ${jsonError(empty)?.code}`);
    }

    // ---- bad input: 4xx JSON errors
    const zeros = '0'.repeat(64);
    const bad = [
      ['?texture=511', 400, 'bad_parameter', 'texture'], ['?texture=4097', 400, 'bad_parameter', 'texture'],
      ['?texture=abc', 400, 'bad_parameter', 'texture'], ['?texture=-1024', 400, 'bad_parameter', 'texture'],
      ['?texture=', 400, 'bad_parameter', 'texture'], ['?texture=1e3', 400, 'bad_parameter', 'texture'],
      ['?instancing=2', 400, 'bad_parameter', 'instancing'], ['?instancing=yes', 400, 'bad_parameter', 'instancing'],
      ['?width=640', 400, 'unknown_parameter', 'width'], ['?foo=1', 400, 'unknown_parameter', 'foo'],
      ['?texture=1024&texture=1024', 400, null, 'repeated'],
      [`?map=${zeros}`, 404, 'not_found', 'map'], [`?recipe=${zeros}`, 404, 'not_found', 'recipe'],
      ['?map=nope', 404, 'not_found', 'map'], ['?map=', 400, 'bad_parameter', 'map'],
      ['?recipe=DEFAULT', 404, 'not_found', 'recipe'],
    ];
    for (const [q, status, code, word] of bad) {
      const r = await get(`${U}/v1/scenes/13/scene.glb${q}`);
      const e = jsonError(r);
      check(r.status === status && e && (!code || e.code === code) && e.message.includes(word) &&
        (r.headers.get('content-type') || '').startsWith('application/json') && r.headers.get('cache-control') === 'no-store',
      `scene.glb${q.slice(0, 40)}: ${r.status} ${e?.code} "${e?.message.slice(0, 70)}"`);
    }
    for (const [seed, status] of [['-1', 400], ['4294967296', 400], ['013', 400], ['x', 400]]) {
      const r = await get(`${U}/v1/scenes/${seed}/scene.glb`);
      check(r.status === status && jsonError(r)?.code === 'bad_seed', `seed ${seed}: ${r.status} ${jsonError(r)?.code}`);
    }
    const post = await get(`${U}/v1/scenes/13/scene.glb`, { method: 'POST', body: 'x' });
    check(post.status === 405 && /GET/.test(post.headers.get('allow') || ''), `POST: 405, Allow ${post.headers.get('allow')}`);
    const pre = await get(`${U}/v1/scenes/13/scene.glb`, { method: 'OPTIONS', headers: { Origin: 'http://x', 'Access-Control-Request-Method': 'GET' } });
    check(pre.status === 204 && /GET/.test(pre.headers.get('access-control-allow-methods') || ''), 'OPTIONS: the CORS preflight');
    check((await get(`${U}/healthz`)).status === 200, 'the server still serves');
    await server.stop();
    check(server.exited && server.exited.code === 0, `the server exits 0 (${JSON.stringify(server.exited)})`);
    server = null;

    // ---- no rendering: 503 with Retry-After, after the parameters are checked
    off = await startServer(['--render-threads', '0']);
    const r503 = await get(`${off.url}/v1/scenes/13/scene.glb`);
    check(r503.status === 503 && jsonError(r503)?.code === 'render_unavailable' && /^[0-9]+$/.test(r503.headers.get('retry-after') || ''),
      `rendering off: 503 ${jsonError(r503)?.code}, Retry-After ${r503.headers.get('retry-after')}`);
    const r400 = await get(`${off.url}/v1/scenes/13/scene.glb?texture=100`);
    check(r400.status === 400 && jsonError(r400)?.code === 'bad_parameter', 'rendering off: a bad texture is still 400');
    await off.stop();
    off = null;
  }
} finally {
  if (server) await server.stop();
  if (off) await off.stop();
  fs.rmSync(TMP, { recursive: true, force: true });
}
console.log(`${passed} passed, ${failed} failed`);
if (process.exitCode !== 77) process.exitCode = failed ? 1 : 0;
