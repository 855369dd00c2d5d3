// lib.mjs - shared pieces of the browser tests: start the real server on a
// free loopback port with a temporary data directory, launch Debian's
// Chromium headless with SwiftShader WebGL2, and small assertion helpers.
//
// Environment: UNDERSTORY_BIN (path to build/bin/understory, set by CTest),
// CHROMIUM (default /usr/bin/chromium). Exit code 77 = skipped (CTest
// SKIP_RETURN_CODE) when the browser or node_modules are missing.

import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { SKY_RGB8 } from '../../web/js/constants.js';

export const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
export const SKIP = 77;

export function skip(why) {
  console.log(`SKIP: ${why}`);
  process.exit(SKIP);
}

export async function loadDeps() {
  const chromiumPath = process.env.CHROMIUM || '/usr/bin/chromium';
  if (!fs.existsSync(chromiumPath)) skip(`no Chromium at ${chromiumPath}`);
  let pw;
  try {
    pw = await import('playwright-core');
  } catch (e) {
    skip(`playwright-core is not installed (run npm ci in ${ROOT}): ${e.message}`);
  }
  return { chromium: pw.chromium, chromiumPath };
}

export class TestFailure extends Error {}

const T0 = Date.now();
const stamp = () => `[${((Date.now() - T0) / 1000).toFixed(1)} s]`;

export function check(cond, msg) {
  if (!cond) throw new TestFailure(msg);
  console.log(`ok - ${msg} ${stamp()}`);
}

// Servers still running when node exits (a test that threw past its
// cleanup, an uncaught error) are killed, never left behind.
const running = new Set();
process.on('exit', () => { for (const p of running) { try { p.kill('SIGKILL'); } catch { /* gone */ } } });

/** Start `understory serve` on port 0; resolves {url, proc, dataDir, log(), stop()}. */
export async function startServer(extraArgs = []) {
  const bin = process.env.UNDERSTORY_BIN;
  if (!bin || !fs.existsSync(bin)) throw new Error(`UNDERSTORY_BIN is not set to the understory binary (got ${bin})`);
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'understory-web-'));
  const readyFile = path.join(dir, 'ready');
  const dataDir = path.join(dir, 'data');
  const args = ['serve', '--host', '127.0.0.1', '--port', '0', '--ready-file', readyFile, '--data', dataDir,
    '--web-root', path.join(ROOT, 'web'), '--vendor-root', path.join(ROOT, 'node_modules'), ...extraArgs];
  const proc = spawn(bin, args, { stdio: ['ignore', 'pipe', 'pipe'] });
  let log = '';
  proc.stdout.on('data', (d) => { log += d; });
  proc.stderr.on('data', (d) => { log += d; });
  let exited = null;
  running.add(proc);
  proc.on('exit', (code, sig) => { exited = { code, sig }; running.delete(proc); });
  const t0 = Date.now();
  let url = null;
  while (Date.now() - t0 < 30000) {
    if (exited) throw new Error(`server exited (${JSON.stringify(exited)}) before it was ready:\n${log}`);
    try {
      const s = fs.readFileSync(readyFile, 'utf8');
      if (s.endsWith('\n')) { url = s.trim(); break; }
    } catch { /* not yet */ }
    await new Promise((r) => setTimeout(r, 50));
  }
  if (!url) { proc.kill('SIGKILL'); throw new Error(`server not ready after 30 s:\n${log}`); }
  const stop = async () => {
    if (exited) return;
    proc.kill('SIGTERM');
    const t = Date.now();
    while (!exited && Date.now() - t < 10000) await new Promise((r) => setTimeout(r, 20));
    if (!exited) proc.kill('SIGKILL');
    fs.rmSync(dir, { recursive: true, force: true });
  };
  return { url, proc, dataDir, log: () => log, stop, get exited() { return exited; } };
}

export const CHROMIUM_ARGS = ['--no-sandbox', '--disable-gpu', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--no-first-run', '--use-angle=swiftshader',
  '--enable-unsafe-swiftshader', '--disable-renderer-backgrounding', '--disable-background-timer-throttling',
  '--disable-backgrounding-occluded-windows'];

export async function launchBrowser(extraArgs = []) {
  const { chromium, chromiumPath } = await loadDeps();
  return chromium.launch({ executablePath: chromiumPath, headless: true, args: [...CHROMIUM_ARGS, ...extraArgs] });
}

/** A page that records console errors and uncaught exceptions. */
export async function newPage(browser, { width = 400, height = 225 } = {}) {
  const context = await browser.newContext({ viewport: { width, height }, deviceScaleFactor: 1, acceptDownloads: true });
  const page = await context.newPage();
  const errors = [];
  page.on('console', (m) => {
    if (m.type() === 'error') errors.push(`console.error: ${m.text()}`);
    if (process.env.UNDERSTORY_WEB_VERBOSE) console.log(`[page ${m.type()}] ${m.text()}`);
  });
  page.on('pageerror', (e) => errors.push(`uncaught: ${e.message}`));
  return { context, page, errors };
}

/** Wait until the page has drawn a complete frame of its current scene (or failed). */
export async function waitScene(page, timeoutMs = 60000) {
  return page.evaluate(async (ms) => {
    const t0 = performance.now();
    while (!window.understory) {
      if (performance.now() - t0 > ms) throw new Error('window.understory never appeared');
      await new Promise((r) => setTimeout(r, 20));
    }
    return Promise.race([
      window.understory.waitScene(),
      new Promise((_, rej) => setTimeout(() => rej(new Error(`no complete frame within ${ms} ms`)), ms)),
    ]);
  }, timeoutMs);
}

/** Pixels of the canvas (drawn now) as {width, height, data: Buffer RGBA}. */
export async function capture(page) {
  const { PNG } = await import('pngjs');
  const dataUrl = await page.evaluate(() => window.understory.capture());
  const png = PNG.sync.read(Buffer.from(dataUrl.split(',')[1], 'base64'));
  return png;
}

/** Fraction of pixels that differ from the sky colour by more than `tol` in any channel. */
export function nonSkyFraction(img, sky = SKY_RGB8, tol = 6) {
  let n = 0;
  const d = img.data;
  for (let i = 0; i < d.length; i += 4) {
    if (Math.abs(d[i] - sky[0]) > tol || Math.abs(d[i + 1] - sky[1]) > tol || Math.abs(d[i + 2] - sky[2]) > tol) n++;
  }
  return n / (d.length / 4);
}

/** Number of distinct colours (quantised to 5 bits per channel). */
export function colourCount(img) {
  const s = new Set();
  const d = img.data;
  for (let i = 0; i < d.length; i += 4) s.add(((d[i] >> 3) << 10) | ((d[i + 1] >> 3) << 5) | (d[i + 2] >> 3));
  return s.size;
}

/** Mean absolute difference per channel between two same-size images (0..255). */
export function meanAbsDiff(a, b) {
  let s = 0;
  for (let i = 0; i < a.data.length; i += 4) {
    s += Math.abs(a.data[i] - b.data[i]) + Math.abs(a.data[i + 1] - b.data[i + 1]) + Math.abs(a.data[i + 2] - b.data[i + 2]);
  }
  return s / ((a.data.length / 4) * 3);
}

/**
 * Run one test case: fn({server, browser}) with both started, and both
 * stopped afterwards whatever happens. Prints "1 passed, 0 failed" or
 * "0 passed, 1 failed" and sets the exit code.
 */
export async function runCase(name, fn, { serverArgs = [], browserArgs = [] } = {}) {
  const t0 = Date.now();
  let server = null, browser = null, failed = null;
  try {
    await loadDeps();
    server = await startServer(serverArgs);
    browser = await launchBrowser(browserArgs);
    await fn({ server, browser });
  } catch (e) {
    failed = e;
  } finally {
    if (browser) await browser.close().catch(() => {});
    if (server) {
      if (failed) console.log(`--- server log ---\n${server.log().slice(-4000)}`);
      await server.stop().catch(() => {});
    }
  }
  const s = ((Date.now() - t0) / 1000).toFixed(1);
  if (failed) {
    console.log(`not ok - ${name}: ${failed.stack || failed}`);
    console.log(`0 passed, 1 failed (${s} s)`);
    process.exitCode = 1;
  } else {
    console.log(`1 passed, 0 failed (${s} s)`);
  }
}
