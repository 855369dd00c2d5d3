// test_button.mjs - the web page's "download .glb" link, in Chromium against
// the real server: it names GET /v1/scenes/{seed}/scene.glb with the scene
// on screen's map and recipe query, and a file name with the seed, and
// follows seed changes; clicking it downloads the server's file (a GLB, the
// bytes GET answers for that URL, under that file name). (The route itself
// is checked in test_route.mjs.)

import fs from 'node:fs';
import { check, newPage, runCase, waitScene } from '../web/lib.mjs';

await runCase('gltf_button', async ({ server, browser }) => {
  // a map and a recipe of the server's own, to see them in the query
  const { PNG } = await import('pngjs');
  const png = new PNG({ width: 32, height: 32 });
  for (let i = 0; i < 32 * 32; i++) png.data.set([i & 255, (i >> 2) & 255, 90, 255], i * 4);
  const map = await (await fetch(`${server.url}/v1/maps`, {
    method: 'POST', headers: { 'Content-Type': 'image/png' }, body: PNG.sync.write(png),
  })).json();
  const recipe = await (await fetch(`${server.url}/v1/recipes`, {
    method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify({ foliage: { tree: { limit: 9 } } }),
  })).json();
  check(/^[0-9a-f]{64}$/.test(map.id) && /^[0-9a-f]{64}$/.test(recipe.id), 'a map and a recipe uploaded');

  const { page, errors } = await newPage(browser);
  await page.goto(`${server.url}/?seed=21&map=${map.id}&recipe=${recipe.id}&t=0`);
  await waitScene(page);
  const link = async () => page.evaluate(() => {
    const a = document.getElementById('download-glb');
    const r = a.getBoundingClientRect();
    return { href: a.href, download: a.download, text: a.textContent.trim(), visible: r.width > 0 && r.height > 0 };
  });
  let l = await link();
  check(l.visible && l.text === 'download .glb', `the panel shows "${l.text}"`);
  check(l.href === `${server.url}/v1/scenes/21/scene.glb?map=${map.id}&recipe=${recipe.id}`,
    `it links the scene on screen: ${l.href.replace(server.url, '')}`);
  check(l.download === 'understory-seed21.glb', `file name ${l.download}`);

  await page.click('#seed-next');
  await waitScene(page);
  l = await link();
  check(l.href === `${server.url}/v1/scenes/22/scene.glb?map=${map.id}&recipe=${recipe.id}` &&
    l.download === 'understory-seed22.glb', `it follows the seed: ${l.href.replace(server.url, '').slice(0, 40)}…`);

  await page.click('#map-default');
  await waitScene(page);
  l = await link();
  check(l.href === `${server.url}/v1/scenes/22/scene.glb?recipe=${recipe.id}`, 'the default map leaves map= out');

  // a click downloads the file the link names
  const [dl] = await Promise.all([page.waitForEvent('download', { timeout: 180000 }), page.click('#download-glb')]);
  const got = fs.readFileSync(await dl.path());
  const want = Buffer.from(await (await fetch(l.href)).arrayBuffer());
  check(dl.suggestedFilename() === 'understory-seed22.glb' && got.length > 20 && got.readUInt32LE(0) === 0x46546c67 &&
    got.equals(want), `a click downloads ${dl.suggestedFilename()}: a GLB of ${got.length} bytes, the bytes GET answers`);
  check(errors.length === 0, `no page errors ${JSON.stringify(errors.slice(0, 3))}`);
});
