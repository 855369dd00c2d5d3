/* ur_gl.c - load the GL function table through the caller's getproc. */
#include <stdio.h>
#include <string.h>

#include "ur_gl.h"

int ur_gl_load(ur_gl *gl, ur_getproc_fn getproc, char *err)
{
    memset(gl, 0, sizeof *gl);
    if (!getproc) {
        ug_errf(err, "renderer: no getproc function");
        return -1;
    }
#define UR_GL_LOAD(type, name)                                                      \
    {                                                                               \
        void *p = getproc("gl" #name);                                              \
        if (!p) {                                                                   \
            ug_errf(err, "renderer: GL entry point gl%s not found", #name);         \
            return -1;                                                              \
        }                                                                           \
        memcpy(&gl->name, &p, sizeof p);                                            \
    }
    UR_GL_FUNCS(UR_GL_LOAD)
#undef UR_GL_LOAD
    return 0;
}
