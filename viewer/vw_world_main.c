/*
 * vw_world_main.c - understory-viewer --world: the window loop of the world
 * mode (docs/viewer.md, "World mode"): the walk camera (vw_walk), the tile
 * streamer (vw_world) and the world renderer (render/ur_world.h) in the
 * GLFW window main.c opened. Interactive, or --screenshot: stream until
 * every tile the camera needs is loaded, then write the off-screen frame.
 */
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "ug.h"
#include "ur.h"
#include "ur_assets.h"
#include "ur_world.h"
#include "vw_http.h"
#include "vw_options.h"
#include "vw_world.h"
#include "vw_world_main.h"

#define ASSET_MAX_BYTES (64u << 20)
#define SCREENSHOT_WAIT_S 180.0    /* --screenshot: longest wait for the tiles */

typedef struct wapp {
    GLFWwindow *win;
    const vw_options *opt;
    vw_http_desc http;
    ur_assets *assets;
    ur_renderer *renderer;
    ur_world *gpu;
    vw_world *world;
    vw_walk cam;
    double tile_size;
    int64_t anchor[2];
    int have_anchor;
    int fb_w, fb_h;
    int dragging;
    double drag_x, drag_y;
    const char *keys_next;
    int script_error;
    int frames, total_frames;
    double fps, fps_since;
    char err[UG_ERR_SIZE];
    char title[512];
    int shot_n;
    ur_world_stats drawn;
} wapp;

static void *getproc(const char *name) { return (void *)glfwGetProcAddress(name); }

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec / 1e9;
}

static int fetch_asset(void *user, const char *path, uint8_t **data, size_t *len, char *err)
{
    const wapp *a = user;
    for (const char *p = path; *p; p++) {
        int ok = (*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') || *p == '/' ||
                 *p == '.' || *p == '_' || *p == '-';
        if (!ok || (p[0] == '.' && p[1] == '.')) {
            ug_errf(err, "asset path '%s' has characters outside [A-Za-z0-9/._-]", path);
            return -1;
        }
    }
    char url[2048];
    size_t sl = strlen(a->opt->server);
    while (sl && a->opt->server[sl - 1] == '/') sl--;
    int n = snprintf(url, sizeof url, "%.*s/assets/%s", (int)sl, a->opt->server, path);
    if (n < 0 || (size_t)n >= sizeof url) {
        ug_errf(err, "asset URL too long");
        return -1;
    }
    return vw_http_get(&a->http, url, ASSET_MAX_BYTES, data, len, NULL, err);
}

/* The level-0 tile side: the recipe's extent (the server's recipe by id). */
static int tile_size_of(wapp *a, const ug_recipe *local, double *out, char *err)
{
    if (a->opt->local) {
        ug_recipe d;
        ug_recipe_default(&d);
        *out = (double)(local ? local : &d)->extent[0];
        return 0;
    }
    char url[2048], id[200];
    if (vw_http_escape(a->opt->recipe ? a->opt->recipe : "default", id, sizeof id)) {
        ug_errf(err, "recipe id too long");
        return -1;
    }
    size_t sl = strlen(a->opt->server);
    while (sl && a->opt->server[sl - 1] == '/') sl--;
    snprintf(url, sizeof url, "%.*s/v1/recipes/%s", (int)sl, a->opt->server, id);
    uint8_t *body;
    size_t len;
    if (vw_http_get(&a->http, url, UG_RECIPE_MAX_BYTES * 4, &body, &len, NULL, err)) return -1;
    cJSON *doc = cJSON_ParseWithLength((const char *)body, len);
    free(body);
    const cJSON *ext = doc ? cJSON_GetObjectItemCaseSensitive(doc, "extent") : NULL;
    const cJSON *x = cJSON_IsArray(ext) ? cJSON_GetArrayItem(ext, 0) : NULL;
    int ok = cJSON_IsNumber(x) && x->valuedouble > 0.0;
    if (ok) *out = x->valuedouble;
    else ug_errf(err, "GET %s: no extent in the recipe", url);
    cJSON_Delete(doc);
    return ok ? 0 : -1;
}

static const int64_t *anchor_for(wapp *a)
{
    int64_t ex = (int64_t)floor(a->cam.eye[0] / a->tile_size), ey = (int64_t)floor(a->cam.eye[1] / a->tile_size);
    /* kept while the eye stays within UR_WORLD_ANCHOR_STEP tiles of its cell (as the page) */
    if (!a->have_anchor || ex < a->anchor[0] - UR_WORLD_ANCHOR_STEP || ex >= a->anchor[0] + 2 * UR_WORLD_ANCHOR_STEP ||
        ey < a->anchor[1] - UR_WORLD_ANCHOR_STEP || ey >= a->anchor[1] + 2 * UR_WORLD_ANCHOR_STEP) {
        ur_world_anchor(ex, ey, a->anchor);
        a->have_anchor = 1;
    }
    return a->anchor;
}

/* Stream for the camera and draw into fbo 0, or off-screen into rgba. */
static int frame(wapp *a, int w, int h, uint8_t *rgba, char *err)
{
    char e[UG_ERR_SIZE] = "";
    vw_world_update(a->world, a->cam.eye, e);
    if (e[0] && strcmp(e, a->err)) {
        fprintf(stderr, "understory-viewer: world: %s\n", e);
        snprintf(a->err, sizeof a->err, "%s", e);
    }
    if (!a->cam.grounded) vw_walk_settle(&a->cam, vw_world_ground, a->world);
    int handles[UR_WORLD_MAX_TILES];
    int n = vw_world_draw_list(a->world, handles, UR_WORLD_MAX_TILES);
    ur_world_camera c;
    /* the far plane of the server's world render.png: 1.25 view distance */
    vw_walk_camera(&a->cam, anchor_for(a), a->tile_size, (float)(1.25 * (a->opt->view > 40.0 ? a->opt->view : 40.0)), &c);
    ur_world_set_detail(a->gpu, (float)a->opt->lod);
    if (rgba) return ur_world_draw_rgba(a->gpu, &c, handles, n, w, h, rgba, &a->drawn, err);
    return ur_world_draw(a->gpu, &c, handles, n, w, h, 0, &a->drawn, err);
}

static int write_png(const char *path, const uint8_t *rgba, int w, int h, char *err)
{
    uint8_t *png;
    size_t len;
    char e[UG_ERR_SIZE];
    if (ug_png_encode_rgba8(rgba, w, h, w * 4, 6, -1, &png, &len, e) != UG_OK) {
        ug_errf(err, "PNG encoding: %s", e);
        return -1;
    }
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid());
    FILE *f = fopen(tmp, "wb");
    int ok = f && fwrite(png, 1, len, f) == len;
    ok = f && fflush(f) == 0 && ok;
    ok = f && fsync(fileno(f)) == 0 && ok;
    ok = f && fclose(f) == 0 && ok;
    free(png);
    if (!ok || rename(tmp, path)) {
        ug_errf(err, "%s: %s", path, strerror(errno));
        remove(tmp);
        return -1;
    }
    return 0;
}

static int screenshot(wapp *a, const char *path, int w, int h, char *err)
{
    uint8_t *rgba = malloc((size_t)w * (size_t)h * 4);
    if (!rgba) {
        ug_errf(err, "out of memory for a %dx%d screenshot", w, h);
        return -1;
    }
    int rc = frame(a, w, h, rgba, err);
    if (rc == 0) rc = write_png(path, rgba, w, h, err);
    free(rgba);
    return rc;
}

static void update_title(wapp *a)
{
    vw_world_stats st;
    vw_world_get_stats(a->world, &st);
    char t[512];
    snprintf(t, sizeof t,
             "Understory world - seed %u - at %.2f, %.2f, %.2f - %s - tiles %d loaded, %d loading, %d drawn "
             "(%.0f MiB) - %.1f fps%s%s",
             (unsigned)a->opt->seed, a->cam.eye[0], a->cam.eye[1], a->cam.eye[2], a->cam.walk ? "walk" : "fly",
             st.loaded, st.inflight, st.drawn, (double)st.bytes / 1048576.0, a->fps, a->err[0] ? " - ERROR: " : "",
             a->err);
    glfwSetWindowTitle(a->win, t);
    snprintf(a->title, sizeof a->title, "%s", t);
}

static void on_key(GLFWwindow *win, int key, int scancode, int action, int mods)
{
    (void)scancode;
    (void)mods;
    wapp *a = glfwGetWindowUserPointer(win);
    if (action != GLFW_PRESS) return;
    char err[UG_ERR_SIZE];
    if (key == GLFW_KEY_ESCAPE) {
        glfwSetWindowShouldClose(win, GLFW_TRUE);
    } else if (key == GLFW_KEY_F) {
        a->cam.walk = !a->cam.walk;
        a->cam.grounded = 0;
    } else if (key == GLFW_KEY_P) {
        char path[64];
        snprintf(path, sizeof path, "understory-world-%u-%03d.png", (unsigned)a->opt->seed, ++a->shot_n);
        if (screenshot(a, path, a->fb_w, a->fb_h, err)) fprintf(stderr, "understory-viewer: screenshot: %s\n", err);
        else fprintf(stderr, "understory-viewer: wrote %s (%dx%d)\n", path, a->fb_w, a->fb_h);
    }
}

static void on_mouse_button(GLFWwindow *win, int button, int action, int mods)
{
    (void)mods;
    wapp *a = glfwGetWindowUserPointer(win);
    if (button != GLFW_MOUSE_BUTTON_LEFT) return;
    a->dragging = action == GLFW_PRESS;
    glfwGetCursorPos(win, &a->drag_x, &a->drag_y);
}

static void on_framebuffer_size(GLFWwindow *win, int width, int height)
{
    wapp *a = glfwGetWindowUserPointer(win);
    a->fb_w = width;
    a->fb_h = height;
}

static void poll_input(wapp *a, double dt)
{
    GLFWwindow *w = a->win;
    vw_walk_input in;
    memset(&in, 0, sizeof in);
#define DOWN(k) (glfwGetKey(w, k) == GLFW_PRESS)
    in.forward = (double)((DOWN(GLFW_KEY_W) || DOWN(GLFW_KEY_UP)) - (DOWN(GLFW_KEY_S) || DOWN(GLFW_KEY_DOWN)));
    in.right = (double)((DOWN(GLFW_KEY_D) || DOWN(GLFW_KEY_RIGHT)) - (DOWN(GLFW_KEY_A) || DOWN(GLFW_KEY_LEFT)));
    in.up = (double)((DOWN(GLFW_KEY_E) || DOWN(GLFW_KEY_SPACE)) - (DOWN(GLFW_KEY_Q) || DOWN(GLFW_KEY_C)));
    in.run = DOWN(GLFW_KEY_LEFT_SHIFT) || DOWN(GLFW_KEY_RIGHT_SHIFT);
#undef DOWN
    if (a->dragging) {
        double x, y;
        glfwGetCursorPos(w, &x, &y);
        in.look_dx = x - a->drag_x;
        in.look_dy = y - a->drag_y;
        a->drag_x = x;
        a->drag_y = y;
    }
    vw_walk_update(&a->cam, &in, dt, vw_world_ground, a->world);
}

/* --keys in world mode: w s a d q e (0.25 s held; W S A D capitals: running),
 * look=DX:DY, f (walk / fly), p (screenshot), wait, esc. 1 = a key was
 * taken, 0 = none left, -1 = unknown (exit 2). */
static int script_step(wapp *a)
{
    const char *p = a->keys_next;
    if (!p || !*p) return 0;
    size_t n = strcspn(p, ",");
    a->keys_next = p[n] ? p + n + 1 : p + n;
    static const char moves[] = "wsadqe";
    double dx, dy;
    if (n == 1 && strchr(moves, (char)(p[0] | 0x20)) && p[0] != 0) {
        vw_walk_input in;
        memset(&in, 0, sizeof in);
        int i = (int)(strchr(moves, (char)(p[0] | 0x20)) - moves);
        double sign = (i % 2) ? -1.0 : 1.0;
        if (i < 2) in.forward = sign;
        else if (i < 4) in.right = -sign;
        else in.up = -sign;
        in.run = p[0] >= 'A' && p[0] <= 'Z';
        vw_walk_update(&a->cam, &in, 0.25, vw_world_ground, a->world);
        return 1;
    }
    if (n > 5 && !strncmp(p, "look=", 5) && sscanf(p + 5, "%lf:%lf", &dx, &dy) == 2) {
        vw_walk_input in;
        memset(&in, 0, sizeof in);
        in.look_dx = dx;
        in.look_dy = dy;
        vw_walk_update(&a->cam, &in, 0.0, vw_world_ground, a->world);
        return 1;
    }
    if (n == 1 && (p[0] == 'f' || p[0] == 'p')) {
        on_key(a->win, p[0] == 'f' ? GLFW_KEY_F : GLFW_KEY_P, 0, GLFW_PRESS, 0);
        return 1;
    }
    if (n == 4 && !strncmp(p, "wait", 4)) return 1;
    if (n == 3 && !strncmp(p, "esc", 3)) {
        glfwSetWindowShouldClose(a->win, GLFW_TRUE);
        return 1;
    }
    fprintf(stderr, "understory-viewer: --keys: unknown key '%.*s' in world mode\n", (int)n, p);
    a->script_error = 1;
    glfwSetWindowShouldClose(a->win, GLFW_TRUE);
    return -1;
}

static int run_loop(wapp *a, volatile sig_atomic_t *quit)
{
    double last = now_s();
    a->fps_since = last;
    a->keys_next = a->opt->keys;
    char err[UG_ERR_SIZE];
    while (!glfwWindowShouldClose(a->win) && !*quit) {
        double now = now_s(), dt = now - last;
        last = now;
        if (dt > 0.25) dt = 0.25;
        vw_world_stats st;
        vw_world_get_stats(a->world, &st);
        /* scripted keys once the tiles under the camera are there */
        if (a->keys_next && *a->keys_next && vw_world_idle(a->world) && st.loaded > 0) script_step(a);
        poll_input(a, dt);
        if (a->fb_w > 0 && a->fb_h > 0 && frame(a, a->fb_w, a->fb_h, NULL, err)) {
            fprintf(stderr, "understory-viewer: draw: %s\n", err);
            return 1;
        }
        glfwSwapBuffers(a->win);
        a->frames++;
        if (a->opt->quit_after && a->drawn.tiles > 0 && ++a->total_frames >= a->opt->quit_after)
            glfwSetWindowShouldClose(a->win, GLFW_TRUE);
        if (now - a->fps_since >= 0.5) {
            a->fps = a->frames / (now - a->fps_since);
            a->frames = 0;
            a->fps_since = now;
            update_title(a);
        }
        glfwPollEvents();
    }
    update_title(a);
    if (a->opt->keys || a->opt->quit_after || *quit) fprintf(stderr, "understory-viewer: title at exit: %s\n", a->title);
    return a->script_error ? 2 : 0;
}

static int run_screenshot(wapp *a)
{
    char err[UG_ERR_SIZE];
    double t0 = now_s();
    /* stream until every tile the camera needs is loaded */
    for (;;) {
        vw_world_update(a->world, a->cam.eye, err);
        if (!a->cam.grounded) vw_walk_settle(&a->cam, vw_world_ground, a->world);
        vw_world_stats st;
        vw_world_get_stats(a->world, &st);
        if (vw_world_idle(a->world) && st.loaded > 0 && (a->cam.grounded || !a->cam.walk)) break;
        if (st.failed > 0 && err[0]) {
            fprintf(stderr, "understory-viewer: %s\n", err);
            return 1;
        }
        if (now_s() - t0 > SCREENSHOT_WAIT_S) {
            fprintf(stderr, "understory-viewer: tiles still loading after %.0f s (%d of %d)\n", SCREENSHOT_WAIT_S,
                    st.loaded, st.wanted);
            return 1;
        }
        glfwWaitEventsTimeout(0.02);
    }
    if (screenshot(a, a->opt->screenshot, a->opt->width, a->opt->height, err)) {
        fprintf(stderr, "understory-viewer: screenshot %s: %s\n", a->opt->screenshot, err);
        return 1;
    }
    vw_world_stats st;
    vw_world_get_stats(a->world, &st);
    fprintf(stderr,
            "understory-viewer: wrote %s (%dx%d, world seed %u, at %.3f, %.3f, %.3f, %d tiles drawn, %d ground "
            "triangles)\n",
            a->opt->screenshot, a->opt->width, a->opt->height, (unsigned)a->opt->seed, a->cam.eye[0], a->cam.eye[1],
            a->cam.eye[2], a->drawn.tiles, a->drawn.triangles);
    return 0;
}

int vw_world_run(GLFWwindow *win, const vw_options *opt, const vw_http_desc *http, const ug_image *map_img,
                 const ug_recipe *recipe, volatile sig_atomic_t *quit)
{
    static wapp app;
    wapp *a = &app;
    memset(a, 0, sizeof *a);
    a->win = win;
    a->opt = opt;
    a->http = *http;
    glfwSetWindowUserPointer(win, a);
    glfwSetKeyCallback(win, on_key);
    glfwSetMouseButtonCallback(win, on_mouse_button);
    glfwSetFramebufferSizeCallback(win, on_framebuffer_size);
    glfwGetFramebufferSize(win, &a->fb_w, &a->fb_h);
    char err[UG_ERR_SIZE] = "", e[UG_ERR_SIZE] = "";
    int rc = 1;
    ur_assets_desc ad;
    memset(&ad, 0, sizeof ad);
    if (opt->local) {
        ad.texture_dir = opt->textures;
    } else {
        ad.fetch = fetch_asset;
        ad.fetch_user = a;
    }
    if (tile_size_of(a, recipe, &a->tile_size, err)) goto out;
    a->assets = ur_assets_create(&ad, e);
    if (!a->assets) {
        ug_errf(err, "assets: %s", e);
        goto out;
    }
    ur_desc rd = {.getproc = getproc, .assets = a->assets, .msaa_samples = opt->msaa};
    a->renderer = ur_renderer_create(&rd, e);
    a->gpu = a->renderer ? ur_world_create(a->renderer, e) : NULL;
    if (!a->gpu) {
        ug_errf(err, "renderer: %s", e);
        goto out;
    }
    vw_world_desc wd = {
        .local = opt->local, .server = opt->server, .map = opt->map, .recipe = opt->recipe, .http = a->http,
        .map_img = map_img, .recipe_local = recipe, .seed = opt->seed, .tile_size = (float)a->tile_size,
        .view = (float)opt->view, .lod = (float)opt->lod, .max_tiles = opt->max_tiles,
        .max_bytes = (size_t)(opt->max_mb * 1048576.0), .max_inflight = 4,
    };
    a->world = vw_world_create(&wd, a->gpu, e);
    if (!a->world) {
        ug_errf(err, "%s", e);
        goto out;
    }
    const double pi = 3.14159265358979323846;
    vw_walk_init(&a->cam, opt->at, opt->yaw * pi / 180.0, opt->pitch * pi / 180.0, !opt->fly);
    if (opt->fly && !opt->have_at_z) a->cam.eye[2] = 20.0;
    if (opt->have_fov) a->cam.fov_y_deg = opt->fov;
    rc = opt->screenshot ? run_screenshot(a) : run_loop(a, quit);
out:
    if (err[0]) fprintf(stderr, "understory-viewer: %s\n", err);
    vw_world_destroy(a->world);
    ur_world_destroy(a->gpu);
    ur_renderer_destroy(a->renderer);
    ur_assets_destroy(a->assets);
    return rc;
}
