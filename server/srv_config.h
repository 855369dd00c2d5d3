/*
 * srv_config.h - options of `understory serve`. Zero/NULL fields mean the
 * documented default (srv_config_defaults fills them explicitly).
 */
#ifndef SRV_CONFIG_H
#define SRV_CONFIG_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

typedef struct srv_config {
    const char *host;            /* --host, default "127.0.0.1" */
    int port;                    /* --port, default 8080; 0 = any free port */
    const char *ready_file;      /* --ready-file, default none */
    const char *data_dir;        /* --data, default "./data" */
    int threads;                 /* --threads, HTTP worker threads, default 4 */
    uint64_t cache_mb;           /* --cache-mb, default 256 */
    const char *token;           /* --token, default none (POSTs open) */
    const char *store;           /* --store, default "" (the data directory) */
    const char *render_backend;  /* --render-backend, default "auto" */
    int render_threads;          /* --render-threads, default 1 */
    int render_queue;            /* --render-queue, default 8 */
    const char *textures;        /* --textures, default none (generated) */
    const char *web_root;        /* --web-root, default <source>/web */
    const char *vendor_root;     /* --vendor-root, default <source>/node_modules */
    size_t max_maps;             /* --max-maps, default 10000 (0 = unlimited) */
    uint64_t max_map_bytes;      /* --max-map-bytes, default 1 GiB (0 = unlimited) */
    size_t max_recipes;          /* --max-recipes, default 10000 */
    int max_connections;         /* --max-connections, default 1024 */
    int connection_timeout;      /* --connection-timeout seconds, default 30 */
    size_t connection_memory;    /* --connection-memory bytes, default 131072 */
    int gen_threads;             /* --gen-threads, default 1 */
    int shutdown_timeout;        /* --shutdown-timeout seconds, default 10 */
    int log_requests;            /* --log-requests, default off */
} srv_config;

void srv_config_defaults(srv_config *c);
/* Parse argv (argv[0] = "serve"). Returns 0 ok, 1 when --help was printed,
 * 2 on a usage error (message printed to stderr). */
int srv_config_parse(srv_config *c, int argc, char **argv);
void srv_config_usage(FILE *f);

#endif
