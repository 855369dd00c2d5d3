/* cmd_serve.c - `understory serve`: the service (svc.h), its API (api.h) on
 * the HTTP layer (http.h), then waiting for SIGINT/SIGTERM and a graceful
 * shutdown (stop accepting, finish requests, exit 0).
 *
 * Start-up order: store, cache and HTTP first (the ready file is written as
 * soon as connections are accepted), then assets and render contexts on a
 * background thread (seconds: textures are generated, GL contexts made);
 * requests that need those wait suspended until it ends. */
#include <errno.h>
#include <malloc.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <unistd.h>

#include "api.h"
#include "cli.h"
#include "commands.h"
#include "fs.h"
#include "http.h"
#include "svc.h"

#ifndef UNDERSTORY_SOURCE_DIR
#define UNDERSTORY_SOURCE_DIR "."
#endif

#define TOKEN_MAX 4096

static int write_ready_file(const char *path, const char *url, char *err)
{
    char tmp[4200], line[512];
    snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid());
    int n = snprintf(line, sizeof line, "%s\n", url);
    if (n < 0 || (size_t)n >= sizeof line) {
        ug_errf(err, "cannot write %.200s: URL too long", path);
        return -1;
    }
    char e[UG_ERR_SIZE - 32];
    if (svc_write_file_atomic(path, tmp, line, (size_t)n, 0, e, sizeof e) != 0) {
        ug_errf(err, "ready file: %s", e);
        return -1;
    }
    return 0;
}

/* The token from --token-file (its first line) into buf. 0 or -1. */
static int read_token_file(const char *path, char *buf, size_t size)
{
    size_t len = 0;
    uint8_t *data = cli_read_file("understory serve", path, TOKEN_MAX, &len);
    if (!data)
        return -1;
    size_t n = 0;
    while (n < len && data[n] != '\n' && data[n] != '\r')
        n++;
    int ok = n > 0 && n < size;
    for (size_t i = 0; ok && i < n; i++)
        ok = data[i] > 0x20 && data[i] < 0x7f;
    if (ok) {
        memcpy(buf, data, n);
        buf[n] = 0;
    }
    free(data);
    if (!ok)
        fprintf(stderr, "understory serve: %s: expected the token (printable ASCII, no spaces) on its "
                        "first line\n", path);
    return ok ? 0 : -1;
}

static const char *const backends[] = {"auto", "egl-device", "egl-surfaceless", "osmesa", "none", NULL};

/* The options of `serve`, with their defaults (serve_options). */
typedef struct serve_opts {
    const char *host, *ready_file, *data_dir, *store, *token, *token_file, *render_backend, *textures;
    const char *web_root, *vendor_root;
    int port, threads, cache_mb, max_maps, max_recipes, render_threads, render_queue, gen_threads;
    int gen_workers, gen_queue, gen_memory_mb, upload_memory_mb;
    float max_scene_cost;
    uint64_t max_render_pixels;
    int max_connections, per_ip_connections, connection_timeout, shutdown_timeout, log_requests;
    float header_timeout, body_timeout;
    uint64_t max_map_bytes, connection_memory;
    int max_asset_files, max_packs, asset_cache_mb;
    uint64_t max_asset_bytes;
    float asset_idle_s;
} serve_opts;

/* Parse argv into *o: 0, or the command's exit status (0 after --help). */
static int serve_options(serve_opts *o, int argc, char **argv, int *exit_status)
{
    *o = (serve_opts){
        .host = "127.0.0.1", .data_dir = "./data", .store = "", .render_backend = "auto",
        .web_root = UNDERSTORY_SOURCE_DIR "/web", .vendor_root = UNDERSTORY_SOURCE_DIR "/node_modules",
        .port = 8080, .threads = 4, .cache_mb = 256, .max_maps = 10000, .max_recipes = 10000,
        .render_threads = 1, .render_queue = 8, .gen_threads = 1, .gen_workers = 2, .gen_queue = 8,
        .gen_memory_mb = 256, .max_scene_cost = 400.0f, .max_render_pixels = 4096u * 4096u,
        .upload_memory_mb = 64, .max_connections = 4096, .per_ip_connections = 64,
        .header_timeout = 10.0f, .body_timeout = 120.0f,
        .connection_timeout = 30, .shutdown_timeout = 10, .max_map_bytes = 1ull << 30,
        .connection_memory = 128u << 10,
        .max_asset_files = 10000, .max_packs = 10000, .max_asset_bytes = 4ull << 30, .asset_cache_mb = 512,
        .asset_idle_s = 300.0f,
    };
    const cli_option opts[] = {
        {.name = "host", .type = CLI_STRING, .out = &o->host, .arg = "ADDR",
         .help = "listen address: IPv4, IPv6 or localhost [127.0.0.1]"},
        {.name = "port", .type = CLI_INT, .out = &o->port, .arg = "N",
         .help = "TCP port, 0 = any free port [8080]", .hi = 65535},
        {.name = "ready-file", .type = CLI_PATH, .out = &o->ready_file, .arg = "FILE",
         .help = "once listening, write \"http://HOST:PORT\\n\" to FILE (atomically) [none]"},
        {.name = "data", .type = CLI_PATH, .out = &o->data_dir, .arg = "DIR",
         .help = "data directory for uploaded maps and recipes [./data]"},
        {.name = "store", .type = CLI_STRING, .out = &o->store, .arg = "SPEC",
         .help = "store backend: the data directory, or redis://HOST:PORT[/DB] [the data directory]"},
        {.name = "threads", .type = CLI_INT, .out = &o->threads, .arg = "N",
         .help = "HTTP worker threads [4]", .lo = 1, .hi = 256},
        {.name = "cache-mb", .type = CLI_INT, .out = &o->cache_mb, .arg = "N",
         .help = "scene/blob/render cache size in MiB [256]", .hi = 1 << 20},
        {.name = "token", .type = CLI_STRING, .out = &o->token, .arg = "T",
         .help = "require \"Authorization: Bearer T\" on POST (visible in ps: prefer --token-file or "
         "UNDERSTORY_TOKEN) [none]"},
        {.name = "token-file", .type = CLI_PATH, .out = &o->token_file, .arg = "FILE",
         .help = "read the token from FILE's first line [none]"},
        {.name = "max-maps", .type = CLI_INT, .out = &o->max_maps, .arg = "N",
         .help = "quota: stored maps, 0 = unlimited [10000]", .hi = 100000000},
        {.name = "max-map-bytes", .type = CLI_SIZE, .out = &o->max_map_bytes, .arg = "N",
         .help = "quota: total bytes of stored maps (K/M/G suffix), 0 = unlimited [1G]", .hi = 1ll << 50},
        {.name = "max-recipes", .type = CLI_INT, .out = &o->max_recipes, .arg = "N",
         .help = "quota: stored recipes, 0 = unlimited [10000]", .hi = 100000000},
        {.name = "max-asset-files", .type = CLI_INT, .out = &o->max_asset_files, .arg = "N",
         .help = "quota: stored asset files (textures, models), 0 = unlimited [10000]", .hi = 100000000},
        {.name = "max-asset-bytes", .type = CLI_SIZE, .out = &o->max_asset_bytes, .arg = "N",
         .help = "quota: total bytes of stored asset files (K/M/G suffix), 0 = unlimited [4G]", .hi = 1ll << 50},
        {.name = "max-packs", .type = CLI_INT, .out = &o->max_packs, .arg = "N",
         .help = "quota: stored asset packs, 0 = unlimited [10000]", .hi = 100000000},
        {.name = "asset-cache-mb", .type = CLI_INT, .out = &o->asset_cache_mb, .arg = "N",
         .help = "budget of decoded asset-pack files (textures with mips, models) in MiB [512]", .lo = 1,
         .hi = 1 << 20},
        {.name = "asset-idle-s", .type = CLI_FLOAT, .out = &o->asset_idle_s, .arg = "S",
         .help = "drop decoded pack files and GPU uploads unused this long, 0 = only the budgets [300]"},
        {.name = "render-backend", .type = CLI_CHOICE, .out = &o->render_backend, .arg = "B",
         .help = "auto|egl-device|egl-surfaceless|osmesa|none [auto]", .choices = backends},
        {.name = "render-threads", .type = CLI_INT, .out = &o->render_threads, .arg = "N",
         .help = "render threads, one GL context each [1]", .hi = 16},
        {.name = "render-queue", .type = CLI_INT, .out = &o->render_queue, .arg = "N",
         .help = "render jobs waiting before 503 [8]", .lo = 1, .hi = 1024},
        {.name = "textures", .type = CLI_PATH, .out = &o->textures, .arg = "DIR",
         .help = "texture overrides (PNG files by name, docs/assets.md) [none]"},
        {.name = "web-root", .type = CLI_PATH, .out = &o->web_root, .arg = "DIR",
         .help = "files for / and /web/ [<source>/web]"},
        {.name = "vendor-root", .type = CLI_PATH, .out = &o->vendor_root, .arg = "DIR",
         .help = "node_modules for /vendor/ [<source>/node_modules]"},
        {.name = "gen-threads", .type = CLI_INT, .out = &o->gen_threads, .arg = "N",
         .help = "threads per scene generation [1]", .lo = 1, .hi = 64},
        {.name = "gen-workers", .type = CLI_INT, .out = &o->gen_workers, .arg = "N",
         .help = "generations (scenes, world tiles) running at once, each on its own thread [2]", .lo = 1, .hi = 64},
        {.name = "gen-queue", .type = CLI_INT, .out = &o->gen_queue, .arg = "N",
         .help = "generations (scenes, world tiles) queued or running before 503 [8]", .lo = 1, .hi = 4096},
        {.name = "gen-memory-mb", .type = CLI_INT, .out = &o->gen_memory_mb, .arg = "N",
         .help = "MiB of working memory of the generations running at once (and of maps being "
                 "decoded) [256]", .lo = 16, .hi = 1 << 20},
        {.name = "max-scene-cost", .type = CLI_FLOAT, .out = &o->max_scene_cost, .arg = "M",
         .help = "ceiling of a scene's or a world tile's generation cost, millions of units "
                 "(docs/api.md), 0 = none [400]"},
        {.name = "max-render-pixels", .type = CLI_SIZE, .out = &o->max_render_pixels, .arg = "N",
         .help = "width x height of one render at most (K/M suffix) [16M]", .lo = 1,
         .hi = 4096ll * 4096ll},
        {.name = "upload-memory-mb", .type = CLI_INT, .out = &o->upload_memory_mb, .arg = "N",
         .help = "MiB of request bodies being received at once (503 beyond) [64]", .lo = 16, .hi = 1 << 20},
        {.name = "max-connections", .type = CLI_INT, .out = &o->max_connections, .arg = "N",
         .help = "simultaneous connections (lowered to what the file-descriptor limit allows) [4096]",
         .lo = 1, .hi = 65536},
        {.name = "per-ip-connections", .type = CLI_INT, .out = &o->per_ip_connections, .arg = "N",
         .help = "simultaneous connections from one address, 0 = no limit [64]", .hi = 65536},
        {.name = "header-timeout", .type = CLI_FLOAT, .out = &o->header_timeout, .arg = "S",
         .help = "seconds for a request head to arrive whole (1 s while over half the connections are "
                 "taken), 0 = none [10]"},
        {.name = "body-timeout", .type = CLI_FLOAT, .out = &o->body_timeout, .arg = "S",
         .help = "seconds for a whole request body, 0 = none [120]"},
        {.name = "connection-timeout", .type = CLI_INT, .out = &o->connection_timeout, .arg = "S",
         .help = "idle connection timeout, seconds [30]", .lo = 1, .hi = 3600},
        {.name = "connection-memory", .type = CLI_SIZE, .out = &o->connection_memory, .arg = "N",
         .help = "per-connection memory limit, bytes (K/M suffix) [128K]", .lo = 8192, .hi = 64ll << 20},
        {.name = "shutdown-timeout", .type = CLI_INT, .out = &o->shutdown_timeout, .arg = "S",
         .help = "on SIGINT/SIGTERM, wait this long for requests in flight [10]", .hi = 3600},
        {.name = "log-requests", .type = CLI_FLAG, .out = &o->log_requests,
         .help = "log one line per request to stderr"},
    };
    const cli_command cmd = {"understory serve", "[options]",
                             "Serves scenes over HTTP: see docs/api.md (or GET /openapi.json). The "
                             "token may also come from the environment variable UNDERSTORY_TOKEN.",
                             opts, sizeof opts / sizeof opts[0], NULL};
    int pr = cli_parse(&cmd, argc, argv);
    if (pr) {
        *exit_status = pr == 1 ? 0 : 2;
        return -1;
    }
    static char token_buf[TOKEN_MAX + 1];   /* lives as long as the server */
    *exit_status = 2;
    if (!(o->max_scene_cost >= 0 && o->max_scene_cost <= 1e6f)) {
        fprintf(stderr, "understory serve: --max-scene-cost: 0..1000000 (millions of units)\n");
        return -1;
    }
    if (!(o->asset_idle_s >= 0 && o->asset_idle_s <= 86400 * 365)) {
        fprintf(stderr, "understory serve: --asset-idle-s: 0..31536000 s\n");
        return -1;
    }
    if (!(o->header_timeout >= 0 && o->header_timeout <= 3600) ||
        !(o->body_timeout >= 0 && o->body_timeout <= 86400)) {
        fprintf(stderr, "understory serve: --header-timeout: 0..3600 s, --body-timeout: 0..86400 s\n");
        return -1;
    }
    if (o->token_file) {
        if (o->token) {
            fprintf(stderr, "understory serve: --token and --token-file exclude each other\n");
            return -1;
        }
        if (read_token_file(o->token_file, token_buf, sizeof token_buf))
            return -1;
        o->token = token_buf;
    } else if (!o->token) {
        const char *env = getenv("UNDERSTORY_TOKEN");
        if (env && env[0])
            o->token = env;
    }
    return 0;
}

int cmd_serve(int argc, char **argv)
{
    serve_opts o;
    int status = 0;
    if (serve_options(&o, argc, argv, &status))
        return status;

    /* Signals: SIGPIPE ignored (a client closing early must not kill us);
     * SIGINT/SIGTERM blocked here and so in every thread, taken by sigwait. */
    signal(SIGPIPE, SIG_IGN);
    /* Memory given back when freed (docs/api.md, Memory): blocks of 1 MiB
     * and more (framebuffers, grids, blobs) are mapped on their own rather
     * than from a heap that grows and does not shrink, and a handful of
     * arenas instead of one per thread (8 per core). */
    mallopt(M_MMAP_THRESHOLD, 1 << 20);
    mallopt(M_ARENA_MAX, 4);
    sigset_t stop_set;
    sigemptyset(&stop_set);
    sigaddset(&stop_set, SIGINT);
    sigaddset(&stop_set, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &stop_set, NULL);

    char err[UG_ERR_SIZE] = "";
    int rc = 1;
    const char *labels[SVC_MAX_ROUTE_LABELS];
    size_t nlabels = api_route_labels(labels, SVC_MAX_ROUTE_LABELS);
    svc_desc sd = {
        .store = {.spec = o.store, .data_dir = o.data_dir,
                  .max_count = {(size_t)o.max_maps, (size_t)o.max_recipes, (size_t)o.max_asset_files,
                                (size_t)o.max_packs},
                  .max_bytes = {o.max_map_bytes, 0, o.max_asset_bytes, 0}},
        .cache_bytes = (uint64_t)o.cache_mb << 20,
        .gen_threads = o.gen_threads,
        .gen_workers = o.gen_workers,
        .gen_queue = o.gen_queue,
        .gen_memory = (uint64_t)o.gen_memory_mb << 20,
        .max_scene_cost = (double)o.max_scene_cost * 1e6,
        .max_render_pixels = o.max_render_pixels,
        .textures = o.textures,
        .render_backend = o.render_backend,
        .render_threads = o.render_threads,
        .render_queue = o.render_queue,
        .route_labels = labels,
        .nroute_labels = nlabels,
        .asset_cache_bytes = (uint64_t)o.asset_cache_mb << 20,
        .asset_idle_s = o.asset_idle_s,
    };
    svc *s = svc_create(&sd, err);
    if (!s) {
        fprintf(stderr, "SERVE: %s\n", err);
        return 1;
    }
    api *a = api_create(&(api_desc){.svc = s, .web_root = o.web_root, .vendor_root = o.vendor_root});
    http_server *h = NULL;
    if (!a) {
        fprintf(stderr, "SERVE: out of memory\n");
        goto out;
    }
    /* Connections need file descriptors: take the hard limit, and keep the
     * connection limit within it (with room for the store, logs, GL). */
    struct rlimit rl;
    if (getrlimit(RLIMIT_NOFILE, &rl) == 0) {
        if (rl.rlim_cur < rl.rlim_max) {
            rl.rlim_cur = rl.rlim_max;
            setrlimit(RLIMIT_NOFILE, &rl);
            getrlimit(RLIMIT_NOFILE, &rl);
        }
        if (rl.rlim_cur != RLIM_INFINITY && (rlim_t)o.max_connections + 128 > rl.rlim_cur) {
            int fit = rl.rlim_cur > 256 ? (int)(rl.rlim_cur - 128) : 128;
            fprintf(stderr, "HTTP: %d connections need more file descriptors than the limit of %llu: "
                            "serving at most %d\n", o.max_connections, (unsigned long long)rl.rlim_cur, fit);
            o.max_connections = fit;
        }
    }
    int bound = 0;
    http_desc hd = {
        .host = o.host, .port = o.port, .threads = o.threads, .connection_timeout = o.connection_timeout,
        .max_connections = o.max_connections, .per_ip_connections = o.per_ip_connections,
        .head_timeout = o.header_timeout, .body_timeout = o.body_timeout,
        .connection_memory = (size_t)o.connection_memory,
        .upload_memory = (uint64_t)o.upload_memory_mb << 20,
        .token = o.token, .routes = api_routes, .nroutes = api_nroutes, .app = a,
        .on_done = api_on_done, .on_body_rejected = api_on_body_rejected, .log_requests = o.log_requests,
    };
    h = http_start(&hd, &bound, err);
    if (!h) {
        fprintf(stderr, "HTTP: %s\n", err);
        goto out;
    }
    api_set_http(a, h, (uint64_t)o.upload_memory_mb << 20);
    if (svc_start(s, err) != 0) {
        fprintf(stderr, "SERVE: %s\n", err);
        goto out;
    }
    char url[300];
    if (strchr(o.host, ':'))
        snprintf(url, sizeof url, "http://[%s]:%d", o.host, bound);
    else
        snprintf(url, sizeof url, "http://%s:%d", o.host, bound);
    fprintf(stderr, "HTTP: listening on %s (%d threads, cache %d MiB, store %s, %s, libmicrohttpd %s)\n",
            url, o.threads, o.cache_mb, o.store[0] ? o.store : "dir", UG_GENERATOR_VERSION,
            http_library_version());
    if (o.ready_file && write_ready_file(o.ready_file, url, err) != 0) {
        fprintf(stderr, "SERVE: %s\n", err);
        goto out;
    }
    int sig = 0;
    while (sigwait(&stop_set, &sig) != 0) {
    }
    fprintf(stderr, "HTTP: %s: no new connections, finishing %d request(s) in flight\n",
            sig == SIGINT ? "SIGINT" : "SIGTERM", http_inflight(h));
    rc = 0;
out:
    if (h)
        http_quiesce(h, rc == 0 ? o.shutdown_timeout : 0);
    /* Render threads finish their queued jobs (resuming those requests)
     * before the daemon closes what is left. */
    svc_stop(s);
    if (h) {
        if (rc == 0)
            http_settle(h, 2.0);
        http_stop(h);
        if (rc == 0)
            fprintf(stderr, "HTTP: stopped\n");
    }
    api_destroy(a);
    svc_destroy(s);
    return rc;
}
