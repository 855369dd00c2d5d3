// test_world_modules.mjs - the world mode's pure parts under node, no
// browser (label `web`): the tile selection, the tile LOD lines and the
// ground height are the C code's (render/ur_wsel.c, gen/world.c, through
// test_render_world's dump modes); the walk camera's moves and speeds; the
// tile streamer against a fake server (budget, nearest first, aborts,
// stand-ins while a level changes, GL objects released).

import { execFileSync } from 'node:child_process';
import { check, startServer } from './lib.mjs';
import {
  ANCHOR_STEP, MAX_LEVEL, TileStreamer, anchorOf, selectTiles, skirtDepth, tileDistance, tileGroundHeight, tileKey,
  worldLodLines,
} from '../../web/js/world.js';
import { RUN_FACTOR, WALK_HEIGHT, WALK_SPEED, FLY_SPEED, WalkCamera } from '../../web/js/walk.js';

let failed = 0, passed = 0;
async function t(name, fn) {
  try { await fn(); passed++; } catch (e) { failed++; console.log(`not ok - ${name}: ${e.stack || e}`); }
}
const near = (a, b, tol, what) => check(Math.abs(a - b) <= tol, `${what}: ${a} vs ${b}`);
const bin = process.env.UNDERSTORY_WORLD_BIN;

await t('select', () => {
  const sel = selectTiles({ tileSize: 15, eye: [7, 2, 1.7], view: 400, lod: 30 });
  check(sel.length > 20, `${sel.length} tiles`);
  for (const s of sel) {
    if (s.level > 0) check(tileDistance(15, [7, 2, 1.7], s) >= 30 * 2 ** (s.level - 1), `level ${s.level} far enough`);
  }
  check(selectTiles({ tileSize: 15, eye: [0, 0, 1], view: 10000, lod: 1000, max: 100 }) === null, 'too many tiles: null');
  check(anchorOf(63, -1).join() === '0,-64' && anchorOf(1000001, -1000001).join() === '1000000,-1000064' && ANCHOR_STEP === 64,
    'anchors: multiples of 64 at or below');
  if (!bin) return;
  const cases = [[15, 0, 0, 7, 2, 1.7, 400, 30, 8], [15, 0, 0, -3, 20, 2, 300, 20, 8], [15, 0, 0, 7.5, 7.5, 50, 160, 8, 8],
    [15, 1000000, -1000000, 7, 8, 1.7, 160, 8, 8], [10, 0, 0, 3, 3, 1.7, 100, 12, 5], [15, 0, 0, 7, 2, 1.7, 100, 30, 0]];
  for (const c of cases) {
    const want = execFileSync(bin, ['--select', ...c.map(String)], { encoding: 'utf8' }).trim().split('\n');
    const [T, ax, ay, ex, ey, ez, view, lod, maxLevel] = c;
    const got = selectTiles({ tileSize: T, eye: [ax * T + ex, ay * T + ey, ez], view, lod, maxLevel }).map(tileKey);
    check(got.join(' ') === want.join(' '), `selectTiles(${c.join(', ')}) = ur_world_select: ${got.length} vs ${want.length} tiles`);
  }
});

await t('lines', () => {
  const l = new Uint32Array(259);
  check(worldLodLines(256, 15, 3, 565, 0, l) === 259 && l[258] === 258, 'LOD off: every line');
  const n = worldLodLines(256, 15, 1e4, 565, 16, l);
  check(n === 256 / 64 + 3 && l[0] === 0 && l[1] === 1 && l[n - 2] === 257 && l[n - 1] === 258, `far: ends and skirts kept (${n})`);
  if (!bin) return;
  for (const c of [[256, 15, 3, 565, 16], [256, 15, -40, 176, 16], [256, 60, 30.5, 282, 16], [256, 3840, -500, 565, 16],
    [100, 15, 7.1, 800, 8], [1, 15, 3, 565, 16], [512, 30, 29.9, 2000, 12]]) {
    const want = execFileSync(bin, ['--lines', ...c.map(String)], { encoding: 'utf8' }).trim();
    const buf = new Uint32Array(c[0] + 3);
    const got = Array.from(buf.subarray(0, worldLodLines(c[0], c[1], c[2], c[3], c[4], buf))).join(' ');
    check(got === want, `worldLodLines(${c.join(', ')}) = ur_world_lod_lines`);
  }
});

await t('ground and skirt', async () => {
  // a 2x2-cell tile: the diagonal split of ug_tile_ground_height
  const tile = { cells: 2, spacing: 1, height: new Float32Array([0, 0, 0, 0, 1, 0, 0, 0, 0]) };
  near(tileGroundHeight(tile, 1, 1), 1, 0, 'a sample');
  near(tileGroundHeight(tile, 0.5, 0.25), 0.25, 1e-7, 'below the diagonal: (i,j) (i+1,j) (i+1,j+1)');
  near(tileGroundHeight(tile, 0.25, 0.5), 0.25, 1e-7, 'above it: (i,j) (i+1,j+1) (i,j+1)');
  near(tileGroundHeight(tile, -5, 1), 0, 0, 'outside: the nearest edge');
  near(skirtDepth(tile.height, 1), 2, 0, 'skirt: height range + spacing');
  if (!bin || !process.env.UNDERSTORY_BIN) return;
  // the real tile through the server against ug_tile_ground_height
  const server = await startServer([]);
  try {
    for (const [L, tx, ty] of [[0, 0, 0], [1, -1, 2], [0, 1000000, -1000000]]) {
      const r = await fetch(`${server.url}/v1/worlds/13/tiles/${L}/${tx}/${ty}/height.f32`);
      const h = new Float32Array(await r.arrayBuffer());
      const size = 15 * 2 ** L;
      const g = { cells: 256, spacing: size / 256, height: h };
      for (const [x, y] of [[7.3, 2.1], [0, 0], [size, size * 0.37], [size * 0.999, 0.01]]) {
        const want = Number(execFileSync(bin, ['--ground', '13', String(L), String(tx), String(ty), String(x), String(y)], { encoding: 'utf8' }));
        near(tileGroundHeight(g, x, y), want, 2e-6, `tile ${L}/${tx}/${ty} ground at (${x}, ${y})`);
      }
    }
  } finally {
    await server.stop();
  }
});

await t('walk camera', () => {
  const ground = (x, y) => 0.1 * x + 0.05 * y;
  const c = new WalkCamera({ eye: [0, 0, 5], yaw: Math.PI / 2 });
  c.settle(ground);
  near(c.eye[2], WALK_HEIGHT, 1e-12, 'walk: settles 1.7 m above the ground');
  c.key('KeyW', true);
  c.step(1, ground);
  near(c.eye[1], WALK_SPEED, 1e-9, 'W: walk speed along the heading');
  near(c.eye[0], 0, 1e-12, 'W: no drift sideways');
  near(c.eye[2], ground(c.eye[0], c.eye[1]) + WALK_HEIGHT, 1e-12, 'still 1.7 m above the ground');
  c.key('ShiftLeft', true);
  c.step(1, ground);
  near(c.eye[1], WALK_SPEED * (1 + RUN_FACTOR), 1e-9, 'shift: runs at 4x');
  c.key('ShiftLeft', false);
  c.key('KeyW', false);
  check(!c.moving, 'no key, no move');
  c.key('KeyA', true);
  const x0 = c.eye[0];
  c.step(0.5, ground);
  near(c.eye[0], x0 - 0.7, 1e-9, 'A: left, facing +y');
  c.key('KeyA', false);
  check(!c.key('KeyZ', true), 'other keys are not taken');
  // fly: along the view direction, space rises, never under the ground
  const f = new WalkCamera({ eye: [0, 0, 10], yaw: 0, pitch: -Math.PI / 4, walk: false });
  f.key('ArrowUp', true);
  f.step(1, ground);
  near(f.eye[0], FLY_SPEED * Math.SQRT1_2, 1e-9, 'fly: forward along the view');
  near(f.eye[2], 10 - FLY_SPEED * Math.SQRT1_2, 1e-9, 'fly: and down with it');
  f.key('ArrowUp', false);
  f.key('Space', true);
  const z0 = f.eye[2];
  f.step(0.5, ground);
  near(f.eye[2], z0 + FLY_SPEED / 2, 1e-9, 'space rises');
  f.key('Space', false);
  f.key('KeyC', true);
  f.step(100, ground);
  check(f.eye[2] >= ground(f.eye[0], f.eye[1]) + 0.3 - 1e-9, 'fly: never below the ground');
  // look: pitch clamped short of vertical
  f.look(0, -1e6);
  check(f.pitch <= 1.5 && f.direction()[2] < 1, 'look: pitch clamped');
  const cam = f.camera(100);
  check(cam.far_z === 100 && cam.up[2] === 1 && cam.target[2] > cam.eye[2], 'camera(): target along the view, up +z');
});

// A fake server for the streamer: tiles of 3x3 samples, answered after a
// delay, every request recorded; abort signals honoured.
function fakeWorld() {
  const log = { started: [], aborted: 0, open: 0, maxOpen: 0 };
  globalThis.location = { href: 'http://fake/' };
  globalThis.performance = globalThis.performance || { now: () => Date.now() };
  globalThis.fetch = (url, init = {}) => new Promise((resolve, reject) => {
    const u = new URL(url, 'http://fake/');
    log.open++;
    log.maxOpen = Math.max(log.maxOpen, log.open);
    const done = () => { log.open--; };
    const m = u.pathname.match(/^\/v1\/worlds\/(\d+)\/tiles\/(\d+)\/(-?\d+)\/(-?\d+)(\/.*)?$/);
    if (!m) { done(); reject(new Error(`bad url ${url}`)); return; }
    const [, , L, tx, ty, part] = m;
    if (!part) log.started.push(`${L}/${tx}/${ty}`);
    const timer = setTimeout(() => {
      done();
      if (!part) {
        const level = Number(L), size = 15 * 2 ** level;
        const body = JSON.stringify({
          level, tx: Number(tx), ty: Number(ty), tile_size: 15, extent: [size, size], layout: 'vertex',
          origin_tile: [Number(tx) * 2 ** level, Number(ty) * 2 ** level],
          grids: Object.fromEntries(['height', 'variant', 'leaf_layer'].map((g) => [g, { width: 3, height: 3, bytes: 36, url: `${u.pathname}/${g}.f32` }])),
          foliage: ['sapling', 'bush', 'shrub', 'tree'].map((k) => ({ kind: k, count: 0, stride: 64, url: `${u.pathname}/instances/${k}.bin` })),
        });
        resolve(new Response(body, { status: 200 }));
      } else {
        resolve(new Response(new Uint8Array(36), { status: 200 }));
      }
    }, 5);
    if (init.signal) {
      init.signal.addEventListener('abort', () => {
        clearTimeout(timer);
        done();
        log.aborted++;
        const e = new Error('aborted');
        e.name = 'AbortError';
        reject(e);
      });
    }
  });
  const gpu = { alive: 0, uploads: 0, releases: 0 };
  const world = {
    upload: (d) => { gpu.alive++; gpu.uploads++; return { key: d.key, level: d.level, originTile: d.originTile, tileSize: d.tileSize, size: d.size, tex: [1] }; },
    release: (g) => { if (g.tex) { gpu.alive--; gpu.releases++; g.tex = null; } },
  };
  return { log, gpu, world };
}

const settle = async (s, eye) => {
  for (let i = 0; i < 400 && !(s.idle && s.inflight.size === 0); i++) { s.update(eye); await new Promise((r) => setTimeout(r, 2)); }
};

await t('streamer', async () => {
  const { log, gpu, world } = fakeWorld();
  const budget = { view: 120, lod: 8, maxTiles: 40, maxBytes: 64 << 20, maxInflight: 3 };
  const s = new TileStreamer({ seed: 13, world, budget });
  s.update([7.5, 7.5, 1.7]);
  check(s.inflight.size === 3, 'at most maxInflight requests at once');
  const first = log.started.slice(0, 3);
  check(first.every((k) => k.startsWith('0/')), `nearest first: level 0 (${first})`);
  await settle(s, [7.5, 7.5, 1.7]);
  check(s.idle && s.loaded.size === s.wanted.length && s.loaded.size <= 40, `all ${s.wanted.length} wanted tiles loaded (${s.loaded.size} loaded, ${s.inflight.size} in flight, ${s.failed.size} failed)`);
  check(log.maxOpen <= 3 * 4, `HTTP requests at once: ${log.maxOpen}`);
  check(gpu.alive === s.loaded.size, 'one GPU record per loaded tile');
  const drawn = s.drawList();
  check(drawn.length === s.loaded.size, 'everything loaded is drawn');
  // a level change: move so a level-0 tile becomes wanted where its
  // level-1 parent is loaded; until it loads, the parent stands in
  const eye2 = [7.5, 7.5 + 40, 1.7];
  s.update(eye2);
  const missing = s.wanted.filter((w) => !s.loaded.has(w.key));
  check(missing.length > 0, `${missing.length} tiles to load after moving 40 m`);
  const list = s.drawList();
  const keys = new Set(list.map((g) => g.key));
  let covered = 0;
  for (const w of missing) {
    for (let l = w.level + 1; l <= MAX_LEVEL; l++) {
      const k = `${l}/${Math.floor(w.tx / 2 ** (l - w.level))}/${Math.floor(w.ty / 2 ** (l - w.level))}`;
      if (keys.has(k)) { covered++; break; }
    }
  }
  check(covered > 0, `missing tiles drawn through a loaded ancestor meanwhile (${covered} of ${missing.length})`);
  // no overlap in what is drawn: no drawn tile inside another drawn tile
  for (const a of list) {
    for (const b of list) {
      if (a === b || b.level <= a.level) continue;
      const S = 2 ** b.level;
      check(!(Math.floor(a.originTile[0] / S) * S === b.originTile[0] && Math.floor(a.originTile[1] / S) * S === b.originTile[1]),
        `drawn ${a.key} is not inside drawn ${b.key}`);
    }
  }
  await settle(s, eye2);
  check(s.counters.released > 0 && gpu.alive === s.loaded.size, `tiles behind released (${s.counters.released}), GPU follows`);
  // jump far while loading: requests for the old place are aborted
  const eye3 = [7.5 + 5000, 7.5, 1.7];
  s.update(eye3);
  const before = log.aborted;
  s.update([7.5 + 10000, 7.5, 1.7]);
  check(log.aborted > before && s.counters.aborted > 0, `requests out of range aborted (${log.aborted - before})`);
  await settle(s, [7.5 + 10000, 7.5, 1.7]);
  check(gpu.alive === s.loaded.size && s.loaded.size === s.wanted.length, 'only the new place is held');
  check(s.counters.maxHeld <= 40 && s.counters.maxInflight <= 3, `budget kept (${s.counters.maxHeld} held, ${s.counters.maxInflight} at once)`);
  // another seed: everything goes
  s.reset(14, 'default', 'default');
  check(gpu.alive === 0 && s.loaded.size === 0 && s.inflight.size === 0, 'reset releases every tile');
});

console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
