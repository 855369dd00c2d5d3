/*
 * vw_scene.h - one scene in the viewer's memory, from a server (manifest +
 * blobs over HTTP, each checked against the manifest) or generated in-process
 * by the library (--local). Either way it ends up as a ur_scene_data.
 */
#ifndef VW_SCENE_H
#define VW_SCENE_H

#include <stdint.h>

#include "ug.h"
#include "ur.h"
#include "vw_http.h"

typedef struct vw_scene {
    uint32_t seed;
    char map[80], recipe[80];        /* ids ("default" or hex), or file names when local */
    int width, height;
    float extent[2];
    float *height_map, *variant_map, *leaf_layer_map;  /* width * height each */
    int count[UG_KIND_COUNT];
    float *matrices[UG_KIND_COUNT];  /* count * 16 floats each */
    ug_scene *generated;             /* set when local: the arrays above point into it */
    double load_ms;                  /* wall time of the fetch or generation */
} vw_scene;

/* Fetch /v1/scenes/{seed}?map=..&recipe=.. from `server` (e.g.
 * "http://127.0.0.1:8080"), then each blob the manifest names; every blob's
 * size must equal the manifest's (grids w*h*4, instances count*64). map and
 * recipe are ids ("default" when NULL). */
int vw_scene_fetch(const vw_http_desc *http, const char *server, uint32_t seed, const char *map,
                   const char *recipe, vw_scene **out, char *err);

/* Generate in-process with the library: `map` NULL = the embedded default
 * map, `recipe` NULL = the defaults. map_name / recipe_name label it. */
int vw_scene_generate(uint32_t seed, const ug_image *map, const ug_recipe *recipe,
                      const char *map_name, const char *recipe_name, vw_scene **out, char *err);

void vw_scene_destroy(vw_scene *s);  /* NULL ok */

/* Borrowed view for ur_renderer_set_scene. */
void vw_scene_data(const vw_scene *s, ur_scene_data *d);

/* Total instances. */
int vw_scene_instances(const vw_scene *s);

#endif
