/*
 * ur_rhooks.h - what ur_world.c borrows from a renderer (ur_renderer.c):
 * its GL table, its programs' builder, its material textures, the frame's
 * targets and state, and its foliage draw (materials, culling, the sapling
 * LOD) over a caller's instance matrices. Private to render/.
 */
#ifndef UR_RHOOKS_H
#define UR_RHOOKS_H

#include "ur.h"
#include "ur_gl.h"

ur_gl *ur_rhook_gl(ur_renderer *r);
int ur_rhook_samples(const ur_renderer *r);   /* 1 = no multisampling */
/* vs + fs from the renderer's assets, each with its defines after the
 * #version line (NULL = none); 0 with err on failure. */
GLuint ur_rhook_program(ur_renderer *r, const char *vs, const char *vs_defines, const char *fs,
                        const char *fs_defines, char *err);
/* A material texture by asset name ("moss", "soil", "rock", "leaf_bush", ...); 0 when unknown. */
GLuint ur_rhook_texture(const ur_renderer *r, const char *name);
/* The frame as draw_frame begins it: size checked, targets made, bound,
 * cleared to the sky, depth test on, GL state of docs/rendering.md. */
int ur_rhook_frame_begin(ur_renderer *r, int width, int height, char *err);
/* The frame as draw_frame and ur_renderer_draw(_rgba) end it: MSAA
 * resolved, then blitted to fbo, or read back into rgba (top row first)
 * when rgba is not NULL. */
int ur_rhook_frame_end(ur_renderer *r, int width, int height, unsigned fbo, uint8_t *rgba, char *err);
/* One foliage kind exactly as the scene's draw (draw_kind: material,
 * frustum culling, far LOD), over count matrices seen through vp, the
 * eye in the matrices' frame; vis and far are scratch of count * 16
 * floats each. */
void ur_rhook_draw_instances(ur_renderer *r, const float vp[16], int kind, const float eye[3], float focal,
                             const float *matrices, int count, float *vis, float *far);

#endif
