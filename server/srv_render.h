/*
 * srv_render.h - render threads fed by a bounded queue.
 *
 * Each thread creates its own srv_headless (GL context + renderer) on itself
 * and keeps it for the life of the server. HTTP threads never wait on a
 * render: they submit a job (or get "full"), suspend their connection, and
 * the job's done callback (called on the render thread) resumes it.
 */
#ifndef SRV_RENDER_H
#define SRV_RENDER_H

#include <stddef.h>
#include <stdint.h>

#include "srv_metrics.h"
#include "ug.h"
#include "ur.h"
#include "ur_assets.h"

typedef struct srv_render srv_render;

typedef struct srv_render_job {
    /* inputs (owned by the submitter, valid until done is called) */
    const ug_scene *scene;
    ur_camera camera;
    int width, height;
    int ao;                    /* ambient occlusion on (1) or off (0) */
    void (*done)(struct srv_render_job *job);   /* on the render thread; last access to job */
    void *user;
    /* outputs */
    int ok;
    uint8_t *png;              /* malloc'd, the submitter frees */
    size_t png_len;
    double seconds;
    char err[UG_ERR_SIZE];
    struct srv_render_job *next;
} srv_render_job;

typedef struct srv_render_desc {
    const char *backend;       /* srv_headless_create's want: auto|egl-device|... */
    int threads;               /* 0 = no rendering */
    int queue;                 /* jobs waiting or running before "full"; 0 = 8 */
    const ur_assets *assets;   /* NULL: every thread fails to start */
    srv_metrics *metrics;
} srv_render_desc;

/* Starts the threads and waits until each has its context or has failed.
 * Never NULL unless out of memory; check srv_render_available. */
srv_render *srv_render_create(const srv_render_desc *desc);
/* Stops the threads after the queued jobs finish (later submits answer
 * UNAVAILABLE); destroy stops if needed, then frees. NULL ok. */
void srv_render_stop(srv_render *r);
void srv_render_destroy(srv_render *r);

int srv_render_available(const srv_render *r);       /* threads with a context */
const char *srv_render_backend(const srv_render *r); /* e.g. "EGL surfaceless (llvmpipe)" or "" */
const char *srv_render_error(const srv_render *r);   /* why none started, "" otherwise */
size_t srv_render_depth(srv_render *r);
size_t srv_render_capacity(const srv_render *r);

enum { SRV_RENDER_QUEUED = 0, SRV_RENDER_FULL = -1, SRV_RENDER_UNAVAILABLE = -2 };
int srv_render_submit(srv_render *r, srv_render_job *job);

#endif
