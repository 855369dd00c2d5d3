/* srv_scene.c - scenes and their prepared responses as cache values (srv_scene.h). */
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "srv_http.h"
#include "srv_scene.h"

/* A byte buffer shared by several MHD responses, freed with the last. */
typedef struct rbuf {
    atomic_int refs;
    size_t len;
    uint8_t *data;
} rbuf;

static void rbuf_unref(void *cls)
{
    rbuf *b = cls;
    if (atomic_fetch_sub(&b->refs, 1) == 1) {
        free(b->data);
        free(b);
    }
}

static rbuf *rbuf_new(uint8_t *data, size_t len)
{
    rbuf *b = malloc(sizeof *b);
    if (!b)
        return NULL;
    atomic_init(&b->refs, 1);
    b->len = len;
    b->data = data;
    return b;
}

enum { GZ_UNKNOWN = 0, GZ_YES = 1, GZ_NO = -1 };

typedef struct part {
    rbuf *plain, *gz;        /* owned references */
    int gz_state;
    struct MHD_Response *resp[2][2];   /* [immutable][gzip] */
} part;

typedef struct srv_scene {
    pthread_mutex_t lock;
    ug_scene *scene;
    uint32_t seed;
    char map_id[65], recipe_id[65];
    part parts[UG_BLOB_COUNT];
    part manifest[4];        /* by variant */
} srv_scene;

int srv_valid_id(const char *s)
{
    if (!s)
        return 0;
    if (!strcmp(s, "default"))
        return 1;
    size_t n = 0;
    for (; s[n]; n++)
        if (!((s[n] >= '0' && s[n] <= '9') || (s[n] >= 'a' && s[n] <= 'f')))
            return 0;
    return n == 64;
}

int srv_scene_resolve(srv_server *s, srv_scene_ref *ref, char *msg, size_t msg_size)
{
    if (!ref->map || !ref->map[0])
        ref->map = "default";
    if (!ref->recipe || !ref->recipe[0])
        ref->recipe = "default";
    if (!srv_valid_id(ref->map)) {
        snprintf(msg, msg_size, "map '%.80s' not found (expected 'default' or a 64-hex map id)", ref->map);
        return 404;
    }
    if (!srv_valid_id(ref->recipe)) {
        snprintf(msg, msg_size, "recipe '%.80s' not found (expected 'default' or a 64-hex recipe id)",
                 ref->recipe);
        return 404;
    }
    ref->variant = 0;
    if (!strcmp(ref->map, "default")) {
        memcpy(ref->map_id, s->default_map_id, 65);
        ref->variant |= 1;
    } else {
        memcpy(ref->map_id, ref->map, 65);
    }
    if (!strcmp(ref->recipe, "default")) {
        memcpy(ref->recipe_id, s->default_recipe_id, 65);
        ref->variant |= 2;
    } else {
        memcpy(ref->recipe_id, ref->recipe, 65);
    }
    return 0;
}

/* ---------------------------------------------------------------- maps */

static void image_free(void *v)
{
    ug_image *img = v;
    ug_image_free(img);
    free(img);
}

static int store_status_http(int st)
{
    switch (st) {
    case SRV_STORE_NOTFOUND: return 404;
    case SRV_STORE_FULL: return 507;
    case SRV_STORE_UNAVAILABLE: return 503;
    default: return 500;
    }
}

const ug_image *srv_map_acquire(srv_server *s, const char *map_id, srv_cache_entry **hold,
                                int *status, char *msg, size_t msg_size)
{
    *hold = NULL;
    if (!strcmp(map_id, s->default_map_id))
        return &s->default_map;
    char key[80];
    snprintf(key, sizeof key, "m:%s", map_id);
    srv_cache_result res;
    srv_cache_entry *e = srv_cache_acquire(s->cache, key, &res, NULL);
    if (!e) {
        *status = 500;
        snprintf(msg, msg_size, "out of memory");
        return NULL;
    }
    if (res == SRV_CACHE_FAILED) {
        *status = srv_cache_fail_status(e);
        snprintf(msg, msg_size, "%s", srv_cache_fail_message(e));
        srv_cache_release(s->cache, e);
        return NULL;
    }
    if (res == SRV_CACHE_PRODUCE) {
        char err[UG_ERR_SIZE] = "";
        uint8_t *png = NULL;
        size_t len = 0;
        int st = srv_store_get(s->store, SRV_BUCKET_MAPS, map_id, &png, &len, err);
        if (st != SRV_STORE_OK) {
            char m[300];
            if (st == SRV_STORE_NOTFOUND)
                snprintf(m, sizeof m, "map '%s' not found", map_id);
            else
                snprintf(m, sizeof m, "map '%s': %s", map_id, err);
            srv_cache_fail(s->cache, e, store_status_http(st), m);
            *status = store_status_http(st);
            snprintf(msg, msg_size, "%s", m);
            srv_cache_release(s->cache, e);
            return NULL;
        }
        ug_image *img = calloc(1, sizeof *img);
        ug_status gs = img ? ug_png_decode(png, len, img, err) : UG_ERR_NOMEM;
        free(png);
        if (gs != UG_OK) {
            char m[300];
            snprintf(m, sizeof m, "stored map '%s' cannot be decoded: %s", map_id, err);
            free(img);
            srv_cache_fail(s->cache, e, 500, m);
            *status = 500;
            snprintf(msg, msg_size, "%s", m);
            srv_cache_release(s->cache, e);
            return NULL;
        }
        srv_cache_publish(s->cache, e, img, sizeof *img + (size_t)img->width * (size_t)img->height * 4,
                          image_free);
    }
    *hold = e;
    return srv_cache_value(e);
}

/* ---------------------------------------------------------------- scenes */

static void part_clear(part *p)
{
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++)
            if (p->resp[i][j])
                MHD_destroy_response(p->resp[i][j]);
    if (p->plain)
        rbuf_unref(p->plain);
    if (p->gz)
        rbuf_unref(p->gz);
    memset(p, 0, sizeof *p);
}

static void scene_free(void *v)
{
    srv_scene *sc = v;
    for (int b = 0; b < UG_BLOB_COUNT; b++)
        part_clear(&sc->parts[b]);
    for (int m = 0; m < 4; m++)
        part_clear(&sc->manifest[m]);
    ug_scene_destroy(sc->scene);
    pthread_mutex_destroy(&sc->lock);
    free(sc);
}

const ug_scene *srv_scene_get(const srv_cache_entry *e)
{
    const srv_scene *sc = srv_cache_value(e);
    return sc->scene;
}

static size_t scene_bytes(const ug_scene *sc)
{
    size_t n = sizeof *sc + 3 * (size_t)sc->width * (size_t)sc->height * sizeof(float);
    for (int k = 0; k < UG_KIND_COUNT; k++)
        n += (size_t)sc->foliage[k].count * 64;
    return n;
}

static int load_recipe(srv_server *s, const char *recipe_id, ug_recipe *out, int *status, char *msg,
                       size_t msg_size)
{
    if (!strcmp(recipe_id, s->default_recipe_id)) {
        *out = s->default_recipe;
        return 0;
    }
    char err[UG_ERR_SIZE] = "";
    uint8_t *json = NULL;
    size_t len = 0;
    int st = srv_store_get(s->store, SRV_BUCKET_RECIPES, recipe_id, &json, &len, err);
    if (st != SRV_STORE_OK) {
        *status = store_status_http(st);
        if (st == SRV_STORE_NOTFOUND)
            snprintf(msg, msg_size, "recipe '%s' not found", recipe_id);
        else
            snprintf(msg, msg_size, "recipe '%s': %s", recipe_id, err);
        return -1;
    }
    ug_status gs = ug_recipe_parse((const char *)json, len, out, err);
    free(json);
    if (gs != UG_OK) {
        *status = 500;
        snprintf(msg, msg_size, "stored recipe '%s' cannot be parsed: %s", recipe_id, err);
        return -1;
    }
    return 0;
}

srv_cache_entry *srv_scene_acquire(srv_server *s, const srv_scene_ref *ref, int *status, char *msg,
                                   size_t msg_size)
{
    char key[160];
    snprintf(key, sizeof key, "s:%u:%s:%s", (unsigned)ref->seed, ref->map_id, ref->recipe_id);
    srv_cache_result res;
    int waited = 0;
    srv_cache_entry *e = srv_cache_acquire(s->cache, key, &res, &waited);
    if (!e) {
        *status = 500;
        snprintf(msg, msg_size, "out of memory");
        return NULL;
    }
    if (res == SRV_CACHE_HIT) {
        srv_metrics_cache_hit(s->metrics);
        return e;
    }
    if (res == SRV_CACHE_FAILED) {
        *status = srv_cache_fail_status(e);
        snprintf(msg, msg_size, "%s", srv_cache_fail_message(e));
        srv_cache_release(s->cache, e);
        return NULL;
    }
    srv_metrics_cache_miss(s->metrics);
    /* producer */
    ug_recipe recipe;
    char m[UG_ERR_SIZE + 100];
    int st = 500;
    if (load_recipe(s, ref->recipe_id, &recipe, &st, m, sizeof m) != 0) {
        srv_cache_fail(s->cache, e, st, m);
        goto fail;
    }
    srv_cache_entry *hold = NULL;
    const ug_image *img = srv_map_acquire(s, ref->map_id, &hold, &st, m, sizeof m);
    if (!img) {
        srv_cache_fail(s->cache, e, st, m);
        goto fail;
    }
    ug_generate_desc desc = {
        .seed = ref->seed, .map = img, .recipe = &recipe, .threads = s->cfg.gen_threads,
    };
    ug_scene *scene = NULL;
    char err[UG_ERR_SIZE] = "";
    double t0 = srv_now();
    ug_status gs = ug_scene_generate(&desc, &scene, err);
    double dt = srv_now() - t0;
    srv_cache_release(s->cache, hold);
    srv_metrics_generation(s->metrics, dt, gs == UG_OK);
    if (gs != UG_OK) {
        st = gs == UG_ERR_NOMEM ? 503 : (gs == UG_ERR_LIMIT || gs == UG_ERR_INVALID) ? 422 : 500;
        snprintf(m, sizeof m, "scene generation failed: %s", err);
        fprintf(stderr, "SCENE: seed %u map %s recipe %s: %s\n", (unsigned)ref->seed, ref->map_id,
                ref->recipe_id, err);
        srv_cache_fail(s->cache, e, st, m);
        goto fail;
    }
    srv_scene *sc = calloc(1, sizeof *sc);
    if (!sc) {
        ug_scene_destroy(scene);
        st = 503;
        snprintf(m, sizeof m, "out of memory");
        srv_cache_fail(s->cache, e, st, m);
        goto fail;
    }
    pthread_mutex_init(&sc->lock, NULL);
    sc->scene = scene;
    sc->seed = ref->seed;
    memcpy(sc->map_id, ref->map_id, 65);
    memcpy(sc->recipe_id, ref->recipe_id, 65);
    srv_cache_publish(s->cache, e, sc, scene_bytes(scene), scene_free);
    return e;
fail:
    *status = st;
    snprintf(msg, msg_size, "%s", m);
    srv_cache_release(s->cache, e);
    return NULL;
}

/* ----------------------------------------------------------- responses */

static void part_etag(const srv_scene_ref *ref, int part_ix, char out[48], int gz)
{
    char in[400];
    int n;
    if (part_ix == SRV_PART_MANIFEST)
        n = snprintf(in, sizeof in, "%s|seed=%u|map=%s|recipe=%s|manifest|variant=%d",
                     UG_GENERATOR_VERSION, (unsigned)ref->seed, ref->map_id, ref->recipe_id,
                     ref->variant);
    else
        n = snprintf(in, sizeof in, "%s|seed=%u|map=%s|recipe=%s|blob=%s", UG_GENERATOR_VERSION,
                     (unsigned)ref->seed, ref->map_id, ref->recipe_id, ug_blob_name((ug_blob)part_ix));
    char t[40];
    srv_etag_of(in, (size_t)n, t);
    if (gz) {
        t[33] = 0;  /* drop the closing quote */
        snprintf(out, 48, "%s-gz\"", t);
    } else {
        memcpy(out, t, 35);
    }
}

void srv_scene_etags(const srv_scene_ref *ref, int part_ix, char plain[48], char gz[48])
{
    part_etag(ref, part_ix, plain, 0);
    part_etag(ref, part_ix, gz, 1);
}

static const char *part_type(int part_ix)
{
    if (part_ix == SRV_PART_MANIFEST)
        return "application/json";
    if (part_ix == UG_BLOB_HEIGHT_PNG)
        return "image/png";
    return "application/octet-stream";
}

struct MHD_Response *srv_scene_response(srv_server *s, srv_cache_entry *e, const srv_scene_ref *ref,
                                        int part_ix, int gzip, char etag[48], char *msg,
                                        size_t msg_size)
{
    srv_scene *sc = srv_cache_value(e);
    int immutable = ref->variant == 0;
    size_t added = 0;
    struct MHD_Response *resp = NULL;
    pthread_mutex_lock(&sc->lock);
    part *p = part_ix == SRV_PART_MANIFEST ? &sc->manifest[ref->variant] : &sc->parts[part_ix];
    if (!p->plain) {
        uint8_t *data = NULL;
        size_t len = 0;
        if (part_ix == SRV_PART_MANIFEST) {
            char prefix[64], suffix[200];
            snprintf(prefix, sizeof prefix, "/v1/scenes/%u/", (unsigned)ref->seed);
            snprintf(suffix, sizeof suffix, "?map=%s&recipe=%s", ref->map, ref->recipe);
            char *j = ug_manifest_json(sc->scene, ref->map, ref->recipe, prefix, suffix);
            if (j) {
                data = (uint8_t *)j;
                len = strlen(j);
            } else {
                snprintf(msg, msg_size, "manifest: out of memory");
            }
        } else {
            char err[UG_ERR_SIZE] = "";
            if (ug_scene_blob(sc->scene, (ug_blob)part_ix, &data, &len, err) != UG_OK) {
                snprintf(msg, msg_size, "serialising %s: %s", ug_blob_name((ug_blob)part_ix), err);
                data = NULL;
            }
        }
        if (!data)
            goto out;
        p->plain = rbuf_new(data, len);
        if (!p->plain) {
            free(data);
            snprintf(msg, msg_size, "out of memory");
            goto out;
        }
        added += len;
        /* PNG is compressed already */
        p->gz_state = (part_ix == UG_BLOB_HEIGHT_PNG || len < SRV_GZIP_MIN) ? GZ_NO : GZ_UNKNOWN;
    }
    if (gzip && p->gz_state == GZ_UNKNOWN) {
        size_t zlen = 0;
        uint8_t *z = srv_gzip(p->plain->data, p->plain->len, 6, &zlen);
        if (z && zlen < p->plain->len - p->plain->len / 10) {
            p->gz = rbuf_new(z, zlen);
            if (p->gz) {
                p->gz_state = GZ_YES;
                added += zlen;
            } else {
                free(z);
            }
        } else {
            free(z);
            p->gz_state = GZ_NO;
        }
    }
    int use_gz = gzip && p->gz_state == GZ_YES;
    resp = p->resp[immutable][use_gz];
    if (!resp) {
        rbuf *b = use_gz ? p->gz : p->plain;
        resp = MHD_create_response_from_buffer_with_free_callback_cls(b->len, b->data, rbuf_unref, b);
        if (!resp) {
            snprintf(msg, msg_size, "out of memory");
            goto out;
        }
        atomic_fetch_add(&b->refs, 1);
        char tag[48];
        part_etag(ref, part_ix, tag, use_gz);
        srv_add_common_headers(resp);
        MHD_add_response_header(resp, "Content-Type", part_type(part_ix));
        MHD_add_response_header(resp, "ETag", tag);
        MHD_add_response_header(resp, "Cache-Control", immutable ? SRV_CC_IMMUTABLE : SRV_CC_SHORT);
        if (p->gz_state != GZ_NO || use_gz)
            MHD_add_response_header(resp, "Vary", "Accept-Encoding");
        if (use_gz)
            MHD_add_response_header(resp, "Content-Encoding", "gzip");
        p->resp[immutable][use_gz] = resp;
    }
    part_etag(ref, part_ix, etag, use_gz);
out:
    pthread_mutex_unlock(&sc->lock);
    if (added)
        srv_cache_add_bytes(s->cache, e, added);
    return resp;
}
