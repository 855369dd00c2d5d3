/* egl.c - what the EGL backends share (context.h): an EGL display of a
 * platform (eglGetPlatformDisplayEXT), a GLES 3.0 context on it made
 * current with no surface at all (EGL_KHR_surfaceless_context: the renderer
 * draws into its own framebuffer objects).
 *
 * The display (one per platform, shared by every thread) is initialised
 * once and stays so for the life of the process: eglTerminate would pull it
 * from under other threads' contexts, and Mesa unloads its driver there. */
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "context.h"
#include "ug.h"

typedef struct egl_impl {
    EGLDisplay dpy;
    EGLContext ctx;
} egl_impl;

int plat_egl_has_ext(const char *list, const char *name)
{
    if (!list)
        return 0;
    size_t n = strlen(name);
    for (const char *p = list; (p = strstr(p, name)) != NULL; p += n)
        if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == 0))
            return 1;
    return 0;
}

static void *egl_getproc(const char *name)
{
    void *p;
    __eglMustCastToProperFunctionPointerType f = eglGetProcAddress(name);
    memcpy(&p, &f, sizeof p);
    return p;
}

static void egl_end(void *impl)
{
    egl_impl *e = impl;
    eglMakeCurrent(e->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(e->dpy, e->ctx);
    eglReleaseThread();
    free(e);
}

int plat_egl_start(plat_gl *gl, unsigned platform, void *native, const char *what, char *label,
                   size_t label_size, char *err)
{
    const char *cext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!plat_egl_has_ext(cext, "EGL_EXT_platform_base")) {
        ug_errf(err, "%s: EGL_EXT_platform_base not supported", what);
        return -1;
    }
    PFNEGLGETPLATFORMDISPLAYEXTPROC get_display =
        (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
    if (!get_display) {
        ug_errf(err, "%s: eglGetPlatformDisplayEXT not available", what);
        return -1;
    }
    EGLDisplay dpy = get_display((EGLenum)platform, native, NULL);
    if (dpy == EGL_NO_DISPLAY) {
        ug_errf(err, "%s: no display (EGL error 0x%04x)", what, (unsigned)eglGetError());
        return -1;
    }
    EGLint major = 0, minor = 0;
    if (!eglInitialize(dpy, &major, &minor)) {
        ug_errf(err, "%s: eglInitialize failed (EGL error 0x%04x)", what, (unsigned)eglGetError());
        return -1;
    }
    const char *dext = eglQueryString(dpy, EGL_EXTENSIONS);
    if (!plat_egl_has_ext(dext, "EGL_KHR_surfaceless_context")) {
        ug_errf(err, "%s: EGL_KHR_surfaceless_context not supported", what);
        return -1;
    }
    if (!eglBindAPI(EGL_OPENGL_ES_API)) {
        ug_errf(err, "%s: OpenGL ES API not available", what);
        return -1;
    }
    EGLConfig cfg = (EGLConfig)0; /* EGL_NO_CONFIG_KHR */
    if (!plat_egl_has_ext(dext, "EGL_KHR_no_config_context")) {
        const EGLint cattr[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_SURFACE_TYPE, EGL_DONT_CARE,
                                EGL_NONE};
        EGLint nc = 0;
        if (!eglChooseConfig(dpy, cattr, &cfg, 1, &nc) || nc < 1) {
            ug_errf(err, "%s: no GLES 3 config", what);
            return -1;
        }
    }
    const EGLint attr[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0, EGL_NONE};
    EGLContext ctx = eglCreateContext(dpy, cfg, EGL_NO_CONTEXT, attr);
    if (ctx == EGL_NO_CONTEXT) {
        ug_errf(err, "%s: cannot create a GLES 3.0 context (EGL error 0x%04x)", what,
                (unsigned)eglGetError());
        return -1;
    }
    if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
        ug_errf(err, "%s: eglMakeCurrent failed (EGL error 0x%04x)", what, (unsigned)eglGetError());
        eglDestroyContext(dpy, ctx);
        return -1;
    }
    egl_impl *e = malloc(sizeof *e);
    if (!e) {
        ug_errf(err, "%s: out of memory", what);
        eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglDestroyContext(dpy, ctx);
        return -1;
    }
    e->dpy = dpy;
    e->ctx = ctx;
    gl->impl = e;
    gl->getproc = egl_getproc;
    gl->end = egl_end;
    const unsigned char *(*get_string)(unsigned) = NULL;
    void *gs = egl_getproc("glGetString");
    memcpy(&get_string, &gs, sizeof gs);
    const char *gl_renderer = get_string ? (const char *)get_string(0x1F01 /* GL_RENDERER */) : NULL;
    if (label && label_size)
        snprintf(label, label_size, "%s (%s)", what, gl_renderer ? gl_renderer : "unknown renderer");
    return 0;
}
