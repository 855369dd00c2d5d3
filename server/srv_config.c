/* srv_config.c - command-line options of `understory serve`. */
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "srv_config.h"
#include "ug.h"

#ifndef UNDERSTORY_SOURCE_DIR
#define UNDERSTORY_SOURCE_DIR "."
#endif

void srv_config_defaults(srv_config *c)
{
    memset(c, 0, sizeof *c);
    c->host = "127.0.0.1";
    c->port = 8080;
    c->data_dir = "./data";
    c->threads = 4;
    c->cache_mb = 256;
    c->store = "";
    c->render_backend = "auto";
    c->render_threads = 1;
    c->render_queue = 8;
    c->web_root = UNDERSTORY_SOURCE_DIR "/web";
    c->vendor_root = UNDERSTORY_SOURCE_DIR "/node_modules";
    c->max_maps = 10000;
    c->max_map_bytes = 1ull << 30;
    c->max_recipes = 10000;
    c->max_connections = 1024;
    c->connection_timeout = 30;
    c->connection_memory = 128u << 10;
    c->gen_threads = 1;
    c->shutdown_timeout = 10;
}

void srv_config_usage(FILE *f)
{
    fprintf(f,
        "usage: understory serve [options]          (%s)\n"
        "\n"
        "Serves scenes over HTTP: see docs/api.md (or GET /openapi.json).\n"
        "\n"
        "options (default in brackets):\n"
        "  --host ADDR             listen address [127.0.0.1]\n"
        "  --port N                TCP port, 0 = any free port [8080]\n"
        "  --ready-file FILE       once listening, write \"http://HOST:PORT\\n\" to FILE (atomically)\n"
        "  --data DIR              data directory for uploaded maps and recipes [./data]\n"
        "  --store SPEC            store backend: empty = the data directory, or\n"
        "                          redis://HOST:PORT[/DB] [empty]\n"
        "  --threads N             HTTP worker threads (1..256) [4]\n"
        "  --cache-mb N            scene/blob/render cache size in MiB (0..1048576) [256]\n"
        "  --token T               require \"Authorization: Bearer T\" on POST [none]\n"
        "  --max-maps N            quota: stored maps, 0 = unlimited [10000]\n"
        "  --max-map-bytes N       quota: total bytes of stored maps (K/M/G suffix), 0 = unlimited [1G]\n"
        "  --max-recipes N         quota: stored recipes, 0 = unlimited [10000]\n"
        "  --render-backend B      auto|egl-device|egl-surfaceless|osmesa|none [auto]\n"
        "  --render-threads N      render threads, one GL context each (0..16) [1]\n"
        "  --render-queue N        render jobs waiting before 503 (1..1024) [8]\n"
        "  --textures DIR          texture overrides (PNG files by name, docs/assets.md) [none]\n"
        "  --web-root DIR          files for / and /web/ [%s/web]\n"
        "  --vendor-root DIR       node_modules for /vendor/ [%s/node_modules]\n"
        "  --gen-threads N         threads per scene generation (1..64) [1]\n"
        "  --max-connections N     simultaneous connections (1..65536) [1024]\n"
        "  --connection-timeout S  idle connection timeout, seconds (1..3600) [30]\n"
        "  --connection-memory N   per-connection memory limit, bytes (K/M suffix) [128K]\n"
        "  --shutdown-timeout S    on SIGINT/SIGTERM, wait this long for requests in flight [10]\n"
        "  --log-requests          log one line per request to stderr\n"
        "  --help                  this text\n",
        UG_GENERATOR_VERSION, UNDERSTORY_SOURCE_DIR, UNDERSTORY_SOURCE_DIR);
}

/* Unsigned integer with an optional K/M/G suffix (powers of 1024). */
static int parse_u64(const char *s, uint64_t lo, uint64_t hi, int suffix, uint64_t *out)
{
    if (!s || !*s || *s < '0' || *s > '9')
        return -1;
    errno = 0;
    char *end;
    unsigned long long v = strtoull(s, &end, 10);
    if (errno)
        return -1;
    if (suffix && *end) {
        unsigned shift = 0;
        switch (*end) {
        case 'k': case 'K': shift = 10; break;
        case 'm': case 'M': shift = 20; break;
        case 'g': case 'G': shift = 30; break;
        default: return -1;
        }
        if (v > (~0ull >> shift))
            return -1;
        v <<= shift;
        end++;
    }
    if (*end || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

static int bad(const char *opt, const char *val, const char *what)
{
    fprintf(stderr, "understory serve: %s '%s': expected %s (see --help)\n", opt, val, what);
    return 2;
}

int srv_config_parse(srv_config *c, int argc, char **argv)
{
    for (int i = 1; i < argc; i++) {
        char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            srv_config_usage(stdout);
            return 1;
        }
        if (!strcmp(a, "--log-requests")) {
            c->log_requests = 1;
            continue;
        }
        if (strncmp(a, "--", 2) != 0) {
            fprintf(stderr, "understory serve: unexpected argument '%s' (see --help)\n", a);
            return 2;
        }
        char name[64];
        const char *val;
        const char *eq = strchr(a, '=');
        if (eq) {
            size_t n = (size_t)(eq - a);
            if (n >= sizeof name)
                n = sizeof name - 1;
            memcpy(name, a, n);
            name[n] = 0;
            val = eq + 1;
        } else {
            snprintf(name, sizeof name, "%s", a);
            if (i + 1 >= argc) {
                fprintf(stderr, "understory serve: %s needs a value (see --help)\n", name);
                return 2;
            }
            val = argv[++i];
        }
        uint64_t v;
        if (!strcmp(name, "--host")) {
            c->host = val;
        } else if (!strcmp(name, "--port")) {
            if (parse_u64(val, 0, 65535, 0, &v)) return bad(name, val, "0..65535");
            c->port = (int)v;
        } else if (!strcmp(name, "--ready-file")) {
            c->ready_file = val;
        } else if (!strcmp(name, "--data")) {
            c->data_dir = val;
        } else if (!strcmp(name, "--store")) {
            c->store = val;
        } else if (!strcmp(name, "--threads")) {
            if (parse_u64(val, 1, 256, 0, &v)) return bad(name, val, "1..256");
            c->threads = (int)v;
        } else if (!strcmp(name, "--cache-mb")) {
            if (parse_u64(val, 0, 1u << 20, 0, &v)) return bad(name, val, "0..1048576");
            c->cache_mb = v;
        } else if (!strcmp(name, "--token")) {
            if (!val[0]) return bad(name, val, "a non-empty token");
            c->token = val;
        } else if (!strcmp(name, "--max-maps")) {
            if (parse_u64(val, 0, 100000000, 0, &v)) return bad(name, val, "0..100000000");
            c->max_maps = (size_t)v;
        } else if (!strcmp(name, "--max-map-bytes")) {
            if (parse_u64(val, 0, 1ull << 50, 1, &v)) return bad(name, val, "bytes, K/M/G suffix");
            c->max_map_bytes = v;
        } else if (!strcmp(name, "--max-recipes")) {
            if (parse_u64(val, 0, 100000000, 0, &v)) return bad(name, val, "0..100000000");
            c->max_recipes = (size_t)v;
        } else if (!strcmp(name, "--render-backend")) {
            if (strcmp(val, "auto") && strcmp(val, "egl-device") && strcmp(val, "egl-surfaceless") &&
                strcmp(val, "osmesa") && strcmp(val, "none"))
                return bad(name, val, "auto|egl-device|egl-surfaceless|osmesa|none");
            c->render_backend = val;
        } else if (!strcmp(name, "--render-threads")) {
            if (parse_u64(val, 0, 16, 0, &v)) return bad(name, val, "0..16");
            c->render_threads = (int)v;
        } else if (!strcmp(name, "--render-queue")) {
            if (parse_u64(val, 1, 1024, 0, &v)) return bad(name, val, "1..1024");
            c->render_queue = (int)v;
        } else if (!strcmp(name, "--textures")) {
            c->textures = val;
        } else if (!strcmp(name, "--web-root")) {
            c->web_root = val;
        } else if (!strcmp(name, "--vendor-root")) {
            c->vendor_root = val;
        } else if (!strcmp(name, "--gen-threads")) {
            if (parse_u64(val, 1, 64, 0, &v)) return bad(name, val, "1..64");
            c->gen_threads = (int)v;
        } else if (!strcmp(name, "--max-connections")) {
            if (parse_u64(val, 1, 65536, 0, &v)) return bad(name, val, "1..65536");
            c->max_connections = (int)v;
        } else if (!strcmp(name, "--connection-timeout")) {
            if (parse_u64(val, 1, 3600, 0, &v)) return bad(name, val, "1..3600");
            c->connection_timeout = (int)v;
        } else if (!strcmp(name, "--connection-memory")) {
            if (parse_u64(val, 8192, 64u << 20, 1, &v)) return bad(name, val, "8K..64M");
            c->connection_memory = (size_t)v;
        } else if (!strcmp(name, "--shutdown-timeout")) {
            if (parse_u64(val, 0, 3600, 0, &v)) return bad(name, val, "0..3600");
            c->shutdown_timeout = (int)v;
        } else {
            fprintf(stderr, "understory serve: unknown option '%s' (see --help)\n", name);
            return 2;
        }
    }
    return 0;
}
