/*
 * headless.c - an off-screen GLES 3.0 context plus renderer (headless.h).
 *
 * Backends, tried in this order by "auto":
 *  - "egl-device": EGL_EXT_platform_device. eglQueryDevicesEXT lists the
 *    devices; we take the first whose device extensions name
 *    EGL_EXT_device_drm (a real GPU) and are not EGL_MESA_device_software.
 *    "auto" tries it only when such a device exists.
 *  - "egl-surfaceless": eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA)
 *    (Mesa llvmpipe on a CPU-only machine). The default EGL display is never
 *    used: it wants an X server.
 *  - "osmesa": Mesa's OSMesa (libOSMesa, loaded with dlopen only when this
 *    backend is tried, so other commands do not pay for loading LLVM). It is
 *    desktop GL (3.3 core); `#version 300 es` shaders compile there through
 *    ARB_ES3_compatibility.
 * Every EGL context is GLES 3.0 (EGL_OPENGL_ES_API, EGL_CONTEXT_MAJOR_VERSION
 * 3), made current with no surface at all (EGL_KHR_surfaceless_context): the
 * renderer draws into its own framebuffer objects.
 *
 * Each srv_headless belongs to the thread that created it; the EGL display
 * is shared across threads and never terminated.
 */
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <dlfcn.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "headless.h"
#include "ur_camera.h"

#define ERRSZ 256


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

typedef struct osmesa_api {
    void *lib;
    OSMesaContext (*CreateContextAttribs)(const int *attribs, OSMesaContext share);
    unsigned char (*MakeCurrent)(OSMesaContext ctx, void *buffer, unsigned type, int width, int height);
    void (*DestroyContext)(OSMesaContext ctx);
    OSMESAproc (*GetProcAddress)(const char *name);
} osmesa_api;

enum { HL_EGL = 1, HL_OSMESA = 2 };

struct srv_headless {
    int kind;
    EGLDisplay dpy;
    EGLContext ctx;
    osmesa_api osm;
    OSMesaContext osm_ctx;
    uint8_t osm_buf[16];
    ur_renderer *renderer;
    /* last uploaded scene */
    const ug_scene *scene_ptr;
    uint64_t scene_digest;
    int have_scene;
    uint8_t *rgba;
    size_t rgba_cap;
};

/* The EGL display (one per platform, shared by every thread) is initialised
 * once and stays so for the life of the process: eglTerminate would pull it
 * from under other threads' contexts, and Mesa unloads its driver there. */

static int has_ext(const char *list, const char *name)
{
    if (!list) return 0;
    size_t n = strlen(name);
    for (const char *p = list; (p = strstr(p, name)) != NULL; p += n)
        if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == 0)) return 1;
    return 0;
}

static void *egl_getproc(const char *name)
{
    void *p;
    __eglMustCastToProperFunctionPointerType f = eglGetProcAddress(name);
    memcpy(&p, &f, sizeof p);
    return p;
}

static OSMESAproc (*osm_getproc_fn)(const char *);
static void *osm_getproc(const char *name)
{
    OSMESAproc f = osm_getproc_fn ? osm_getproc_fn(name) : NULL;
    void *p;
    memcpy(&p, &f, sizeof p);
    return p;
}

/* Find a hardware EGL device (EGL_EXT_device_drm, not the Mesa software
 * device). Returns EGL_NO_DEVICE_EXT when there is none. */
static EGLDeviceEXT find_device(char *why, size_t whysz)
{
    const char *cext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!has_ext(cext, "EGL_EXT_device_enumeration") && !has_ext(cext, "EGL_EXT_device_base")) {
        snprintf(why, whysz, "EGL_EXT_device_enumeration not supported");
        return EGL_NO_DEVICE_EXT;
    }
    if (!has_ext(cext, "EGL_EXT_platform_device")) {
        snprintf(why, whysz, "EGL_EXT_platform_device not supported");
        return EGL_NO_DEVICE_EXT;
    }
    PFNEGLQUERYDEVICESEXTPROC query_devices = (PFNEGLQUERYDEVICESEXTPROC)eglGetProcAddress("eglQueryDevicesEXT");
    PFNEGLQUERYDEVICESTRINGEXTPROC query_string =
        (PFNEGLQUERYDEVICESTRINGEXTPROC)eglGetProcAddress("eglQueryDeviceStringEXT");
    if (!query_devices || !query_string) {
        snprintf(why, whysz, "eglQueryDevicesEXT not available");
        return EGL_NO_DEVICE_EXT;
    }
    EGLDeviceEXT devs[16];
    EGLint n = 0;
    if (!query_devices(16, devs, &n) || n <= 0) {
        snprintf(why, whysz, "no EGL devices");
        return EGL_NO_DEVICE_EXT;
    }
    for (EGLint i = 0; i < n; i++) {
        const char *dext = query_string(devs[i], EGL_EXTENSIONS);
        if (has_ext(dext, "EGL_MESA_device_software")) continue;
        if (has_ext(dext, "EGL_EXT_device_drm") || has_ext(dext, "EGL_NV_device_cuda")) return devs[i];
    }
    snprintf(why, whysz, "%d EGL device(s), none of them a hardware (DRM) device", (int)n);
    return EGL_NO_DEVICE_EXT;
}

static int egl_start(srv_headless *h, EGLenum platform, void *native, const char *label, char *backend,
                     size_t backend_size, char *err)
{
    const char *cext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!has_ext(cext, "EGL_EXT_platform_base")) {
        snprintf(err, ERRSZ, "%s: EGL_EXT_platform_base not supported", label);
        return -1;
    }
    PFNEGLGETPLATFORMDISPLAYEXTPROC get_display =
        (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
    if (!get_display) {
        snprintf(err, ERRSZ, "%s: eglGetPlatformDisplayEXT not available", label);
        return -1;
    }
    EGLDisplay dpy = get_display(platform, native, NULL);
    if (dpy == EGL_NO_DISPLAY) {
        snprintf(err, ERRSZ, "%s: no display (EGL error 0x%04x)", label, (unsigned)eglGetError());
        return -1;
    }
    EGLint major = 0, minor = 0;
    if (!eglInitialize(dpy, &major, &minor)) {
        snprintf(err, ERRSZ, "%s: eglInitialize failed (EGL error 0x%04x)", label, (unsigned)eglGetError());
        return -1;
    }
    const char *dext = eglQueryString(dpy, EGL_EXTENSIONS);
    if (!has_ext(dext, "EGL_KHR_surfaceless_context")) {
        snprintf(err, ERRSZ, "%s: EGL_KHR_surfaceless_context not supported", label);
        return -1;
    }
    if (!eglBindAPI(EGL_OPENGL_ES_API)) {
        snprintf(err, ERRSZ, "%s: OpenGL ES API not available", label);
        return -1;
    }
    EGLConfig cfg = (EGLConfig)0; /* EGL_NO_CONFIG_KHR */
    if (!has_ext(dext, "EGL_KHR_no_config_context")) {
        const EGLint cattr[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_SURFACE_TYPE, EGL_DONT_CARE, EGL_NONE};
        EGLint nc = 0;
        if (!eglChooseConfig(dpy, cattr, &cfg, 1, &nc) || nc < 1) {
            snprintf(err, ERRSZ, "%s: no GLES 3 config", label);
                return -1;
        }
    }
    const EGLint attr[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0, EGL_NONE};
    EGLContext ctx = eglCreateContext(dpy, cfg, EGL_NO_CONTEXT, attr);
    if (ctx == EGL_NO_CONTEXT) {
        snprintf(err, ERRSZ, "%s: cannot create a GLES 3.0 context (EGL error 0x%04x)", label,
                 (unsigned)eglGetError());
        return -1;
    }
    if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
        snprintf(err, ERRSZ, "%s: eglMakeCurrent failed (EGL error 0x%04x)", label, (unsigned)eglGetError());
        eglDestroyContext(dpy, ctx);
        return -1;
    }
    h->kind = HL_EGL;
    h->dpy = dpy;
    h->ctx = ctx;
    const unsigned char *(*get_string)(unsigned) = NULL;
    void *gs = egl_getproc("glGetString");
    memcpy(&get_string, &gs, sizeof gs);
    const char *gl_renderer = get_string ? (const char *)get_string(0x1F01 /* GL_RENDERER */) : NULL;
    if (backend && backend_size)
        snprintf(backend, backend_size, "%s (%s)", label, gl_renderer ? gl_renderer : "unknown renderer");
    return 0;
}

static int osmesa_start(srv_headless *h, char *backend, size_t backend_size, char *err)
{
    static const char *const libs[] = {"libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"};
    void *lib = NULL;
    for (size_t i = 0; i < sizeof libs / sizeof libs[0] && !lib; i++) lib = dlopen(libs[i], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        snprintf(err, ERRSZ, "osmesa: libOSMesa not found (install libosmesa6)");
        return -1;
    }
    osmesa_api *o = &h->osm;
    o->lib = lib;
    void *p;
    p = dlsym(lib, "OSMesaCreateContextAttribs");
    memcpy(&o->CreateContextAttribs, &p, sizeof p);
    p = dlsym(lib, "OSMesaMakeCurrent");
    memcpy(&o->MakeCurrent, &p, sizeof p);
    p = dlsym(lib, "OSMesaDestroyContext");
    memcpy(&o->DestroyContext, &p, sizeof p);
    p = dlsym(lib, "OSMesaGetProcAddress");
    memcpy(&o->GetProcAddress, &p, sizeof p);
    if (!o->CreateContextAttribs || !o->MakeCurrent || !o->DestroyContext || !o->GetProcAddress) {
        snprintf(err, ERRSZ, "osmesa: libOSMesa lacks OSMesaCreateContextAttribs");
        dlclose(lib);
        o->lib = NULL;
        return -1;
    }
    const int attr[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_STENCIL_BITS, 0,
                        OSMESA_ACCUM_BITS, 0, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                        OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
    h->osm_ctx = o->CreateContextAttribs(attr, NULL);
    if (!h->osm_ctx) {
        snprintf(err, ERRSZ, "osmesa: cannot create a GL 3.3 core context");
        dlclose(lib);
        o->lib = NULL;
        return -1;
    }
    /* OSMesa needs a colour buffer to make current; we draw into FBOs */
    if (!o->MakeCurrent(h->osm_ctx, h->osm_buf, 0x1401 /* GL_UNSIGNED_BYTE */, 1, 1)) {
        snprintf(err, ERRSZ, "osmesa: OSMesaMakeCurrent failed");
        o->DestroyContext(h->osm_ctx);
        h->osm_ctx = NULL;
        dlclose(lib);
        o->lib = NULL;
        return -1;
    }
    osm_getproc_fn = o->GetProcAddress;
    h->kind = HL_OSMESA;
    const unsigned char *(*get_string)(unsigned) = NULL;
    void *gs = osm_getproc("glGetString");
    memcpy(&get_string, &gs, sizeof gs);
    const char *gl_renderer = get_string ? (const char *)get_string(0x1F01) : NULL;
    if (backend && backend_size)
        snprintf(backend, backend_size, "OSMesa (%s)", gl_renderer ? gl_renderer : "unknown renderer");
    return 0;
}

static void context_end(srv_headless *h)
{
    if (h->kind == HL_EGL) {
        eglMakeCurrent(h->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglDestroyContext(h->dpy, h->ctx);
        eglReleaseThread();
    } else if (h->kind == HL_OSMESA) {
        h->osm.MakeCurrent(NULL, NULL, 0, 0, 0);
        h->osm.DestroyContext(h->osm_ctx);
        /* libOSMesa stays loaded: other threads may use it, and unloading
         * LLVM is not safe while any context exists */
    }
    h->kind = 0;
}

srv_headless *srv_headless_create(const char *want, const ur_assets *assets, char *backend, size_t backend_size,
                                  char *err)
{
    return srv_headless_create_msaa(want, assets, 0, backend, backend_size, err);
}

srv_headless *srv_headless_create_msaa(const char *want, const ur_assets *assets, int msaa_samples, char *backend,
                                       size_t backend_size, char *err)
{
    if (backend && backend_size) backend[0] = 0;
    if (!want) want = "auto";
    int try_dev = 0, try_sl = 0, try_osm = 0, is_auto = !strcmp(want, "auto");
    if (is_auto) try_dev = try_sl = try_osm = 1;
    else if (!strcmp(want, "egl-device")) try_dev = 1;
    else if (!strcmp(want, "egl-surfaceless")) try_sl = 1;
    else if (!strcmp(want, "osmesa")) try_osm = 1;
    else if (!strcmp(want, "none")) {
        snprintf(err, ERRSZ, "headless rendering disabled (backend \"none\")");
        return NULL;
    } else {
        snprintf(err, ERRSZ, "unknown render backend \"%s\" (auto, egl-device, egl-surfaceless, osmesa, none)", want);
        return NULL;
    }
    if (!assets) {
        snprintf(err, ERRSZ, "headless: no assets");
        return NULL;
    }
    srv_headless *h = calloc(1, sizeof *h);
    if (!h) {
        snprintf(err, ERRSZ, "headless: out of memory");
        return NULL;
    }
    char why[3][ERRSZ] = {"", "", ""};
    int ok = 0;
    if (try_dev) {
        EGLDeviceEXT dev = find_device(why[0], sizeof why[0]);
        if (dev != EGL_NO_DEVICE_EXT)
            ok = !egl_start(h, EGL_PLATFORM_DEVICE_EXT, dev, "EGL device", backend, backend_size, why[0]);
    }
    if (!ok && try_sl) {
        const char *cext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
        if (!has_ext(cext, "EGL_MESA_platform_surfaceless"))
            snprintf(why[1], ERRSZ, "EGL surfaceless: EGL_MESA_platform_surfaceless not supported");
        else
            ok = !egl_start(h, EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, "EGL surfaceless", backend,
                            backend_size, why[1]);
    }
    if (!ok && try_osm) ok = !osmesa_start(h, backend, backend_size, why[2]);
    if (!ok) {
        if (is_auto)
            snprintf(err, ERRSZ, "no headless GL backend: device: %.60s; surfaceless: %.60s; osmesa: %.60s", why[0],
                     why[1], why[2]);
        else
            snprintf(err, ERRSZ, "%s", why[0][0] ? why[0] : why[1][0] ? why[1] : why[2]);
        free(h);
        return NULL;
    }
    ur_desc d = {.getproc = h->kind == HL_EGL ? egl_getproc : osm_getproc, .assets = assets,
                 .msaa_samples = msaa_samples};
    char rerr[ERRSZ];
    h->renderer = ur_renderer_create(&d, rerr);
    if (!h->renderer) {
        snprintf(err, ERRSZ, "%s", rerr);
        context_end(h);
        free(h);
        return NULL;
    }
    return h;
}

void srv_headless_destroy(srv_headless *h)
{
    if (!h) return;
    ur_renderer_destroy(h->renderer);
    context_end(h);
    free(h->rgba);
    free(h);
}

/* Digest of everything the renderer uploads from a scene (64-bit, word-wise
 * multiply-xorshift): a scene freed and another allocated at the same
 * address is still told apart. */
static uint64_t mix_words(uint64_t h, const void *p, size_t bytes)
{
    const uint8_t *b = p;
    size_t n = bytes / 4;
    for (size_t i = 0; i < n; i++) {
        uint32_t w;
        memcpy(&w, b + i * 4, 4);
        h = (h ^ w) * 0x100000001b3ull;
        h ^= h >> 29;
    }
    for (size_t i = n * 4; i < bytes; i++) h = (h ^ b[i]) * 0x100000001b3ull;
    return h;
}

static uint64_t scene_digest(const ug_scene *s)
{
    uint64_t h = 0xcbf29ce484222325ull;
    int dims[2] = {s->width, s->height};
    h = mix_words(h, &s->seed, sizeof s->seed);
    h = mix_words(h, dims, sizeof dims);
    h = mix_words(h, s->extent, sizeof s->extent);
    size_t n = (size_t)s->width * (size_t)s->height * sizeof(float);
    if (s->height_map) h = mix_words(h, s->height_map, n);
    if (s->variant_map) h = mix_words(h, s->variant_map, n);
    if (s->leaf_layer_map) h = mix_words(h, s->leaf_layer_map, n);
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        h = mix_words(h, &s->foliage[k].count, sizeof(int));
        if (s->foliage[k].matrices && s->foliage[k].count > 0)
            h = mix_words(h, s->foliage[k].matrices, (size_t)s->foliage[k].count * 64);
    }
    return h;
}

int srv_headless_render_png(srv_headless *h, const ug_scene *scene, const ur_camera *cam, int width, int height,
                            int ao, uint8_t **png, size_t *png_len, char *err)
{
    *png = NULL;
    *png_len = 0;
    if (!h || !scene || !cam) {
        snprintf(err, ERRSZ, "headless: no context, scene or camera");
        return -1;
    }
    if (width < 1 || height < 1 || width > 4096 || height > 4096) {
        snprintf(err, ERRSZ, "headless: size %dx%d outside 1..4096", width, height);
        return -1;
    }
    uint64_t dg = scene_digest(scene);
    if (!h->have_scene || h->scene_ptr != scene || h->scene_digest != dg) {
        ur_scene_data d;
        ur_scene_data_from_ug(&d, scene);
        h->have_scene = 0;
        if (ur_renderer_set_scene(h->renderer, &d, err)) return -1;
        h->scene_ptr = scene;
        h->scene_digest = dg;
        h->have_scene = 1;
    }
    size_t need = (size_t)width * (size_t)height * 4;
    if (need > h->rgba_cap) {
        uint8_t *p = realloc(h->rgba, need);
        if (!p) {
            snprintf(err, ERRSZ, "headless: out of memory for %dx%d", width, height);
            return -1;
        }
        h->rgba = p;
        h->rgba_cap = need;
    }
    ur_renderer_set_ao(h->renderer, ao);
    if (ur_renderer_draw_rgba(h->renderer, cam, width, height, h->rgba, err)) return -1;
    return srv_headless_encode_png(h->rgba, width, height, png, png_len, err);
}

/* ------------------------------------------------------------ PNG */

/* RGB, rows filtered "Up", zlib level 1 with the Huffman-only strategy, in
 * SRV_PNG_BANDS bands compressed at once (ug_png_encode_rgb_up_bands, framed
 * by libpng; docs/rendering.md). The band count is fixed, so the bytes are
 * the same on every machine whatever its core count. */
#define SRV_PNG_BANDS 2
int srv_headless_encode_png(const uint8_t *rgba, int width, int height, uint8_t **png, size_t *png_len, char *err)
{
    *png = NULL;
    *png_len = 0;
    if (!rgba || width < 1 || height < 1 || width > 4096 || height > 4096) {
        snprintf(err, ERRSZ, "png: bad image");
        return -1;
    }
    return ug_png_encode_rgb_up_bands(rgba, width, height, width * 4, 1, Z_HUFFMAN_ONLY, SRV_PNG_BANDS, png, png_len,
                                      err)
               ? -1
               : 0;
}

int srv_headless_camera(ur_camera *cam, float t, const float *eye, const float *target, float fov_deg, char *err)
{
    if (!cam) {
        snprintf(err, ERRSZ, "camera: no output");
        return -1;
    }
    if (!(t == t) || t > 1e6f || t < -1e6f) {
        snprintf(err, ERRSZ, "t must be a finite number of seconds in [-1e6, 1e6]");
        return -1;
    }
    ur_camera_reference(cam, t);
    if (eye) cam->fit &= ~UR_FIT_EYE;         /* explicit: drawn as given */
    if (target) cam->fit &= ~UR_FIT_TARGET;
    for (int i = 0; i < 3; i++) {
        if (eye) {
            if (!(eye[i] >= -1e5f && eye[i] <= 1e5f)) {
                snprintf(err, ERRSZ, "eye must be three finite numbers within 1e5 m");
                return -1;
            }
            cam->eye[i] = eye[i];
        }
        if (target) {
            if (!(target[i] >= -1e5f && target[i] <= 1e5f)) {
                snprintf(err, ERRSZ, "target must be three finite numbers within 1e5 m");
                return -1;
            }
            cam->target[i] = target[i];
        }
    }
    if (fov_deg != 0.0f) {
        if (!(fov_deg > 0.0f && fov_deg < 180.0f)) {
            snprintf(err, ERRSZ, "fov must be in (0, 180) degrees");
            return -1;
        }
        cam->fov_y_deg = fov_deg;
    }
    float f[3] = {cam->target[0] - cam->eye[0], cam->target[1] - cam->eye[1], cam->target[2] - cam->eye[2]};
    if (!(f[0] * f[0] + f[1] * f[1] + f[2] * f[2] > 1e-12f)) {
        snprintf(err, ERRSZ, "eye (%g,%g,%g) and target (%g,%g,%g) must differ", (double)cam->eye[0],
                 (double)cam->eye[1], (double)cam->eye[2], (double)cam->target[0], (double)cam->target[1],
                 (double)cam->target[2]);
        return -1;
    }
    if (!ur_camera_valid(cam)) {
        snprintf(err, ERRSZ,
                 "the view from eye (%g,%g,%g) to target (%g,%g,%g) is vertical (parallel to up +z): "
                 "move eye or target sideways",
                 (double)cam->eye[0], (double)cam->eye[1], (double)cam->eye[2], (double)cam->target[0],
                 (double)cam->target[1], (double)cam->target[2]);
        return -1;
    }
    return 0;
}
