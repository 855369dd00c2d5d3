/* scene.c - generated scenes as cache values: the ug_scene plus each part
 * serialised once (plain and gzip), shared by every request that sends it
 * (svc.h).
 *
 * Key: "s:<seed>:<map id>:<recipe id>" with ids resolved ("default" -> the
 * content id of the built-in map / recipe). Production is single-flight
 * through the cache: concurrent requests for a new scene wait for the one
 * generation. */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "svc_internal.h"

enum { GZ_UNKNOWN = 0, GZ_YES = 1, GZ_NO = -1 };

typedef struct part {
    svc_blob *plain, *gz;      /* owned references */
    int gz_state;
} part;

typedef struct scene_value {
    pthread_mutex_t lock;
    ug_scene *scene;
    part parts[UG_BLOB_COUNT];
    part manifest[4];          /* by variant: its URLs name "default" or ids */
} scene_value;

struct svc_scene {
    svc_cache_entry *entry;
};

#define GZIP_MIN 2048

int svc_valid_id(const char *s)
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

svc_status svc_resolve(svc *s, svc_scene_ref *ref, char *err)
{
    if (!ref->map || !ref->map[0])
        ref->map = "default";
    if (!ref->recipe || !ref->recipe[0])
        ref->recipe = "default";
    if (!svc_valid_id(ref->map)) {
        ug_errf(err, "map '%.80s' not found (expected 'default' or a 64-hex map id)", ref->map);
        return SVC_BAD_ID;
    }
    if (!svc_valid_id(ref->recipe)) {
        ug_errf(err, "recipe '%.80s' not found (expected 'default' or a 64-hex recipe id)", ref->recipe);
        return SVC_BAD_ID;
    }
    ref->variant = 0;
    if (!strcmp(ref->map, "default")) {
        memcpy(ref->map_id, s->defaults.map_id, 65);
        ref->variant |= 1;
    } else {
        memcpy(ref->map_id, ref->map, 65);
    }
    if (!strcmp(ref->recipe, "default")) {
        memcpy(ref->recipe_id, s->defaults.recipe_id, 65);
        ref->variant |= 2;
    } else {
        memcpy(ref->recipe_id, ref->recipe, 65);
    }
    return SVC_OK;
}

static void part_clear(part *p)
{
    svc_blob_unref(p->plain);
    svc_blob_unref(p->gz);
    memset(p, 0, sizeof *p);
}

static void scene_free(void *v)
{
    scene_value *sc = v;
    for (int b = 0; b < UG_BLOB_COUNT; b++)
        part_clear(&sc->parts[b]);
    for (int m = 0; m < 4; m++)
        part_clear(&sc->manifest[m]);
    ug_scene_destroy(sc->scene);
    pthread_mutex_destroy(&sc->lock);
    free(sc);
}

static size_t scene_bytes(const ug_scene *sc)
{
    size_t n = sizeof *sc + 3 * (size_t)sc->width * (size_t)sc->height * sizeof(float);
    for (int k = 0; k < UG_KIND_COUNT; k++)
        n += (size_t)sc->foliage[k].count * 64;
    return n;
}

/* Generate the scene of a producer entry: publish it, or fail it. */
static svc_status produce(svc *s, svc_cache_entry *e, const svc_scene_ref *ref, char *err)
{
    ug_recipe recipe;
    char m[UG_ERR_SIZE] = "";
    svc_status st = svc__recipe_load(s, ref->recipe_id, &recipe, m);
    svc_cache_entry *hold = NULL;
    const ug_image *img = NULL;
    if (st == SVC_OK)
        st = svc__map_acquire(s, ref->map_id, &img, &hold, m);
    if (st != SVC_OK)
        goto fail;
    ug_generate_desc desc = {
        .seed = ref->seed, .map = img, .recipe = &recipe, .threads = s->desc.gen_threads,
    };
    ug_scene *scene = NULL;
    char ge[UG_ERR_SIZE] = "";
    double t0 = svc_now();
    ug_status gs = ug_scene_generate(&desc, &scene, ge);
    double dt = svc_now() - t0;
    svc_cache_release(s->cache, hold);
    svc_metrics_generation(s->metrics, dt, gs == UG_OK);
    if (gs != UG_OK) {
        st = gs == UG_ERR_NOMEM ? SVC_NOMEM
             : (gs == UG_ERR_LIMIT || gs == UG_ERR_INVALID) ? SVC_GEN_FAILED
                                                              : SVC_INTERNAL;
        snprintf(m, sizeof m, "scene generation failed: %.200s", ge);
        fprintf(stderr, "SCENE: seed %u map %s recipe %s: %s\n", (unsigned)ref->seed, ref->map_id,
                ref->recipe_id, ge);
        goto fail;
    }
    scene_value *sc = calloc(1, sizeof *sc);
    if (!sc) {
        ug_scene_destroy(scene);
        st = SVC_NOMEM;
        snprintf(m, sizeof m, "out of memory");
        goto fail;
    }
    pthread_mutex_init(&sc->lock, NULL);
    sc->scene = scene;
    svc_cache_publish(s->cache, e, sc, scene_bytes(scene), scene_free);
    return SVC_OK;
fail:
    svc_cache_fail(s->cache, e, (int)st, m);
    ug_errf(err, "%s", m);
    return st;
}

svc_status svc_scene_acquire(svc *s, const svc_scene_ref *ref, svc_scene **out, char *err)
{
    *out = NULL;
    char key[160];
    snprintf(key, sizeof key, "s:%u:%s:%s", (unsigned)ref->seed, ref->map_id, ref->recipe_id);
    svc_cache_result res;
    svc_cache_entry *e = svc_cache_acquire(s->cache, key, &res, NULL);
    svc_scene *h = e ? malloc(sizeof *h) : NULL;
    if (!h) {
        svc_cache_release(s->cache, e);
        ug_errf(err, "out of memory");
        return SVC_NOMEM;
    }
    svc_status st = SVC_OK;
    if (res == SVC_CACHE_HIT) {
        svc_metrics_cache_hit(s->metrics);
    } else if (res == SVC_CACHE_FAILED) {
        st = (svc_status)svc_cache_fail_status(e);
        ug_errf(err, "%s", svc_cache_fail_message(e));
    } else {
        svc_metrics_cache_miss(s->metrics);
        st = produce(s, e, ref, err);
    }
    if (st != SVC_OK) {
        svc_cache_release(s->cache, e);
        free(h);
        return st;
    }
    h->entry = e;
    *out = h;
    return SVC_OK;
}

const ug_scene *svc_scene_get(const svc_scene *h)
{
    const scene_value *sc = svc_cache_value(h->entry);
    return sc->scene;
}

void svc_scene_release(svc *s, svc_scene *h)
{
    if (!h)
        return;
    svc_cache_release(s->cache, h->entry);
    free(h);
}

int svc_part_compressible(int part_ix)
{
    return part_ix != UG_BLOB_HEIGHT_PNG;
}

svc_status svc_scene_part(svc *s, svc_scene *h, const svc_scene_ref *ref, int part_ix, int gzip,
                          const char *url_prefix, const char *url_suffix, svc_blob **out,
                          int *is_gzip, char *err)
{
    *out = NULL;
    *is_gzip = 0;
    if (part_ix < 0 || part_ix > SVC_PART_MANIFEST) {
        ug_errf(err, "no such part");
        return SVC_NOT_FOUND;
    }
    scene_value *sc = svc_cache_value(h->entry);
    size_t added = 0;
    svc_status st = SVC_OK;
    pthread_mutex_lock(&sc->lock);
    part *p = part_ix == SVC_PART_MANIFEST ? &sc->manifest[ref->variant & 3] : &sc->parts[part_ix];
    if (!p->plain) {
        uint8_t *data = NULL;
        size_t len = 0;
        if (part_ix == SVC_PART_MANIFEST) {
            char *j = ug_manifest_json_served(sc->scene, ref->map, ref->recipe, url_prefix, url_suffix);
            if (j) {
                data = (uint8_t *)j;
                len = strlen(j);
            } else {
                ug_errf(err, "manifest: out of memory");
                st = SVC_NOMEM;
            }
        } else {
            char e[UG_ERR_SIZE] = "";
            if (ug_scene_blob(sc->scene, (ug_blob)part_ix, &data, &len, e) != UG_OK) {
                ug_errf(err, "serialising %s: %s", ug_blob_name((ug_blob)part_ix), e);
                data = NULL;
                st = SVC_INTERNAL;
            }
        }
        if (!data)
            goto out;
        p->plain = svc__blob_new(data, len);
        if (!p->plain) {
            ug_errf(err, "out of memory");
            st = SVC_NOMEM;
            goto out;
        }
        added += len;
        p->gz_state = (!svc_part_compressible(part_ix) || len < GZIP_MIN) ? GZ_NO : GZ_UNKNOWN;
    }
    if (gzip && p->gz_state == GZ_UNKNOWN) {
        size_t len = svc_blob_len(p->plain), zlen = 0;
        uint8_t *z = ug_gzip(svc_blob_data(p->plain), len, 6, &zlen);
        if (z && zlen < len - len / 10) {
            p->gz = svc__blob_new(z, zlen);
            if (p->gz) {
                p->gz_state = GZ_YES;
                added += zlen;
            }
        } else {
            free(z);
            p->gz_state = GZ_NO;
        }
    }
    int use_gz = gzip && p->gz_state == GZ_YES;
    *out = use_gz ? p->gz : p->plain;
    svc_blob_ref(*out);
    *is_gzip = use_gz;
out:
    pthread_mutex_unlock(&sc->lock);
    if (added)
        svc_cache_add_bytes(s->cache, h->entry, added);
    return st;
}
