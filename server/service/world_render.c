/* world_render.c - what a world render draws (svc.h, "world renders";
 * docs/rendering.md, "Worlds"): the camera's anchor, the tiles it sees
 * (ur_world_select with frustum culling), held through the tile cache until
 * the render job is done. Planned on the request's thread (selection, the
 * tiles already cached, the cost of the others), filled on a generation
 * thread (the new tiles made one after the other, svc__tile_make: the same
 * cache entries and single flight as tile requests). The join-in and the
 * queues are in render.c. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headless.h"
#include "svc_internal.h"

/* Tiles are culled as boxes between these heights (metres): ground and
 * foliage of every valid recipe lie well inside. */
#define WORLD_Z_MIN -64.0f
#define WORLD_Z_MAX 256.0f
#define WORLD_NEAR 0.1f

struct svc_world_hold {
    int n;                      /* tiles selected */
    ur_tile_id *ids;
    svc_tile **tiles;           /* NULL where not in the cache when planned, until filled */
    ur_world_tile *views;
    uint64_t *keys;
    int missing;
    uint64_t scratch;           /* the most one missing tile reserves */
    svc_scene_ref ref;          /* ids resolved; map/recipe NULL */
    ug_recipe recipe;
    plat_world_frame frame;
};

void svc_world_render_key(svc *s, const svc_world_render_req *q, char key[SVC_RENDER_KEY_MAX])
{
    char in[640], hex[65];
    int n = snprintf(in, sizeof in,
                     "%s|%s|seed=%u|map=%s|recipe=%s|%dx%d|eye=%.17g,%.17g,%.17g|target=%.17g,%.17g,%.17g|"
                     "fov=%.9g|view=%.9g|lod=%.9g|%s",
                     UG_GENERATOR_VERSION, UG_WORLD_VERSION, (unsigned)q->ref.seed, q->ref.map_id,
                     q->ref.recipe_id, q->width, q->height, q->eye[0], q->eye[1], q->eye[2], q->target[0],
                     q->target[1], q->target[2], (double)q->fov_y_deg, (double)q->view_distance,
                     (double)q->lod_distance, svc_render_pool_backend(svc__render_pool(s)));
    ug_sha256_hex(in, n > 0 && (size_t)n < sizeof in ? (size_t)n : sizeof in - 1, hex);
    snprintf(key, SVC_RENDER_KEY_MAX, "w:%s", hex);
}

void svc__world_release(svc *s, svc_world_hold *h)
{
    if (!h)
        return;
    for (int i = 0; h->tiles && i < h->n; i++)
        svc_tile_release(s, h->tiles[i]);
    free(h->ids);
    free(h->tiles);
    free(h->views);
    free(h->keys);
    free(h);
}

static uint64_t tile_key(const svc_scene_ref *ref, ur_tile_id id)
{
    char in[200];
    int n = snprintf(in, sizeof in, "%s|%u|%s|%s|%d|%d|%d", UG_WORLD_VERSION, (unsigned)ref->seed, ref->map_id,
                     ref->recipe_id, id.level, (int)id.tx, (int)id.ty);
    size_t len = n > 0 ? (size_t)n : 0;
    return ((uint64_t)ug_hash_bytes(0x9e3779b9u, in, len) << 32) | ug_hash_bytes(0x7f4a7c15u, in, len);
}

svc_status svc__world_plan(svc *s, const svc_world_render_req *q, svc_world_hold **out, char *err)
{
    *out = NULL;
    svc_world_hold *h = calloc(1, sizeof *h);
    if (!h) {
        ug_errf(err, "out of memory");
        return SVC_NOMEM;
    }
    char m[UG_ERR_SIZE] = "", ge[UG_ERR_SIZE] = "";
    svc_status st = svc__recipe_load(s, q->ref.recipe_id, &h->recipe, m);
    if (st != SVC_OK) {
        free(h);
        ug_errf(err, "%s", m);
        return st;
    }
    if (ug_world_validate(&h->recipe, ge) != UG_OK) {
        free(h);
        ug_errf(err, "recipe '%.64s' cannot make a world: %.150s", q->ref.recipe, ge);
        return SVC_BAD_RECIPE;
    }
    const ug_recipe *recipe = &h->recipe;
    double T = (double)recipe->extent[0];
    double gx = floor(q->eye[0] / T), gy = floor(q->eye[1] / T);
    if (!(gx >= (double)INT32_MIN && gx <= (double)INT32_MAX && gy >= (double)INT32_MIN && gy <= (double)INT32_MAX)) {
        free(h);
        ug_errf(err, "eye (%.17g, %.17g) lies outside the world: level-0 tiles of %g m have int32 indices "
                     "(|x|, |y| below %.6g m)", q->eye[0], q->eye[1], T, T * 2147483648.0);
        return SVC_GEN_FAILED;
    }
    h->ref = q->ref;
    h->ref.map = h->ref.recipe = NULL;
    ur_world_camera *cam = &h->frame.camera;
    ur_world_anchor((int64_t)gx, (int64_t)gy, cam->anchor);
    for (int i = 0; i < 3; i++) {
        double a = i < 2 ? (double)cam->anchor[i] * T : 0.0;
        cam->eye[i] = q->eye[i] - a;
        cam->target[i] = q->target[i] - a;
    }
    cam->fov_y_deg = q->fov_y_deg;
    cam->near_z = WORLD_NEAR;
    h->frame.detail = q->lod_distance;   /* small foliage on the tiles within the level-0 distance */
    /* far: a little past the view distance (what lies beyond is cut there:
     * the selection already drops tiles wholly beyond it) */
    cam->far_z = 1.25f * (q->view_distance > 40.0f ? q->view_distance : 40.0f);
    if (!ur_world_camera_valid(cam)) {
        free(h);
        ug_errf(err, "camera: eye and target must differ and the view must not be vertical");
        return SVC_GEN_FAILED;
    }
    float vp[16];
    ur_world_view_proj(cam, (float)q->width / (float)q->height, vp);
    ur_world_select_desc sd = {
        .tile_size = recipe->extent[0], .anchor = {cam->anchor[0], cam->anchor[1]},
        .eye = {cam->eye[0], cam->eye[1], cam->eye[2]}, .view_distance = q->view_distance,
        .lod_distance = q->lod_distance, .max_level = UG_WORLD_MAX_LEVEL, .view_proj = vp,
        .z_min = WORLD_Z_MIN, .z_max = WORLD_Z_MAX,
    };
    h->ids = malloc(UR_WORLD_MAX_TILES * sizeof *h->ids);
    int n = h->ids ? ur_world_select(&sd, h->ids, UR_WORLD_MAX_TILES, ge) : -2;
    if (n < 0 || n > UR_WORLD_MAX_TILES) {
        svc__world_release(s, h);
        if (n == -2) {
            ug_errf(err, "out of memory");
            return SVC_NOMEM;
        }
        if (n < 0)
            ug_errf(err, "%s", ge);
        else
            ug_errf(err, "this view needs %d tiles, more than %d: lower view or raise lod", n, UR_WORLD_MAX_TILES);
        return SVC_GEN_FAILED;
    }
    h->n = n;
    h->tiles = calloc((size_t)(n ? n : 1), sizeof *h->tiles);
    h->views = calloc((size_t)(n ? n : 1), sizeof *h->views);
    h->keys = calloc((size_t)(n ? n : 1), sizeof *h->keys);
    if (!h->tiles || !h->views || !h->keys) {
        svc__world_release(s, h);
        ug_errf(err, "out of memory");
        return SVC_NOMEM;
    }
    /* the tiles cached now are held; each other one must be within the
     * cost ceiling, as a tile request for it would be */
    int map_cached = svc__map_cached(s, q->ref.map_id);
    for (int i = 0; i < n; i++) {
        svc_tile_ref tr = {.scene = h->ref, .level = h->ids[i].level, .tx = h->ids[i].tx, .ty = h->ids[i].ty};
        h->keys[i] = tile_key(&q->ref, h->ids[i]);
        if ((h->tiles[i] = svc__tile_cached(s, &tr))) {
            svc_metrics_cache_hit(s->metrics);
            continue;
        }
        svc_metrics_cache_miss(s->metrics);
        h->missing++;
        double cost = svc_tile_cost(recipe, tr.level);
        if (s->desc.max_scene_cost > 0 && cost > s->desc.max_scene_cost) {
            ug_errf(err, "this view needs level-%d tiles of this recipe, each costing %.1f M units to generate, "
                    "over this server's ceiling of %.1f M (--max-scene-cost; docs/api.md, Generation cost)",
                    tr.level, cost / 1e6, s->desc.max_scene_cost / 1e6);
            svc__world_release(s, h);
            svc_metrics_tile_refused(s->metrics);
            return SVC_TOO_COSTLY;
        }
        uint64_t b = svc_tile_scratch(recipe, tr.level, map_cached);
        if (b > h->scratch)
            h->scratch = b;
    }
    *out = h;
    return SVC_OK;
}

int svc__world_missing(const svc_world_hold *h)
{
    return h->missing;
}

uint64_t svc__world_scratch(const svc_world_hold *h)
{
    return h->scratch;
}

svc_status svc__world_fill(svc *s, svc_world_hold *h, const struct plat_world_frame **frame, char *err)
{
    *frame = NULL;
    for (int i = 0; i < h->n; i++) {
        if (!h->tiles[i]) {
            svc_tile_ref tr = {.scene = h->ref, .level = h->ids[i].level, .tx = h->ids[i].tx, .ty = h->ids[i].ty};
            svc_status st = svc__tile_make(s, &tr, &h->recipe, &h->tiles[i], err);
            if (st != SVC_OK)
                return st;
        }
        ur_world_tile_from_ug(&h->views[i], svc_tile_get(h->tiles[i]));
    }
    h->missing = 0;
    h->frame.tiles = h->views;
    h->frame.keys = h->keys;
    h->frame.count = h->n;
    *frame = &h->frame;
    return SVC_OK;
}
