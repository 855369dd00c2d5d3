// scene.js - a scene as the API serves it (docs/formats.md): the manifest,
// then its blobs fetched as ArrayBuffers and viewed as Float32Arrays.
//
// Blobs used by the page:
//   height.f32, variant.f32, leaf_layer.f32   width*height float32 LE, row-major
//                                             (index j*width+i, i along x)
//   instances/<kind>.bin                      count*64 bytes: column-major float32
//                                             4x4 model matrices, LE, no header
// height.png (16-bit) is for people and other tools; the page does not need it.

import { ApiError, fetchArrayBuffer, fetchJSON, manifestUrl } from './api.js';
import { KINDS } from './constants.js';

// the foliage kinds in index order (assets/constants.json, through constants.js)
export { KINDS };
export const GRID_BLOBS = ['height.f32', 'variant.f32', 'leaf_layer.f32'];
export const MAX_GRID = 2048;             // UG_MAX_GRID
export const MAX_INSTANCES = 200000;      // UG_MAX_INSTANCES per kind

const littleEndian = new Uint8Array(new Uint32Array([1]).buffer)[0] === 1;

function bad(msg) {
  return new ApiError(`The server sent an invalid manifest: ${msg}`);
}

function int(v, what, lo, hi) {
  if (!Number.isInteger(v) || v < lo || v > hi) throw bad(`${what} must be an integer in [${lo}, ${hi}], got ${JSON.stringify(v)}`);
  return v;
}

/**
 * Read what the page needs out of a manifest (docs/formats.md), checking
 * every field it uses:
 *   extent [x, y]; grids.{height,variant,leaf_layer}.{width, height, bytes, url};
 *   foliage [{kind, count, stride 64, url}]; camera (optional).
 * Returns {width, height, extent, urls: {blob name: url}, counts: {kind: n}, camera}.
 * Relative urls resolve against the manifest's own url.
 */
export function readManifest(m, baseUrl) {
  if (!m || typeof m !== 'object' || Array.isArray(m)) throw bad('not a JSON object');
  const ext = m.extent;
  if (!Array.isArray(ext) || ext.length !== 2 || !ext.every((x) => Number.isFinite(x) && x > 0)) {
    throw bad(`extent must be two positive numbers, got ${JSON.stringify(ext)}`);
  }
  if (!m.grids || typeof m.grids !== 'object') throw bad('no grids');
  const urls = {};
  const url = (u, what) => {
    if (typeof u !== 'string' || u === '') throw bad(`no url for ${what}`);
    return new URL(u, baseUrl).href;
  };
  let width = 0, height = 0;
  for (const name of GRID_BLOBS) {
    const key = name.replace('.f32', '');
    const g = m.grids[key];
    if (!g || typeof g !== 'object') throw bad(`no grid ${key}`);
    const w = int(g.width, `grids.${key}.width`, 1, MAX_GRID);
    const h = int(g.height, `grids.${key}.height`, 1, MAX_GRID);
    if (width === 0) { width = w; height = h; }
    if (w !== width || h !== height) throw bad(`grid ${key} is ${w}x${h}, the height grid ${width}x${height}`);
    if (g.format !== undefined && g.format !== 'float32le') throw bad(`grids.${key}.format is ${g.format}, not float32le`);
    urls[name] = url(g.url, `grids.${key}`);
  }
  if (!Array.isArray(m.foliage)) throw bad('foliage is not a list');
  const counts = {};
  for (const f of m.foliage) {
    if (!f || !KINDS.includes(f.kind)) throw bad(`unknown foliage kind ${JSON.stringify(f && f.kind)}`);
    if (f.stride !== undefined && f.stride !== 64) throw bad(`foliage ${f.kind}: stride ${f.stride}, not 64`);
    counts[f.kind] = int(f.count, `foliage ${f.kind} count`, 0, MAX_INSTANCES);
    urls[`instances/${f.kind}.bin`] = url(f.url, `foliage ${f.kind}`);
  }
  for (const k of KINDS) if (counts[k] === undefined) throw bad(`no foliage entry for ${k}`);
  return { width, height, extent: [ext[0], ext[1]], urls, counts, camera: m.camera, raw: m };
}

function floats(buf, n, what) {
  if (buf.byteLength !== n * 4) {
    throw new ApiError(`${what}: expected ${n * 4} bytes, got ${buf.byteLength}`);
  }
  const a = new Float32Array(buf);
  if (!littleEndian) {
    const dv = new DataView(buf);
    for (let i = 0; i < n; i++) a[i] = dv.getFloat32(i * 4, true);
  }
  for (let i = 0; i < n; i++) {
    if (!Number.isFinite(a[i])) throw new ApiError(`${what}: value ${i} is not finite`);
  }
  return a;
}

/**
 * Fetch a scene. onProgress({loaded, total, step}) reports decoded bytes.
 * Returns {seed, map, recipe, manifest, width, height, extent, height_map,
 * variant_map, leaf_layer_map, foliage: {kind: {count, matrices}}, urls}.
 */
export async function loadScene(base, seed, map, recipe, { signal, onProgress } = {}) {
  const mu = manifestUrl(base, seed, map, recipe);
  onProgress && onProgress({ loaded: 0, total: 0, step: 'manifest' });
  const raw = await fetchJSON(mu, { signal });
  const man = readManifest(raw, new URL(mu, location.href).href);
  const n = man.width * man.height;
  const expected = {};
  for (const g of GRID_BLOBS) expected[g] = n * 4;
  for (const k of KINDS) expected[`instances/${k}.bin`] = man.counts[k] * 64;
  const total = Object.values(expected).reduce((a, b) => a + b, 0);
  let loaded = 0;
  const progress = (d) => {
    loaded += d;
    onProgress && onProgress({ loaded, total, step: 'blobs' });
  };
  const names = Object.keys(expected);
  const bufs = await Promise.all(names.map((name) =>
    expected[name] === 0 ? Promise.resolve(new ArrayBuffer(0))
      : fetchArrayBuffer(man.urls[name], { signal, onProgress: progress })));
  const got = Object.fromEntries(names.map((name, i) => [name, bufs[i]]));
  const foliage = {};
  for (const k of KINDS) {
    const name = `instances/${k}.bin`;
    foliage[k] = { count: man.counts[k], matrices: floats(got[name], man.counts[k] * 16, name) };
  }
  return {
    seed: seed >>> 0, map, recipe,
    manifest: man.raw, camera: man.camera,
    width: man.width, height: man.height, extent: man.extent,
    height_map: floats(got['height.f32'], n, 'height.f32'),
    variant_map: floats(got['variant.f32'], n, 'variant.f32'),
    leaf_layer_map: floats(got['leaf_layer.f32'], n, 'leaf_layer.f32'),
    foliage, urls: man.urls, bytes: total,
  };
}
