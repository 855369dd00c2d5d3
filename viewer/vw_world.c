/* vw_world.c - the viewer's walk camera and tile streaming. See vw_world.h
 * (the page's web/js/world.js and walk.js do the same). */
#include "vw_world.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ug.h"
#include "vw_manifest.h"

/* ------------------------------------------------------------ walk camera */

#define LOOK_RATE 0.004        /* radians per pixel dragged */
#define MAX_PITCH 1.5

void vw_walk_init(vw_walk *c, const double eye[3], double yaw, double pitch, int walk)
{
    memset(c, 0, sizeof *c);
    memcpy(c->eye, eye, sizeof c->eye);
    c->yaw = yaw;
    c->pitch = pitch;
    c->walk = walk;
    c->fov_y_deg = 65.0f;
}

void vw_walk_settle(vw_walk *c, vw_ground_fn ground, void *user)
{
    int known = 0;
    double g = ground ? ground(user, c->eye[0], c->eye[1], &known) : 0.0;
    if (!known) {
        c->grounded = 0;
        return;
    }
    if (c->walk)
        c->eye[2] = g + VW_WALK_HEIGHT;
    else if (c->eye[2] < g + 0.3)
        c->eye[2] = g + 0.3;
    c->grounded = 1;
}

void vw_walk_update(vw_walk *c, const vw_walk_input *in, double dt, vw_ground_fn ground, void *user)
{
    c->yaw -= in->look_dx * LOOK_RATE;
    c->pitch -= in->look_dy * LOOK_RATE;
    c->pitch = c->pitch > MAX_PITCH ? MAX_PITCH : (c->pitch < -MAX_PITCH ? -MAX_PITCH : c->pitch);
    double speed = (c->walk ? VW_WALK_SPEED : VW_FLY_SPEED) * (in->run ? VW_RUN_FACTOR : 1.0) * dt;
    double f = in->forward * speed, r = in->right * speed, u = c->walk ? 0.0 : in->up * speed;
    double cy = cos(c->yaw), sy = sin(c->yaw);
    if (c->walk) {
        c->eye[0] += f * cy + r * sy;
        c->eye[1] += f * sy - r * cy;
    } else {
        double cp = cos(c->pitch);
        c->eye[0] += f * cp * cy + r * sy;
        c->eye[1] += f * cp * sy - r * cy;
        c->eye[2] += f * sin(c->pitch) + u;
    }
    if (f != 0.0 || r != 0.0 || u != 0.0 || !c->grounded)
        vw_walk_settle(c, ground, user);
}

void vw_walk_camera(const vw_walk *c, const int64_t anchor[2], double tile_size, float far_z, ur_world_camera *out)
{
    memset(out, 0, sizeof *out);
    out->anchor[0] = anchor[0];
    out->anchor[1] = anchor[1];
    double cp = cos(c->pitch), d[3] = {cp * cos(c->yaw), cp * sin(c->yaw), sin(c->pitch)};
    for (int i = 0; i < 3; i++) {
        double a = i < 2 ? (double)anchor[i] * tile_size : 0.0;
        out->eye[i] = c->eye[i] - a;
        out->target[i] = out->eye[i] + d[i];
    }
    out->fov_y_deg = c->fov_y_deg;
    out->near_z = 0.1f;
    out->far_z = far_z;
}

/* ------------------------------------------------------------ loads */

typedef struct job {
    ur_tile_id id;
    _Atomic int cancel;          /* set by the GL thread: abort the transfer */
    int ok;
    char err[UG_ERR_SIZE];
    /* result */
    ug_tile *generated;          /* local */
    float *grid[3];              /* server: height, variant, leaf layer */
    float *mat[UG_KIND_COUNT];
    int count[UG_KIND_COUNT];
    int cells;
    float size;
    int64_t origin_tile[2];
    struct job *next;
} job;

typedef enum { T_LOADING = 1, T_LOADED, T_FAILED } tstate;

typedef struct tile {
    ur_tile_id id;
    tstate state;
    job *job;                    /* T_LOADING */
    int handle;                  /* T_LOADED */
    size_t bytes;
    float *height;               /* T_LOADED: for the ground */
    int cells;
    float size;
    int64_t origin_tile[2];
    double failed_at;
    int wanted, stand_in;        /* this update */
} tile;

struct vw_world {
    vw_world_desc desc;
    ur_world *gpu;
    pthread_t *threads;
    int nthreads;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    int stop;
    job *queue, *queue_tail, *done;
    tile *tiles;
    int ntiles, cap;
    ur_tile_id *sel;
    int nsel, nwanted;
    size_t bytes;
    vw_world_stats st;
    char last_err[UG_ERR_SIZE];
    ug_image default_map;        /* local without a map: the embedded one, decoded once */
    const ug_image *map;         /* local: the map the workers use */
};

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec / 1e9;
}

static void job_free(job *j)
{
    if (!j) return;
    ug_tile_destroy(j->generated);
    for (int i = 0; i < 3; i++) free(j->grid[i]);
    for (int k = 0; k < UG_KIND_COUNT; k++) free(j->mat[k]);
    free(j);
}

static void le_floats(float *f, size_t n)
{
    const uint16_t probe = 1;
    if (*(const uint8_t *)&probe) return;
    uint8_t *b = (uint8_t *)f;
    for (size_t i = 0; i < n; i++, b += 4) {
        uint8_t t0 = b[0], t1 = b[1];
        b[0] = b[3];
        b[1] = b[2];
        b[2] = t1;
        b[3] = t0;
    }
}

static int fetch_floats(const vw_http_desc *http, const char *manifest_url, const vw_manifest_blob *b, float **out,
                        char *err)
{
    char url[VW_URL_MAX];
    if (vw_manifest_resolve(manifest_url, b->url, url, sizeof url)) {
        ug_errf(err, "tile manifest: URL too long");
        return -1;
    }
    uint8_t *data;
    size_t len;
    if (vw_http_get(http, url, b->bytes, &data, &len, NULL, err)) return -1;
    if (len != b->bytes) {
        ug_errf(err, "GET %s: %zu bytes, the manifest says %zu", url, len, b->bytes);
        free(data);
        return -1;
    }
    le_floats((float *)(void *)data, len / 4);
    *out = (float *)(void *)data;
    return 0;
}

/* GET the tile manifest, check the tile's own fields, then its blobs. */
static int fetch_tile(const vw_world_desc *d, const _Atomic int *cancel, job *j)
{
    vw_http_desc http = d->http;
    http.cancel = cancel;
    char emap[200], erecipe[200], url[VW_URL_MAX];
    if (vw_http_escape(d->map ? d->map : "default", emap, sizeof emap) ||
        vw_http_escape(d->recipe ? d->recipe : "default", erecipe, sizeof erecipe)) {
        ug_errf(j->err, "map or recipe id too long");
        return -1;
    }
    size_t sl = strlen(d->server);
    while (sl && d->server[sl - 1] == '/') sl--;
    int n = snprintf(url, sizeof url, "%.*s/v1/worlds/%u/tiles/%d/%d/%d?map=%s&recipe=%s", (int)sl, d->server,
                     (unsigned)d->seed, j->id.level, (int)j->id.tx, (int)j->id.ty, emap, erecipe);
    if (n < 0 || (size_t)n >= sizeof url) {
        ug_errf(j->err, "server URL too long");
        return -1;
    }
    uint8_t *body;
    size_t len;
    if (vw_http_get(&http, url, VW_MANIFEST_MAX_BYTES, &body, &len, NULL, j->err)) return -1;
    vw_manifest *m = malloc(sizeof *m);
    cJSON *doc = cJSON_ParseWithLength((const char *)body, len);
    int rc = -1;
    char merr[UG_ERR_SIZE];
    if (!m || !doc) {
        ug_errf(j->err, "GET %s: %s", url, !m ? "out of memory" : "not JSON");
        goto out;
    }
    if (vw_manifest_parse((const char *)body, len, m, merr)) {
        ug_errf(j->err, "GET %s: %s", url, merr);
        goto out;
    }
    const cJSON *layout = cJSON_GetObjectItemCaseSensitive(doc, "layout");
    const cJSON *ot = cJSON_GetObjectItemCaseSensitive(doc, "origin_tile");
    const cJSON *lv = cJSON_GetObjectItemCaseSensitive(doc, "level");
    if (!cJSON_IsString(layout) || strcmp(layout->valuestring, "vertex") || !cJSON_IsArray(ot) ||
        cJSON_GetArraySize(ot) != 2 || !cJSON_IsNumber(lv) || lv->valuedouble != (double)j->id.level ||
        m->width != m->height || m->width < 2 || m->extent[0] != m->extent[1]) {
        ug_errf(j->err, "GET %s: not a tile manifest of level %d (layout \"vertex\", origin_tile, square grids)", url,
                j->id.level);
        goto out;
    }
    for (int i = 0; i < 2; i++) {
        double v = cJSON_GetArrayItem(ot, i)->valuedouble;
        if (!(fabs(v) < 9.0e15) || v != floor(v)) {
            ug_errf(j->err, "GET %s: origin_tile is not two integers", url);
            goto out;
        }
        j->origin_tile[i] = (int64_t)v;
    }
    int64_t s = (int64_t)1 << j->id.level;
    if (j->origin_tile[0] != (int64_t)j->id.tx * s || j->origin_tile[1] != (int64_t)j->id.ty * s) {
        ug_errf(j->err, "GET %s: origin_tile does not match the tile's coordinates", url);
        goto out;
    }
    j->cells = m->width - 1;
    j->size = m->extent[0];
    for (int g = 0; g < 3; g++)
        if (fetch_floats(&http, url, &m->blob[UG_BLOB_HEIGHT_F32 + g], &j->grid[g], j->err)) goto out;
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        j->count[k] = m->count[k];
        if (m->count[k] && fetch_floats(&http, url, &m->blob[UG_BLOB_INSTANCES + k], &j->mat[k], j->err)) goto out;
    }
    rc = 0;
out:
    cJSON_Delete(doc);
    free(m);
    free(body);
    return rc;
}

static void *worker(void *arg)
{
    vw_world *w = arg;
    pthread_mutex_lock(&w->mu);
    for (;;) {
        while (!w->queue && !w->stop) pthread_cond_wait(&w->cv, &w->mu);
        if (w->stop) break;
        job *j = w->queue;
        w->queue = j->next;
        if (!w->queue) w->queue_tail = NULL;
        pthread_mutex_unlock(&w->mu);
        if (atomic_load(&j->cancel)) {
            ug_errf(j->err, "cancelled");
        } else if (w->desc.local) {
            ug_tile_desc td = {.seed = w->desc.seed, .map = w->map, .recipe = w->desc.recipe_local,
                               .level = j->id.level, .tx = j->id.tx, .ty = j->id.ty};
            char e[UG_ERR_SIZE] = "";
            ug_status st = ug_tile_generate(&td, &j->generated, e);
            j->ok = st == UG_OK;
            if (!j->ok) ug_errf(j->err, "tile %d/%d/%d: %s", j->id.level, (int)j->id.tx, (int)j->id.ty, e);
            else {
                j->cells = j->generated->cells;
                j->size = j->generated->size;
                j->origin_tile[0] = j->generated->origin_tile[0];
                j->origin_tile[1] = j->generated->origin_tile[1];
            }
        } else {
            j->ok = fetch_tile(&w->desc, &j->cancel, j) == 0;
        }
        pthread_mutex_lock(&w->mu);
        j->next = w->done;
        w->done = j;
    }
    pthread_mutex_unlock(&w->mu);
    return NULL;
}

vw_world *vw_world_create(const vw_world_desc *desc, ur_world *gpu, char *err)
{
    if (!desc || !gpu || !(desc->tile_size > 0.0f) || desc->max_tiles < 1 || desc->max_inflight < 1 ||
        (!desc->local && !desc->server)) {
        ug_errf(err, "world: bad description");
        return NULL;
    }
    vw_world *w = calloc(1, sizeof *w);
    if (!w) {
        ug_errf(err, "world: out of memory");
        return NULL;
    }
    w->desc = *desc;
    w->gpu = gpu;
    w->map = desc->map_img;
    if (desc->local && !desc->map_img) {
        /* the embedded default map, as the server's "default" */
        size_t len;
        const uint8_t *png = ug_default_map_png(&len);
        char e[UG_ERR_SIZE];
        if (ug_png_decode(png, len, &w->default_map, e) != UG_OK) {
            ug_errf(err, "world: the default map: %s", e);
            free(w);
            return NULL;
        }
        w->map = &w->default_map;
    }
    pthread_mutex_init(&w->mu, NULL);
    pthread_cond_init(&w->cv, NULL);
    w->sel = malloc(UR_WORLD_MAX_TILES * sizeof *w->sel);
    w->threads = calloc((size_t)desc->max_inflight, sizeof *w->threads);
    if (!w->sel || !w->threads) {
        ug_errf(err, "world: out of memory");
        vw_world_destroy(w);
        return NULL;
    }
    for (int i = 0; i < desc->max_inflight; i++) {
        if (pthread_create(&w->threads[i], NULL, worker, w)) break;
        w->nthreads++;
    }
    if (w->nthreads == 0) {
        ug_errf(err, "world: cannot start a worker thread");
        vw_world_destroy(w);
        return NULL;
    }
    return w;
}

static void tile_drop(vw_world *w, tile *t)
{
    if (t->state == T_LOADED) {
        ur_world_release(w->gpu, t->handle);
        w->bytes -= t->bytes;
        w->st.released++;
    }
    if (t->state == T_LOADING && t->job) atomic_store(&t->job->cancel, 1);   /* freed when it comes back */
    free(t->height);
    *t = w->tiles[--w->ntiles];
}

void vw_world_destroy(vw_world *w)
{
    if (!w) return;
    pthread_mutex_lock(&w->mu);
    w->stop = 1;
    for (int i = 0; i < w->ntiles; i++)
        if (w->tiles[i].state == T_LOADING && w->tiles[i].job) atomic_store(&w->tiles[i].job->cancel, 1);
    pthread_cond_broadcast(&w->cv);
    pthread_mutex_unlock(&w->mu);
    for (int i = 0; i < w->nthreads; i++) pthread_join(w->threads[i], NULL);
    for (job *j = w->queue, *n; j; j = n) { n = j->next; job_free(j); }
    for (job *j = w->done, *n; j; j = n) { n = j->next; job_free(j); }
    while (w->ntiles) {
        w->tiles[0].job = NULL;
        tile_drop(w, &w->tiles[0]);
    }
    free(w->tiles);
    free(w->sel);
    free(w->threads);
    ug_image_free(&w->default_map);
    pthread_cond_destroy(&w->cv);
    pthread_mutex_destroy(&w->mu);
    free(w);
}

static tile *find(vw_world *w, ur_tile_id id)
{
    for (int i = 0; i < w->ntiles; i++)
        if (w->tiles[i].id.level == id.level && w->tiles[i].id.tx == id.tx && w->tiles[i].id.ty == id.ty)
            return &w->tiles[i];
    return NULL;
}

static tile *add(vw_world *w, ur_tile_id id)
{
    if (w->ntiles == w->cap) {
        int ncap = w->cap ? w->cap * 2 : 64;
        tile *p = realloc(w->tiles, (size_t)ncap * sizeof *p);
        if (!p) return NULL;
        w->tiles = p;
        w->cap = ncap;
    }
    tile *t = &w->tiles[w->ntiles++];
    memset(t, 0, sizeof *t);
    t->id = id;
    return t;
}

/* A finished load: upload it, or note the failure. */
static void finish(vw_world *w, job *j)
{
    tile *t = find(w, j->id);
    if (!t || t->state != T_LOADING || t->job != j) {   /* dropped meanwhile (counted then) */
        job_free(j);
        return;
    }
    t->job = NULL;
    if (!j->ok) {
        if (!atomic_load(&j->cancel)) {
            snprintf(w->last_err, sizeof w->last_err, "%s", j->err);
            w->st.failed++;
        }
        t->state = T_FAILED;
        t->failed_at = now_s();
        job_free(j);
        return;
    }
    ur_world_tile wt;
    memset(&wt, 0, sizeof wt);
    if (j->generated) {
        ur_world_tile_from_ug(&wt, j->generated);
    } else {
        wt.id = j->id;
        wt.origin_tile[0] = j->origin_tile[0];
        wt.origin_tile[1] = j->origin_tile[1];
        wt.tile_size = w->desc.tile_size;
        wt.data.width = wt.data.height = j->cells + 1;
        wt.data.extent[0] = wt.data.extent[1] = j->size;
        wt.data.height_map = j->grid[0];
        wt.data.variant_map = j->grid[1];
        wt.data.leaf_layer_map = j->grid[2];
        for (int k = 0; k < UG_KIND_COUNT; k++) {
            wt.data.foliage[k].count = j->count[k];
            wt.data.foliage[k].matrices = j->mat[k];
        }
    }
    char e[UG_ERR_SIZE] = "";
    size_t cells = (size_t)(j->cells + 1) * (size_t)(j->cells + 1);
    int h = ur_world_upload(w->gpu, &wt, e);
    float *height = h >= 0 ? malloc(cells * sizeof *height) : NULL;
    if (h < 0 || !height) {
        if (h >= 0) ur_world_release(w->gpu, h);
        snprintf(w->last_err, sizeof w->last_err, "upload: %s", h < 0 ? e : "out of memory");
        w->st.failed++;
        t->state = T_FAILED;
        t->failed_at = now_s();
        job_free(j);
        return;
    }
    memcpy(height, wt.data.height_map, cells * sizeof *height);
    t->state = T_LOADED;
    t->handle = h;
    t->height = height;
    t->cells = j->cells;
    t->size = j->size;
    t->origin_tile[0] = j->origin_tile[0];
    t->origin_tile[1] = j->origin_tile[1];
    t->bytes = cells * 12;
    for (int k = 0; k < UG_KIND_COUNT; k++) t->bytes += (size_t)wt.data.foliage[k].count * 64;
    w->bytes += t->bytes;
    w->st.finished++;
    job_free(j);
}

static double tile_distance(const vw_world *w, ur_tile_id id, const double eye[3])
{
    double T = (double)w->desc.tile_size, s = (double)((int64_t)1 << id.level) * T;
    double x0 = (double)id.tx * s, y0 = (double)id.ty * s;
    double dx = eye[0] < x0 ? x0 - eye[0] : (eye[0] > x0 + s ? eye[0] - x0 - s : 0.0);
    double dy = eye[1] < y0 ? y0 - eye[1] : (eye[1] > y0 + s ? eye[1] - y0 - s : 0.0);
    return sqrt(dx * dx + dy * dy + eye[2] * eye[2]);
}

/* Does loaded tile a (finer) lie inside tile b (coarser)? */
static int inside(const tile *a, ur_tile_id b)
{
    if (a->id.level >= b.level) return 0;
    int64_t S = (int64_t)1 << b.level;
    int64_t bx = (int64_t)b.tx * S, by = (int64_t)b.ty * S;
    return a->origin_tile[0] >= bx && a->origin_tile[0] < bx + S && a->origin_tile[1] >= by && a->origin_tile[1] < by + S;
}

/* Mark the stand-ins: for each wanted tile not loaded, its nearest loaded
 * ancestor, else its loaded descendants. */
static void mark_stand_ins(vw_world *w)
{
    for (int i = 0; i < w->ntiles; i++) w->tiles[i].stand_in = 0;
    for (int s = 0; s < w->nwanted; s++) {
        tile *t = find(w, w->sel[s]);
        if (t && t->state == T_LOADED) continue;
        ur_tile_id id = w->sel[s];
        int found = 0;
        for (int l = id.level + 1; l <= UG_WORLD_MAX_LEVEL && !found; l++) {
            int sh = l - id.level;
            ur_tile_id a = {l, (int32_t)((int64_t)id.tx >> sh), (int32_t)((int64_t)id.ty >> sh)};
            tile *p = find(w, a);
            if (p && p->state == T_LOADED) {
                p->stand_in = 1;
                found = 1;
            }
        }
        if (!found)
            for (int i = 0; i < w->ntiles; i++)
                if (w->tiles[i].state == T_LOADED && inside(&w->tiles[i], id)) w->tiles[i].stand_in = 1;
    }
}

typedef struct sel_sort {
    ur_tile_id id;
    double d;
} sel_sort;

static int by_d(const void *a, const void *b)
{
    const sel_sort *p = a, *q = b;
    return p->d < q->d ? -1 : (p->d > q->d ? 1 : 0);
}

int vw_world_update(vw_world *w, const double eye[3], char *err)
{
    /* finished loads */
    pthread_mutex_lock(&w->mu);
    job *done = w->done;
    w->done = NULL;
    pthread_mutex_unlock(&w->mu);
    while (done) {
        job *n = done->next;
        finish(w, done);
        done = n;
    }
    /* what the eye needs, nearest first, at most max_tiles */
    int64_t anchor[2];
    ur_world_anchor((int64_t)floor(eye[0] / (double)w->desc.tile_size), (int64_t)floor(eye[1] / (double)w->desc.tile_size),
                    anchor);
    ur_world_select_desc sd = {
        .tile_size = w->desc.tile_size, .anchor = {anchor[0], anchor[1]},
        .eye = {eye[0] - (double)anchor[0] * (double)w->desc.tile_size,
                eye[1] - (double)anchor[1] * (double)w->desc.tile_size, eye[2]},
        .view_distance = w->desc.view, .lod_distance = w->desc.lod, .max_level = UG_WORLD_MAX_LEVEL,
    };
    char e[UG_ERR_SIZE];
    int n = ur_world_select(&sd, w->sel, UR_WORLD_MAX_TILES, e);
    if (n < 0) n = 0;
    if (n > UR_WORLD_MAX_TILES) n = UR_WORLD_MAX_TILES;
    sel_sort *ss = malloc((size_t)(n ? n : 1) * sizeof *ss);
    if (ss) {
        for (int i = 0; i < n; i++) ss[i] = (sel_sort){w->sel[i], tile_distance(w, w->sel[i], eye)};
        qsort(ss, (size_t)n, sizeof *ss, by_d);
        for (int i = 0; i < n; i++) w->sel[i] = ss[i].id;
        free(ss);
    }
    w->nsel = n;
    w->nwanted = n < w->desc.max_tiles ? n : w->desc.max_tiles;
    for (int i = 0; i < w->ntiles; i++) w->tiles[i].wanted = 0;
    for (int s = 0; s < w->nwanted; s++) {
        tile *t = find(w, w->sel[s]);
        if (t) t->wanted = 1;
    }
    /* cancel loads out of range, release tiles neither wanted nor standing in */
    mark_stand_ins(w);
    for (int i = 0; i < w->ntiles;) {
        tile *t = &w->tiles[i];
        if (t->wanted || (t->state == T_LOADED && t->stand_in)) {
            i++;
            continue;
        }
        if (t->state == T_LOADING) w->st.cancelled++;
        tile_drop(w, t);   /* moves the last entry here */
    }
    /* start loads, nearest first, within the budget */
    int inflight = 0, held = 0;
    for (int i = 0; i < w->ntiles; i++) {
        inflight += w->tiles[i].state == T_LOADING;
        held += w->tiles[i].state == T_LOADING || w->tiles[i].state == T_LOADED;
    }
    double now = now_s();
    for (int s = 0; s < w->nwanted && inflight < w->desc.max_inflight && held < w->desc.max_tiles &&
                    w->bytes < w->desc.max_bytes;
         s++) {
        tile *t = find(w, w->sel[s]);
        if (t && (t->state != T_FAILED || now - t->failed_at < 5.0)) continue;
        if (!t && !(t = add(w, w->sel[s]))) break;
        job *j = calloc(1, sizeof *j);
        if (!j) break;
        j->id = t->id;
        atomic_init(&j->cancel, 0);
        t->state = T_LOADING;
        t->job = j;
        t->wanted = 1;
        pthread_mutex_lock(&w->mu);
        if (w->queue_tail) w->queue_tail->next = j;
        else w->queue = j;
        w->queue_tail = j;
        pthread_cond_signal(&w->cv);
        pthread_mutex_unlock(&w->mu);
        w->st.requested++;
        inflight++;
        held++;
    }
    if (inflight > w->st.max_inflight) w->st.max_inflight = inflight;
    if (held > w->st.max_held) w->st.max_held = held;
    if (w->bytes > w->st.max_bytes) w->st.max_bytes = w->bytes;
    ug_errf(err, "%s", w->last_err);
    return 0;
}

int vw_world_draw_list(vw_world *w, int *handles, int max)
{
    mark_stand_ins(w);
    int n = 0;
    for (int i = 0; i < w->ntiles && n < max; i++) {
        tile *t = &w->tiles[i];
        if (t->state != T_LOADED || !(t->wanted || t->stand_in)) continue;
        /* a stand-in ancestor hides what lies inside it */
        int hidden = 0;
        for (int k = 0; k < w->ntiles && !hidden; k++)
            hidden = k != i && w->tiles[k].state == T_LOADED && w->tiles[k].stand_in && inside(t, w->tiles[k].id);
        if (!hidden) handles[n++] = t->handle;
    }
    w->st.drawn = n;
    return n;
}

int vw_world_idle(const vw_world *w)
{
    for (int s = 0; s < w->nwanted; s++) {
        const tile *t = find((vw_world *)w, w->sel[s]);
        if (!t || t->state != T_LOADED) return 0;
    }
    for (int i = 0; i < w->ntiles; i++)
        if (w->tiles[i].state == T_LOADING) return 0;
    return 1;
}

void vw_world_get_stats(const vw_world *w, vw_world_stats *st)
{
    *st = w->st;
    st->wanted = w->nwanted;
    st->loaded = st->inflight = 0;
    for (int i = 0; i < w->ntiles; i++) {
        st->loaded += w->tiles[i].state == T_LOADED;
        st->inflight += w->tiles[i].state == T_LOADING;
    }
    st->bytes = w->bytes;
}

double vw_world_ground(void *user, double x, double y, int *known)
{
    vw_world *w = user;
    const tile *best = NULL;
    double T = (double)w->desc.tile_size, bx = 0.0, by = 0.0;
    for (int i = 0; i < w->ntiles; i++) {
        const tile *t = &w->tiles[i];
        if (t->state != T_LOADED) continue;
        double ox = (double)t->origin_tile[0] * T, oy = (double)t->origin_tile[1] * T;
        if (x >= ox && x <= ox + t->size && y >= oy && y <= oy + t->size && (!best || t->id.level < best->id.level)) {
            best = t;
            bx = ox;
            by = oy;
        }
    }
    *known = best != NULL;
    if (!best) return 0.0;
    /* ug_tile_ground_height over the kept grid */
    ug_tile view;
    memset(&view, 0, sizeof view);
    view.scene.height_map = best->height;
    view.scene.width = view.scene.height = best->cells + 1;
    view.cells = best->cells;
    view.size = best->size;
    return (double)ug_tile_ground_height(&view, (float)(x - bx), (float)(y - by));
}
