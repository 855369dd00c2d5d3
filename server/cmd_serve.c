/* cmd_serve.c - `understory serve`: wires the store, cache, metrics, assets,
 * render threads and the HTTP daemon together, then waits for SIGINT/SIGTERM
 * and shuts down gracefully (stop accepting, finish requests, exit 0).
 *
 * Start-up order: store, cache and HTTP first (the ready file is written as
 * soon as connections are accepted), then assets and render contexts on a
 * background thread (seconds: textures are generated, GL contexts made);
 * requests that need those wait suspended until it ends (srv_api.c). */
#include <errno.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "commands.h"
#include "srv_fs.h"
#include "srv_http.h"
#include "srv_render.h"
#include "srv_static.h"

static int write_ready_file(const char *path, const char *url, char *err)
{
    char tmp[4200], line[512];
    snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid());
    int n = snprintf(line, sizeof line, "%s\n", url);
    if (n < 0 || (size_t)n >= sizeof line) {
        snprintf(err, UG_ERR_SIZE, "cannot write %.200s: URL too long", path);
        return -1;
    }
    char e[UG_ERR_SIZE - 32];
    if (srv_write_file_atomic(path, tmp, line, (size_t)n, 0, e, sizeof e) != 0) {
        snprintf(err, UG_ERR_SIZE, "ready file: %s", e);
        return -1;
    }
    return 0;
}

/* Background: assets, then render threads (which need them). */
static void *init_main(void *arg)
{
    srv_server *s = arg;
    ur_assets_desc ad = {.texture_dir = s->cfg.textures};
    double t0 = srv_now();
    ur_assets *assets = ur_assets_create(&ad, s->assets_error);
    double t_assets = srv_now() - t0;
    if (!assets) {
        if (!s->assets_error[0])
            snprintf(s->assets_error, sizeof s->assets_error, "unknown error");
        fprintf(stderr, "ASSETS: unavailable (%s): /assets/ answers 503, rendering is off\n",
                s->assets_error);
    } else {
        fprintf(stderr, "ASSETS: %zu files in %.0f ms\n", ur_assets_count(assets), t_assets * 1e3);
    }
    s->assets = assets;
    srv_static_set_assets(s->statics, assets, s->assets_error);

    srv_render_desc rd = {
        .backend = s->cfg.render_backend,
        .threads = s->cfg.render_threads,
        .queue = s->cfg.render_queue,
        .assets = assets,
        .metrics = s->metrics,
    };
    t0 = srv_now();
    s->render = srv_render_create(&rd);
    if (srv_render_available(s->render))
        fprintf(stderr, "RENDER: %d thread(s) on %s, queue %d, started in %.0f ms\n",
                srv_render_available(s->render), srv_render_backend(s->render), s->cfg.render_queue,
                (srv_now() - t0) * 1e3);
    else
        fprintf(stderr, "RENDER: unavailable (%s): render.png answers 503\n",
                srv_render_error(s->render));
    srv_server_init_finished(s);
    return NULL;
}

int cmd_serve(int argc, char **argv)
{
    static srv_server s;   /* large; one per process */
    memset(&s, 0, sizeof s);
    srv_config_defaults(&s.cfg);
    int pr = srv_config_parse(&s.cfg, argc, argv);
    if (pr == 1)
        return 0;
    if (pr != 0)
        return 2;

    /* Signals: SIGPIPE ignored (a client closing early must not kill us);
     * SIGINT/SIGTERM blocked here and so in every thread, taken by sigwait. */
    signal(SIGPIPE, SIG_IGN);
    sigset_t stop_set;
    sigemptyset(&stop_set);
    sigaddset(&stop_set, SIGINT);
    sigaddset(&stop_set, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &stop_set, NULL);

    char err[UG_ERR_SIZE] = "";
    int rc = 1;
    int init_started = 0, http_started = 0;
    pthread_t init_tid;
    s.started = srv_now();
    atomic_init(&s.inflight, 0);
    atomic_init(&s.stopping, 0);
    atomic_init(&s.init_done, 0);
    pthread_mutex_init(&s.init_lock, NULL);
    pthread_mutex_init(&s.render_lock, NULL);

    /* Built-in defaults. */
    s.default_map_png = ug_default_map_png(&s.default_map_len);
    if (!s.default_map_png ||
        ug_png_decode(s.default_map_png, s.default_map_len, &s.default_map, err) != UG_OK) {
        fprintf(stderr, "SERVE: the built-in default map does not decode: %s\n", err);
        return 1;
    }
    ug_sha256_hex(s.default_map_png, s.default_map_len, s.default_map_id);
    ug_recipe_default(&s.default_recipe);
    ug_recipe_id(&s.default_recipe, s.default_recipe_id);
    s.default_recipe_json = ug_recipe_to_json(&s.default_recipe, 0);
    if (!s.default_recipe_json) {
        fprintf(stderr, "SERVE: out of memory\n");
        goto out;
    }

    srv_store_desc sd = {
        .spec = s.cfg.store,
        .data_dir = s.cfg.data_dir,
        .max_count = {s.cfg.max_maps, s.cfg.max_recipes},
        .max_bytes = {s.cfg.max_map_bytes, 0},
    };
    s.store = srv_store_open(&sd, err);
    if (!s.store) {
        fprintf(stderr, "STORE: %s\n", err);
        goto out;
    }
    s.cache = srv_cache_create(s.cfg.cache_mb << 20);
    s.metrics = srv_metrics_create();
    s.statics = srv_static_create(s.cfg.web_root, s.cfg.vendor_root);
    if (!s.cache || !s.metrics || !s.statics) {
        fprintf(stderr, "SERVE: out of memory\n");
        goto out;
    }

    srv_api_init(&s);
    int port = 0;
    if (srv_http_start(&s, &port, err) != 0) {
        fprintf(stderr, "HTTP: %s\n", err);
        goto out;
    }
    http_started = 1;
    if (pthread_create(&init_tid, NULL, init_main, &s) != 0) {
        fprintf(stderr, "SERVE: cannot start the initialisation thread\n");
        goto out;
    }
    init_started = 1;
    char url[300];
    if (strchr(s.cfg.host, ':'))
        snprintf(url, sizeof url, "http://[%s]:%d", s.cfg.host, port);
    else
        snprintf(url, sizeof url, "http://%s:%d", s.cfg.host, port);
    fprintf(stderr, "HTTP: listening on %s (%d threads, cache %llu MiB, store %s, %s)\n", url,
            s.cfg.threads, (unsigned long long)s.cfg.cache_mb, srv_store_backend(s.store),
            UG_GENERATOR_VERSION);
    if (s.cfg.ready_file && write_ready_file(s.cfg.ready_file, url, err) != 0) {
        fprintf(stderr, "SERVE: %s\n", err);
        goto out;
    }

    int sig = 0;
    while (sigwait(&stop_set, &sig) != 0) {
    }
    fprintf(stderr, "HTTP: %s: no new connections, finishing %d request(s) in flight\n",
            sig == SIGINT ? "SIGINT" : "SIGTERM", atomic_load(&s.inflight));
    rc = 0;
out:
    if (init_started)
        pthread_join(init_tid, NULL);   /* parked requests are resumed when it ends */
    if (http_started)
        srv_http_quiesce(&s, rc == 0 ? s.cfg.shutdown_timeout : 0);
    /* Render threads finish their queued jobs (resuming those connections)
     * before the daemon closes what is left. */
    srv_render_stop(s.render);
    if (http_started) {
        if (rc == 0)
            srv_http_settle(&s, 2.0);
        srv_http_stop(&s);
        if (rc == 0)
            fprintf(stderr, "HTTP: stopped\n");
    }
    srv_render_destroy(s.render);
    srv_static_destroy(s.statics);
    ur_assets_destroy((ur_assets *)s.assets);
    srv_cache_destroy(s.cache);
    srv_metrics_destroy(s.metrics);
    srv_store_close(s.store);
    free(s.default_recipe_json);
    ug_image_free(&s.default_map);
    pthread_mutex_destroy(&s.init_lock);
    pthread_mutex_destroy(&s.render_lock);
    return rc;
}
