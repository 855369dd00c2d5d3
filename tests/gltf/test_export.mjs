// test_export.mjs - `understory generate --glb` end to end, on the machine's
// headless backend (llvmpipe in CI):
//  - Khronos glTF-Validator (npm gltf-validator): 0 errors, 0 warnings for the
//    default scene, a scene with a test-made map and a partial recipe, and
//    --instancing 0; its only infos are EXT_mesh_gpu_instancing being
//    unsupported and the instancing accessors it therefore sees as unused;
//  - EXT_mesh_gpu_instancing checked here, since the validator does not:
//    one count for TRANSLATION / ROTATION / SCALE equal to the manifest's
//    instance count, float VEC3 / VEC4 / VEC3, unit quaternions about +Y;
//    the plain-node file carries the same T R S;
//  - assimp (a second, independent reader) imports each file with the
//    expected mesh, material, texture, camera and node counts;
//  - the baked ground texture: a JPEG (decoded by tests/gltf/glb_image, the
//    project's libjpeg-turbo decoder), its size, and its layout against the
//    scene's own grids (soil where the variant map is high, rock where the
//    ground is steep, row 0 the far edge); the tile textures PNGs;
//  - the size goal (a figure, as issue 14 asks: not an assertion): the default
//    scene's size at texture 2048 beside the 8 MB goal, with its largest parts;
//  - the same command twice gives the same bytes; usage errors exit 2; with
//    no renderer (--backend none) the command fails and writes nothing.
// Exit 77 (skipped) when node_modules lacks gltf-validator or pngjs.

import { execFileSync, spawnSync } from 'node:child_process';
import crypto from 'node:crypto';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
const require = createRequire(path.join(ROOT, 'package.json'));
let validator, PNG;
try {
  validator = require('gltf-validator');
  ({ PNG } = require('pngjs'));
} catch (e) {
  console.log(`SKIP: node_modules lacks gltf-validator or pngjs (npm ci in ${ROOT}): ${e.message}`);
  process.exit(77);
}
const BIN = process.env.UNDERSTORY_BIN, GLB_IMAGE = process.env.GLB_IMAGE;
if (!BIN || !fs.existsSync(BIN)) throw new Error(`UNDERSTORY_BIN is not the understory binary (${BIN})`);
if (!GLB_IMAGE || !fs.existsSync(GLB_IMAGE)) throw new Error(`GLB_IMAGE is not the glb_image tool (${GLB_IMAGE})`);

let passed = 0, failed = 0;
function check(cond, msg) {
  if (cond) { passed++; console.log(`ok - ${msg}`); } else { failed++; console.log(`not ok - ${msg}`); }
}

const TMP = fs.mkdtempSync(path.join(os.tmpdir(), 'understory-glb-'));
function run(args, { expectStatus = 0 } = {}) {
  const r = spawnSync(BIN, args, { encoding: 'utf8', maxBuffer: 1 << 26 });
  if (r.status !== expectStatus) console.log(`  ${args.join(' ')} -> ${r.status}\n${r.stderr}`);
  return r;
}

function f32file(file) {
  const b = fs.readFileSync(file);
  return new Float32Array(b.buffer.slice(b.byteOffset, b.byteOffset + b.length));
}

/* ---- the GLB container */
function readGlb(file) {
  const b = fs.readFileSync(file);
  if (b.readUInt32LE(0) !== 0x46546c67 || b.readUInt32LE(4) !== 2 || b.readUInt32LE(8) !== b.length)
    throw new Error(`${file}: not a GLB 2.0 file of its stated length`);
  const jl = b.readUInt32LE(12);
  const json = JSON.parse(b.subarray(20, 20 + jl).toString('utf8'));
  const bl = b.readUInt32LE(20 + jl);
  const bin = b.subarray(28 + jl, 28 + jl + bl);
  return { bytes: b, json, bin };
}
function accessor(g, i) {
  const a = g.json.accessors[i], v = g.json.bufferViews[a.bufferView];
  const comps = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4 }[a.type];
  const off = (v.byteOffset || 0) + (a.byteOffset || 0);
  const data = a.componentType === 5126 ? new Float32Array(g.bin.buffer.slice(g.bin.byteOffset + off,
    g.bin.byteOffset + off + a.count * comps * 4)) : null;
  return { ...a, comps, data, inView: off + a.count * comps * (a.componentType === 5126 ? 4 : 1) <= v.byteOffset + v.byteLength };
}
/* An image of the file as decoded by the project's decoders (ur_image: PNG
 * or JPEG by its bytes), through tests/gltf/glb_image and a PNG. */
function imageOf(file, name) {
  const out = path.join(TMP, `${path.basename(file)}.${name}.png`);
  const r = spawnSync(GLB_IMAGE, [file, name, out], { encoding: 'utf8' });
  if (r.status !== 0) throw new Error(`glb_image ${file} ${name}: ${r.stderr}`);
  const [mime, bytes] = r.stdout.trim().split(' ');
  return { mime, bytes: Number(bytes), img: PNG.sync.read(fs.readFileSync(out)) };
}

const g_textures = (g) => g.json.images.map((i) => i.name).filter((n) => n !== 'ground');

/* ---- inputs: a test-made map (gradients, a bright disc) and a partial recipe */
function makeMap(file) {
  const W = 96, H = 80, png = new PNG({ width: W, height: H });
  for (let y = 0; y < H; y++)
    for (let x = 0; x < W; x++) {
      const i = (y * W + x) * 4, d = Math.hypot(x - 60, y - 30);
      png.data[i] = d < 18 ? 255 : Math.round(80 * x / W);   // red: height
      png.data[i + 1] = Math.round(255 * y / H);             // green: variant
      png.data[i + 2] = (x * 7 + y * 3) & 255;               // blue: trees (a recipe channel)
      png.data[i + 3] = 255;
    }
  fs.writeFileSync(file, PNG.sync.write(png));
}
const mapFile = path.join(TMP, 'map.png'), recipeFile = path.join(TMP, 'partial.json');
makeMap(mapFile);
fs.writeFileSync(recipeFile, JSON.stringify({ grid: [128, 96], foliage: { shrub: { density: 0 } } }));

const cases = [
  { name: 'default scene', glb: 'a.glb', out: 'a', args: ['--seed', '13'], instancing: 1, texture: 2048,
    meshes: 6, textures: 4 },
  { name: 'test-made map + partial recipe', glb: 'b.glb', out: 'b',
    args: ['--seed', '5', '--map', mapFile, '--recipe', recipeFile, '--texture', '512'], instancing: 1, texture: 512,
    meshes: 5, textures: 3 },
  { name: 'instancing 0', glb: 'c.glb', out: 'c', args: ['--seed', '13', '--instancing', '0'], instancing: 0,
    texture: 2048, meshes: 6, textures: 4 },
];

try {
  for (const c of cases) {
    const file = path.join(TMP, c.glb), dir = path.join(TMP, c.out);
    const r = run(['generate', ...c.args, '--glb', file, '--out', dir]);
    check(r.status === 0 && fs.existsSync(file), `${c.name}: generate --glb exits 0 and writes the file`);
    if (r.status !== 0) continue;
    const manifest = JSON.parse(fs.readFileSync(path.join(dir, 'manifest.json'), 'utf8'));
    const g = readGlb(file);
    c.g = g;
    c.manifest = manifest;
    console.log(`  ${c.name}: ${g.bytes.length} bytes`);

    // the validator
    const report = await validator.validateBytes(new Uint8Array(g.bytes), { maxIssues: 0 });
    const is = report.issues;
    check(is.numErrors === 0 && is.numWarnings === 0,
      `${c.name}: glTF-Validator ${report.validatorVersion}: ${is.numErrors} errors, ${is.numWarnings} warnings, ${is.numInfos} infos`);
    const instAcc = new Set();
    for (const n of g.json.nodes) {
      const at = n.extensions?.EXT_mesh_gpu_instancing?.attributes;
      if (at) for (const v of Object.values(at)) instAcc.add(`/accessors/${v}`);
    }
    const stray = is.messages.filter((m) => !(m.code === 'UNSUPPORTED_EXTENSION' && m.message.includes('EXT_mesh_gpu_instancing')) &&
      !(m.code === 'UNUSED_OBJECT' && instAcc.has(m.pointer)));
    check(stray.length === 0, `${c.name}: no other validator messages ${JSON.stringify(stray.slice(0, 3))}`);
    if (c.instancing) check(is.messages.some((m) => m.code === 'UNSUPPORTED_EXTENSION'),
      `${c.name}: the validator reports EXT_mesh_gpu_instancing as unsupported (so it is checked here)`);

    // extras and generator
    const ex = g.json.asset.extras;
    check(g.json.asset.generator === manifest.generator && ex.seed === manifest.seed && ex.map === manifest.map &&
      ex.recipe === manifest.recipe && ex.texture === c.texture && ex.instancing === c.instancing,
      `${c.name}: asset.generator ${g.json.asset.generator}, extras seed ${ex.seed} map ${ex.map.slice(0, 12)} recipe ${ex.recipe.slice(0, 12)}`);
    if (c.args.includes('--map')) {
      const id = crypto.createHash('sha256').update(fs.readFileSync(mapFile)).digest('hex');
      check(ex.map === id && ex.recipe !== 'default' && /^[0-9a-f]{64}$/.test(ex.recipe), `${c.name}: map id is the file's SHA-256, recipe id a content id`);
    }

    // EXT_mesh_gpu_instancing and the plain nodes, against the manifest's counts
    for (const f of manifest.foliage) {
      const node = g.json.nodes.find((n) => n.name === f.kind);
      if (f.count === 0) {
        check(!node && !g.json.meshes.some((m) => m.name === f.kind), `${c.name}: ${f.kind}: no instances, no node and no mesh`);
        continue;
      }
      if (c.instancing) {
        const at = node?.extensions?.EXT_mesh_gpu_instancing?.attributes || {};
        const T = accessor(g, at.TRANSLATION), R = accessor(g, at.ROTATION), S = accessor(g, at.SCALE);
        check(T.count === f.count && R.count === f.count && S.count === f.count,
          `${c.name}: ${f.kind}: TRANSLATION, ROTATION, SCALE all count ${f.count}`);
        check(T.componentType === 5126 && R.componentType === 5126 && S.componentType === 5126 && !T.normalized &&
          !R.normalized && !S.normalized && T.type === 'VEC3' && R.type === 'VEC4' && S.type === 'VEC3' &&
          T.inView && R.inView && S.inView, `${c.name}: ${f.kind}: float VEC3 / VEC4 / VEC3 inside their views`);
        let worst = 0, axisOk = true, scaleOk = true;
        for (let i = 0; i < f.count; i++) {
          const q = R.data.subarray(i * 4, i * 4 + 4);
          worst = Math.max(worst, Math.abs(Math.hypot(q[0], q[1], q[2], q[3]) - 1));
          if (q[0] !== 0 || q[2] !== 0) axisOk = false;
          if (!(S.data[i * 3] > 0 && S.data[i * 3 + 1] > 0 && S.data[i * 3 + 2] > 0)) scaleOk = false;
        }
        check(worst < 1e-6 && axisOk && scaleOk, `${c.name}: ${f.kind}: unit quaternions about +Y (worst |q| - 1 = ${worst.toExponential(1)}), positive scales`);
        // the instance buffer itself: translation (x, z, -y) of each matrix
        const m = f32file(path.join(dir, f.url));
        let tErr = 0;
        for (let i = 0; i < f.count; i++) {
          tErr = Math.max(tErr, Math.abs(T.data[i * 3] - m[i * 16 + 12]), Math.abs(T.data[i * 3 + 1] - m[i * 16 + 14]),
            Math.abs(T.data[i * 3 + 2] + m[i * 16 + 13]));
        }
        check(tErr === 0, `${c.name}: ${f.kind}: translations are the instance buffer's, in the +Y-up frame`);
      } else {
        check(node && node.mesh === undefined && node.children?.length === f.count,
          `${c.name}: ${f.kind}: ${f.count} child nodes`);
        const mesh = g.json.meshes.findIndex((x) => x.name === f.kind);
        const a = cases[0].g, an = a?.json.nodes.find((n) => n.name === f.kind);
        const at = an?.extensions?.EXT_mesh_gpu_instancing?.attributes;
        let same = !!at, meshes = true;
        const T = at && accessor(a, at.TRANSLATION), R = at && accessor(a, at.ROTATION), S = at && accessor(a, at.SCALE);
        node.children.forEach((ci, i) => {
          const n = g.json.nodes[ci];
          if (n.mesh !== mesh) meshes = false;
          if (!same) return;
          for (let k = 0; k < 3; k++) if (Math.fround(n.translation[k]) !== T.data[i * 3 + k] || Math.fround(n.scale[k]) !== S.data[i * 3 + k]) same = false;
          for (let k = 0; k < 4; k++) if (Math.fround(n.rotation[k]) !== R.data[i * 4 + k]) same = false;
        });
        check(meshes, `${c.name}: ${f.kind}: every child references the one ${f.kind} mesh`);
        check(same, `${c.name}: ${f.kind}: the children carry the instancing file's T R S exactly`);
      }
    }
    check(g.json.meshes.length === c.meshes && g.json.materials.length === c.meshes && g.json.images.length === c.textures,
      `${c.name}: ${g.json.meshes.length} meshes, ${g.json.materials.length} materials, ${g.json.images.length} images`);

    // assimp: a second reader
    const total = manifest.foliage.reduce((s, f) => s + f.count, 0);
    const ai = spawnSync('assimp', ['info', file], { encoding: 'utf8', maxBuffer: 1 << 26 });
    check(ai.status === 0, `${c.name}: assimp info imports the file${ai.error ? ` (${ai.error.message})` : ''}`);
    const field = (k) => { const m = (ai.stdout || '').match(new RegExp(`^${k}:\\s+(\\d+)`, 'm')); return m ? Number(m[1]) : -1; };
    const nodes = 1 + c.meshes + 1 + (c.instancing ? 0 : total);   // a root node, the meshes' nodes, the camera
    check(field('Meshes') === c.meshes && field('Materials') === c.meshes && field('Cameras') === 1 &&
      field('Textures \\(embed\\.\\)') === c.textures && field('Nodes') === nodes,
      `${c.name}: assimp: ${field('Meshes')} meshes, ${field('Materials')} materials, ${field('Textures \\(embed\\.\\)')} textures, ` +
      `${field('Cameras')} camera, ${field('Nodes')} nodes (want ${c.meshes}, ${c.meshes}, ${c.textures}, 1, ${nodes})`);
  }

  // ---- the size goal (docs/formats.md): the default scene under 8 MB at 2048
  if (cases[0].g) {
    const mb = cases[0].g.bytes.length / 1e6;
    console.log(`  figure: default scene at texture 2048: ${mb.toFixed(2)} MB (goal: under 8 MB; ${mb < 8 ? 'met' : 'NOT met'})`);
  }

  // ---- the baked ground: a JPEG, its size, and where soil and rock are
  for (const c of cases.slice(0, 2)) {
    if (!c.g) continue;
    const file = path.join(TMP, c.glb);
    const ground = imageOf(file, 'ground'), img = ground.img;
    check(ground.mime === 'image/jpeg', `${c.name}: the ground texture is a JPEG (${ground.bytes} bytes), decoded by libjpeg-turbo`);
    for (const t of g_textures(c.g)) {
      const im = imageOf(file, t);
      check(im.mime === 'image/png', `${c.name}: ${t} is a PNG (${im.bytes} bytes, ${im.img.width}x${im.img.height})`);
    }
    check(img.width === c.texture && img.height === c.texture, `${c.name}: ground texture ${img.width}x${img.height}`);
    const grid = JSON.parse(fs.readFileSync(path.join(TMP, c.out, 'manifest.json'), 'utf8')).grids;
    const f32 = (n) => f32file(path.join(TMP, c.out, `${n}.f32`));
    const W = grid.height.width, H = grid.height.height, hm = f32('height'), vm = f32('variant');
    const B = 16;   // blocks per side
    const blocks = (flip) => {
      const soil = [], variant = [], grey = [], slope = [];
      for (let by = 0; by < B; by++)
        for (let bx = 0; bx < B; bx++) {
          let s = 0, gr = 0, n = 0;
          for (let y = Math.floor(by * img.height / B); y < Math.floor((by + 1) * img.height / B); y += 2)
            for (let x = Math.floor(bx * img.width / B); x < Math.floor((bx + 1) * img.width / B); x += 2) {
              const yy = flip ? img.height - 1 - y : y, i = (yy * img.width + x) * 4;
              const r = img.data[i], gg = img.data[i + 1], b = img.data[i + 2];
              s += r - gg;   // soil is brown (r > g), moss green
              gr += 255 - (Math.max(r, gg, b) - Math.min(r, gg, b));   // rock is grey
              n++;
            }
          soil.push(s / n);
          grey.push(gr / n);
          // the grids: row j is y = (j + 0.5) ey / H, image row 0 is y = ey
          let v = 0, sl = 0, m = 0;
          for (let j = Math.floor((B - 1 - by) * H / B); j < Math.floor((B - by) * H / B); j++)
            for (let i = Math.floor(bx * W / B); i < Math.floor((bx + 1) * W / B); i++) {
              v += vm[j * W + i];
              const hx = hm[j * W + Math.min(i + 1, W - 1)] - hm[j * W + Math.max(i - 1, 0)];
              const hy = hm[Math.min(j + 1, H - 1) * W + i] - hm[Math.max(j - 1, 0) * W + i];
              sl += Math.hypot(hx, hy) > 0.08 ? 1 : 0;   // about 34 degrees (two cells of 5.9 cm): rock outweighs the top-down textures (docs/rendering.md)
              m++;
            }
          variant.push(v / m);
          slope.push(sl / m);
        }
      return { soil, variant, grey, slope };
    };
    const corr = (a, b) => {
      const n = a.length, ma = a.reduce((s, x) => s + x, 0) / n, mb = b.reduce((s, x) => s + x, 0) / n;
      let sab = 0, saa = 0, sbb = 0;
      for (let i = 0; i < n; i++) { sab += (a[i] - ma) * (b[i] - mb); saa += (a[i] - ma) ** 2; sbb += (b[i] - mb) ** 2; }
      return sab / Math.sqrt(saa * sbb + 1e-30);
    };
    const up = blocks(false), down = blocks(true);
    const cs = corr(up.soil, up.variant), csf = corr(down.soil, down.variant);
    console.log(`  ${c.name}: soil~variant r = ${cs.toFixed(2)} (image flipped: ${csf.toFixed(2)}), ` +
      `rock~slope r = ${corr(up.grey, up.slope).toFixed(2)} (flipped: ${corr(down.grey, down.slope).toFixed(2)})`);
    check(cs > 0.6 && cs > csf + 0.3, `${c.name}: the ground is brown (soil) where the variant map is high, row 0 the far edge`);
    if (c === cases[0]) {
      const cr = corr(up.grey, up.slope), crf = corr(down.grey, down.slope);
      // understory-gen/4's ground keeps moss and algae over much of the rock
      // (docs/look.md), so grey follows slope less closely than it did (0.48
      // measured at 2048): the image flipped must still do far worse
      check(cr > 0.4 && cr > crf + 0.3, `${c.name}: the ground is grey (rock) where it is steep`);
    }
  }

  // ---- determinism on one machine
  const again = path.join(TMP, 'a2.glb');
  const r2 = run(['generate', '--seed', '13', '--glb', again]);
  check(r2.status === 0 && cases[0].g && fs.readFileSync(again).equals(cases[0].g.bytes), 'the same command twice: the same bytes');
  check(cases[0].g && cases[2].g && !cases[0].g.bytes.equals(cases[2].g.bytes), 'instancing 0 gives another file');

  // ---- errors
  const bad = path.join(TMP, 'bad.glb');
  for (const [args, msg] of [
    [['--texture', '511'], '--texture: expected an integer in [512, 4096]'],
    [['--texture', '4097'], '--texture: expected an integer in [512, 4096]'],
    [['--texture', 'x'], '--texture: expected'],
    [['--instancing', '2'], '--instancing: expected an integer in [0, 1]'],
    [['--bench', '0'], '--bench: expected'],
  ]) {
    const r = run(['generate', '--seed', '1', '--glb', bad, ...args], { expectStatus: 2 });
    check(r.status === 2 && r.stderr.includes(msg) && !fs.existsSync(bad), `generate --glb ${args.join(' ')}: exit 2, "${msg}"`);
  }
  const r3 = run(['generate', '--seed', '1', '--out', path.join(TMP, 'x'), '--texture', '1024'], { expectStatus: 2 });
  check(r3.status === 2 && r3.stderr.includes('go with --glb'), '--texture without --glb: exit 2');
  const r4 = run(['generate', '--seed', '1', '--glb', bad, '--backend', 'none'], { expectStatus: 1 });
  check(r4.status === 1 && r4.stderr.includes('headless renderer') && !fs.existsSync(bad),
    `no renderer: exit 1, nothing written ("${r4.stderr.trim().slice(0, 120)}")`);
  const r5 = run(['generate', '--seed', '1', '--glb', path.join(TMP, 'nodir', 'x.glb')], { expectStatus: 1 });
  check(r5.status === 1 && r5.stderr.includes('cannot write'), 'an unwritable path: exit 1 naming it');
} finally {
  fs.rmSync(TMP, { recursive: true, force: true });
}
console.log(`${passed} passed, ${failed} failed`);
process.exitCode = failed ? 1 : 0;
