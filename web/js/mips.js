// mips.js - the texture mip chain, computed on the CPU exactly as the C
// renderer does it (render/ur_renderer.c upload_texture, docs/rendering.md),
// so the page samples the same texels on every browser instead of whatever
// the driver's generateMipmap does:
//  - 2x2 box filter with alpha-weighted colour (a fully transparent 2x2 block
//    takes the plain mean), rounded to nearest;
//  - for alpha-masked textures (the two leaf textures), each level's alpha is
//    rescaled by the smallest factor in [1, 4] (12 bisection steps) that keeps
//    the share of texels passing the alpha cut (0.5) at least that of level 0.
// Float arithmetic is float32 (Math.fround) in the C order of operations; the
// sums are integers below 2^24, so they are exact either way.

const f = Math.fround;
const CUT255 = f(f(0.5) * 255);

function coverage(px, n, scale) {
  let pass = 0;
  for (let i = 0; i < n; i++) if (f(px[i * 4 + 3] * scale) >= CUT255) pass++;
  return f(pass / n);   // (float)pass / (float)n
}

/**
 * Levels 1.. of an RGBA8 image (level 0 = rgba, top row first).
 * Returns [{width, height, data: Uint8Array}, ...] down to 1x1.
 */
export function mipChain(rgba, w, h, alphaMask) {
  const levels = [];
  const c0 = alphaMask ? coverage(rgba, w * h, 1) : 0;
  let src = rgba, sw = w, sh = h;
  while (sw > 1 || sh > 1) {
    const dw = sw > 1 ? sw >> 1 : 1, dh = sh > 1 ? sh >> 1 : 1;
    const dst = new Uint8Array(dw * dh * 4);
    for (let y = 0; y < dh; y++) {
      for (let x = 0; x < dw; x++) {
        let a0 = 0, a1 = 0, a2 = 0, a3 = 0, p0 = 0, p1 = 0, p2 = 0;
        for (let k = 0; k < 4; k++) {
          let sx = x * 2 + (k & 1), sy = y * 2 + (k >> 1);
          if (sx >= sw) sx = sw - 1;
          if (sy >= sh) sy = sh - 1;
          const o = (sy * sw + sx) * 4;
          const a = src[o + 3];
          a0 += src[o] * a; a1 += src[o + 1] * a; a2 += src[o + 2] * a;
          p0 += src[o]; p1 += src[o + 1]; p2 += src[o + 2];
          a3 += a;
        }
        const d = (y * dw + x) * 4;
        if (a3 > 0) {
          dst[d] = Math.trunc(f(f(a0 / a3) + 0.5));
          dst[d + 1] = Math.trunc(f(f(a1 / a3) + 0.5));
          dst[d + 2] = Math.trunc(f(f(a2 / a3) + 0.5));
        } else {
          dst[d] = Math.trunc(f(p0 * 0.25) + 0.5);
          dst[d + 1] = Math.trunc(f(p1 * 0.25) + 0.5);
          dst[d + 2] = Math.trunc(f(p2 * 0.25) + 0.5);
        }
        dst[d + 3] = Math.trunc(f(a3 * 0.25) + 0.5);
      }
    }
    if (alphaMask && c0 > 0) {
      const n = dw * dh;
      let lo = f(1), hi = f(4);
      if (coverage(dst, n, 1) < c0) {
        for (let it = 0; it < 12; it++) {
          const mid = f(f(0.5) * f(lo + hi));
          if (coverage(dst, n, mid) < c0) lo = mid; else hi = mid;
        }
        for (let i = 0; i < n; i++) {
          const a = f(dst[i * 4 + 3] * hi);
          dst[i * 4 + 3] = a > 255 ? 255 : Math.trunc(f(a + 0.5));
        }
      }
    }
    levels.push({ width: dw, height: dh, data: dst });
    src = dst; sw = dw; sh = dh;
  }
  return levels;
}
