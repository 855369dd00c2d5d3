// test_constants.mjs - the web page and the C code agree on the shared
// constants (assets/constants.json; docs/rendering.md, "Shared constants"):
// the reference camera at several times, the sky, the foliage kind names,
// the material table and the shader variant strings, as the page's modules
// use them (constants.js, camera.js, renderer.js, scene.js, packs.js) against
// what the C code uses (tests/render/constants_dump.c: ur_camera_reference,
// ug_kind_name, ur_model_name, ur_pack_model_name, UC_MATERIALS, the
// UC_DEFINES_* strings). Label `web`, no browser.

import { readFileSync } from 'node:fs';
import { execFileSync } from 'node:child_process';
import { check } from './lib.mjs';
import { CONSTANTS, KINDS as C_KINDS, SHADER_DEFINES } from '../../web/js/constants.js';
import { REFERENCE_CAMERA, cameraFromManifest, referenceAt } from '../../web/js/camera.js';
import { FOLIAGE_DEFINES, KIND_LOOK, SKY, TERRAIN_DEFINES } from '../../web/js/renderer.js';
import { KINDS } from '../../web/js/scene.js';
import { MODEL_SLOTS } from '../../web/js/packs.js';

const dumpBin = process.env.CONSTANTS_DUMP;
if (!dumpBin) { console.log('not ok - CONSTANTS_DUMP (tests/render/constants_dump) is not set'); process.exit(1); }

const TIMES = [0, 0.5, 1, 2.75, 7.25, 60, 1234.5];
const c = JSON.parse(execFileSync(dumpBin, TIMES.map(String), { encoding: 'utf8' }));
const f = Math.fround;
const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);
const show = (v) => JSON.stringify(v);
let failed = 0;
const t = (name, fn) => { try { fn(); } catch (e) { failed++; console.log(`not ok - ${name}: ${e.message}`); } };

t('source', () => {
  const json = JSON.parse(readFileSync(new URL('../../assets/constants.json', import.meta.url), 'utf8'));
  check(same(json, CONSTANTS), 'web/js/constants.js holds exactly assets/constants.json');
});

t('sky', () => {
  check(same(c.sky_rgb8, [...CONSTANTS.sky_rgb8]), `sky ${show(c.sky_rgb8)} in C and on the page`);
  check(SKY.length === 3 && SKY.every((v, i) => f(v) === f(c.sky[i])), `the page clears to the renderer's sky ${show(c.sky)}`);
});

t('camera', () => {
  check(c.camera.length === TIMES.length, `C computed the camera at ${TIMES.length} times`);
  const fromEmpty = cameraFromManifest({});
  for (const cc of c.camera) {
    for (const [what, base] of [['REFERENCE_CAMERA', REFERENCE_CAMERA], ['a manifest without a camera', fromEmpty]]) {
      const j = referenceAt(base, cc.t, true);
      // sinf and Math.sin may differ in the last bit: within 2 float steps
      const near = (a, b) => Math.abs(a - b) <= 2.4e-7 * Math.max(1, Math.abs(b));
      check(j.eye.every((v, i) => near(v, cc.eye[i])), `t=${cc.t}: eye ${show(j.eye)} (${what}) = C ${show(cc.eye)}`);
      check(j.target.every((v, i) => f(v) === f(cc.target[i])) && j.up.every((v, i) => f(v) === f(cc.up[i])),
        `t=${cc.t}: target ${show(j.target)}, up ${show(j.up)} (${what}) as C's`);
      check(f(j.fov_y_deg) === f(cc.fov_y_deg) && f(j.near_z) === f(cc.near_z) && f(j.far_z) === f(cc.far_z),
        `t=${cc.t}: fov ${j.fov_y_deg}, near ${j.near_z}, far ${j.far_z} (${what}) as C's`);
    }
  }
  const still = referenceAt(REFERENCE_CAMERA, 1234.5, false);
  check(!same(still.eye, c.camera[c.camera.length - 1].eye), 'the bob moves the eye (the comparison above is not vacuous)');
});

t('kinds', () => {
  check(same(c.kinds.gen, [...C_KINDS]), `gen's kinds ${show(c.kinds.gen)} = constants.js's`);
  check(same(c.kinds.gen, [...KINDS]), 'scene.js KINDS = gen\'s');
  check(same(c.kinds.models, [...KINDS]), 'the built-in model names (ur_model_name) = the page\'s');
  check(same(c.kinds.pack_models, [...MODEL_SLOTS]), 'the pack model slots (ur_pack_model_name) = packs.js MODEL_SLOTS');
});

t('materials', () => {
  check(same(Object.keys(c.materials), [...KINDS]) && same(Object.keys(KIND_LOOK), [...KINDS]),
    'a material per kind, in kind order, in C and on the page');
  for (const k of KINDS) {
    const m = c.materials[k], j = KIND_LOOK[k];
    check(j.texture === m.texture, `${k}: texture ${j.texture} = C's ${m.texture}`);
    check(j.color.length === 4 && j.color.every((v, i) => f(v) === f(m.color[i])), `${k}: colour ${show(j.color)} = C's ${show(m.color)}`);
    check(j.color2.length === 4 && j.color2.every((v, i) => f(v) === f(m.color2[i])), `${k}: second colour ${show(j.color2)} = C's ${show(m.color2)}`);
    check(j.ao.length === 3 && j.ao.every((v, i) => f(v) === f(m.ao[i])), `${k}: ambient occlusion ${show(j.ao)} = C's ${show(m.ao)}`);
    check(j.variant === m.variant && FOLIAGE_DEFINES[j.variant] !== undefined, `${k}: variant ${j.variant} = C's`);
    check(f(j.uvWorld) === f(m.uv_world), `${k}: uv_world ${j.uvWorld} = C's ${m.uv_world}`);
    check(same(j.lod, m.lod) || (j.lod && m.lod && j.lod.triangles === m.lod.triangles && f(j.lod.detail) === f(m.lod.detail)),
      `${k}: far level of detail ${show(j.lod)} = C's ${show(m.lod)}`);
  }
});

t('shader defines', () => {
  const page = { foliage_frag: FOLIAGE_DEFINES, terrain_frag: TERRAIN_DEFINES, terrain_vert: SHADER_DEFINES.terrain_vert };
  check(same(Object.keys(page), Object.keys(c.shader_defines)), 'the same shaders have variants');
  for (const [sh, vars] of Object.entries(c.shader_defines)) {
    check(same(Object.keys(page[sh]), Object.keys(vars)), `${sh}: variants ${Object.keys(vars).join(', ')} on both sides`);
    // C's strings end in a newline; the page's withDefine() adds it
    for (const [v, s] of Object.entries(vars)) check(`${page[sh][v]}\n` === s, `${sh}.${v}: ${show(s)} on both sides`);
  }
});

if (failed) { console.log(`${failed} group(s) failed`); process.exit(1); }
console.log('all constants agree');
