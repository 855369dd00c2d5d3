/*
 * ur_pack.c - the asset pack document: parsing and validation with cJSON,
 * canonical JSON written by hand, the id (ur_pack.h, docs/assets.md).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "uc_constants.h"   /* the kind names, model slots (assets/constants.json) */
#include "ug.h"
#include "ug_fmt.h"     /* the canonical float text of recipes, shared */
#include "ur_pack.h"

static const char *const texture_names[UR_PACK_TEXTURES] = {"moss", "soil", "rock",
                                                            "bark", "leaf_bush", "leaf_shrub"};
static const char *const model_names[UR_PACK_MODELS] = UC_KIND_NAMES;   /* assets/constants.json */
_Static_assert(UR_PACK_MODELS == UC_KIND_COUNT, "a pack has a model slot per foliage kind");
#define TEXTURE_LIST "moss, soil, rock, bark, leaf_bush, leaf_shrub"
#define MODEL_LIST UC_KIND_SAPLING_NAME ", " UC_KIND_BUSH_NAME ", " UC_KIND_SHRUB_NAME ", " UC_KIND_TREE_NAME

void ur_pack_init(ur_pack *p)
{
    memset(p, 0, sizeof *p);
    for (int k = 0; k < UR_PACK_MODELS; k++) p->model[k].scale = 1.0f;
}

const char *ur_pack_texture_name(int i)
{
    return i >= 0 && i < UR_PACK_TEXTURES ? texture_names[i] : NULL;
}

const char *ur_pack_model_name(int k)
{
    return k >= 0 && k < UR_PACK_MODELS ? model_names[k] : NULL;
}

int ur_pack_texture_index(const char *name)
{
    for (int i = 0; name && i < UR_PACK_TEXTURES; i++)
        if (!strcmp(name, texture_names[i])) return i;
    return -1;
}

int ur_pack_model_index(const char *name)
{
    for (int k = 0; name && k < UR_PACK_MODELS; k++)
        if (!strcmp(name, model_names[k])) return k;
    return -1;
}

int ur_pack_texture_needs_alpha(int i)
{
    return i == 4 || i == 5;
}

int ur_pack_is_id(const char *s)
{
    if (!s) return 0;
    for (int i = 0; i < UR_FILE_ID_LEN; i++)
        if (!((s[i] >= '0' && s[i] <= '9') || (s[i] >= 'a' && s[i] <= 'f'))) return 0;
    return s[UR_FILE_ID_LEN] == 0;
}

int ur_pack_is_empty(const ur_pack *p)
{
    for (int i = 0; i < UR_PACK_TEXTURES; i++)
        if (p->texture[i][0]) return 0;
    for (int k = 0; k < UR_PACK_MODELS; k++)
        if (p->model[k].file[0]) return 0;
    return 1;
}

static const char *json_type(const cJSON *v)
{
    if (cJSON_IsObject(v)) return "an object";
    if (cJSON_IsArray(v)) return "an array";
    if (cJSON_IsString(v)) return "a string";
    if (cJSON_IsNumber(v)) return "a number";
    if (cJSON_IsBool(v)) return "a boolean";
    if (cJSON_IsNull(v)) return "null";
    return "something else";
}

/* A key seen twice in one object. */
static const char *duplicate_key(const cJSON *obj)
{
    for (const cJSON *a = obj->child; a; a = a->next)
        for (const cJSON *b = obj->child; b != a; b = b->next)
            if (a->string && b->string && !strcmp(a->string, b->string)) return a->string;
    return NULL;
}

static ug_status check_object(const cJSON *v, const char *path, char *err)
{
    if (!cJSON_IsObject(v)) {
        ug_errf(err, "%s: expected an object, got %s", path, json_type(v));
        return UG_ERR_INVALID;
    }
    const char *dup = duplicate_key(v);
    if (dup) {
        ug_errf(err, "%s%s%.64s: duplicate key", path, *path ? "." : "", dup);
        return UG_ERR_INVALID;
    }
    return UG_OK;
}

static ug_status read_id(const cJSON *v, const char *path, char out[UR_FILE_ID_LEN + 1], char *err)
{
    if (!cJSON_IsString(v) || !v->valuestring) {
        ug_errf(err, "%s: expected a file id (a string of 64 lowercase hex digits), got %s", path, json_type(v));
        return UG_ERR_INVALID;
    }
    if (!ur_pack_is_id(v->valuestring)) {
        ug_errf(err, "%s: expected a file id (64 lowercase hex digits: the SHA-256 the upload answered), got \"%.80s\"",
                path, v->valuestring);
        return UG_ERR_INVALID;
    }
    memcpy(out, v->valuestring, UR_FILE_ID_LEN + 1);
    return UG_OK;
}

static ug_status read_model(const cJSON *v, const char *path, ur_pack_model *m, char *err)
{
    ug_status s = check_object(v, path, err);
    if (s != UG_OK) return s;
    int have_file = 0;
    char sub[160];
    for (const cJSON *c = v->child; c; c = c->next) {
        snprintf(sub, sizeof sub, "%.80s.%.40s", path, c->string);
        if (!strcmp(c->string, "file")) {
            if ((s = read_id(c, sub, m->file, err)) != UG_OK) return s;
            have_file = 1;
        } else if (!strcmp(c->string, "up")) {
            if (!cJSON_IsString(c) || !c->valuestring || (strcmp(c->valuestring, "y") && strcmp(c->valuestring, "z"))) {
                if (cJSON_IsString(c) && c->valuestring)
                    ug_errf(err, "%s: expected \"y\" or \"z\", got \"%.40s\"", sub, c->valuestring);
                else
                    ug_errf(err, "%s: expected \"y\" or \"z\", got %s", sub, json_type(c));
                return UG_ERR_INVALID;
            }
            m->up_y = c->valuestring[0] == 'y';
        } else if (!strcmp(c->string, "scale")) {
            double d = cJSON_IsNumber(c) ? c->valuedouble : NAN;
            float f = isfinite(d) && fabs(d) < 1e30 ? (float)d : NAN;
            if (!(f >= UR_PACK_SCALE_MIN && f <= UR_PACK_SCALE_MAX)) {
                if (cJSON_IsNumber(c))
                    ug_errf(err, "%s: expected a number in [0.0001, 10000], got %.9g", sub, d);
                else
                    ug_errf(err, "%s: expected a number in [0.0001, 10000], got %s", sub, json_type(c));
                return UG_ERR_INVALID;
            }
            m->scale = f;
        } else {
            ug_errf(err, "%s: unknown key (a model has \"file\", \"up\", \"scale\")", sub);
            return UG_ERR_INVALID;
        }
    }
    if (!have_file) {
        ug_errf(err, "%s.file: missing (the id of an uploaded OBJ model)", path);
        return UG_ERR_INVALID;
    }
    return UG_OK;
}

static ug_status parse_root(const cJSON *root, ur_pack *p, char *err)
{
    if (!cJSON_IsObject(root)) {
        ug_errf(err, "pack: expected a JSON object at the top level, got %s", json_type(root));
        return UG_ERR_INVALID;
    }
    ug_status s = check_object(root, "", err);
    if (s != UG_OK) return s;
    char path[96];
    for (const cJSON *sec = root->child; sec; sec = sec->next) {
        int tex = !strcmp(sec->string, "textures");
        if (!tex && strcmp(sec->string, "models")) {
            ug_errf(err, "%.64s: unknown key (a pack has \"textures\" and \"models\")", sec->string);
            return UG_ERR_INVALID;
        }
        if ((s = check_object(sec, sec->string, err)) != UG_OK) return s;
        for (const cJSON *c = sec->child; c; c = c->next) {
            snprintf(path, sizeof path, "%s.%.64s", sec->string, c->string);
            if (tex) {
                int i = ur_pack_texture_index(c->string);
                if (i < 0) {
                    ug_errf(err, "%s: unknown texture slot (the slots: " TEXTURE_LIST ")", path);
                    return UG_ERR_INVALID;
                }
                if ((s = read_id(c, path, p->texture[i], err)) != UG_OK) return s;
            } else {
                int k = ur_pack_model_index(c->string);
                if (k < 0) {
                    ug_errf(err, "%s: unknown model slot (the slots: " MODEL_LIST ")", path);
                    return UG_ERR_INVALID;
                }
                if ((s = read_model(c, path, &p->model[k], err)) != UG_OK) return s;
            }
        }
    }
    return UG_OK;
}

ug_status ur_pack_parse(const char *json, size_t len, ur_pack *out, char *err)
{
    if (!out) {
        ug_errf(err, "pack: no output");
        return UG_ERR_INVALID;
    }
    ur_pack_init(out);
    if (!json && len) {
        ug_errf(err, "pack: no input");
        return UG_ERR_INVALID;
    }
    if (len > UR_PACK_MAX_BYTES) {
        ug_errf(err, "pack: %zu bytes, the limit is %u bytes", len, (unsigned)UR_PACK_MAX_BYTES);
        return UG_ERR_LIMIT;
    }
    if (!json) json = "";
    const char *nul = memchr(json, '\0', len);
    if (nul) {
        ug_errf(err, "pack: invalid JSON (NUL byte at offset %zu)", (size_t)(nul - json));
        return UG_ERR_FORMAT;
    }
    const char *end = NULL;
    cJSON *root = cJSON_ParseWithLengthOpts(json, len, &end, 0);
    if (!root) {
        /* cJSON_GetErrorPtr is process-global (not thread-safe): no offset */
        ug_errf(err, "pack: invalid JSON");
        return UG_ERR_FORMAT;
    }
    for (const char *q = end; q && q < json + len; q++)
        if (*q != ' ' && *q != '\t' && *q != '\n' && *q != '\r') {
            cJSON_Delete(root);
            ug_errf(err, "pack: invalid JSON (trailing data at offset %zu)", (size_t)(q - json));
            return UG_ERR_FORMAT;
        }
    ur_pack p;
    ur_pack_init(&p);
    ug_status s = parse_root(root, &p, err);
    cJSON_Delete(root);
    if (s == UG_OK) *out = p;
    return s;
}

ug_status ur_pack_validate(const ur_pack *p, char *err)
{
    if (!p) {
        ug_errf(err, "pack: no pack");
        return UG_ERR_INVALID;
    }
    for (int i = 0; i < UR_PACK_TEXTURES; i++)
        if (p->texture[i][0] && !ur_pack_is_id(p->texture[i])) {
            ug_errf(err, "textures.%s: expected a file id (64 lowercase hex digits)", texture_names[i]);
            return UG_ERR_INVALID;
        }
    for (int k = 0; k < UR_PACK_MODELS; k++) {
        const ur_pack_model *m = &p->model[k];
        if (!m->file[0]) continue;
        if (!ur_pack_is_id(m->file)) {
            ug_errf(err, "models.%s.file: expected a file id (64 lowercase hex digits)", model_names[k]);
            return UG_ERR_INVALID;
        }
        if (m->up_y != 0 && m->up_y != 1) {
            ug_errf(err, "models.%s.up: expected \"y\" or \"z\"", model_names[k]);
            return UG_ERR_INVALID;
        }
        if (!(m->scale >= UR_PACK_SCALE_MIN && m->scale <= UR_PACK_SCALE_MAX)) {
            ug_errf(err, "models.%s.scale: expected a number in [0.0001, 10000], got %.9g", model_names[k],
                    (double)m->scale);
            return UG_ERR_INVALID;
        }
    }
    return UG_OK;
}

char *ur_pack_to_json(const ur_pack *p)
{
    if (ur_pack_validate(p, NULL) != UG_OK) return NULL;
    /* at most 6 * 80 + 4 * 120 + 40 bytes */
    size_t cap = 2048, o = 0;
    char *s = malloc(cap);
    if (!s) return NULL;
#define PUT(...) (o += (size_t)snprintf(s + o, cap - o, __VA_ARGS__))
    PUT("{\"textures\":{");
    int n = 0;
    for (int i = 0; i < UR_PACK_TEXTURES; i++)
        if (p->texture[i][0]) PUT("%s\"%s\":\"%s\"", n++ ? "," : "", texture_names[i], p->texture[i]);
    PUT("},\"models\":{");
    n = 0;
    for (int k = 0; k < UR_PACK_MODELS; k++) {
        const ur_pack_model *m = &p->model[k];
        if (!m->file[0]) continue;
        char num[32];
        ug__fmt_float(m->scale, num);
        PUT("%s\"%s\":{\"file\":\"%s\",\"up\":\"%s\",\"scale\":%s}", n++ ? "," : "", model_names[k], m->file,
            m->up_y ? "y" : "z", num);
    }
    PUT("}}");
#undef PUT
    return s;
}

int ur_pack_id(const ur_pack *p, char out[65])
{
    out[0] = 0;
    char *j = ur_pack_to_json(p);
    if (!j) return -1;
    ug_sha256_hex(j, strlen(j), out);
    free(j);
    return 0;
}
