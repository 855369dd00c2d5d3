/* osmesa.c - the "osmesa" backend (context.h): Mesa's OSMesa, loaded with
 * dlopen only when this backend is tried (so other commands do not pay for
 * loading LLVM). It is desktop GL (3.3 core); `#version 300 es` shaders
 * compile there through ARB_ES3_compatibility. libOSMesa stays loaded once
 * opened: other threads may use it, and unloading LLVM is not safe while
 * any context exists. */
#include <dlfcn.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "context.h"
#include "ug.h"

/* OSMesa types and constants (GL/osmesa.h), declared here so the program
 * needs no OSMesa at link time. */
typedef struct osmesa_context *OSMesaContext;
typedef void (*OSMESAproc)(void);
#define OSMESA_RGBA 0x1908
#define OSMESA_FORMAT 0x22
#define OSMESA_DEPTH_BITS 0x30
#define OSMESA_STENCIL_BITS 0x31
#define OSMESA_ACCUM_BITS 0x32
#define OSMESA_PROFILE 0x33
#define OSMESA_CORE_PROFILE 0x34
#define OSMESA_CONTEXT_MAJOR_VERSION 0x36
#define OSMESA_CONTEXT_MINOR_VERSION 0x37

typedef struct osmesa_impl {
    OSMesaContext ctx;
    unsigned char (*MakeCurrent)(OSMesaContext ctx, void *buffer, unsigned type, int width, int height);
    void (*DestroyContext)(OSMesaContext ctx);
    uint8_t buf[16];   /* OSMesa needs a colour buffer to make current; we draw into FBOs */
} osmesa_impl;

/* OSMesaGetProcAddress of the loaded library: getproc takes no user pointer,
 * and the library is one per process anyway. */
static OSMESAproc (*osm_getproc_fn)(const char *);

static void *osm_getproc(const char *name)
{
    OSMESAproc f = osm_getproc_fn ? osm_getproc_fn(name) : NULL;
    void *p;
    memcpy(&p, &f, sizeof p);
    return p;
}

static void osm_end(void *impl)
{
    osmesa_impl *o = impl;
    o->MakeCurrent(NULL, NULL, 0, 0, 0);
    o->DestroyContext(o->ctx);
    free(o);
}

static void *sym(void *lib, const char *name)
{
    return dlsym(lib, name);
}

int plat_osmesa_start(plat_gl *gl, char *label, size_t label_size, char *err)
{
    static const char *const libs[] = {"libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"};
    void *lib = NULL;
    for (size_t i = 0; i < sizeof libs / sizeof libs[0] && !lib; i++)
        lib = dlopen(libs[i], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        ug_errf(err, "osmesa: libOSMesa not found (install libosmesa6)");
        return -1;
    }
    osmesa_impl *o = calloc(1, sizeof *o);
    if (!o) {
        ug_errf(err, "osmesa: out of memory");
        dlclose(lib);
        return -1;
    }
    OSMesaContext (*create)(const int *attribs, OSMesaContext share) = NULL;
    OSMESAproc (*getproc)(const char *) = NULL;
    void *p;
    p = sym(lib, "OSMesaCreateContextAttribs");
    memcpy(&create, &p, sizeof p);
    p = sym(lib, "OSMesaMakeCurrent");
    memcpy(&o->MakeCurrent, &p, sizeof p);
    p = sym(lib, "OSMesaDestroyContext");
    memcpy(&o->DestroyContext, &p, sizeof p);
    p = sym(lib, "OSMesaGetProcAddress");
    memcpy(&getproc, &p, sizeof p);
    if (!create || !o->MakeCurrent || !o->DestroyContext || !getproc) {
        ug_errf(err, "osmesa: libOSMesa lacks OSMesaCreateContextAttribs");
        goto fail;
    }
    const int attr[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_STENCIL_BITS, 0,
                        OSMESA_ACCUM_BITS, 0, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                        OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
    o->ctx = create(attr, NULL);
    if (!o->ctx) {
        ug_errf(err, "osmesa: cannot create a GL 3.3 core context");
        goto fail;
    }
    if (!o->MakeCurrent(o->ctx, o->buf, 0x1401 /* GL_UNSIGNED_BYTE */, 1, 1)) {
        ug_errf(err, "osmesa: OSMesaMakeCurrent failed");
        o->DestroyContext(o->ctx);
        goto fail;
    }
    osm_getproc_fn = getproc;
    gl->impl = o;
    gl->getproc = osm_getproc;
    gl->end = osm_end;
    const unsigned char *(*get_string)(unsigned) = NULL;
    void *gs = osm_getproc("glGetString");
    memcpy(&get_string, &gs, sizeof gs);
    const char *gl_renderer = get_string ? (const char *)get_string(0x1F01) : NULL;
    if (label && label_size)
        snprintf(label, label_size, "OSMesa (%s)", gl_renderer ? gl_renderer : "unknown renderer");
    return 0;
fail:
    free(o);
    dlclose(lib);
    return -1;
}
