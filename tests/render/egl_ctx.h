/* egl_ctx.h - test helper: a headless GLES 3.0 context on the EGL
 * surfaceless Mesa platform (llvmpipe on a machine without a GPU), current
 * on the calling thread, and the getproc the renderer loads GL through. */
#ifndef TEST_EGL_CTX_H
#define TEST_EGL_CTX_H

#include <stdio.h>
#include <string.h>

#include <EGL/egl.h>
#include <EGL/eglext.h>

static void *egl_ctx_getproc(const char *name)
{
    void *p;
    __eglMustCastToProperFunctionPointerType f = eglGetProcAddress(name);
    memcpy(&p, &f, sizeof p);
    return p;
}

/* 0 with the context current; -1 with a message in err. */
static int egl_ctx_start(EGLDisplay *dpy_out, EGLContext *ctx_out, char *err, size_t errsz)
{
    PFNEGLGETPLATFORMDISPLAYEXTPROC get_display =
        (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
    if (!get_display) {
        snprintf(err, errsz, "eglGetPlatformDisplayEXT not available");
        return -1;
    }
    EGLDisplay dpy = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL);
    EGLint major, minor;
    if (dpy == EGL_NO_DISPLAY || !eglInitialize(dpy, &major, &minor)) {
        snprintf(err, errsz, "no surfaceless EGL display (0x%04x)", (unsigned)eglGetError());
        return -1;
    }
    if (!eglBindAPI(EGL_OPENGL_ES_API)) {
        snprintf(err, errsz, "no OpenGL ES API");
        return -1;
    }
    const EGLint cattr[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_SURFACE_TYPE, EGL_DONT_CARE, EGL_NONE};
    EGLConfig cfg;
    EGLint nc = 0;
    if (!eglChooseConfig(dpy, cattr, &cfg, 1, &nc) || nc < 1) {
        snprintf(err, errsz, "no GLES 3 config");
        return -1;
    }
    const EGLint attr[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0, EGL_NONE};
    EGLContext ctx = eglCreateContext(dpy, cfg, EGL_NO_CONTEXT, attr);
    if (ctx == EGL_NO_CONTEXT || !eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
        snprintf(err, errsz, "no GLES 3.0 context (0x%04x)", (unsigned)eglGetError());
        return -1;
    }
    *dpy_out = dpy;
    *ctx_out = ctx;
    return 0;
}

static void egl_ctx_end(EGLDisplay dpy, EGLContext ctx)
{
    eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(dpy, ctx);
    eglReleaseThread();
}

#endif
