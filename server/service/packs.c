/* packs.c - asset packs: uploaded textures and models, pack documents,
 * and the asset sets renders draw with (svc.h; docs/assets.md "Asset
 * packs").
 *
 * Files and packs are content-addressed store objects (buckets
 * SVC_BUCKET_ASSET_FILES and SVC_BUCKET_PACKS). A pack's set is built per
 * request (ur_assetset_create) from the store through one ur_asset_cache
 * shared by every request and render thread, so a file is decoded once
 * while it stays in the cache; the cache is bounded by bytes and entries
 * and, with --asset-idle-s, drops what has not been used for that long:
 * a janitor thread trims it, so a pack used once does not stay resident
 * when no request comes after it. */
#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <time.h>

#include "svc_internal.h"
#include "ur_image.h"

_Static_assert(SVC_PACK_MAX_BYTES == UR_PACK_MAX_BYTES, "the store's pack limit is ur_pack's");
_Static_assert(SVC_ASSET_FILE_MAX_BYTES == UR_IMAGE_MAX_BYTES, "the store's file limit is ur_image's");

struct svc_packs {
    ur_asset_cache *cache;
    double idle_s;
    pthread_t tid;
    int running;
    pthread_mutex_t lock;
    pthread_cond_t cond;
    int stop;
};

int svc__packs_create(svc *s, char *err)
{
    struct svc_packs *p = calloc(1, sizeof *p);
    if (!p) {
        ug_errf(err, "out of memory");
        return -1;
    }
    ur_asset_cache_desc cd = {.max_bytes = (size_t)s->desc.asset_cache_bytes,
                              .max_idle_s = s->desc.asset_idle_s > 0 ? s->desc.asset_idle_s : 0};
    p->cache = ur_asset_cache_create(&cd);
    if (!p->cache) {
        free(p);
        ug_errf(err, "out of memory");
        return -1;
    }
    p->idle_s = cd.max_idle_s;
    pthread_mutex_init(&p->lock, NULL);
    pthread_cond_init(&p->cond, NULL);
    s->packs = p;
    return 0;
}

/* The janitor: trims the cache a few times per idle period (at least every
 * 30 s, at most every 0.25 s), so idle entries go even when no request
 * touches the cache. */
static void *janitor_main(void *arg)
{
    struct svc_packs *p = arg;
    double period = p->idle_s / 4;
    if (period > 30) period = 30;
    if (period < 0.25) period = 0.25;
    pthread_mutex_lock(&p->lock);
    while (!p->stop) {
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        double t = (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9 + period;
        ts.tv_sec = (time_t)t;
        ts.tv_nsec = (long)((t - (double)ts.tv_sec) * 1e9);
        int rc = pthread_cond_timedwait(&p->cond, &p->lock, &ts);
        if (p->stop) break;
        if (rc == ETIMEDOUT) {
            pthread_mutex_unlock(&p->lock);
            ur_asset_cache_trim(p->cache);
            pthread_mutex_lock(&p->lock);
        }
    }
    pthread_mutex_unlock(&p->lock);
    return NULL;
}

void svc__packs_start(svc *s)
{
    struct svc_packs *p = s->packs;
    if (!p || p->running || p->idle_s <= 0) return;
    p->stop = 0;
    if (pthread_create(&p->tid, NULL, janitor_main, p) == 0)
        p->running = 1;
    else
        fprintf(stderr, "ASSETS: cannot start the cache janitor: idle entries go only when the cache is used\n");
}

void svc__packs_stop(svc *s)
{
    struct svc_packs *p = s ? s->packs : NULL;
    if (!p || !p->running) return;
    pthread_mutex_lock(&p->lock);
    p->stop = 1;
    pthread_cond_broadcast(&p->cond);
    pthread_mutex_unlock(&p->lock);
    pthread_join(p->tid, NULL);
    p->running = 0;
}

void svc__packs_destroy(svc *s)
{
    struct svc_packs *p = s ? s->packs : NULL;
    if (!p) return;
    svc__packs_stop(s);
    ur_asset_cache_destroy(p->cache);
    pthread_cond_destroy(&p->cond);
    pthread_mutex_destroy(&p->lock);
    free(p);
    s->packs = NULL;
}

/* ------------------------------------------------------------ files */

/* What a Content-Type declares (parameters after ';' and case ignored). */
static ur_file_kind declared_kind(const char *ct)
{
    if (!ct) return UR_FILE_UNKNOWN;
    while (*ct == ' ' || *ct == '\t') ct++;
    size_t n = strcspn(ct, ";");
    while (n && (ct[n - 1] == ' ' || ct[n - 1] == '\t')) n--;
    if (n == 9 && !strncasecmp(ct, "image/png", 9)) return UR_FILE_PNG;
    if (n == 10 && !strncasecmp(ct, "image/jpeg", 10)) return UR_FILE_JPEG;
    if (n == 9 && !strncasecmp(ct, "model/obj", 9)) return UR_FILE_OBJ;
    return UR_FILE_UNKNOWN;
}

static const char *kind_type(ur_file_kind k)
{
    return k == UR_FILE_PNG ? "image/png" : k == UR_FILE_JPEG ? "image/jpeg" : "model/obj";
}

static const char *kind_name(ur_file_kind k)
{
    return k == UR_FILE_PNG ? "PNG image" : k == UR_FILE_JPEG ? "JPEG image" : "OBJ model";
}

svc_status svc_asset_file_put(svc *s, const void *data, size_t len, const char *content_type,
                              svc_asset_file *out, char *err)
{
    memset(out, 0, sizeof *out);
    if (len == 0) {
        ug_errf(err, "empty body: POST the texture's or model's bytes");
        return SVC_EMPTY;
    }
    ur_file_kind want = declared_kind(content_type);
    if (want == UR_FILE_UNKNOWN) {
        ug_errf(err, "Content-Type \"%.60s\": asset files are image/png, image/jpeg or model/obj",
                content_type ? content_type : "");
        return SVC_BAD_TYPE;
    }
    /* The bytes decide what a file is: an image signature, or an OBJ. */
    ur_image_format f = ur_image_sniff(data, len);
    ur_file_kind is = f == UR_IMAGE_PNG ? UR_FILE_PNG : f == UR_IMAGE_JPEG ? UR_FILE_JPEG : UR_FILE_OBJ;
    if (is != want) {
        if (want != UR_FILE_OBJ && is == UR_FILE_OBJ)
            ug_errf(err, "the body is not a %s (no %s signature), but the Content-Type says %s",
                    kind_name(want), want == UR_FILE_PNG ? "PNG" : "JPEG", kind_type(want));
        else
            ug_errf(err, "the body is a %s, but the Content-Type says %s", kind_name(is), kind_type(want));
        return SVC_BAD_TYPE;
    }
    char e[UG_ERR_SIZE] = "";
    int rc = ur_asset_file_check(data, len, kind_type(want), &out->info, e);
    if (rc != UR_ASSET_OK) {
        if (rc == UR_ASSET_NOMEM || strstr(e, "out of memory")) {
            ug_errf(err, "out of memory checking the file");
            return SVC_NOMEM;
        }
        ug_errf(err, "%s", e[0] ? e : "the file does not decode");
        return rc == UR_ASSET_INVALID ? SVC_BAD_TYPE : SVC_BAD_ASSET;
    }
    ug_sha256_hex(data, len, out->id);
    out->bytes = len;
    out->content_type = kind_type(want);
    int st = svc_store_put(s->store, SVC_BUCKET_ASSET_FILES, out->id, data, len, e);
    if (st != SVC_STORE_OK && st != SVC_STORE_EXISTS) {
        fprintf(stderr, "STORE: asset file %s: %s\n", out->id, e);
        ug_errf(err, "%s", e);
        return svc_status_of_store(st);
    }
    return st == SVC_STORE_EXISTS ? SVC_EXISTS : SVC_OK;
}

svc_status svc_asset_file_get(svc *s, const char *id, uint8_t **data, size_t *len,
                              const char **content_type, char *err)
{
    *data = NULL;
    *len = 0;
    *content_type = NULL;
    if (!ur_pack_is_id(id)) {
        ug_errf(err, "asset file '%.80s' not found (expected a 64-hex id)", id ? id : "");
        return SVC_NOT_FOUND;
    }
    char e[UG_ERR_SIZE] = "";
    int st = svc_store_get(s->store, SVC_BUCKET_ASSET_FILES, id, data, len, e);
    if (st == SVC_STORE_NOTFOUND)
        ug_errf(err, "asset file '%s' not found", id);
    else if (st != SVC_STORE_OK)
        ug_errf(err, "%s", e);
    if (st != SVC_STORE_OK) return svc_status_of_store(st);
    const char *ct = ur_image_content_type(ur_image_sniff(*data, *len));
    *content_type = ct ? ct : "model/obj";
    return SVC_OK;
}

/* ------------------------------------------------------------ packs */

/* ur_file_fetch_fn over the store. */
static int store_fetch(void *user, const char *id, uint8_t **data, size_t *len, char *err)
{
    svc *s = user;
    char e[UG_ERR_SIZE] = "";
    int st = svc_store_get(s->store, SVC_BUCKET_ASSET_FILES, id, data, len, e);
    if (st == SVC_STORE_OK) return 0;
    if (st == SVC_STORE_NOTFOUND) return 1;
    ug_errf(err, "%s", e[0] ? e : "the store failed");
    return -1;
}

static svc_status status_of_asset(int rc)
{
    switch (rc) {
    case UR_ASSET_OK: return SVC_OK;
    case UR_ASSET_INVALID: return SVC_BAD_PACK;
    case UR_ASSET_MISSING: return SVC_MISSING_FILE;
    case UR_ASSET_BAD_FILE: return SVC_BAD_ASSET;
    case UR_ASSET_UNAVAILABLE: return SVC_STORE_DOWN;
    default: return SVC_NOMEM;
    }
}

static svc_status build_set(svc *s, const ur_pack *pack, ur_assetset **set, ur_assetset_report *report,
                            char *err)
{
    ur_assetset_desc d = {.pack = pack, .fetch = store_fetch, .fetch_user = s, .cache = s->packs->cache};
    char e[UG_ERR_SIZE] = "";
    int rc = ur_assetset_create(&d, set, report, e);
    if (rc != UR_ASSET_OK) ug_errf(err, "%s", e[0] ? e : "the pack's files could not be prepared");
    return status_of_asset(rc);
}

svc_status svc_pack_put(svc *s, const void *json, size_t len, svc_pack_info *out, char *err)
{
    memset(out, 0, sizeof *out);
    if (len == 0) {
        ug_errf(err, "empty body: POST the pack's JSON document");
        return SVC_EMPTY;
    }
    char e[UG_ERR_SIZE] = "";
    if (ur_pack_parse(json, len, &out->pack, e) != UG_OK) {
        ug_errf(err, "%s", e[0] ? e : "invalid pack");
        return SVC_BAD_PACK;
    }
    /* Every file it names is stored and fits its slot (and the decoded
     * files are in the cache for the first render). */
    ur_assetset *set = NULL;
    svc_status st = build_set(s, &out->pack, &set, &out->report, err);
    ur_assetset_release(set);
    if (st != SVC_OK) return st;
    char *canon = ur_pack_to_json(&out->pack);
    if (!canon || ur_pack_id(&out->pack, out->id)) {
        free(canon);
        ug_errf(err, "out of memory");
        return SVC_NOMEM;
    }
    out->bytes = strlen(canon);
    int sst = svc_store_put(s->store, SVC_BUCKET_PACKS, out->id, canon, out->bytes, e);
    free(canon);
    if (sst != SVC_STORE_OK && sst != SVC_STORE_EXISTS) {
        fprintf(stderr, "STORE: pack %s: %s\n", out->id, e);
        ug_errf(err, "%s", e);
        return svc_status_of_store(sst);
    }
    return sst == SVC_STORE_EXISTS ? SVC_EXISTS : SVC_OK;
}

svc_status svc_pack_get(svc *s, const char *id, uint8_t **json, size_t *len, char *err)
{
    *json = NULL;
    *len = 0;
    if (!ur_pack_is_id(id)) {
        ug_errf(err, "pack '%.80s' not found (expected a 64-hex id)", id ? id : "");
        return SVC_NOT_FOUND;
    }
    char e[UG_ERR_SIZE] = "";
    int st = svc_store_get(s->store, SVC_BUCKET_PACKS, id, json, len, e);
    if (st == SVC_STORE_NOTFOUND)
        ug_errf(err, "pack '%s' not found", id);
    else if (st != SVC_STORE_OK)
        ug_errf(err, "%s", e);
    return svc_status_of_store(st);
}

svc_status svc_pack_acquire(svc *s, const char *id, ur_assetset **out, char *err)
{
    *out = NULL;
    uint8_t *json = NULL;
    size_t len = 0;
    svc_status st = svc_pack_get(s, id, &json, &len, err);
    if (st != SVC_OK) return st;
    ur_pack pack;
    char e[UG_ERR_SIZE] = "";
    ug_status gs = ur_pack_parse((const char *)json, len, &pack, e);
    free(json);
    if (gs != UG_OK) {
        ug_errf(err, "stored pack '%.64s' cannot be parsed: %.150s", id, e);
        return SVC_INTERNAL;
    }
    ur_assetset_report rep;
    st = build_set(s, &pack, out, &rep, e);
    if (st == SVC_OK) return SVC_OK;
    /* A stored pack was checked when it was stored: files are immutable and
     * never removed, so only the store or memory can fail here. */
    ug_errf(err, "pack '%.64s': %.170s", id, e);
    return st == SVC_MISSING_FILE || st == SVC_BAD_ASSET || st == SVC_BAD_PACK ? SVC_INTERNAL : st;
}

/* A float as the fewest digits (up to 9) that a double parse, rounded to
 * float32, reads back as the same float (what JavaScript's Float32Array
 * does with Number(text)); 17 digits of the exact double otherwise. */
static int put_float(char *dst, size_t n, float x)
{
    char b[40];
    for (int p = 6; p <= 9; p++) {
        snprintf(b, sizeof b, "%.*g", p, (double)x);
        if ((float)strtod(b, NULL) == x) return snprintf(dst, n, "%s", b);
    }
    return snprintf(dst, n, "%.17g", (double)x);
}

svc_status svc_pack_model_obj(svc *s, const char *id, const char *slot, char **text, size_t *len, char *err)
{
    *text = NULL;
    *len = 0;
    int k = slot ? ur_pack_model_index(slot) : -1;
    if (k < 0) {
        ug_errf(err, "no model slot '%.40s' (the slots: sapling, bush, shrub, tree)", slot ? slot : "");
        return SVC_NOT_FOUND;
    }
    ur_assetset *set = NULL;
    svc_status st = svc_pack_acquire(s, id, &set, err);
    if (st != SVC_OK) return st;
    const float *v = NULL;
    const uint32_t *idx = NULL;
    int nv = 0, ni = 0;
    if (!ur_assetset_model(set, k, &v, &nv, &idx, &ni)) {
        ur_assetset_release(set);
        ug_errf(err, "pack '%.64s' does not name models.%s: it draws the built-in model "
                "(/assets/models/%s.obj)", id, slot, slot);
        return SVC_NOT_FOUND;
    }
    /* 3 lines per vertex of at most 3 numbers of 25 bytes, 1 per triangle
     * of 3 corners "i/i/i" of 3 x 10 digits. */
    size_t cap = 256 + (size_t)nv * 3 * (4 + 3 * 26) + (size_t)(ni / 3) * (3 + 3 * 34);
    char *out = malloc(cap);
    if (!out) {
        ur_assetset_release(set);
        ug_errf(err, "out of memory");
        return SVC_NOMEM;
    }
    size_t o = (size_t)snprintf(out, cap, "# Understory: models.%s of pack %s as the renderer draws it "
                                "(triangulated, Z up, scaled; docs/api.md)\n", slot, id);
    /* v, then vt, then vn of every vertex (offsets in its 8 floats) */
    static const struct { const char *tag; int off, n; } part[3] = {{"v", 0, 3}, {"vt", 6, 2}, {"vn", 3, 3}};
    for (int p = 0; p < 3; p++)
        for (int i = 0; i < nv; i++) {
            o += (size_t)snprintf(out + o, cap - o, "%s", part[p].tag);
            for (int c = 0; c < part[p].n; c++) {
                out[o++] = ' ';
                o += (size_t)put_float(out + o, cap - o, v[(size_t)i * 8 + (size_t)(part[p].off + c)]);
            }
            out[o++] = '\n';
        }
    for (int t = 0; t + 2 < ni; t += 3) {
        unsigned a = idx[t] + 1, b = idx[t + 1] + 1, c = idx[t + 2] + 1;
        o += (size_t)snprintf(out + o, cap - o, "f %u/%u/%u %u/%u/%u %u/%u/%u\n", a, a, a, b, b, b, c, c, c);
    }
    out[o] = 0;
    ur_assetset_release(set);
    *text = out;
    *len = o;
    return SVC_OK;
}

/* ------------------------------------------------------------ metrics */

void svc__packs_memory(svc *s, uint64_t *used, uint64_t *limit)
{
    *used = *limit = 0;
    size_t gsets = 0, gbytes = 0;
    svc_render_pool *rp = svc__render_pool(s);
    svc_render_pool_asset_stats(rp, &gsets, &gbytes);
    *used = gbytes;
    *limit = (uint64_t)svc_render_pool_available(rp) * UR_DEFAULT_ASSET_BYTES;
    if (s->packs) {
        ur_asset_cache_stats cs;
        ur_asset_cache_get_stats(s->packs->cache, &cs);
        *used += cs.bytes;
        *limit += cs.max_bytes;
    }
}

char *svc__packs_metrics(svc *s, char *text)
{
    if (!text || !s->packs) return text;
    ur_asset_cache_stats cs;
    ur_asset_cache_get_stats(s->packs->cache, &cs);
    size_t files = 0, packs = 0;
    uint64_t file_bytes = 0, pack_bytes = 0;
    char e[UG_ERR_SIZE];
    if (svc_store_stats(s->store, SVC_BUCKET_ASSET_FILES, &files, &file_bytes, e) != SVC_STORE_OK)
        files = 0, file_bytes = 0;
    if (svc_store_stats(s->store, SVC_BUCKET_PACKS, &packs, &pack_bytes, e) != SVC_STORE_OK)
        packs = 0, pack_bytes = 0;
    size_t gsets = 0, gbytes = 0;
    svc_render_pool_asset_stats(svc__render_pool(s), &gsets, &gbytes);
    char add[3072];
    int n = snprintf(add, sizeof add,
        "# HELP understory_stored_asset_files Uploaded asset files (textures, models) in the store.\n"
        "# TYPE understory_stored_asset_files gauge\nunderstory_stored_asset_files %zu\n"
        "# HELP understory_stored_asset_file_bytes Bytes of uploaded asset files in the store.\n"
        "# TYPE understory_stored_asset_file_bytes gauge\nunderstory_stored_asset_file_bytes %llu\n"
        "# HELP understory_stored_packs Uploaded asset packs in the store.\n"
        "# TYPE understory_stored_packs gauge\nunderstory_stored_packs %zu\n"
        "# HELP understory_stored_pack_bytes Bytes of uploaded asset packs (canonical JSON) in the store.\n"
        "# TYPE understory_stored_pack_bytes gauge\nunderstory_stored_pack_bytes %llu\n"
        "# HELP understory_asset_cache_bytes Bytes of decoded asset files in the shared cache.\n"
        "# TYPE understory_asset_cache_bytes gauge\nunderstory_asset_cache_bytes %zu\n"
        "# HELP understory_asset_cache_entries Decoded asset files in the shared cache.\n"
        "# TYPE understory_asset_cache_entries gauge\nunderstory_asset_cache_entries %zu\n"
        "# HELP understory_asset_cache_in_use Decoded asset files held by asset sets now.\n"
        "# TYPE understory_asset_cache_in_use gauge\nunderstory_asset_cache_in_use %zu\n"
        "# HELP understory_asset_cache_capacity_bytes Budget of the shared asset cache (--asset-cache-mb).\n"
        "# TYPE understory_asset_cache_capacity_bytes gauge\nunderstory_asset_cache_capacity_bytes %zu\n"
        "# HELP understory_asset_cache_hits_total Asset file lookups found decoded.\n"
        "# TYPE understory_asset_cache_hits_total counter\nunderstory_asset_cache_hits_total %llu\n"
        "# HELP understory_asset_cache_misses_total Asset file lookups that decoded the file.\n"
        "# TYPE understory_asset_cache_misses_total counter\nunderstory_asset_cache_misses_total %llu\n"
        "# HELP understory_asset_cache_evictions_total Decoded asset files evicted for the budget.\n"
        "# TYPE understory_asset_cache_evictions_total counter\nunderstory_asset_cache_evictions_total %llu\n"
        "# HELP understory_asset_cache_expirations_total Decoded asset files dropped after --asset-idle-s unused.\n"
        "# TYPE understory_asset_cache_expirations_total counter\nunderstory_asset_cache_expirations_total %llu\n"
        "# HELP understory_render_asset_sets Asset packs uploaded to the render contexts (all threads).\n"
        "# TYPE understory_render_asset_sets gauge\nunderstory_render_asset_sets %zu\n"
        "# HELP understory_render_asset_bytes GPU bytes of the asset packs uploaded to the render contexts.\n"
        "# TYPE understory_render_asset_bytes gauge\nunderstory_render_asset_bytes %zu\n",
        files, (unsigned long long)file_bytes, packs, (unsigned long long)pack_bytes, cs.bytes, cs.entries, cs.in_use, cs.max_bytes,
        (unsigned long long)cs.hits, (unsigned long long)cs.misses, (unsigned long long)cs.evictions,
        (unsigned long long)cs.expirations, gsets, gbytes);
    if (n < 0 || (size_t)n >= sizeof add) return text;
    size_t tl = strlen(text);
    char *r = realloc(text, tl + (size_t)n + 1);
    if (!r) {
        free(text);
        return NULL;
    }
    memcpy(r + tl, add, (size_t)n + 1);
    return r;
}
