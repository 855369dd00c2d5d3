// main.js - the Understory page: state, URL, interaction, frame loop, and the
// test hook `window.understory` (docs/web.md).

import { ApiError, getRecipe, glbUrl, postRecipe, uploadMap } from './api.js';
import { OrbitCamera, cameraFromManifest, referenceAt } from './camera.js';
import { Renderer, fetchAssets } from './renderer.js';
import { KINDS, loadScene } from './scene.js';
import { deletePack, fetchPack, parsePackId, uploadPack } from './packs.js';
import { WorldMode, bindWorldPanel } from './world.js';

const BASE = '';                         // same origin as the page
const DEFAULT_SEED = 13;                 // the reference demo starts at seed 13
const MAP_MAX_BYTES = 16 << 20;          // UG_MAP_MAX_BYTES: checked before uploading
const $ = (id) => document.getElementById(id);

const navStart = 0;                      // performance.now() counts from navigation start (timeOrigin)

// ------------------------------------------------------------------ state
const params = new URLSearchParams(location.search);
const parseSeed = (s) => {
  if (s === null || !/^\d{1,10}$/.test(s)) return null;
  const n = Number(s);
  return n <= 0xffffffff ? n : null;
};
const parseId = (s) => (s && /^(default|[0-9a-f]{64})$/.test(s) ? s : 'default');

const state = {
  seed: parseSeed(params.get('seed')) ?? DEFAULT_SEED,
  map: parseId(params.get('map')),
  recipe: parseId(params.get('recipe')),
  assets: parsePackId(params.get('assets')) ?? 'default',   // asset pack wanted: 'default' = built-in
  packLoaded: 'default',         // the asset pack on screen (packs.js)
  token: params.get('token') || sessionStorage.getItem('understory-token') || '',   // never written to the URL
  bob: params.get('bob') !== '0',
  ao: params.get('ao') !== '0',  // ambient occlusion (render.png's ao)
  freeCamera: false,
  status: 'loading',             // loading | ready | error
  error: '',
  counts: null,                  // {sapling, bush, shrub, tree, total} of the scene on screen
  sceneKey: '',                  // "seed|map|recipe" of the scene on screen
  frameCount: 0,                 // complete frames drawn (scene + assets present)
  fps: 0,
  // ms: navigation -> first complete frame; last seed/map/recipe switch -> its first frame;
  // last scene fetch + upload; assets (fetch, decode, mips, compile) once; startMs: main.js running
  timings: { startMs: null, firstFrameMs: null, lastSwitchMs: null, lastLoadMs: null, assetsMs: null, firstDrawMs: null },
};

let renderer = null;
let packGpu = null;              // the pack on screen, uploaded (packs.js), or null
// world mode (?world=1, docs/web.md): the tiles of an unbounded world around a walk camera
const worldMode = params.get('world') === '1';
let world = null;
let worldUrlAt = 0;
let referenceBase = cameraFromManifest(null);
let orbit = null;
// seconds, or null for the live clock; ?t=SECONDS freezes the bob (as render.png's t)
let frozenTime = params.has('t') && Number.isFinite(Number(params.get('t'))) ? Number(params.get('t')) : null;
const clockStart = performance.now();
let dirty = true;
let loadSeq = 0;
let loadAbort = null;
let switchStart = null;
const frameWaiters = [];

let resolveReady, rejectReady;
const ready = new Promise((res, rej) => { resolveReady = res; rejectReady = rej; });
ready.catch(() => {});           // a failed start is reported on the page, not as an unhandled rejection

// ------------------------------------------------------------------ UI helpers
function showStatus(text, fraction) {
  if (state.status === 'error') return;   // the error box stays alone until the next action
  $('status').hidden = false;
  $('status-text').textContent = text;
  if (fraction === undefined) $('progress').removeAttribute('value');
  else $('progress').value = fraction;
}
function hideStatus() { $('status').hidden = true; }
// The shared assets load once, beside the first scene: their own line.
function showAssetStatus(done, total) {
  $('status-assets').hidden = done >= total;
  $('status-assets').textContent = `Loading assets: ${done} / ${total} files`;
}

function showError(err) {
  const msg = err instanceof Error ? err.message : String(err);
  if (err && err.status === 401) $('token-row').hidden = false;   // uploads need the server's token
  state.status = 'error';
  state.error = msg;
  $('error-text').textContent = msg;
  $('error').hidden = false;
  hideStatus();
  console.warn(`understory: ${msg}`);   // a warning, not an error: the page handled it
}
function clearError() {
  state.error = '';
  $('error').hidden = true;
}

function shortId(id) { return id === 'default' ? 'default' : id.slice(0, 10) + '…'; }

function updateUrl() {
  const q = new URLSearchParams();
  if (worldMode) q.set('world', '1');
  q.set('seed', String(state.seed));
  if (state.map !== 'default') q.set('map', state.map);
  if (state.recipe !== 'default') q.set('recipe', state.recipe);
  if (state.assets !== 'default') q.set('assets', state.assets);
  if (!state.bob) q.set('bob', '0');
  if (!state.ao) q.set('ao', '0');
  if (frozenTime !== null) q.set('t', String(frozenTime));
  if (world) world.urlParams(q);
  history.replaceState(null, '', `${location.pathname}?${q}`);
  // the "download .glb" link follows the scene on screen
  $('download-glb').href = glbUrl(BASE, state.seed, state.map, state.recipe);
  $('download-glb').download = `understory-seed${state.seed}.glb`;
}

function updateOverlay() {
  $('ov-seed').textContent = String(state.seed);
  $('ov-map').textContent = shortId(state.map);
  $('ov-recipe').textContent = shortId(state.recipe);
  $('ov-assets').textContent = state.packLoaded === 'default' ? 'built-in' : shortId(state.packLoaded);
  const c = state.counts;
  $('ov-counts').textContent = c
    ? KINDS.map((k) => `${k} ${c[k]}`).join(' · ') + ` · total ${c.total}`
    : '-';
  const t = state.timings;
  $('ov-load').textContent = t.lastLoadMs !== null ? `scene loaded in ${t.lastLoadMs.toFixed(0)} ms` : '';
}

// ------------------------------------------------------------------ loading
async function loadCurrent() {
  if (worldMode) return loadWorld();
  const seq = ++loadSeq;
  if (loadAbort) loadAbort.abort();
  const abort = new AbortController();
  loadAbort = abort;
  const t0 = performance.now();
  state.status = 'loading';
  clearError();
  updateUrl();
  updateOverlay();
  $('seed').value = String(state.seed);
  showStatus(`Loading seed ${state.seed}…`);
  try {
    // the scene downloads while the assets load (first load) ...
    const scenePromise = loadScene(BASE, state.seed, state.map, state.recipe, {
      signal: abort.signal,
      onProgress: ({ loaded, total, step }) => {
        if (seq !== loadSeq) return;
        if (step === 'manifest') showStatus(`Loading seed ${state.seed}: manifest…`);
        else showStatus(`Loading seed ${state.seed}: ${(loaded / 1024).toFixed(0)} / ${(total / 1024).toFixed(0)} KiB`,
          total ? loaded / total : undefined);
      },
    });
    // an asset pack (docs/assets.md) downloads beside them when it changed
    const wantPack = state.assets;
    const packPromise = wantPack === state.packLoaded ? undefined
      : wantPack === 'default' ? Promise.resolve(null)
        : fetchPack(BASE, wantPack, {
          signal: abort.signal,
          onProgress: (done, total) => { if (seq === loadSeq) showStatus(`Loading asset pack: ${done} / ${total} files`, done / total); },
        });
    // ... and goes to the GPU once they are there
    const [, scene, packFiles] = await Promise.all([assetsReady, scenePromise, packPromise]);
    if (seq !== loadSeq) return;
    if (packPromise !== undefined) {
      const old = packGpu;
      packGpu = packFiles ? uploadPack(renderer.gl, packFiles) : null;
      renderer.usePack(packGpu);
      deletePack(renderer.gl, old);
      state.packLoaded = wantPack;
    }
    renderer.setScene(scene);
    referenceBase = cameraFromManifest(scene.manifest);
    if (!state.freeCamera) orbit = new OrbitCamera(renderer.camera(referenceAt(referenceBase, 0, false)));
    const counts = { total: 0 };
    for (const k of KINDS) { counts[k] = scene.foliage[k].count; counts.total += counts[k]; }
    state.counts = counts;
    state.sceneKey = `${state.seed}|${state.map}|${state.recipe}`;
    state.status = 'ready';
    state.timings.lastLoadMs = performance.now() - t0;
    state.timings.sceneReadyAt = performance.now();
    hideStatus();
    updateOverlay();
    dirty = true;
  } catch (e) {
    if (seq !== loadSeq || (e && e.name === 'AbortError')) return;
    showError(e);
    if (state.frameCount === 0) rejectReady(e);
  }
}

// World mode: the walk camera and tile streamer (world.js) for this seed, map, recipe.
async function loadWorld() {
  const seq = ++loadSeq;
  state.status = 'loading';
  clearError();
  updateUrl();
  updateOverlay();
  $('seed').value = String(state.seed);
  showStatus(`Loading world ${state.seed}…`);
  try {
    const [, recipeJson] = await Promise.all([assetsReady, getRecipe(BASE, state.recipe)]);
    if (seq !== loadSeq) return;
    if (!world) {
      world = new WorldMode({ base: BASE, renderer, params, seed: state.seed, map: state.map, recipe: state.recipe, onError: showError });
      world.camera.bind($('view'), () => { dirty = true; });
      await world.start(recipeJson);
      bindWorldPanel(() => world, () => { dirty = true; updateUrl(); });
    } else {
      world.setSource(state.seed, state.map, state.recipe, recipeJson);
    }
    state.sceneKey = `${state.seed}|${state.map}|${state.recipe}`;
    state.status = 'ready';
    hideStatus();
    updateOverlay();
    dirty = true;
  } catch (e) {
    if (seq !== loadSeq) return;
    showError(e);
    if (state.frameCount === 0) rejectReady(e);
  }
}

async function loadRecipePanel() {
  try {
    const r = await getRecipe(BASE, state.recipe);
    const fol = r.foliage || {};
    for (const k of KINDS) {
      const d = fol[k] && fol[k].density;
      if (Number.isFinite(d)) $(`d-${k}`).value = String(d);
    }
    const lim = fol.tree && fol.tree.limit;
    if (Number.isInteger(lim)) $('tree-limit').value = String(lim);
    return r;
  } catch (e) {
    showError(e);
    return null;
  }
}

// ------------------------------------------------------------------ actions
function setSeed(n) {
  state.seed = ((n % 0x100000000) + 0x100000000) % 0x100000000;
  switchStart = performance.now();
  return loadCurrent();
}

function loadAssets(value) {
  const id = parsePackId(value.trim());
  if (id === null) { showError(`"${value}" is not an asset pack id: paste the 64 hex digits POST /v1/assets/packs answered`); return Promise.resolve(); }
  state.assets = id;
  $('assets').value = id === 'default' ? '' : id;
  switchStart = performance.now();
  return loadCurrent();
}

async function uploadFile(file) {
  if (!file) return;
  if (file.size > MAP_MAX_BYTES) { showError(`${file.name} is ${file.size} bytes; scene maps are limited to ${MAP_MAX_BYTES}.`); return; }
  if (file.type && file.type !== 'image/png') { showError(`${file.name} is ${file.type}; scene maps are PNG files.`); return; }
  state.status = 'loading';
  clearError();
  showStatus(`Uploading ${file.name}…`);
  try {
    const j = await uploadMap(BASE, file, state.token);
    state.map = j.id;
    switchStart = performance.now();
    await loadCurrent();
  } catch (e) {
    showError(e);
  }
}

async function applyRecipe() {
  state.status = 'loading';
  clearError();
  showStatus('Posting recipe…');
  try {
    const current = await getRecipe(BASE, state.recipe);
    current.foliage = current.foliage || {};
    for (const k of KINDS) {
      const v = $(`d-${k}`).value;
      if (v === '') continue;
      const d = Number(v);
      if (!Number.isFinite(d) || d < 0) throw new ApiError(`${k} density must be a number >= 0`);
      current.foliage[k] = { ...(current.foliage[k] || {}), density: d };
    }
    const lv = $('tree-limit').value;
    if (lv !== '') {
      const lim = Number(lv);
      if (!Number.isInteger(lim) || lim < 0) throw new ApiError('tree limit must be an integer >= 0');
      current.foliage.tree = { ...(current.foliage.tree || {}), limit: lim };
    }
    const j = await postRecipe(BASE, current, state.token);
    state.recipe = j.id;
    switchStart = performance.now();
    await loadCurrent();
  } catch (e) {
    showError(e);
  }
}

function screenshot() {
  if (!renderer) return;
  drawFrame(performance.now());              // draw and read back in the same task
  renderer.canvas.toBlob((b) => {
    if (!b) { showError('The browser could not encode the screenshot'); return; }
    const a = document.createElement('a');
    a.href = URL.createObjectURL(b);
    a.download = `understory-seed${state.seed}.png`;
    document.body.appendChild(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 10000);
  }, 'image/png');
}

// ------------------------------------------------------------------ frame loop
function currentTime(now) {
  return frozenTime !== null ? frozenTime : (now - clockStart) / 1000;
}

function currentCamera(now) {
  if (state.freeCamera && orbit) return orbit.camera();
  return referenceAt(referenceBase, currentTime(now), state.bob);
}

let fpsFrames = 0, fpsT0 = performance.now(), frameMsAvg = 0;
function drawFrame(now) {
  const canvas = renderer.canvas;
  const dpr = Math.min(window.devicePixelRatio || 1, 2);   // cap: a 3x phone screen would triple the fill cost
  const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
  const h = Math.max(1, Math.round(canvas.clientHeight * dpr));
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  const t0 = performance.now();
  if (state.timings.firstFrameMs === null) state.timings.firstDrawAt = t0;
  const complete = world ? world.draw(now, w, h) : renderer.draw(currentCamera(now), w, h);
  const dt = performance.now() - t0;
  frameMsAvg = frameMsAvg ? frameMsAvg * 0.9 + dt * 0.1 : dt;
  if (complete && state.status === 'ready') {
    state.frameCount++;
    if (state.timings.firstFrameMs === null) {
      renderer.finish();
      state.timings.firstDrawMs = performance.now() - t0;
      state.timings.firstFrameMs = performance.now() - navStart;
      resolveReady(state.timings.firstFrameMs);
    }
    if (switchStart !== null) {
      renderer.finish();
      state.timings.lastSwitchMs = performance.now() - switchStart;
      switchStart = null;
    }
    while (frameWaiters.length) frameWaiters.shift()(state.frameCount);
  }
  return complete;
}

function tick(now) {
  requestAnimationFrame(tick);
  const animating = world ? world.camera.moving || world.streamer.changed
    : state.status === 'ready' && !state.freeCamera && state.bob && frozenTime === null;
  if (dirty || animating || frameWaiters.length) {
    dirty = false;
    drawFrame(now);
    fpsFrames++;
  }
  if (now - fpsT0 >= 1000) {
    state.fps = (fpsFrames * 1000) / (now - fpsT0);
    $('ov-fps').textContent = state.fps.toFixed(1);
    $('ov-rate').title = `JavaScript ${frameMsAvg.toFixed(1)} ms per frame`;
    $('ov-rate').lastChild.textContent = animating || fpsFrames ? ' fps' : ' fps (idle: draws on change)';
    if (world) {
      const ws = world.status();
      $('ov-view').textContent = `tiles: ${ws.loaded} loaded, ${ws.inflight} loading, ${ws.drawn.tiles} drawn · ${(ws.bytes / 1048576).toFixed(0)} MiB`;
      if (now - worldUrlAt > 1000) { worldUrlAt = now; updateUrl(); }
    }
    const st = renderer.stats;
    if (!world && state.counts && st && KINDS.every((k) => st[k] !== undefined)) {
      $('ov-view').textContent = `in view: ${KINDS.map((k) => st[k]).join(' / ')} (after frustum culling)`;
    }
    fpsFrames = 0;
    fpsT0 = now;
  }
}

// ------------------------------------------------------------------ input
function bindInput() {
  const canvas = $('view');
  window.addEventListener('keydown', (e) => {
    const tag = e.target && e.target.tagName;
    if ((tag === 'INPUT' && e.target.type !== 'checkbox') || tag === 'TEXTAREA' || tag === 'SELECT') return;
    if (worldMode) return;   // arrows move the walk camera (walk.js)
    if (e.key === 'ArrowLeft') { e.preventDefault(); setSeed(state.seed - 1); }
    else if (e.key === 'ArrowRight') { e.preventDefault(); setSeed(state.seed + 1); }
  });
  $('seed-prev').addEventListener('click', () => setSeed(state.seed - 1));
  $('seed-next').addEventListener('click', () => setSeed(state.seed + 1));
  $('seed').addEventListener('change', () => {
    const n = parseSeed($('seed').value.trim());
    if (n === null) { showError(`"${$('seed').value}" is not a seed: use a whole number from 0 to 4294967295`); return; }
    setSeed(n);
  });
  $('map-file').addEventListener('change', (e) => { uploadFile(e.target.files[0]); e.target.value = ''; });
  $('map-default').addEventListener('click', () => { state.map = 'default'; switchStart = performance.now(); loadCurrent(); });
  $('recipe-apply').addEventListener('click', applyRecipe);
  $('assets').value = state.assets === 'default' ? '' : state.assets;
  $('assets-load').addEventListener('click', () => loadAssets($('assets').value));
  $('assets').addEventListener('change', () => loadAssets($('assets').value));
  $('assets-default').addEventListener('click', () => loadAssets('default'));
  $('recipe-default').addEventListener('click', async () => {
    state.recipe = 'default';
    switchStart = performance.now();
    await loadRecipePanel();
    await loadCurrent();
  });
  $('bob').checked = state.bob;
  $('bob').addEventListener('change', (e) => { state.bob = e.target.checked; updateUrl(); dirty = true; });
  $('ao').checked = state.ao;
  $('ao').addEventListener('change', (e) => { setAo(e.target.checked); });
  $('free-cam').addEventListener('change', (e) => {
    state.freeCamera = e.target.checked;
    if (state.freeCamera) orbit = new OrbitCamera(currentCameraReference());
    dirty = true;
  });
  $('cam-reset').addEventListener('click', () => {
    state.freeCamera = false;
    $('free-cam').checked = false;
    orbit = new OrbitCamera(currentCameraReference());
    dirty = true;
  });
  $('screenshot').addEventListener('click', screenshot);
  if (!worldMode) bindWorldPanel(() => null);
  $('error-close').addEventListener('click', clearError);
  $('token').value = state.token;
  if (state.token) $('token-row').hidden = false;
  const setToken = (e) => {
    state.token = e.target.value.trim();
    sessionStorage.setItem('understory-token', state.token);
  };
  $('token').addEventListener('input', setToken);
  $('token').addEventListener('change', setToken);

  // free camera: pointer drag / wheel on the canvas
  let drag = null;
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('pointerdown', (e) => {
    if (worldMode) return;   // drag looks around (walk.js)
    canvas.focus();
    drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2 };
    canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener('pointermove', (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    if (!state.freeCamera) {
      state.freeCamera = true;
      $('free-cam').checked = true;
      orbit = new OrbitCamera(currentCameraReference());
    }
    if (drag.pan) orbit.pan(dx, dy); else orbit.rotate(dx, dy);
    dirty = true;
  });
  const endDrag = () => { drag = null; };
  canvas.addEventListener('pointerup', endDrag);
  canvas.addEventListener('pointercancel', endDrag);
  canvas.addEventListener('wheel', (e) => {
    if (worldMode) return;
    e.preventDefault();
    if (!state.freeCamera) {
      state.freeCamera = true;
      $('free-cam').checked = true;
      orbit = new OrbitCamera(currentCameraReference());
    }
    orbit.zoom(Math.exp(e.deltaY * 0.001));
    dirty = true;
  }, { passive: false });

  // drag and drop of a scene map anywhere on the page
  let depth = 0;
  window.addEventListener('dragenter', (e) => { e.preventDefault(); depth++; $('dropzone').hidden = false; });
  window.addEventListener('dragover', (e) => { e.preventDefault(); });
  window.addEventListener('dragleave', () => { if (--depth <= 0) { depth = 0; $('dropzone').hidden = true; } });
  window.addEventListener('drop', (e) => {
    e.preventDefault();
    depth = 0;
    $('dropzone').hidden = true;
    const f = e.dataTransfer && e.dataTransfer.files && e.dataTransfer.files[0];
    if (f) uploadFile(f); else showError('Drop a PNG file to use it as the scene map.');
  });
  window.addEventListener('resize', () => { dirty = true; });
}

// The reference camera as drawn (kept above the ground: renderer.camera).
function currentCameraReference() {
  return renderer.camera(referenceAt(referenceBase, currentTime(performance.now()), state.bob));
}

function setAo(on) {
  state.ao = !!on;
  $('ao').checked = state.ao;
  if (renderer) renderer.setAo(state.ao);
  updateUrl();
  dirty = true;
}

// ------------------------------------------------------------------ test hook
window.understory = {
  state,
  ready,                                   // resolves with ms from navigation to the first complete frame
  get frameCount() { return state.frameCount; },
  /** Freeze the bob clock at t seconds (null: live clock again). */
  setTime(t) { frozenTime = t === null || t === undefined ? null : Number(t); updateUrl(); dirty = true; },
  setSeed,
  /** Show the scene with an asset pack ('default': the built-in assets); resolves once loaded (or failed). */
  setAssets: (id) => loadAssets(String(id)),
  setBob(on) { state.bob = !!on; $('bob').checked = state.bob; updateUrl(); dirty = true; },
  /** Ambient occlusion on or off (the page's checkbox; render.png's ao). */
  setAo,
  /** The camera the next frame is drawn with (after the ground rule). */
  camera() { return renderer.camera(currentCamera(performance.now())); },
  resetCamera() { $('cam-reset').click(); },
  /** Resolves after the next complete frame (scene and assets on screen). */
  nextFrame() { dirty = true; return new Promise((res) => frameWaiters.push(res)); },
  /** Resolves once the scene `seed|map|recipe` is loaded and drawn (or rejects on a load error). */
  async waitScene(key) {
    for (;;) {
      if (state.status === 'error') throw new Error(state.error);
      if (state.status === 'ready' && (!key || state.sceneKey === key) && state.frameCount > 0) {
        await this.nextFrame();
        return state.sceneKey;
      }
      await new Promise((r) => setTimeout(r, 20));
    }
  },
  /** Draw a frame now and return the canvas as a PNG data URL (same task, so the buffer is intact). */
  capture() {
    drawFrame(performance.now());
    return renderer.canvas.toDataURL('image/png');
  },
  get renderer() { return renderer; },
  /** World mode (?world=1): the WorldMode (world.js), null otherwise. */
  get world() { return world; },
};

// ------------------------------------------------------------------ start
let assetsReady;
function start() {
  state.timings.startMs = performance.now() - navStart;
  bindInput();
  // network first: assets and the scene download while the context is made
  const ta = performance.now();
  const files = fetchAssets(BASE, showAssetStatus);
  files.catch(() => {});
  let markAssets;
  assetsReady = new Promise((res, rej) => { markAssets = { res, rej }; });
  assetsReady.catch((e) => { showError(e); rejectReady(e); });
  loadCurrent();
  try {
    renderer = new Renderer($('view'));
    renderer.setAo(state.ao);
  } catch (e) {
    markAssets.rej(e);
    return;
  }
  $('view').addEventListener('webglcontextlost', () => showError('The browser lost the WebGL context (GPU reset or too many tabs). Reload the page to draw again.'));
  renderer.loadAssets(files).then(() => { state.timings.assetsMs = performance.now() - ta; markAssets.res(); }, markAssets.rej);
  loadRecipePanel();
  requestAnimationFrame(tick);
}

start();
