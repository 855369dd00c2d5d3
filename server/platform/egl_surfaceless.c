/* egl_surfaceless.c - the "egl-surfaceless" backend (context.h):
 * eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA), Mesa's llvmpipe
 * on a CPU-only machine. The default EGL display is never used: it wants an
 * X server. */
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include "context.h"
#include "ug.h"

int plat_egl_surfaceless_start(plat_gl *gl, char *label, size_t label_size, char *err)
{
    const char *cext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!plat_egl_has_ext(cext, "EGL_MESA_platform_surfaceless")) {
        ug_errf(err, "EGL surfaceless: EGL_MESA_platform_surfaceless not supported");
        return -1;
    }
    return plat_egl_start(gl, EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, "EGL surfaceless",
                          label, label_size, err);
}
