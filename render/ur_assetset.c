/*
 * ur_assetset.c - asset sets built from packs, upload checks (ur_assetset.h).
 *
 * Cache keys (ur_asset_cache.h): a texture is decoded per file and per kind
 * of slot, "t:<id>:a" for the alpha-masked leaf slots and "t:<id>:o" for
 * the opaque ones (alpha forced to 255 before its mips); a model per file,
 * axis and scale, "m:<id>:<y|z>:<scale as in the canonical pack>".
 */
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "ug_fmt.h"
#include "ur_assetset_priv.h"
#include "ur_image.h"

struct ur_assetset {
    int refs;                   /* atomic (__atomic builtins) */
    char id[65];
    ur_pack pack;
    ur_asset_cache *cache;
    int own_cache;
    ur_cache_entry *tex[UR_PACK_TEXTURES];
    ur_cache_entry *model[UR_PACK_MODELS];
};

typedef struct tex_value {
    ug_image img;
    ur_mips mips;
    ur_file_kind kind;
} tex_value;

typedef struct model_value {
    ur_mesh mesh;
    ur_obj_info info;
    float lo[3], hi[3];
} model_value;

static ur_file_kind kind_of(ur_image_format f)
{
    return f == UR_IMAGE_PNG ? UR_FILE_PNG : f == UR_IMAGE_JPEG ? UR_FILE_JPEG : UR_FILE_UNKNOWN;
}

/* Texels with alpha < 128, per mille (rounded down). */
static int transparent_permille(const ug_image *img)
{
    size_t n = (size_t)img->width * (size_t)img->height, t = 0;
    for (size_t i = 0; i < n; i++) t += img->rgba[i * 4 + 3] < 128;
    return n ? (int)(t * 1000 / n) : 0;
}

/* ------------------------------------------------------------ upload check */

int ur_asset_file_check(const void *data, size_t len, const char *content_type, ur_file_info *info, char *err)
{
    ur_file_info dummy;
    if (!info) info = &dummy;
    memset(info, 0, sizeof *info);
    if (!content_type) content_type = "";
    size_t tl = strcspn(content_type, ";");
    while (tl && (content_type[tl - 1] == ' ' || content_type[tl - 1] == '\t')) tl--;
    ur_file_kind want = UR_FILE_UNKNOWN;
    if (tl == 9 && !strncasecmp(content_type, "image/png", 9)) want = UR_FILE_PNG;
    else if (tl == 10 && !strncasecmp(content_type, "image/jpeg", 10)) want = UR_FILE_JPEG;
    else if (tl == 9 && !strncasecmp(content_type, "model/obj", 9)) want = UR_FILE_OBJ;
    if (want == UR_FILE_UNKNOWN) {
        ug_errf(err, "content type \"%.60s\": expected image/png, image/jpeg or model/obj", content_type);
        return UR_ASSET_INVALID;
    }
    if (!data && len) {
        ug_errf(err, "no data");
        return UR_ASSET_INVALID;
    }
    ur_file_kind is = kind_of(ur_image_sniff(data, len));
    if (want == UR_FILE_OBJ) {
        if (is != UR_FILE_UNKNOWN) {
            ug_errf(err, "the body is a %s image, not an OBJ model (Content-Type: model/obj)",
                    is == UR_FILE_PNG ? "PNG" : "JPEG");
            return UR_ASSET_BAD_FILE;
        }
        ur_mesh m;
        ur_obj_info oi;
        char perr[UG_ERR_SIZE];
        if (ur_obj_parse_ex(data, len, &m, &oi, perr, sizeof perr)) {
            ug_errf(err, "%s", perr);
            return UR_ASSET_BAD_FILE;
        }
        info->kind = UR_FILE_OBJ;
        info->vertices = m.vertex_count;
        info->triangles = oi.triangles;
        info->degenerate = oi.degenerate;
        info->polygons = oi.faces;
        ur_mesh_bounds(&m, info->lo, info->hi);
        ur_mesh_free(&m);
        return UR_ASSET_OK;
    }
    if (is != want) {
        if (is == UR_FILE_UNKNOWN)
            ug_errf(err, "the body is not a %s file (no %s signature)", want == UR_FILE_PNG ? "PNG" : "JPEG",
                    want == UR_FILE_PNG ? "PNG" : "JPEG");
        else
            ug_errf(err, "the body is a %s file, but the Content-Type says %s",
                    is == UR_FILE_PNG ? "PNG" : "JPEG", want == UR_FILE_PNG ? "image/png" : "image/jpeg");
        return UR_ASSET_BAD_FILE;
    }
    ug_image img;
    if (ur_image_decode(data, len, &img, err) != UG_OK) return UR_ASSET_BAD_FILE;
    info->kind = is;
    info->width = img.width;
    info->height = img.height;
    info->transparent_permille = transparent_permille(&img);
    ug_image_free(&img);
    return UR_ASSET_OK;
}

/* ------------------------------------------------------------ loaders */

typedef struct load_ctx {
    ur_file_fetch_fn fetch;
    void *user;
    const char *id;
    char slot[24];             /* "textures.bark" */
    int alpha;                 /* textures: the slot needs an alpha mask */
    int up_y;                  /* models */
    float scale;
} load_ctx;

static void free_tex(void *v)
{
    tex_value *t = v;
    ur_mips_free(&t->mips);
    ug_image_free(&t->img);
    free(t);
}

static void free_model(void *v)
{
    model_value *m = v;
    ur_mesh_free(&m->mesh);
    free(m);
}

static int fetch(load_ctx *c, uint8_t **data, size_t *len, char *err)
{
    char ferr[256] = "";
    *data = NULL;
    *len = 0;
    int rc = c->fetch(c->user, c->id, data, len, ferr);
    if (rc == 1) {
        free(*data);
        *data = NULL;
        ug_errf(err, "%s: no file with id %s (upload it first)", c->slot, c->id);
        return UR_ASSET_MISSING;
    }
    if (rc != 0 || (!*data && *len)) {
        free(*data);
        *data = NULL;
        ug_errf(err, "%s: cannot fetch file %.16s...: %.160s", c->slot, c->id, ferr[0] ? ferr : "failed");
        return UR_ASSET_UNAVAILABLE;
    }
    return 0;
}

static int load_texture(void *user, void **value, size_t *bytes, char *err)
{
    load_ctx *c = user;
    uint8_t *data;
    size_t len;
    int rc = fetch(c, &data, &len, err);
    if (rc) return rc;
    ur_image_format fmt = ur_image_sniff(data, len);
    if (fmt == UR_IMAGE_UNKNOWN) {
        free(data);
        ug_errf(err, "%s: file %.16s... is not a PNG or JPEG image", c->slot, c->id);
        return UR_ASSET_BAD_FILE;
    }
    if (c->alpha && fmt == UR_IMAGE_JPEG) {
        free(data);
        ug_errf(err, "%s: file %.16s... is a JPEG, which has no alpha: a leaf texture needs an alpha mask "
                "(a PNG with transparency)", c->slot, c->id);
        return UR_ASSET_BAD_FILE;
    }
    tex_value *t = calloc(1, sizeof *t);
    if (!t) {
        free(data);
        ug_errf(err, "%s: out of memory", c->slot);
        return UR_ASSET_NOMEM;
    }
    char derr[UG_ERR_SIZE];
    ug_status st = ur_image_decode(data, len, &t->img, derr);
    free(data);
    if (st != UG_OK) {
        free(t);
        ug_errf(err, "%s: file %.16s...: %.180s", c->slot, c->id, derr);
        return st == UG_ERR_NOMEM ? UR_ASSET_NOMEM : UR_ASSET_BAD_FILE;
    }
    t->kind = kind_of(fmt);
    size_t n = (size_t)t->img.width * (size_t)t->img.height;
    if (c->alpha) {
        int pm = transparent_permille(&t->img);
        if (pm < 10 || pm > 990) {
            ug_errf(err, "%s: file %.16s...: %d.%d%% of the texels are transparent (alpha < 128); a leaf "
                    "texture needs an alpha mask with 1%% to 99%% transparent", c->slot, c->id, pm / 10, pm % 10);
            free_tex(t);
            return UR_ASSET_BAD_FILE;
        }
    } else {
        for (size_t i = 0; i < n; i++) t->img.rgba[i * 4 + 3] = 255;   /* opaque slots ignore alpha */
    }
    if (ur_mips_build(t->img.rgba, t->img.width, t->img.height, c->alpha, &t->mips)) {
        free_tex(t);
        ug_errf(err, "%s: out of memory for the mip chain", c->slot);
        return UR_ASSET_NOMEM;
    }
    *value = t;
    *bytes = sizeof *t + t->mips.bytes;
    return 0;
}

static int load_model(void *user, void **value, size_t *bytes, char *err)
{
    load_ctx *c = user;
    uint8_t *data;
    size_t len;
    int rc = fetch(c, &data, &len, err);
    if (rc) return rc;
    ur_image_format fmt = ur_image_sniff(data, len);
    if (fmt != UR_IMAGE_UNKNOWN) {
        free(data);
        ug_errf(err, "%s: file %.16s... is a %s image, not an OBJ model", c->slot, c->id,
                fmt == UR_IMAGE_PNG ? "PNG" : "JPEG");
        return UR_ASSET_BAD_FILE;
    }
    model_value *m = calloc(1, sizeof *m);
    if (!m) {
        free(data);
        ug_errf(err, "%s: out of memory", c->slot);
        return UR_ASSET_NOMEM;
    }
    char perr[UG_ERR_SIZE];
    int bad = ur_obj_parse_ex((const char *)data, len, &m->mesh, &m->info, perr, sizeof perr);
    free(data);
    if (bad) {
        free(m);
        ug_errf(err, "%s: file %.16s...: %.180s", c->slot, c->id, perr);
        return strstr(perr, "out of memory") ? UR_ASSET_NOMEM : UR_ASSET_BAD_FILE;
    }
    ur_mesh_orient(&m->mesh, c->up_y, c->scale);
    ur_mesh_bounds(&m->mesh, m->lo, m->hi);
    *value = m;
    *bytes = sizeof *m + (size_t)m->mesh.vertex_count * 8 * sizeof(float) +
             (size_t)m->mesh.index_count * sizeof(uint32_t);
    return 0;
}

/* ------------------------------------------------------------ warnings */

/* Bounds of the built-in models (what each slot expects), computed once. */
static float builtin_lo[UR_PACK_MODELS][3], builtin_hi[UR_PACK_MODELS][3];
static int builtin_ok;
static pthread_once_t builtin_once = PTHREAD_ONCE_INIT;

static void builtin_init(void)
{
    int ok = 1;
    for (int k = 0; k < UR_PACK_MODELS; k++) {
        size_t len = 0;
        char *obj = ur_model_obj(k, &len);
        ur_mesh m;
        char e[UG_ERR_SIZE];
        if (!obj || ur_obj_parse(obj, len, &m, e, sizeof e)) {
            ok = 0;
            free(obj);
            continue;
        }
        ur_mesh_bounds(&m, builtin_lo[k], builtin_hi[k]);
        ur_mesh_free(&m);
        free(obj);
    }
    builtin_ok = ok;
}

static void warn(ur_assetset_report *r, const char *slot, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void warn(ur_assetset_report *r, const char *slot, const char *fmt, ...)
{
    if (!r || r->warning_count >= UR_ASSETSET_MAX_WARNINGS) return;
    ur_asset_warning *w = &r->warning[r->warning_count++];
    snprintf(w->slot, sizeof w->slot, "%s", slot);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(w->message, sizeof w->message, fmt, ap);
    va_end(ap);
}

static float maxf(float a, float b)
{
    return a > b ? a : b;
}

/* The rules (docs/assets.md, "Model warnings"): size within 4x of the
 * built-in model's largest side; the origin within the footprint (grown by
 * 10 % of the model's largest side); the base between half the height
 * below z = 0 and 5 % of it above; a tall slot's model not lying along y
 * with "up": "z"; degenerate triangles dropped. */
static void model_warnings(ur_assetset_report *r, const char *slot, int k, const model_value *m, int up_y)
{
    const float *lo = m->lo, *hi = m->hi;
    float ex = hi[0] - lo[0], ey = hi[1] - lo[1], ez = hi[2] - lo[2];
    float s = maxf(ex, maxf(ey, ez));
    pthread_once(&builtin_once, builtin_init);
    if (builtin_ok) {
        const float *bl = builtin_lo[k], *bh = builtin_hi[k];
        float bx = bh[0] - bl[0], by = bh[1] - bl[1], bz = bh[2] - bl[2];
        float bs = maxf(bx, maxf(by, bz));
        if (s > 4.0f * bs || s < 0.25f * bs)
            warn(r, slot, "the model is %.3g m at its largest side (%.3g x %.3g x %.3g m after \"up\" and "
                 "\"scale\"); the built-in %s is %.3g m: check \"scale\" (OBJ units are read as metres)",
                 (double)s, (double)ex, (double)ey, (double)ez, ur_pack_model_name(k), (double)bs);
        if (!up_y && bz > maxf(bx, by) && ey > 2.0f * ez)
            warn(r, slot, "the model is longer along y (%.3g m) than it is tall along z (%.3g m): OBJ files "
                 "from Blender are Y-up; try \"up\": \"y\"", (double)ey, (double)ez);
    }
    float margin = 0.1f * s;
    if (lo[0] - margin > 0.0f || hi[0] + margin < 0.0f || lo[1] - margin > 0.0f || hi[1] + margin < 0.0f)
        warn(r, slot, "the origin is outside the model's footprint (x %.3g..%.3g, y %.3g..%.3g m): each "
             "instance stands on the origin; move the model's base to (0, 0, 0)", (double)lo[0], (double)hi[0],
             (double)lo[1], (double)hi[1]);
    if (ez > 0.0f && lo[2] > 0.05f * ez)
        warn(r, slot, "the model's lowest point is at z = %.3g m: it floats above the ground (its base belongs "
             "at z = 0)", (double)lo[2]);
    if (ez > 0.0f && lo[2] < -0.5f * ez)
        warn(r, slot, "%.0f%% of the model's height is below z = 0: it is buried in the ground",
             (double)(-lo[2] / ez * 100.0f));
    if (m->info.degenerate)
        warn(r, slot, "%d degenerate triangles (zero area or a repeated corner) were dropped", m->info.degenerate);
}

/* ------------------------------------------------------------ sets */

static void set_free(ur_assetset *s)
{
    for (int i = 0; i < UR_PACK_TEXTURES; i++) ur_asset_cache_release(s->cache, s->tex[i]);
    for (int k = 0; k < UR_PACK_MODELS; k++) ur_asset_cache_release(s->cache, s->model[k]);
    if (s->own_cache) ur_asset_cache_destroy(s->cache);
    free(s);
}

int ur_assetset_create(const ur_assetset_desc *desc, ur_assetset **out, ur_assetset_report *report, char *err)
{
    ur_assetset_report dummy;
    if (!report) report = &dummy;
    memset(report, 0, sizeof *report);
    if (out) *out = NULL;
    if (!desc || !desc->pack || !out) {
        ug_errf(err, "assets: no pack or output");
        return UR_ASSET_INVALID;
    }
    char perr[UG_ERR_SIZE];
    if (ur_pack_validate(desc->pack, perr) != UG_OK) {
        ug_errf(err, "%s", perr);
        return UR_ASSET_INVALID;
    }
    if (!desc->fetch && !ur_pack_is_empty(desc->pack)) {
        ug_errf(err, "assets: no fetch callback for the pack's files");
        return UR_ASSET_INVALID;
    }
    ur_assetset *s = calloc(1, sizeof *s);
    if (!s) {
        ug_errf(err, "assets: out of memory");
        return UR_ASSET_NOMEM;
    }
    s->refs = 1;
    s->pack = *desc->pack;
    if (ur_pack_id(&s->pack, s->id)) {
        free(s);
        ug_errf(err, "assets: out of memory");
        return UR_ASSET_NOMEM;
    }
    s->cache = desc->cache;
    if (!s->cache) {
        ur_asset_cache_desc cd = {.max_bytes = (size_t)-1};
        s->cache = ur_asset_cache_create(&cd);
        s->own_cache = 1;
        if (!s->cache) {
            free(s);
            ug_errf(err, "assets: out of memory");
            return UR_ASSET_NOMEM;
        }
    }
    load_ctx c = {.fetch = desc->fetch, .user = desc->fetch_user};
    char key[UR_ASSET_CACHE_MAX_KEY + 1], lerr[256];
    for (int i = 0; i < UR_PACK_TEXTURES; i++) {
        if (!s->pack.texture[i][0]) continue;
        c.id = s->pack.texture[i];
        c.alpha = ur_pack_texture_needs_alpha(i);
        snprintf(c.slot, sizeof c.slot, "textures.%s", ur_pack_texture_name(i));
        snprintf(key, sizeof key, "t:%s:%c", c.id, c.alpha ? 'a' : 'o');
        int hit = 0, st = 0;
        s->tex[i] = ur_asset_cache_acquire(s->cache, key, load_texture, free_tex, &c, &hit, &st, lerr);
        if (!s->tex[i]) {
            snprintf(report->failed_slot, sizeof report->failed_slot, "%s", c.slot);
            ug_errf(err, "%s", lerr);
            set_free(s);
            return st > 0 && st <= UR_ASSET_NOMEM ? st : UR_ASSET_NOMEM;
        }
        report->cache_hits += hit;
        report->cache_misses += !hit;
        const tex_value *t = ur_cache_entry_value(s->tex[i]);
        report->texture[i].kind = t->kind;
        report->texture[i].width = t->img.width;
        report->texture[i].height = t->img.height;
    }
    for (int k = 0; k < UR_PACK_MODELS; k++) {
        const ur_pack_model *pm = &s->pack.model[k];
        if (!pm->file[0]) continue;
        c.id = pm->file;
        c.up_y = pm->up_y;
        c.scale = pm->scale;
        snprintf(c.slot, sizeof c.slot, "models.%s", ur_pack_model_name(k));
        char num[32];
        ug__fmt_float(pm->scale, num);
        snprintf(key, sizeof key, "m:%s:%c:%s", c.id, pm->up_y ? 'y' : 'z', num);
        int hit = 0, st = 0;
        s->model[k] = ur_asset_cache_acquire(s->cache, key, load_model, free_model, &c, &hit, &st, lerr);
        if (!s->model[k]) {
            snprintf(report->failed_slot, sizeof report->failed_slot, "%s", c.slot);
            ug_errf(err, "%s", lerr);
            set_free(s);
            return st > 0 && st <= UR_ASSET_NOMEM ? st : UR_ASSET_NOMEM;
        }
        report->cache_hits += hit;
        report->cache_misses += !hit;
        const model_value *m = ur_cache_entry_value(s->model[k]);
        report->model[k].vertices = m->mesh.vertex_count;
        report->model[k].triangles = m->mesh.index_count / 3;
        report->model[k].degenerate = m->info.degenerate;
        memcpy(report->model[k].lo, m->lo, sizeof m->lo);
        memcpy(report->model[k].hi, m->hi, sizeof m->hi);
        model_warnings(report, c.slot, k, m, pm->up_y);
    }
    *out = s;
    return UR_ASSET_OK;
}

ur_assetset *ur_assetset_retain(ur_assetset *s)
{
    if (s) __atomic_add_fetch(&s->refs, 1, __ATOMIC_RELAXED);
    return s;
}

void ur_assetset_release(ur_assetset *s)
{
    if (s && __atomic_sub_fetch(&s->refs, 1, __ATOMIC_ACQ_REL) == 0) set_free(s);
}

const char *ur_assetset_id(const ur_assetset *s)
{
    return s ? s->id : NULL;
}

const ur_pack *ur_assetset_pack(const ur_assetset *s)
{
    return s ? &s->pack : NULL;
}

int ur_assetset_image(const ur_assetset *s, int i, ug_image *img)
{
    if (img) memset(img, 0, sizeof *img);
    if (!s || i < 0 || i >= UR_PACK_TEXTURES || !s->tex[i]) return 0;
    const tex_value *t = ur_cache_entry_value(s->tex[i]);
    if (img) *img = t->img;
    return 1;
}

int ur_assetset_model(const ur_assetset *s, int k, const float **vertices, int *vertex_count,
                      const uint32_t **indices, int *index_count)
{
    if (!s || k < 0 || k >= UR_PACK_MODELS || !s->model[k]) return 0;
    const model_value *m = ur_cache_entry_value(s->model[k]);
    if (vertices) *vertices = m->mesh.data;
    if (vertex_count) *vertex_count = m->mesh.vertex_count;
    if (indices) *indices = m->mesh.indices;
    if (index_count) *index_count = m->mesh.index_count;
    return 1;
}

const ur_mips *ur_assetset_mips(const ur_assetset *s, int i)
{
    if (!s || i < 0 || i >= UR_PACK_TEXTURES || !s->tex[i]) return NULL;
    return &((const tex_value *)ur_cache_entry_value(s->tex[i]))->mips;
}

const ur_mesh *ur_assetset_mesh(const ur_assetset *s, int k)
{
    if (!s || k < 0 || k >= UR_PACK_MODELS || !s->model[k]) return NULL;
    return &((const model_value *)ur_cache_entry_value(s->model[k]))->mesh;
}
