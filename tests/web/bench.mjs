// bench.mjs - web page figures (label bench; reported, never asserted):
//  - navigation -> first complete frame (new browser context each run, so no
//    HTTP cache; the first run also makes the server generate the scene),
//  - seed switch: ArrowRight -> first complete frame of the next seed
//    (new, uncached scenes on the server),
//  - bytes on the wire per scene (manifest + blobs the page fetches), with
//    and without gzip, from raw HTTP requests and from the browser's
//    Resource Timing (encodedBodySize vs decodedBodySize).
// Median of RUNS runs (UNDERSTORY_BENCH_RUNS, default 5). Chromium with
// SwiftShader (CPU) WebGL2 at 1280x720 unless UNDERSTORY_BENCH_SIZE=WxH.

import http from 'node:http';
import { newPage, runCase, waitScene } from './lib.mjs';

const RUNS = Number(process.env.UNDERSTORY_BENCH_RUNS || 5);
const [W, H] = (process.env.UNDERSTORY_BENCH_SIZE || '1280x720').split('x').map(Number);

const median = (a) => { const s = [...a].sort((x, y) => x - y); const m = s.length >> 1; return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2; };
const fmt = (a) => `median ${median(a).toFixed(0)} ms (min ${Math.min(...a).toFixed(0)}, max ${Math.max(...a).toFixed(0)}, n=${a.length})`;

function rawGet(url, encoding) {
  return new Promise((resolve, reject) => {
    http.get(url, { headers: { 'Accept-Encoding': encoding } }, (res) => {
      let body = 0;
      res.on('data', (d) => { body += d.length; });
      res.on('end', () => {
        const headerBytes = res.rawHeaders.reduce((a, h, i) => a + h.length + (i % 2 ? 2 : 2), 0) + 20;
        resolve({ status: res.statusCode, body, headers: headerBytes, encoding: res.headers['content-encoding'] || 'identity' });
      });
    }).on('error', reject);
  });
}

async function sceneUrls(server, seed) {
  const mu = `${server.url}/v1/scenes/${seed}`;
  const m = await (await fetch(mu)).json();
  const rel = [m.grids.height.url, m.grids.variant.url, m.grids.leaf_layer.url, ...m.foliage.map((f) => f.url)];
  return [mu, ...rel.map((u) => new URL(u, mu).href)];
}

await runCase('web_bench', async ({ server, browser }) => {
  console.log(`web bench: Chromium SwiftShader WebGL2, ${W}x${H}, ${RUNS} runs`);

  // 1. navigation -> first complete frame
  const nav = [];
  const parts = { assets: [], scene: [], draw: [] };
  for (let i = 0; i < RUNS; i++) {
    const { context, page } = await newPage(browser, { width: W, height: H });
    const t0 = Date.now();
    await page.goto(`${server.url}/?seed=13`);
    const inPage = await page.evaluate(() => window.understory.ready);
    const outside = Date.now() - t0;
    const tm = await page.evaluate(() => window.understory.state.timings);
    nav.push(inPage);
    parts.assets.push(tm.assetsMs); parts.scene.push(tm.lastLoadMs); parts.draw.push(tm.firstDrawMs);
    console.log(`  run ${i + 1}: first complete frame ${inPage.toFixed(0)} ms after navigation start (${outside} ms seen from node; main.js ran at ${tm.startMs.toFixed(0)}, assets ${tm.assetsMs.toFixed(0)}, scene ${tm.lastLoadMs.toFixed(0)} (fetch in parallel with the assets, then upload), first draw ${tm.firstDrawMs.toFixed(0)})${i === 0 ? ' [server generated the scene]' : ''}`);
    await context.close();
  }
  console.log(`BENCH web first_frame_ms ${fmt(nav)}`);
  console.log(`BENCH web first_frame_warm_ms ${fmt(nav.slice(1))}`);
  console.log(`BENCH web first_frame_parts assets ${fmt(parts.assets)}; scene ${fmt(parts.scene)}; first draw ${fmt(parts.draw)}`);

  // 2. seed switch
  const { context, page } = await newPage(browser, { width: W, height: H });
  await page.goto(`${server.url}/?seed=1000`);
  await waitScene(page, 90000);
  await page.evaluate(() => window.understory.setTime(0));
  const sw = [];
  for (let i = 1; i <= RUNS; i++) {
    await page.focus('#view');
    await page.keyboard.press('ArrowRight');
    await page.waitForFunction((s) => window.understory.state.sceneKey.startsWith(`${s}|`)
      && window.understory.state.timings.lastSwitchMs !== null, 1000 + i, { timeout: 90000 });
    await waitScene(page, 90000);
    const ms = await page.evaluate(() => window.understory.state.timings.lastSwitchMs);
    sw.push(ms);
  }
  console.log(`BENCH web seed_switch_ms ${fmt(sw)}`);
  const frame = await page.evaluate(async () => {
    const t = []; for (let i = 0; i < 5; i++) { const a = performance.now(); window.understory.capture(); t.push(performance.now() - a); }
    return t;
  });
  console.log(`BENCH web frame_ms ${fmt(frame)} (draw + readback at ${W}x${H})`);

  // 3. bytes per scene, browser view
  const rt = await page.evaluate((seed) => performance.getEntriesByType('resource')
    .filter((e) => new RegExp(`/v1/scenes/${seed}(/|\\?|$)`).test(e.name))
    .map((e) => ({ name: e.name, transfer: e.transferSize, encoded: e.encodedBodySize, decoded: e.decodedBodySize })), 1000 + RUNS);
  const sum = (k) => rt.reduce((a, e) => a + e[k], 0);
  console.log(`BENCH web scene_bytes_browser seed ${1000 + RUNS}: ${rt.length} responses, body on the wire ${sum('encoded')} B (gzip), decoded ${sum('decoded')} B, transfer incl. headers ${sum('transfer')} B`);
  await context.close();

  // 4. bytes of the shared assets (once per browser; cacheable), and the page itself
  {
    const idx = await (await fetch(`${server.url}/assets/index.json`)).json();
    const urls = idx.files.map((f) => new URL(f.url, server.url).href);
    const page = ['/', '/web/style.css', '/web/js/main.js', '/web/js/api.js', '/web/js/scene.js', '/web/js/renderer.js',
      '/web/js/gl.js', '/web/js/mips.js', '/web/js/obj.js', '/web/js/camera.js'].map((u) => server.url + u);
    for (const [what, list] of [['assets', urls], ['page', page]]) {
      let gz = 0, id = 0;
      for (const u of list) { gz += (await rawGet(u, 'gzip')).body; id += (await rawGet(u, 'identity')).body; }
      console.log(`BENCH web ${what}_bytes: ${list.length} files, gzip ${gz} B, identity ${id} B`);
    }
  }

  // 5. bytes per scene, raw HTTP with and without gzip
  for (const seed of [13, 1000 + RUNS]) {
    const urls = await sceneUrls(server, seed);
    let gz = 0, id = 0, gzH = 0, idH = 0;
    for (const u of urls) {
      const a = await rawGet(u, 'gzip');
      const b = await rawGet(u, 'identity');
      gz += a.body; gzH += a.headers; id += b.body; idH += b.headers;
    }
    console.log(`BENCH web scene_bytes seed ${seed}: ${urls.length} requests, gzip ${gz} B body (+~${gzH} B headers), identity ${id} B body (+~${idH} B headers), ratio ${(gz / id).toFixed(3)}`);
  }
});
