// obj.js - Wavefront OBJ parser for the project's models (assets/models/*.obj).
//
// The contract (BRIEF, docs/assets.md): triangles only, `v x y z`, `vt u v`,
// `vn x y z`, `f a/b/c a/b/c a/b/c` with 1-based (or negative, relative)
// indices. Faces with more than three corners are split as a fan, and the
// `a`, `a/b` and `a//c` forms are accepted, so a hand-edited file still loads.
// Anything else (o, g, s, usemtl, mtllib, comments) is ignored.
//
// Output: one interleaved, non-indexed vertex array in face order (the order
// the file lists them, which is the order the C renderer draws them):
//   position xyz, normal xyz, uv st  -> 8 float32 = 32 bytes per vertex.
// Missing normals are the face normal, missing uvs are (0, 0).

export const OBJ_FLOATS_PER_VERTEX = 8;
export const OBJ_MAX_BYTES = 4 << 20;      // outside input: refuse anything bigger
export const OBJ_MAX_VERTICES = 1 << 20;

export class ObjError extends Error {}

function resolveIndex(token, count, what, lineNo) {
  const n = Number.parseInt(token, 10);
  if (!Number.isFinite(n) || n === 0 || String(n) !== token.replace(/^\+/, '')) {
    throw new ObjError(`line ${lineNo}: bad ${what} index "${token}"`);
  }
  const i = n > 0 ? n - 1 : count + n;
  if (i < 0 || i >= count) throw new ObjError(`line ${lineNo}: ${what} index ${n} out of range (have ${count})`);
  return i;
}

function parseFloats(parts, n, lineNo, what) {
  const out = new Array(n);
  for (let k = 0; k < n; k++) {
    const v = Number(parts[k + 1]);
    if (parts[k + 1] === undefined || !Number.isFinite(v)) throw new ObjError(`line ${lineNo}: bad ${what}`);
    out[k] = v;
  }
  return out;
}

/** Parse OBJ text. Returns {vertices: Float32Array, vertexCount, triangleCount, bounds: {min, max}}. */
export function parseObj(text) {
  if (typeof text !== 'string') throw new ObjError('OBJ input is not text');
  if (text.length > OBJ_MAX_BYTES) throw new ObjError(`OBJ file over ${OBJ_MAX_BYTES} bytes`);
  const v = [], vt = [], vn = [];
  const out = [];
  const lines = text.split(/\r?\n/);
  for (let ln = 0; ln < lines.length; ln++) {
    const line = lines[ln].trim();
    if (line === '' || line[0] === '#') continue;
    const parts = line.split(/\s+/);
    const lineNo = ln + 1;
    switch (parts[0]) {
      case 'v': v.push(parseFloats(parts, 3, lineNo, 'vertex')); break;
      case 'vt': vt.push(parseFloats(parts, 2, lineNo, 'texture coordinate')); break;
      case 'vn': vn.push(parseFloats(parts, 3, lineNo, 'normal')); break;
      case 'f': {
        if (parts.length < 4) throw new ObjError(`line ${lineNo}: face with fewer than 3 corners`);
        const corners = parts.slice(1).map((c) => {
          const ref = c.split('/');
          if (ref.length > 3) throw new ObjError(`line ${lineNo}: bad face corner "${c}"`);
          return {
            p: resolveIndex(ref[0], v.length, 'vertex', lineNo),
            t: ref.length > 1 && ref[1] !== '' ? resolveIndex(ref[1], vt.length, 'texture coordinate', lineNo) : -1,
            n: ref.length > 2 && ref[2] !== '' ? resolveIndex(ref[2], vn.length, 'normal', lineNo) : -1,
          };
        });
        for (let k = 1; k + 1 < corners.length; k++) {
          const tri = [corners[0], corners[k], corners[k + 1]];
          let fn = null;
          if (tri.some((c) => c.n < 0)) {
            const [a, b, c] = tri.map((x) => v[x.p]);
            const e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            const e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            const cr = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
            const len = Math.hypot(cr[0], cr[1], cr[2]) || 1;
            fn = [cr[0] / len, cr[1] / len, cr[2] / len];
          }
          for (const c of tri) {
            const p = v[c.p];
            const n = c.n >= 0 ? vn[c.n] : fn;
            const t = c.t >= 0 ? vt[c.t] : [0, 0];
            out.push(p[0], p[1], p[2], n[0], n[1], n[2], t[0], t[1]);
          }
          if (out.length / OBJ_FLOATS_PER_VERTEX > OBJ_MAX_VERTICES) throw new ObjError('OBJ has too many vertices');
        }
        break;
      }
      default: break; // o, g, s, usemtl, mtllib, l, ...: not used
    }
  }
  if (out.length === 0) throw new ObjError('OBJ has no faces');
  const vertices = new Float32Array(out);
  const vertexCount = vertices.length / OBJ_FLOATS_PER_VERTEX;
  const min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < vertexCount; i++) {
    for (let k = 0; k < 3; k++) {
      const x = vertices[i * OBJ_FLOATS_PER_VERTEX + k];
      if (x < min[k]) min[k] = x;
      if (x > max[k]) max[k] = x;
    }
  }
  return { vertices, vertexCount, triangleCount: vertexCount / 3, bounds: { min, max } };
}
