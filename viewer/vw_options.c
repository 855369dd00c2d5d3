/* vw_options.c - command line of understory-viewer. See vw_options.h. */
#include "vw_options.h"

#include <curl/curl.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "ug.h"
#include "vw_assets.h"

void vw_options_usage(FILE *f)
{
    fprintf(f,
"usage: understory-viewer [options]            (%s)\n"
"\n"
"Shows Understory scenes in a window (GLFW, OpenGL ES 3.0), fetched from an\n"
"`understory serve` server, or generated in-process with --local.\n"
"\n"
"Scene:\n"
"  --server URL       server to fetch from (default http://127.0.0.1:8080)\n"
"  --seed N           scene seed, 0..4294967295 (default 13)\n"
"  --map ID           map id on the server (default \"default\");\n"
"                     with --local: a scene-map PNG file\n"
"  --recipe ID        recipe id on the server (default \"default\");\n"
"                     with --local: a recipe JSON file\n"
"  --local            generate with the library in this process and use the\n"
"                     built-in assets; needs no server\n"
"  --textures DIR     with --local: texture PNGs overriding the generated ones\n"
"  --assets ID        draw with the server's asset pack ID (64 hex digits, POST\n"
"                     /v1/assets/packs): its textures and models (docs/assets.md)\n"
"  --timeout S        limit per HTTP request in seconds (default 60)\n"
"\n"
"Camera and picture:\n"
"  --width W --height H   window / screenshot size (default 1280 x 720)\n"
"  --t T              bob time in seconds at start (default 0)\n"
"  --no-bob           start with the camera bob off\n"
"  --no-ao            start with ambient occlusion off (as render.png?ao=0)\n"
"  --eye X,Y,Z --target X,Y,Z --fov DEG\n"
"                     override the reference camera (as the server's render.png;\n"
"                     the reference camera keeps 1.2 m above the ground, these\n"
"                     are used as given)\n"
"  --msaa N           MSAA samples (default: the renderer's, 4)\n"
"  --context API      auto (default: native GLX/WGL/..., then EGL), native or egl\n"
"\n"
"Scripts and tests:\n"
"  --screenshot FILE  render into a hidden window, write FILE (PNG) and exit 0;\n"
"                     the bob is frozen at --t; non-zero exit on any failure\n"
"  --frames N         frames drawn before the screenshot is taken (default 1)\n"
"  --window-readback  take the screenshot from the window's framebuffer (the\n"
"                     interactive draw path) instead of ur_renderer_draw_rgba\n"
"  --retries N        screenshot mode: retries of a failed load (default 2)\n"
"  --retry-delay S    seconds between those retries (default 1)\n"
"  --quit-after N     interactive mode: quit after N frames drawn with a scene\n"
"                     (smoke tests)\n"
"  --keys K1,K2,...   interactive mode: press these keys, one per frame once a\n"
"                     scene is shown (left right b c o p r esc; w s a d q e: fly\n"
"                     for 0.25 s; look=DX:DY: a mouse drag; wait: a frame\n"
"                     without a key; resize=WxH: resize the window; tests)\n"
"\n"
"World (--world: walk through an unbounded world of tiles, docs/viewer.md):\n"
"  --world            stream world tiles around a walk / fly camera instead of\n"
"                     showing one scene (server or --local)\n"
"  --at X,Y[,Z]       start position, world metres (default 7.5,7.5; without Z\n"
"                     the eye stands 1.7 m above the ground)\n"
"  --yaw DEG --pitch DEG  start heading (90: looking +y) and pitch (-7)\n"
"  --fly              start flying (F switches walk / fly)\n"
"  --view M --lod M   view distance (160) and level-0 distance (8), metres\n"
"  --tiles N --mb N   budget: tiles held (96), MiB of loaded tiles (128)\n"
"\n"
"  --help             this text     --version   print the version\n"
"\n"
"Keys:\n"
"  Left / Right       previous / next seed\n"
"  W A S D            fly forward / left / back / right (Shift: faster)\n"
"  Q / E, Ctrl / Space  down / up\n"
"  mouse drag (left)  look around\n"
"  C                  reset to the reference camera\n"
"  B                  bob on / off\n"
"  O                  ambient occlusion on / off\n"
"  P                  save a screenshot (understory-<seed>-<n>.png, current dir)\n"
"  R                  reload the scene and the assets (also retries after an error)\n"
"  Esc                quit\n"
"\n"
"The title shows seed, map, recipe, instance counts and frame rate. When the\n"
"server is down or answers with an error the message goes to stderr and the\n"
"title, and the viewer retries every 3 seconds (or on R).\n"
"Exit status: 0 ok, 1 failure (server, window, rendering), 2 usage error.\n",
            UG_GENERATOR_VERSION);
}

/* An absolute http(s) URL with a host (libcurl's parser). */
static int parse_server(const char *v)
{
    if (!v || (strncmp(v, "http://", 7) && strncmp(v, "https://", 8)))
        return -1;
    CURLU *u = curl_url();
    if (!u)
        return -1;
    int bad = curl_url_set(u, CURLUPART_URL, v, 0) != CURLUE_OK;
    char *host = NULL;
    if (!bad && (curl_url_get(u, CURLUPART_HOST, &host, 0) != CURLUE_OK || !host || !*host))
        bad = 1;
    curl_free(host);
    curl_url_cleanup(u);
    return bad ? -1 : 0;
}

static int parse_u32(const char *s, uint32_t *out)
{
    if (!s || !*s || *s == '-' || *s == '+')
        return -1;
    char *end;
    errno = 0;
    unsigned long long v = strtoull(s, &end, 10);
    if (errno || *end || v > 4294967295ull)
        return -1;
    *out = (uint32_t)v;
    return 0;
}

static int parse_int(const char *s, int lo, int hi, int *out)
{
    if (!s || !*s)
        return -1;
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno || *end || v < lo || v > hi)
        return -1;
    *out = (int)v;
    return 0;
}

static int parse_double(const char *s, double lo, double hi, double *out)
{
    if (!s || !*s)
        return -1;
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (errno || *end || !(v >= lo && v <= hi))
        return -1;
    *out = v;
    return 0;
}

/* "X,Y" or "X,Y,Z": finite doubles, x and y within 1e13, z within 1e5. */
static int parse_at(const char *s, double out[3], int *have_z)
{
    if (!s)
        return -1;
    const char *p = s;
    for (int i = 0; i < 3; i++) {
        char *end;
        errno = 0;
        double v = strtod(p, &end);
        double lim = i < 2 ? 1e13 : 1e5;
        if (errno || end == p || !(v >= -lim && v <= lim))
            return -1;
        out[i] = v;
        if (*end == ',' && i < 2) {
            p = end + 1;
        } else if (!*end && i >= 1) {
            *have_z = i == 2;
            return 0;
        } else {
            return -1;
        }
    }
    return -1;
}

static int parse_vec3(const char *s, float out[3])
{
    if (!s)
        return -1;
    const char *p = s;
    for (int i = 0; i < 3; i++) {
        char *end;
        errno = 0;
        double v = strtod(p, &end);
        if (errno || end == p || !(v >= -1e6 && v <= 1e6))
            return -1;
        out[i] = (float)v;
        if (i < 2) {
            if (*end != ',')
                return -1;
            p = end + 1;
        } else if (*end) {
            return -1;
        }
    }
    return 0;
}

int vw_options_parse(vw_options *o, int argc, char **argv)
{
    memset(o, 0, sizeof *o);
    o->server = "http://127.0.0.1:8080";
    o->seed = 13;
    o->frames = 1;
    o->width = 1280;
    o->height = 720;
    o->bob = 1;
    o->ao = 1;
    o->retries = 2;
    o->retry_delay = 1.0;
    o->timeout = 60.0;
    o->context = "auto";
    o->at[0] = o->at[1] = 7.5;
    o->at[2] = 1.7;
    o->yaw = 90.0;
    o->pitch = -7.0;
    o->view = 160.0;
    o->lod = 8.0;
    o->max_tiles = 96;
    o->max_mb = 128.0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        int takes = 1, bad = 0;
        double d = 0.0;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            vw_options_usage(stdout);
            return 1;
        } else if (!strcmp(a, "--version")) {
            printf("understory-viewer %s\n", UG_GENERATOR_VERSION);
            return 1;
        } else if (!strcmp(a, "--local")) {
            o->local = 1;
            takes = 0;
        } else if (!strcmp(a, "--world")) {
            o->world = 1;
            takes = 0;
        } else if (!strcmp(a, "--fly")) {
            o->fly = 1;
            takes = 0;
        } else if (!strcmp(a, "--at")) {
            bad = parse_at(v, o->at, &o->have_at_z);
        } else if (!strcmp(a, "--yaw")) {
            bad = parse_double(v, -36000.0, 36000.0, &o->yaw);
        } else if (!strcmp(a, "--pitch")) {
            bad = parse_double(v, -85.0, 85.0, &o->pitch);
        } else if (!strcmp(a, "--view")) {
            bad = parse_double(v, 10.0, 4000.0, &o->view);
        } else if (!strcmp(a, "--lod")) {
            bad = parse_double(v, 1.0, 500.0, &o->lod);
        } else if (!strcmp(a, "--tiles")) {
            bad = parse_int(v, 4, 512, &o->max_tiles);
        } else if (!strcmp(a, "--mb")) {
            bad = parse_double(v, 8.0, 2048.0, &o->max_mb);
        } else if (!strcmp(a, "--window-readback")) {
            o->window_readback = 1;
            takes = 0;
        } else if (!strcmp(a, "--no-ao")) {
            o->ao = 0;
        } else if (!strcmp(a, "--no-bob")) {
            o->bob = 0;
            takes = 0;
        } else if (!strcmp(a, "--server")) {
            bad = parse_server(v);
            o->server = v;
        } else if (!strcmp(a, "--seed")) {
            bad = parse_u32(v, &o->seed);
        } else if (!strcmp(a, "--map")) {
            bad = !v || !*v;
            o->map = v;
        } else if (!strcmp(a, "--recipe")) {
            bad = !v || !*v;
            o->recipe = v;
        } else if (!strcmp(a, "--textures")) {
            bad = !v || !*v;
            o->textures = v;
        } else if (!strcmp(a, "--assets")) {
            bad = !vw_assets_valid_id(v);
            o->assets = v;
        } else if (!strcmp(a, "--screenshot")) {
            bad = !v || !*v;
            o->screenshot = v;
        } else if (!strcmp(a, "--frames")) {
            bad = parse_int(v, 1, 10000, &o->frames);
        } else if (!strcmp(a, "--width")) {
            bad = parse_int(v, 1, 8192, &o->width);
        } else if (!strcmp(a, "--height")) {
            bad = parse_int(v, 1, 8192, &o->height);
        } else if (!strcmp(a, "--t")) {
            bad = parse_double(v, -1e6, 1e6, &d);
            o->t = (float)d;
            o->have_t = 1;
        } else if (!strcmp(a, "--eye")) {
            bad = parse_vec3(v, o->eye);
            o->have_eye = 1;
        } else if (!strcmp(a, "--target")) {
            bad = parse_vec3(v, o->target);
            o->have_target = 1;
        } else if (!strcmp(a, "--fov")) {
            bad = parse_double(v, 1.0, 179.0, &d);
            o->fov = (float)d;
            o->have_fov = 1;
        } else if (!strcmp(a, "--context")) {
            bad = !v || (strcmp(v, "auto") && strcmp(v, "native") && strcmp(v, "egl"));
            o->context = v;
        } else if (!strcmp(a, "--msaa")) {
            bad = parse_int(v, 0, 16, &o->msaa);
        } else if (!strcmp(a, "--keys")) {
            bad = !v || !*v;
            o->keys = v;
        } else if (!strcmp(a, "--quit-after")) {
            bad = parse_int(v, 0, 100000000, &o->quit_after);
        } else if (!strcmp(a, "--retries")) {
            bad = parse_int(v, 0, 1000, &o->retries);
        } else if (!strcmp(a, "--retry-delay")) {
            bad = parse_double(v, 0.0, 3600.0, &o->retry_delay);
        } else if (!strcmp(a, "--timeout")) {
            bad = parse_double(v, 0.1, 3600.0, &o->timeout);
        } else {
            fprintf(stderr, "understory-viewer: unknown option '%s' (see --help)\n", a);
            return 2;
        }
        if (bad) {
            if (takes && !v)
                fprintf(stderr, "understory-viewer: %s needs a value (see --help)\n", a);
            else
                fprintf(stderr, "understory-viewer: bad value '%s' for %s (see --help)\n",
                        v ? v : "", a);
            return 2;
        }
        i += takes;
    }
    if (o->assets && o->local) {
        fprintf(stderr, "understory-viewer: --assets names a pack stored on the server: not with --local\n");
        return 2;
    }
    if (o->world && o->window_readback) {
        fprintf(stderr, "understory-viewer: --window-readback is for scenes, not --world\n");
        return 2;
    }
    if (o->textures && !o->local) {
        fprintf(stderr, "understory-viewer: --textures needs --local (a server serves its own)\n");
        return 2;
    }
    return 0;
}
