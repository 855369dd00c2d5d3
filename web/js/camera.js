// camera.js - the reference camera (ur_camera_reference in render/ur.h), the
// ground rule that keeps it above the scene (ur_camera_fit_ground) and a
// free orbit camera.
//
// Reference (docs/reference.md; the values: assets/constants.json's "camera",
// through constants.js): eye (1, 1, 2) + bob(t), target (3.5, 3.5, 0.3), up
// +z, vertical fov 65 degrees, near 0.1, far 50, with
//   bob(t) = (0.1 sin(0.32 t + 1), 0.03 sin(0.33 t + 2), 0.05 sin(0.34 t + 3)).
// A manifest may carry its own `camera` object (same field names as
// ur_camera: eye, target, up, fov_y_deg, near_z, far_z, plus optional bob);
// fields it gives replace these defaults.

import { mat4, vec3 } from 'gl-matrix';
import { REFERENCE_CAMERA } from './constants.js';

export { REFERENCE_CAMERA };

function vec3Field(v, fallback) {
  return Array.isArray(v) && v.length === 3 && v.every(Number.isFinite) ? v.slice() : fallback.slice();
}

function numField(v, fallback) {
  return Number.isFinite(v) ? v : fallback;
}

/**
 * Reference camera description from a manifest's `camera` object
 * (docs/formats.md: eye, target, up, fov_y_deg, near, far, bob {amplitude,
 * frequency, phase}); missing fields take the reference values.
 */
export function cameraFromManifest(m) {
  const c = (m && typeof m.camera === 'object' && m.camera) || {};
  const b = c.bob && typeof c.bob === 'object' ? c.bob : {};
  const R = REFERENCE_CAMERA;
  return {
    eye: vec3Field(c.eye, R.eye),
    target: vec3Field(c.target, R.target),
    up: vec3Field(c.up, R.up),
    fov_y_deg: numField(c.fov_y_deg, R.fov_y_deg),
    near_z: numField(c.near ?? c.near_z, R.near_z),
    far_z: numField(c.far ?? c.far_z, R.far_z),
    bob: c.bob === false ? null : {
      amplitude: vec3Field(b.amplitude, R.bob.amplitude),
      frequency: vec3Field(b.frequency, R.bob.frequency),
      phase: vec3Field(b.phase, R.bob.phase),
    },
  };
}

/**
 * The eye offset at bob time t: amplitude * sin(frequency * t + phase) per
 * axis, in float32 steps like ur_camera_reference (0.1f * sinf(0.32f * t +
 * 1.0f), ...), so page and server agree as closely as Math.sin allows.
 */
export function bobOffset(t, bob = REFERENCE_CAMERA.bob) {
  const f = Math.fround;
  t = f(t);
  const out = [0, 0, 0];
  for (let k = 0; k < 3; k++) {
    out[k] = f(f(bob.amplitude[k]) * f(Math.sin(f(f(f(bob.frequency[k]) * t) + f(bob.phase[k])))));
  }
  return out;
}

// The camera rule (UR_FIT_EYE, UR_FIT_TARGET, UR_EYE_CLEARANCE,
// UR_TARGET_CLEARANCE in render/ur.h): bits of a camera's `fit`.
export const FIT_EYE = 1;
export const FIT_TARGET = 2;
export const EYE_CLEARANCE = Math.fround(1.2);
export const TARGET_CLEARANCE = Math.fround(0.1);

/**
 * {eye, target, up, fov_y_deg, near_z, far_z, fit} of the reference camera
 * at time t; fit = FIT_EYE | FIT_TARGET (kept above the ground when drawn).
 */
export function referenceAt(base, t, bobOn = true) {
  const eye = base.eye.slice();
  if (bobOn && base.bob) {
    const o = bobOffset(t, base.bob);
    for (let k = 0; k < 3; k++) eye[k] = Math.fround(Math.fround(eye[k]) + o[k]);
  }
  return {
    eye, target: base.target.slice(), up: base.up.slice(), fov_y_deg: base.fov_y_deg, near_z: base.near_z,
    far_z: base.far_z, fit: FIT_EYE | FIT_TARGET,
  };
}

/**
 * Ground height at (x, y) exactly as ug_ground_height (gen/ug.h) computes it,
 * in binary32: the terrain mesh's triangles over the height grid (row-major,
 * index j * w + i), edge heights outside the square.
 */
export function groundHeight(hm, w, h, extent, x, y) {
  const f = Math.fround;
  if (!hm || w < 1 || h < 1) return 0;
  let gx = f(f(f(f(x) * w) / f(extent[0])) - 0.5);
  let gy = f(f(f(f(y) * h) / f(extent[1])) - 0.5);
  gx = gx >= 0 ? (gx <= w - 1 ? gx : w - 1) : 0;   // NaN -> 0
  gy = gy >= 0 ? (gy <= h - 1 ? gy : h - 1) : 0;
  let i = Math.trunc(gx), j = Math.trunc(gy);
  if (i > w - 2) i = w > 1 ? w - 2 : 0;
  if (j > h - 2) j = h > 1 ? h - 2 : 0;
  const fx = f(gx - i), fy = f(gy - j);
  const i1 = i + 1 < w ? i + 1 : i, j1 = j + 1 < h ? j + 1 : j;
  const h00 = hm[j * w + i], h10 = hm[j * w + i1], h01 = hm[j1 * w + i], h11 = hm[j1 * w + i1];
  if (fx >= fy) return f(f(h00 + f(f(h10 - h00) * fx)) + f(f(h11 - h10) * fy));
  return f(f(h00 + f(f(h11 - h01) * fx)) + f(f(h01 - h00) * fy));
}

/**
 * The camera rule (ur_camera_fit_ground, its binary32 twin): a copy of cam
 * whose eye is at least EYE_CLEARANCE above the ground under it when
 * cam.fit has FIT_EYE, and whose target is at least TARGET_CLEARANCE above
 * the ground under it when it has FIT_TARGET. Explicit cameras (fit 0 or
 * absent) come back unchanged.
 */
export function fitGround(cam, hm, w, h, extent) {
  const out = { ...cam, eye: cam.eye.slice(), target: cam.target.slice() };
  const fit = cam.fit | 0;
  if (!hm || w < 1 || h < 1 || !fit) return out;
  const f = Math.fround;
  if (fit & FIT_EYE) {
    const g = f(groundHeight(hm, w, h, extent, out.eye[0], out.eye[1]) + EYE_CLEARANCE);
    if (f(out.eye[2]) < g) out.eye[2] = g;
  }
  if (fit & FIT_TARGET) {
    const g = f(groundHeight(hm, w, h, extent, out.target[0], out.target[1]) + TARGET_CLEARANCE);
    if (f(out.target[2]) < g) out.target[2] = g;
  }
  return out;
}

/** View and projection matrices (Float32Array) of a camera for a width x height target. */
export function matrices(cam, width, height) {
  const view = mat4.create();
  const proj = mat4.create();
  mat4.lookAt(view, cam.eye, cam.target, cam.up);
  mat4.perspectiveNO(proj, (cam.fov_y_deg * Math.PI) / 180, width / Math.max(1, height), cam.near_z, cam.far_z);
  const viewProj = mat4.create();
  mat4.multiply(viewProj, proj, view);
  return { view, proj, viewProj };
}

/**
 * Orbit camera around a target point: drag to turn, shift-drag or right-drag
 * to pan in the ground plane, wheel to move closer or further. z is up.
 */
export class OrbitCamera {
  constructor(from) {
    this.setFrom(from);
  }

  setFrom(cam) {
    this.target = cam.target.slice();
    const d = vec3.sub(vec3.create(), cam.eye, cam.target);
    this.distance = Math.max(0.2, vec3.length(d));
    this.yaw = Math.atan2(d[1], d[0]);
    this.pitch = Math.asin(Math.max(-1, Math.min(1, d[2] / this.distance)));
    this.fov_y_deg = cam.fov_y_deg;
    this.near_z = cam.near_z;
    this.far_z = cam.far_z;
  }

  rotate(dx, dy) {
    this.yaw -= dx * 0.005;
    this.pitch = Math.max(0.02, Math.min(1.5, this.pitch + dy * 0.005));   // stay above the horizon
  }

  zoom(factor) {
    this.distance = Math.max(0.2, Math.min(60, this.distance * factor));
  }

  pan(dx, dy) {
    // Drag the ground: the point under the cursor follows it.
    const s = this.distance * 0.0015;
    const cy = Math.cos(this.yaw), sy = Math.sin(this.yaw);
    const right = [-sy, cy];          // screen right, in the ground plane
    const forward = [-cy, -sy];       // from the eye towards the target
    this.target[0] += (-right[0] * dx + forward[0] * dy) * s;
    this.target[1] += (-right[1] * dx + forward[1] * dy) * s;
  }

  camera() {
    const cp = Math.cos(this.pitch);
    const eye = [
      this.target[0] + this.distance * cp * Math.cos(this.yaw),
      this.target[1] + this.distance * cp * Math.sin(this.yaw),
      this.target[2] + this.distance * Math.sin(this.pitch),
    ];
    return { eye, target: this.target.slice(), up: [0, 0, 1], fov_y_deg: this.fov_y_deg, near_z: this.near_z, far_z: this.far_z };
  }
}
