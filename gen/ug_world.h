/*
 * ug_world.h - Understory generation library: an unbounded world of tiles.
 *
 * The same contract as ug.h: pure C11, no globals, no clock, no rand(); a
 * tile is a pure function of (seed, scene map, recipe, level, tx, ty), byte
 * for byte on every compiler, optimisation level, thread count and machine,
 * and it does not depend on which other tiles were generated before, or in
 * which order, or by which process. docs/generation.md ("Worlds") gives the
 * algorithm, docs/formats.md ("World tiles") the bytes, docs/recipe.md the
 * world fields (world.*). Scenes (ug_scene_generate) are not affected.
 *
 * Geometry (units metres, z up):
 *  - Level-0 tiles are squares of side T = recipe extent (extent[0] ==
 *    extent[1]); tile (tx, ty) at level L covers the 2^L x 2^L level-0 tiles
 *    (tx 2^L + a, ty 2^L + b), a, b in [0, 2^L): world
 *    [tx 2^L T, (tx + 1) 2^L T) x [ty 2^L T, (ty + 1) 2^L T).
 *    tx, ty: any int32; L: 0 .. UG_WORLD_MAX_LEVEL.
 *  - Grids are vertex-centred: n = recipe grid cells per side (grid[0] ==
 *    grid[1] <= UG_WORLD_MAX_CELLS), (n + 1) x (n + 1) samples, sample (i, j)
 *    at (i, j) * 2^L T / n from the tile's corner, row-major, row j = 0 (the
 *    tile's y = 0 edge) first. The outer rows and columns lie on the tile's
 *    edges and are bit-identical to the neighbours'; level L's samples are
 *    level 0's samples at every 2^L-th position, bit for bit.
 *  - Instances: every instance belongs to exactly one tile of a level (the
 *    one containing its position, half-open); their matrices are relative to
 *    the tile's corner (x, y in [0, 2^L T)), z absolute. Level L >= 1 keeps
 *    the level-0 instances (same x, y, yaw, scale) whose size
 *    (world.foliage.<kind>.size * scale * stretch) is at least
 *    world.lod.min_samples sample spacings, standing on that level's ground.
 *
 * Errors: UG_OK or a negative ug_status with a message in `err` naming the
 * field, coordinate or limit.
 */
#ifndef UG_WORLD_H
#define UG_WORLD_H

#include <stdint.h>

#include "ug.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Bumped whenever tile output changes on purpose (tile manifests carry it
 * beside UG_GENERATOR_VERSION). */
#define UG_WORLD_VERSION "understory-world/1"

#define UG_WORLD_MAX_LEVEL 8                 /* levels 0 .. 8: a level-8 tile is 256 x 256 level-0 tiles */
#define UG_WORLD_MAX_CELLS (UG_MAX_GRID - 1) /* grid cells per tile side: (n + 1)^2 samples */
/* Every lattice (noise octave, map texels, jittered-grid cells) may have at
 * most this many cells per level-0 tile side (docs/generation.md,
 * "Precision far from the origin"). */
#define UG_WORLD_MAX_LATTICE 4194304.0

/* A generated tile. `scene` holds the grids and instances in the scene's
 * layout (so ug_scene_blob and every scene consumer read it): width = height
 * = n + 1, extent = {size, size}, the instances' positions relative to the
 * tile's corner. Free with ug_tile_destroy. */
typedef struct ug_tile {
    ug_scene scene;
    int level;
    int32_t tx, ty;
    int cells;                 /* n */
    float tile_size;           /* T, the level-0 tile side */
    float size;                /* this tile's side, 2^level * T */
    float spacing;             /* sample spacing, size / n */
    int64_t origin_tile[2];    /* level-0 tile index of the corner: tx * 2^level, ty * 2^level */
    double origin[2];          /* metres: origin_tile * T, rounded to double */
    int max_level[UG_KIND_COUNT]; /* highest level at which each kind appears (-1: none) */
} ug_tile;

typedef struct ug_tile_desc {
    uint32_t seed;
    const ug_image *map;      /* NULL = no map (channels read 0 inside it) */
    const ug_recipe *recipe;  /* NULL = defaults */
    int level;                /* 0 .. UG_WORLD_MAX_LEVEL */
    int32_t tx, ty;
    int threads;              /* worker threads, 0 = 1. Output does not depend on it. */
    ug_timings *timings;      /* optional; height_ms, variant_ms, leaf_layer_ms, foliage_ms, total_ms */
} ug_tile_desc;

/* The world-only checks of a recipe (after ug_recipe_validate): square
 * extent and grid, grid <= UG_WORLD_MAX_CELLS cells, min_distance <=
 * spacing, every lattice within UG_WORLD_MAX_LATTICE, and for every kind
 * and every level at which it can appear, the most instances a tile can
 * draw within UG_MAX_INSTANCES. A recipe that passes can generate every tile
 * of every level. */
ug_status ug_world_validate(const ug_recipe *r, char *err);

/* Tile coordinates as parsed from outside input (any int64): level in
 * [0, UG_WORLD_MAX_LEVEL], tx and ty in the int32 range. Messages such as
 * "level: expected an integer in [0, 8], got 9". */
ug_status ug_tile_check(int64_t level, int64_t tx, int64_t ty, char *err);

/* The highest level at which kind k appears under recipe r (-1 when never):
 * 0 for a kind whose largest instance is smaller than min_samples sample
 * spacings at level 1, and so on. */
int ug_world_kind_max_level(const ug_recipe *r, ug_kind k);

ug_status ug_tile_generate(const ug_tile_desc *desc, ug_tile **out, char *err);
void ug_tile_destroy(ug_tile *t);

/* Ground height at (x, y) relative to the tile's corner, exactly as the
 * instances stand on it: each grid cell (i, j) .. (i + 1, j + 1) split along
 * the diagonal from (i, j) to (i + 1, j + 1), linear on each triangle;
 * points outside the tile take the nearest edge. */
float ug_tile_ground_height(const ug_tile *t, float x, float y);

/* One blob of a tile, the scene's formats (docs/formats.md): the same as
 * ug_scene_blob(&t->scene, ...). malloc'd. */
ug_status ug_tile_blob(const ug_tile *t, ug_blob b, uint8_t **out, size_t *len, char *err);

/* The tile manifest JSON (docs/formats.md, "World tiles"): the scene
 * manifest's keys (no camera) plus world, level, tx, ty, tile_size, origin,
 * origin_tile, layout "vertex", spacing and each kind's max_level. urls are
 * url_prefix + ug_blob_name(b) + url_suffix. malloc'd, NULL when out of
 * memory or on bad arguments. */
char *ug_tile_manifest_json(const ug_tile *t, const char *map_id, const char *recipe_id,
                            const char *url_prefix, const char *url_suffix);

#ifdef __cplusplus
}
#endif
#endif /* UG_WORLD_H */
