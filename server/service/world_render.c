/* world_render.c - what a world render draws (svc.h, "world renders";
 * docs/rendering.md, "Worlds"): the camera's anchor, the tiles it sees
 * (ur_world_select with frustum culling), each acquired through the tile
 * cache (svc_tile_acquire, so generated through the same path as a tile
 * request), held until the render job is done. The join-in and the queue
 * are the scene render's (render.c). */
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
    int n;
    svc_tile **tiles;
    ur_world_tile *views;
    uint64_t *keys;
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
    for (int i = 0; i < h->n; i++)
        svc_tile_release(s, h->tiles[i]);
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

svc_status svc__world_hold(svc *s, const svc_world_render_req *q, svc_world_hold **out,
                           const struct plat_world_frame **frame, char *err)
{
    *out = NULL;
    *frame = NULL;
    ug_recipe recipe;
    char m[UG_ERR_SIZE] = "", ge[UG_ERR_SIZE] = "";
    svc_status st = svc__recipe_load(s, q->ref.recipe_id, &recipe, m);
    if (st != SVC_OK) {
        ug_errf(err, "%s", m);
        return st;
    }
    if (ug_world_validate(&recipe, ge) != UG_OK) {
        ug_errf(err, "recipe '%.64s' cannot make a world: %.150s", q->ref.recipe, ge);
        return SVC_BAD_RECIPE;
    }
    double T = (double)recipe.extent[0];
    double gx = floor(q->eye[0] / T), gy = floor(q->eye[1] / T);
    if (!(gx >= (double)INT32_MIN && gx <= (double)INT32_MAX && gy >= (double)INT32_MIN && gy <= (double)INT32_MAX)) {
        ug_errf(err, "eye (%.17g, %.17g) lies outside the world: level-0 tiles of %g m have int32 indices "
                     "(|x|, |y| below %.6g m)", q->eye[0], q->eye[1], T, T * 2147483648.0);
        return SVC_GEN_FAILED;
    }
    svc_world_hold *h = calloc(1, sizeof *h);
    if (!h) {
        ug_errf(err, "out of memory");
        return SVC_NOMEM;
    }
    ur_world_camera *cam = &h->frame.camera;
    ur_world_anchor((int64_t)gx, (int64_t)gy, cam->anchor);
    for (int i = 0; i < 3; i++) {
        double a = i < 2 ? (double)cam->anchor[i] * T : 0.0;
        cam->eye[i] = q->eye[i] - a;
        cam->target[i] = q->target[i] - a;
    }
    cam->fov_y_deg = q->fov_y_deg;
    cam->near_z = WORLD_NEAR;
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
        .tile_size = recipe.extent[0], .anchor = {cam->anchor[0], cam->anchor[1]},
        .eye = {cam->eye[0], cam->eye[1], cam->eye[2]}, .view_distance = q->view_distance,
        .lod_distance = q->lod_distance, .max_level = UG_WORLD_MAX_LEVEL, .view_proj = vp,
        .z_min = WORLD_Z_MIN, .z_max = WORLD_Z_MAX,
    };
    ur_tile_id *ids = malloc(UR_WORLD_MAX_TILES * sizeof *ids);
    int n = ids ? ur_world_select(&sd, ids, UR_WORLD_MAX_TILES, ge) : -2;
    if (n < 0 || n > UR_WORLD_MAX_TILES) {
        free(ids);
        free(h);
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
    h->tiles = calloc((size_t)(n ? n : 1), sizeof *h->tiles);
    h->views = calloc((size_t)(n ? n : 1), sizeof *h->views);
    h->keys = calloc((size_t)(n ? n : 1), sizeof *h->keys);
    if (!h->tiles || !h->views || !h->keys) {
        free(ids);
        svc__world_release(s, h);
        ug_errf(err, "out of memory");
        return SVC_NOMEM;
    }
    for (int i = 0; i < n; i++) {
        svc_tile_ref tr = {.scene = q->ref, .level = ids[i].level, .tx = ids[i].tx, .ty = ids[i].ty};
        st = svc_tile_acquire(s, &tr, &h->tiles[h->n], err);
        if (st != SVC_OK) {
            free(ids);
            svc__world_release(s, h);
            return st;
        }
        ur_world_tile_from_ug(&h->views[h->n], svc_tile_get(h->tiles[h->n]));
        h->keys[h->n] = tile_key(&q->ref, ids[i]);
        h->n++;
    }
    free(ids);
    h->frame.tiles = h->views;
    h->frame.keys = h->keys;
    h->frame.count = h->n;
    h->frame.detail = q->lod_distance;   /* small foliage on the tiles within the level-0 distance */
    *out = h;
    *frame = &h->frame;
    return SVC_OK;
}
