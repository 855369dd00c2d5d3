/* mkconstants: the shared constants (assets/constants.json) as a C header and
 * as the web page's ES module. Build-time tool only (docs/rendering.md,
 * "Shared constants").
 *   mkconstants --c OUT.h IN.json         the header (uc_constants.h)
 *   mkconstants --js OUT.js IN.json       the module (web/js/constants.js)
 *   mkconstants --check-js FILE.js IN.json  exit 1 when FILE.js is not what
 *                                           --js makes from IN.json
 * The document is checked first (every field, its type and range); nothing
 * is written when it is wrong. */
#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#define MAX_INPUT (1L << 20)
#define MAX_KINDS 16

typedef struct buf {
    char *p;
    size_t n, cap;
    int oom;
} buf;

static void put(buf *b, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    va_list ap2;
    va_copy(ap2, ap);
    int len = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (len < 0 || b->oom) {
        b->oom = 1;
        va_end(ap2);
        return;
    }
    if (b->n + (size_t)len + 1 > b->cap) {
        size_t cap = (b->cap ? b->cap * 2 : 4096) + (size_t)len;
        char *p = realloc(b->p, cap);
        if (!p) {
            b->oom = 1;
            va_end(ap2);
            return;
        }
        b->p = p;
        b->cap = cap;
    }
    vsnprintf(b->p + b->n, (size_t)len + 1, fmt, ap2);
    va_end(ap2);
    b->n += (size_t)len;
}

static const char *g_file = "";

static int fail(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "mkconstants: %s: ", g_file);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    return -1;
}

/* ------------------------------------------------------------ checks */

static int is_ident(const char *s)
{
    if (!s || !islower((unsigned char)s[0])) return 0;
    for (const char *c = s; *c; c++)
        if (!islower((unsigned char)*c) && !isdigit((unsigned char)*c) && *c != '_') return 0;
    return strlen(s) <= 48;
}

static const cJSON *field(const cJSON *o, const char *name)
{
    return cJSON_GetObjectItemCaseSensitive(o, name);
}

static int need_number(const cJSON *v, const char *what, double lo, double hi)
{
    if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble) || v->valuedouble < lo || v->valuedouble > hi)
        return fail("%s: expected a number in [%g, %g]", what, lo, hi);
    return 0;
}

static int need_int(const cJSON *v, const char *what, int lo, int hi)
{
    if (need_number(v, what, lo, hi) != 0) return -1;
    if (v->valuedouble != floor(v->valuedouble)) return fail("%s: expected an integer", what);
    return 0;
}

static int need_vec(const cJSON *v, const char *what, int n, int integers, double lo, double hi)
{
    if (!cJSON_IsArray(v) || cJSON_GetArraySize(v) != n) return fail("%s: expected an array of %d numbers", what, n);
    char w[128];
    for (int i = 0; i < n; i++) {
        snprintf(w, sizeof w, "%s[%d]", what, i);
        const cJSON *e = cJSON_GetArrayItem(v, i);
        if (integers ? need_int(e, w, (int)lo, (int)hi) : need_number(e, w, lo, hi)) return -1;
    }
    return 0;
}

static int need_keys(const cJSON *o, const char *what, const char *const *keys)
{
    if (!cJSON_IsObject(o)) return fail("%s: expected an object", what);
    for (const cJSON *e = o->child; e; e = e->next) {
        int known = 0;
        for (int i = 0; keys[i]; i++) known |= !strcmp(e->string, keys[i]);
        if (!known) return fail("%s: unknown field '%s'", what, e->string);
    }
    for (int i = 0; keys[i]; i++)
        if (!field(o, keys[i])) return fail("%s: missing field '%s'", what, keys[i]);
    return 0;
}

/* A define string: "#define ..." lines of printable ASCII, no trailing newline. */
static int need_define(const cJSON *v, const char *what)
{
    if (!cJSON_IsString(v) || strncmp(v->valuestring, "#define ", 8) != 0)
        return fail("%s: expected a string of \"#define ...\" lines", what);
    size_t n = strlen(v->valuestring);
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)v->valuestring[i];
        if (c == '\n' ? (i + 1 == n || strncmp(v->valuestring + i + 1, "#define ", 8) != 0)
                      : (c < 0x20 || c > 0x7e || c == '"' || c == '\\'))
            return fail("%s: only printable ASCII lines that each start with \"#define \"", what);
    }
    return 0;
}

static int check(const cJSON *d)
{
    static const char *const top[] = {"about", "sky_rgb8", "camera", "kinds", "materials", "shader_defines", NULL};
    static const char *const cam[] = {"eye", "target", "up", "fov_y_deg", "near_z", "far_z", "bob", NULL};
    static const char *const bob[] = {"amplitude", "frequency", "phase", NULL};
    static const char *const mat[] = {"texture", "color_rgb8", "color2_rgb8", "variant", "uv_world", "ao", "lod", NULL};
    static const char *const lod[] = {"triangles", "detail", NULL};
    if (need_keys(d, "the document", top)) return -1;
    if (!cJSON_IsString(field(d, "about"))) return fail("about: expected a string");
    if (need_vec(field(d, "sky_rgb8"), "sky_rgb8", 3, 1, 0, 255)) return -1;

    const cJSON *c = field(d, "camera");
    if (need_keys(c, "camera", cam)) return -1;
    if (need_vec(field(c, "eye"), "camera.eye", 3, 0, -1e6, 1e6) ||
        need_vec(field(c, "target"), "camera.target", 3, 0, -1e6, 1e6) ||
        need_vec(field(c, "up"), "camera.up", 3, 0, -1e6, 1e6) ||
        need_number(field(c, "fov_y_deg"), "camera.fov_y_deg", 1, 179) ||
        need_number(field(c, "near_z"), "camera.near_z", 1e-6, 1e6) ||
        need_number(field(c, "far_z"), "camera.far_z", 1e-6, 1e6))
        return -1;
    if (!(field(c, "far_z")->valuedouble > field(c, "near_z")->valuedouble))
        return fail("camera: far_z must be greater than near_z");
    const cJSON *b = field(c, "bob");
    if (need_keys(b, "camera.bob", bob)) return -1;
    for (int i = 0; bob[i]; i++) {
        char w[64];
        snprintf(w, sizeof w, "camera.bob.%s", bob[i]);
        if (need_vec(field(b, bob[i]), w, 3, 0, -1e6, 1e6)) return -1;
    }

    const cJSON *sd = field(d, "shader_defines");
    if (!cJSON_IsObject(sd) || !sd->child) return fail("shader_defines: expected an object of shaders");
    for (const cJSON *g = sd->child; g; g = g->next) {
        if (!is_ident(g->string)) return fail("shader_defines: '%s' is not a lowercase identifier", g->string);
        if (!cJSON_IsObject(g) || !g->child) return fail("shader_defines.%s: expected an object of variants", g->string);
        for (const cJSON *v = g->child; v; v = v->next) {
            char w[128];
            snprintf(w, sizeof w, "shader_defines.%s.%s", g->string, v->string);
            if (!is_ident(v->string)) return fail("%s: not a lowercase identifier", w);
            if (need_define(v, w)) return -1;
        }
    }
    const cJSON *fv = field(sd, "foliage_frag");
    if (!cJSON_IsObject(fv)) return fail("shader_defines.foliage_frag: missing (the materials' variants)");

    const cJSON *k = field(d, "kinds"), *m = field(d, "materials");
    int nk = cJSON_GetArraySize(k);
    if (!cJSON_IsArray(k) || nk < 1 || nk > MAX_KINDS) return fail("kinds: expected 1 to %d names", MAX_KINDS);
    if (!cJSON_IsObject(m) || cJSON_GetArraySize(m) != nk) return fail("materials: expected one entry per kind");
    for (int i = 0; i < nk; i++) {
        const cJSON *e = cJSON_GetArrayItem(k, i);
        if (!cJSON_IsString(e) || !is_ident(e->valuestring)) return fail("kinds[%d]: expected a lowercase identifier", i);
        for (int j = 0; j < i; j++)
            if (!strcmp(cJSON_GetArrayItem(k, j)->valuestring, e->valuestring))
                return fail("kinds[%d]: '%s' twice", i, e->valuestring);
        char w[96];
        snprintf(w, sizeof w, "materials.%s", e->valuestring);
        const cJSON *x = field(m, e->valuestring);
        if (!x) return fail("%s: missing", w);
        if (need_keys(x, w, mat)) return -1;
        const cJSON *t = field(x, "texture");
        if (!cJSON_IsNull(t) && !(cJSON_IsString(t) && is_ident(t->valuestring)))
            return fail("%s.texture: expected null (untextured) or a texture name", w);
        char w2[128];
        snprintf(w2, sizeof w2, "%s.color_rgb8", w);
        if (need_vec(field(x, "color_rgb8"), w2, 3, 1, 0, 255)) return -1;
        snprintf(w2, sizeof w2, "%s.color2_rgb8", w);
        if (need_vec(field(x, "color2_rgb8"), w2, 3, 1, 0, 255)) return -1;
        snprintf(w2, sizeof w2, "%s.ao", w);
        if (need_vec(field(x, "ao"), w2, 3, 0, 0, 100)) return -1;
        const cJSON *v = field(x, "variant");
        if (!cJSON_IsString(v) || !field(fv, v->valuestring))
            return fail("%s.variant: expected one of shader_defines.foliage_frag's variants", w);
        snprintf(w2, sizeof w2, "%s.uv_world", w);
        if (need_number(field(x, "uv_world"), w2, -1e6, 1e6)) return -1;
        const cJSON *l = field(x, "lod");
        if (!cJSON_IsNull(l)) {
            snprintf(w2, sizeof w2, "%s.lod", w);
            if (need_keys(l, w2, lod)) return -1;
            snprintf(w2, sizeof w2, "%s.lod.triangles", w);
            if (need_int(field(l, "triangles"), w2, 1, 1 << 20)) return -1;
            snprintf(w2, sizeof w2, "%s.lod.detail", w);
            if (need_number(field(l, "detail"), w2, 1e-9, 1e6)) return -1;
        }
    }
    return 0;
}

/* ------------------------------------------------------------ C header */

/* The shortest decimal that reads back as the same double, as a float
 * literal: 0.1 -> 0.1f, 2 -> 2.0f (the literal a person would write). */
static void put_float(buf *b, double v)
{
    char s[64];
    if (v == floor(v) && fabs(v) < 1e15) {
        put(b, "%.0f.0f", v);
        return;
    }
    for (int p = 1; p <= 17; p++) {
        snprintf(s, sizeof s, "%.*g", p, v);
        if (strtod(s, NULL) == v) break;
    }
    put(b, "%s%sf", s, strpbrk(s, ".e") ? "" : ".0");
}

static void put_upper(buf *b, const char *s)
{
    for (; *s; s++) put(b, "%c", toupper((unsigned char)*s));
}

static void put_fvec(buf *b, const char *name, const cJSON *v)
{
    put(b, "#define %s {", name);
    for (int i = 0; i < 3; i++) {
        put(b, "%s", i ? ", " : "");
        put_float(b, cJSON_GetArrayItem(v, i)->valuedouble);
    }
    put(b, "}\n");
}

static int ival(const cJSON *v, int i)
{
    return (int)cJSON_GetArrayItem(v, i)->valuedouble;
}

static void put_string_macro(buf *b, const char *s)
{
    put(b, "\"");
    for (; *s; s++) put(b, *s == '\n' ? "\\n" : "%c", *s);
    put(b, "\\n\"");
}

static void header(buf *b, const cJSON *d)
{
    put(b, "/* uc_constants.h - GENERATED at build time by tools/mkconstants.c from\n"
           " * assets/constants.json: do not edit; edit the JSON (docs/rendering.md,\n"
           " * \"Shared constants\"). The web page's twin is web/js/constants.js.\n"
           " * Reference values: docs/reference.md. */\n"
           "#ifndef UC_CONSTANTS_H\n#define UC_CONSTANTS_H\n\n");
    const cJSON *s = field(d, "sky_rgb8");
    put(b, "/* the sky (clear) colour, 8-bit sRGB */\n");
    put(b, "#define UC_SKY_R8 %d\n#define UC_SKY_G8 %d\n#define UC_SKY_B8 %d\n", ival(s, 0), ival(s, 1), ival(s, 2));
    put(b, "#define UC_SKY_RGB8 {%d, %d, %d}\n\n", ival(s, 0), ival(s, 1), ival(s, 2));

    const cJSON *c = field(d, "camera"), *bo = field(c, "bob");
    put(b, "/* the reference camera: eye + bob(t), bob_i = amplitude_i * sin(frequency_i * t +\n"
           " * phase_i), looking at target, up, vertical field of view in degrees, clip planes */\n");
    put_fvec(b, "UC_CAMERA_EYE", field(c, "eye"));
    put_fvec(b, "UC_CAMERA_TARGET", field(c, "target"));
    put_fvec(b, "UC_CAMERA_UP", field(c, "up"));
    put(b, "#define UC_CAMERA_FOV_Y_DEG ");
    put_float(b, field(c, "fov_y_deg")->valuedouble);
    put(b, "\n#define UC_CAMERA_NEAR_Z ");
    put_float(b, field(c, "near_z")->valuedouble);
    put(b, "\n#define UC_CAMERA_FAR_Z ");
    put_float(b, field(c, "far_z")->valuedouble);
    put(b, "\n");
    put_fvec(b, "UC_CAMERA_BOB_AMPLITUDE", field(bo, "amplitude"));
    put_fvec(b, "UC_CAMERA_BOB_FREQUENCY", field(bo, "frequency"));
    put_fvec(b, "UC_CAMERA_BOB_PHASE", field(bo, "phase"));

    const cJSON *k = field(d, "kinds"), *m = field(d, "materials");
    int nk = cJSON_GetArraySize(k);
    put(b, "\n/* foliage kinds, in the order of their index (ug_kind, the instance blobs) */\n");
    put(b, "#define UC_KIND_COUNT %d\n#define UC_KIND_NAMES {", nk);
    for (int i = 0; i < nk; i++) put(b, "%s\"%s\"", i ? ", " : "", cJSON_GetArrayItem(k, i)->valuestring);
    put(b, "}\n");
    for (int i = 0; i < nk; i++) {
        const char *n = cJSON_GetArrayItem(k, i)->valuestring;
        put(b, "#define UC_KIND_");
        put_upper(b, n);
        put(b, " %d\n#define UC_KIND_", i);
        put_upper(b, n);
        put(b, "_NAME \"%s\"\n", n);
    }

    put(b, "\n/* materials, per kind in kind order:\n"
           " * X(KIND, TEXTURE, R8, G8, B8, R2, G2, B2, VARIANT, UV_WORLD, LOD_TRIANGLES, LOD_DETAIL,\n"
           " *   AO_FOOT, AO_FADE, AO_TOP)\n"
           " * TEXTURE: the albedo texture's name in upper case, NONE when untextured;\n"
           " * R8, G8, B8: the colour (8-bit sRGB, times the texture); VARIANT: the\n"
           " * R2, G2, B2: the flat material's second colour (where the model's u is 1);\n"
           " * AO_FOOT, AO_FADE, AO_TOP: ambient occlusion (foot darkening, fade\n"
           " * height in m, share of the ground's occlusion kept at the top);\n"
           " * foliage.frag variant (UC_DEFINES_FOLIAGE_FRAG_*); UV_WORLD: uv shift by\n"
           " * world xy; LOD_TRIANGLES, LOD_DETAIL: the far level of detail draws the\n"
           " * model's first LOD_TRIANGLES triangles where a LOD_DETAIL-wide part is\n"
           " * under the pixel threshold (0, 0.0f: no far level) */\n#define UC_MATERIALS(X)");
    for (int i = 0; i < nk; i++) {
        const char *n = cJSON_GetArrayItem(k, i)->valuestring;
        const cJSON *x = field(m, n), *t = field(x, "texture"), *col = field(x, "color_rgb8"),
                    *col2 = field(x, "color2_rgb8"), *ao = field(x, "ao"), *l = field(x, "lod");
        put(b, " \\\n    X(");
        put_upper(b, n);
        put(b, ", ");
        put_upper(b, cJSON_IsString(t) ? t->valuestring : "none");
        put(b, ", %d, %d, %d, %d, %d, %d, ", ival(col, 0), ival(col, 1), ival(col, 2), ival(col2, 0), ival(col2, 1),
            ival(col2, 2));
        put_upper(b, field(x, "variant")->valuestring);
        put(b, ", ");
        put_float(b, field(x, "uv_world")->valuedouble);
        put(b, ", %d, ", cJSON_IsNull(l) ? 0 : (int)field(l, "triangles")->valuedouble);
        put_float(b, cJSON_IsNull(l) ? 0.0 : field(l, "detail")->valuedouble);
        for (int j = 0; j < 3; j++) {
            put(b, ", ");
            put_float(b, cJSON_GetArrayItem(ao, j)->valuedouble);
        }
        put(b, ")");
    }
    put(b, "\n/* the same, one kind at a time: UC_MATERIAL_<KIND>_R8, _G8, _B8, _LOD_TRIANGLES */\n");
    for (int i = 0; i < nk; i++) {
        const char *n = cJSON_GetArrayItem(k, i)->valuestring;
        const cJSON *x = field(m, n), *col = field(x, "color_rgb8"), *l = field(x, "lod");
        static const char *const ch[3] = {"R8", "G8", "B8"};
        for (int j = 0; j < 4; j++) {
            put(b, "#define UC_MATERIAL_");
            put_upper(b, n);
            if (j < 3) put(b, "_%s %d\n", ch[j], ival(col, j));
            else put(b, "_LOD_TRIANGLES %d\n", cJSON_IsNull(l) ? 0 : (int)field(l, "triangles")->valuedouble);
        }
    }

    put(b, "\n/* shader variants: lines inserted after a shader's #version line, each\n"
           " * string ending in a newline: UC_DEFINES_<SHADER>_<VARIANT> */\n");
    for (const cJSON *g = field(d, "shader_defines")->child; g; g = g->next)
        for (const cJSON *v = g->child; v; v = v->next) {
            put(b, "#define UC_DEFINES_");
            put_upper(b, g->string);
            put(b, "_");
            put_upper(b, v->string);
            put(b, " ");
            put_string_macro(b, v->valuestring);
            put(b, "\n");
        }
    put(b, "\n#endif\n");
}

/* ------------------------------------------------------------ ES module */

static void module(buf *b, const char *json)
{
    size_t n = strlen(json);
    while (n > 0 && isspace((unsigned char)json[n - 1])) n--;
    put(b, "// web/js/constants.js - GENERATED by tools/mkconstants.c from assets/constants.json:\n"
           "// do not edit; edit the JSON and run `cmake --build build --target constants_js`\n"
           "// (ctest unit.constants_js fails while this file differs from what the JSON makes).\n"
           "// The C code reads the same values from uc_constants.h (docs/rendering.md,\n"
           "// \"Shared constants\"). Reference values: docs/reference.md.\n\n"
           "function freeze(o) {\n"
           "  if (o && typeof o === 'object') { Object.values(o).forEach(freeze); Object.freeze(o); }\n"
           "  return o;\n"
           "}\n\n"
           "export const CONSTANTS = freeze(%.*s);\n\n"
           "export const SKY_RGB8 = CONSTANTS.sky_rgb8;\n"
           "export const REFERENCE_CAMERA = CONSTANTS.camera;\n"
           "export const KINDS = CONSTANTS.kinds;\n"
           "export const MATERIALS = CONSTANTS.materials;\n"
           "export const SHADER_DEFINES = CONSTANTS.shader_defines;\n",
        (int)n, json);
}

/* ------------------------------------------------------------ files */

static char *slurp(const char *path, long max)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    char *p = malloc((size_t)max + 1);
    size_t n = p ? fread(p, 1, (size_t)max + 1, f) : 0;
    int bad = !p || ferror(f) || n > (size_t)max;
    fclose(f);
    if (bad) {
        free(p);
        return NULL;
    }
    p[n] = 0;
    return p;
}

static int write_file(const char *path, const buf *b)
{
    size_t n = strlen(path) + 8;
    char *tmp = malloc(n);
    if (!tmp) return -1;
    snprintf(tmp, n, "%s.tmp", path);
    FILE *f = fopen(tmp, "wb");
    int bad = !f || fwrite(b->p, 1, b->n, f) != b->n;
    if (f && fclose(f) != 0) bad = 1;
    if (!bad && rename(tmp, path) != 0) bad = 1;
    if (bad) {
        perror(path);
        remove(tmp);
    }
    free(tmp);
    return bad ? -1 : 0;
}

int main(int argc, char **argv)
{
    if (argc != 4 || (strcmp(argv[1], "--c") && strcmp(argv[1], "--js") && strcmp(argv[1], "--check-js"))) {
        fprintf(stderr, "usage: mkconstants --c OUT.h | --js OUT.js | --check-js FILE.js  IN.json\n");
        return 2;
    }
    g_file = argv[3];
    char *json = slurp(argv[3], MAX_INPUT);
    if (!json) {
        fprintf(stderr, "mkconstants: %s: cannot read (or over %ld bytes)\n", argv[3], MAX_INPUT);
        return 1;
    }
    cJSON *d = cJSON_Parse(json);
    if (!d) {
        fail("not JSON (near byte %ld)", cJSON_GetErrorPtr() ? (long)(cJSON_GetErrorPtr() - json) : -1L);
        free(json);
        return 1;
    }
    int rc = 1;
    buf b = {0};
    if (check(d) == 0) {
        if (!strcmp(argv[1], "--c")) header(&b, d);
        else module(&b, json);
        if (b.oom) {
            fprintf(stderr, "mkconstants: out of memory\n");
        } else if (!strcmp(argv[1], "--check-js")) {
            char *have = slurp(argv[2], MAX_INPUT * 2);
            rc = have && strlen(have) == b.n && !memcmp(have, b.p, b.n) ? 0 : 1;
            if (rc)
                fprintf(stderr, "mkconstants: %s is not what %s makes (stale or edited by hand): run "
                                "`cmake --build build --target constants_js`\n", argv[2], argv[3]);
            free(have);
        } else {
            rc = write_file(argv[2], &b) == 0 ? 0 : 1;
        }
    }
    free(b.p);
    cJSON_Delete(d);
    free(json);
    return rc;
}
