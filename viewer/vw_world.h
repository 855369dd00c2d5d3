/*
 * vw_world.h - the viewer's world mode (--world, docs/viewer.md "World
 * mode"): the page's walk camera and tile streaming in C.
 *
 *  - vw_walk: the fly / walk camera (W A S D move, Shift runs, Q E / Space
 *    up and down when flying, drag looks; walk keeps the eye
 *    VW_WALK_HEIGHT above the ground under it). World metres in double.
 *  - vw_world: the tiles around the camera, fetched on worker threads from
 *    /v1/worlds/{seed}/tiles/... (or generated in-process with --local)
 *    within a budget: at most max_tiles held (loaded or loading), max_bytes
 *    loaded, max_inflight loads at once, nearest first; a load whose tile
 *    falls out of range is cancelled (its transfer aborted); loaded tiles
 *    neither wanted nor standing in for a missing one are released (GL
 *    objects deleted). The selection is ur_world_select (render/ur_world.h),
 *    the same as the page's (web/js/world.js) and the server's render.png.
 *
 * Threads: everything but the workers runs on the GL context's thread.
 */
#ifndef VW_WORLD_H
#define VW_WORLD_H

#include <stddef.h>
#include <stdint.h>

#include "ug.h"
#include "ug_world.h"
#include "ur.h"
#include "ur_world.h"
#include "vw_http.h"

#define VW_WALK_HEIGHT 1.7    /* metres above the ground */
#define VW_WALK_SPEED 1.4     /* m/s */
#define VW_FLY_SPEED 6.0      /* m/s */
#define VW_RUN_FACTOR 4.0

typedef struct vw_walk {
    double eye[3];            /* world metres */
    double yaw, pitch;        /* radians: yaw from +x towards +y, pitch above the horizon */
    int walk;                 /* 1 walk, 0 fly */
    int grounded;             /* walk: the ground under the eye is known */
    float fov_y_deg;
} vw_walk;

typedef struct vw_walk_input {
    double forward, right, up;   /* -1..1 (keys) */
    int run;
    double look_dx, look_dy;     /* pixels dragged */
} vw_walk_input;

/* Ground height at world (x, y), or 0 when unknown (*known = 0). */
typedef double (*vw_ground_fn)(void *user, double x, double y, int *known);

void vw_walk_init(vw_walk *c, const double eye[3], double yaw, double pitch, int walk);
/* dt seconds of input; ground may be NULL. */
void vw_walk_update(vw_walk *c, const vw_walk_input *in, double dt, vw_ground_fn ground, void *user);
/* Walk: eye at ground + VW_WALK_HEIGHT; fly: not below ground + 0.3. */
void vw_walk_settle(vw_walk *c, vw_ground_fn ground, void *user);
/* The camera to draw with, anchored at anchor (level-0 tiles of tile_size). */
void vw_walk_camera(const vw_walk *c, const int64_t anchor[2], double tile_size, float far_z, ur_world_camera *out);

typedef struct vw_world_desc {
    int local;                   /* 1: generate in-process */
    const char *server;          /* server mode: base URL */
    const char *map, *recipe;    /* ids (NULL = "default") */
    vw_http_desc http;           /* timeouts */
    const ug_image *map_img;     /* local: NULL = the embedded default map */
    const ug_recipe *recipe_local; /* local: NULL = defaults */
    uint32_t seed;
    float tile_size;             /* T (the recipe's extent) */
    float view, lod;             /* metres (ur_world_select_desc) */
    int max_tiles;               /* held: loaded + loading */
    size_t max_bytes;            /* loaded */
    int max_inflight;            /* loads at once (worker threads) */
} vw_world_desc;

typedef struct vw_world_stats {
    int wanted, loaded, inflight, drawn;
    size_t bytes;
    long requested, finished, cancelled, released, failed;
    int max_held, max_inflight;
    size_t max_bytes;
} vw_world_stats;

typedef struct vw_world vw_world;

/* Starts the workers. gpu: the tiles' GPU side (ur_world, borrowed). */
vw_world *vw_world_create(const vw_world_desc *desc, ur_world *gpu, char *err);
/* Cancels loads in flight, joins the workers, releases every tile. NULL ok. */
void vw_world_destroy(vw_world *w);

/* On the GL thread, once per frame: take finished loads (upload them),
 * select the tiles for eye, cancel loads out of range, release tiles no
 * longer needed, start loads within the budget. err: the last load
 * failure ("" when none); returns 0. */
int vw_world_update(vw_world *w, const double eye[3], char *err);
/* The handles to draw now: wanted tiles loaded, stand-ins for the missing
 * (their nearest loaded ancestor, else their loaded descendants). Returns
 * the count (at most max). */
int vw_world_draw_list(vw_world *w, int *handles, int max);
/* 1 when every wanted tile is loaded and nothing is in flight. */
int vw_world_idle(const vw_world *w);
void vw_world_get_stats(const vw_world *w, vw_world_stats *st);
/* Ground at world (x, y) from the finest loaded tile there (vw_ground_fn). */
double vw_world_ground(void *w, double x, double y, int *known);

#endif
