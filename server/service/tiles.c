/* tiles.c - world tiles as cache values: the ug_tile plus each part
 * serialised once (plain and gzip), shared by every request that sends it
 * (svc.h, "world tiles"). The twin of scene.c.
 *
 * Key: "t:<seed>:<map id>:<recipe id>:<level>:<tx>:<ty>" with ids resolved.
 * A tile not in the cache is made as a scene is (scene.c): one generation
 * job on the generation threads, admitted by its cost and memory (cost.c,
 * svc_tile_cost / svc_tile_scratch), joined by every request for it that
 * arrives meanwhile (svc_gen_wait). A world render's preparation, already
 * on a generation thread, makes its tiles in place (svc__tile_make); both
 * paths produce through the cache's single flight, so a tile is generated
 * once whichever asks. */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "svc_internal.h"

enum { GZ_UNKNOWN = 0, GZ_YES = 1, GZ_NO = -1 };
#define GZIP_MIN 2048

typedef struct part {
    svc_blob *plain, *gz;      /* owned references */
    int gz_state;
} part;

typedef struct tile_value {
    pthread_mutex_t lock;
    ug_tile *tile;
    part parts[UG_BLOB_COUNT];
    part manifest[4];          /* by variant: its URLs name "default" or ids */
} tile_value;

struct svc_tile {
    svc_cache_entry *entry;
};

static void part_clear(part *p)
{
    svc_blob_unref(p->plain);
    svc_blob_unref(p->gz);
    memset(p, 0, sizeof *p);
}

static void tile_free(void *v)
{
    tile_value *tv = v;
    for (int b = 0; b < UG_BLOB_COUNT; b++)
        part_clear(&tv->parts[b]);
    for (int m = 0; m < 4; m++)
        part_clear(&tv->manifest[m]);
    ug_tile_destroy(tv->tile);
    pthread_mutex_destroy(&tv->lock);
    free(tv);
}

static size_t tile_bytes(const ug_tile *t)
{
    const ug_scene *sc = &t->scene;
    size_t n = sizeof *t + 3 * (size_t)sc->width * (size_t)sc->height * sizeof(float);
    for (int k = 0; k < UG_KIND_COUNT; k++)
        n += (size_t)sc->foliage[k].count * 64;
    return n;
}

static void tile_key(const svc_tile_ref *ref, char key[SVC_GEN_KEY_MAX])
{
    snprintf(key, SVC_GEN_KEY_MAX, "t:%u:%s:%s:%d:%d:%d", (unsigned)ref->scene.seed, ref->scene.map_id,
             ref->scene.recipe_id, ref->level, (int)ref->tx, (int)ref->ty);
}

static svc_tile *handle_of(svc_cache_entry *e)
{
    svc_tile *h = malloc(sizeof *h);
    if (h)
        h->entry = e;
    return h;
}

/* Generate the tile of a producer entry (on a generation thread): publish
 * it, or fail it. recipe: loaded, passed ug_world_validate. */
static svc_status make(svc *s, svc_cache_entry *e, const svc_tile_ref *ref, const ug_recipe *recipe,
                       char *err)
{
    const svc_scene_ref *sr = &ref->scene;
    char m[UG_ERR_SIZE] = "", ge[UG_ERR_SIZE] = "";
    svc_cache_entry *hold = NULL;
    const ug_image *img = NULL;
    svc_status st = svc__map_acquire(s, sr->map_id, &img, &hold, m);
    if (st != SVC_OK)
        goto fail;
    ug_tile_desc desc = {
        .seed = sr->seed, .map = img, .recipe = recipe, .level = ref->level, .tx = ref->tx,
        .ty = ref->ty, .threads = s->desc.gen_threads,
    };
    ug_tile *tile = NULL;
    double t0 = svc_now();
    ug_status gs = ug_tile_generate(&desc, &tile, ge);
    double dt = svc_now() - t0;
    svc_cache_release(s->cache, hold);
    svc_metrics_tile_generation(s->metrics, dt, gs == UG_OK);
    if (gs != UG_OK) {
        st = gs == UG_ERR_NOMEM ? SVC_NOMEM
             : (gs == UG_ERR_LIMIT || gs == UG_ERR_INVALID) ? SVC_GEN_FAILED
                                                              : SVC_INTERNAL;
        snprintf(m, sizeof m, "tile generation failed: %.200s", ge);
        fprintf(stderr, "SCENE: world seed %u map %s recipe %s tile %d/%d/%d: %s\n", (unsigned)sr->seed,
                sr->map_id, sr->recipe_id, ref->level, (int)ref->tx, (int)ref->ty, ge);
        goto fail;
    }
    tile_value *tv = calloc(1, sizeof *tv);
    if (!tv) {
        ug_tile_destroy(tile);
        st = SVC_NOMEM;
        snprintf(m, sizeof m, "out of memory");
        goto fail;
    }
    pthread_mutex_init(&tv->lock, NULL);
    tv->tile = tile;
    svc_cache_publish(s->cache, e, tv, tile_bytes(tile), tile_free);
    return SVC_OK;
fail:
    svc_cache_fail(s->cache, e, (int)st, m);
    ug_errf(err, "%s", m);
    return st;
}

static svc_status produce(svc *s, svc_cache_entry *e, svc_gen_wait *w, char *err)
{
    return make(s, e, &w->what, &w->recipe, err);
}

svc_status svc__tile_make(svc *s, const svc_tile_ref *ref, const ug_recipe *recipe, svc_tile **out,
                          char *err)
{
    *out = NULL;
    char key[SVC_GEN_KEY_MAX];
    tile_key(ref, key);
    svc_cache_result res;
    svc_cache_entry *e = svc_cache_acquire(s->cache, key, &res, NULL);
    svc_tile *h = e ? handle_of(e) : NULL;
    if (!h) {
        svc_cache_release(s->cache, e);
        ug_errf(err, "out of memory");
        return SVC_NOMEM;
    }
    svc_status st = SVC_OK;
    if (res == SVC_CACHE_FAILED) {
        st = (svc_status)svc_cache_fail_status(e);
        ug_errf(err, "%s", svc_cache_fail_message(e));
    } else if (res == SVC_CACHE_PRODUCE) {
        st = make(s, e, ref, recipe, err);
    }
    if (st != SVC_OK) {
        svc_cache_release(s->cache, e);
        free(h);
        return st;
    }
    *out = h;
    return SVC_OK;
}

svc_tile *svc__tile_cached(svc *s, const svc_tile_ref *ref)
{
    char key[SVC_GEN_KEY_MAX];
    tile_key(ref, key);
    svc_cache_entry *e = svc_cache_lookup(s->cache, key);
    svc_tile *h = e ? handle_of(e) : NULL;
    if (!h)
        svc_cache_release(s->cache, e);
    return h;
}

svc_status svc_tile_lookup(svc *s, const svc_tile_ref *ref, svc_tile **out)
{
    *out = svc__tile_cached(s, ref);
    if (!*out)
        return SVC_NOT_FOUND;
    svc_metrics_cache_hit(s->metrics);
    return SVC_OK;
}

svc_status svc_tile_start(svc *s, const svc_tile_ref *ref, svc_waiter *waiter, svc_tile **out,
                          svc_tile_wait **wait, char *err)
{
    *out = NULL;
    *wait = NULL;
    char key[SVC_GEN_KEY_MAX];
    tile_key(ref, key);
    svc_cache_entry *e = NULL;
    if (svc__gen_find(s, key, waiter, &e, wait) == SVC_PENDING) {
        svc_metrics_cache_hit(s->metrics);   /* waits for another request's generation */
        return SVC_PENDING;
    }
    if (e) {
        svc_metrics_cache_hit(s->metrics);
        if (!(*out = handle_of(e))) {
            svc_cache_release(s->cache, e);
            ug_errf(err, "out of memory");
            return SVC_NOMEM;
        }
        return SVC_OK;
    }
    /* A new generation: the recipe decides whether it can be a world, its
     * cost, then admission. */
    svc_gen_wait *w = calloc(1, sizeof *w);
    if (!w) {
        ug_errf(err, "out of memory");
        return SVC_NOMEM;
    }
    char ge[UG_ERR_SIZE] = "";
    svc_status st = svc__recipe_load(s, ref->scene.recipe_id, &w->recipe, err);
    if (st == SVC_OK && ug_world_validate(&w->recipe, ge) != UG_OK) {
        ug_errf(err, "recipe '%.64s' cannot make a world: %.150s", ref->scene.recipe, ge);
        st = SVC_BAD_RECIPE;
    }
    if (st != SVC_OK) {
        free(w);
        return st;
    }
    double cost = svc_tile_cost(&w->recipe, ref->level);
    if (s->desc.max_scene_cost > 0 && cost > s->desc.max_scene_cost) {
        ug_errf(err, "a level-%d tile of this recipe costs %.1f M units to generate, over this server's "
                "ceiling of %.1f M (--max-scene-cost; docs/api.md, Generation cost: %d+1 samples per side, "
                "octaves, foliage points)", ref->level, cost / 1e6, s->desc.max_scene_cost / 1e6,
                w->recipe.grid[0]);
        free(w);
        svc_metrics_tile_refused(s->metrics);
        return SVC_TOO_COSTLY;
    }
    w->job.scratch = svc_tile_scratch(&w->recipe, ref->level, svc__map_cached(s, ref->scene.map_id));
    memcpy(w->key, key, sizeof key);
    w->what = *ref;
    snprintf(w->map_as, sizeof w->map_as, "%s", ref->scene.map ? ref->scene.map : "default");
    snprintf(w->recipe_as, sizeof w->recipe_as, "%s", ref->scene.recipe ? ref->scene.recipe : "default");
    w->what.scene.map = w->map_as;
    w->what.scene.recipe = w->recipe_as;
    w->produce = produce;
    w->rejected = svc_metrics_tile_rejected;
    w->noun = "tile";
    if (svc__gen_submit(s, w, waiter, wait))
        svc_metrics_cache_miss(s->metrics);
    else
        svc_metrics_cache_hit(s->metrics);
    return SVC_PENDING;
}

svc_status svc_tile_outcome(svc *s, svc_tile_wait *w, svc_tile **out, char *err)
{
    *out = NULL;
    svc_cache_entry *e = NULL;
    svc_status st = svc__gen_outcome(s, w, &e, err);
    if (st != SVC_OK)
        return st;
    if (!(*out = handle_of(e))) {
        svc_cache_release(s->cache, e);
        ug_errf(err, "out of memory");
        return SVC_NOMEM;
    }
    return SVC_OK;
}

void svc_tile_leave(svc *s, svc_tile_wait *w, svc_waiter *waiter)
{
    svc__gen_leave(s, w, waiter);
}

svc_status svc_tile_acquire(svc *s, const svc_tile_ref *ref, svc_tile **out, char *err)
{
    svc_blocking b;
    svc__blocking_init(&b);
    svc_tile_wait *wait = NULL;
    svc_status st = svc_tile_start(s, ref, &b.w, out, &wait, err);
    if (st == SVC_PENDING) {
        svc__blocking_wait(&b);
        st = svc_tile_outcome(s, wait, out, err);
        svc_tile_leave(s, wait, &b.w);
    }
    svc__blocking_destroy(&b);
    return st;
}

const ug_tile *svc_tile_get(const svc_tile *h)
{
    const tile_value *tv = svc_cache_value(h->entry);
    return tv->tile;
}

void svc_tile_release(svc *s, svc_tile *h)
{
    if (!h)
        return;
    svc_cache_release(s->cache, h->entry);
    free(h);
}

svc_status svc_tile_part(svc *s, svc_tile *h, const svc_tile_ref *ref, int part_ix, int gzip,
                         const char *url_prefix, const char *url_suffix, svc_blob **out, int *is_gzip,
                         char *err)
{
    *out = NULL;
    *is_gzip = 0;
    if (part_ix < 0 || part_ix > SVC_PART_MANIFEST) {
        ug_errf(err, "no such part");
        return SVC_NOT_FOUND;
    }
    tile_value *tv = svc_cache_value(h->entry);
    size_t added = 0;
    svc_status st = SVC_OK;
    pthread_mutex_lock(&tv->lock);
    part *p = part_ix == SVC_PART_MANIFEST ? &tv->manifest[ref->scene.variant & 3] : &tv->parts[part_ix];
    if (!p->plain) {
        uint8_t *data = NULL;
        size_t len = 0;
        if (part_ix == SVC_PART_MANIFEST) {
            char *j = ug_tile_manifest_json(tv->tile, ref->scene.map, ref->scene.recipe, url_prefix,
                                            url_suffix);
            if (j) {
                data = (uint8_t *)j;
                len = strlen(j);
            } else {
                ug_errf(err, "manifest: out of memory");
                st = SVC_NOMEM;
            }
        } else {
            char e[UG_ERR_SIZE] = "";
            if (ug_tile_blob(tv->tile, (ug_blob)part_ix, &data, &len, e) != UG_OK) {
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
    pthread_mutex_unlock(&tv->lock);
    if (added)
        svc_cache_add_bytes(s->cache, h->entry, added);
    return st;
}
