/*
 * ur_world.h - world tiles in the renderer (docs/rendering.md, "Worlds"):
 * which tiles a camera needs (pure C, no GL: the server, the viewer and
 * web/js/world.js choose the same tiles), and drawing many tiles at once
 * into the caller's current GLES 3.0 context with the renderer's shaders,
 * textures and models.
 *
 * Positions. Far from the origin a float cannot hold a world coordinate, so
 * nothing here forms one: a camera is an anchor (a level-0 tile index,
 * exact int64) plus metres from that tile's corner (double); a tile's place
 * is its origin_tile (exact) minus the anchor, times the tile side. The GPU
 * sees only anchor-relative floats (the anchor stays within a few km of the
 * eye), and the view matrix is built at the eye (camera-relative), so tile
 * (1000000, -1000000) draws as exactly as tile (0, 0).
 *
 * Levels of detail: a tile of level L >= 1 is replaced by its four children
 * while the eye is nearer to it than lod_distance * 2^(L-1) (3D distance to
 * the tile's square at z = 0), so level 0 is drawn within about
 * lod_distance and level L out to about lod_distance * 2^L; tiles farther
 * than view_distance (horizontally) are not drawn. Neighbours of different
 * levels share every other sample (gen/ug_world.h); the cracks left by the
 * T-junctions are closed by skirts: each tile's mesh has a ring of vertices
 * under its edges, hanging down by the tile's skirt depth.
 */
#ifndef UR_WORLD_H
#define UR_WORLD_H

#include <stddef.h>
#include <stdint.h>

#include "ug_world.h"
#include "ur.h"

#ifdef __cplusplus
extern "C" {
#endif

#define UR_WORLD_MAX_TILES 1024     /* tiles one selection or one frame may hold */
#define UR_WORLD_ANCHOR_STEP 64     /* level-0 tiles: anchors are multiples of this (ur_world_anchor) */

typedef struct ur_tile_id {
    int level;
    int32_t tx, ty;
} ur_tile_id;

/* The anchor of a camera at level-0 tile (ex, ey): the multiple of
 * UR_WORLD_ANCHOR_STEP at or below each (floor). The shading of the ground
 * is relative to it (textures are evaluated at anchor-relative positions),
 * so the page and the viewer keep an anchor while the eye stays within
 * UR_WORLD_ANCHOR_STEP tiles of it and move it only then. */
void ur_world_anchor(int64_t ex, int64_t ey, int64_t anchor[2]);

typedef struct ur_world_select_desc {
    float tile_size;             /* T, the level-0 tile side, metres */
    int64_t anchor[2];           /* level-0 tile index the eye is relative to */
    double eye[3];               /* metres from the anchor tile's corner */
    float view_distance;         /* metres (horizontal): no tile beyond */
    float lod_distance;          /* metres: level 0 within about this (see above) */
    int max_level;               /* coarsest level, 0 .. UG_WORLD_MAX_LEVEL */
    /* Optional frustum culling: the view-projection of a camera at the eye
     * (ur_world_view_proj), NULL = keep tiles all around the eye. Tiles are
     * culled as boxes from z_min to z_max (metres). */
    const float *view_proj;
    float z_min, z_max;
} ur_world_select_desc;

/* The tiles for a camera, coarsest-first quadtree order. Writes at most max
 * ids and returns how many the camera needs (more than max when they do
 * not fit: nothing is left out silently), or -1 on bad arguments (err). */
int ur_world_select(const ur_world_select_desc *d, ur_tile_id *out, int max, char *err);

/* Distance (metres) from the eye to the square of tile id at z = 0 (0 when
 * above it), the measure of the selection. */
double ur_world_tile_distance(const ur_world_select_desc *d, ur_tile_id id);

/* ---- drawing (needs the renderer's GL context current) */

/* A camera in the world: eye and target in metres from the anchor tile's
 * corner (double), up +z. */
typedef struct ur_world_camera {
    int64_t anchor[2];
    double eye[3], target[3];
    float fov_y_deg, near_z, far_z;
} ur_world_camera;

/* 1 when eye and target are finite and differ, the view is not vertical,
 * 0 < fov < 180 and 0 < near < far. */
int ur_world_camera_valid(const ur_world_camera *c);
/* The view-projection of c with the eye at the origin (camera-relative),
 * column-major: a point p metres from the eye is at clip = m * (p, 1). */
void ur_world_view_proj(const ur_world_camera *c, float aspect, float m[16]);

/* One tile as the API serves it (docs/formats.md, "World tiles"): the
 * vertex-layout grids ((n + 1)^2 samples) and instances relative to the
 * corner. Pointers are borrowed for the duration of ur_world_upload. */
typedef struct ur_world_tile {
    ur_tile_id id;
    int64_t origin_tile[2];      /* level-0 tile index of the corner */
    float tile_size;             /* T */
    ur_scene_data data;          /* width = height = n + 1, extent = 2^level T */
} ur_world_tile;

/* View a generated tile (no copy). */
void ur_world_tile_from_ug(ur_world_tile *t, const ug_tile *g);

typedef struct ur_world ur_world;

/* Tiles on the GPU, drawn by renderer r (which must outlive it). */
ur_world *ur_world_create(ur_renderer *r, char *err);
void ur_world_destroy(ur_world *w);   /* NULL ok; context current */

/* The skirt depth of a tile (metres): its height range plus one sample
 * spacing. Any gap between its edge and a neighbour's, of any level and
 * any LOD lines, is at most the height range of the samples along that
 * edge plus the slope across a span, so it is covered. */
float ur_world_skirt_depth(const ur_scene_data *d);

/* Upload a tile: returns its handle (>= 0), or -1 with err. */
int ur_world_upload(ur_world *w, const ur_world_tile *t, char *err);
/* Free a tile's GPU objects; its handle may be given out again. */
void ur_world_release(ur_world *w, int handle);
/* Small foliage (saplings, bushes, shrubs) is drawn on the tiles nearer
 * than this many metres (3D distance to the tile's square at z = 0); trees
 * on every tile. 0 (the default) = every tile. The page and the world
 * render.png set it to the level-0 distance: small foliage near, where it
 * is more than a few pixels tall (docs/rendering.md, "Worlds"). */
void ur_world_set_detail(ur_world *w, float metres);
/* Skirts on (1, the default) or off (0): for tests and comparisons that
 * show the cracks they close. */
void ur_world_set_skirts(ur_world *w, int on);
/* Tiles uploaded and not released, and the bytes of their GPU objects
 * (textures, and the instance matrices kept for culling). */
int ur_world_count(const ur_world *w);
size_t ur_world_bytes(const ur_world *w);

typedef struct ur_world_stats {
    int tiles, triangles;        /* ground triangles drawn (skirts included) */
    int instances[UG_KIND_COUNT];/* in the tiles drawn with that kind (before frustum culling) */
} ur_world_stats;

/* Draw the tiles `handles` (in any order) seen from cam into framebuffer
 * fbo (0 = default), or read the frame back as RGBA8, top row first.
 * stats may be NULL. */
int ur_world_draw(ur_world *w, const ur_world_camera *cam, const int *handles, int n, int width,
                  int height, unsigned fbo, ur_world_stats *stats, char *err);
int ur_world_draw_rgba(ur_world *w, const ur_world_camera *cam, const int *handles, int n, int width,
                       int height, uint8_t *rgba, ur_world_stats *stats, char *err);

/* ---- the terrain LOD of a vertex-layout tile (pure C; web/js/world.js
 * has the same function) */

/* Largest span, in sample cells, one coarse cell of a tile may cover: larger
 * than the scene's UR_LOD_MAX_STEP, since a distant tile is a few hundred
 * pixels wide and its level already chose its sample spacing. */
#define UR_WORLD_LOD_MAX_STEP 64

/* Vertex lines kept along one axis of a tile's (n + 3)-line mesh: line 0
 * (the skirt under the edge x = 0), lines 1 .. n + 1 (sample a - 1 at
 * (a - 1) * size / n) and line n + 2 (the skirt under x = size). As
 * ur_lod_lines: from line 1, each next line is the farthest 1 + m + s,
 * s a power of two <= UR_WORLD_LOD_MAX_STEP dividing the sample index m, whose
 * span projects to at most max_px pixels at its nearest point along the
 * axis; lines 0, 1, n + 1 and n + 2 are always kept (so neighbours of one
 * level share their edge vertices). Writes at most n + 3 lines; returns
 * the count. */
int ur_world_lod_lines(int n, float size, float eye, float focal_px, float max_px, uint32_t *lines);

#ifdef __cplusplus
}
#endif
#endif /* UR_WORLD_H */
