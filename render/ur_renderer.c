/*
 * ur_renderer.c - draws a scene into the caller's current GLES 3.0 context.
 * The passes, GL state, uniforms and attribute layouts are specified in
 * docs/rendering.md (the web page follows the same document).
 *
 * Frame: multisampled colour + depth renderbuffers (msaa_samples, default 4)
 * -> clear to the sky colour -> trees, saplings (opaque) -> ground -> leaf
 * layer, bushes, shrubs (alpha to coverage with sharpened alpha) -> blit to a
 * single-sample RGBA8 resolve buffer -> blit to the caller's framebuffer or
 * read back.
 */
#include <stdio.h>
#include <stdlib.h>
#include <math.h>
#include <string.h>
#include <time.h>

#include "uc_constants.h"   /* materials, shader variants, sky (assets/constants.json) */
#include "ur.h"
#include "ur_ao.h"
#include "ur_assets_priv.h"
#include "ur_assetset_priv.h"
#include "ur_camera.h"
#include "ur_gl.h"
#include "ur_lod.h"
#include "ur_mip.h"
#include "ur_models.h"
#include "ur_renderer_priv.h"
#include "ur_rhooks.h"

#define UR_MAX_SIDE 4096

enum { TEX_MOSS, TEX_SOIL, TEX_ROCK, TEX_BARK, TEX_LEAF_BUSH, TEX_LEAF_SHRUB, TEX_WHITE, TEX_COUNT };
static const char *const tex_names[TEX_WHITE] = {"moss", "soil", "rock", "bark", "leaf_bush", "leaf_shrub"};

typedef struct terrain_prog {
    GLuint prog;
    GLint view_proj, height, variant, grid, extent, moss, soil, rock, leaf, ao, ao_on;
} terrain_prog;

typedef struct foliage_prog {
    GLuint prog;
    GLint view_proj, uv_world, albedo, color, color2, ao, ao_on, ao_kind, grid, extent;
} foliage_prog;

/* foliage.frag variants: the per-material choices are compile-time constants
 * so a software rasteriser runs no dead texture fetches or alpha code */
enum { FP_TEXTURED, FP_FLAT, FP_ALPHA_TEST, FP_ALPHA_TO_COVERAGE, FP_COUNT };
static const char *const fp_defines[FP_COUNT] = {
    UC_DEFINES_FOLIAGE_FRAG_TEXTURED,
    UC_DEFINES_FOLIAGE_FRAG_FLAT,
    UC_DEFINES_FOLIAGE_FRAG_ALPHA_TEST,
    UC_DEFINES_FOLIAGE_FRAG_ALPHA_TO_COVERAGE,
};

typedef struct kind_gpu {
    GLuint vao, mesh_vbo, mesh_ibo, inst_vbo;
    int vertex_count, index_count, instance_count;
    float *matrices;             /* CPU copy for frustum culling */
    float *visible;              /* scratch: matrices of the instances in view (near ones with a LOD) */
    float *visible_far;          /* scratch: those drawn at the far LOD (kinds with one) */
    int lod_index_count;         /* > 0: indices drawn for far instances (a prefix of the mesh) */
    float lod_detail;            /* m: the detail the far LOD drops (sapling twig width) */
    float center[3], radius;     /* model-space bounding sphere */
} kind_gpu;

struct ur_renderer {
    ur_gl gl;
    terrain_prog tp[2];          /* [0] ground (UR_GROUND), [1] leaf layer */
    foliage_prog fp[FP_COUNT];   /* variants of foliage.frag, see fp_defines */
    GLuint tex[TEX_COUNT];
    /* scene */
    GLuint height_tex, variant_tex, leaf_tex, ao_tex;
    float *height_cpu;           /* the height grid, for the camera rule (ur_renderer_camera) */
    int ao_on;                   /* ur_renderer_set_ao */
    GLuint grid_vao, grid_vbo, grid_ibo, leaf_vao, leaf_ibo;
    GLsizei leaf_index_count;
    uint32_t *lod_idx;           /* per-frame index scratch, (W+1)(H+1)*6 */
    uint32_t *lod_lines;         /* x lines then y lines, (W+2)+(H+2) */
    uint32_t *leaf_sum;          /* ur_lod_cell_sums of the leaf cells, (W+2)(H+2) */
    int grid_w, grid_h;          /* size the grid buffers were built for */
    GLsizei index_count;
    float extent[2];
    int have_scene;
    kind_gpu kinds[UG_KIND_COUNT];
    /* targets */
    int samples;                 /* 1 = no multisampling */
    GLuint ms_fbo, ms_color, ms_depth;
    GLuint rs_fbo, rs_color, rs_depth;
    int fb_w, fb_h;
    GLint max_rb;
    /* asset packs (ur_renderer_use_assets; section "asset sets" below) */
    struct gpu_set *sets;        /* uploaded sets, most recently used first */
    GLuint builtin_tex[TEX_WHITE];
    struct kind_mesh *builtin_mesh;  /* UG_KIND_COUNT: the built-in models' draw state */
    int max_sets;
    size_t max_set_bytes;
    ur_renderer_asset_stats set_stats;
    const ur_assets *assets;     /* borrowed (ur_desc): shader sources of later programs */
    struct ur_bake *bake;        /* ur_bake.c's programs, made on first use */
};

static int assets_init(ur_renderer *r, const ur_desc *desc, char *err);
static void assets_free(ur_renderer *r);

static int gl_check(ur_renderer *r, const char *what, char *err)
{
    GLenum e = r->gl.GetError();
    if (e != GL_NO_ERROR) {
        ug_errf(err, "renderer: GL error 0x%04x in %s", (unsigned)e, what);
        while (r->gl.GetError() != GL_NO_ERROR) {
        }
        return -1;
    }
    return 0;
}

/* ------------------------------------------------------------ shaders */

static GLuint compile(ur_renderer *r, GLenum type, const ur_assets *assets, const char *path, const char *defines,
                      char *err)
{
    const uint8_t *src;
    size_t len;
    if (ur_assets_file(assets, path, &src, &len, NULL)) {
        ug_errf(err, "renderer: shader %s missing from the assets", path);
        return 0;
    }
    GLuint s = r->gl.CreateShader(type);
    /* defines go right after the #version line (the first line) */
    size_t first = 0;
    while (first < len && src[first] != '\n') first++;
    if (first < len) first++;
    const GLchar *parts[3] = {(const GLchar *)src, defines ? defines : "", (const GLchar *)src + first};
    GLint lens[3] = {(GLint)first, (GLint)strlen(parts[1]), (GLint)(len - first)};
    r->gl.ShaderSource(s, 3, parts, lens);
    r->gl.CompileShader(s);
    GLint ok = 0;
    r->gl.GetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[200];
        log[0] = 0;
        r->gl.GetShaderInfoLog(s, sizeof log, NULL, log);
        ug_errf(err, "renderer: %.60s: %.160s", path, log);
        r->gl.DeleteShader(s);
        return 0;
    }
    return s;
}

static GLuint link(ur_renderer *r, const ur_assets *a, const char *vs_path, const char *fs_path,
                   const char *fs_defines, char *err)
{
    GLuint vs = compile(r, GL_VERTEX_SHADER, a, vs_path, NULL, err);
    if (!vs) return 0;
    GLuint fs = compile(r, GL_FRAGMENT_SHADER, a, fs_path, fs_defines, err);
    if (!fs) {
        r->gl.DeleteShader(vs);
        return 0;
    }
    GLuint p = r->gl.CreateProgram();
    r->gl.AttachShader(p, vs);
    r->gl.AttachShader(p, fs);
    r->gl.LinkProgram(p);
    r->gl.DeleteShader(vs);
    r->gl.DeleteShader(fs);
    GLint ok = 0;
    r->gl.GetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[200];
        log[0] = 0;
        r->gl.GetProgramInfoLog(p, sizeof log, NULL, log);
        ug_errf(err, "renderer: link %.30s + %.30s: %.160s", vs_path, fs_path, log);
        r->gl.DeleteProgram(p);
        return 0;
    }
    return p;
}

/* ------------------------------------------------------------ textures */

/* Texture parameters of every RGBA texture: bilinear within the nearest
 * level (trilinear filtering doubles the fetches, and a software
 * rasteriser pays for every one; the mip boundaries do not show under the
 * -1.5 LOD bias; docs/rendering.md), mirrored repeat. */
static void texture_params(ur_gl *gl, int max_level)
{
    gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, max_level);
    gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_NEAREST);
    gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_MIRRORED_REPEAT);
    gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_MIRRORED_REPEAT);
}

/* Upload a CPU mip chain (ur_mip.h) into `tex`. */
static void upload_mips(ur_renderer *r, GLuint tex, const ur_mips *m)
{
    ur_gl *gl = &r->gl;
    gl->BindTexture(GL_TEXTURE_2D, tex);
    gl->PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    for (int l = 0; l < m->count; l++)
        gl->TexImage2D(GL_TEXTURE_2D, l, GL_RGBA8, m->level[l].width, m->level[l].height, 0, GL_RGBA,
                       GL_UNSIGNED_BYTE, m->level[l].rgba);
    texture_params(gl, m->count - 1);
}

/* Mip chain on the CPU (ur_mip.h: deterministic, the same on every driver;
 * alpha coverage kept for alpha-masked textures), then upload. */
static void upload_texture(ur_renderer *r, GLuint tex, const uint8_t *rgba, int w, int h, int alpha_mask)
{
    ur_mips m;
    if (ur_mips_build(rgba, w, h, alpha_mask, &m) == 0) {
        upload_mips(r, tex, &m);
        ur_mips_free(&m);
        return;
    }
    /* no memory for the chain: level 0 alone */
    ur_gl *gl = &r->gl;
    gl->BindTexture(GL_TEXTURE_2D, tex);
    gl->PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl->TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
    texture_params(gl, 0);
}

static void float_texture(ur_renderer *r, GLuint tex, int w, int h, const float *data)
{
    ur_gl *gl = &r->gl;
    gl->BindTexture(GL_TEXTURE_2D, tex);
    gl->PixelStorei(GL_UNPACK_ALIGNMENT, 4);
    gl->TexImage2D(GL_TEXTURE_2D, 0, GL_R32F, w, h, 0, GL_RED, GL_FLOAT, data);
    /* float textures are not filterable: NEAREST, read with texelFetch */
    gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
}

/* Per kind: albedo texture, colour, foliage.frag variant (FP_*; alpha-tested
 * leaves switch to a2c when multisampled), uv shift by world xy, and the far
 * level of detail: the first lod_triangles triangles of the model, drawn
 * where a lod_detail-wide part would be under UR_FOLIAGE_LOD_PX pixels.
 * The values: assets/constants.json's "materials" (UC_MATERIALS). Distant
 * saplings draw only their stem, the first UR_SAPLING_STEM_TRIANGLES
 * triangles (ur_models.c writes the stem first), when their twigs (2 * 2.6 mm
 * across, times the instance's scale) are that thin. */
#define UR_FOLIAGE_LOD_PX 0.5f
enum { TEX_NONE = TEX_WHITE };   /* an untextured material: white times its colour */
typedef struct material {
    int tex;
    float color[4], color2[4];   /* color2: the flat material's second colour, where the model's u is 1 */
    int variant;
    float uv_world;
    int lod_triangles;           /* 0: no far level of detail */
    float lod_detail;            /* m */
    float ao[3];                 /* ambient occlusion: foot darkening, fade height (m), share of the
                                    ground's occlusion kept at the top */
} material;
#define UR_MATERIAL(kind, tex, r8, g8, b8, r2, g2, b2, var, uvw, lod_tri, lod_det, ao0, ao1, ao2)     \
    [UG_##kind] = {TEX_##tex, {r8 / 255.0f, g8 / 255.0f, b8 / 255.0f, 1.0f},                          \
                   {r2 / 255.0f, g2 / 255.0f, b2 / 255.0f, 1.0f}, FP_##var, uvw, lod_tri, lod_det, \
                   {ao0, ao1, ao2}},
static const material materials[UG_KIND_COUNT] = {UC_MATERIALS(UR_MATERIAL)};
#undef UR_MATERIAL
_Static_assert(UC_MATERIAL_SAPLING_LOD_TRIANGLES == UR_SAPLING_STEM_TRIANGLES,
               "the sapling's far level of detail is its stem (ur_models.h)");
_Static_assert(UC_KIND_COUNT == UG_KIND_COUNT, "assets/constants.json's kinds and ug_kind disagree");

/* ------------------------------------------------------------ create */

/* A model's vertex array: the mesh (attributes 0-2: position, normal, uv,
 * 8 floats interleaved) and the kind's instance buffer (attributes 3-6: the
 * columns of the model matrix, one per instance). Every model of a kind,
 * built-in or from an asset pack, shares that instance buffer. */
static void mesh_vao(ur_renderer *r, const ur_mesh *m, GLuint inst_vbo, GLuint *vao, GLuint *vbo, GLuint *ibo)
{
    ur_gl *gl = &r->gl;
    gl->GenVertexArrays(1, vao);
    gl->GenBuffers(1, vbo);
    gl->GenBuffers(1, ibo);
    gl->BindVertexArray(*vao);
    gl->BindBuffer(GL_ELEMENT_ARRAY_BUFFER, *ibo);
    gl->BufferData(GL_ELEMENT_ARRAY_BUFFER, (GLsizeiptr)((size_t)m->index_count * sizeof(uint32_t)), m->indices,
                   GL_STATIC_DRAW);
    gl->BindBuffer(GL_ARRAY_BUFFER, *vbo);
    gl->BufferData(GL_ARRAY_BUFFER, (GLsizeiptr)((size_t)m->vertex_count * 8 * sizeof(float)), m->data,
                   GL_STATIC_DRAW);
    for (GLuint i = 0; i < 3; i++) gl->EnableVertexAttribArray(i);
    gl->VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 32, (const void *)0);
    gl->VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 32, (const void *)12);
    gl->VertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, 32, (const void *)24);
    gl->BindBuffer(GL_ARRAY_BUFFER, inst_vbo);
    for (GLuint c = 0; c < 4; c++) {
        gl->EnableVertexAttribArray(3 + c);
        gl->VertexAttribPointer(3 + c, 4, GL_FLOAT, GL_FALSE, 64, (const void *)(size_t)(c * 16));
        gl->VertexAttribDivisor(3 + c, 1);
    }
    gl->BindVertexArray(0);
}

/* Model-space bounding sphere (frustum culling): the bounds' centre, the
 * farthest vertex, 1 % and 1 mm of slack. */
static void bounding_sphere(const ur_mesh *m, float center[3], float *radius)
{
    float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
    for (int v = 0; v < m->vertex_count; v++)
        for (int c = 0; c < 3; c++) {
            float x = m->data[v * 8 + c];
            if (x < lo[c]) lo[c] = x;
            if (x > hi[c]) hi[c] = x;
        }
    float r2 = 0.0f;
    for (int c = 0; c < 3; c++) center[c] = 0.5f * (lo[c] + hi[c]);
    for (int v = 0; v < m->vertex_count; v++) {
        float d2 = 0.0f;
        for (int c = 0; c < 3; c++) {
            float d = m->data[v * 8 + c] - center[c];
            d2 += d * d;
        }
        if (d2 > r2) r2 = d2;
    }
    *radius = sqrtf(r2) * 1.01f + 1e-3f;
}

static int load_models(ur_renderer *r, const ur_assets *a, char *err)
{
    ur_gl *gl = &r->gl;
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        char path[64];
        snprintf(path, sizeof path, "models/%s.obj", ur_model_name(k));
        const uint8_t *data;
        size_t len;
        if (ur_assets_file(a, path, &data, &len, NULL)) {
            ug_errf(err, "renderer: %s missing from the assets", path);
            return -1;
        }
        ur_mesh m;
        char perr[UG_ERR_SIZE];
        if (ur_obj_parse((const char *)data, len, &m, perr, sizeof perr)) {
            ug_errf(err, "renderer: %.60s: %.160s", path, perr);
            return -1;
        }
        kind_gpu *kg = &r->kinds[k];
        gl->GenBuffers(1, &kg->inst_vbo);
        gl->BindBuffer(GL_ARRAY_BUFFER, kg->inst_vbo);
        gl->BufferData(GL_ARRAY_BUFFER, 64, NULL, GL_DYNAMIC_DRAW);
        mesh_vao(r, &m, kg->inst_vbo, &kg->vao, &kg->mesh_vbo, &kg->mesh_ibo);
        kg->vertex_count = m.vertex_count;
        kg->index_count = m.index_count;
        if (materials[k].lod_triangles > 0 && m.index_count > materials[k].lod_triangles * 3) {
            kg->lod_index_count = materials[k].lod_triangles * 3;
            kg->lod_detail = materials[k].lod_detail;
        }
        bounding_sphere(&m, kg->center, &kg->radius);
        ur_mesh_free(&m);
    }
    return gl_check(r, "model upload", err);
}

ur_renderer *ur_renderer_create(const ur_desc *desc, char *err)
{
    if (!desc || !desc->getproc || !desc->assets) {
        ug_errf(err, "renderer: desc, getproc and assets are required");
        return NULL;
    }
    ur_renderer *r = calloc(1, sizeof *r);
    if (!r) {
        ug_errf(err, "renderer: out of memory");
        return NULL;
    }
    if (ur_gl_load(&r->gl, desc->getproc, err)) {
        free(r);
        return NULL;
    }
    r->assets = desc->assets;
    ur_gl *gl = &r->gl;
    while (gl->GetError() != GL_NO_ERROR) {
    }
    GLint max_samples = 1;
    gl->GetIntegerv(GL_MAX_SAMPLES, &max_samples);
    gl->GetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &r->max_rb);
    int want = desc->msaa_samples > 0 ? desc->msaa_samples : 4;
    r->samples = want < max_samples ? want : (max_samples > 0 ? max_samples : 1);
    if (r->samples < 1) r->samples = 1;

    for (int l = 0; l < 2; l++) {
        terrain_prog *tp = &r->tp[l];
        const char *def = l == 0              ? UC_DEFINES_TERRAIN_FRAG_GROUND
                          : r->samples > 1 ? UC_DEFINES_TERRAIN_FRAG_LEAF_LAYER_MULTISAMPLED
                                           : UC_DEFINES_TERRAIN_FRAG_LEAF_LAYER;
        tp->prog = link(r, desc->assets, "shaders/terrain.vert", "shaders/terrain.frag", def, err);
        if (!tp->prog) goto fail;
#define TU(f, n) tp->f = gl->GetUniformLocation(tp->prog, n)
        TU(view_proj, "u_view_proj"); TU(height, "u_height"); TU(variant, "u_variant"); TU(grid, "u_grid");
        TU(extent, "u_extent"); TU(moss, "u_moss"); TU(soil, "u_soil"); TU(rock, "u_rock"); TU(leaf, "u_leaf");
        TU(ao, "u_ao"); TU(ao_on, "u_ao_on");
#undef TU
    }
    for (int v = 0; v < FP_COUNT; v++) {
        foliage_prog *fp = &r->fp[v];
        fp->prog = link(r, desc->assets, "shaders/foliage.vert", "shaders/foliage.frag", fp_defines[v], err);
        if (!fp->prog) goto fail;
#define FU(f, n) fp->f = gl->GetUniformLocation(fp->prog, n)
        FU(view_proj, "u_view_proj"); FU(uv_world, "u_uv_world"); FU(albedo, "u_albedo"); FU(color, "u_color");
        FU(color2, "u_color2"); FU(ao, "u_ao"); FU(ao_on, "u_ao_on"); FU(ao_kind, "u_ao_kind"); FU(grid, "u_grid");
        FU(extent, "u_extent");
#undef FU
    }

    gl->GenTextures(TEX_COUNT, r->tex);
    for (int i = 0; i < TEX_WHITE; i++) {
        const ur_texture *t = ur_assets_texture(desc->assets, tex_names[i]);
        if (!t || !t->rgba) {
            ug_errf(err, "renderer: texture %s missing from the assets", tex_names[i]);
            goto fail;
        }
        upload_texture(r, r->tex[i], t->rgba, t->width, t->height, i == TEX_LEAF_BUSH || i == TEX_LEAF_SHRUB);
    }
    {
        static const uint8_t white[4] = {255, 255, 255, 255};
        upload_texture(r, r->tex[TEX_WHITE], white, 1, 1, 0);
    }
    gl->GenTextures(1, &r->height_tex);
    gl->GenTextures(1, &r->variant_tex);
    gl->GenTextures(1, &r->leaf_tex);
    gl->GenTextures(1, &r->ao_tex);
    r->ao_on = 1;
    if (gl_check(r, "texture upload", err)) goto fail;
    if (load_models(r, desc->assets, err)) goto fail;
    if (assets_init(r, desc, err)) goto fail;
    return r;
fail:
    ur_renderer_destroy(r);
    return NULL;
}

static void free_targets(ur_renderer *r)
{
    ur_gl *gl = &r->gl;
    GLuint fb[2] = {r->ms_fbo, r->rs_fbo};
    GLuint rb[4] = {r->ms_color, r->ms_depth, r->rs_color, r->rs_depth};
    gl->DeleteFramebuffers(2, fb);
    gl->DeleteRenderbuffers(4, rb);
    r->ms_fbo = r->rs_fbo = r->ms_color = r->ms_depth = r->rs_color = r->rs_depth = 0;
    r->fb_w = r->fb_h = 0;
}

void ur_renderer_destroy(ur_renderer *r)
{
    if (!r) return;
    ur_gl *gl = &r->gl;
    assets_free(r);   /* back to the built-in draw state, the sets' objects deleted */
    if (gl->DeleteProgram) {
        ur_bake_free(r->bake, gl);
        for (int l = 0; l < 2; l++)
            if (r->tp[l].prog) gl->DeleteProgram(r->tp[l].prog);
        for (int v = 0; v < FP_COUNT; v++)
            if (r->fp[v].prog) gl->DeleteProgram(r->fp[v].prog);
        gl->DeleteTextures(TEX_COUNT, r->tex);
        gl->DeleteTextures(1, &r->height_tex);
        gl->DeleteTextures(1, &r->variant_tex);
        gl->DeleteTextures(1, &r->leaf_tex);
        gl->DeleteTextures(1, &r->ao_tex);
        for (int k = 0; k < UG_KIND_COUNT; k++) {
            gl->DeleteVertexArrays(1, &r->kinds[k].vao);
            gl->DeleteBuffers(1, &r->kinds[k].mesh_vbo);
            gl->DeleteBuffers(1, &r->kinds[k].inst_vbo);
            gl->DeleteBuffers(1, &r->kinds[k].mesh_ibo);
        }
        gl->DeleteVertexArrays(1, &r->grid_vao);
        gl->DeleteVertexArrays(1, &r->leaf_vao);
        gl->DeleteBuffers(1, &r->grid_vbo);
        gl->DeleteBuffers(1, &r->grid_ibo);
        gl->DeleteBuffers(1, &r->leaf_ibo);
        free_targets(r);
    }
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        free(r->kinds[k].matrices);
        free(r->kinds[k].visible);
        free(r->kinds[k].visible_far);
    }
    free(r->lod_idx);
    free(r->lod_lines);
    free(r->leaf_sum);
    free(r->height_cpu);
    free(r);
}

/* ------------------------------------------------------------ scene */

void ur_scene_data_from_ug(ur_scene_data *d, const ug_scene *s)
{
    memset(d, 0, sizeof *d);
    d->width = s->width;
    d->height = s->height;
    d->extent[0] = s->extent[0];
    d->extent[1] = s->extent[1];
    d->height_map = s->height_map;
    d->variant_map = s->variant_map;
    d->leaf_layer_map = s->leaf_layer_map;
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        d->foliage[k].count = s->foliage[k].count;
        d->foliage[k].matrices = s->foliage[k].matrices;
    }
}

/* Leaf layer cells: only those where some corner has variant >= the
 * shader's mask start (terrain.frag: smoothstep(0.55, ...)). Elsewhere the
 * layer's alpha is exactly 0 (variant is interpolated linearly), so skipping
 * those cells changes no pixel and saves shading them. */
#define UR_LEAF_MASK_MIN 0.55f

/* Per scene: which grid cells show leaves (ur_lod_cell_sums over them), so
 * each frame's leaf-layer list keeps only coarse cells containing one. */
static int leaf_cells(ur_renderer *r, const ur_scene_data *s, char *err)
{
    int w = s->width, h = s->height;
    size_t cells = ((size_t)w + 1) * ((size_t)h + 1);
    uint8_t *flag = malloc(cells);
    if (!flag) {
        ug_errf(err, "renderer: out of memory for the leaf layer");
        return -1;
    }
    for (int b = 0; b <= h; b++)
        for (int a = 0; a <= w; a++) {
            float mx = 0.0f;
            for (int k = 0; k < 4; k++) {
                int i = a + (k & 1) - 1, j = b + (k >> 1) - 1;
                i = i < 0 ? 0 : (i > w - 1 ? w - 1 : i);
                j = j < 0 ? 0 : (j > h - 1 ? h - 1 : j);
                float v = s->variant_map[(size_t)j * (size_t)w + (size_t)i];
                if (v > mx) mx = v;
            }
            flag[(size_t)b * ((size_t)w + 1) + (size_t)a] = mx >= UR_LEAF_MASK_MIN;
        }
    ur_lod_cell_sums(flag, w, h, r->leaf_sum);
    free(flag);
    return 0;
}

static int build_grid(ur_renderer *r, int w, int h, char *err)
{
    ur_gl *gl = &r->gl;
    size_t vw = (size_t)w + 2, vh = (size_t)h + 2;
    float *v = malloc(vw * vh * 2 * sizeof(float));
    size_t ni = ((size_t)w + 1) * ((size_t)h + 1) * 6;
    uint32_t *idx = malloc(ni * sizeof(uint32_t));
    uint32_t *lines = malloc((vw + vh) * sizeof(uint32_t));
    uint32_t *sum = malloc(vw * vh * sizeof(uint32_t));
    if (!v || !idx || !lines || !sum) {
        free(v);
        free(idx);
        free(lines);
        free(sum);
        ug_errf(err, "renderer: out of memory for the terrain grid");
        return -1;
    }
    free(r->lod_idx);
    free(r->lod_lines);
    free(r->leaf_sum);
    r->lod_idx = idx;
    r->lod_lines = lines;
    r->leaf_sum = sum;
    for (size_t b = 0; b < vh; b++)
        for (size_t a = 0; a < vw; a++) {
            v[(b * vw + a) * 2] = (float)a;
            v[(b * vw + a) * 2 + 1] = (float)b;
        }
    if (!r->grid_vao) {
        gl->GenVertexArrays(1, &r->grid_vao);
        gl->GenBuffers(1, &r->grid_vbo);
        gl->GenBuffers(1, &r->grid_ibo);
    }
    gl->BindVertexArray(r->grid_vao);
    gl->BindBuffer(GL_ARRAY_BUFFER, r->grid_vbo);
    gl->BufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(vw * vh * 2 * sizeof(float)), v, GL_STATIC_DRAW);
    gl->EnableVertexAttribArray(0);
    gl->VertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 8, (const void *)0);
    gl->BindBuffer(GL_ELEMENT_ARRAY_BUFFER, r->grid_ibo);
    /* the leaf layer: same vertices, its own index buffer (both per frame) */
    if (!r->leaf_vao) {
        gl->GenVertexArrays(1, &r->leaf_vao);
        gl->GenBuffers(1, &r->leaf_ibo);
    }
    gl->BindVertexArray(r->leaf_vao);
    gl->BindBuffer(GL_ARRAY_BUFFER, r->grid_vbo);
    gl->EnableVertexAttribArray(0);
    gl->VertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 8, (const void *)0);
    gl->BindBuffer(GL_ELEMENT_ARRAY_BUFFER, r->leaf_ibo);
    gl->BindVertexArray(0);
    free(v);
    r->grid_w = w;
    r->grid_h = h;
    return gl_check(r, "terrain grid", err);
}

int ur_renderer_set_scene(ur_renderer *r, const ur_scene_data *s, char *err)
{
    if (!r || !s) {
        ug_errf(err, "renderer: no scene");
        return -1;
    }
    if (s->width < 1 || s->height < 1 || s->width > UG_MAX_GRID || s->height > UG_MAX_GRID) {
        ug_errf(err, "renderer: grid %dx%d outside 1..%d", s->width, s->height, UG_MAX_GRID);
        return -1;
    }
    if (!s->height_map || !s->variant_map || !s->leaf_layer_map) {
        ug_errf(err, "renderer: scene grids missing");
        return -1;
    }
    if (!(s->extent[0] > 0.0f && s->extent[1] > 0.0f)) {
        ug_errf(err, "renderer: scene extent must be positive");
        return -1;
    }
    for (int k = 0; k < UG_KIND_COUNT; k++)
        if (s->foliage[k].count < 0 || s->foliage[k].count > UG_MAX_INSTANCES ||
            (s->foliage[k].count > 0 && !s->foliage[k].matrices)) {
            ug_errf(err, "renderer: %s instance count %d outside 0..%d", ur_model_name(k),
                    s->foliage[k].count, UG_MAX_INSTANCES);
            return -1;
        }
    if ((s->width != r->grid_w || s->height != r->grid_h) && build_grid(r, s->width, s->height, err)) return -1;
    float_texture(r, r->height_tex, s->width, s->height, s->height_map);
    float_texture(r, r->variant_tex, s->width, s->height, s->variant_map);
    float_texture(r, r->leaf_tex, s->width, s->height, s->leaf_layer_map);
    if (leaf_cells(r, s, err)) return -1;
    {
        size_t n = (size_t)s->width * (size_t)s->height;
        float *ao = malloc(n * sizeof *ao), *hc = malloc(n * sizeof *hc);
        if (!ao || !hc || ur_ao_ground(s, ao)) {
            free(ao);
            free(hc);
            ug_errf(err, "renderer: out of memory for the ambient occlusion");
            return -1;
        }
        float_texture(r, r->ao_tex, s->width, s->height, ao);
        free(ao);
        memcpy(hc, s->height_map, n * sizeof *hc);
        free(r->height_cpu);
        r->height_cpu = hc;
    }
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        kind_gpu *kg = &r->kinds[k];
        size_t n = (size_t)s->foliage[k].count;
        float *m = n ? malloc(n * 64) : NULL, *vis = n ? malloc(n * 64) : NULL;
        float *far = n && kg->lod_index_count ? malloc(n * 64) : NULL;
        if (n && (!m || !vis || (kg->lod_index_count && !far))) {
            free(m);
            free(vis);
            free(far);
            ug_errf(err, "renderer: out of memory for %zu instances", n);
            return -1;
        }
        if (n) memcpy(m, s->foliage[k].matrices, n * 64);
        free(kg->matrices);
        free(kg->visible);
        free(kg->visible_far);
        kg->matrices = m;
        kg->visible = vis;
        kg->visible_far = far;
        kg->instance_count = (int)n;
    }
    r->extent[0] = s->extent[0];
    r->extent[1] = s->extent[1];
    if (gl_check(r, "scene upload", err)) return -1;
    r->have_scene = 1;
    return 0;
}

/* ------------------------------------------------------------ draw */

static int ensure_targets(ur_renderer *r, int w, int h, char *err)
{
    if (r->fb_w == w && r->fb_h == h && r->rs_fbo) return 0;
    ur_gl *gl = &r->gl;
    free_targets(r);
    gl->GenFramebuffers(1, &r->rs_fbo);
    gl->GenRenderbuffers(1, &r->rs_color);
    gl->BindRenderbuffer(GL_RENDERBUFFER, r->rs_color);
    gl->RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
    gl->BindFramebuffer(GL_FRAMEBUFFER, r->rs_fbo);
    gl->FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, r->rs_color);
    if (r->samples > 1) {
        gl->GenFramebuffers(1, &r->ms_fbo);
        gl->GenRenderbuffers(1, &r->ms_color);
        gl->GenRenderbuffers(1, &r->ms_depth);
        gl->BindRenderbuffer(GL_RENDERBUFFER, r->ms_color);
        gl->RenderbufferStorageMultisample(GL_RENDERBUFFER, r->samples, GL_RGBA8, w, h);
        gl->BindRenderbuffer(GL_RENDERBUFFER, r->ms_depth);
        gl->RenderbufferStorageMultisample(GL_RENDERBUFFER, r->samples, GL_DEPTH_COMPONENT24, w, h);
        gl->BindFramebuffer(GL_FRAMEBUFFER, r->ms_fbo);
        gl->FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, r->ms_color);
        gl->FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, r->ms_depth);
    } else {
        gl->GenRenderbuffers(1, &r->rs_depth);
        gl->BindRenderbuffer(GL_RENDERBUFFER, r->rs_depth);
        gl->RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, w, h);
        gl->FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, r->rs_depth);
    }
    GLenum st = gl->CheckFramebufferStatus(GL_FRAMEBUFFER);
    gl->BindRenderbuffer(GL_RENDERBUFFER, 0);
    if (st != GL_FRAMEBUFFER_COMPLETE) {
        ug_errf(err, "renderer: framebuffer %dx%d (%d samples) incomplete: 0x%04x", w, h, r->samples, st);
        free_targets(r);
        return -1;
    }
    r->fb_w = w;
    r->fb_h = h;
    return gl_check(r, "framebuffer", err);
}

/* Pixels per unit of tangent at the image centre: the image height over
 * 2 tan(fov_y / 2). Both levels of detail measure on-screen sizes with it. */
static float focal_px(const ur_camera *cam, int height)
{
    return (float)height / (2.0f * tanf(cam->fov_y_deg * 0.5f * 3.14159265f / 180.0f));
}

/* Largest on-screen size, in pixels, of one terrain cell span (ur_lod.h).
 * A coarse cell never spans more than this at its nearest point. */
#define UR_LOD_MAX_PX 16.0f

/* This frame's ground and leaf-layer index lists (ur_lod.h): the tensor
 * grid of the lines kept along x and y for this camera and image height. */
static void terrain_lists(ur_renderer *r, const ur_camera *cam, int height)
{
    ur_gl *gl = &r->gl;
    int w = r->grid_w, h = r->grid_h;
    float focal = focal_px(cam, height);
    float max_px = UR_LOD_MAX_PX;
    uint32_t *xl = r->lod_lines, *yl = r->lod_lines + w + 2;
    int nx = ur_lod_lines(w, r->extent[0], cam->eye[0], focal, max_px, xl);
    int ny = ur_lod_lines(h, r->extent[1], cam->eye[1], focal, max_px, yl);
    size_t n = ur_lod_ground(xl, nx, yl, ny, w, r->lod_idx);
    gl->BindVertexArray(r->grid_vao);
    gl->BufferData(GL_ELEMENT_ARRAY_BUFFER, (GLsizeiptr)((n ? n : 1) * sizeof(uint32_t)), r->lod_idx, GL_STREAM_DRAW);
    r->index_count = (GLsizei)n;
    n = ur_lod_leaf(xl, nx, yl, ny, w, r->leaf_sum, r->lod_idx);
    gl->BindVertexArray(r->leaf_vao);
    gl->BufferData(GL_ELEMENT_ARRAY_BUFFER, (GLsizeiptr)((n ? n : 1) * sizeof(uint32_t)), r->lod_idx, GL_STREAM_DRAW);
    r->leaf_index_count = (GLsizei)n;
    gl->BindVertexArray(0);
}

static void bind_tex(ur_gl *gl, GLenum unit, GLuint tex)
{
    gl->ActiveTexture(GL_TEXTURE0 + unit);
    gl->BindTexture(GL_TEXTURE_2D, tex);
}

static void draw_terrain(ur_renderer *r, const float vp[16], int layer)
{
    ur_gl *gl = &r->gl;
    terrain_prog *p = &r->tp[layer];
    if (layer == 1 && r->leaf_index_count == 0) return;
    gl->UseProgram(p->prog);
    gl->UniformMatrix4fv(p->view_proj, 1, GL_FALSE, vp);
    gl->Uniform2i(p->grid, r->grid_w, r->grid_h);
    gl->Uniform2f(p->extent, r->extent[0], r->extent[1]);
    gl->Uniform1i(p->height, 0);
    gl->Uniform1i(p->variant, 1);
    gl->Uniform1i(p->moss, 2);
    gl->Uniform1i(p->soil, 3);
    gl->Uniform1i(p->rock, 4);
    gl->Uniform1i(p->leaf, 5);
    gl->Uniform1i(p->ao, 6);
    gl->Uniform1f(p->ao_on, r->ao_on ? 1.0f : 0.0f);
    bind_tex(gl, 6, r->ao_tex);
    bind_tex(gl, 0, layer ? r->leaf_tex : r->height_tex);
    bind_tex(gl, 1, r->variant_tex);
    bind_tex(gl, 2, r->tex[TEX_MOSS]);
    bind_tex(gl, 3, r->tex[TEX_SOIL]);
    bind_tex(gl, 4, r->tex[TEX_ROCK]);
    bind_tex(gl, 5, r->tex[TEX_LEAF_BUSH]);
    gl->BindVertexArray(layer ? r->leaf_vao : r->grid_vao);
    gl->DrawElements(GL_TRIANGLES, layer ? r->leaf_index_count : r->index_count, GL_UNSIGNED_INT, (const void *)0);
}

/* Frustum culling on the CPU: copy the matrices of instances whose bounding
 * sphere touches the view frustum (planes from the view-projection matrix,
 * Gribb & Hartmann) into kg->visible, in their original order. Only what
 * cannot be seen is dropped, so the picture is unchanged. */
static int cull(kind_gpu *kg, const float m[16], const float eye[3], float lod_k, int *n_far)
{
    float pl[6][4];
    for (int i = 0; i < 4; i++) {
        float row3 = m[i * 4 + 3];
        pl[0][i] = row3 + m[i * 4 + 0];
        pl[1][i] = row3 - m[i * 4 + 0];
        pl[2][i] = row3 + m[i * 4 + 1];
        pl[3][i] = row3 - m[i * 4 + 1];
        pl[4][i] = row3 + m[i * 4 + 2];
        pl[5][i] = row3 - m[i * 4 + 2];
    }
    for (int p = 0; p < 6; p++) {
        float l = sqrtf(pl[p][0] * pl[p][0] + pl[p][1] * pl[p][1] + pl[p][2] * pl[p][2]);
        if (l > 0.0f)
            for (int i = 0; i < 4; i++) pl[p][i] /= l;
    }
    int n = 0, nf = 0;
    for (int k = 0; k < kg->instance_count; k++) {
        const float *a = kg->matrices + (size_t)k * 16;
        float c[3];
        for (int i = 0; i < 3; i++)
            c[i] = a[0 * 4 + i] * kg->center[0] + a[1 * 4 + i] * kg->center[1] + a[2 * 4 + i] * kg->center[2] +
                   a[3 * 4 + i];
        float s2 = 0.0f;
        for (int col = 0; col < 3; col++) {
            float l2 = a[col * 4] * a[col * 4] + a[col * 4 + 1] * a[col * 4 + 1] + a[col * 4 + 2] * a[col * 4 + 2];
            if (l2 > s2) s2 = l2;
        }
        float rad = kg->radius * sqrtf(s2);
        int in = 1;
        for (int p = 0; p < 6 && in; p++)
            if (pl[p][0] * c[0] + pl[p][1] * c[1] + pl[p][2] * c[2] + pl[p][3] < -rad) in = 0;
        if (!in) continue;
        if (lod_k > 0.0f) {
            float dx = a[12] - eye[0], dy = a[13] - eye[1], dz = a[14] - eye[2];
            float detail = lod_k * sqrtf(s2);   /* on-screen px of the detail at 1 m */
            if (detail * detail < dx * dx + dy * dy + dz * dz) {
                memcpy(kg->visible_far + (size_t)nf++ * 16, a, 64);
                continue;
            }
        }
        memcpy(kg->visible + (size_t)n++ * 16, a, 64);
    }
    *n_far = nf;
    return n;
}

static void instance_offset(ur_gl *gl, size_t first)
{
    for (GLuint c = 0; c < 4; c++)
        gl->VertexAttribPointer(3 + c, 4, GL_FLOAT, GL_FALSE, 64, (const void *)(first * 64 + c * 16));
}

static void draw_kind(ur_renderer *r, const float vp[16], int kind, const ur_camera *cam, float focal)
{
    const material *mat = materials;
    kind_gpu *kg = &r->kinds[kind];
    if (kg->instance_count <= 0) return;
    float lod_k = kg->lod_index_count > 0 ? kg->lod_detail * focal / UR_FOLIAGE_LOD_PX : 0.0f;
    int far = 0;
    int visible = cull(kg, vp, cam->eye, lod_k, &far);
    if (visible + far == 0) return;
    ur_gl *gl = &r->gl;
    /* one upload: the near instances, then the far ones */
    if (far) memcpy(kg->visible + (size_t)visible * 16, kg->visible_far, (size_t)far * 64);
    gl->BindBuffer(GL_ARRAY_BUFFER, kg->inst_vbo);
    gl->BufferData(GL_ARRAY_BUFFER, (GLsizeiptr)((size_t)(visible + far) * 64), kg->visible, GL_STREAM_DRAW);
    int v = mat[kind].variant;
    if (v == FP_ALPHA_TEST && r->samples > 1) v = FP_ALPHA_TO_COVERAGE;
    foliage_prog *p = &r->fp[v];
    gl->UseProgram(p->prog);
    gl->UniformMatrix4fv(p->view_proj, 1, GL_FALSE, vp);
    gl->Uniform1f(p->uv_world, mat[kind].uv_world);
    gl->Uniform1i(p->albedo, 0);
    gl->Uniform4f(p->color, mat[kind].color[0], mat[kind].color[1], mat[kind].color[2], mat[kind].color[3]);
    gl->Uniform4f(p->color2, mat[kind].color2[0], mat[kind].color2[1], mat[kind].color2[2], mat[kind].color2[3]);
    gl->Uniform1i(p->ao, 1);
    gl->Uniform1f(p->ao_on, r->ao_on ? 1.0f : 0.0f);
    gl->Uniform3f(p->ao_kind, mat[kind].ao[0], mat[kind].ao[1], mat[kind].ao[2]);
    gl->Uniform2i(p->grid, r->grid_w, r->grid_h);
    gl->Uniform2f(p->extent, r->extent[0], r->extent[1]);
    bind_tex(gl, 1, r->ao_tex);
    bind_tex(gl, 0, r->tex[mat[kind].tex]);
    gl->BindVertexArray(kg->vao);
    if (visible) gl->DrawElementsInstanced(GL_TRIANGLES, kg->index_count, GL_UNSIGNED_INT, (const void *)0, visible);
    if (far) {
        /* GLES 3.0 has no base instance: point the instance attributes past the near ones */
        instance_offset(gl, (size_t)visible);
        gl->DrawElementsInstanced(GL_TRIANGLES, kg->lod_index_count, GL_UNSIGNED_INT, (const void *)0, far);
        instance_offset(gl, 0);
    }
    gl->BindBuffer(GL_ARRAY_BUFFER, 0);
}

void ur_renderer_set_ao(ur_renderer *r, int on)
{
    if (r) r->ao_on = on != 0;
}

void ur_renderer_camera(const ur_renderer *r, const ur_camera *in, ur_camera *out)
{
    if (!in || !out) return;
    if (out != in) *out = *in;
    if (r && r->have_scene && out->fit)
        ur_camera_fit_ground(out, r->height_cpu, r->grid_w, r->grid_h, r->extent);
}

static int draw_frame(ur_renderer *r, const ur_camera *cam_in, int width, int height, char *err)
{
    ur_camera fitted;
    const ur_camera *cam = cam_in;
    if (r && cam_in && r->have_scene && cam_in->fit) {
        ur_renderer_camera(r, cam_in, &fitted);
        cam = &fitted;
    }
    if (!r || !cam) {
        ug_errf(err, "renderer: no renderer or camera");
        return -1;
    }
    if (!r->have_scene) {
        ug_errf(err, "renderer: no scene uploaded");
        return -1;
    }
    int maxs = r->max_rb > 0 && r->max_rb < UR_MAX_SIDE ? r->max_rb : UR_MAX_SIDE;
    if (width < 1 || height < 1 || width > maxs || height > maxs) {
        ug_errf(err, "renderer: size %dx%d outside 1..%d", width, height, maxs);
        return -1;
    }
    if (!ur_camera_valid(cam)) {
        ug_errf(err, "renderer: invalid camera");
        return -1;
    }
    if (ensure_targets(r, width, height, err)) return -1;
    ur_gl *gl = &r->gl;
    float vp[16];
    ur_camera_view_proj(cam, (float)width / (float)height, vp);
    int ms = r->samples > 1;
    gl->BindFramebuffer(GL_FRAMEBUFFER, ms ? r->ms_fbo : r->rs_fbo);
    gl->Viewport(0, 0, width, height);
    gl->Disable(GL_BLEND);
    gl->Disable(GL_SCISSOR_TEST);
    gl->Disable(GL_STENCIL_TEST);
    gl->ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    gl->DepthMask(GL_TRUE);
    gl->ClearColor(UC_SKY_R8 / 255.0f, UC_SKY_G8 / 255.0f, UC_SKY_B8 / 255.0f, 1.0f);
    gl->ClearDepthf(1.0f);
    gl->Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    gl->Enable(GL_DEPTH_TEST);
    gl->DepthFunc(GL_LESS);
    gl->FrontFace(GL_CCW);
    gl->CullFace(GL_BACK);
    gl->Disable(GL_SAMPLE_ALPHA_TO_COVERAGE);

    terrain_lists(r, cam, height);
    /* opaque, back faces culled: trees and saplings (closed meshes, wound
     * counter-clockwise seen from outside), then the ground */
    gl->Enable(GL_CULL_FACE);
    float focal = focal_px(cam, height);
    draw_kind(r, vp, UG_TREE, cam, focal);
    draw_kind(r, vp, UG_SAPLING, cam, focal);
    draw_terrain(r, vp, 0);
    gl->Disable(GL_CULL_FACE);
    /* alpha-masked: leaf layer, bushes, shrubs */
    /* the alpha written by these draws is coverage, not opacity: keep the
     * frame's alpha at the cleared 1 */
    gl->ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_FALSE);
    if (ms) gl->Enable(GL_SAMPLE_ALPHA_TO_COVERAGE);
    draw_terrain(r, vp, 1);
    draw_kind(r, vp, UG_BUSH, cam, focal);
    draw_kind(r, vp, UG_SHRUB, cam, focal);
    gl->Disable(GL_SAMPLE_ALPHA_TO_COVERAGE);
    gl->ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    gl->BindVertexArray(0);
    gl->UseProgram(0);

    if (ms) {
        gl->BindFramebuffer(GL_READ_FRAMEBUFFER, r->ms_fbo);
        gl->BindFramebuffer(GL_DRAW_FRAMEBUFFER, r->rs_fbo);
        gl->BlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    }
    return gl_check(r, "draw", err);
}

int ur_renderer_draw(ur_renderer *r, const ur_camera *cam, int width, int height, unsigned fbo, char *err)
{
    if (draw_frame(r, cam, width, height, err)) return -1;
    ur_gl *gl = &r->gl;
    gl->BindFramebuffer(GL_READ_FRAMEBUFFER, r->rs_fbo);
    gl->BindFramebuffer(GL_DRAW_FRAMEBUFFER, (GLuint)fbo);
    gl->BlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    gl->BindFramebuffer(GL_FRAMEBUFFER, (GLuint)fbo);
    return gl_check(r, "present", err);
}

int ur_renderer_draw_rgba(ur_renderer *r, const ur_camera *cam, int width, int height, uint8_t *rgba, char *err)
{
    if (!rgba) {
        ug_errf(err, "renderer: no output buffer");
        return -1;
    }
    if (draw_frame(r, cam, width, height, err)) return -1;
    ur_gl *gl = &r->gl;
    gl->BindFramebuffer(GL_FRAMEBUFFER, r->rs_fbo);
    gl->PixelStorei(GL_PACK_ALIGNMENT, 4);
    gl->ReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
    gl->BindFramebuffer(GL_FRAMEBUFFER, 0);
    if (gl_check(r, "read back", err)) return -1;
    ur_flip_rows_rgba(rgba, width, height);   /* GL rows are bottom first */
    return 0;
}

void ur_flip_rows_rgba(uint8_t *rgba, int width, int height)
{
    size_t stride = (size_t)width * 4;
    for (int y = 0; y < height / 2; y++) {
        uint8_t *a = rgba + (size_t)y * stride, *b = rgba + (size_t)(height - 1 - y) * stride;
        for (size_t i = 0; i < stride; i++) {
            uint8_t t = a[i];
            a[i] = b[i];
            b[i] = t;
        }
    }
}

/* ------------------------------------------------------------ asset sets */

/* The per-kind draw state a set replaces (the fields of kind_gpu that
 * describe its model; the instance buffer and culling scratch stay). */
typedef struct kind_mesh {
    GLuint vao, vbo, ibo;        /* vao 0: the slot is built-in */
    int vertex_count, index_count, lod_index_count;
    float lod_detail, center[3], radius;
} kind_mesh;

/* One uploaded set: GL objects for the slots its pack names (0 elsewhere:
 * those draw with the built-in objects, which are never duplicated). */
typedef struct gpu_set {
    char id[65];
    double used_at;              /* monotonic seconds of its last ur_renderer_use_assets */
    GLuint tex[TEX_WHITE];
    kind_mesh mesh[UG_KIND_COUNT];
    size_t bytes;                /* texture levels + vertex and index buffers */
    struct gpu_set *next;
} gpu_set;

static void save_kind(const kind_gpu *kg, kind_mesh *m)
{
    m->vao = kg->vao;
    m->vbo = kg->mesh_vbo;
    m->ibo = kg->mesh_ibo;
    m->vertex_count = kg->vertex_count;
    m->index_count = kg->index_count;
    m->lod_index_count = kg->lod_index_count;
    m->lod_detail = kg->lod_detail;
    memcpy(m->center, kg->center, sizeof m->center);
    m->radius = kg->radius;
}

static void load_kind(kind_gpu *kg, const kind_mesh *m)
{
    kg->vao = m->vao;
    kg->mesh_vbo = m->vbo;
    kg->mesh_ibo = m->ibo;
    kg->vertex_count = m->vertex_count;
    kg->index_count = m->index_count;
    kg->lod_index_count = m->lod_index_count;
    kg->lod_detail = m->lod_detail;
    memcpy(kg->center, m->center, sizeof m->center);
    kg->radius = m->radius;
}

static int assets_init(ur_renderer *r, const ur_desc *desc, char *err)
{
    r->builtin_mesh = calloc(UG_KIND_COUNT, sizeof *r->builtin_mesh);
    if (!r->builtin_mesh) {
        ug_errf(err, "renderer: out of memory");
        return -1;
    }
    memcpy(r->builtin_tex, r->tex, sizeof r->builtin_tex);
    for (int k = 0; k < UG_KIND_COUNT; k++) save_kind(&r->kinds[k], &r->builtin_mesh[k]);
    r->max_sets = desc->max_asset_sets > 0 ? desc->max_asset_sets : UR_DEFAULT_ASSET_SETS;
    r->max_set_bytes = desc->max_asset_bytes > 0 ? desc->max_asset_bytes : UR_DEFAULT_ASSET_BYTES;
    return 0;
}

static double mono_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* Draw with set g from now on (NULL: the built-in assets). */
static void apply_set(ur_renderer *r, const gpu_set *g)
{
    for (int i = 0; i < TEX_WHITE; i++) r->tex[i] = g && g->tex[i] ? g->tex[i] : r->builtin_tex[i];
    for (int k = 0; k < UG_KIND_COUNT; k++)
        load_kind(&r->kinds[k], g && g->mesh[k].vao ? &g->mesh[k] : &r->builtin_mesh[k]);
    r->set_stats.active = g != NULL;
}

static void delete_set(ur_renderer *r, gpu_set *g)
{
    ur_gl *gl = &r->gl;
    for (int i = 0; i < TEX_WHITE; i++)
        if (g->tex[i]) gl->DeleteTextures(1, &g->tex[i]);
    for (int k = 0; k < UG_KIND_COUNT; k++)
        if (g->mesh[k].vao) {
            gl->DeleteVertexArrays(1, &g->mesh[k].vao);
            gl->DeleteBuffers(1, &g->mesh[k].vbo);
            gl->DeleteBuffers(1, &g->mesh[k].ibo);
        }
    r->set_stats.sets--;
    r->set_stats.bytes -= g->bytes;
    free(g);
}

static gpu_set *upload_set(ur_renderer *r, const ur_assetset *set, char *err)
{
    gpu_set *g = calloc(1, sizeof *g);
    if (!g) {
        ug_errf(err, "renderer: out of memory");
        return NULL;
    }
    snprintf(g->id, sizeof g->id, "%s", ur_assetset_id(set));
    ur_gl *gl = &r->gl;
    for (int i = 0; i < TEX_WHITE; i++) {
        const ur_mips *m = ur_assetset_mips(set, ur_pack_texture_index(tex_names[i]));
        if (!m) continue;
        gl->GenTextures(1, &g->tex[i]);
        upload_mips(r, g->tex[i], m);
        g->bytes += m->bytes;
    }
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        const ur_mesh *m = ur_assetset_mesh(set, ur_pack_model_index(ur_model_name(k)));
        if (!m) continue;
        kind_mesh *km = &g->mesh[k];
        mesh_vao(r, m, r->kinds[k].inst_vbo, &km->vao, &km->vbo, &km->ibo);
        km->vertex_count = m->vertex_count;
        km->index_count = m->index_count;
        /* a user's sapling has no stem-first layout: no far level of detail */
        km->lod_index_count = 0;
        km->lod_detail = 0.0f;
        bounding_sphere(m, km->center, &km->radius);
        g->bytes += (size_t)m->vertex_count * 32 + (size_t)m->index_count * 4;
    }
    r->set_stats.sets++;
    r->set_stats.bytes += g->bytes;
    r->set_stats.uploads++;
    if (gl_check(r, "asset set upload", err)) {
        delete_set(r, g);
        return NULL;
    }
    return g;
}

int ur_renderer_use_assets(ur_renderer *r, const ur_assetset *set, char *err)
{
    if (!r) {
        ug_errf(err, "renderer: no renderer");
        return -1;
    }
    if (!set || ur_pack_is_empty(ur_assetset_pack(set))) {
        apply_set(r, NULL);
        return 0;
    }
    const char *id = ur_assetset_id(set);
    gpu_set **at = &r->sets;
    while (*at && strcmp((*at)->id, id)) at = &(*at)->next;
    gpu_set *g = *at;
    if (g) {
        *at = g->next;   /* unlink; goes back to the front */
        r->set_stats.reuses++;
    } else {
        g = upload_set(r, set, err);
        if (!g) {
            apply_set(r, NULL);
            return -1;
        }
    }
    g->next = r->sets;
    r->sets = g;
    g->used_at = mono_seconds();
    /* bounds: the least recently used sets go first; the one in use stays
     * even when it alone is over the byte budget */
    for (;;) {
        int n = 0;
        gpu_set **last = NULL;
        for (gpu_set **p = &r->sets; *p; p = &(*p)->next) {
            n++;
            if ((*p)->next == NULL && *p != g) last = p;
        }
        if (!last || (n <= r->max_sets && r->set_stats.bytes <= r->max_set_bytes)) break;
        gpu_set *victim = *last;
        *last = NULL;
        delete_set(r, victim);
        r->set_stats.evictions++;
    }
    apply_set(r, g);
    return 0;
}

int ur_renderer_trim_assets(ur_renderer *r, double max_idle_s)
{
    if (!r || !r->builtin_mesh) return 0;
    double now = mono_seconds();
    int n = 0;
    for (gpu_set **p = &r->sets; *p;) {
        gpu_set *g = *p;
        if (now - g->used_at <= max_idle_s) {
            p = &g->next;
            continue;
        }
        if (g == r->sets && r->set_stats.active) apply_set(r, NULL);   /* the head is the one in use */
        *p = g->next;
        delete_set(r, g);
        r->set_stats.evictions++;
        n++;
    }
    return n;
}

void ur_renderer_get_asset_stats(const ur_renderer *r, ur_renderer_asset_stats *out)
{
    memset(out, 0, sizeof *out);
    if (r) *out = r->set_stats;
}

static void assets_free(ur_renderer *r)
{
    if (!r->builtin_mesh) return;
    apply_set(r, NULL);
    while (r->sets) {
        gpu_set *g = r->sets;
        r->sets = g->next;
        if (r->gl.DeleteTextures) delete_set(r, g);
        else free(g);
    }
    free(r->builtin_mesh);
    r->builtin_mesh = NULL;
}

/* ------------------------------------------------------------ for ur_bake.c (ur_renderer_priv.h) */

ur_gl *ur_renderer_gl(ur_renderer *r) { return &r->gl; }

const ur_assets *ur_renderer_assets(const ur_renderer *r) { return r->assets; }

struct ur_bake **ur_renderer_bake_slot(ur_renderer *r) { return &r->bake; }

GLuint ur_renderer_terrain_program(ur_renderer *r, const char *frag_defines, char *err)
{
    return link(r, r->assets, "shaders/terrain.vert", "shaders/terrain.frag", frag_defines, err);
}

int ur_renderer_ground(const ur_renderer *r, ur_renderer_ground_view *g)
{
    memset(g, 0, sizeof *g);
    if (!r->have_scene) return -1;
    g->grid_w = r->grid_w;
    g->grid_h = r->grid_h;
    g->extent[0] = r->extent[0];
    g->extent[1] = r->extent[1];
    g->height_tex = r->height_tex;
    g->variant_tex = r->variant_tex;
    /* the textures in use: ur_renderer_glb puts the GLB's asset pack (or
     * the built-in assets) in use first, so the bake and the writer's
     * models and textures come from the same assets (ur_bake.h) */
    g->moss = r->tex[TEX_MOSS];
    g->soil = r->tex[TEX_SOIL];
    g->rock = r->tex[TEX_ROCK];
    g->grid_vbo = r->grid_vbo;
    g->max_rb = r->max_rb;
    return 0;
}

/* ------------------------------------------------------------ for ur_world.c (ur_rhooks.h) */

ur_gl *ur_rhook_gl(ur_renderer *r) { return &r->gl; }

int ur_rhook_samples(const ur_renderer *r) { return r->samples; }

GLuint ur_rhook_program(ur_renderer *r, const char *vs_path, const char *vs_defines, const char *fs_path,
                        const char *fs_defines, char *err)
{
    GLuint vs = compile(r, GL_VERTEX_SHADER, r->assets, vs_path, vs_defines, err);
    if (!vs) return 0;
    GLuint fs = compile(r, GL_FRAGMENT_SHADER, r->assets, fs_path, fs_defines, err);
    if (!fs) {
        r->gl.DeleteShader(vs);
        return 0;
    }
    GLuint p = r->gl.CreateProgram();
    r->gl.AttachShader(p, vs);
    r->gl.AttachShader(p, fs);
    r->gl.LinkProgram(p);
    r->gl.DeleteShader(vs);
    r->gl.DeleteShader(fs);
    GLint ok = 0;
    r->gl.GetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[200];
        log[0] = 0;
        r->gl.GetProgramInfoLog(p, sizeof log, NULL, log);
        ug_errf(err, "renderer: link %.30s + %.30s: %.160s", vs_path, fs_path, log);
        r->gl.DeleteProgram(p);
        return 0;
    }
    return p;
}

GLuint ur_rhook_texture(const ur_renderer *r, const char *name)
{
    for (int i = 0; i < TEX_WHITE; i++)
        if (!strcmp(name, tex_names[i])) return r->tex[i];
    return !strcmp(name, "white") ? r->tex[TEX_WHITE] : 0;
}

int ur_rhook_frame_begin(ur_renderer *r, int width, int height, char *err)
{
    int maxs = r->max_rb > 0 && r->max_rb < UR_MAX_SIDE ? r->max_rb : UR_MAX_SIDE;
    if (width < 1 || height < 1 || width > maxs || height > maxs) {
        ug_errf(err, "renderer: size %dx%d outside 1..%d", width, height, maxs);
        return -1;
    }
    if (ensure_targets(r, width, height, err)) return -1;
    ur_gl *gl = &r->gl;
    gl->BindFramebuffer(GL_FRAMEBUFFER, r->samples > 1 ? r->ms_fbo : r->rs_fbo);
    gl->Viewport(0, 0, width, height);
    gl->Disable(GL_BLEND);
    gl->Disable(GL_SCISSOR_TEST);
    gl->Disable(GL_STENCIL_TEST);
    gl->ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    gl->DepthMask(GL_TRUE);
    gl->ClearColor(UC_SKY_R8 / 255.0f, UC_SKY_G8 / 255.0f, UC_SKY_B8 / 255.0f, 1.0f);
    gl->ClearDepthf(1.0f);
    gl->Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    gl->Enable(GL_DEPTH_TEST);
    gl->DepthFunc(GL_LESS);
    gl->FrontFace(GL_CCW);
    gl->CullFace(GL_BACK);
    gl->Disable(GL_SAMPLE_ALPHA_TO_COVERAGE);
    return 0;
}

int ur_rhook_frame_end(ur_renderer *r, int width, int height, unsigned fbo, uint8_t *rgba, char *err)
{
    ur_gl *gl = &r->gl;
    gl->BindVertexArray(0);
    gl->UseProgram(0);
    if (r->samples > 1) {
        gl->BindFramebuffer(GL_READ_FRAMEBUFFER, r->ms_fbo);
        gl->BindFramebuffer(GL_DRAW_FRAMEBUFFER, r->rs_fbo);
        gl->BlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    }
    if (gl_check(r, "draw", err)) return -1;
    if (rgba) {
        gl->BindFramebuffer(GL_FRAMEBUFFER, r->rs_fbo);
        gl->PixelStorei(GL_PACK_ALIGNMENT, 4);
        gl->ReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
        gl->BindFramebuffer(GL_FRAMEBUFFER, 0);
        if (gl_check(r, "read back", err)) return -1;
        ur_flip_rows_rgba(rgba, width, height);
        return 0;
    }
    gl->BindFramebuffer(GL_READ_FRAMEBUFFER, r->rs_fbo);
    gl->BindFramebuffer(GL_DRAW_FRAMEBUFFER, (GLuint)fbo);
    gl->BlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    gl->BindFramebuffer(GL_FRAMEBUFFER, (GLuint)fbo);
    return gl_check(r, "present", err);
}

void ur_rhook_draw_instances(ur_renderer *r, const float vp[16], int kind, const float eye[3], float focal,
                             const float *matrices, int count, float *vis, float *far)
{
    if (kind < 0 || kind >= UG_KIND_COUNT || count <= 0) return;
    /* draw_kind over the caller's matrices: the scene's own are put back after */
    kind_gpu *kg = &r->kinds[kind];
    float *m0 = kg->matrices, *v0 = kg->visible, *f0 = kg->visible_far;
    int n0 = kg->instance_count;
    kg->matrices = (float *)matrices;
    kg->visible = vis;
    kg->visible_far = far;
    kg->instance_count = count;
    ur_camera cam;
    memset(&cam, 0, sizeof cam);
    memcpy(cam.eye, eye, sizeof cam.eye);
    /* world tiles have no ambient-occlusion grid (the scene's is not theirs):
     * their foliage is drawn with it off, as on the page (world.js) */
    int ao_on = r->ao_on;
    r->ao_on = 0;
    draw_kind(r, vp, kind, &cam, focal);
    r->ao_on = ao_on;
    kg->matrices = m0;
    kg->visible = v0;
    kg->visible_far = f0;
    kg->instance_count = n0;
}
