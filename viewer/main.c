/*
 * understory-viewer: shows Understory scenes in a GLFW window with an OpenGL
 * ES 3.0 context, drawn by the shared renderer (render/ur.h) from the same
 * data the server serves. See `understory-viewer --help` and docs/viewer.md.
 */
#define _GNU_SOURCE  /* dl_iterate_phdr, RTLD_NOLOAD, RTLD_NODELETE */
#define GL_GLES_PROTOTYPES 0
#include <GLES3/gl3.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <dlfcn.h>
#include <errno.h>
#include <link.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "uc_constants.h"   /* the sky (assets/constants.json) */
#include "ug.h"
#include "ur.h"
#include "ur_assets.h"
#include "vw_camera.h"
#include "vw_http.h"
#include "vw_loader.h"
#include "vw_options.h"
#include "vw_scene.h"
#include "vw_world_main.h"

#define RETRY_SECONDS 3.0            /* interactive retry period after a failure */

/* GLFW reports errors through a callback without a user pointer: keep the
 * last one here so the messages can say why a window did not open. */
static char glfw_last_error[512];

/* SIGINT / SIGTERM: leave the loop cleanly (the loader's transfer is
 * cancelled, the window closed). */
static volatile sig_atomic_t quit_signal;
static void on_quit_signal(int sig) { quit_signal = sig; }

static void on_glfw_error(int code, const char *desc)
{
    snprintf(glfw_last_error, sizeof glfw_last_error, "GLFW error 0x%x: %s", code,
             desc ? desc : "?");
}

typedef struct vw_app {
    vw_options opt;
    vw_http_desc http;
    GLFWwindow *win;
    char context_api[64];
    /* local inputs (--local) */
    ug_image map_img;
    int have_map_img;
    ug_recipe recipe;
    int have_recipe;
    /* rendering */
    ur_assets *assets;
    ur_renderer *renderer;
    vw_scene *scene;
    uint32_t seed;           /* wanted */
    int need_load;           /* 1: load `seed` before the next frame */
    int need_assets;         /* 1: (re)load the assets and the renderer with it */
    int loading;             /* a request is with the loader */
    vw_loader *loader;
    char error[UG_ERR_SIZE]; /* last load failure, "" when fine */
    double retry_at;
    /* camera */
    vw_camera cam;
    int bob;
    int ao;                  /* ambient occlusion (O key, --no-ao) */
    double t;                /* bob time */
    int dragging;
    double drag_x, drag_y;
    /* frame rate */
    int frames, total_frames;
    double fps_since, fps;
    int fb_w, fb_h;
    int shot_n;
    const char *keys_next;   /* --keys: what is left to press */
    char title[512];         /* as last set */
    int script_error;        /* --keys named an unknown key */
    /* GL entry points through glfwGetProcAddress (the viewer links no GL
     * library); types and constants from the header render/ur_gl.h uses */
    PFNGLCLEARCOLORPROC glClearColor_;
    PFNGLCLEARPROC glClear_;
    PFNGLVIEWPORTPROC glViewport_;
    PFNGLBINDFRAMEBUFFERPROC glBindFramebuffer_;
    PFNGLPIXELSTOREIPROC glPixelStorei_;
    PFNGLREADPIXELSPROC glReadPixels_;
} vw_app;

/* Sanitizer builds: Mesa unloads its driver (and LLVM) when the display
 * closes, before LeakSanitizer reports the few strings the driver never
 * frees, so the report cannot name them. Pin every library loaded once the
 * context exists (RTLD_NOLOAD | RTLD_NODELETE: nothing new is loaded): that
 * memory then stays reachable from the driver and is not reported, while
 * leaks of the viewer's own allocations still are. */
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define VW_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define VW_ASAN 1
#endif
#ifdef VW_ASAN
static int pin_one(struct dl_phdr_info *info, size_t size, void *user)
{
    (void)size;
    (void)user;
    if (info->dlpi_name && info->dlpi_name[0])
        (void)dlopen(info->dlpi_name, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
    return 0;
}
static void pin_gl_libraries(void) { dl_iterate_phdr(pin_one, NULL); }
#else
static void pin_gl_libraries(void) {}
#endif

static void *getproc(const char *name) { return (void *)glfwGetProcAddress(name); }

/* ------------------------------------------------------ scene loading */

static void drop_renderer(vw_app *app)
{
    ur_renderer_destroy(app->renderer);
    app->renderer = NULL;
    ur_assets_destroy(app->assets);
    app->assets = NULL;
}

/* Takes ownership of `assets`; the renderer needs the GL context current. */
static int make_renderer(vw_app *app, ur_assets *assets, char *err)
{
    drop_renderer(app);
    app->assets = assets;
    char e[UG_ERR_SIZE] = "";
    ur_desc rd = {.getproc = getproc, .assets = app->assets, .msaa_samples = app->opt.msaa};
    app->renderer = ur_renderer_create(&rd, e);
    if (app->renderer)
        ur_renderer_set_ao(app->renderer, app->ao);
    if (!app->renderer) {
        ug_errf(err, "renderer: %s", e[0] ? e : "could not be created");
        drop_renderer(app);
        return -1;
    }
    return 0;
}

/* Ask the loader for the wanted seed (with the assets when there is no
 * renderer yet or R asked for them). */
static void request_load(vw_app *app)
{
    vw_loader_request(app->loader, app->seed, app->need_assets || !app->renderer);
    app->need_assets = 0;
    app->loading = 1;
}

/* A finished load on the context thread: renderer from new assets, upload
 * the scene. Takes ownership of what `r` holds. */
static int apply_result(vw_app *app, vw_load_result *r, char *err)
{
    if (r->err[0] || !r->scene) {
        ug_errf(err, "%s", r->err[0] ? r->err : "no scene");
        vw_scene_destroy(r->scene);
        ur_assets_destroy(r->assets);
        ur_assetset_release(r->pack);
        return -1;
    }
    if (r->assets && make_renderer(app, r->assets, err)) {
        vw_scene_destroy(r->scene);
        ur_assetset_release(r->pack);
        return -1;
    }
    if (!app->renderer) {
        ug_errf(err, "no renderer (the assets were not loaded)");
        vw_scene_destroy(r->scene);
        ur_assetset_release(r->pack);
        return -1;
    }
    if (r->pack) {   /* --assets: uploaded once, drawn until the renderer is made again */
        char pe[UG_ERR_SIZE] = "";
        int bad = ur_renderer_use_assets(app->renderer, r->pack, pe);
        ur_assetset_release(r->pack);
        r->pack = NULL;
        if (bad) {
            ug_errf(err, "renderer: asset pack: %s", pe);
            vw_scene_destroy(r->scene);
            return -1;
        }
    }
    ur_scene_data d;
    vw_scene_data(r->scene, &d);
    char e[UG_ERR_SIZE] = "";
    if (ur_renderer_set_scene(app->renderer, &d, e)) {
        ug_errf(err, "renderer: set_scene: %s", e);
        vw_scene_destroy(r->scene);
        return -1;
    }
    vw_scene_destroy(app->scene);
    app->scene = r->scene;
    return 0;
}

static int load_local_inputs(vw_app *app)
{
    char err[UG_ERR_SIZE];
    if (app->opt.map && strcmp(app->opt.map, "default")) {
        if (ug_png_load(app->opt.map, &app->map_img, err) != UG_OK) {
            fprintf(stderr, "understory-viewer: --map %s: %s\n", app->opt.map, err);
            return -1;
        }
        app->have_map_img = 1;
    }
    if (app->opt.recipe && strcmp(app->opt.recipe, "default")) {
        FILE *f = fopen(app->opt.recipe, "rb");
        if (!f) {
            fprintf(stderr, "understory-viewer: --recipe %s: %s\n", app->opt.recipe,
                    strerror(errno));
            return -1;
        }
        char *buf = malloc(UG_RECIPE_MAX_BYTES + 1);
        size_t n = buf ? fread(buf, 1, UG_RECIPE_MAX_BYTES + 1, f) : 0;
        fclose(f);
        if (!buf || n > UG_RECIPE_MAX_BYTES) {
            fprintf(stderr, "understory-viewer: --recipe %s: %s\n", app->opt.recipe,
                    buf ? "larger than the recipe limit" : "out of memory");
            free(buf);
            return -1;
        }
        ug_status st = ug_recipe_parse(buf, n, &app->recipe, err);
        free(buf);
        if (st != UG_OK) {
            fprintf(stderr, "understory-viewer: --recipe %s: %s\n", app->opt.recipe, err);
            return -1;
        }
        app->have_recipe = 1;
    }
    return 0;
}

/* ----------------------------------------------------------- drawing */

static void current_camera(const vw_app *app, ur_camera *c)
{
    vw_camera_get(&app->cam, (float)app->t, c);
    if (app->cam.flying)
        return;
    /* explicit eye / target: drawn as given (their ground-rule bit cleared) */
    if (app->opt.have_eye) {
        memcpy(c->eye, app->opt.eye, sizeof c->eye);
        c->fit &= ~UR_FIT_EYE;
    }
    if (app->opt.have_target) {
        memcpy(c->target, app->opt.target, sizeof c->target);
        c->fit &= ~UR_FIT_TARGET;
    }
    if (app->opt.have_fov)
        c->fov_y_deg = app->opt.fov;
}

/* The camera as drawn: current_camera with the renderer's ground rule. */
static void drawn_camera(const vw_app *app, ur_camera *c)
{
    current_camera(app, c);
    ur_renderer_camera(app->renderer, c, c);
}

static void draw_frame(vw_app *app)
{
    app->glBindFramebuffer_(GL_FRAMEBUFFER, 0);
    app->glViewport_(0, 0, app->fb_w, app->fb_h);
    if (app->renderer && app->scene && app->fb_w > 0 && app->fb_h > 0) {
        ur_camera c;
        current_camera(app, &c);
        char err[UG_ERR_SIZE] = "";
        if (ur_renderer_draw(app->renderer, &c, app->fb_w, app->fb_h, 0, err) == 0)
            return;
        if (strcmp(err, app->error))
            fprintf(stderr, "understory-viewer: draw: %s\n", err);
        snprintf(app->error, sizeof app->error, "draw: %s", err);
    }
    /* nothing to draw (yet): the sky colour */
    app->glClearColor_(UC_SKY_R8 / 255.0f, UC_SKY_G8 / 255.0f, UC_SKY_B8 / 255.0f, 1.0f);
    app->glClear_(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
}

static int write_file_atomic(const char *path, const uint8_t *data, size_t len, char *err)
{
    char tmp[4096];
    int n = snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid());
    if (n < 0 || (size_t)n >= sizeof tmp) {
        ug_errf(err, "%s: path too long", path);
        return -1;
    }
    FILE *f = fopen(tmp, "wb");
    if (!f) {
        ug_errf(err, "%s: %s", tmp, strerror(errno));
        return -1;
    }
    int ok = fwrite(data, 1, len, f) == len;
    ok = (fflush(f) == 0) && ok;
    ok = (fsync(fileno(f)) == 0) && ok;
    ok = (fclose(f) == 0) && ok;
    if (!ok || rename(tmp, path)) {
        ug_errf(err, "%s: %s", path, strerror(errno));
        remove(tmp);
        return -1;
    }
    return 0;
}

/* Render off-screen through the same path as the server's render.png
 * (ur_renderer_draw_rgba) and write a PNG. */
static int save_screenshot(vw_app *app, const char *path, int w, int h, char *err)
{
    if (!app->renderer || !app->scene) {
        ug_errf(err, "no scene loaded");
        return -1;
    }
    uint8_t *rgba = malloc((size_t)w * (size_t)h * 4u);
    if (!rgba) {
        ug_errf(err, "out of memory for a %dx%d screenshot", w, h);
        return -1;
    }
    ur_camera c;
    current_camera(app, &c);
    char e[UG_ERR_SIZE] = "";
    if (app->opt.window_readback) {
        /* What the window shows: ur_renderer_draw into the default
         * framebuffer, read back before the swap (rows bottom-up in GL). */
        if (w != app->fb_w || h != app->fb_h) {
            ug_errf(err, "the window is %dx%d, not %dx%d", app->fb_w, app->fb_h, w,
                    h);
            free(rgba);
            return -1;
        }
        app->error[0] = 0;
        draw_frame(app);
        if (app->error[0]) {
            ug_errf(err, "render: %s", app->error);
            free(rgba);
            return -1;
        }
        app->glPixelStorei_(GL_PACK_ALIGNMENT, 1);
        app->glReadPixels_(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
        ur_flip_rows_rgba(rgba, w, h);
    } else if (ur_renderer_draw_rgba(app->renderer, &c, w, h, rgba, e)) {
        ug_errf(err, "render: %s", e);
        free(rgba);
        return -1;
    }
    uint8_t *png;
    size_t png_len;
    ug_status st = ug_png_encode_rgba8(rgba, w, h, w * 4, 6, -1, &png, &png_len, e);
    free(rgba);
    if (st != UG_OK) {
        ug_errf(err, "PNG encoding: %s", e);
        return -1;
    }
    int rc = write_file_atomic(path, png, png_len, err);
    free(png);
    return rc;
}

static void update_title(vw_app *app)
{
    char title[512];
    const vw_scene *s = app->scene;
    const char *src = app->opt.local ? "local" : app->opt.server;
    if (app->error[0]) {
        snprintf(title, sizeof title, "Understory - seed %u - %s - ERROR: %s", (unsigned)app->seed,
                 src, app->error);
    } else if (!s) {
        snprintf(title, sizeof title, "Understory - seed %u - loading from %s",
                 (unsigned)app->seed, src);
    } else {
        snprintf(title, sizeof title,
                 "Understory - seed %u - map %.12s - recipe %.12s - sapling %d bush %d shrub %d "
                 "tree %d (%d) - %.1f fps%s%s%s%s",
                 (unsigned)s->seed, s->map, s->recipe, s->count[UG_SAPLING], s->count[UG_BUSH],
                 s->count[UG_SHRUB], s->count[UG_TREE], vw_scene_instances(s), app->fps,
                 app->bob ? "" : " - bob off", app->ao ? "" : " - ao off", app->cam.flying ? " - fly" : "",
                 app->loading ? " - loading..." : "");
    }
    glfwSetWindowTitle(app->win, title);
    snprintf(app->title, sizeof app->title, "%s", title);
}

/* --------------------------------------------------------------- input */

static void on_key(GLFWwindow *w, int key, int scancode, int action, int mods)
{
    (void)scancode;
    (void)mods;
    vw_app *app = glfwGetWindowUserPointer(w);
    if (action != GLFW_PRESS && !(action == GLFW_REPEAT && (key == GLFW_KEY_LEFT ||
                                                             key == GLFW_KEY_RIGHT)))
        return;
    char err[UG_ERR_SIZE];
    switch (key) {
    case GLFW_KEY_ESCAPE:
        glfwSetWindowShouldClose(w, GLFW_TRUE);
        break;
    case GLFW_KEY_LEFT:
        app->seed--;  /* unsigned: wraps like the seed space */
        app->need_load = 1;
        break;
    case GLFW_KEY_RIGHT:
        app->seed++;
        app->need_load = 1;
        break;
    case GLFW_KEY_B:
        app->bob = !app->bob;
        break;
    case GLFW_KEY_O:
        app->ao = !app->ao;
        ur_renderer_set_ao(app->renderer, app->ao);
        break;
    case GLFW_KEY_C:
        vw_camera_reset(&app->cam);
        break;
    case GLFW_KEY_R:
        app->need_load = 1;
        app->need_assets = 1;
        break;
    case GLFW_KEY_P: {
        char path[64];
        for (;;) {
            snprintf(path, sizeof path, "understory-%u-%03d.png", (unsigned)app->seed,
                     ++app->shot_n);
            if (access(path, F_OK) != 0 || app->shot_n >= 999)
                break;
        }
        if (save_screenshot(app, path, app->fb_w, app->fb_h, err))
            fprintf(stderr, "understory-viewer: screenshot: %s\n", err);
        else
            fprintf(stderr, "understory-viewer: wrote %s (%dx%d)\n", path, app->fb_w, app->fb_h);
        break;
    }
    default:
        break;
    }
    update_title(app);
}

static void on_mouse_button(GLFWwindow *w, int button, int action, int mods)
{
    (void)mods;
    vw_app *app = glfwGetWindowUserPointer(w);
    if (button != GLFW_MOUSE_BUTTON_LEFT)
        return;
    app->dragging = action == GLFW_PRESS;
    glfwGetCursorPos(w, &app->drag_x, &app->drag_y);
}

static void on_framebuffer_size(GLFWwindow *w, int width, int height)
{
    vw_app *app = glfwGetWindowUserPointer(w);
    app->fb_w = width;
    app->fb_h = height;
}

static void poll_camera(vw_app *app, float dt)
{
    GLFWwindow *w = app->win;
    vw_camera_input in = {0};
#define DOWN(k) (glfwGetKey(w, k) == GLFW_PRESS)
    in.forward = (float)(DOWN(GLFW_KEY_W) - DOWN(GLFW_KEY_S));
    in.right = (float)(DOWN(GLFW_KEY_D) - DOWN(GLFW_KEY_A));
    in.up = (float)((DOWN(GLFW_KEY_E) || DOWN(GLFW_KEY_SPACE)) -
                    (DOWN(GLFW_KEY_Q) || DOWN(GLFW_KEY_LEFT_CONTROL) ||
                     DOWN(GLFW_KEY_RIGHT_CONTROL)));
    in.fast = DOWN(GLFW_KEY_LEFT_SHIFT) || DOWN(GLFW_KEY_RIGHT_SHIFT) ? 4.0f : 1.0f;
#undef DOWN
    if (app->dragging) {
        double x, y;
        glfwGetCursorPos(w, &x, &y);
        in.look_dx = (float)(x - app->drag_x);
        in.look_dy = (float)(y - app->drag_y);
        app->drag_x = x;
        app->drag_y = y;
    }
    ur_camera now;
    drawn_camera(app, &now);
    vw_camera_update(&app->cam, &in, dt, &now);
}

/* -------------------------------------------------------------- window */

static GLFWwindow *open_window(vw_app *app, int visible, char *err)
{
    if (!glfwInit()) {
        ug_errf(err, "cannot open a window: %s%s",
                glfw_last_error[0] ? glfw_last_error : "glfwInit failed",
                getenv("DISPLAY") ? "" : " (no DISPLAY: run under X11 or xvfb-run)");
        return NULL;
    }
    static const struct { int api; const char *name; } apis[] = {
        {GLFW_NATIVE_CONTEXT_API, "native (GLX)"},
        {GLFW_EGL_CONTEXT_API, "EGL"},
    };
    char why[2][300] = {"not tried", "not tried"};
    for (int i = 0; i < 2; i++) {
        if ((i == 0 && !strcmp(app->opt.context, "egl")) ||
            (i == 1 && !strcmp(app->opt.context, "native")))
            continue;
        glfwDefaultWindowHints();
        glfwWindowHint(GLFW_CLIENT_API, GLFW_OPENGL_ES_API);
        glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
        glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 0);
        glfwWindowHint(GLFW_CONTEXT_CREATION_API, apis[i].api);
        glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
        glfwWindowHint(GLFW_DEPTH_BITS, 24);
        glfw_last_error[0] = 0;
        GLFWwindow *w = glfwCreateWindow(app->opt.width, app->opt.height, "Understory", NULL, NULL);
        if (w) {
            snprintf(app->context_api, sizeof app->context_api, "%s", apis[i].name);
            return w;
        }
        snprintf(why[i], sizeof why[i], "%s", glfw_last_error[0] ? glfw_last_error : "unknown");
    }
    ug_errf(err,
            "cannot create an OpenGL ES 3.0 context: native: %.100s; EGL: %.100s", why[0],
            why[1]);
    glfwTerminate();
    return NULL;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec / 1e9;
}

static void sleep_s(double s)
{
    if (s <= 0.0)
        return;
    struct timespec ts = {(time_t)s, (long)((s - floor(s)) * 1e9)};
    while (nanosleep(&ts, &ts) && errno == EINTR) {
    }
}

static int run_screenshot(vw_app *app)
{
    char err[UG_ERR_SIZE];
    for (int attempt = 0;; attempt++) {
        vw_load_result r;
        request_load(app);
        vw_loader_wait(app->loader, &r);
        app->loading = 0;
        if (apply_result(app, &r, err) == 0)
            break;
        if (attempt >= app->opt.retries) {
            fprintf(stderr, "understory-viewer: %s\n", err);
            fprintf(stderr, "understory-viewer: giving up after %d attempt%s\n", attempt + 1,
                    attempt ? "s" : "");
            return 1;
        }
        fprintf(stderr, "understory-viewer: %s (retrying in %.1f s, %d of %d)\n", err,
                app->opt.retry_delay, attempt + 1, app->opt.retries);
        sleep_s(app->opt.retry_delay);
    }
    /* --frames N: draw N-1 frames into the window first (warm-up, driver
     * state); the picture itself comes from the off-screen readback. */
    for (int i = 1; i < app->opt.frames; i++) {
        draw_frame(app);
        glfwSwapBuffers(app->win);
        glfwPollEvents();
    }
    if (save_screenshot(app, app->opt.screenshot, app->opt.width, app->opt.height, err)) {
        fprintf(stderr, "understory-viewer: screenshot %s: %s\n", app->opt.screenshot, err);
        return 1;
    }
    fprintf(stderr,
            "understory-viewer: wrote %s (%dx%d, seed %u, map %s, recipe %s, %d instances, t "
            "%g, context %s)\n",
            app->opt.screenshot, app->opt.width, app->opt.height, (unsigned)app->seed,
            app->scene->map, app->scene->recipe, vw_scene_instances(app->scene), app->t,
            app->context_api);
    return 0;
}

/* --keys: the next scripted key name -> GLFW key; "wait" (a frame with no
 * key) and "resize=WxH" (resize the window) -> 0; -1 at the end / unknown. */
static int next_script_key(vw_app *app)
{
    static const struct { const char *name; int key; } names[] = {
        {"left", GLFW_KEY_LEFT}, {"right", GLFW_KEY_RIGHT}, {"b", GLFW_KEY_B}, {"c", GLFW_KEY_C},
        {"p", GLFW_KEY_P}, {"r", GLFW_KEY_R}, {"o", GLFW_KEY_O}, {"esc", GLFW_KEY_ESCAPE}, {"wait", 0},
    };
    const char *p = app->keys_next;
    if (!p || !*p)
        return -1;
    size_t n = strcspn(p, ",");
    app->keys_next = p[n] ? p + n + 1 : p + n;
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (strlen(names[i].name) == n && !strncmp(p, names[i].name, n))
            return names[i].key;
    /* fly moves: 0.25 s of the key held (w a s d q e), or look=DX:DY pixels */
    static const char moves[] = "wsadqe";
    const char *mv = n == 1 ? strchr(moves, p[0]) : NULL;
    float dx, dy;
    if (mv && *mv) {
        vw_camera_input in = {.fast = 1.0f};
        int i = (int)(mv - moves);
        float sign = (i % 2) ? -1.0f : 1.0f;
        if (i < 2)
            in.forward = sign;
        else if (i < 4)
            in.right = -sign;  /* a: left, d: right */
        else
            in.up = -sign;     /* q: down, e: up */
        ur_camera now;
        drawn_camera(app, &now);
        vw_camera_update(&app->cam, &in, 0.25f, &now);
        return 0;
    }
    if (n > 5 && !strncmp(p, "look=", 5) && sscanf(p + 5, "%f:%f", &dx, &dy) == 2) {
        vw_camera_input in = {.fast = 1.0f, .look_dx = dx, .look_dy = dy};
        ur_camera now;
        drawn_camera(app, &now);
        vw_camera_update(&app->cam, &in, 0.0f, &now);
        return 0;
    }
    int w, h;
    char tail;
    if (n > 7 && !strncmp(p, "resize=", 7) && sscanf(p + 7, "%dx%d%c", &w, &h, &tail) >= 2 &&
        w > 0 && h > 0 && w <= 8192 && h <= 8192) {
        glfwSetWindowSize(app->win, w, h);
        /* wait (up to 3 s) for the framebuffer-size callback */
        for (int i = 0; i < 60 && (app->fb_w != w || app->fb_h != h); i++)
            glfwWaitEventsTimeout(0.05);
        return 0;
    }
    fprintf(stderr, "understory-viewer: --keys: unknown key '%.*s'\n", (int)n, p);
    app->script_error = 1;
    glfwSetWindowShouldClose(app->win, GLFW_TRUE);
    return -1;
}

static int run_interactive(vw_app *app)
{
    app->keys_next = app->opt.keys;
    double last = now_s();
    app->fps_since = last;
    update_title(app);
    while (!glfwWindowShouldClose(app->win) && !quit_signal) {
        double now = now_s();
        double dt = now - last;
        last = now;
        if (dt > 0.25)
            dt = 0.25;  /* after a stall: no jump */
        if (!app->need_load && !app->loading && app->error[0] && now >= app->retry_at)
            app->need_load = 1;
        if (app->need_load) {  /* the loader works while we keep drawing */
            app->need_load = 0;
            request_load(app);
            update_title(app);
        }
        vw_load_result r;
        if (app->loading && vw_loader_poll(app->loader, &r)) {
            app->loading = 0;
            char err[UG_ERR_SIZE];
            if (apply_result(app, &r, err)) {
                if (strcmp(err, app->error))
                    fprintf(stderr, "understory-viewer: %s (retrying every %.0f s, or press R)\n",
                            err, RETRY_SECONDS);
                snprintf(app->error, sizeof app->error, "%s", err);
                app->retry_at = now_s() + RETRY_SECONDS;
            } else {
                if (app->error[0])
                    fprintf(stderr, "understory-viewer: loaded seed %u\n", (unsigned)app->seed);
                app->error[0] = 0;
            }
            update_title(app);
            last = now_s();  /* the upload may have taken a while: no jump */
        }
        if (app->keys_next && *app->keys_next && app->scene && !app->need_load && !app->loading &&
            !app->error[0]) {
            int key = next_script_key(app);
            if (key > 0)
                on_key(app->win, key, 0, GLFW_PRESS, 0);
        }
        poll_camera(app, (float)dt);
        if (app->bob)
            app->t += dt;
        draw_frame(app);
        glfwSwapBuffers(app->win);
        if (!app->scene)
            sleep_s(0.02);  /* only the sky to show: do not spin */
        app->frames++;
        if (app->opt.quit_after && app->scene && ++app->total_frames >= app->opt.quit_after) {
            glfwSetWindowShouldClose(app->win, GLFW_TRUE);
        }
        if (now - app->fps_since >= 0.5) {
            app->fps = app->frames / (now - app->fps_since);
            app->frames = 0;
            app->fps_since = now;
            update_title(app);
        }
        glfwPollEvents();
    }
    if (quit_signal)
        fprintf(stderr, "understory-viewer: signal %d, quitting\n", (int)quit_signal);
    if (app->opt.keys || app->opt.quit_after || quit_signal)  /* for scripts and tests */
        fprintf(stderr, "understory-viewer: title at exit: %s\n", app->title);
    return app->script_error ? 2 : 0;
}

int main(int argc, char **argv)
{
    static vw_app app_storage;
    vw_app *app = &app_storage;
    int prc = vw_options_parse(&app->opt, argc, argv);
    if (prc)
        return prc == 1 ? 0 : 2;
    app->seed = app->opt.seed;
    app->bob = app->opt.bob && !app->opt.screenshot;
    app->ao = app->opt.ao;
    app->t = app->opt.t;
    app->http.timeout_ms = (long)(app->opt.timeout * 1000.0);
    vw_camera_reset(&app->cam);

    char err[UG_ERR_SIZE];
    if (app->opt.local && load_local_inputs(app))
        return 1;
    if (!app->opt.local && vw_http_global_init(err)) {
        fprintf(stderr, "understory-viewer: %s\n", err);
        return 1;
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_quit_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    glfwSetErrorCallback(on_glfw_error);
    app->win = open_window(app, !app->opt.screenshot, err);
    if (!app->win) {
        fprintf(stderr, "understory-viewer: %s\n", err);
        ug_image_free(&app->map_img);
        if (!app->opt.local)
            vw_http_global_cleanup();
        return 1;
    }
    glfwMakeContextCurrent(app->win);
    pin_gl_libraries();
    glfwSwapInterval(1);
    glfwSetWindowUserPointer(app->win, app);
    glfwSetKeyCallback(app->win, on_key);
    glfwSetMouseButtonCallback(app->win, on_mouse_button);
    glfwSetFramebufferSizeCallback(app->win, on_framebuffer_size);
    glfwGetFramebufferSize(app->win, &app->fb_w, &app->fb_h);
    app->glClearColor_ = (PFNGLCLEARCOLORPROC)glfwGetProcAddress("glClearColor");
    app->glClear_ = (PFNGLCLEARPROC)glfwGetProcAddress("glClear");
    app->glViewport_ = (PFNGLVIEWPORTPROC)glfwGetProcAddress("glViewport");
    app->glBindFramebuffer_ = (PFNGLBINDFRAMEBUFFERPROC)glfwGetProcAddress("glBindFramebuffer");
    app->glPixelStorei_ = (PFNGLPIXELSTOREIPROC)glfwGetProcAddress("glPixelStorei");
    app->glReadPixels_ = (PFNGLREADPIXELSPROC)glfwGetProcAddress("glReadPixels");
    vw_loader_desc ld = {
        .local = app->opt.local,
        .server = app->opt.server,
        .map = app->opt.map,
        .recipe = app->opt.recipe,
        .assets = app->opt.assets,
        .http = app->http,
        .map_img = app->have_map_img ? &app->map_img : NULL,
        .recipe_local = app->have_recipe ? &app->recipe : NULL,
        .map_name = app->opt.map,
        .recipe_name = app->opt.recipe,
        .texture_dir = app->opt.textures,
    };
    app->loader = vw_loader_create(&ld, err);
    int rc;
    if (!app->loader) {
        fprintf(stderr, "understory-viewer: %s\n", err);
        rc = 1;
    } else if (!app->glClearColor_ || !app->glClear_ || !app->glViewport_ || !app->glBindFramebuffer_ ||
        !app->glPixelStorei_ || !app->glReadPixels_) {
        fprintf(stderr, "understory-viewer: the GL context lacks core GLES 3.0 functions\n");
        rc = 1;
    } else if (app->opt.world) {   /* --world: vw_world_main.c */
        rc = vw_world_run(app->win, &app->opt, &app->http, app->have_map_img ? &app->map_img : NULL,
                          app->have_recipe ? &app->recipe : NULL, &quit_signal);
    } else if (app->opt.screenshot) {
        rc = run_screenshot(app);
    } else {
        app->need_load = 1;
        rc = run_interactive(app);
    }
    vw_loader_destroy(app->loader);  /* cancels a transfer in flight */
    vw_scene_destroy(app->scene);
    drop_renderer(app);
    glfwDestroyWindow(app->win);
    glfwTerminate();
    ug_image_free(&app->map_img);
    if (!app->opt.local)
        vw_http_global_cleanup();
    return rc;
}
