// test_page.mjs - browser tests of the web page against the real server.
//   node tests/web/test_page.mjs CASE      (CTest runs one process per case)
// Cases: load, seed, view, upload, recipe, errors, compare. See docs/web.md.

import crypto from 'node:crypto';
import {
  CHROMIUM_ARGS, capture, check, colourCount, loadDeps, meanAbsDiff, newPage, nonSkyFraction, runCase, waitScene,
} from './lib.mjs';

const KINDS = ['sapling', 'bush', 'shrub', 'tree'];
const UPLOAD_TOKEN = 'test-token-3f9a';   // the upload case's server runs with --token

// Pages open with ?t=0 (bob frozen at t = 0) so the page draws only when
// something changes and SwiftShader leaves the CPU to the test.
async function openPage(browser, server, query = '', size) {
  const p = await newPage(browser, size);
  const q = query ? `${query}&t=0` : '?t=0';
  await p.page.goto(`${server.url}/${q}`);
  return p;
}

async function overlayCounts(page) {
  return page.evaluate(() => ({ ...window.understory.state.counts }));
}

async function manifestCounts(server, seed, query = '') {
  const r = await fetch(`${server.url}/v1/scenes/${seed}${query}`);
  if (!r.ok) throw new Error(`manifest ${seed}${query}: HTTP ${r.status}`);
  const m = await r.json();
  const out = {};
  for (const f of m.foliage) out[f.kind] = f.count;
  return out;
}

/** A test-made scene map: red rises from left to right, green in the top half, blue in a square. */
async function makeMap(size = 64) {
  const { PNG } = await import('pngjs');
  const png = new PNG({ width: size, height: size });
  for (let y = 0; y < size; y++) {
    for (let x = 0; x < size; x++) {
      const i = (y * size + x) * 4;
      png.data[i] = Math.round((255 * x) / (size - 1));
      png.data[i + 1] = y < size / 2 ? 255 : 0;
      png.data[i + 2] = x > size / 4 && x < size / 2 && y > size / 2 ? 255 : 0;
      png.data[i + 3] = 255;
    }
  }
  return PNG.sync.write(png);
}

async function textOf(page, sel) {
  return page.$eval(sel, (e) => (e.hidden ? '' : e.textContent));
}

const cases = {
  // The page loads with no console errors, draws a non-blank picture, and the
  // overlay shows the same instance counts as the server's manifest.
  async load({ server, browser }) {
    const { page, errors } = await newPage(browser);
    // hold height.f32 back until the progress display has been seen
    let release;
    const held = new Promise((r) => { release = r; });
    await page.route(/height\.f32/, async (route) => { await held; await route.continue(); });
    await page.goto(`${server.url}/?t=0`);
    await page.waitForFunction(() => /KiB/.test(document.getElementById('status-text').textContent)
      && document.getElementById('progress').value > 0, null, { timeout: 30000 });
    const prog = await page.evaluate(() => [document.getElementById('status-text').textContent, document.getElementById('progress').value]);
    console.log(`progress while loading: "${prog[0]}" ${prog[1].toFixed(2)}`);
    check(!(await page.isHidden('#status')) && prog[1] > 0 && prog[1] < 1, 'progress is shown while the blobs load');
    release();
    const firstFrameMs = await page.evaluate(() => window.understory.ready);
    await waitScene(page);
    check(Number.isFinite(firstFrameMs), `first complete frame after ${Math.round(firstFrameMs)} ms`);
    const img = await capture(page);
    check(img.width === 400 && img.height === 225, `canvas is the viewport size (${img.width}x${img.height})`);
    const ns = nonSkyFraction(img);
    const cc = colourCount(img);
    console.log(`non-sky fraction ${ns.toFixed(3)}, distinct colours ${cc}`);
    check(ns > 0.3, 'canvas is not blank: most pixels are not sky');
    check(cc > 100, 'canvas is textured: many distinct colours');
    // sky shows in the top rows (the camera looks slightly down, trees may cover some)
    const st = page.url();
    check(/[?&]seed=13(&|$)/.test(st), `URL carries the starting seed 13 (${st})`);
    check(await page.isHidden('#status') && await page.isHidden('#error'), 'no status or error box once drawn');
    const want = await manifestCounts(server, 13);
    const got = await overlayCounts(page);
    for (const k of KINDS) check(got[k] === want[k], `overlay ${k} count ${got[k]} equals the manifest's ${want[k]}`);
    const ov = await page.textContent('#ov-counts');
    check(ov.includes(`tree ${want.tree}`), `overlay text shows the counts: "${ov}"`);
    await page.evaluate(() => window.understory.setTime(null));   // live bob: the page animates
    await page.waitForFunction(() => Number(document.getElementById('ov-fps').textContent) > 0, null, { timeout: 20000 });
    const fps = await page.textContent('#ov-fps');
    check(Number(fps) > 0, `overlay shows a frame rate while the bob animates (${fps} fps)`);
    await page.evaluate(() => window.understory.setTime(0));
    check(errors.length === 0, `no console errors${errors.length ? ': ' + errors.join(' | ') : ''}`);
  },

  // Arrow keys step the seed: URL, overlay and picture change; back again gives the same picture.
  async seed({ server, browser }) {
    const { page, errors } = await openPage(browser, server, '?seed=41');
    await waitScene(page);
    await page.evaluate(() => window.understory.setTime(0));
    const a = await capture(page);
    check(await page.evaluate(() => window.understory.state.seed) === 41, 'seed from the URL (41)');
    await page.focus('#view');
    await page.keyboard.press('ArrowRight');
    await page.waitForFunction(() => window.understory.state.sceneKey.startsWith('42|'));
    await waitScene(page);
    const b = await capture(page);
    check(/[?&]seed=42(&|$)/.test(page.url()), `ArrowRight -> URL seed=42 (${page.url()})`);
    check((await page.textContent('#ov-seed')) === '42', 'overlay shows seed 42');
    const d = meanAbsDiff(a, b);
    console.log(`mean abs difference seed 41 vs 42: ${d.toFixed(2)}`);
    check(d > 2, 'the picture changed with the seed');
    const want = await manifestCounts(server, 42);
    const got = await overlayCounts(page);
    check(KINDS.every((k) => got[k] === want[k]), 'counts are those of seed 42');
    await page.keyboard.press('ArrowLeft');
    await page.waitForFunction(() => window.understory.state.sceneKey.startsWith('41|'));
    await waitScene(page);
    const c = await capture(page);
    const d2 = meanAbsDiff(a, c);
    check(d2 < 0.01, `ArrowLeft returns to seed 41 and the same picture (diff ${d2.toFixed(4)})`);
    // the seed field
    await page.fill('#seed', '4294967295');
    await page.press('#seed', 'Enter');
    await page.waitForFunction(() => window.understory.state.sceneKey.startsWith('4294967295|'));
    await waitScene(page);
    check(/seed=4294967295/.test(page.url()), 'seed field -> 4294967295');
    await page.focus('#view');
    await page.keyboard.press('ArrowRight');
    await page.waitForFunction(() => window.understory.state.sceneKey.startsWith('0|'));
    check(true, 'ArrowRight past 4294967295 wraps to 0');
    check(errors.length === 0, `no console errors${errors.length ? ': ' + errors.join(' | ') : ''}`);
  },

  // Bob on/off in the URL, free camera changes the view, reset restores it, screenshot downloads a PNG.
  async view({ server, browser }) {
    const { page, errors } = await openPage(browser, server, '?seed=13');
    await waitScene(page);
    await page.evaluate(() => window.understory.setTime(0));
    const ref = await capture(page);
    await page.uncheck('#bob');
    check(/[?&]bob=0/.test(page.url()), 'bob off is in the URL');
    const noBob0 = await capture(page);
    await page.evaluate(() => window.understory.setTime(5));
    const noBob5 = await capture(page);
    check(meanAbsDiff(noBob0, noBob5) < 0.01, 'with bob off, time does not move the camera');
    await page.check('#bob');
    const bob5 = await capture(page);
    check(meanAbsDiff(ref, bob5) > 0.5, 'with bob on, t=5 differs from t=0');
    await page.evaluate(() => window.understory.setTime(0));
    // ambient occlusion off and on again (the URL follows, as render.png's ao=0)
    await page.uncheck('#ao');
    check(/[?&]ao=0/.test(page.url()), 'ambient occlusion off is in the URL');
    const noAo = await capture(page);
    check(meanAbsDiff(ref, noAo) > 1, `ambient occlusion off changes the picture (${meanAbsDiff(ref, noAo).toFixed(2)})`);
    await page.check('#ao');
    check(!/[?&]ao=0/.test(page.url()), 'ambient occlusion on: not in the URL');
    check(meanAbsDiff(ref, await capture(page)) < 0.01, 'ambient occlusion on again: the first picture');
    // free camera: drag on the canvas
    await page.mouse.move(40, 150);
    await page.mouse.down();
    await page.mouse.move(110, 170, { steps: 4 });
    await page.mouse.up();
    check(await page.isChecked('#free-cam'), 'dragging turns the free camera on');
    const free = await capture(page);
    check(meanAbsDiff(ref, free) > 2, 'the free camera changes the view');
    await page.click('#cam-reset');
    const back = await capture(page);
    check(meanAbsDiff(ref, back) < 0.01, 'reset camera returns to the reference view');
    const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#screenshot')]);
    const file = await dl.path();
    const { PNG } = await import('pngjs');
    const fs = await import('node:fs');
    const shot = PNG.sync.read(fs.readFileSync(file));
    check(shot.width === 400 && shot.height === 225 && nonSkyFraction(shot) > 0.3,
      `screenshot ${dl.suggestedFilename()} is a ${shot.width}x${shot.height} PNG of the scene`);
    check(errors.length === 0, `no console errors${errors.length ? ': ' + errors.join(' | ') : ''}`);
  },

  // Upload a test-made PNG by the file picker (after giving the server's
  // token when the first try gets 401) and by drag and drop.
  async upload({ server, browser }) {
    const { page, errors } = await openPage(browser, server, '?seed=7');
    await waitScene(page);
    await page.evaluate(() => window.understory.setTime(0));
    const before = await capture(page);
    const png = await makeMap(64);
    const id = crypto.createHash('sha256').update(png).digest('hex');
    // this server runs with --token: the first try is refused and asks for it
    check(await page.isHidden('#token-row'), 'no token field before it is needed');
    await page.setInputFiles('#map-file', { name: 'test-map.png', mimeType: 'image/png', buffer: png });
    await page.waitForSelector('#error:not([hidden])');
    const e401 = await textOf(page, '#error-text');
    console.log(`upload without token -> "${e401}"`);
    check(/HTTP 401/.test(e401) && await page.isVisible('#token-row'), 'a 401 shows the message and the token field');
    await page.fill('#token', UPLOAD_TOKEN);
    await page.press('#token', 'Enter');
    await page.click('#error-close');
    await page.setInputFiles('#map-file', { name: 'test-map.png', mimeType: 'image/png', buffer: png });
    await page.waitForFunction((want) => window.understory.state.sceneKey === `7|${want}|default`, id, { timeout: 60000 });
    await waitScene(page);
    check(page.url().includes(`map=${id}`), 'the URL names the uploaded map by its sha256');
    check(!page.url().includes(UPLOAD_TOKEN), 'the token is not in the URL');
    const stored = await fetch(`${server.url}/v1/maps/${id}`);
    check(stored.ok && Buffer.from(await stored.arrayBuffer()).equals(png), 'the server stored exactly the uploaded bytes');
    const after = await capture(page);
    const d = meanAbsDiff(before, after);
    console.log(`mean abs difference default map vs uploaded map: ${d.toFixed(2)}`);
    check(d > 2, 'the picture shows the uploaded map');
    const want = await manifestCounts(server, 7, `?map=${id}`);
    const got = await overlayCounts(page);
    check(KINDS.every((k) => got[k] === want[k]), 'counts are those of the uploaded map');
    // drag and drop of a second map
    const png2 = await makeMap(32);
    const id2 = crypto.createHash('sha256').update(png2).digest('hex');
    await page.evaluate(async (b64) => {
      const bytes = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
      const dt = new DataTransfer();
      dt.items.add(new File([bytes], 'dropped.png', { type: 'image/png' }));
      for (const type of ['dragenter', 'dragover', 'drop']) {
        document.body.dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
      }
    }, png2.toString('base64'));
    await page.waitForFunction((want) => window.understory.state.sceneKey === `7|${want}|default`, id2, { timeout: 60000 });
    await waitScene(page);
    check(page.url().includes(`map=${id2}`), 'drag and drop uploads and shows the dropped map');
    // a map whose red channel is 1 everywhere: 2 m of ground under the
    // reference eye (z = 2); the default camera keeps 1.2 m above it and
    // sees mostly ground
    const { PNG } = await import('pngjs');
    const high = new PNG({ width: 16, height: 16 });
    for (let i = 0; i < 256; i++) high.data.set([255, 128, 40, 255], i * 4);
    const png3 = PNG.sync.write(high);
    const id3 = crypto.createHash('sha256').update(png3).digest('hex');
    await page.setInputFiles('#map-file', { name: 'high.png', mimeType: 'image/png', buffer: png3 });
    await page.waitForFunction((want) => window.understory.state.sceneKey === `7|${want}|default`, id3, { timeout: 60000 });
    await waitScene(page);
    const cam = await page.evaluate(() => window.understory.camera());
    check(cam.eye[2] >= 2.1 + 1.2, `high map: the eye is raised above the ground (z ${cam.eye[2].toFixed(2)})`);
    const highShot = await capture(page);
    check(nonSkyFraction(highShot) > 0.55, `high map: the default camera sees mostly ground (${nonSkyFraction(highShot).toFixed(2)})`);
    // a non-PNG file is refused with a readable message
    await page.setInputFiles('#map-file', { name: 'notes.png', mimeType: 'image/png', buffer: Buffer.from('not a png at all') });
    await page.waitForSelector('#error:not([hidden])');
    const msg = await textOf(page, '#error-text');
    console.log(`error shown: ${msg}`);
    check(/HTTP 4\d\d/.test(msg), 'a corrupt upload shows the server\'s 4xx error');
    const unexpected = errors.filter((e) => !/status of 4\d\d/.test(e));   // the 401 and the refused upload
    check(unexpected.length === 0, `no console errors besides the refused upload${unexpected.length ? ': ' + unexpected.join(' | ') : ''}`);
  },

  // The recipe panel posts a recipe and the overlay counts follow it.
  async recipe({ server, browser }) {
    const { page, errors } = await openPage(browser, server, '?seed=13');
    await waitScene(page);
    const before = await overlayCounts(page);
    await page.waitForFunction(() => document.getElementById('d-bush').value !== '');
    check(Number(await page.inputValue('#d-bush')) === 30, 'the panel shows the default bush density (30)');
    check(Number(await page.inputValue('#tree-limit')) === 60, 'the panel shows the default tree limit (60)');
    await page.fill('#d-bush', '3');
    await page.fill('#d-sapling', '0');
    await page.fill('#tree-limit', '7');
    await page.click('#recipe-apply');
    await page.waitForFunction(() => /^13\|default\|[0-9a-f]{64}$/.test(window.understory.state.sceneKey), null, { timeout: 60000 });
    await waitScene(page);
    const id = await page.evaluate(() => window.understory.state.recipe);
    check(page.url().includes(`recipe=${id}`), 'the URL names the posted recipe');
    const after = await overlayCounts(page);
    console.log(`counts before ${JSON.stringify(before)} after ${JSON.stringify(after)}`);
    check(after.sapling === 0, 'sapling density 0 -> no saplings');
    check(after.tree <= 7 && after.tree < before.tree, 'tree limit 7 caps the trees');
    check(after.bush < before.bush / 4, 'bush density 30 -> 3 cuts the bushes');
    check(after.shrub === before.shrub, 'shrubs untouched');
    const want = await manifestCounts(server, 13, `?recipe=${id}`);
    check(KINDS.every((k) => after[k] === want[k]), 'counts equal the server\'s manifest for the new recipe');
    const r = await (await fetch(`${server.url}/v1/recipes/${id}`)).json();
    check(r.foliage.bush.density === 3 && r.foliage.tree.limit === 7, 'the stored recipe has the panel\'s values');
    // shared URL: a new page with the same URL shows the same counts
    const second = await openPage(browser, server, `?seed=13&recipe=${id}`);
    await waitScene(second.page);
    const c2 = await overlayCounts(second.page);
    check(KINDS.every((k) => c2[k] === after[k]), 'the URL reproduces the view in a new page');
    check(errors.length + second.errors.length === 0, 'no console errors');
  },

  // Broken server responses show a readable message.
  async errors({ server, browser }) {
    // 1. garbage from the manifest route
    {
      const { page } = await newPage(browser);
      await page.route(/\/v1\/scenes\/13(\?|$)/, (route) => route.fulfill({ status: 500, contentType: 'text/plain', body: 'garbage \u0000\u0001' }));
      await page.goto(`${server.url}/?seed=13&t=0`);
      await page.waitForSelector('#error:not([hidden])', { timeout: 30000 });
      const msg = await textOf(page, '#error-text');
      console.log(`500 garbage -> "${msg}"`);
      check(/HTTP 500/.test(msg), 'a 500 from the manifest shows the status');
      check(await page.evaluate(() => window.understory.state.status) === 'error', 'state is error');
    }
    // 2. a 200 with a body that is not JSON
    {
      const { page } = await newPage(browser);
      await page.route(/\/v1\/scenes\/13(\?|$)/, (route) => route.fulfill({ status: 200, contentType: 'application/json', body: '{"grid": [' }));
      await page.goto(`${server.url}/?seed=13&t=0`);
      await page.waitForSelector('#error:not([hidden])', { timeout: 30000 });
      const msg = await textOf(page, '#error-text');
      console.log(`truncated JSON -> "${msg}"`);
      check(/invalid JSON/i.test(msg), 'a truncated manifest is reported as invalid JSON');
    }
    // 3. a truncated blob
    {
      const { page } = await newPage(browser);
      await page.route(/height\.f32/, (route) => route.fulfill({ status: 200, contentType: 'application/octet-stream', body: Buffer.alloc(100) }));
      await page.goto(`${server.url}/?seed=13&t=0`);
      await page.waitForSelector('#error:not([hidden])', { timeout: 30000 });
      const msg = await textOf(page, '#error-text');
      console.log(`short blob -> "${msg}"`);
      check(/height\.f32.*expected \d+ bytes, got 100/.test(msg), 'a short blob names the blob and the sizes');
    }
    // 4. unknown map: the server's own JSON error message
    {
      const { page } = await newPage(browser);
      const zero = '0'.repeat(64);
      await page.goto(`${server.url}/?seed=13&t=0&map=${zero}`);
      await page.waitForSelector('#error:not([hidden])', { timeout: 30000 });
      const msg = await textOf(page, '#error-text');
      const body = await (await fetch(`${server.url}/v1/scenes/13?map=${zero}`)).json();
      console.log(`unknown map -> "${msg}"`);
      check(msg.includes(body.error.message) && /HTTP 404/.test(msg), 'an unknown map shows the server\'s 404 message');
    }
    // 5. a browser without WebGL
    {
      const { chromium, chromiumPath } = await loadDeps();
      const noGl = await chromium.launch({ executablePath: chromiumPath, headless: true, args: [...CHROMIUM_ARGS, '--disable-webgl', '--disable-webgl2'] });
      try {
        const { page } = await newPage(noGl);
        await page.goto(`${server.url}/?seed=13&t=0`);
        await page.waitForSelector('#error:not([hidden])', { timeout: 30000 });
        const msg = await textOf(page, '#error-text');
        console.log(`no WebGL -> "${msg}"`);
        check(/no WebGL2/.test(msg), 'a browser without WebGL2 is told so');
      } finally {
        await noGl.close();
      }
    }
    // 6. a module that cannot be loaded (gl-matrix missing under /vendor/:
    // the server was built without `npm ci`): main.js never runs, the page says so
    {
      const { page } = await newPage(browser);
      await page.route(/\/vendor\/gl-matrix\/esm\/index\.js/, (route) => route.fulfill({
        status: 404, contentType: 'application/json', body: '{"error":{"status":404,"code":"not_found","message":"no"}}' }));
      await page.goto(`${server.url}/?seed=13&t=0`);
      await page.waitForSelector('#error:not([hidden])', { timeout: 30000 });
      const msg = await textOf(page, '#error-text');
      console.log(`module missing -> "${msg}"`);
      check(/gl-matrix\/esm\/index\.js answered HTTP 404.*npm ci/.test(msg), 'a missing module is named on the page');
      check(await page.evaluate(() => window.understory === undefined), 'main.js did not run');
    }
    // 7. the server goes away
    {
      const { page } = await newPage(browser);
      await page.goto(`${server.url}/?seed=13&t=0`);
      await waitScene(page);
      await server.stop();
      await page.focus('#view');
      await page.keyboard.press('ArrowRight');
      await page.waitForSelector('#error:not([hidden])', { timeout: 30000 });
      const msg = await textOf(page, '#error-text');
      console.log(`server down -> "${msg}"`);
      check(/Cannot reach the server/.test(msg), 'a stopped server is reported as unreachable');
    }
  },
};

const name = process.argv[2];
if (!cases[name]) {
  console.error(`usage: test_page.mjs ${Object.keys(cases).join('|')}`);
  process.exit(2);
}
await runCase(`web_${name}`, cases[name], { serverArgs: name === 'upload' ? ['--token', UPLOAD_TOKEN] : [] });
