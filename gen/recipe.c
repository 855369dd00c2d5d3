/* recipe.c - the recipe's field table and everything derived from it:
 * JSON parsing, validation, canonical JSON output, the content id and the
 * markdown documentation (docs/recipe.md). One row per field: adding a
 * parameter to ug_recipe means adding one row here.
 *
 * Numbers are written with the fewest significant digits that read back as
 * the same float32 (glibc's correctly rounded printf/strtof), so the JSON of
 * a recipe, and hence its id, is canonical.
 */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "uc_constants.h"   /* the kind names (assets/constants.json) */
#include "ug.h"
#include "ug_fmt.h"

typedef enum ftype { F_FLOAT, F_INT, F_CHANNEL, F_AXES, F_OUTSIDE } ftype;
typedef enum fcheck { C_NONE, C_MINMAX, C_BOUNDS } fcheck;

typedef struct field {
    const char *path;   /* dotted JSON path */
    ftype type;
    int count;          /* 1 = scalar, else a JSON array of exactly this many */
    size_t offset;      /* into ug_recipe */
    double min, max;    /* inclusive range of each element (numbers) */
    fcheck check;       /* cross-element constraint */
    const char *unit;   /* "" when dimensionless */
    const char *doc;
} field;

#define OFF(m) offsetof(ug_recipe, m)

#define FBM_FIELDS(prefix, m, what)                                                           \
    {prefix ".octaves", F_INT, 1, OFF(m.octaves), 1, 12, C_NONE, "",                          \
     "number of octaves of " what},                                                           \
    {prefix ".frequency", F_FLOAT, 1, OFF(m.frequency), 0, 1000, C_NONE, "1/m",               \
     "frequency of the first octave of " what},                                               \
    {prefix ".lacunarity", F_FLOAT, 1, OFF(m.lacunarity), 1, 16, C_NONE, "",                  \
     "frequency multiplier per octave of " what},                                             \
    {prefix ".persistence", F_FLOAT, 1, OFF(m.persistence), 0, 2, C_NONE, "",                 \
     "amplitude multiplier per octave of " what}

#define FOLIAGE_FIELDS(k, name)                                                               \
    {"foliage." name ".density", F_FLOAT, 1, OFF(foliage[k].density), 0, 10000, C_NONE,       \
     "1/m^2", "instances per square metre before the noise and channel multipliers"},         \
    FBM_FIELDS("foliage." name ".noise", foliage[k].noise,                                    \
               "the density noise (Perlin fbm; density *= 0.5 fbm + 0.5)"),                   \
    {"foliage." name ".channel", F_CHANNEL, 1, OFF(foliage[k].channel), 0, 0, C_NONE, "",     \
     "scene-map channel C multiplying the density by gain * C^2 + bias (none: 1)"},           \
    {"foliage." name ".channel_gain", F_FLOAT, 1, OFF(foliage[k].channel_gain), 0, 100,       \
     C_NONE, "", "gain of the channel multiplier"},                                           \
    {"foliage." name ".channel_bias", F_FLOAT, 1, OFF(foliage[k].channel_bias), 0, 100,       \
     C_NONE, "", "bias of the channel multiplier"},                                           \
    {"foliage." name ".scale", F_FLOAT, 2, OFF(foliage[k].scale), 0.001, 100, C_MINMAX, "",   \
     "uniform scale drawn from [min, max]"},                                                  \
    {"foliage." name ".stretch", F_FLOAT, 2, OFF(foliage[k].stretch), 0.001, 100, C_MINMAX,   \
     "", "extra height stretch drawn from [min, max]"},                                       \
    {"foliage." name ".limit", F_INT, 1, OFF(foliage[k].limit), 0, UG_MAX_INSTANCES, C_NONE,  \
     "", "at most this many instances are kept (a random subset), 0 = no limit"},             \
    {"foliage." name ".bounds", F_FLOAT, 4, OFF(foliage[k].bounds), -1000, 1000, C_BOUNDS,    \
     "m", "area scattered over: [x0, y0, x1, y1], x0 < x1, y0 < y1 (may reach past extent)"}, \
    {"foliage." name ".chunks", F_INT, 2, OFF(foliage[k].chunks), 1, 1000, C_NONE, "",        \
     "sampling chunks along x and y"}

/* World-only rows (ug_world_recipe, paths "world."): left out of the
 * canonical JSON while they hold their defaults (is_optional), so recipes
 * that do not set them keep their canonical JSON and id. */
#define WORLD_FOLIAGE_FIELDS(k, name)                                                         \
    {"world.foliage." name ".size", F_FLOAT, 1, OFF(world.foliage[k].size), 0.001, 1000,      \
     C_NONE, "m", "size of the model at scale 1; an instance's size is size * scale * "       \
     "stretch (level thinning)"},                                                             \
    {"world.foliage." name ".spacing", F_FLOAT, 1, OFF(world.foliage[k].spacing), 0, 1000,    \
     C_NONE, "m", "0: chunk sampling; else one candidate per cell of a world-aligned "        \
     "jittered grid of this side, kept with probability density * spacing^2 (in worlds it "   \
     "replaces limit and bounds)"},                                                           \
    {"world.foliage." name ".min_distance", F_FLOAT, 1, OFF(world.foliage[k].min_distance),   \
     0, 1000, C_NONE, "m", "jittered grid: minimum distance between instances, <= spacing"}

static const field fields[] = {
    {"extent", F_FLOAT, 2, OFF(extent), 1, 1000, C_NONE, "m", "size of the square along x and y"},
    {"grid", F_INT, 2, OFF(grid), 2, UG_MAX_GRID, C_NONE, "",
     "grid samples along x and y (height, variant and leaf-layer maps)"},
    {"map.axes", F_AXES, 1, OFF(map.axes), 0, 0, C_NONE, "",
     "how the scene map lies on the square: top-down (column = +x, top row = far edge y = extent; "
     "corner (0, 0) bottom-left) or row-x (row from the top = +x, column = +y; corner (0, 0) top-left)"},
    {"height.base.channel", F_CHANNEL, 1, OFF(base.channel), 0, 0, C_NONE, "",
     "scene-map channel C of the base height"},
    {"height.base.amplitude", F_FLOAT, 1, OFF(base.amplitude), -100, 100, C_NONE, "m",
     "base = amplitude * C^2"},
    {"height.detail.amplitude", F_FLOAT, 1, OFF(detail.amplitude), -100, 100, C_NONE, "m",
     "detail = amplitude * fbm + offset"},
    {"height.detail.offset", F_FLOAT, 1, OFF(detail.offset), -100, 100, C_NONE, "m",
     "offset of the detail term"},
    FBM_FIELDS("height.detail.noise", detail.noise, "the detail noise (value fbm)"),
    {"height.rocks.amplitude", F_FLOAT, 1, OFF(rocks.amplitude), -100, 100, C_NONE, "m",
     "rocks = amplitude * fractal sum of rock(p)"},
    FBM_FIELDS("height.rocks.octaves", rocks.octaves, "the fractal sum of rock(p)"),
    {"height.rocks.rock_gain", F_FLOAT, 1, OFF(rocks.rock_gain), 0, 100, C_NONE, "",
     "rock(p) = rock_gain * rockiness * ridges (Worley, Manhattan)"},
    FBM_FIELDS("height.rocks.mask", rocks.mask, "the rockiness mask (value fbm)"),
    {"height.rocks.mask_threshold", F_FLOAT, 1, OFF(rocks.mask_threshold), -2, 2, C_NONE, "",
     "rockiness = min(1, mask_gain * max(0, fbm - mask_threshold))"},
    {"height.rocks.mask_gain", F_FLOAT, 1, OFF(rocks.mask_gain), 0, 1000, C_NONE, "",
     "gain of the rockiness mask"},
    {"variant.channel", F_CHANNEL, 1, OFF(variant.channel), 0, 0, C_NONE, "",
     "scene-map channel C of the variant (moss -> needle soil)"},
    {"variant.channel_gain", F_FLOAT, 1, OFF(variant.channel_gain), -10, 10, C_NONE, "",
     "variant = clamp(channel_gain * C^2 + noise_amp * fbm + offset, 0, 1)^2"},
    {"variant.noise_amp", F_FLOAT, 1, OFF(variant.noise_amp), -10, 10, C_NONE, "",
     "amplitude of the variant noise"},
    {"variant.offset", F_FLOAT, 1, OFF(variant.offset), -10, 10, C_NONE, "",
     "offset of the variant"},
    FBM_FIELDS("variant.noise", variant.noise, "the variant noise (value fbm)"),
    {"leaf_layer.min", F_FLOAT, 1, OFF(leaf_layer.min), 0, 10, C_NONE, "m",
     "leaf layer = ground + min + range * (0.5 fbm + 0.5)"},
    {"leaf_layer.range", F_FLOAT, 1, OFF(leaf_layer.range), 0, 10, C_NONE, "m",
     "range of the leaf layer's height above the ground"},
    FBM_FIELDS("leaf_layer.noise", leaf_layer.noise, "the leaf-layer noise (value fbm)"),
    FOLIAGE_FIELDS(UG_SAPLING, UC_KIND_SAPLING_NAME),
    FOLIAGE_FIELDS(UG_BUSH, UC_KIND_BUSH_NAME),
    FOLIAGE_FIELDS(UG_SHRUB, UC_KIND_SHRUB_NAME),
    FOLIAGE_FIELDS(UG_TREE, UC_KIND_TREE_NAME),
    {"world.map.extent", F_FLOAT, 2, OFF(world.map.extent), 0, 1e7, C_NONE, "m",
     "worlds: the scene map covers [0, extent[0]] x [0, extent[1]]; 0 = the recipe's extent"},
    {"world.map.outside", F_OUTSIDE, 1, OFF(world.map.outside), 0, 0, C_NONE, "",
     "worlds: what lies outside the map (clamp: the edge texels, repeat, mirror, procedural: "
     "noise for r, g, b)"},
    {"world.map.blend", F_FLOAT, 1, OFF(world.map.blend), 0, 100000, C_NONE, "m",
     "procedural: the map's edge fades into the noise over this distance"},
    {"world.map.mean", F_FLOAT, 3, OFF(world.map.mean), 0, 1, C_NONE, "",
     "procedural: mean of r, g, b"},
    {"world.map.amplitude", F_FLOAT, 3, OFF(world.map.amplitude), 0, 2, C_NONE, "",
     "procedural: r, g, b = clamp(mean + amplitude * fbm, 0, 1)"},
    FBM_FIELDS("world.map.noise", world.map.noise, "the procedural map noise (value fbm)"),
    {"world.lod.min_samples", F_FLOAT, 1, OFF(world.lod_min_samples), 0, 1000, C_NONE, "",
     "at level L >= 1 an instance survives when its size >= min_samples * the level's sample "
     "spacing"},
    WORLD_FOLIAGE_FIELDS(UG_SAPLING, UC_KIND_SAPLING_NAME),
    WORLD_FOLIAGE_FIELDS(UG_BUSH, UC_KIND_BUSH_NAME),
    WORLD_FOLIAGE_FIELDS(UG_SHRUB, UC_KIND_SHRUB_NAME),
    WORLD_FOLIAGE_FIELDS(UG_TREE, UC_KIND_TREE_NAME),
};
#define NFIELDS (sizeof fields / sizeof fields[0])

#define RECIPE_VERSION 1

static const char *const channel_names[] = {"none", "red", "green", "blue", "alpha"};
static const char *const axes_names[] = {"top-down", "row-x"};

/* The names of an enumerated field's values (channel, axes); NULL for numbers. */
static const char *const *enum_names(const field *f, int *count)
{
    if (f->type == F_CHANNEL) {
        *count = UG_CH_ALPHA + 1;
        return channel_names;
    }
    if (f->type == F_AXES) {
        *count = UG_AXES_ROW_X + 1;
        return axes_names;
    }
    *count = 0;
    return NULL;
}

static const char *const outside_names[UG_OUTSIDE_COUNT] = {"clamp", "repeat", "mirror", "procedural"};

/* World-only fields: optional in the canonical JSON. */
static int is_optional(const field *f) { return !strncmp(f->path, "world.", 6); }

/* ------------------------------------------------------------ access */

static float *fptr(ug_recipe *r, const field *f, int i)
{
    return (float *)(void *)((char *)r + f->offset) + i;
}
static int *iptr(ug_recipe *r, const field *f, int i)
{
    return (int *)(void *)((char *)r + f->offset) + i;
}
static ug_channel *cptr(ug_recipe *r, const field *f)
{
    return (ug_channel *)(void *)((char *)r + f->offset);
}
static float fget(const ug_recipe *r, const field *f, int i)
{
    return *fptr((ug_recipe *)(uintptr_t)r, f, i);
}
static int iget(const ug_recipe *r, const field *f, int i)
{
    return *iptr((ug_recipe *)(uintptr_t)r, f, i);
}
static ug_channel cget(const ug_recipe *r, const field *f)
{
    return *cptr((ug_recipe *)(uintptr_t)r, f);
}
static ug_axes *aptr(ug_recipe *r, const field *f)
{
    return (ug_axes *)(void *)((char *)r + f->offset);
}
/* The value of an enumerated field as an index into enum_names. */
static int eget(const ug_recipe *r, const field *f)
{
    return f->type == F_AXES ? (int)*aptr((ug_recipe *)(uintptr_t)r, f) : (int)cget(r, f);
}


static void fmt_range(const field *f, char *out, size_t n)
{
    int ne;
    const char *const *names = enum_names(f, &ne);
    if (names) {
        size_t at = 0;
        for (int i = 0; i < ne && at < n; i++)
            at += (size_t)snprintf(out + at, n - at, "%s%s", i ? ", " : "", names[i]);
        return;
    }
    if (f->type == F_OUTSIDE) {
        snprintf(out, n, "clamp, repeat, mirror, procedural");
        return;
    }
    char a[32], b[32];
    if (f->type == F_INT) {
        snprintf(out, n, "[%d, %d]", (int)f->min, (int)f->max);
        return;
    }
    ug__fmt_float((float)f->min, a);
    ug__fmt_float((float)f->max, b);
    snprintf(out, n, "[%s, %s]", a, b);
}

/* "foliage.tree.bounds[2]" or the plain path for scalars. */
static void elem_name(const field *f, int i, char *out, size_t n)
{
    if (f->count == 1)
        snprintf(out, n, "%s", f->path);
    else
        snprintf(out, n, "%s[%d]", f->path, i);
}

/* ------------------------------------------------------------ validate */

static ug_status check_element(const ug_recipe *r, const field *f, int i, char *err)
{
    char name[96], range[64];
    elem_name(f, i, name, sizeof name);
    fmt_range(f, range, sizeof range);
    if (f->type == F_FLOAT) {
        float v = fget(r, f, i);
        if (!isfinite(v)) {
            ug_errf(err, "%s: expected a finite number in %s", name, range);
            return UG_ERR_INVALID;
        }
        if ((double)v < (double)(float)f->min || (double)v > (double)(float)f->max) {
            char got[32];
            ug__fmt_float(v, got);
            ug_errf(err, "%s: expected a number in %s, got %s", name, range, got);
            return UG_ERR_INVALID;
        }
    } else if (f->type == F_INT) {
        int v = iget(r, f, i);
        if (v < (int)f->min || v > (int)f->max) {
            ug_errf(err, "%s: expected an integer in %s, got %d", name, range, v);
            return UG_ERR_INVALID;
        }
    } else if (f->type == F_OUTSIDE) {
        int v = iget(r, f, 0);
        if (v < 0 || v >= UG_OUTSIDE_COUNT) {
            ug_errf(err, "%s: expected one of %s, got %d", name, range, v);
            return UG_ERR_INVALID;
        }
    } else {
        int ne, c = eget(r, f);
        enum_names(f, &ne);
        if (c < 0 || c >= ne) {
            ug_errf(err, "%s: expected one of %s, got %d", name, range, c);
            return UG_ERR_INVALID;
        }
    }
    return UG_OK;
}

static ug_status check_field(const ug_recipe *r, const field *f, char *err)
{
    for (int i = 0; i < f->count; i++) {
        ug_status s = check_element(r, f, i, err);
        if (s != UG_OK)
            return s;
    }
    char a[32], b[32];
    if (f->check == C_MINMAX && fget(r, f, 0) > fget(r, f, 1)) {
        ug__fmt_float(fget(r, f, 0), a);
        ug__fmt_float(fget(r, f, 1), b);
        ug_errf(err, "%s: expected [min, max] with min <= max, got [%s, %s]", f->path, a, b);
        return UG_ERR_INVALID;
    }
    if (f->check == C_BOUNDS) {
        for (int axis = 0; axis < 2; axis++) {
            float lo = fget(r, f, axis), hi = fget(r, f, axis + 2);
            if (lo >= hi) {
                ug__fmt_float(lo, a);
                ug__fmt_float(hi, b);
                ug_errf(err, "%s: expected %s0 < %s1, got %s0 = %s, %s1 = %s", f->path,
                        axis ? "y" : "x", axis ? "y" : "x", axis ? "y" : "x", a,
                        axis ? "y" : "x", b);
                return UG_ERR_INVALID;
            }
        }
    }
    return UG_OK;
}

/* The most points one kind can draw: each chunk draws floor(e + U) <= e + 1
 * with e <= density * chunk area * max multiplier (density noise <= 1). */
static double max_points(const ug_foliage_recipe *f)
{
    double mult = 1.0;
    if (f->channel != UG_CH_NONE)
        mult = (double)f->channel_gain + (double)f->channel_bias;
    double area = ((double)f->bounds[2] - (double)f->bounds[0]) *
                  ((double)f->bounds[3] - (double)f->bounds[1]);
    return (double)f->density * area * mult + (double)f->chunks[0] * (double)f->chunks[1];
}

ug_status ug_recipe_validate(const ug_recipe *r, char *err)
{
    if (!r) {
        ug_errf(err, "recipe: no recipe");
        return UG_ERR_INVALID;
    }
    for (size_t k = 0; k < NFIELDS; k++) {
        ug_status s = check_field(r, &fields[k], err);
        if (s != UG_OK)
            return s;
    }
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        double n = max_points(&r->foliage[k]);
        if (n > (double)UG_MAX_INSTANCES) {
            ug_errf(err,
                    "foliage.%s: up to %.0f instances could be drawn (density * bounds area * "
                    "(channel_gain + channel_bias) + chunks[0] * chunks[1]), the limit is %d",
                    ug_kind_name((ug_kind)k), ceil(n), UG_MAX_INSTANCES);
            return UG_ERR_LIMIT;
        }
    }
    return UG_OK;
}

/* ------------------------------------------------------------ parse */

static const char *json_type(const cJSON *v)
{
    if (cJSON_IsNumber(v))
        return "a number";
    if (cJSON_IsString(v))
        return "a string";
    if (cJSON_IsBool(v))
        return "a boolean";
    if (cJSON_IsNull(v))
        return "null";
    if (cJSON_IsArray(v))
        return "an array";
    return "an object";
}

static void fmt_got(const cJSON *v, char *out, size_t n)
{
    if (cJSON_IsNumber(v))
        snprintf(out, n, "%.9g", v->valuedouble);
    else if (cJSON_IsString(v))
        snprintf(out, n, "\"%.40s\"%s", v->valuestring,
                 strlen(v->valuestring) > 40 ? "..." : "");
    else
        snprintf(out, n, "%s", json_type(v));
}

static ug_status parse_element(ug_recipe *r, const field *f, int i, const cJSON *v, char *err)
{
    char name[96], range[64], got[64];
    elem_name(f, i, name, sizeof name);
    fmt_range(f, range, sizeof range);
    fmt_got(v, got, sizeof got);
    int ne;
    const char *const *names = enum_names(f, &ne);
    if (names) {
        if (cJSON_IsString(v))
            for (int c = 0; c < ne; c++)
                if (!strcmp(v->valuestring, names[c])) {
                    if (f->type == F_AXES)
                        *aptr(r, f) = (ug_axes)c;
                    else
                        *cptr(r, f) = (ug_channel)c;
                    return UG_OK;
                }
        ug_errf(err, "%s: expected one of %s, got %s", name, range, got);
        return UG_ERR_INVALID;
    }
    if (f->type == F_OUTSIDE) {
        if (cJSON_IsString(v))
            for (int c = 0; c < UG_OUTSIDE_COUNT; c++)
                if (!strcmp(v->valuestring, outside_names[c])) {
                    *iptr(r, f, 0) = c;
                    return UG_OK;
                }
        ug_errf(err, "%s: expected one of %s, got %s", name, range, got);
        return UG_ERR_INVALID;
    }
    const char *what = f->type == F_INT ? "an integer" : "a number";
    if (!cJSON_IsNumber(v)) {
        ug_errf(err, "%s: expected %s in %s, got %s", name, what, range, got);
        return UG_ERR_INVALID;
    }
    double d = v->valuedouble;
    if (!isfinite(d)) {
        ug_errf(err, "%s: expected a finite number in %s", name, range);
        return UG_ERR_INVALID;
    }
    if (f->type == F_INT) {
        if (d != floor(d) || d < f->min || d > f->max) {
            ug_errf(err, "%s: expected an integer in %s, got %s", name, range, got);
            return UG_ERR_INVALID;
        }
        *iptr(r, f, i) = (int)d;
        return UG_OK;
    }
    float fv = (float)d;
    if ((double)fv < (double)(float)f->min || (double)fv > (double)(float)f->max) {
        ug_errf(err, "%s: expected a number in %s, got %s", name, range, got);
        return UG_ERR_INVALID;
    }
    *fptr(r, f, i) = fv;
    return UG_OK;
}

static ug_status parse_field(ug_recipe *r, const field *f, const cJSON *v, char *err)
{
    if (f->count == 1)
        return parse_element(r, f, 0, v, err);
    char range[64];
    fmt_range(f, range, sizeof range);
    const char *what = f->type == F_INT ? "integers" : "numbers";
    if (!cJSON_IsArray(v) || cJSON_GetArraySize(v) != f->count) {
        char got[64];
        if (cJSON_IsArray(v))
            snprintf(got, sizeof got, "an array of %d", cJSON_GetArraySize(v));
        else
            fmt_got(v, got, sizeof got);
        ug_errf(err, "%s: expected an array of %d %s in %s, got %s", f->path, f->count, what,
                range, got);
        return UG_ERR_INVALID;
    }
    int i = 0;
    for (const cJSON *e = v->child; e; e = e->next, i++) {
        ug_status s = parse_element(r, f, i, e, err);
        if (s != UG_OK)
            return s;
    }
    return UG_OK;
}

static int is_comment_key(const char *k)
{
    return !strcmp(k, "$comment") || !strcmp(k, "$schema");
}

/* Does any field live under `prefix.`? */
static int is_group(const char *path)
{
    size_t n = strlen(path);
    for (size_t k = 0; k < NFIELDS; k++)
        if (!strncmp(fields[k].path, path, n) && fields[k].path[n] == '.')
            return 1;
    return 0;
}

static ug_status parse_object(ug_recipe *r, const cJSON *obj, const char *prefix, int depth,
                              char *err)
{
    for (const cJSON *m = obj->child; m; m = m->next) {
        const char *key = m->string ? m->string : "";
        for (const cJSON *o = obj->child; o != m; o = o->next)
            if (o->string && !strcmp(o->string, key)) {
                ug_errf(err, "%s%s%.64s: duplicate key", prefix, *prefix ? "." : "", key);
                return UG_ERR_INVALID;
            }
        if (is_comment_key(key))
            continue;
        char path[128];
        int pn = snprintf(path, sizeof path, "%s%s%s", prefix, *prefix ? "." : "", key);
        if (pn < 0 || (size_t)pn >= sizeof path) {
            ug_errf(err, "%s%s%.64s...: unknown key", prefix, *prefix ? "." : "", key);
            return UG_ERR_INVALID;
        }
        if (depth == 0 && !strcmp(key, "version")) {
            if (!cJSON_IsNumber(m) || m->valuedouble != RECIPE_VERSION) {
                char got[64];
                fmt_got(m, got, sizeof got);
                ug_errf(err, "version: expected %d, got %s", RECIPE_VERSION, got);
                return UG_ERR_INVALID;
            }
            continue;
        }
        const field *f = NULL;
        for (size_t k = 0; k < NFIELDS && !f; k++)
            if (!strcmp(fields[k].path, path))
                f = &fields[k];
        if (f) {
            ug_status s = parse_field(r, f, m, err);
            if (s != UG_OK)
                return s;
        } else if (is_group(path)) {
            if (!cJSON_IsObject(m)) {
                char got[64];
                fmt_got(m, got, sizeof got);
                ug_errf(err, "%s: expected an object, got %s", path, got);
                return UG_ERR_INVALID;
            }
            ug_status s = parse_object(r, m, path, depth + 1, err);
            if (s != UG_OK)
                return s;
        } else {
            ug_errf(err, "%s: unknown key", path);
            return UG_ERR_INVALID;
        }
    }
    return UG_OK;
}

/* ------------------------------------------------------------ strict JSON
 *
 * cJSON is lenient: it takes leading zeros ("01"), "15." and "15.e1",
 * "\u0000" (which ends its C strings early), raw control characters and
 * bytes that are not UTF-8 inside strings. A recipe must be strict RFC 8259
 * JSON, checked here before cJSON sees it, without recursion: */

#define JSON_MAX_DEPTH 64   /* objects and arrays inside each other */

/* Length of the well-formed UTF-8 sequence at p (RFC 3629: no overlong
 * forms, no surrogates, nothing past U+10FFFF), 0 if it is not one. */
static size_t utf8_len(const unsigned char *p, size_t avail)
{
    unsigned c = p[0];
    size_t n = c < 0x80 ? 1 : (c >= 0xc2 && c <= 0xdf) ? 2 : (c >= 0xe0 && c <= 0xef) ? 3
                            : (c >= 0xf0 && c <= 0xf4) ? 4 : 0;
    if (!n || n > avail)
        return 0;
    for (size_t i = 1; i < n; i++)
        if ((p[i] & 0xc0) != 0x80)
            return 0;
    if (n == 3 && ((c == 0xe0 && p[1] < 0xa0) || (c == 0xed && p[1] > 0x9f)))
        return 0;
    if (n == 4 && ((c == 0xf0 && p[1] < 0x90) || (c == 0xf4 && p[1] > 0x8f)))
        return 0;
    return n;
}

static int hex4(const unsigned char *p, size_t avail, unsigned *out)
{
    if (avail < 4)
        return -1;
    unsigned v = 0;
    for (int i = 0; i < 4; i++) {
        unsigned c = p[i], d = c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10
                                : c >= 'A' && c <= 'F' ? c - 'A' + 10 : 16;
        if (d > 15)
            return -1;
        v = v * 16 + d;
    }
    *out = v;
    return 0;
}

/* A string from its opening quote: offset past the closing one, or 0 with
 * *why. Escapes are those of RFC 8259; \u0000 and unpaired surrogates are
 * refused too (a recipe's strings are text). */
static size_t json_string(const unsigned char *s, size_t len, size_t i, const char **why)
{
    for (i++; i < len;) {
        unsigned c = s[i];
        if (c == '"')
            return i + 1;
        if (c < 0x20) {
            *why = "raw control character in a string (escape it)";
            return 0;
        }
        if (c == '\\') {
            if (i + 1 >= len)
                break;
            unsigned e = s[i + 1];
            if (e != 'u') {
                if (!strchr("\"\\/bfnrt", (int)e) || !e) {
                    *why = "unknown escape in a string";
                    return 0;
                }
                i += 2;
                continue;
            }
            unsigned u;
            if (hex4(s + i + 2, len - i - 2, &u)) {
                *why = "\\u not followed by 4 hex digits";
                return 0;
            }
            i += 6;
            if (u == 0) {
                *why = "\\u0000 in a string";
                return 0;
            }
            if (u >= 0xdc00 && u <= 0xdfff) {
                *why = "unpaired low surrogate escape";
                return 0;
            }
            if (u >= 0xd800 && u <= 0xdbff) {
                unsigned lo;
                if (i + 1 >= len || s[i] != '\\' || s[i + 1] != 'u' || hex4(s + i + 2, len - i - 2, &lo) ||
                    lo < 0xdc00 || lo > 0xdfff) {
                    *why = "unpaired high surrogate escape";
                    return 0;
                }
                i += 6;
            }
            continue;
        }
        size_t n = utf8_len(s + i, len - i);
        if (!n) {
            *why = "invalid UTF-8 in a string";
            return 0;
        }
        i += n;
    }
    *why = "unterminated string";
    return 0;
}

/* A number (RFC 8259 6): offset past it, or 0 with *why. */
static size_t json_number(const unsigned char *s, size_t len, size_t i, const char **why)
{
#define DIGIT(k) ((k) < len && s[k] >= '0' && s[k] <= '9')
    if (i < len && s[i] == '-')
        i++;
    if (!DIGIT(i)) {
        *why = "a number needs a digit";
        return 0;
    }
    if (s[i] == '0') {
        i++;
        if (DIGIT(i)) {
            *why = "leading zero in a number";
            return 0;
        }
    } else {
        while (DIGIT(i))
            i++;
    }
    if (i < len && s[i] == '.') {
        i++;
        if (!DIGIT(i)) {
            *why = "a digit must follow the decimal point";
            return 0;
        }
        while (DIGIT(i))
            i++;
    }
    if (i < len && (s[i] == 'e' || s[i] == 'E')) {
        i++;
        if (i < len && (s[i] == '+' || s[i] == '-'))
            i++;
        if (!DIGIT(i)) {
            *why = "a digit must follow the exponent";
            return 0;
        }
        while (DIGIT(i))
            i++;
    }
    return i;
#undef DIGIT
}

ug_status ug_json_check_strict(const char *json, size_t len, char *err)
{
    const unsigned char *s = (const unsigned char *)(json ? json : "");
    char stack[JSON_MAX_DEPTH];   /* '{' or '[' */
    int depth = 0;
    /* what may come next: a value; a value or ']' (after '['); a key or
     * '}' (after '{'); a key (after ','); ':'; ',' or the container's end */
    enum { VALUE, VALUE_OR_END, KEY_OR_END, KEY, COLON, NEXT } want = VALUE;
    const char *why = NULL;
    size_t i = 0;
    int done = 0;
    while (!why) {
        while (i < len && (s[i] == ' ' || s[i] == '\t' || s[i] == '\n' || s[i] == '\r'))
            i++;
        if (i >= len)
            break;
        if (done) {
            why = "trailing data after the document";
            break;
        }
        unsigned c = s[i];
        if (want == COLON) {
            if (c != ':')
                why = "expected ':' after a key";
            i++;
            want = VALUE;
            continue;
        }
        if (want == NEXT) {
            char top = stack[depth - 1];
            if (c == ',') {
                want = top == '{' ? KEY : VALUE;
                i++;
            } else if (c == (top == '{' ? '}' : ']')) {
                depth--;
                i++;
                want = NEXT;
                done = depth == 0;
            } else {
                why = top == '{' ? "expected ',' or '}'" : "expected ',' or ']'";
            }
            continue;
        }
        if ((want == VALUE_OR_END && c == ']') || (want == KEY_OR_END && c == '}')) {
            depth--;
            i++;
            want = NEXT;
            done = depth == 0;
            continue;
        }
        if (want == KEY || want == KEY_OR_END) {
            if (c != '"') {
                why = "expected a string key";
                break;
            }
            size_t e = json_string(s, len, i, &why);
            if (!e)
                break;
            i = e;
            want = COLON;
            continue;
        }
        /* a value */
        if (c == '{' || c == '[') {
            if (depth == JSON_MAX_DEPTH) {
                why = "nested deeper than 64 levels";
                break;
            }
            stack[depth++] = (char)c;
            i++;
            want = c == '{' ? KEY_OR_END : VALUE_OR_END;
            continue;
        }
        size_t e = 0;
        if (c == '"')
            e = json_string(s, len, i, &why);
        else if (c == '-' || (c >= '0' && c <= '9'))
            e = json_number(s, len, i, &why);
        else if (len - i >= 4 && !memcmp(s + i, "true", 4))
            e = i + 4;
        else if (len - i >= 5 && !memcmp(s + i, "false", 5))
            e = i + 5;
        else if (len - i >= 4 && !memcmp(s + i, "null", 4))
            e = i + 4;
        else
            why = "expected a value";
        if (!e)
            break;
        i = e;
        want = NEXT;
        done = depth == 0;
        /* a literal or number runs into the next token only through a delimiter */
        if (i < len && ((s[i] >= 'a' && s[i] <= 'z') || (s[i] >= 'A' && s[i] <= 'Z') || s[i] == '.' ||
                        (s[i] >= '0' && s[i] <= '9') || s[i] == '+' || s[i] == '-'))
            why = c == '"' ? "expected ',' or the end after a string" : "malformed number or literal";
    }
    if (!why && !done)
        why = i >= len && len ? "unexpected end of the document" : "empty document";
    if (why) {
        ug_errf(err, "recipe: invalid JSON at offset %zu: %s", i < len ? i : len, why);
        return UG_ERR_FORMAT;
    }
    return UG_OK;
}

ug_status ug_recipe_parse(const char *json, size_t len, ug_recipe *out, char *err)
{
    if (!out) {
        ug_errf(err, "recipe: no output recipe");
        return UG_ERR_INVALID;
    }
    ug_recipe_default(out);
    if (!json && len) {
        ug_errf(err, "recipe: no input");
        return UG_ERR_INVALID;
    }
    if (len > UG_RECIPE_MAX_BYTES) {
        ug_errf(err, "recipe: %zu bytes, the limit is %u bytes", len,
                (unsigned)UG_RECIPE_MAX_BYTES);
        return UG_ERR_LIMIT;
    }
    if (!json)
        json = "";
    if (memchr(json, '\0', len)) {
        ug_errf(err, "recipe: invalid JSON (NUL byte at offset %zu)",
                (size_t)((const char *)memchr(json, '\0', len) - json));
        return UG_ERR_FORMAT;
    }
    ug_status strict = ug_json_check_strict(json, len, err);
    if (strict != UG_OK)
        return strict;
    const char *end = NULL;
    cJSON *root = cJSON_ParseWithLengthOpts(json, len, &end, 0);
    if (!root) {
        const char *at = cJSON_GetErrorPtr();
        size_t off = (at && at >= json && at <= json + len) ? (size_t)(at - json) : len;
        ug_errf(err, "recipe: invalid JSON near offset %zu", off);
        return UG_ERR_FORMAT;
    }
    for (const char *p = end; p && p < json + len; p++)
        if (*p != ' ' && *p != '\t' && *p != '\n' && *p != '\r') {
            cJSON_Delete(root);
            ug_errf(err, "recipe: invalid JSON (trailing data at offset %zu)",
                    (size_t)(p - json));
            return UG_ERR_FORMAT;
        }
    if (!cJSON_IsObject(root)) {
        ug_errf(err, "recipe: expected a JSON object at the top level, got %s", json_type(root));
        cJSON_Delete(root);
        return UG_ERR_INVALID;
    }
    ug_recipe r;
    ug_recipe_default(&r);
    ug_status s = parse_object(&r, root, "", 0, err);
    cJSON_Delete(root);
    if (s == UG_OK)
        s = ug_recipe_validate(&r, err);
    if (s == UG_OK)
        *out = r;
    return s;
}

/* ------------------------------------------------------------ to_json */

/* Object at `path`'s parent inside root, creating the groups on the way
 * (first appearance in the table fixes the key order). */
static cJSON *parent_of(cJSON *root, const char *path, const char **leaf)
{
    cJSON *obj = root;
    const char *p = path;
    for (const char *dot; (dot = strchr(p, '.')) != NULL; p = dot + 1) {
        char key[64];
        size_t n = (size_t)(dot - p);
        if (n >= sizeof key)
            n = sizeof key - 1;
        memcpy(key, p, n);
        key[n] = '\0';
        cJSON *child = cJSON_GetObjectItemCaseSensitive(obj, key);
        if (!child) {
            child = cJSON_AddObjectToObject(obj, key);
            if (!child)
                return NULL;
        }
        obj = child;
    }
    *leaf = p;
    return obj;
}

static cJSON *field_value(const ug_recipe *r, const field *f)
{
    char txt[256], num[32];
    size_t at = 0;
    int ne;
    const char *const *names = enum_names(f, &ne);
    if (names) {
        int c = eget(r, f);
        return cJSON_CreateString(names[c >= 0 && c < ne ? c : 0]);
    }
    if (f->type == F_OUTSIDE) {
        int v = iget(r, f, 0);
        return cJSON_CreateString(outside_names[v >= 0 && v < UG_OUTSIDE_COUNT ? v : 0]);
    }
    if (f->count > 1)
        txt[at++] = '[';
    for (int i = 0; i < f->count; i++) {
        if (f->type == F_INT)
            snprintf(num, sizeof num, "%d", iget(r, f, i));
        else
            ug__fmt_float(fget(r, f, i), num);
        at += (size_t)snprintf(txt + at, sizeof txt - at, "%s%s", i ? ", " : "", num);
    }
    if (f->count > 1)
        snprintf(txt + at, sizeof txt - at, "]");
    else
        txt[at] = '\0';
    return cJSON_CreateRaw(txt);
}

static void field_comment(const field *f, char *out, size_t n)
{
    char range[64];
    fmt_range(f, range, sizeof range);
    const char *leaf = strrchr(f->path, '.');
    leaf = leaf ? leaf + 1 : f->path;
    const char *kind = f->type == F_CHANNEL ? "channel"
                       : f->type == F_AXES  ? "axes"
                       : f->type == F_OUTSIDE ? "string"
                       : f->type == F_INT   ? (f->count > 1 ? "integers" : "integer")
                                            : (f->count > 1 ? "numbers" : "number");
    snprintf(out, n, "%s: %s%s%s%s %s; %s", leaf, kind, *f->unit ? " (" : "", f->unit,
             *f->unit ? ")" : "", range, f->doc);
}

/* Does field f of r hold its default value (-0 equals 0)? */
static int is_default(const ug_recipe *r, const ug_recipe *def, const field *f)
{
    for (int i = 0; i < f->count; i++) {
        if (f->type == F_FLOAT && !(fget(r, f, i) == fget(def, f, i)))
            return 0;
        if ((f->type == F_INT || f->type == F_OUTSIDE) && iget(r, f, i) != iget(def, f, i))
            return 0;
        if (f->type == F_CHANNEL && cget(r, f) != cget(def, f))
            return 0;
    }
    return 1;
}

char *ug_recipe_to_json(const ug_recipe *r, int documented)
{
    ug_recipe def;
    ug_recipe_default(&def);
    if (!r)
        r = &def;
    cJSON *root = cJSON_CreateObject();
    if (!root)
        return NULL;
    int ok = 1;
    if (documented) {
        cJSON *c = cJSON_AddArrayToObject(root, "$comment");
        cJSON *t = cJSON_CreateString("Understory recipe: every parameter of a scene. A partial "
                                      "document overrides only what it names; see "
                                      "docs/recipe.md. Lines read 'field: type (unit) range; "
                                      "meaning'. World-only fields (world.*) appear when set; "
                                      "docs/recipe.md lists them.");
        ok &= c && t;
        if (c && t)
            cJSON_AddItemToArray(c, t);
        else
            cJSON_Delete(t);
    }
    ok &= cJSON_AddNumberToObject(root, "version", RECIPE_VERSION) != NULL;
    for (size_t k = 0; k < NFIELDS && ok; k++) {
        const field *f = &fields[k];
        if (is_optional(f) && is_default(r, &def, f))
            continue; /* world fields only when set (both forms) */
        const char *leaf = NULL;
        cJSON *obj = parent_of(root, f->path, &leaf);
        if (!obj) {
            ok = 0;
            break;
        }
        if (documented) {
            /* one "$comment" array per object, a line per field, first in the object */
            cJSON *c = cJSON_GetObjectItemCaseSensitive(obj, "$comment");
            if (!c)
                c = cJSON_AddArrayToObject(obj, "$comment");
            char line[320];
            field_comment(f, line, sizeof line);
            cJSON *s = c ? cJSON_CreateString(line) : NULL;
            if (!s) {
                ok = 0;
                break;
            }
            cJSON_AddItemToArray(c, s);
        }
        cJSON *v = field_value(r, f);
        if (!v) {
            ok = 0;
            break;
        }
        cJSON_AddItemToObject(obj, leaf, v);
    }
    char *out = ok ? (documented ? cJSON_Print(root) : cJSON_PrintUnformatted(root)) : NULL;
    cJSON_Delete(root);
    if (!out)
        return NULL;
    /* Copy into malloc'd memory (the caller free()s, whatever cJSON's allocator
     * is); the documented form ends with a newline. */
    size_t n = strlen(out);
    char *copy = malloc(n + 2);
    if (copy) {
        memcpy(copy, out, n);
        if (documented)
            copy[n++] = '\n';
        copy[n] = '\0';
    }
    cJSON_free(out);
    return copy;
}

void ug_recipe_id(const ug_recipe *r, char out[65])
{
    char *json = ug_recipe_to_json(r, 0);
    if (!json) {
        memset(out, '0', 64);
        out[64] = '\0';
        return;
    }
    ug_sha256_hex(json, strlen(json), out);
    free(json);
}

/* ------------------------------------------------------------ docs */

typedef struct sbuf {
    char *d;
    size_t n, cap;
    int failed;
} sbuf;

static void sb_printf(sbuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void sb_printf(sbuf *b, const char *fmt, ...)
{
    if (b->failed)
        return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int n = vsnprintf(b->d ? b->d + b->n : NULL, b->d ? b->cap - b->n : 0, fmt, ap);
        va_end(ap);
        if (n < 0) {
            b->failed = 1;
            return;
        }
        if (b->d && (size_t)n < b->cap - b->n) {
            b->n += (size_t)n;
            return;
        }
        size_t cap = b->cap ? b->cap * 2 : 8192;
        while (cap < b->n + (size_t)n + 1)
            cap *= 2;
        char *nd = realloc(b->d, cap);
        if (!nd) {
            b->failed = 1;
            return;
        }
        b->d = nd;
        b->cap = cap;
    }
}

char *ug_recipe_doc_markdown(void)
{
    ug_recipe def;
    ug_recipe_default(&def);
    sbuf b = {0};
    sb_printf(&b, "| field | type | unit | range | default | meaning |\n");
    sb_printf(&b, "| --- | --- | --- | --- | --- | --- |\n");
    for (size_t k = 0; k < NFIELDS; k++) {
        const field *f = &fields[k];
        char range[64];
        fmt_range(f, range, sizeof range);
        cJSON *v = field_value(&def, f);
        char *vs = v ? cJSON_PrintUnformatted(v) : NULL;
        const char *type = f->type == F_CHANNEL   ? "channel"
                           : f->type == F_AXES    ? "axes"
                           : f->type == F_OUTSIDE ? "string"
                           : f->type == F_INT     ? "integer"
                                                  : "number";
        if (f->count > 1)
            sb_printf(&b, "| `%s` | %d %ss | %s | %s | `%s` | %s |\n", f->path, f->count, type,
                      f->unit, range, vs ? vs : "?", f->doc);
        else
            sb_printf(&b, "| `%s` | %s | %s | %s | `%s` | %s |\n", f->path, type, f->unit,
                      range, vs ? vs : "?", f->doc);
        if (vs)
            cJSON_free(vs);
        cJSON_Delete(v);
    }
    if (b.failed) {
        free(b.d);
        return NULL;
    }
    return b.d;
}
