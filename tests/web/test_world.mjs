// test_world.mjs - the page's world mode (docs/web.md, "World mode") in
// Chromium against the real server.
//   node tests/web/test_world.mjs CASE     (CTest runs one process per case)
// Cases:
//   walk   the camera walks 100 m in a straight line: every frame is drawn
//          (no sky in the bottom 40 % of any frame: no blank frame, no hole
//          or crack below the horizon), the eye stays 1.7 m above the
//          ground it stands on, tile requests stay within the budget (tiles
//          held, requests at once: the page's counters and the browser's
//          own view of the network), and memory stays bounded: tiles are
//          released as they fall behind (the page's tile table and its GL
//          object count), the JS heap after 100 m is not larger than after
//          the first 50 m by more than a tile's worth. Prints the frame
//          time while walking (SwiftShader).
//   input  the keys and the mouse through the real event path: W/S/A/D and
//          arrows move, shift runs, dragging turns, fly mode rises with
//          space, walk mode holds 1.7 m; arrows do not change the seed; the
//          permalink keeps the camera.
//   far    a camera at tile (1000000, -1000000) draws; jumping far away
//          aborts the requests that fell out of range and releases every
//          tile left behind; an unreachable server is an error message.

import { check, newPage, runCase } from './lib.mjs';

const VIEW = '&view=120&lod=8&tiles=64&mb=96';
const W = 400, H = 225;

async function openWorld(browser, server, query = '') {
  const p = await newPage(browser, { width: W, height: H });
  const tileRequests = { open: 0, max: 0, total: 0, aborted: 0 };
  const isTile = (u) => u.includes('/v1/worlds/');
  p.page.on('request', (r) => { if (isTile(r.url())) { tileRequests.open++; tileRequests.total++; tileRequests.max = Math.max(tileRequests.max, tileRequests.open); } });
  p.page.on('requestfinished', (r) => { if (isTile(r.url())) tileRequests.open--; });
  p.page.on('requestfailed', (r) => {
    if (!isTile(r.url())) return;
    tileRequests.open--;
    if (/ABORTED/i.test(r.failure() ? r.failure().errorText : '')) tileRequests.aborted++;
  });
  await p.page.goto(`${server.url}/?world=1&seed=13${VIEW}${query}`);
  return { ...p, tileRequests };
}

async function status(page) {
  return page.evaluate(() => window.understory.world && window.understory.world.status());
}

async function waitIdle(page, what, ms = 180000) {
  const t0 = Date.now();
  for (;;) {
    const st = await status(page);
    if (st && st.idle && st.loaded > 0 && st.frames > 0) return st;
    if (Date.now() - t0 > ms) throw new Error(`${what}: tiles still loading after ${ms} ms: ${JSON.stringify(st)}`);
    await new Promise((r) => setTimeout(r, 250));
  }
}

const probe = (page) => page.evaluate(([w, h]) => window.understory.world.probe(w, h), [W, H]);
const median = (a) => { const s = [...a].sort((x, y) => x - y); return s[Math.floor(s.length / 2)]; };

const cases = {
  async walk({ server, browser }) {
    const { page, errors, tileRequests } = await openWorld(browser, server);
    const st0 = await waitIdle(page, 'start');
    console.log(`start: ${st0.loaded} tiles, ${(st0.bytes / 1048576).toFixed(1)} MiB, ${st0.glObjects} GL objects`);
    const b = st0.budget;
    check(b.maxTiles === 64 && b.maxInflight === 4 && b.view === 120 && b.lod === 8, 'the budget of the URL');
    const first = await probe(page);
    check(first.ok && first.skyLow === 0 && first.skyTop > 0.3, `first frame: ground below (${first.skyLow}), sky on top (${first.skyTop.toFixed(2)})`);
    check(first.ground !== null && Math.abs(first.eye[2] - first.ground - 1.7) < 1e-6,
      `walk mode: eye ${first.eye[2].toFixed(3)} m = ground ${first.ground.toFixed(3)} + 1.7`);
    const start = first.eye.slice();
    const ms = [], bad = [];
    let heapHalf = null, maxLoaded = 0, maxGl = 0;
    const gc = () => page.evaluate(() => { if (window.gc) window.gc(); return performance.memory ? performance.memory.usedJSHeapSize : null; });
    // 100 m along +y in 2 m steps at a jogger's pace at most (2 m/s: 1 s of
    // streaming per step, faster than the walk speed), every frame read back
    for (let step = 1; step <= 50; step++) {
      const t = Date.now();
      await page.evaluate(() => window.understory.world.walk(2));
      const f = await probe(page);
      ms.push(f.ms);
      if (!f.ok || f.skyLow > 0) bad.push(`step ${step}: ok ${f.ok}, sky below the horizon ${f.skyLow}, ${f.tiles} tiles`);
      if (f.ground !== null && Math.abs(f.eye[2] - f.ground - 1.7) > 1e-6) bad.push(`step ${step}: eye ${f.eye[2]} over ground ${f.ground}`);
      const st = await status(page);
      maxLoaded = Math.max(maxLoaded, st.loaded + st.inflight);
      maxGl = Math.max(maxGl, st.glObjects);
      if (step === 25) heapHalf = await gc();
      const left = 1000 - (Date.now() - t);
      if (left > 0) await new Promise((r) => setTimeout(r, left));
    }
    const end = await probe(page);
    check(bad.length === 0, `every frame drawn while walking 100 m (${bad.slice(0, 3).join('; ')})`);
    check(Math.abs(end.eye[0] - start[0]) < 1e-9 && Math.abs(end.eye[1] - start[1] - 100) < 1e-6,
      `a straight line: from (${start[0]}, ${start[1]}) to (${end.eye[0]}, ${end.eye[1].toFixed(3)})`);
    const st = await waitIdle(page, 'after the walk');
    const heapEnd = await gc();
    console.log(`walk: frame ${median(ms).toFixed(0)} ms median (min ${Math.min(...ms).toFixed(0)}, max ${Math.max(...ms).toFixed(0)}), ` +
      `${st.counters.requested} tile requests, ${st.counters.released} released, ${st.counters.aborted} aborted; ` +
      `held at most ${st.counters.maxHeld}, in flight at most ${st.counters.maxInflight}, ${(st.counters.maxBytes / 1048576).toFixed(1)} MiB at most; ` +
      `network: ${tileRequests.total} requests, ${tileRequests.max} at once; heap ${heapHalf} -> ${heapEnd}`);
    check(st.counters.maxHeld <= b.maxTiles && maxLoaded <= b.maxTiles, `tiles held within the budget (${st.counters.maxHeld}, ${maxLoaded} <= ${b.maxTiles})`);
    check(st.counters.maxInflight <= b.maxInflight, `tile loads at once within the budget (${st.counters.maxInflight} <= ${b.maxInflight})`);
    check(st.counters.maxBytes <= b.maxBytes + 2 * 1048576, `bytes within the budget (${st.counters.maxBytes})`);
    // a tile load is its manifest, then at most its 3 grids and 4 instance blobs
    check(tileRequests.max <= b.maxInflight * 7, `HTTP requests at once within the budget (${tileRequests.max} <= ${b.maxInflight * 7})`);
    check(st.counters.released > 10, `tiles left behind were released (${st.counters.released})`);
    check(st.loaded <= b.maxTiles && st.loaded === st.wanted, `the tile table holds what the camera needs (${st.loaded} of ${st.wanted})`);
    // GL objects: 7 per tile plus the shared mesh
    check(st.glObjects === st.loaded * 7 + 1 && maxGl <= b.maxTiles * 7 + 1, `GL objects follow the tile table (${st.glObjects}, at most ${maxGl})`);
    if (heapHalf !== null && heapEnd !== null) {
      check(heapEnd < heapHalf + 16 * 1048576, `JS heap bounded: ${(heapHalf / 1048576).toFixed(1)} MiB after 50 m, ${(heapEnd / 1048576).toFixed(1)} after 100 m`);
    }
    check(errors.length === 0, `no console errors (${errors.join('; ')})`);
  },

  async input({ server, browser }) {
    const { page, errors } = await openWorld(browser, server);
    await waitIdle(page, 'start');
    const seed0 = await page.evaluate(() => window.understory.state.seed);
    const eye = async () => (await status(page)).eye;
    await page.focus('#view');
    const hold = async (keys, ms) => {
      for (const k of keys) await page.keyboard.down(k);
      await page.waitForTimeout(ms);
      for (const k of [...keys].reverse()) await page.keyboard.up(k);
      await page.evaluate(() => window.understory.nextFrame());
    };
    // (speeds per second are checked in node: tests/web/test_world_modules.mjs)
    let e0 = await eye();
    await hold(['w'], 1500);
    let e1 = await eye();
    check(e1[1] - e0[1] > 0.05 && Math.abs(e1[0] - e0[0]) < 1e-6, `W walks forward (+y): ${(e1[1] - e0[1]).toFixed(2)} m`);
    await page.keyboard.down('Shift');
    await page.keyboard.down('w');
    const keys = await page.evaluate(() => [...window.understory.world.camera.keys]);
    await page.keyboard.up('w');
    await page.keyboard.up('Shift');
    check(keys.includes('ShiftLeft') && keys.includes('KeyW'), `shift + W held: running (${keys})`);
    e0 = await eye();
    await hold(['ArrowDown'], 1500);
    e1 = await eye();
    check(e1[1] < e0[1] - 0.05, `the down arrow walks back (${(e1[1] - e0[1]).toFixed(2)} m)`);
    e0 = e1;
    await hold(['a'], 1500);
    e1 = await eye();
    check(e1[0] < e0[0] - 0.05 && Math.abs(e1[1] - e0[1]) < 1e-6, `A steps left (-x facing +y): ${(e1[0] - e0[0]).toFixed(2)} m`);
    await hold(['ArrowRight'], 400);
    check((await page.evaluate(() => window.understory.state.seed)) === seed0, 'arrows do not change the seed in world mode');
    const f = await probe(page);
    check(f.ground !== null && Math.abs(f.eye[2] - f.ground - 1.7) < 1e-6, 'walking keeps the eye 1.7 m above the ground');
    // drag to look
    const yaw0 = await page.evaluate(() => window.understory.world.camera.yaw);
    await page.mouse.move(40, 150);   // left of the panel
    await page.mouse.down();
    await page.mouse.move(100, 130, { steps: 4 });
    await page.mouse.up();
    const cam = await page.evaluate(() => ({ yaw: window.understory.world.camera.yaw, pitch: window.understory.world.camera.pitch }));
    check(cam.yaw < yaw0 && cam.pitch > -0.12, `dragging turns right and looks up (yaw ${cam.yaw.toFixed(3)}, pitch ${cam.pitch.toFixed(3)})`);
    // fly: the walk box off, space rises
    await page.evaluate(() => { const c = document.getElementById('world-walk'); c.checked = false; c.dispatchEvent(new Event('change')); });
    check(!(await status(page)).walk, 'the walk box switches to fly mode');
    await page.focus('#view');
    e0 = await eye();
    await hold([' '], 1500);
    e1 = await eye();
    check(e1[2] > e0[2] + 0.1, `space rises in fly mode (${e0[2].toFixed(2)} -> ${e1[2].toFixed(2)})`);
    await page.evaluate(() => window.understory.nextFrame());
    await page.waitForTimeout(1200);   // the permalink follows within a second
    const url = new URL(page.url());
    check(url.searchParams.get('world') === '1' && url.searchParams.get('fly') === '1' && Number(url.searchParams.get('z')) > e0[2],
      `the permalink keeps world mode and the camera (${url.search})`);
    // reopen from the permalink: the same camera
    await page.goto(url.href);
    await waitIdle(page, 'permalink');
    const back = await status(page);
    check(!back.walk && Math.abs(back.eye[1] - e1[1]) < 0.01 && Math.abs(back.eye[2] - e1[2]) < 0.01, 'the permalink restores the fly camera');
    check(errors.length === 0, `no console errors (${errors.join('; ')})`);
  },

  async far({ server, browser }) {
    // 15000007 = tile 1000000 * 15 m + 7 m
    const { page, errors, tileRequests } = await openWorld(browser, server, '&x=15000007&y=-14999992');
    const st0 = await waitIdle(page, 'tile 10^6');
    const f = await probe(page);
    check(f.ok && f.skyLow === 0 && f.skyTop > 0.3, `tile (1000000, -1000000): ground below, sky on top (${f.skyLow}, ${f.skyTop.toFixed(2)})`);
    check(Math.abs(f.eye[2] - f.ground - 1.7) < 1e-6, 'tile 10^6: the eye 1.7 m above the ground');
    check(st0.anchor[0] === 1000000 && st0.anchor[1] === -1000000, `the anchor near the eye (${st0.anchor})`);
    // jump 10 km: everything behind goes, requests in flight for it are aborted
    await page.evaluate(() => { const w = window.understory.world; w.camera.eye[0] += 10000; w.camera.grounded = false; });
    await page.evaluate(() => window.understory.nextFrame());
    await page.waitForTimeout(150);
    await page.evaluate(() => { const w = window.understory.world; w.camera.eye[1] += 10000; w.camera.grounded = false; });
    await page.evaluate(() => window.understory.nextFrame());
    const st1 = await waitIdle(page, 'after the jump');
    check(st1.counters.aborted > 0 && tileRequests.aborted > 0,
      `requests out of range aborted (page ${st1.counters.aborted}, network ${tileRequests.aborted})`);
    check(st1.counters.released >= st0.loaded, `every tile left behind released (${st1.counters.released} >= ${st0.loaded})`);
    check(st1.glObjects === st1.loaded * 7 + 1, `GL objects of the new place only (${st1.glObjects} for ${st1.loaded} tiles)`);
    const g = await probe(page);
    check(g.ok && g.skyLow === 0, 'the new place draws');
    check(errors.length === 0, `no console errors while the server is up (${errors.join('; ')})`);
    // the server goes away: a readable error, the page keeps drawing what it has
    await server.stop();
    await page.evaluate(() => { const w = window.understory.world; w.camera.eye[0] += 2000; });
    await probe(page);   // a frame there asks for its tiles
    await page.waitForSelector('#error:not([hidden])', { timeout: 30000 });
    const msg = await page.$eval('#error-text', (e) => e.textContent);
    check(/Cannot reach the server/.test(msg), `an unreachable server is reported: "${msg.slice(0, 80)}"`);
    const other = errors.filter((e) => !/Failed to load resource: net::ERR_CONNECTION_REFUSED/.test(e));
    check(other.length === 0, `after it: only the browser's own refused-connection lines (${other.join('; ')})`);
  },
};

// The page's frame time while walking (label bench; reports, never
// asserts): 60 m at a walker's pace, every frame timed (draw + finish), the
// scene page's frame in the same browser for comparison.
cases.bench = async ({ server, browser }) => {
  const { page } = await openWorld(browser, server, '&view=160&lod=8&tiles=96&mb=128');
  const st = await waitIdle(page, 'start');
  const ms = [];
  for (let step = 0; step < 60; step++) {
    await page.evaluate(() => window.understory.world.walk(1));
    const f = await probe(page);
    ms.push(f.ms);
    await new Promise((r) => setTimeout(r, 300));
  }
  const end = await status(page);
  const scene = await newPage(browser, { width: W, height: H });
  await scene.page.goto(`${server.url}/?seed=13&t=0`);
  await scene.page.evaluate(() => window.understory.waitScene());
  const sceneMs = await scene.page.evaluate(() => {
    const r = window.understory.renderer, t = [];
    for (let i = 0; i < 9; i++) { const a = performance.now(); window.understory.capture(); r.finish(); t.push(performance.now() - a); }
    return t;
  });
  console.log(`world page, ${W}x${H} on SwiftShader, view 160 m, lod 8 m: ${st.loaded} tiles at the start, ${end.loaded} at the end`);
  console.log(`  frame while walking (draw + finish + read back): median ${median(ms).toFixed(0)} ms, min ${Math.min(...ms).toFixed(0)}, max ${Math.max(...ms).toFixed(0)} (${ms.length} frames)`);
  console.log(`  the scene page's frame (draw + read back as PNG), same browser: median ${median(sceneMs).toFixed(0)} ms, min ${Math.min(...sceneMs).toFixed(0)}`);
  console.log(`  drawn at the end: ${end.drawn.tiles} tiles, ${end.drawn.triangles} ground triangles, instances ${JSON.stringify(end.drawn.instances)}`);
};

const name = process.argv[2];
if (!cases[name]) {
  console.error(`usage: test_world.mjs ${Object.keys(cases).join('|')}`);
  process.exit(2);
}
await runCase(`web_world_${name}`, cases[name], { serverArgs: ['--gen-threads', '2'], browserArgs: ['--js-flags=--expose-gc'] });
