// packs.js - asset packs on the page ("bring your own look", docs/assets.md):
// fetch a pack by id, its textures and its models, and upload them as GPU
// objects the renderer draws with instead of the built-in ones, slot by slot
// (Renderer.usePack). The same data the server's render.png uses:
//  - the pack: GET /v1/assets/packs/{id} (canonical JSON);
//  - each texture: GET /v1/assets/files/{id}, the uploaded PNG or JPEG,
//    decoded without colour conversion or premultiplication; the opaque
//    slots ignore alpha (forced to 255 before the mip chain, as
//    render/ur_assetset.c does), the leaf slots keep it and their mips keep
//    the alpha coverage (mips.js);
//  - each model: GET /v1/assets/packs/{id}/models/{slot}.obj, the mesh as
//    the C renderer draws it (the server's triangulation, Z up, scaled), so
//    the page never triangulates an uploaded OBJ itself.

import { ApiError, fetchArrayBuffer, fetchJSON, fetchText } from './api.js';
import { GLError, textureFromBitmap } from './gl.js';
import { parseObj } from './obj.js';
import { KINDS } from './constants.js';

export const TEXTURE_SLOTS = ['moss', 'soil', 'rock', 'bark', 'leaf_bush', 'leaf_shrub'];
export const MODEL_SLOTS = KINDS;   // a model per foliage kind (assets/constants.json)
export const LEAF_SLOTS = new Set(['leaf_bush', 'leaf_shrub']);
export const PACK_ID = /^[0-9a-f]{64}$/;

/** 'default' (the built-in assets) or a pack id; anything else is null. */
export function parsePackId(s) {
  if (s === null || s === undefined || s === '' || s === 'default') return 'default';
  return PACK_ID.test(s) ? s : null;
}

/** The file's type by its first bytes, as the server tells them (ur_image_sniff). */
function imageType(bytes) {
  const b = new Uint8Array(bytes, 0, Math.min(8, bytes.byteLength));
  if (b.length >= 8 && b[0] === 0x89 && b[1] === 0x50 && b[2] === 0x4e && b[3] === 0x47) return 'image/png';
  if (b.length >= 3 && b[0] === 0xff && b[1] === 0xd8 && b[2] === 0xff) return 'image/jpeg';
  return null;
}

async function decodeImage(bytes, what) {
  const type = imageType(bytes);
  if (!type) throw new ApiError(`${what} is not a PNG or JPEG image`);
  try {
    return await createImageBitmap(new Blob([bytes], { type }),
      { premultiplyAlpha: 'none', colorSpaceConversion: 'none', imageOrientation: 'none' });
  } catch (e) {
    throw new GLError(`${what} could not be decoded (${e.message})`);
  }
}

/**
 * Fetch a pack and everything it names (no GL: runs while other things
 * load). onProgress(done, total) per file. Resolves to
 * {id, pack, images: {slot: ImageBitmap}, objText: {slot: text}}.
 */
export async function fetchPack(base, id, { signal, onProgress } = {}) {
  if (!PACK_ID.test(id)) throw new ApiError(`"${id}" is not an asset pack id (64 hex digits)`);
  const pack = await fetchJSON(`${base}/v1/assets/packs/${id}`, { signal });
  const tex = (pack && pack.textures) || {}, mod = (pack && pack.models) || {};
  const tslots = TEXTURE_SLOTS.filter((s) => typeof tex[s] === 'string');
  const mslots = MODEL_SLOTS.filter((s) => mod[s] && typeof mod[s].file === 'string');
  const total = tslots.length + mslots.length;
  let done = 0;
  const step = (x) => { done++; if (onProgress) onProgress(done, total); return x; };
  const images = {}, objText = {};
  await Promise.all([
    ...tslots.map(async (s) => {
      const bytes = await fetchArrayBuffer(`${base}/v1/assets/files/${tex[s]}`, { signal });
      images[s] = step(await decodeImage(bytes, `textures.${s} (file ${tex[s].slice(0, 12)}…)`));
    }),
    ...mslots.map(async (s) => {
      objText[s] = step(await fetchText(`${base}/v1/assets/packs/${id}/models/${s}.obj`, { signal }));
    }),
  ]);
  return { id, pack, images, objText };
}

/**
 * Upload a fetched pack: {id, textures: {slot: WebGLTexture}, models:
 * {slot: {vbo, vertexCount, bounds, vertices}}} (the renderer adds the
 * bounding spheres and vertex arrays). The bitmaps are closed.
 */
export function uploadPack(gl, fetched) {
  const textures = {}, models = {};
  for (const [s, bmp] of Object.entries(fetched.images)) {
    textures[s] = textureFromBitmap(gl, bmp, { alphaMask: LEAF_SLOTS.has(s), opaque: !LEAF_SLOTS.has(s) }).texture;
    bmp.close();
  }
  for (const [s, text] of Object.entries(fetched.objText)) {
    const m = parseObj(text);
    const vbo = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, vbo);
    gl.bufferData(gl.ARRAY_BUFFER, m.vertices, gl.STATIC_DRAW);
    models[s] = { vbo, vertexCount: m.vertexCount, bounds: m.bounds, vertices: m.vertices };
  }
  gl.bindBuffer(gl.ARRAY_BUFFER, null);
  return { id: fetched.id, textures, models };
}

/** Free what uploadPack made (and the renderer's vertex arrays of it). */
export function deletePack(gl, gpu) {
  if (!gpu) return;
  for (const t of Object.values(gpu.textures)) gl.deleteTexture(t);
  for (const m of Object.values(gpu.models)) {
    gl.deleteBuffer(m.vbo);
    if (m.vao) gl.deleteVertexArray(m.vao);
  }
}
