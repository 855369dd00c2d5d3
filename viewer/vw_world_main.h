/*
 * vw_world_main.h - understory-viewer --world (vw_world_main.c): the world
 * mode's window loop, run by main.c in the window it opened.
 */
#ifndef VW_WORLD_MAIN_H
#define VW_WORLD_MAIN_H

#include <signal.h>

#include "ug.h"
#include "vw_http.h"
#include "vw_options.h"

struct GLFWwindow;
/* Interactive, or --screenshot. map_img / recipe: the --local inputs (NULL =
 * defaults). quit: set by SIGINT / SIGTERM. Returns the exit status. */
int vw_world_run(struct GLFWwindow *win, const vw_options *opt, const vw_http_desc *http, const ug_image *map_img,
                 const ug_recipe *recipe, volatile sig_atomic_t *quit);

#endif
