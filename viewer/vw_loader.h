/*
 * vw_loader.h - loads scenes (and, when asked, the assets) on a worker thread,
 * so the window stays responsive while a server is slow, down or far away.
 * Nothing here touches GL: the caller makes the renderer from the assets and
 * uploads the scene on its own (context) thread.
 *
 * Requests supersede each other: a new request cancels the one in flight
 * (its HTTP transfer is aborted) and only the newest result is delivered.
 */
#ifndef VW_LOADER_H
#define VW_LOADER_H

#include <stdint.h>

#include "ug.h"
#include "ur_assets.h"
#include "ur_assetset.h"
#include "vw_http.h"
#include "vw_scene.h"

typedef struct vw_loader_desc {
    int local;                    /* 1: generate in-process, built-in assets */
    /* server mode */
    const char *server;           /* base URL */
    const char *map, *recipe;     /* ids, NULL = "default" */
    const char *assets;           /* an asset pack id, NULL = the built-in assets (vw_assets.h) */
    vw_http_desc http;            /* timeouts (the loader sets .cancel) */
    /* local mode (borrowed; must outlive the loader) */
    const ug_image *map_img;      /* NULL = the embedded default map */
    const ug_recipe *recipe_local;/* NULL = defaults */
    const char *map_name, *recipe_name;  /* labels */
    const char *texture_dir;      /* local texture overrides, NULL = none */
} vw_loader_desc;

typedef struct vw_load_result {
    uint32_t seed;
    vw_scene *scene;              /* owned by the caller now; NULL on failure */
    ur_assets *assets;            /* when asked for and loaded; caller owns */
    ur_assetset *pack;            /* with the assets when desc.assets names a pack; caller releases */
    char err[UG_ERR_SIZE];        /* "" on success */
} vw_load_result;

typedef struct vw_loader vw_loader;

/* Starts the worker thread. The desc's strings are borrowed. */
vw_loader *vw_loader_create(const vw_loader_desc *desc, char *err);
/* Cancels what is in flight and joins the worker. NULL ok. */
void vw_loader_destroy(vw_loader *l);

/* Ask for `seed`; with_assets: also (re)load the assets (first, so a scene
 * never arrives without the assets it was asked with). */
void vw_loader_request(vw_loader *l, uint32_t seed, int with_assets);
/* Takes the newest finished result: returns 1 and fills *out, or 0. */
int vw_loader_poll(vw_loader *l, vw_load_result *out);
/* Blocks until a result is ready and takes it. */
void vw_loader_wait(vw_loader *l, vw_load_result *out);
/* 1 while a request is pending or in flight. */
int vw_loader_busy(vw_loader *l);

#endif
