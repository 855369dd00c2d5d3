/* cli_scene.h - the scene inputs shared by `understory generate` and
 * `understory render`: --seed parsing, the scene map (--map FILE or the
 * built-in default map) and the recipe (--recipe FILE or the reference
 * recipe), with their content ids as the server computes them (map id =
 * SHA-256 of the PNG file's bytes, recipe id = ug_recipe_id; "default" for
 * the built-in ones). */
#ifndef CLI_SCENE_H
#define CLI_SCENE_H

#include <stddef.h>
#include <stdint.h>
#include "ug.h"

typedef struct cli_scene {
    ug_image map;
    ug_recipe recipe;
    char map_id[65];      /* "default" or 64 lowercase hex digits */
    char recipe_id[65];
} cli_scene;

/* Load the map (map_path NULL = the default map) and the recipe
 * (recipe_path NULL = the reference recipe) and their ids into *cs. 0, or
 * -1 after a message "PROG: FILE: reason" on stderr (cs freed). */
int cli_scene_load(cli_scene *cs, const char *prog, const char *map_path, const char *recipe_path);
void cli_scene_free(cli_scene *cs);   /* the map pixels; cs may be zeroed */

#endif
