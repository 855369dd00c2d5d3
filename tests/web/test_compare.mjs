// test_compare.mjs - the browser's picture of a seed against the server's
// render.png for the same inputs: default camera, 1280x720, bob at t = 0,
// ambient occlusion on (the default) and off (ao=0).
//
// Both pictures come from the same shaders, textures, models and grids, but
// from different rasterisers (SwiftShader in Chromium, Mesa llvmpipe in the
// server), so they are compared with tolerances, not bytes:
//   SSIM (ssim.js, default options, on RGBA) >= SSIM_MIN
//   pixelmatch (threshold 0.1, anti-aliasing detection on) mismatched pixels <= PIXEL_MAX_FRACTION
//   mean absolute difference per channel <= MEAN_MAX
// The figures measured are printed; docs/web.md states them and the margins.

import fs from 'node:fs';
import path from 'node:path';
import os from 'node:os';
import { capture, check, meanAbsDiff, newPage, runCase, waitScene } from './lib.mjs';

export const SSIM_MIN = Number(process.env.UNDERSTORY_SSIM_MIN || 0.97);
export const PIXEL_MAX_FRACTION = Number(process.env.UNDERSTORY_PIXEL_MAX || 0.03);
export const MEAN_MAX = Number(process.env.UNDERSTORY_MEAN_MAX || 3);

const W = 1280, H = 720;

async function compareSeed({ server, browser }, seed, query = '') {
  const { PNG } = await import('pngjs');
  const { default: pixelmatch } = await import('pixelmatch');
  const ssimMod = await import('ssim.js');
  const ssim = ssimMod.ssim || (ssimMod.default && ssimMod.default.ssim) || ssimMod.default;

  // the server renders while the page loads
  const { page, errors } = await newPage(browser, { width: W, height: H });
  const serverPng = fetch(`${server.url}/v1/scenes/${seed}/render.png?width=${W}&height=${H}&t=0${query ? '&' + query : ''}`)
    .then(async (res) => ({ status: res.status, body: Buffer.from(await res.arrayBuffer()) }));
  await page.goto(`${server.url}/?seed=${seed}&t=0${query ? '&' + query : ''}`);
  await waitScene(page, 90000);
  await page.evaluate(() => { window.understory.setTime(0); window.understory.resetCamera(); });
  const web_img = await capture(page);
  check(web_img.width === W && web_img.height === H, `browser canvas is ${W}x${H}`);

  const res = await serverPng;
  if (res.status === 503) throw new Error(`the server cannot render (503): ${res.body.toString()}`);
  check(res.status === 200, `render.png for seed ${seed}: HTTP ${res.status}`);
  const server_img = PNG.sync.read(res.body);
  check(server_img.width === W && server_img.height === H, `server render is ${W}x${H}`);

  const diff = new PNG({ width: W, height: H });
  const mismatched = pixelmatch(server_img.data, web_img.data, diff.data, W, H, { threshold: 0.1 });
  const frac = mismatched / (W * H);
  const { mssim } = ssim({ data: server_img.data, width: W, height: H }, { data: web_img.data, width: W, height: H });
  const mad = meanAbsDiff(server_img, web_img);
  console.log(`FIGURES seed ${seed}${query ? ' ' + query : ''}: SSIM ${mssim.toFixed(4)}, pixelmatch(0.1) ${mismatched} px = ${(100 * frac).toFixed(2)}%, mean abs diff ${mad.toFixed(2)}/255`);

  const outDir = process.env.UNDERSTORY_WEB_OUT || path.join(os.tmpdir(), 'understory-web-compare');
  fs.mkdirSync(outDir, { recursive: true });
  const tag = `${seed}${query ? '-' + query.replace(/[^a-z0-9]+/gi, '_') : ''}`;
  fs.writeFileSync(path.join(outDir, `server-${tag}.png`), PNG.sync.write(server_img));
  fs.writeFileSync(path.join(outDir, `web-${tag}.png`), PNG.sync.write(web_img));
  fs.writeFileSync(path.join(outDir, `diff-${tag}.png`), PNG.sync.write(diff));
  console.log(`pictures in ${outDir}`);

  check(mssim >= SSIM_MIN, `SSIM ${mssim.toFixed(4)} >= ${SSIM_MIN}`);
  check(frac <= PIXEL_MAX_FRACTION, `mismatched pixels ${(100 * frac).toFixed(2)}% <= ${100 * PIXEL_MAX_FRACTION}%`);
  check(mad <= MEAN_MAX, `mean abs diff ${mad.toFixed(2)} <= ${MEAN_MAX}`);
  check(errors.length === 0, `no console errors${errors.length ? ': ' + errors.join(' | ') : ''}`);
  await page.context().close();
  return { mssim, frac, mad };
}

await runCase('web_compare', async (env) => {
  // ambient occlusion on (the default of both), then off (?ao=0 on both)
  await compareSeed(env, 13);
  await compareSeed(env, 13, 'ao=0');
});
