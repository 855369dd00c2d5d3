/*
 * ur_bake.c - the ground's base colour baked by the renderer's own shader
 * (ur_bake.h), and the GLB made with it.
 *
 * The bake is one draw of the full-resolution ground grid (every vertex
 * line: ur_lod_lines with no pixel limit, the renderer's split) with
 * terrain.vert unchanged and terrain.frag's UR_GROUND + UR_BAKE variant.
 * The view-projection matrix is the top-down orthographic map of the square
 * onto clip space, x' = 2 x / ex - 1, y' = 1 - 2 y / ey, z' = 0 (y turned
 * over: GL's first row, which glReadPixels returns first, is then the far
 * edge y = ey, the image's top row, and no flip is needed): every texel
 * centre lies on exactly one ground triangle (the ground is a height field
 * over the square), so there is no depth test, no culling (the turn reverses
 * the winding) and no multisampling.
 * The program is made on first use and kept with the renderer.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "uc_constants.h"   /* shader variants (assets/constants.json) */
#include "ur_bake.h"
#include "ur_gl.h"
#include "ur_lod.h"
#include "ur_renderer_priv.h"


struct ur_bake {
    GLuint prog;
    GLint view_proj, height, variant, grid, extent, moss, soil, rock;
};

void ur_bake_free(struct ur_bake *b, ur_gl *gl)
{
    if (!b) return;
    if (b->prog && gl && gl->DeleteProgram) gl->DeleteProgram(b->prog);
    free(b);
}

static struct ur_bake *bake_state(ur_renderer *r, char *err)
{
    struct ur_bake **slot = ur_renderer_bake_slot(r);
    if (*slot) return *slot;
    ur_gl *gl = ur_renderer_gl(r);
    struct ur_bake *b = calloc(1, sizeof *b);
    if (!b) {
        ug_errf(err, "bake: out of memory");
        return NULL;
    }
    b->prog = ur_renderer_terrain_program(r, UC_DEFINES_TERRAIN_FRAG_BAKE, err);
    if (!b->prog) {
        free(b);
        return NULL;
    }
#define BU(f, n) b->f = gl->GetUniformLocation(b->prog, n)
    BU(view_proj, "u_view_proj"); BU(height, "u_height"); BU(variant, "u_variant"); BU(grid, "u_grid");
    BU(extent, "u_extent"); BU(moss, "u_moss"); BU(soil, "u_soil"); BU(rock, "u_rock");
#undef BU
    *slot = b;
    return b;
}

static int gl_fail(ur_gl *gl, const char *what, char *err)
{
    GLenum e = gl->GetError();
    if (e == GL_NO_ERROR) return 0;
    ug_errf(err, "bake: GL error 0x%04x in %s", (unsigned)e, what);
    while (gl->GetError() != GL_NO_ERROR) {
    }
    return -1;
}

int ur_renderer_bake_ground(ur_renderer *r, int size, uint8_t *rgba, char *err)
{
    if (!r || !rgba) {
        ug_errf(err, "bake: no renderer or output");
        return -1;
    }
    ur_renderer_ground_view g;
    if (ur_renderer_ground(r, &g)) {
        ug_errf(err, "bake: no scene uploaded");
        return -1;
    }
    int maxs = g.max_rb > 0 && g.max_rb < UR_GLTF_TEXTURE_MAX ? g.max_rb : UR_GLTF_TEXTURE_MAX;
    if (size < UR_GLTF_TEXTURE_MIN || size > maxs) {
        ug_errf(err, "bake: texture size %d outside %d..%d", size, UR_GLTF_TEXTURE_MIN, maxs);
        return -1;
    }
    struct ur_bake *b = bake_state(r, err);
    if (!b) return -1;
    ur_gl *gl = ur_renderer_gl(r);
    while (gl->GetError() != GL_NO_ERROR) {
    }

    /* the full grid, every line (ur_lod.h: max_px <= 0) */
    int w = g.grid_w, h = g.grid_h;
    size_t ni = ((size_t)w + 1) * ((size_t)h + 1) * 6;
    uint32_t *lines = malloc(((size_t)w + 2 + (size_t)h + 2) * sizeof(uint32_t));
    uint32_t *idx = malloc(ni * sizeof(uint32_t));
    if (!lines || !idx) {
        free(lines);
        free(idx);
        ug_errf(err, "bake: out of memory for the %dx%d grid", w, h);
        return -1;
    }
    uint32_t *xl = lines, *yl = lines + w + 2;
    int nx = ur_lod_lines(w, g.extent[0], 0.0f, 1.0f, 0.0f, xl);
    int ny = ur_lod_lines(h, g.extent[1], 0.0f, 1.0f, 0.0f, yl);
    size_t n = ur_lod_ground(xl, nx, yl, ny, w, idx);

    GLuint vao = 0, ibo = 0, fbo = 0, rb = 0;
    gl->GenVertexArrays(1, &vao);
    gl->GenBuffers(1, &ibo);
    gl->BindVertexArray(vao);
    gl->BindBuffer(GL_ARRAY_BUFFER, g.grid_vbo);
    gl->EnableVertexAttribArray(0);
    gl->VertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 8, (const void *)0);
    gl->BindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
    gl->BufferData(GL_ELEMENT_ARRAY_BUFFER, (GLsizeiptr)(n * sizeof(uint32_t)), idx, GL_STREAM_DRAW);
    gl->BindBuffer(GL_ARRAY_BUFFER, 0);
    free(lines);
    free(idx);

    gl->GenFramebuffers(1, &fbo);
    gl->GenRenderbuffers(1, &rb);
    gl->BindRenderbuffer(GL_RENDERBUFFER, rb);
    gl->RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, size, size);
    gl->BindFramebuffer(GL_FRAMEBUFFER, fbo);
    gl->FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb);
    gl->BindRenderbuffer(GL_RENDERBUFFER, 0);
    int rc = -1;
    GLenum st = gl->CheckFramebufferStatus(GL_FRAMEBUFFER);
    if (st != GL_FRAMEBUFFER_COMPLETE) {
        ug_errf(err, "bake: framebuffer %dx%d incomplete: 0x%04x", size, size, st);
        goto done;
    }

    float vp[16] = {0};
    vp[0] = 2.0f / g.extent[0];
    vp[5] = -2.0f / g.extent[1];
    vp[12] = -1.0f;
    vp[13] = 1.0f;
    vp[15] = 1.0f;
    gl->Viewport(0, 0, size, size);
    gl->Disable(GL_BLEND);
    gl->Disable(GL_SCISSOR_TEST);
    gl->Disable(GL_STENCIL_TEST);
    gl->Disable(GL_DEPTH_TEST);
    gl->Disable(GL_CULL_FACE);
    gl->Disable(GL_SAMPLE_ALPHA_TO_COVERAGE);
    gl->ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    gl->ClearColor(0.0f, 0.0f, 0.0f, 1.0f);
    gl->Clear(GL_COLOR_BUFFER_BIT);
    gl->UseProgram(b->prog);
    gl->UniformMatrix4fv(b->view_proj, 1, GL_FALSE, vp);
    gl->Uniform2i(b->grid, w, h);
    gl->Uniform2f(b->extent, g.extent[0], g.extent[1]);
    gl->Uniform1i(b->height, 0);
    gl->Uniform1i(b->variant, 1);
    gl->Uniform1i(b->moss, 2);
    gl->Uniform1i(b->soil, 3);
    gl->Uniform1i(b->rock, 4);
    const GLuint tex[5] = {g.height_tex, g.variant_tex, g.moss, g.soil, g.rock};
    for (GLuint u = 0; u < 5; u++) {
        gl->ActiveTexture(GL_TEXTURE0 + u);
        gl->BindTexture(GL_TEXTURE_2D, tex[u]);
    }
    gl->DrawElements(GL_TRIANGLES, (GLsizei)n, GL_UNSIGNED_INT, (const void *)0);
    gl->PixelStorei(GL_PACK_ALIGNMENT, 4);
    gl->ReadPixels(0, 0, size, size, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
    gl->UseProgram(0);
    gl->ActiveTexture(GL_TEXTURE0);
    if (gl_fail(gl, "ground bake", err)) goto done;
    rc = 0;
done:
    gl->BindVertexArray(0);
    gl->BindFramebuffer(GL_FRAMEBUFFER, 0);
    gl->DeleteFramebuffers(1, &fbo);
    gl->DeleteRenderbuffers(1, &rb);
    gl->DeleteVertexArrays(1, &vao);
    gl->DeleteBuffers(1, &ibo);
    return rc;
}

int ur_renderer_glb(ur_renderer *r, const ur_scene_data *scene, uint32_t seed, const ur_gltf_options *opt,
                    uint8_t **glb, size_t *len, char *err)
{
    *glb = NULL;
    *len = 0;
    if (!r || !scene) {
        ug_errf(err, "glb: no renderer or scene");
        return -1;
    }
    ur_gltf_options o = {0};
    if (opt) o = *opt;
    if (o.texture == 0) o.texture = UR_GLTF_TEXTURE_DEFAULT;
    if (o.texture < UR_GLTF_TEXTURE_MIN || o.texture > UR_GLTF_TEXTURE_MAX) {
        ug_errf(err, "glb: texture %d outside %d..%d", o.texture, UR_GLTF_TEXTURE_MIN, UR_GLTF_TEXTURE_MAX);
        return -1;
    }
    /* the asset pack asked for (NULL: the built-in assets), for the bake
     * and for the writer alike */
    if (ur_renderer_use_assets(r, o.pack, err)) return -1;
    ur_renderer_ground_view g;
    if (ur_renderer_ground(r, &g) || g.grid_w != scene->width || g.grid_h != scene->height ||
        g.extent[0] != scene->extent[0] || g.extent[1] != scene->extent[1]) {
        ug_errf(err, "glb: the scene is not the one uploaded to the renderer");
        return -1;
    }
    size_t n = (size_t)o.texture * (size_t)o.texture * 4;
    uint8_t *rgba = malloc(n);
    if (!rgba) {
        ug_errf(err, "glb: out of memory for a %dx%d texture", o.texture, o.texture);
        return -1;
    }
    if (ur_renderer_bake_ground(r, o.texture, rgba, err)) {
        free(rgba);
        return -1;
    }
    ur_gltf_desc d = {.scene = scene, .seed = seed, .assets = ur_renderer_assets(r), .ground_rgba = rgba, .opt = o};
    ug_status st = ur_gltf_write(&d, glb, len, err);
    free(rgba);
    return st == UG_OK ? 0 : -1;
}
