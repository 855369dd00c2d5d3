/*
 * context.h - the GL context backends of the platform layer (one file
 * each), behind one interface: a backend makes an off-screen GLES 3.0
 * context current on the calling thread, or says why it cannot.
 * headless.c tries them from a table; nothing else uses this header.
 */
#ifndef PLAT_CONTEXT_H
#define PLAT_CONTEXT_H

#include <stddef.h>

/* A context made current by a backend. */
typedef struct plat_gl {
    void *impl;                               /* the backend's state */
    void *(*getproc)(const char *name);       /* GL entry points of this context */
    void (*end)(void *impl);                  /* release: current thread, frees impl */
} plat_gl;

/* Make a context current: 0 with *gl filled and label set to e.g.
 * "EGL surfaceless (llvmpipe)", or -1 with err (UG_ERR_SIZE bytes). */
typedef int (*plat_context_start)(plat_gl *gl, char *label, size_t label_size, char *err);

int plat_egl_device_start(plat_gl *gl, char *label, size_t label_size, char *err);       /* egl_device.c */
int plat_egl_surfaceless_start(plat_gl *gl, char *label, size_t label_size, char *err);  /* egl_surfaceless.c */
int plat_osmesa_start(plat_gl *gl, char *label, size_t label_size, char *err);           /* osmesa.c */

/* Shared by the two EGL backends (egl.c): the extension test, and a GLES
 * 3.0 context with no surface on eglGetPlatformDisplayEXT(platform, native). */
int plat_egl_has_ext(const char *list, const char *name);
int plat_egl_start(plat_gl *gl, unsigned platform, void *native, const char *what, char *label,
                   size_t label_size, char *err);

#endif
