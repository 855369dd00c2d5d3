/* scene.c - generated scenes as cache values: the ug_scene plus each part
 * serialised once (plain and gzip), shared by every request that sends it
 * (svc.h).
 *
 * Key: "s:<seed>:<map id>:<recipe id>" with ids resolved ("default" -> the
 * content id of the built-in map / recipe). A scene not in the cache is
 * made by one generation job on the generation threads (gen_pool.h),
 * admitted by its cost (cost.c) and its memory; concurrent requests for it
 * join that job's waiters. The jobs' join-in (svc_gen_wait,
 * svc_internal.h) is shared with world tiles (tiles.c). */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gen_pool.h"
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

/* Generate the scene of a producer entry (on a generation thread):
 * publish it, or fail it. */
static svc_status produce(svc *s, svc_cache_entry *e, svc_gen_wait *w, char *err)
{
    const svc_scene_ref *ref = &w->what.scene;
    char m[UG_ERR_SIZE] = "";
    svc_cache_entry *hold = NULL;
    const ug_image *img = NULL;
    svc_status st = svc__map_acquire(s, ref->map_id, &img, &hold, m);
    if (st != SVC_OK)
        goto fail;
    ug_generate_desc desc = {
        .seed = ref->seed, .map = img, .recipe = &w->recipe, .threads = s->desc.gen_threads,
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

/* ---- generation jobs (svc_internal.h, svc_gen_wait): one per cache key
 * being made, shared by every request for it that arrives meanwhile (they
 * join its waiters). The job runs on the generation threads (gen_pool.h);
 * the last of the requests and the pool to let go frees it. Scenes and
 * world tiles (tiles.c) both go through here. */

static void scene_key(const svc_scene_ref *ref, char key[SVC_GEN_KEY_MAX])
{
    snprintf(key, SVC_GEN_KEY_MAX, "s:%u:%s:%s", (unsigned)ref->seed, ref->map_id, ref->recipe_id);
}

static svc_scene *handle_of(svc_cache_entry *e)
{
    svc_scene *h = malloc(sizeof *h);
    if (h)
        h->entry = e;
    return h;
}

static void wait_free(svc *s, svc_gen_wait *w)
{
    svc_cache_release(s->cache, w->entry);
    free(w);
}

/* Drop one reference (gen_lock held); 1 when it was the last. */
static int unref_locked(svc_gen_wait *w)
{
    return --w->refs == 0;
}

/* The job is over (made, failed or refused): call every waiter, drop the
 * pool's reference. */
static void job_finish(svc_gen_wait *w)
{
    svc *s = w->srv;
    pthread_mutex_lock(&s->gen_lock);
    svc_gen_wait **pp = (svc_gen_wait **)&s->scenes_inflight;
    while (*pp && *pp != w)
        pp = &(*pp)->next_inflight;
    if (*pp)
        *pp = w->next_inflight;
    w->done = 1;
    svc_waiter *list = w->waiters;
    w->waiters = NULL;
    int last = unref_locked(w);
    pthread_mutex_unlock(&s->gen_lock);
    while (list) {
        svc_waiter *n = list->next;   /* may be gone once called */
        list->fn(list->user);
        list = n;
    }
    if (last)
        wait_free(s, w);
}

static void job_run(svc_gen_job *job)
{
    svc_gen_wait *w = (svc_gen_wait *)job;
    svc *s = w->srv;
    svc_cache_result res;
    svc_cache_entry *e = svc_cache_acquire(s->cache, w->key, &res, NULL);
    if (!e) {
        w->status = SVC_NOMEM;
        snprintf(w->msg, sizeof w->msg, "out of memory");
    } else if (res == SVC_CACHE_HIT) {
        w->entry = e;
        w->status = SVC_OK;
    } else if (res == SVC_CACHE_FAILED) {
        w->status = (svc_status)svc_cache_fail_status(e);
        snprintf(w->msg, sizeof w->msg, "%s", svc_cache_fail_message(e));
        svc_cache_release(s->cache, e);
    } else {
        w->status = w->produce(s, e, w, w->msg);
        if (w->status == SVC_OK)
            w->entry = e;
        else
            svc_cache_release(s->cache, e);
    }
    job_finish(w);
}

/* The job in flight for key, joined by waiter (gen_lock held), or NULL. */
static svc_gen_wait *join_locked(svc *s, const char *key, svc_waiter *waiter)
{
    svc_gen_wait *x = s->scenes_inflight;
    while (x && strcmp(x->key, key))
        x = x->next_inflight;
    if (x) {
        x->refs++;
        waiter->next = x->waiters;
        x->waiters = waiter;
    }
    return x;
}

svc_status svc__gen_find(svc *s, const char *key, svc_waiter *waiter, svc_cache_entry **hit,
                         svc_gen_wait **wait)
{
    *hit = NULL;
    *wait = NULL;
    svc_cache_entry *e = svc_cache_lookup(s->cache, key);
    if (!e) {
        pthread_mutex_lock(&s->gen_lock);
        *wait = join_locked(s, key, waiter);
        /* a job publishes before it leaves the in-flight list */
        if (!*wait)
            e = svc_cache_lookup(s->cache, key);
        pthread_mutex_unlock(&s->gen_lock);
        if (*wait)
            return SVC_PENDING;
    }
    *hit = e;
    return e ? SVC_OK : SVC_NOT_FOUND;
}

int svc__map_cached(svc *s, const char *map_id)
{
    if (!strcmp(map_id, s->defaults.map_id))
        return 1;
    char mkey[80];
    snprintf(mkey, sizeof mkey, "m:%s", map_id);
    svc_cache_entry *me = svc_cache_lookup(s->cache, mkey);
    svc_cache_release(s->cache, me);
    return me != NULL;
}

int svc__gen_submit(svc *s, svc_gen_wait *w, svc_waiter *waiter, svc_gen_wait **wait)
{
    w->job.run = job_run;
    w->srv = s;
    pthread_mutex_lock(&s->gen_lock);
    svc_gen_wait *other = join_locked(s, w->key, waiter);   /* another request was quicker */
    if (!other) {
        w->refs = 2;   /* this request and the pool */
        waiter->next = NULL;
        w->waiters = waiter;
        w->next_inflight = s->scenes_inflight;
        s->scenes_inflight = w;
    }
    pthread_mutex_unlock(&s->gen_lock);
    if (other) {
        free(w);
        *wait = other;
        return 0;
    }
    *wait = w;
    int sub = svc_gen_pool_submit(s->gen, &w->job);
    if (sub != SVC_GEN_POOL_QUEUED) {
        svc__gen_refusal(s, sub, w->job.scratch, w->noun, &w->status, w->msg, sizeof w->msg);
        if (sub == SVC_GEN_POOL_FULL && w->rejected)
            w->rejected(s->metrics);
        job_finish(w);   /* calls waiter, maybe before this returns */
    }
    return 1;
}

void svc__gen_refusal(svc *s, int sub, uint64_t scratch, const char *noun, svc_status *st, char *msg,
                      size_t msg_size)
{
    if (sub == SVC_GEN_POOL_FULL) {
        svc_gen_pool_stats gs;
        svc_gen_pool_get_stats(s->gen, &gs);
        *st = SVC_GEN_BUSY;
        snprintf(msg, msg_size, "%s generation is saturated (%llu generation jobs queued or running, "
                 "the limit is %llu: --gen-queue); retry later", noun,
                 (unsigned long long)gs.depth, (unsigned long long)gs.capacity);
    } else if (sub == SVC_GEN_POOL_TOO_BIG) {
        *st = SVC_TOO_COSTLY;
        snprintf(msg, msg_size, "generating this %s needs %.0f MiB of working memory, over "
                 "this server's generation budget of %.0f MiB (--gen-memory-mb)", noun,
                 (double)scratch / 1048576.0, (double)s->desc.gen_memory / 1048576.0);
    } else {
        *st = SVC_GEN_BUSY;
        snprintf(msg, msg_size, "the server is stopping");
    }
}

svc_status svc__gen_outcome(svc *s, svc_gen_wait *w, svc_cache_entry **out, char *err)
{
    *out = NULL;
    if (w->status != SVC_OK) {
        ug_errf(err, "%s", w->msg);
        return w->status;
    }
    svc_cache_ref(s->cache, w->entry);
    *out = w->entry;
    return SVC_OK;
}

void svc__gen_leave(svc *s, svc_gen_wait *w, svc_waiter *waiter)
{
    if (!w)
        return;
    pthread_mutex_lock(&s->gen_lock);
    if (!w->done) {
        /* gone before the end (the server stopping): no call for it */
        svc_waiter **pp = &w->waiters;
        while (*pp && *pp != waiter)
            pp = &(*pp)->next;
        if (*pp)
            *pp = waiter->next;
    }
    int last = unref_locked(w);
    pthread_mutex_unlock(&s->gen_lock);
    if (last)
        wait_free(s, w);
}

/* ---- scenes on the generation jobs */

svc_status svc_scene_lookup(svc *s, const svc_scene_ref *ref, svc_scene **out)
{
    *out = NULL;
    char key[SVC_GEN_KEY_MAX];
    scene_key(ref, key);
    svc_cache_entry *e = svc_cache_lookup(s->cache, key);
    if (!e)
        return SVC_NOT_FOUND;
    if (!(*out = handle_of(e))) {
        svc_cache_release(s->cache, e);
        return SVC_NOT_FOUND;
    }
    svc_metrics_cache_hit(s->metrics);
    return SVC_OK;
}

svc_status svc_scene_start(svc *s, const svc_scene_ref *ref, svc_waiter *waiter, svc_scene **out,
                           svc_scene_wait **wait, char *err)
{
    *out = NULL;
    *wait = NULL;
    char key[SVC_GEN_KEY_MAX];
    scene_key(ref, key);
    svc_cache_entry *e = NULL;
    svc_status found = svc__gen_find(s, key, waiter, &e, wait);
    if (found == SVC_PENDING) {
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
    /* A new generation: its recipe decides its cost, then admission. */
    svc_gen_wait *w = calloc(1, sizeof *w);
    if (!w) {
        ug_errf(err, "out of memory");
        return SVC_NOMEM;
    }
    svc_status st = svc__recipe_load(s, ref->recipe_id, &w->recipe, err);
    if (st != SVC_OK) {
        free(w);
        return st;
    }
    double cost = svc_scene_cost(&w->recipe);
    if (s->desc.max_scene_cost > 0 && cost > s->desc.max_scene_cost) {
        ug_errf(err, "the recipe's generation cost is %.1f M units, over this server's ceiling of %.1f M "
                "(--max-scene-cost; docs/api.md, Generation cost: grid %dx%d, octaves, foliage points)",
                cost / 1e6, s->desc.max_scene_cost / 1e6, w->recipe.grid[0], w->recipe.grid[1]);
        free(w);
        svc_metrics_generation_refused(s->metrics);
        return SVC_TOO_COSTLY;
    }
    w->job.scratch = svc_scene_scratch(&w->recipe, svc__map_cached(s, ref->map_id));
    memcpy(w->key, key, sizeof key);
    w->what.scene = *ref;
    w->what.scene.map = w->what.scene.recipe = NULL;   /* the names as given are not needed */
    w->produce = produce;
    w->rejected = svc_metrics_generation_rejected;
    w->noun = "scene";
    if (svc__gen_submit(s, w, waiter, wait))
        svc_metrics_cache_miss(s->metrics);
    else
        svc_metrics_cache_hit(s->metrics);
    return SVC_PENDING;
}

svc_status svc_scene_outcome(svc *s, svc_scene_wait *w, svc_scene **out, char *err)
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

void svc_scene_leave(svc *s, svc_scene_wait *w, svc_waiter *waiter)
{
    svc__gen_leave(s, w, waiter);
}

/* The blocking forms: the same admission, waiting on a condition variable. */
static void blocking_done(void *user)
{
    svc_blocking *b = user;
    pthread_mutex_lock(&b->mu);
    b->done = 1;
    pthread_cond_signal(&b->cv);
    pthread_mutex_unlock(&b->mu);
}

void svc__blocking_init(svc_blocking *b)
{
    memset(b, 0, sizeof *b);
    b->w.fn = blocking_done;
    b->w.user = b;
    pthread_mutex_init(&b->mu, NULL);
    pthread_cond_init(&b->cv, NULL);
}

void svc__blocking_wait(svc_blocking *b)
{
    pthread_mutex_lock(&b->mu);
    while (!b->done)
        pthread_cond_wait(&b->cv, &b->mu);
    pthread_mutex_unlock(&b->mu);
}

void svc__blocking_destroy(svc_blocking *b)
{
    pthread_cond_destroy(&b->cv);
    pthread_mutex_destroy(&b->mu);
}

svc_status svc_scene_acquire(svc *s, const svc_scene_ref *ref, svc_scene **out, char *err)
{
    svc_blocking b;
    svc__blocking_init(&b);
    svc_scene_wait *wait = NULL;
    svc_status st = svc_scene_start(s, ref, &b.w, out, &wait, err);
    if (st == SVC_PENDING) {
        svc__blocking_wait(&b);
        st = svc_scene_outcome(s, wait, out, err);
        svc_scene_leave(s, wait, &b.w);
    }
    svc__blocking_destroy(&b);
    return st;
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
