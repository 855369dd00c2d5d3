/*
 * ur_renderer_priv.h - what render/'s own modules (ur_bake.c) borrow from a
 * renderer: its GL table, its programs' builder, the uploaded scene's
 * textures and grid. Private to render/.
 */
#ifndef UR_RENDERER_PRIV_H
#define UR_RENDERER_PRIV_H

#include "ur.h"
#include "ur_gl.h"

/* The uploaded scene as the ground pass draws it. */
typedef struct ur_renderer_ground_view {
    int grid_w, grid_h;          /* W, H */
    float extent[2];             /* metres */
    GLuint height_tex, variant_tex;   /* R32F W x H (texelFetch) */
    GLuint moss, soil, rock;     /* the textures in use (an asset pack's or the built-in ones:
                                    ur_renderer_glb chooses first): RGBA8, mipmapped, mirrored repeat */
    GLuint grid_vbo;             /* (W+2)(H+2) vertices: vec2 (a, b), attribute 0 of terrain.vert */
    GLint max_rb;                /* GL_MAX_RENDERBUFFER_SIZE */
} ur_renderer_ground_view;

ur_gl *ur_renderer_gl(ur_renderer *r);
const ur_assets *ur_renderer_assets(const ur_renderer *r);   /* ur_desc.assets */
/* 0 with *g filled, or -1 when no scene was uploaded. */
int ur_renderer_ground(const ur_renderer *r, ur_renderer_ground_view *g);
/* terrain.vert + terrain.frag with `frag_defines` after the #version line,
 * from the renderer's assets; 0 with err filled on failure. */
GLuint ur_renderer_terrain_program(ur_renderer *r, const char *frag_defines, char *err);

/* ur_bake.c's state, owned by the renderer: made on first use, released by
 * ur_renderer_destroy through ur_bake_free (NULL ok, context current). */
struct ur_bake;
struct ur_bake **ur_renderer_bake_slot(ur_renderer *r);
void ur_bake_free(struct ur_bake *b, ur_gl *gl);

#endif
