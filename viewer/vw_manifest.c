/* vw_manifest.c - parse and check a scene manifest. See vw_manifest.h. */
#include "vw_manifest.h"
#include "ug.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static const cJSON *get(const cJSON *o, const char *key)
{
    return cJSON_IsObject(o) ? cJSON_GetObjectItemCaseSensitive(o, key) : NULL;
}

static int as_int(const cJSON *v, double lo, double hi, long long *out)
{
    if (!cJSON_IsNumber(v))
        return -1;
    double d = v->valuedouble;
    if (!(d >= lo && d <= hi) || d != floor(d))
        return -1;
    *out = (long long)d;
    return 0;
}

static int parse_url(const cJSON *o, const char *what, vw_manifest_blob *out, char *err)
{
    const cJSON *url = get(o, "url");
    if (!cJSON_IsString(url) || !url->valuestring[0]) {
        ug_errf(err, "manifest: %s.url: expected a non-empty string", what);
        return -1;
    }
    if (strlen(url->valuestring) >= sizeof out->url) {
        ug_errf(err, "manifest: %s.url: longer than %zu bytes", what,
                sizeof out->url - 1);
        return -1;
    }
    snprintf(out->url, sizeof out->url, "%s", url->valuestring);
    return 0;
}

static int expect_string(const cJSON *o, const char *key, const char *want, const char *what,
                         char *err)
{
    const cJSON *v = get(o, key);
    if (!cJSON_IsString(v) || strcmp(v->valuestring, want)) {
        ug_errf(err, "manifest: %s.%s: expected \"%s\"", what, key, want);
        return -1;
    }
    return 0;
}

static int copy_id(const cJSON *doc, const char *key, char *out, size_t size, char *err)
{
    const cJSON *v = get(doc, key);
    if (!cJSON_IsString(v) || !v->valuestring[0] || strlen(v->valuestring) >= size) {
        ug_errf(err, "manifest: %s: expected a string of 1 to %zu bytes", key,
                size - 1);
        return -1;
    }
    snprintf(out, size, "%s", v->valuestring);
    return 0;
}

/* grids.<name>: {width, height, format "float32le", bytes = w*h*4, url}; all
 * three grids must have the same size. */
static int parse_grid(const cJSON *grids, ug_blob b, const char *name, vw_manifest *m, char *err)
{
    char what[40];
    snprintf(what, sizeof what, "grids.%s", name);
    const cJSON *o = get(grids, name);
    if (!cJSON_IsObject(o)) {
        ug_errf(err, "manifest: %s: missing", what);
        return -1;
    }
    long long w, h, bytes;
    if (as_int(get(o, "width"), 1, UG_MAX_GRID, &w) ||
        as_int(get(o, "height"), 1, UG_MAX_GRID, &h)) {
        ug_errf(err, "manifest: %s: expected width and height in [1, %d]", what,
                UG_MAX_GRID);
        return -1;
    }
    if (b == UG_BLOB_HEIGHT_F32) {
        m->width = (int)w;
        m->height = (int)h;
    } else if (w != m->width || h != m->height) {
        ug_errf(err, "manifest: %s is %lldx%lld, grids.height %dx%d", what, w, h,
                m->width, m->height);
        return -1;
    }
    if (expect_string(o, "format", "float32le", what, err))
        return -1;
    if (as_int(get(o, "bytes"), 0, 9007199254740991.0, &bytes)) {
        ug_errf(err, "manifest: %s.bytes: expected a non-negative integer", what);
        return -1;
    }
    if (bytes != w * h * 4) {
        ug_errf(err, "manifest: %s.bytes is %lld, width * height * 4 = %lld", what,
                bytes, w * h * 4);
        return -1;
    }
    m->blob[b].bytes = (size_t)bytes;
    return parse_url(o, what, &m->blob[b], err);
}

/* foliage: [{kind, count, stride 64, format, url}], each kind exactly once. */
static int parse_foliage(const cJSON *fol, vw_manifest *m, char *err)
{
    if (!cJSON_IsArray(fol)) {
        ug_errf(err, "manifest: foliage: expected an array");
        return -1;
    }
    int seen[UG_KIND_COUNT] = {0};
    const cJSON *o;
    int i = 0;
    cJSON_ArrayForEach(o, fol) {
        char what[40];
        snprintf(what, sizeof what, "foliage[%d]", i++);
        const cJSON *kind = get(o, "kind");
        int k = cJSON_IsString(kind) ? ug_kind_from_name(kind->valuestring) : -1;
        if (k < 0) {
            ug_errf(err, "manifest: %s.kind: expected sapling, bush, shrub or tree",
                    what);
            return -1;
        }
        if (seen[k]++) {
            ug_errf(err, "manifest: %s: kind %s listed twice", what,
                    kind->valuestring);
            return -1;
        }
        long long count, stride;
        if (as_int(get(o, "count"), 0, UG_MAX_INSTANCES, &count)) {
            ug_errf(err, "manifest: %s.count: expected an integer in [0, %d]", what,
                    UG_MAX_INSTANCES);
            return -1;
        }
        if (as_int(get(o, "stride"), 0, 1 << 20, &stride) || stride != 64) {
            ug_errf(err, "manifest: %s.stride: expected 64 (a 4x4 float32 matrix)",
                    what);
            return -1;
        }
        if (expect_string(o, "format", "mat4x4_float32le_column_major", what, err))
            return -1;
        m->count[k] = (int)count;
        m->blob[UG_BLOB_INSTANCES + k].bytes = (size_t)count * 64u;
        if (parse_url(o, what, &m->blob[UG_BLOB_INSTANCES + k], err))
            return -1;
    }
    for (int k = 0; k < UG_KIND_COUNT; k++)
        if (!seen[k]) {
            ug_errf(err, "manifest: foliage: no entry for %s",
                    ug_kind_name((ug_kind)k));
            return -1;
        }
    return 0;
}

int vw_manifest_parse(const char *json, size_t len, vw_manifest *m, char *err)
{
    memset(m, 0, sizeof *m);
    if (len > VW_MANIFEST_MAX_BYTES) {
        ug_errf(err, "manifest: larger than %u bytes", VW_MANIFEST_MAX_BYTES);
        return -1;
    }
    cJSON *doc = cJSON_ParseWithLength(json, len);
    if (!cJSON_IsObject(doc)) {
        ug_errf(err, "manifest: not a JSON object");
        cJSON_Delete(doc);
        return -1;
    }
    int rc = -1;
    long long v;
    if (as_int(get(doc, "seed"), 0, 4294967295.0, &v)) {
        ug_errf(err, "manifest: seed: expected an integer in [0, 4294967295]");
        goto done;
    }
    m->seed = (uint32_t)v;
    if (copy_id(doc, "map", m->map, sizeof m->map, err) ||
        copy_id(doc, "recipe", m->recipe, sizeof m->recipe, err))
        goto done;
    /* Format version (docs/formats.md): any "understory-gen/N" */
    const cJSON *gen = get(doc, "generator");
    if (!cJSON_IsString(gen) || strncmp(gen->valuestring, "understory-gen/", 15) ||
        strlen(gen->valuestring) >= sizeof m->generator) {
        ug_errf(err, "manifest: generator: expected \"understory-gen/<version>\"");
        goto done;
    }
    snprintf(m->generator, sizeof m->generator, "%s", gen->valuestring);

    const cJSON *ext = get(doc, "extent");
    if (!cJSON_IsArray(ext) || cJSON_GetArraySize(ext) != 2) {
        ug_errf(err, "manifest: extent: expected [x, y] in metres");
        goto done;
    }
    for (int i = 0; i < 2; i++) {
        const cJSON *e = cJSON_GetArrayItem(ext, i);
        if (!cJSON_IsNumber(e) || !(e->valuedouble > 0.0 && e->valuedouble <= 1e6)) {
            ug_errf(err, "manifest: extent[%d]: expected a number in (0, 1e6]", i);
            goto done;
        }
        m->extent[i] = (float)e->valuedouble;
    }
    const cJSON *grids = get(doc, "grids");
    if (parse_grid(grids, UG_BLOB_HEIGHT_F32, "height", m, err) ||
        parse_grid(grids, UG_BLOB_VARIANT_F32, "variant", m, err) ||
        parse_grid(grids, UG_BLOB_LEAF_LAYER_F32, "leaf_layer", m, err) ||
        parse_foliage(get(doc, "foliage"), m, err))
        goto done;
    rc = 0;
done:
    cJSON_Delete(doc);
    return rc;
}

int vw_manifest_resolve(const char *manifest_url, const char *url, char *out, size_t size)
{
    int n;
    if (strstr(url, "://")) {
        n = snprintf(out, size, "%s", url);
    } else if (url[0] == '/') {
        /* origin = scheme://host[:port] of the manifest URL */
        const char *p = strstr(manifest_url, "://");
        size_t origin = p ? (size_t)(p + 3 - manifest_url) : 0;
        while (manifest_url[origin] && manifest_url[origin] != '/' && manifest_url[origin] != '?')
            origin++;
        n = snprintf(out, size, "%.*s%s", (int)origin, manifest_url, url);
    } else {
        /* directory of the manifest URL's path (query dropped) */
        size_t end = strcspn(manifest_url, "?#");
        const char *p = strstr(manifest_url, "://");
        size_t path0 = p ? (size_t)(p + 3 - manifest_url) : 0;
        size_t slash = 0;
        for (size_t i = path0; i < end; i++)
            if (manifest_url[i] == '/')
                slash = i + 1;
        if (!slash)  /* no path at all: http://host */
            n = snprintf(out, size, "%.*s/%s", (int)end, manifest_url, url);
        else
            n = snprintf(out, size, "%.*s%s", (int)slash, manifest_url, url);
    }
    return n < 0 || (size_t)n >= size ? -1 : 0;
}
