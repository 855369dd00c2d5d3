/*
 * ur_assets.c - the renderer's files: generated textures (PNG), generated
 * models (OBJ) and the embedded GLSL ES 3.00 shaders; see docs/assets.md.
 *
 * Local mode: textures come from ur_texgen (one thread each, so creation
 * takes about as long as the slowest texture) unless the texture directory
 * holds a PNG of the same file name; models from ur_models; shaders from the
 * build (shaders/ embedded by cmake). Fetch mode: every file comes from the
 * callback (a viewer reading a server's /assets/). Immutable after creation.
 */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ug.h"
#include "ur_assets.h"
#include "ur_assets_priv.h"
#include "ur_models.h"
#include "ur_texgen.h"


/* Embedded shader sources (render/CMakeLists.txt, understory_embed). */
extern const unsigned char ur_shader_terrain_vert[], ur_shader_terrain_frag[], ur_shader_foliage_vert[],
    ur_shader_foliage_frag[];
extern const unsigned long ur_shader_terrain_vert_len, ur_shader_terrain_frag_len, ur_shader_foliage_vert_len,
    ur_shader_foliage_frag_len;

static const struct {
    const char *name;
    const unsigned char *data;
    const unsigned long *len;
} shaders[] = {
    {"terrain.vert", ur_shader_terrain_vert, &ur_shader_terrain_vert_len},
    {"terrain.frag", ur_shader_terrain_frag, &ur_shader_terrain_frag_len},
    {"foliage.vert", ur_shader_foliage_vert, &ur_shader_foliage_vert_len},
    {"foliage.frag", ur_shader_foliage_frag, &ur_shader_foliage_frag_len},
};
#define SHADER_COUNT ((int)(sizeof shaders / sizeof shaders[0]))

#define FILE_COUNT (UR_TEXGEN_COUNT + 4 + SHADER_COUNT)
#define TEXTURE_FILE_MAX UG_MAP_MAX_BYTES  /* ug_png_decode's limit */

typedef struct asset_file {
    char path[64];
    uint8_t *data;      /* owned unless `borrowed` */
    size_t len;
    int borrowed;
    const char *content_type;
} asset_file;

struct ur_assets {
    asset_file files[FILE_COUNT];
    ur_texture tex[UR_TEXGEN_COUNT];
};

static const char *ctype_for(const char *path)
{
    const char *dot = strrchr(path, '.');
    if (dot && !strcmp(dot, ".png")) return "image/png";
    if (dot && !strcmp(dot, ".obj")) return "model/obj";
    return "text/plain; charset=utf-8";
}

static int read_file(const char *path, uint8_t **data, size_t *len, size_t limit, char *err)
{
    *data = NULL;
    FILE *f = fopen(path, "rb");
    if (!f) return 1; /* absent: not an error for overrides */
    uint8_t *buf = NULL;
    size_t n = 0, cap = 0;
    for (;;) {
        if (n == cap) {
            if (cap >= limit) {
                ug_errf(err, "assets: %.180s is over %zu bytes", path, limit);
                free(buf);
                fclose(f);
                return -1;
            }
            cap = cap ? cap * 2 : 65536;
            uint8_t *p = realloc(buf, cap);
            if (!p) {
                ug_errf(err, "assets: out of memory reading %.180s", path);
                free(buf);
                fclose(f);
                return -1;
            }
            buf = p;
        }
        size_t got = fread(buf + n, 1, cap - n, f);
        n += got;
        if (got == 0) break;
    }
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        ug_errf(err, "assets: cannot read %.200s", path);
        free(buf);
        return -1;
    }
    *data = buf;
    *len = n;
    return 0;
}

typedef struct gen_job {
    int index;
    uint8_t *rgba;
    int w, h;
    uint8_t *png;
    size_t png_len;
    int status;
    char err[UG_ERR_SIZE];
} gen_job;

static void *gen_thread(void *arg)
{
    gen_job *j = arg;
    j->status = -1;
    if (ur_texgen(ur_texgen_name(j->index), &j->w, &j->h, &j->rgba)) {
        ug_errf(j->err, "assets: cannot generate texture %s", ur_texgen_name(j->index));
        return NULL;
    }
    if (ug_png_encode_rgba8(j->rgba, j->w, j->h, j->w * 4, 6, -1, &j->png, &j->png_len, j->err) != UG_OK)
        return NULL;
    j->status = 0;
    return NULL;
}

ur_assets *ur_assets_create(const ur_assets_desc *desc, char *err)
{
    ur_assets_desc d = {0};
    if (desc) d = *desc;
    ur_assets *a = calloc(1, sizeof *a);
    if (!a) {
        ug_errf(err, "assets: out of memory");
        return NULL;
    }
    int fi = 0;
    for (int i = 0; i < UR_TEXGEN_COUNT; i++)
        snprintf(a->files[fi++].path, sizeof a->files[0].path, "textures/%s.png", ur_texgen_name(i));
    for (int k = 0; k < 4; k++)
        snprintf(a->files[fi++].path, sizeof a->files[0].path, "models/%s.obj", ur_model_name(k));
    for (int s = 0; s < SHADER_COUNT; s++)
        snprintf(a->files[fi++].path, sizeof a->files[0].path, "shaders/%s", shaders[s].name);
    for (int i = 0; i < FILE_COUNT; i++) a->files[i].content_type = ctype_for(a->files[i].path);

    if (d.fetch) {
        for (int i = 0; i < FILE_COUNT; i++) {
            char ferr[UG_ERR_SIZE] = "";
            if (d.fetch(d.fetch_user, a->files[i].path, &a->files[i].data, &a->files[i].len, ferr)) {
                ug_errf(err, "assets: cannot fetch %.60s: %.160s", a->files[i].path, ferr);
                ur_assets_destroy(a);
                return NULL;
            }
        }
    } else {
        /* textures: a user PNG by name, or generated (in parallel) */
        gen_job jobs[UR_TEXGEN_COUNT];
        pthread_t th[UR_TEXGEN_COUNT];
        int started[UR_TEXGEN_COUNT] = {0};
        memset(jobs, 0, sizeof jobs);
        int fail = 0;
        for (int i = 0; i < UR_TEXGEN_COUNT && !fail; i++) {
            if (d.texture_dir) {
                char path[1024];
                snprintf(path, sizeof path, "%s/%s.png", d.texture_dir, ur_texgen_name(i));
                int rc = read_file(path, &a->files[i].data, &a->files[i].len, TEXTURE_FILE_MAX, err);
                if (rc < 0) fail = 1;
                if (rc == 0) continue;
            }
            jobs[i].index = i;
            if (pthread_create(&th[i], NULL, gen_thread, &jobs[i]) == 0) started[i] = 1;
            else gen_thread(&jobs[i]), started[i] = 2;
        }
        for (int i = 0; i < UR_TEXGEN_COUNT; i++) {
            if (started[i] == 1) pthread_join(th[i], NULL);
            if (!started[i]) continue;
            if (jobs[i].status && !fail) {
                ug_errf(err, "%s", jobs[i].err);
                fail = 1;
            }
            a->files[i].data = jobs[i].png;
            a->files[i].len = jobs[i].png_len;
            a->tex[i].rgba = jobs[i].rgba;
            a->tex[i].width = jobs[i].w;
            a->tex[i].height = jobs[i].h;
        }
        if (fail) {
            ur_assets_destroy(a);
            return NULL;
        }
        for (int k = 0; k < 4; k++) {
            asset_file *f = &a->files[UR_TEXGEN_COUNT + k];
            f->data = (uint8_t *)ur_model_obj(k, &f->len);
            if (!f->data) {
                ug_errf(err, "assets: cannot build model %s", ur_model_name(k));
                ur_assets_destroy(a);
                return NULL;
            }
        }
        for (int s = 0; s < SHADER_COUNT; s++) {
            asset_file *f = &a->files[UR_TEXGEN_COUNT + 4 + s];
            f->data = (uint8_t *)shaders[s].data;
            f->len = (size_t)*shaders[s].len;
            f->borrowed = 1;
        }
    }
    /* decode textures not generated here (user files, fetched files) */
    for (int i = 0; i < UR_TEXGEN_COUNT; i++) {
        if (a->tex[i].rgba) continue;
        char perr[UG_ERR_SIZE];
        /* the same hardened decoder (and limits) as uploaded scene maps */
        ug_image img;
        if (ug_png_decode(a->files[i].data, a->files[i].len, &img, perr) != UG_OK) {
            ug_errf(err, "assets: %.60s: %.160s", a->files[i].path, perr);
            ur_assets_destroy(a);
            return NULL;
        }
        a->tex[i].rgba = img.rgba;
        a->tex[i].width = img.width;
        a->tex[i].height = img.height;
    }
    return a;
}

void ur_assets_destroy(ur_assets *a)
{
    if (!a) return;
    for (int i = 0; i < FILE_COUNT; i++)
        if (!a->files[i].borrowed) free(a->files[i].data);
    for (int i = 0; i < UR_TEXGEN_COUNT; i++) free(a->tex[i].rgba);
    free(a);
}

size_t ur_assets_count(const ur_assets *a)
{
    return a ? (size_t)FILE_COUNT : 0;
}

const char *ur_assets_path(const ur_assets *a, size_t i)
{
    return a && i < (size_t)FILE_COUNT ? a->files[i].path : NULL;
}

int ur_assets_file(const ur_assets *a, const char *path, const uint8_t **data, size_t *len,
                   const char **content_type)
{
    if (!a || !path) return -1;
    for (int i = 0; i < FILE_COUNT; i++)
        if (!strcmp(a->files[i].path, path)) {
            if (data) *data = a->files[i].data;
            if (len) *len = a->files[i].len;
            if (content_type) *content_type = a->files[i].content_type;
            return 0;
        }
    return -1;
}

const ur_texture *ur_assets_texture(const ur_assets *a, const char *name)
{
    if (!a || !name) return NULL;
    for (int i = 0; i < UR_TEXGEN_COUNT; i++)
        if (!strcmp(ur_texgen_name(i), name)) return &a->tex[i];
    return NULL;
}
