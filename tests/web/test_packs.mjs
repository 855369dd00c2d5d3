// test_packs.mjs - asset packs on the web page against the real server:
//   node tests/web/test_packs.mjs CASE    (compare | control)
// compare: the test pack (tests/lib/make_pack.sh: a JPEG moss, a red bark, a
//   leaf texture with alpha, a quad trunk, a Y-up shrub) through the page
//   (?assets=<id>) gives the picture of render.png?assets=<id> within the
//   tolerances of test_compare.mjs (SSIM, pixelmatch, mean abs diff), and
//   the pack did change the picture (the built-in render is far from it).
// control: the panel's asset field loads a pack, the URL carries it (a
//   permalink that reloads to the same pack), "built-in" goes back, an
//   unknown pack shows the server's 404 message and keeps the picture.

import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { ROOT, capture, check, meanAbsDiff, newPage, runCase, waitScene } from './lib.mjs';

const SSIM_MIN = Number(process.env.UNDERSTORY_SSIM_MIN || 0.97);
const PIXEL_MAX_FRACTION = Number(process.env.UNDERSTORY_PIXEL_MAX || 0.03);
const MEAN_MAX = Number(process.env.UNDERSTORY_MEAN_MAX || 3);
const W = 1280, H = 720;

function makePack(server) {
  const tool = process.env.ASSET_TOOL;
  if (!tool || !fs.existsSync(tool)) throw new Error(`ASSET_TOOL is not set to build/tests/asset_tool (got ${tool})`);
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'understory-pack-'));
  const id = execFileSync('bash', [path.join(ROOT, 'tests/lib/make_pack.sh'), server.url, dir],
    { env: { ...process.env, ASSET_TOOL: tool }, encoding: 'utf8' }).trim();
  fs.rmSync(dir, { recursive: true, force: true });
  check(/^[0-9a-f]{64}$/.test(id), `test pack uploaded: ${id.slice(0, 12)}…`);
  return id;
}

async function waitPack(page, id, ms = 90000) {
  await page.waitForFunction((want) => window.understory && window.understory.state.packLoaded === want
    && window.understory.state.status === 'ready', id, { timeout: ms });
  await page.evaluate(() => window.understory.nextFrame());
}

async function serverPng(server, query) {
  const { PNG } = await import('pngjs');
  const res = await fetch(`${server.url}/v1/scenes/13/render.png?width=${W}&height=${H}&t=0${query}`);
  const body = Buffer.from(await res.arrayBuffer());
  if (res.status === 503) throw new Error(`the server cannot render (503): ${body}`);
  check(res.status === 200, `render.png${query}: HTTP ${res.status}`);
  return PNG.sync.read(body);
}

async function compare(a, b) {
  const { PNG } = await import('pngjs');
  const { default: pixelmatch } = await import('pixelmatch');
  const ssimMod = await import('ssim.js');
  const ssim = ssimMod.ssim || (ssimMod.default && ssimMod.default.ssim) || ssimMod.default;
  const diff = new PNG({ width: W, height: H });
  const mismatched = pixelmatch(a.data, b.data, diff.data, W, H, { threshold: 0.1 });
  const { mssim } = ssim({ data: a.data, width: W, height: H }, { data: b.data, width: W, height: H });
  return { mssim, frac: mismatched / (W * H), mad: meanAbsDiff(a, b), diff };
}

const cases = {
  async compare({ server, browser }) {
    const id = makePack(server);
    const { page, errors } = await newPage(browser, { width: W, height: H });
    const server_img = serverPng(server, `&assets=${id}`);
    await page.goto(`${server.url}/?seed=13&t=0&assets=${id}`);
    await waitScene(page, 90000);
    await waitPack(page, id);
    await page.evaluate(() => { window.understory.setTime(0); window.understory.resetCamera(); });
    const web_img = await capture(page);
    check(web_img.width === W && web_img.height === H, `browser canvas is ${W}x${H}`);
    const srv = await server_img;
    const r = await compare(srv, web_img);
    console.log(`FIGURES pack: SSIM ${r.mssim.toFixed(4)}, pixelmatch(0.1) ${(100 * r.frac).toFixed(2)}%, mean abs diff ${r.mad.toFixed(2)}/255`);
    const { PNG } = await import('pngjs');
    const outDir = process.env.UNDERSTORY_WEB_OUT || path.join(os.tmpdir(), 'understory-web-packs');
    fs.mkdirSync(outDir, { recursive: true });
    fs.writeFileSync(path.join(outDir, 'server-pack.png'), PNG.sync.write(srv));
    fs.writeFileSync(path.join(outDir, 'web-pack.png'), PNG.sync.write(web_img));
    fs.writeFileSync(path.join(outDir, 'diff-pack.png'), PNG.sync.write(r.diff));
    console.log(`pictures in ${outDir}`);
    check(r.mssim >= SSIM_MIN, `SSIM ${r.mssim.toFixed(4)} >= ${SSIM_MIN}`);
    check(r.frac <= PIXEL_MAX_FRACTION, `mismatched pixels ${(100 * r.frac).toFixed(2)}% <= ${100 * PIXEL_MAX_FRACTION}%`);
    check(r.mad <= MEAN_MAX, `mean abs diff ${r.mad.toFixed(2)} <= ${MEAN_MAX}`);
    // the comparison can fail: the built-in picture is not the pack's
    const builtin = await serverPng(server, '');
    const c = await compare(builtin, web_img);
    console.log(`FIGURES built-in vs the page's pack picture: SSIM ${c.mssim.toFixed(4)}, mean abs diff ${c.mad.toFixed(2)}`);
    check(c.mad > 4 * MEAN_MAX && c.frac > 10 * PIXEL_MAX_FRACTION, 'the pack changed the page\'s picture (far from the built-in render)');
    const rx = await page.evaluate(() => document.getElementById('ov-assets').textContent);
    check(rx === `${id.slice(0, 10)}…`, `overlay names the pack (${rx})`);
    check(errors.length === 0, `no console errors${errors.length ? ': ' + errors.join(' | ') : ''}`);
    await page.context().close();
  },

  async control({ server, browser }) {
    const id = makePack(server);
    const { page, errors } = await newPage(browser);
    await page.goto(`${server.url}/?seed=13&t=0`);
    await waitScene(page, 90000);
    const before = await capture(page);
    await page.fill('#assets', id);
    await page.click('#assets-load');
    await waitPack(page, id);
    const url = new URL(page.url());
    check(url.searchParams.get('assets') === id, 'the URL carries assets=<pack id> (permalink)');
    const withPack = await capture(page);
    check(meanAbsDiff(before, withPack) > 5, `the pack changed the picture (mean abs diff ${meanAbsDiff(before, withPack).toFixed(1)})`);
    // the permalink: a new page from that URL shows the same pack
    const p2 = await newPage(browser);
    await p2.page.goto(page.url());
    await waitScene(p2.page, 90000);
    await waitPack(p2.page, id);
    const again = await capture(p2.page);
    check(meanAbsDiff(again, withPack) < 0.5, 'the permalink reloads to the same picture');
    await p2.context.close();
    // back to the built-in assets
    await page.click('#assets-default');
    await waitPack(page, 'default');
    check(!new URL(page.url()).searchParams.has('assets'), 'built-in: assets= leaves the URL');
    const back = await capture(page);
    check(meanAbsDiff(back, before) < 0.5, 'built-in: the picture is the built-in one again');
    // a pack the server does not have: its message, the picture kept
    const missing = 'e'.repeat(64);
    await page.fill('#assets', missing);
    await page.click('#assets-load');
    await page.waitForFunction(() => window.understory.state.status === 'error', null, { timeout: 60000 });
    const msg = await page.$eval('#error-text', (e) => e.textContent);
    check(/pack 'e+' not found \(HTTP 404, not_found\)/.test(msg), `unknown pack: the server's message (${msg})`);
    check(await page.evaluate(() => window.understory.state.packLoaded) === 'default', 'the built-in assets stay on screen');
    await page.fill('#assets', 'not-a-pack');
    await page.click('#assets-load');
    const msg2 = await page.$eval('#error-text', (e) => e.textContent);
    check(/not an asset pack id/.test(msg2), `a malformed id is refused on the page (${msg2})`);
    const unexpected = errors.filter((e) => !/status of 404/.test(e));   // the browser's line for the unknown pack
    check(unexpected.length === 0, `no console errors besides the unknown pack's 404${unexpected.length ? ': ' + unexpected.join(' | ') : ''}`);
  },
};

const name = process.argv[2];
if (!cases[name]) {
  console.error(`usage: test_packs.mjs ${Object.keys(cases).join('|')}`);
  process.exit(2);
}
await runCase(`web_packs_${name}`, cases[name]);
