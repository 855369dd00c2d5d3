/*
 * render_pool.h - render threads fed by a bounded queue.
 *
 * Each thread creates its own plat_headless (GL context + renderer) on itself
 * and keeps it for the life of the server. HTTP threads never wait on a
 * render: they submit a job (or get "full"), suspend their connection, and
 * the job's done callback (called on the render thread) resumes it.
 * A job is a picture (kind SVC_JOB_PNG: plat_headless_render_png) or the
 * scene's binary glTF (SVC_JOB_GLB: plat_headless_glb, whose ground bake
 * needs the thread's GL context too).
 */
#ifndef SVC_RENDER_POOL_H
#define SVC_RENDER_POOL_H

#include <stddef.h>
#include <stdint.h>

#include "metrics.h"
#include "ug.h"
#include "ur.h"
#include "ur_assets.h"
#include "ur_gltf.h"

typedef struct svc_render_pool svc_render_pool;

enum { SVC_JOB_PNG = 0, SVC_JOB_GLB = 1 };   /* svc_render_job.kind */
struct plat_world_frame;   /* headless.h */

typedef struct svc_render_job {
    /* inputs (owned by the submitter, valid until done is called) */
    const ug_scene *scene;
    const struct plat_world_frame *world;   /* set: a world render (camera and scene unused) */
    ur_camera camera;
    int width, height;
    int ao;                    /* ambient occlusion on (1) or off (0) */
    const ur_assetset *assets;   /* the asset pack to draw with (held by the submitter), NULL = built-in */
    void (*done)(struct svc_render_job *job);   /* on the render thread; last access to job */
    void *user;
    /* outputs */
    int ok;
    uint8_t *png;              /* malloc'd, the submitter frees */
    size_t png_len;
    double seconds;
    char err[UG_ERR_SIZE];
    struct svc_render_job *next;
    /* the job's kind (0, the zero value: a PNG of camera, width, height) */
    int kind;                  /* SVC_JOB_PNG or SVC_JOB_GLB */
    ur_gltf_options glb;       /* SVC_JOB_GLB: the writer's options (camera, width and height unused;
                                  its ids owned by the submitter); the file comes back in png / png_len */
} svc_render_job;

typedef struct svc_render_pool_desc {
    const char *backend;       /* plat_headless_create's want: auto|egl-device|... */
    int threads;               /* 0 = no rendering */
    int queue;                 /* jobs waiting or running before "full"; 0 = 8 */
    const ur_assets *assets;   /* NULL: every thread fails to start */
    svc_metrics *metrics;
    double asset_idle_s;       /* > 0: a thread drops the asset packs its context uploaded that no
                                  render has used for this long (checked after each job and
                                  while idle) */
} svc_render_pool_desc;

/* Starts the threads and waits until each has its context or has failed.
 * Never NULL unless out of memory; check svc_render_pool_available. */
svc_render_pool *svc_render_pool_create(const svc_render_pool_desc *desc);
/* Stops the threads after the queued jobs finish (later submits answer
 * UNAVAILABLE); destroy stops if needed, then frees. NULL ok. */
void svc_render_pool_stop(svc_render_pool *r);
void svc_render_pool_destroy(svc_render_pool *r);

int svc_render_pool_available(const svc_render_pool *r);       /* threads with a context */
const char *svc_render_pool_backend(const svc_render_pool *r); /* e.g. "EGL surfaceless (llvmpipe)" or "" */
const char *svc_render_pool_error(const svc_render_pool *r);   /* why none started, "" otherwise */
size_t svc_render_pool_depth(svc_render_pool *r);
size_t svc_render_pool_capacity(const svc_render_pool *r);
/* What the threads' renderers hold now (svc_render_bytes of what each keeps:
 * nothing after a large render, whose targets and scene are released). */
uint64_t svc_render_pool_target_bytes(svc_render_pool *r);
/* Asset packs uploaded to the threads' contexts now, and their GPU bytes
 * (ur_renderer_get_asset_stats summed over the threads). */
void svc_render_pool_asset_stats(const svc_render_pool *r, size_t *sets, size_t *bytes);

enum { SVC_RENDER_POOL_QUEUED = 0, SVC_RENDER_POOL_FULL = -1, SVC_RENDER_POOL_UNAVAILABLE = -2 };
int svc_render_pool_submit(svc_render_pool *r, svc_render_job *job);

#endif
