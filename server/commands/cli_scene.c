/* cli_scene.c - scene inputs of the generate and render commands
 * (cli_scene.h). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "cli_scene.h"

int cli_scene_load(cli_scene *cs, const char *prog, const char *map_path, const char *recipe_path)
{
    char err[UG_ERR_SIZE] = "";
    memset(cs, 0, sizeof *cs);
    snprintf(cs->map_id, sizeof cs->map_id, "default");
    snprintf(cs->recipe_id, sizeof cs->recipe_id, "default");
    ug_recipe_default(&cs->recipe);

    /* map: content id = SHA-256 of the file's bytes */
    size_t map_len = 0;
    uint8_t *map_bytes = NULL;
    const uint8_t *png;
    if (map_path) {
        map_bytes = cli_read_file(prog, map_path, UG_MAP_MAX_BYTES, &map_len);
        if (!map_bytes)
            return -1;
        png = map_bytes;
        ug_sha256_hex(png, map_len, cs->map_id);
    } else {
        png = ug_default_map_png(&map_len);
    }
    ug_status st = ug_png_decode(png, map_len, &cs->map, err);
    free(map_bytes);
    if (st != UG_OK) {
        fprintf(stderr, "%s: %s: %s\n", prog, map_path ? map_path : "default map", err);
        cli_scene_free(cs);
        return -1;
    }
    if (recipe_path) {
        size_t len = 0;
        uint8_t *json = cli_read_file(prog, recipe_path, UG_RECIPE_MAX_BYTES, &len);
        if (!json) {
            cli_scene_free(cs);
            return -1;
        }
        st = ug_recipe_parse((const char *)json, len, &cs->recipe, err);
        free(json);
        if (st != UG_OK) {
            fprintf(stderr, "%s: %s: %s\n", prog, recipe_path, err);
            cli_scene_free(cs);
            return -1;
        }
        ug_recipe_id(&cs->recipe, cs->recipe_id);
    }
    return 0;
}

void cli_scene_free(cli_scene *cs)
{
    if (cs)
        ug_image_free(&cs->map);
}
