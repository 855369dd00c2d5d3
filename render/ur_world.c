/*
 * ur_world.c - world tiles on the GPU and their frame (ur_world.h,
 * docs/rendering.md "Worlds").
 *
 * Each tile owns its three R32F grids, two index buffers (ground, leaf
 * layer) rebuilt per frame from its LOD lines, and a CPU copy of its
 * instance matrices (for culling). Tiles of one grid size share one vertex
 * buffer of (n+3)^2 grid indices. The frame is the scene's (ur_renderer.c,
 * through ur_rhooks.h): clear to the sky; with back faces culled, every
 * tile's trees, saplings and ground; then with alpha to coverage every
 * tile's leaf layer, bushes and shrubs. Tiles are drawn near to far.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "uc_constants.h"   /* shader variants (assets/constants.json) */
#include "ur_gl.h"
#include "ur_lod.h"
#include "ur_rhooks.h"
#include "ur_world.h"

/* Leaf-layer cells drawn: those with a corner variant >= this (as
 * UR_LEAF_MASK_MIN in ur_renderer.c: terrain.frag's mask starts there). */
#define UR_WORLD_LEAF_MASK_MIN 0.42f
/* Largest on-screen size of a terrain cell span, pixels (UR_LOD_MAX_PX). */
#define UR_WORLD_LOD_MAX_PX 16.0f

typedef struct wprog {
    GLuint prog;
    GLint view_proj, height, variant, grid, moss, soil, rock, leaf, spacing, skirt, origin;
} wprog;

typedef struct wtile {
    int used;
    ur_tile_id id;
    int64_t origin_tile[2];
    double tile_size;
    float size, spacing, skirt;
    int n;                       /* cells per side: (n + 1)^2 samples */
    GLuint tex[3];               /* height, variant, leaf layer */
    GLuint vao[2], ibo[2];       /* ground, leaf layer */
    GLsizei count[2];            /* indices of this frame */
    uint32_t *leaf_sum;          /* ur_lod_cell_sums over the (n + 2)^2 cells */
    float *inst[UG_KIND_COUNT];
    int ninst[UG_KIND_COUNT];
    size_t bytes;
} wtile;

typedef struct wmesh {
    int n;
    GLuint vbo;
} wmesh;

#define MAX_MESHES 4

struct ur_world {
    ur_renderer *r;
    ur_gl *gl;
    wprog tp[2];                 /* ground, leaf layer */
    GLuint tex_moss, tex_soil, tex_rock, tex_leaf;
    wtile *tiles;
    int cap, count;
    wmesh meshes[MAX_MESHES];
    uint32_t *idx, *lines;       /* scratch for the largest n */
    size_t idx_cap, lines_cap;
    float *vis, *far;            /* instance scratch */
    size_t inst_cap;
    size_t bytes;
    int no_skirts;               /* ur_world_set_skirts(w, 0) */
    float detail;                /* ur_world_set_detail: small foliage within, metres (0 = everywhere) */
};

/* ------------------------------------------------------------ camera */

int ur_world_camera_valid(const ur_world_camera *c)
{
    if (!c) return 0;
    double f[3];
    for (int i = 0; i < 3; i++) {
        if (!isfinite(c->eye[i]) || !isfinite(c->target[i])) return 0;
        f[i] = c->target[i] - c->eye[i];
    }
    double len2 = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
    if (!(len2 > 1e-12)) return 0;
    if (!(f[0] * f[0] + f[1] * f[1] > 1e-12 * len2)) return 0;   /* vertical: parallel to up +z */
    if (!(c->fov_y_deg > 0.0f && c->fov_y_deg < 180.0f)) return 0;
    if (!(c->near_z > 0.0f && c->far_z > c->near_z)) return 0;
    return 1;
}

void ur_world_view_proj(const ur_world_camera *c, float aspect, float m[16])
{
    /* lookAt(0, target - eye, +z) then perspective, as ur_camera_view_proj
     * with the eye at the origin (so the translation column is 0) */
    double f[3] = {c->target[0] - c->eye[0], c->target[1] - c->eye[1], c->target[2] - c->eye[2]};
    double l = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    for (int i = 0; i < 3; i++) f[i] /= l;
    double s[3] = {f[1], -f[0], 0.0};   /* f x (0, 0, 1) */
    double ls = sqrt(s[0] * s[0] + s[1] * s[1]);
    s[0] /= ls;
    s[1] /= ls;
    double u[3] = {s[1] * f[2] - s[2] * f[1], s[2] * f[0] - s[0] * f[2], s[0] * f[1] - s[1] * f[0]};
    double v[16] = {s[0], u[0], -f[0], 0, s[1], u[1], -f[1], 0, s[2], u[2], -f[2], 0, 0, 0, 0, 1};
    double ft = 1.0 / tan((double)c->fov_y_deg * 3.14159265358979323846 / 360.0);
    double nf = 1.0 / ((double)c->near_z - (double)c->far_z);
    double p[16] = {ft / aspect, 0, 0, 0, 0, ft, 0, 0, 0, 0, ((double)c->far_z + (double)c->near_z) * nf, -1.0,
                    0, 0, 2.0 * (double)c->far_z * (double)c->near_z * nf, 0};
    for (int col = 0; col < 4; col++)
        for (int row = 0; row < 4; row++) {
            double acc = 0.0;
            for (int k = 0; k < 4; k++) acc += p[k * 4 + row] * v[col * 4 + k];
            m[col * 4 + row] = (float)acc;
        }
}

/* m * translate(t), column-major, in double. */
static void translated(const float m[16], const double t[3], float out[16])
{
    for (int i = 0; i < 12; i++) out[i] = m[i];
    for (int row = 0; row < 4; row++)
        out[12 + row] = (float)((double)m[row] * t[0] + (double)m[4 + row] * t[1] + (double)m[8 + row] * t[2] +
                                (double)m[12 + row]);
}

/* ------------------------------------------------------------ life */

static GLuint world_program(ur_renderer *r, int leaf, char *err)
{
    int ms = ur_rhook_samples(r) > 1;
    const char *fs = !leaf ? UC_DEFINES_TERRAIN_FRAG_GROUND
                     : ms  ? UC_DEFINES_TERRAIN_FRAG_LEAF_LAYER_MULTISAMPLED
                           : UC_DEFINES_TERRAIN_FRAG_LEAF_LAYER;
    return ur_rhook_program(r, "shaders/terrain.vert", UC_DEFINES_TERRAIN_VERT_WORLD, "shaders/terrain.frag", fs, err);
}

ur_world *ur_world_create(ur_renderer *r, char *err)
{
    if (!r) {
        ug_errf(err, "world: no renderer");
        return NULL;
    }
    ur_world *w = calloc(1, sizeof *w);
    if (!w) {
        ug_errf(err, "world: out of memory");
        return NULL;
    }
    w->r = r;
    w->gl = ur_rhook_gl(r);
    for (int l = 0; l < 2; l++) {
        wprog *p = &w->tp[l];
        p->prog = world_program(r, l, err);
        if (!p->prog) {
            ur_world_destroy(w);
            return NULL;
        }
#define U(f, n) p->f = w->gl->GetUniformLocation(p->prog, n)
        U(view_proj, "u_view_proj"); U(height, "u_height"); U(variant, "u_variant"); U(grid, "u_grid");
        U(moss, "u_moss"); U(soil, "u_soil"); U(rock, "u_rock"); U(leaf, "u_leaf"); U(spacing, "u_spacing");
        U(skirt, "u_skirt"); U(origin, "u_origin");
#undef U
    }
    w->tex_moss = ur_rhook_texture(r, "moss");
    w->tex_soil = ur_rhook_texture(r, "soil");
    w->tex_rock = ur_rhook_texture(r, "rock");
    w->tex_leaf = ur_rhook_texture(r, "leaf_bush");
    return w;
}

static void tile_free(ur_world *w, wtile *t)
{
    ur_gl *gl = w->gl;
    if (t->tex[0]) gl->DeleteTextures(3, t->tex);
    if (t->vao[0]) gl->DeleteVertexArrays(2, t->vao);
    if (t->ibo[0]) gl->DeleteBuffers(2, t->ibo);
    free(t->leaf_sum);
    for (int k = 0; k < UG_KIND_COUNT; k++) free(t->inst[k]);
    w->bytes -= t->bytes;
    memset(t, 0, sizeof *t);
}

void ur_world_destroy(ur_world *w)
{
    if (!w) return;
    for (int i = 0; i < w->cap; i++)
        if (w->tiles[i].used) tile_free(w, &w->tiles[i]);
    for (int l = 0; l < 2; l++)
        if (w->tp[l].prog) w->gl->DeleteProgram(w->tp[l].prog);
    for (int m = 0; m < MAX_MESHES; m++)
        if (w->meshes[m].vbo) w->gl->DeleteBuffers(1, &w->meshes[m].vbo);
    free(w->tiles);
    free(w->idx);
    free(w->lines);
    free(w->vis);
    free(w->far);
    free(w);
}

int ur_world_count(const ur_world *w) { return w ? w->count : 0; }
void ur_world_set_detail(ur_world *w, float metres)
{
    if (w) w->detail = metres > 0.0f ? metres : 0.0f;
}

void ur_world_set_skirts(ur_world *w, int on)
{
    if (w) w->no_skirts = !on;
}
size_t ur_world_bytes(const ur_world *w) { return w ? w->bytes : 0; }

void ur_world_tile_from_ug(ur_world_tile *t, const ug_tile *g)
{
    memset(t, 0, sizeof *t);
    t->id.level = g->level;
    t->id.tx = g->tx;
    t->id.ty = g->ty;
    t->origin_tile[0] = g->origin_tile[0];
    t->origin_tile[1] = g->origin_tile[1];
    t->tile_size = g->tile_size;
    ur_scene_data_from_ug(&t->data, &g->scene);
}

/* ------------------------------------------------------------ upload */

/* The shared vertex buffer of (n + 3)^2 grid indices (a, b). */
static GLuint mesh_vbo(ur_world *w, int n, char *err)
{
    for (int m = 0; m < MAX_MESHES; m++)
        if (w->meshes[m].vbo && w->meshes[m].n == n) return w->meshes[m].vbo;
    int slot = -1;
    for (int m = 0; m < MAX_MESHES && slot < 0; m++)
        if (!w->meshes[m].vbo) slot = m;
    if (slot < 0) {
        ug_errf(err, "world: more than %d grid sizes at once", MAX_MESHES);
        return 0;
    }
    size_t vw = (size_t)n + 3;
    float *v = malloc(vw * vw * 2 * sizeof(float));
    if (!v) {
        ug_errf(err, "world: out of memory for the tile mesh");
        return 0;
    }
    for (size_t b = 0; b < vw; b++)
        for (size_t a = 0; a < vw; a++) {
            v[(b * vw + a) * 2] = (float)a;
            v[(b * vw + a) * 2 + 1] = (float)b;
        }
    ur_gl *gl = w->gl;
    GLuint vbo = 0;
    gl->GenBuffers(1, &vbo);
    gl->BindBuffer(GL_ARRAY_BUFFER, vbo);
    gl->BufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(vw * vw * 2 * sizeof(float)), v, GL_STATIC_DRAW);
    gl->BindBuffer(GL_ARRAY_BUFFER, 0);
    free(v);
    w->meshes[slot].n = n;
    w->meshes[slot].vbo = vbo;
    w->bytes += vw * vw * 2 * sizeof(float);
    return vbo;
}

static void float_texture(ur_gl *gl, GLuint tex, int wd, int ht, const float *data)
{
    gl->BindTexture(GL_TEXTURE_2D, tex);
    gl->PixelStorei(GL_UNPACK_ALIGNMENT, 4);
    gl->TexImage2D(GL_TEXTURE_2D, 0, GL_R32F, wd, ht, 0, GL_RED, GL_FLOAT, data);
    gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    gl->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
}

static int grow_scratch(ur_world *w, int n, int instances)
{
    size_t vw = (size_t)n + 3;
    size_t need = (vw - 1) * (vw - 1) * 6;
    if (need > w->idx_cap) {
        uint32_t *p = realloc(w->idx, need * sizeof *p);
        if (!p) return -1;
        w->idx = p;
        w->idx_cap = need;
    }
    if (2 * vw > w->lines_cap) {
        uint32_t *p = realloc(w->lines, 2 * vw * sizeof *p);
        if (!p) return -1;
        w->lines = p;
        w->lines_cap = 2 * vw;
    }
    if ((size_t)instances > w->inst_cap) {
        float *a = realloc(w->vis, (size_t)instances * 64);
        if (!a) return -1;
        w->vis = a;
        float *b = realloc(w->far, (size_t)instances * 64);
        if (!b) return -1;
        w->far = b;
        w->inst_cap = (size_t)instances;
    }
    return 0;
}

float ur_world_skirt_depth(const ur_scene_data *d)
{
    size_t cells = (size_t)d->width * (size_t)d->height;
    if (!d->height_map || cells == 0 || d->width < 2) return 0.0f;
    float lo = d->height_map[0], hi = d->height_map[0];
    for (size_t i = 1; i < cells; i++) {
        float v = d->height_map[i];
        lo = v < lo ? v : lo;
        hi = v > hi ? v : hi;
    }
    return (hi - lo) + d->extent[0] / (float)(d->width - 1);
}

int ur_world_upload(ur_world *w, const ur_world_tile *t, char *err)
{
    if (!w || !t) {
        ug_errf(err, "world: no world or tile");
        return -1;
    }
    const ur_scene_data *s = &t->data;
    int n = s->width - 1;
    if (s->width != s->height || n < 1 || n > UG_WORLD_MAX_CELLS || !s->height_map || !s->variant_map ||
        !s->leaf_layer_map) {
        ug_errf(err, "world: a tile needs square (n + 1)^2 grids, n in 1..%d (got %dx%d)", UG_WORLD_MAX_CELLS,
                s->width, s->height);
        return -1;
    }
    if (!(t->tile_size > 0.0f) || !(s->extent[0] > 0.0f) || t->id.level < 0 || t->id.level > UG_WORLD_MAX_LEVEL) {
        ug_errf(err, "world: bad tile size, extent or level");
        return -1;
    }
    for (int k = 0; k < UG_KIND_COUNT; k++)
        if (s->foliage[k].count < 0 || s->foliage[k].count > UG_MAX_INSTANCES ||
            (s->foliage[k].count > 0 && !s->foliage[k].matrices)) {
            ug_errf(err, "world: instance count %d outside 0..%d", s->foliage[k].count, UG_MAX_INSTANCES);
            return -1;
        }
    if (w->count >= UR_WORLD_MAX_TILES) {
        ug_errf(err, "world: more than %d tiles uploaded", UR_WORLD_MAX_TILES);
        return -1;
    }
    int slot = -1;
    for (int i = 0; i < w->cap && slot < 0; i++)
        if (!w->tiles[i].used) slot = i;
    if (slot < 0) {
        int ncap = w->cap ? w->cap * 2 : 32;
        wtile *p = realloc(w->tiles, (size_t)ncap * sizeof *p);
        if (!p) {
            ug_errf(err, "world: out of memory");
            return -1;
        }
        memset(p + w->cap, 0, (size_t)(ncap - w->cap) * sizeof *p);
        slot = w->cap;
        w->tiles = p;
        w->cap = ncap;
    }
    GLuint vbo = mesh_vbo(w, n, err);
    if (!vbo) return -1;
    int most = 0;
    for (int k = 0; k < UG_KIND_COUNT; k++)
        if (s->foliage[k].count > most) most = s->foliage[k].count;
    if (grow_scratch(w, n, most)) {
        ug_errf(err, "world: out of memory for scratch");
        return -1;
    }
    wtile *tl = &w->tiles[slot];
    memset(tl, 0, sizeof *tl);
    size_t n1 = (size_t)n + 1, cells = (n1 + 1) * (n1 + 1);
    tl->leaf_sum = malloc((n1 + 2) * (n1 + 2) * sizeof(uint32_t));
    uint8_t *flag = malloc(cells);
    int bad = !tl->leaf_sum || !flag;
    for (int k = 0; k < UG_KIND_COUNT && !bad; k++) {
        tl->ninst[k] = s->foliage[k].count;
        if (tl->ninst[k]) {
            tl->inst[k] = malloc((size_t)tl->ninst[k] * 64);
            if (!tl->inst[k]) bad = 1;
            else memcpy(tl->inst[k], s->foliage[k].matrices, (size_t)tl->ninst[k] * 64);
        }
    }
    if (bad) {
        free(flag);
        free(tl->leaf_sum);
        for (int k = 0; k < UG_KIND_COUNT; k++) free(tl->inst[k]);
        memset(tl, 0, sizeof *tl);
        ug_errf(err, "world: out of memory for a tile");
        return -1;
    }
    /* leaf cells: cell (a, b) lies between mesh lines a .. a + 1; the ring
     * cells (skirts) never show leaves */
    for (size_t b = 0; b <= n1; b++)
        for (size_t a = 0; a <= n1; a++) {
            uint8_t on = 0;
            if (a >= 1 && b >= 1 && a <= n1 - 1 && b <= n1 - 1)
                for (int k = 0; k < 4 && !on; k++) {
                    size_t i = a - 1 + (size_t)(k & 1), j = b - 1 + (size_t)(k >> 1);
                    on = s->variant_map[j * n1 + i] >= UR_WORLD_LEAF_MASK_MIN;
                }
            flag[b * (n1 + 1) + a] = on;
        }
    ur_lod_cell_sums(flag, (int)n1, (int)n1, tl->leaf_sum);
    free(flag);
    ur_gl *gl = w->gl;
    gl->GenTextures(3, tl->tex);
    float_texture(gl, tl->tex[0], (int)n1, (int)n1, s->height_map);
    float_texture(gl, tl->tex[1], (int)n1, (int)n1, s->variant_map);
    float_texture(gl, tl->tex[2], (int)n1, (int)n1, s->leaf_layer_map);
    gl->GenVertexArrays(2, tl->vao);
    gl->GenBuffers(2, tl->ibo);
    for (int l = 0; l < 2; l++) {
        gl->BindVertexArray(tl->vao[l]);
        gl->BindBuffer(GL_ARRAY_BUFFER, vbo);
        gl->EnableVertexAttribArray(0);
        gl->VertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 8, (const void *)0);
        gl->BindBuffer(GL_ELEMENT_ARRAY_BUFFER, tl->ibo[l]);
    }
    gl->BindVertexArray(0);
    gl->BindBuffer(GL_ARRAY_BUFFER, 0);
    GLenum e = gl->GetError();
    if (e != GL_NO_ERROR) {
        while (gl->GetError() != GL_NO_ERROR) {
        }
        tl->used = 1;
        tile_free(w, tl);
        ug_errf(err, "world: GL error 0x%04x uploading a tile", (unsigned)e);
        return -1;
    }
    tl->used = 1;
    tl->id = t->id;
    tl->origin_tile[0] = t->origin_tile[0];
    tl->origin_tile[1] = t->origin_tile[1];
    tl->tile_size = (double)t->tile_size;
    tl->n = n;
    tl->size = s->extent[0];
    tl->spacing = s->extent[0] / (float)n;
    tl->skirt = ur_world_skirt_depth(s);
    tl->bytes = 3 * n1 * n1 * 4 + (n1 + 2) * (n1 + 2) * 4;
    for (int k = 0; k < UG_KIND_COUNT; k++) tl->bytes += (size_t)tl->ninst[k] * 64;
    w->bytes += tl->bytes;
    w->count++;
    return slot;
}

void ur_world_release(ur_world *w, int h)
{
    if (!w || h < 0 || h >= w->cap || !w->tiles[h].used) return;
    tile_free(w, &w->tiles[h]);
    w->count--;
}

/* ------------------------------------------------------------ draw */

typedef struct placed {
    wtile *t;
    double o[2];                 /* corner - anchor, metres */
    double dist2;
    int small;                   /* small foliage drawn (ur_world_set_detail) */
    float vp[16];                /* view-projection of the tile's local frame (corner at 0) */
    float eye[3];                /* the eye in the tile's local frame */
} placed;

static int by_distance(const void *a, const void *b)
{
    const placed *p = a, *q = b;
    return p->dist2 < q->dist2 ? -1 : (p->dist2 > q->dist2 ? 1 : 0);
}

static void bind_tex(ur_gl *gl, GLenum unit, GLuint tex)
{
    gl->ActiveTexture(GL_TEXTURE0 + unit);
    gl->BindTexture(GL_TEXTURE_2D, tex);
}

/* This frame's index lists of a tile (ground, leaf layer). */
static int tile_lists(ur_world *w, placed *p, float focal)
{
    wtile *t = p->t;
    uint32_t *xl = w->lines, *yl = w->lines + t->n + 3;
    int nx = ur_world_lod_lines(t->n, t->size, p->eye[0], focal, UR_WORLD_LOD_MAX_PX, xl);
    int ny = ur_world_lod_lines(t->n, t->size, p->eye[1], focal, UR_WORLD_LOD_MAX_PX, yl);
    ur_gl *gl = w->gl;
    size_t c = ur_lod_ground(xl, nx, yl, ny, t->n + 1, w->idx);
    gl->BindVertexArray(t->vao[0]);
    gl->BufferData(GL_ELEMENT_ARRAY_BUFFER, (GLsizeiptr)((c ? c : 1) * sizeof(uint32_t)), w->idx, GL_STREAM_DRAW);
    t->count[0] = (GLsizei)c;
    size_t lc = ur_lod_leaf(xl, nx, yl, ny, t->n + 1, t->leaf_sum, w->idx);
    gl->BindVertexArray(t->vao[1]);
    gl->BufferData(GL_ELEMENT_ARRAY_BUFFER, (GLsizeiptr)((lc ? lc : 1) * sizeof(uint32_t)), w->idx, GL_STREAM_DRAW);
    t->count[1] = (GLsizei)lc;
    gl->BindVertexArray(0);
    return (int)(c / 3);
}

static void draw_ground(ur_world *w, const placed *p, int layer)
{
    wtile *t = p->t;
    if (t->count[layer] == 0) return;
    ur_gl *gl = w->gl;
    wprog *g = &w->tp[layer];
    gl->UseProgram(g->prog);
    gl->UniformMatrix4fv(g->view_proj, 1, GL_FALSE, p->vp);
    gl->Uniform2i(g->grid, t->n + 1, t->n + 1);
    gl->Uniform1f(g->spacing, t->spacing);
    gl->Uniform1f(g->skirt, w->no_skirts ? 0.0f : t->skirt);
    gl->Uniform2f(g->origin, (float)p->o[0], (float)p->o[1]);
    gl->Uniform1i(g->height, 0);
    gl->Uniform1i(g->variant, 1);
    gl->Uniform1i(g->moss, 2);
    gl->Uniform1i(g->soil, 3);
    gl->Uniform1i(g->rock, 4);
    gl->Uniform1i(g->leaf, 5);
    bind_tex(gl, 0, layer ? t->tex[2] : t->tex[0]);
    bind_tex(gl, 1, t->tex[1]);
    bind_tex(gl, 2, w->tex_moss);
    bind_tex(gl, 3, w->tex_soil);
    bind_tex(gl, 4, w->tex_rock);
    bind_tex(gl, 5, w->tex_leaf);
    gl->BindVertexArray(t->vao[layer]);
    gl->DrawElements(GL_TRIANGLES, t->count[layer], GL_UNSIGNED_INT, (const void *)0);
}

static int draw(ur_world *w, const ur_world_camera *cam, const int *handles, int n, int width, int height,
                unsigned fbo, uint8_t *rgba, ur_world_stats *stats, char *err)
{
    if (!w || !cam || (n > 0 && !handles) || n < 0) {
        ug_errf(err, "world: no world, camera or tiles");
        return -1;
    }
    if (!ur_world_camera_valid(cam)) {
        ug_errf(err, "world: invalid camera");
        return -1;
    }
    if (n > UR_WORLD_MAX_TILES) {
        ug_errf(err, "world: %d tiles in one frame, more than %d", n, UR_WORLD_MAX_TILES);
        return -1;
    }
    placed *pl = n ? malloc((size_t)n * sizeof *pl) : NULL;
    if (n && !pl) {
        ug_errf(err, "world: out of memory");
        return -1;
    }
    ur_world_stats st;
    memset(&st, 0, sizeof st);
    float vp[16];
    ur_world_view_proj(cam, (float)width / (float)(height > 0 ? height : 1), vp);
    int m = 0;
    for (int i = 0; i < n; i++) {
        int h = handles[i];
        if (h < 0 || h >= w->cap || !w->tiles[h].used) {
            free(pl);
            ug_errf(err, "world: tile handle %d is not uploaded", h);
            return -1;
        }
        wtile *t = &w->tiles[h];
        placed *p = &pl[m++];
        p->t = t;
        p->o[0] = (double)(t->origin_tile[0] - cam->anchor[0]) * t->tile_size;
        p->o[1] = (double)(t->origin_tile[1] - cam->anchor[1]) * t->tile_size;
        double rel[3] = {p->o[0] - cam->eye[0], p->o[1] - cam->eye[1], -cam->eye[2]};
        translated(vp, rel, p->vp);
        for (int k = 0; k < 3; k++) p->eye[k] = (float)-rel[k];
        double half = 0.5 * (double)t->size;
        double cx = rel[0] + half, cy = rel[1] + half;
        p->dist2 = cx * cx + cy * cy;
        /* distance from the eye to the tile's square at z = 0 */
        double gx = fmax(0.0, fmax(rel[0], -rel[0] - (double)t->size));
        double gy = fmax(0.0, fmax(rel[1], -rel[1] - (double)t->size));
        p->small = !(w->detail > 0.0f) || sqrt(gx * gx + gy * gy + rel[2] * rel[2]) < (double)w->detail;
    }
    if (m > 1)   /* qsort with a NULL list is undefined, even for 0 items */
        qsort(pl, (size_t)m, sizeof *pl, by_distance);
    if (ur_rhook_frame_begin(w->r, width, height, err)) {
        free(pl);
        return -1;
    }
    ur_gl *gl = w->gl;
    float focal = (float)height / (2.0f * tanf(cam->fov_y_deg * 0.5f * 3.14159265f / 180.0f));
    int ms = ur_rhook_samples(w->r) > 1;
    /* opaque, back faces culled: trees, saplings, ground (docs/rendering.md) */
    gl->Enable(GL_CULL_FACE);
    for (int i = 0; i < m; i++) {
        placed *p = &pl[i];
        wtile *t = p->t;
        st.triangles += tile_lists(w, p, focal);
        ur_rhook_draw_instances(w->r, p->vp, UG_TREE, p->eye, focal, t->inst[UG_TREE], t->ninst[UG_TREE], w->vis,
                                w->far);
        if (p->small)
            ur_rhook_draw_instances(w->r, p->vp, UG_SAPLING, p->eye, focal, t->inst[UG_SAPLING],
                                    t->ninst[UG_SAPLING], w->vis, w->far);
        draw_ground(w, p, 0);
        for (int k = 0; k < UG_KIND_COUNT; k++) st.instances[k] += k == UG_TREE || p->small ? t->ninst[k] : 0;
    }
    gl->Disable(GL_CULL_FACE);
    /* alpha-masked: leaf layer, bushes, shrubs; the frame's alpha stays 1 */
    gl->ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_FALSE);
    if (ms) gl->Enable(GL_SAMPLE_ALPHA_TO_COVERAGE);
    for (int i = 0; i < m; i++) {
        placed *p = &pl[i];
        wtile *t = p->t;
        draw_ground(w, p, 1);
        if (!p->small) continue;
        ur_rhook_draw_instances(w->r, p->vp, UG_BUSH, p->eye, focal, t->inst[UG_BUSH], t->ninst[UG_BUSH], w->vis,
                                w->far);
        ur_rhook_draw_instances(w->r, p->vp, UG_SHRUB, p->eye, focal, t->inst[UG_SHRUB], t->ninst[UG_SHRUB], w->vis,
                                w->far);
    }
    gl->Disable(GL_SAMPLE_ALPHA_TO_COVERAGE);
    gl->ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    st.tiles = m;
    free(pl);
    if (stats) *stats = st;
    return ur_rhook_frame_end(w->r, width, height, fbo, rgba, err);
}

int ur_world_draw(ur_world *w, const ur_world_camera *cam, const int *handles, int n, int width, int height,
                  unsigned fbo, ur_world_stats *stats, char *err)
{
    return draw(w, cam, handles, n, width, height, fbo, NULL, stats, err);
}

int ur_world_draw_rgba(ur_world *w, const ur_world_camera *cam, const int *handles, int n, int width, int height,
                       uint8_t *rgba, ur_world_stats *stats, char *err)
{
    if (!rgba) {
        ug_errf(err, "world: no output buffer");
        return -1;
    }
    return draw(w, cam, handles, n, width, height, 0, rgba, stats, err);
}
