// gl.js - small WebGL2 helpers: shader programs with readable errors,
// textures from PNG bytes decoded exactly (no colour conversion, straight alpha).

import { mipChain } from './mips.js';

export class GLError extends Error {}

function compile(gl, type, src, name) {
  const sh = gl.createShader(type);
  gl.shaderSource(sh, src);
  gl.compileShader(sh);
  if (!gl.getShaderParameter(sh, gl.COMPILE_STATUS) && !gl.isContextLost()) {
    const log = gl.getShaderInfoLog(sh);
    gl.deleteShader(sh);
    throw new GLError(`shader ${name} does not compile: ${log}`);
  }
  return sh;
}

/**
 * Link a program from vertex and fragment source. `attribs` (name -> location)
 * are bound before linking when given, for shaders without layout qualifiers.
 * Returns {program, uniforms: {name: location}, attribs: {name: location}, name}.
 */
export function makeProgram(gl, vsSrc, fsSrc, name, attribs = {}) {
  const vs = compile(gl, gl.VERTEX_SHADER, vsSrc, `${name} (vertex)`);
  const fs = compile(gl, gl.FRAGMENT_SHADER, fsSrc, `${name} (fragment)`);
  const p = gl.createProgram();
  gl.attachShader(p, vs);
  gl.attachShader(p, fs);
  for (const [a, loc] of Object.entries(attribs)) gl.bindAttribLocation(p, loc, a);
  gl.linkProgram(p);
  gl.deleteShader(vs);
  gl.deleteShader(fs);
  if (!gl.getProgramParameter(p, gl.LINK_STATUS) && !gl.isContextLost()) {
    throw new GLError(`program ${name} does not link: ${gl.getProgramInfoLog(p)}`);
  }
  const uniforms = {};
  const nu = gl.getProgramParameter(p, gl.ACTIVE_UNIFORMS);
  for (let i = 0; i < nu; i++) {
    const info = gl.getActiveUniform(p, i);
    const base = info.name.replace(/\[0\]$/, '');
    uniforms[base] = gl.getUniformLocation(p, info.name);
  }
  const active = {};
  const na = gl.getProgramParameter(p, gl.ACTIVE_ATTRIBUTES);
  for (let i = 0; i < na; i++) {
    const info = gl.getActiveAttrib(p, i);
    active[info.name] = gl.getAttribLocation(p, info.name);
  }
  return { program: p, uniforms, attribs: active, name };
}

/** Decode PNG bytes into an ImageBitmap with no premultiplication and no colour-space conversion. */
export async function decodePng(bytes, name) {
  const blob = new Blob([bytes], { type: 'image/png' });
  try {
    return await createImageBitmap(blob, { premultiplyAlpha: 'none', colorSpaceConversion: 'none', imageOrientation: 'none' });
  } catch (e) {
    throw new GLError(`texture ${name} is not a readable PNG (${e.message})`);
  }
}

/**
 * Upload an ImageBitmap as an RGBA8 2D texture, first image row in texture
 * row 0 (as the C renderer uploads decoded PNG rows), with the C renderer's
 * own mip chain (mips.js): level 0 is read back through a framebuffer to get
 * the decoded bytes, levels 1.. are computed and uploaded.
 * Mirrored repeat, bilinear within the nearest level (as ur_renderer.c).
 * opaque: alpha set to 255 before the mips (an asset pack's opaque slots).
 * Returns {texture, rgba, width, height}.
 */
export function textureFromBitmap(gl, bmp, { alphaMask = false, opaque = false } = {}) {
  const w = bmp.width, h = bmp.height;
  const tex = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D, tex);
  gl.pixelStorei(gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE);
  gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false);
  gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false);
  gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
  gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA8, w, h, 0, gl.RGBA, gl.UNSIGNED_BYTE, bmp);
  const rgba = readTexture(gl, tex, w, h);
  gl.bindTexture(gl.TEXTURE_2D, tex);
  if (opaque) {
    // an opaque slot of an asset pack ignores the file's alpha (ur_assetset.c): 255 before the mips
    for (let i = 3; i < rgba.length; i += 4) rgba[i] = 255;
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA8, w, h, 0, gl.RGBA, gl.UNSIGNED_BYTE, rgba);
  }
  const levels = mipChain(rgba, w, h, alphaMask);
  levels.forEach((l, i) => gl.texImage2D(gl.TEXTURE_2D, i + 1, gl.RGBA8, l.width, l.height, 0, gl.RGBA, gl.UNSIGNED_BYTE, l.data));
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAX_LEVEL, levels.length);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_NEAREST);   // as ur_renderer.c
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.MIRRORED_REPEAT);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.MIRRORED_REPEAT);
  gl.bindTexture(gl.TEXTURE_2D, null);
  return { texture: tex, rgba, width: w, height: h };
}

/** RGBA8 bytes of level 0 of a texture, texture row 0 first. */
export function readTexture(gl, tex, w, h) {
  const fb = gl.createFramebuffer();
  gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
  gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, tex, 0);
  const st = gl.checkFramebufferStatus(gl.FRAMEBUFFER);
  if (st !== gl.FRAMEBUFFER_COMPLETE) {
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.deleteFramebuffer(fb);
    throw new GLError(`cannot read a texture back (framebuffer status 0x${st.toString(16)})`);
  }
  const out = new Uint8Array(w * h * 4);
  gl.pixelStorei(gl.PACK_ALIGNMENT, 1);
  gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, out);
  gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  gl.deleteFramebuffer(fb);
  return out;
}

/** A 1x1 texture of one RGBA8 colour (the sapling's white albedo). */
export function solidTexture(gl, rgba) {
  const tex = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D, tex);
  gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
  gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA8, 1, 1, 0, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(rgba));
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAX_LEVEL, 0);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_NEAREST);   // as ur_renderer.c
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.MIRRORED_REPEAT);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.MIRRORED_REPEAT);
  gl.bindTexture(gl.TEXTURE_2D, null);
  return tex;
}

/** A single-channel float32 texture (R32F, not filterable: NEAREST, clamped). */
export function floatTexture(gl, data, width, height, tex) {
  tex = tex || gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D, tex);
  gl.pixelStorei(gl.UNPACK_ALIGNMENT, 4);
  gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false);
  gl.texImage2D(gl.TEXTURE_2D, 0, gl.R32F, width, height, 0, gl.RED, gl.FLOAT, data);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAX_LEVEL, 0);
  gl.bindTexture(gl.TEXTURE_2D, null);
  return tex;
}
