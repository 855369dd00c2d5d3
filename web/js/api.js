// api.js - talking to the Understory service: manifest, blobs, assets, uploads.
//
// Every failure becomes an ApiError whose message a person can read:
//  - the server's own JSON error ({"error": {"status", "code", "message"}}),
//  - "cannot reach the server" when fetch itself fails (server down),
//  - "invalid ..." when a body is not what docs/formats.md promises.

export class ApiError extends Error {
  constructor(message, { status = 0, code = '', url = '' } = {}) {
    super(message);
    this.name = 'ApiError';
    this.status = status;
    this.code = code;
    this.url = url;
  }
}

export const MAX_BLOB_BYTES = 256 << 20;   // refuse absurd Content-Lengths up front

function describe(url) {
  try { return new URL(url, location.href).pathname; } catch { return String(url); }
}

async function errorFromResponse(res, url) {
  let text = '';
  try { text = await res.text(); } catch { /* body unreadable: status line only */ }
  try {
    const j = JSON.parse(text);
    if (j && j.error && typeof j.error.message === 'string') {
      return new ApiError(`${j.error.message} (HTTP ${res.status}${j.error.code ? ', ' + j.error.code : ''})`,
        { status: res.status, code: j.error.code || '', url });
    }
  } catch { /* not JSON */ }
  const snippet = text.replace(/\s+/g, ' ').trim().slice(0, 120);
  return new ApiError(`The server answered HTTP ${res.status} ${res.statusText || ''} for ${describe(url)}` +
    (snippet ? `: ${snippet}` : ''), { status: res.status, url });
}

async function doFetch(url, init) {
  let res;
  try {
    res = await fetch(url, init);
  } catch (e) {
    if (e && e.name === 'AbortError') throw e;
    throw new ApiError(`Cannot reach the server for ${describe(url)} (${e && e.message ? e.message : e}). ` +
      'Is `understory serve` running?', { url });
  }
  if (!res.ok) throw await errorFromResponse(res, url);
  return res;
}

export async function fetchJSON(url, init) {
  const res = await doFetch(url, init);
  const text = await res.text();
  try {
    return JSON.parse(text);
  } catch (e) {
    throw new ApiError(`The server sent invalid JSON for ${describe(url)}: ${e.message}`, { status: res.status, url });
  }
}

export async function fetchText(url, init) {
  const res = await doFetch(url, init);
  return res.text();
}

/**
 * Fetch a body as an ArrayBuffer, reporting progress.
 * onProgress(deltaBytes) is called as decoded bytes arrive (after gzip).
 * wireBytes are counted by the Resource Timing API, not here.
 */
export async function fetchArrayBuffer(url, { signal, onProgress, expectedBytes } = {}) {
  const res = await doFetch(url, { signal });
  const lenHeader = Number(res.headers.get('Content-Length'));
  if (Number.isFinite(lenHeader) && lenHeader > MAX_BLOB_BYTES) {
    throw new ApiError(`${describe(url)} is ${lenHeader} bytes, over the page's limit of ${MAX_BLOB_BYTES}`, { url });
  }
  if (!res.body || !onProgress) {
    const buf = await res.arrayBuffer();
    if (onProgress) onProgress(buf.byteLength);
    return buf;
  }
  const reader = res.body.getReader();
  const chunks = [];
  let total = 0;
  for (;;) {
    const { done, value } = await reader.read();
    if (done) break;
    total += value.byteLength;
    if (total > MAX_BLOB_BYTES) {
      reader.cancel();
      throw new ApiError(`${describe(url)} is over the page's limit of ${MAX_BLOB_BYTES} bytes`, { url });
    }
    chunks.push(value);
    onProgress(value.byteLength);
  }
  if (expectedBytes !== undefined && total !== expectedBytes) {
    throw new ApiError(`${describe(url)}: expected ${expectedBytes} bytes, got ${total}`, { url });
  }
  if (chunks.length === 1) return chunks[0].buffer.slice(chunks[0].byteOffset, chunks[0].byteOffset + total);
  const out = new Uint8Array(total);
  let off = 0;
  for (const c of chunks) { out.set(c, off); off += c.byteLength; }
  return out.buffer;
}

/** Query string for a scene request: map and recipe, left out when "default". */
export function sceneQuery(map, recipe) {
  const q = new URLSearchParams();
  if (map && map !== 'default') q.set('map', map);
  if (recipe && recipe !== 'default') q.set('recipe', recipe);
  const s = q.toString();
  return s ? '?' + s : '';
}

export function manifestUrl(base, seed, map, recipe) {
  return `${base}/v1/scenes/${seed >>> 0}${sceneQuery(map, recipe)}`;
}

export function renderUrl(base, seed, map, recipe, extra = {}) {
  const q = new URLSearchParams(sceneQuery(map, recipe).slice(1));
  for (const [k, v] of Object.entries(extra)) q.set(k, String(v));
  const s = q.toString();
  return `${base}/v1/scenes/${seed >>> 0}/render.png${s ? '?' + s : ''}`;
}

/** The scene as binary glTF (GET /v1/scenes/{seed}/scene.glb, docs/formats.md). */
export function glbUrl(base, seed, map, recipe) {
  return `${base}/v1/scenes/${seed >>> 0}/scene.glb${sceneQuery(map, recipe)}`;
}

function authHeaders(token) {
  return token ? { Authorization: `Bearer ${token}` } : {};
}

/** POST a PNG scene map. Resolves to the server's {id, width, height, url}. */
export async function uploadMap(base, blob, token) {
  const j = await fetchJSON(`${base}/v1/maps`, {
    method: 'POST',
    headers: { 'Content-Type': 'image/png', ...authHeaders(token) },
    body: blob,
  });
  if (!j || typeof j.id !== 'string') throw new ApiError('The server answered the upload without a map id');
  return j;
}

/** POST a recipe document. Resolves to {id, url}. */
export async function postRecipe(base, recipe, token) {
  const j = await fetchJSON(`${base}/v1/recipes`, {
    method: 'POST',
    headers: { 'Content-Type': 'application/json', ...authHeaders(token) },
    body: JSON.stringify(recipe),
  });
  if (!j || typeof j.id !== 'string') throw new ApiError('The server answered the recipe without an id');
  return j;
}

export function getRecipe(base, id) {
  return fetchJSON(`${base}/v1/recipes/${encodeURIComponent(id || 'default')}`);
}
