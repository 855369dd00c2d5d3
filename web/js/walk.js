// walk.js - the world mode's fly / walk camera (docs/web.md, "World mode").
//
// Keys: W / S or Up / Down move forward and back, A / D or Left / Right
// step sideways, Shift runs (4x), Space / E rise and C / Q sink (fly mode).
// Mouse: drag on the canvas to look around (yaw and pitch). "walk" keeps the
// eye WALK_HEIGHT above the ground the page draws under it; "fly" moves
// freely along the view direction. Positions are world metres (doubles).

export const WALK_HEIGHT = 1.7;   // metres above the ground
export const WALK_SPEED = 1.4;    // m/s
export const FLY_SPEED = 6;       // m/s
export const RUN_FACTOR = 4;
const LOOK_RATE = 0.004;          // radians per pixel dragged
const MAX_PITCH = 1.5;            // radians, just short of straight up or down

const FORWARD = new Set(['KeyW', 'ArrowUp']), BACK = new Set(['KeyS', 'ArrowDown']);
const LEFT = new Set(['KeyA', 'ArrowLeft']), RIGHT = new Set(['KeyD', 'ArrowRight']);
const UP = new Set(['Space', 'KeyE']), DOWN = new Set(['KeyC', 'KeyQ']);
const RUN = new Set(['ShiftLeft', 'ShiftRight']);
export const MOVE_KEYS = new Set([...FORWARD, ...BACK, ...LEFT, ...RIGHT, ...UP, ...DOWN]);

export class WalkCamera {
  /** eye: world metres; yaw: radians from +x towards +y; pitch: radians above the horizon. */
  constructor({ eye = [7.5, 7.5, WALK_HEIGHT], yaw = Math.PI / 2, pitch = -0.12, walk = true, fov = 65 } = {}) {
    this.eye = eye.slice();
    this.yaw = yaw;
    this.pitch = pitch;
    this.walk = walk;
    this.fov = fov;
    this.keys = new Set();
    this.grounded = false;       // walk mode: the ground under the eye has been found
  }

  /** Unit view direction. */
  direction() {
    const cp = Math.cos(this.pitch);
    return [cp * Math.cos(this.yaw), cp * Math.sin(this.yaw), Math.sin(this.pitch)];
  }

  look(dx, dy) {
    this.yaw -= dx * LOOK_RATE;
    this.pitch = Math.max(-MAX_PITCH, Math.min(MAX_PITCH, this.pitch - dy * LOOK_RATE));
  }

  /** Input: a key's code went down (true) or up (false). Returns whether it is a move key. */
  key(code, down) {
    if (!MOVE_KEYS.has(code) && !RUN.has(code)) return false;
    if (down) this.keys.add(code); else this.keys.delete(code);
    return true;
  }

  get moving() {
    for (const k of this.keys) if (MOVE_KEYS.has(k)) return true;
    return false;
  }

  /**
   * Advance dt seconds with the keys held; groundAt(x, y) gives the ground
   * height the page draws (null where no tile is loaded yet).
   */
  step(dt, groundAt) {
    const has = (set) => [...set].some((k) => this.keys.has(k));
    const speed = (this.walk ? WALK_SPEED : FLY_SPEED) * (has(RUN) ? RUN_FACTOR : 1);
    const f = (has(FORWARD) ? 1 : 0) - (has(BACK) ? 1 : 0);
    const s = (has(RIGHT) ? 1 : 0) - (has(LEFT) ? 1 : 0);
    const u = (has(UP) ? 1 : 0) - (has(DOWN) ? 1 : 0);
    this.move(f * speed * dt, s * speed * dt, this.walk ? 0 : u * speed * dt, groundAt);
  }

  /**
   * Move forward / right / up by metres: walking along the ground (the
   * heading only), flying along the view direction.
   */
  move(forward, right, up, groundAt) {
    const cy = Math.cos(this.yaw), sy = Math.sin(this.yaw);
    if (this.walk) {
      this.eye[0] += forward * cy + right * sy;
      this.eye[1] += forward * sy - right * cy;
    } else {
      const d = this.direction();
      this.eye[0] += forward * d[0] + right * sy;
      this.eye[1] += forward * d[1] - right * cy;
      this.eye[2] += forward * d[2] + up;
    }
    this.settle(groundAt);
  }

  /** Walk mode: the eye WALK_HEIGHT above the ground; fly mode: never below it. */
  settle(groundAt) {
    const g = groundAt ? groundAt(this.eye[0], this.eye[1]) : null;
    if (g === null || g === undefined) { this.grounded = false; return; }
    if (this.walk) this.eye[2] = g + WALK_HEIGHT;
    else if (this.eye[2] < g + 0.3) this.eye[2] = g + 0.3;
    this.grounded = true;
  }

  /** {eye, target, up, fov_y_deg, near_z, far_z} as the renderers take it. */
  camera(far) {
    const d = this.direction();
    return {
      eye: this.eye.slice(),
      target: [this.eye[0] + d[0], this.eye[1] + d[1], this.eye[2] + d[2]],
      up: [0, 0, 1], fov_y_deg: this.fov, near_z: 0.1, far_z: far,
    };
  }

  /**
   * Keyboard on window (not while typing in a field), drag-to-look on the
   * canvas. onChange() after every input.
   */
  bind(canvas, onChange = () => {}) {
    const typing = (e) => {
      const tag = e.target && e.target.tagName;
      return (tag === 'INPUT' && e.target.type !== 'checkbox') || tag === 'TEXTAREA' || tag === 'SELECT';
    };
    window.addEventListener('keydown', (e) => {
      if (typing(e)) return;
      if (this.key(e.code, true)) { e.preventDefault(); onChange(); }
    });
    window.addEventListener('keyup', (e) => { if (this.key(e.code, false)) onChange(); });
    window.addEventListener('blur', () => { this.keys.clear(); onChange(); });
    let drag = null;
    canvas.addEventListener('pointerdown', (e) => {
      canvas.focus();
      drag = { x: e.clientX, y: e.clientY };
      canvas.setPointerCapture(e.pointerId);
    });
    canvas.addEventListener('pointermove', (e) => {
      if (!drag) return;
      this.look(e.clientX - drag.x, e.clientY - drag.y);
      drag.x = e.clientX;
      drag.y = e.clientY;
      onChange();
    });
    const end = () => { drag = null; };
    canvas.addEventListener('pointerup', end);
    canvas.addEventListener('pointercancel', end);
  }
}
