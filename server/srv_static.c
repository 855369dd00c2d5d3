/* srv_static.c - web page files, vendored packages and renderer assets (srv_static.h). */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "srv_scene.h"
#include "srv_static.h"

/* Packages under --vendor-root (node_modules) served at /vendor/<pkg>/...
 * Add an entry here to expose another package to the web page. */
static const char *const vendor_allowlist[] = {
    "gl-matrix",
    NULL,
};

#define STATIC_MAX_FILE (32u << 20)

typedef struct asset_entry {
    const char *path;
    const uint8_t *data;
    size_t len;
    const char *type;
    char etag[40], etag_gz[48];
    struct MHD_Response *plain, *gz;
} asset_entry;

struct srv_static {
    char web_root[PATH_MAX];      /* realpath, "" when missing */
    char vendor_root[PATH_MAX];
    const ur_assets *assets;
    char assets_error[UG_ERR_SIZE];
    asset_entry *entries;
    size_t nentries;
    char *index_json;
    char index_etag[40];
};

static const struct {
    const char *ext, *type;
    int compress;
} types[] = {
    {".html", "text/html; charset=utf-8", 1},
    {".htm", "text/html; charset=utf-8", 1},
    {".js", "text/javascript; charset=utf-8", 1},
    {".mjs", "text/javascript; charset=utf-8", 1},
    {".cjs", "text/javascript; charset=utf-8", 1},
    {".css", "text/css; charset=utf-8", 1},
    {".json", "application/json", 1},
    {".map", "application/json", 1},
    {".txt", "text/plain; charset=utf-8", 1},
    {".md", "text/markdown; charset=utf-8", 1},
    {".svg", "image/svg+xml", 1},
    {".png", "image/png", 0},
    {".jpg", "image/jpeg", 0},
    {".jpeg", "image/jpeg", 0},
    {".ico", "image/x-icon", 0},
    {".wasm", "application/wasm", 1},
    {".obj", "text/plain; charset=utf-8", 1},
    {".vert", "text/plain; charset=utf-8", 1},
    {".frag", "text/plain; charset=utf-8", 1},
    {".glsl", "text/plain; charset=utf-8", 1},
    {".bin", "application/octet-stream", 1},
    {".f32", "application/octet-stream", 1},
};

static const char *type_of(const char *name, int *compress)
{
    const char *dot = strrchr(name, '.');
    if (dot)
        for (size_t i = 0; i < sizeof types / sizeof types[0]; i++)
            if (!strcasecmp(dot, types[i].ext)) {
                if (compress)
                    *compress = types[i].compress;
                return types[i].type;
            }
    if (compress)
        *compress = 1;
    return "application/octet-stream";
}

static void build_assets(srv_static *st)
{
    size_t n = ur_assets_count(st->assets);
    st->entries = calloc(n ? n : 1, sizeof *st->entries);
    if (!st->entries)
        return;
    cJSON *root = cJSON_CreateObject();
    cJSON *files = cJSON_AddArrayToObject(root, "files");
    for (size_t i = 0; i < n; i++) {
        const char *path = ur_assets_path(st->assets, i);
        asset_entry *a = &st->entries[st->nentries];
        const char *ctype = NULL;
        if (!path || ur_assets_file(st->assets, path, &a->data, &a->len, &ctype) != 0)
            continue;
        a->path = path;
        int compress = 0;
        const char *guess = type_of(path, &compress);
        a->type = ctype ? ctype : guess;
        srv_etag_of(a->data, a->len, a->etag);
        a->plain = MHD_create_response_from_buffer(a->len, (void *)a->data, MHD_RESPMEM_PERSISTENT);
        if (!a->plain)
            continue;
        int vary = 0;
        if (compress && a->len >= SRV_GZIP_MIN) {
            size_t zlen = 0;
            uint8_t *z = srv_gzip(a->data, a->len, 9, &zlen);
            if (z && zlen < a->len - a->len / 10) {
                a->gz = MHD_create_response_from_buffer_with_free_callback(zlen, z, free);
                if (!a->gz)
                    free(z);
            } else {
                free(z);
            }
            vary = 1;
        }
        char t[40];
        memcpy(t, a->etag, 40);
        t[33] = 0;
        snprintf(a->etag_gz, sizeof a->etag_gz, "%s-gz\"", t);
        struct MHD_Response *rs[2] = {a->plain, a->gz};
        for (int k = 0; k < 2; k++) {
            if (!rs[k])
                continue;
            srv_add_common_headers(rs[k]);
            MHD_add_response_header(rs[k], "Content-Type", a->type);
            MHD_add_response_header(rs[k], "Cache-Control", SRV_CC_SHORT);
            MHD_add_response_header(rs[k], "ETag", k ? a->etag_gz : a->etag);
            if (vary)
                MHD_add_response_header(rs[k], "Vary", "Accept-Encoding");
            if (k)
                MHD_add_response_header(rs[k], "Content-Encoding", "gzip");
        }
        cJSON *f = cJSON_CreateObject();
        cJSON_AddStringToObject(f, "path", path);
        char url[600];
        snprintf(url, sizeof url, "/assets/%s", path);
        cJSON_AddStringToObject(f, "url", url);
        cJSON_AddNumberToObject(f, "bytes", (double)a->len);
        cJSON_AddStringToObject(f, "content_type", a->type);
        cJSON_AddStringToObject(f, "etag", a->etag);
        cJSON_AddItemToArray(files, f);
        st->nentries++;
    }
    st->index_json = cJSON_Print(root);
    cJSON_Delete(root);
    if (st->index_json)
        srv_etag_of(st->index_json, strlen(st->index_json), st->index_etag);
}

srv_static *srv_static_create(const char *web_root, const char *vendor_root)
{
    srv_static *st = calloc(1, sizeof *st);
    if (!st)
        return NULL;
    if (!web_root || !realpath(web_root, st->web_root))
        st->web_root[0] = 0;
    if (!vendor_root || !realpath(vendor_root, st->vendor_root))
        st->vendor_root[0] = 0;
    if (!st->web_root[0])
        fprintf(stderr, "HTTP: web root %s not found: / and /web/ answer 404\n",
                web_root ? web_root : "(none)");
    snprintf(st->assets_error, sizeof st->assets_error, "assets unavailable");
    return st;
}

void srv_static_set_assets(srv_static *st, const ur_assets *assets, const char *assets_error)
{
    st->assets = assets;
    snprintf(st->assets_error, sizeof st->assets_error, "%s",
             assets_error && assets_error[0] ? assets_error : "assets unavailable");
    if (assets)
        build_assets(st);
}

void srv_static_destroy(srv_static *st)
{
    if (!st)
        return;
    for (size_t i = 0; i < st->nentries; i++) {
        if (st->entries[i].plain)
            MHD_destroy_response(st->entries[i].plain);
        if (st->entries[i].gz)
            MHD_destroy_response(st->entries[i].gz);
    }
    free(st->entries);
    free(st->index_json);
    free(st);
}

/* Serve root/<segs[first..]>; 404 for anything that is not a regular file
 * inside root. */
static enum MHD_Result serve_file(srv_request *r, const char *root, int first, const char *name)
{
    if (!root[0])
        return srv_reply_error(r, 404, NULL, "not found (no such directory on this server)");
    char rel[PATH_MAX];
    size_t o = 0;
    if (name) {
        o = (size_t)snprintf(rel, sizeof rel, "/%s", name);
    } else {
        for (int i = first; i < r->nsegs; i++) {
            if (r->segs[i][0] == '.')
                return srv_reply_error(r, 404, NULL, "not found");
            int n = snprintf(rel + o, sizeof rel - o, "/%s", r->segs[i]);
            if (n < 0 || (size_t)n >= sizeof rel - o)
                return srv_reply_error(r, 414, NULL, "path too long");
            o += (size_t)n;
        }
    }
    if (o == 0 || r->trailing_slash)
        return srv_reply_error(r, 404, NULL, "not found");
    char full[PATH_MAX * 2], real[PATH_MAX];
    snprintf(full, sizeof full, "%s%s", root, rel);
    if (!realpath(full, real))
        return srv_reply_error(r, 404, NULL, "not found");
    size_t rl = strlen(root);
    if (strncmp(real, root, rl) != 0 || (real[rl] != '/' && real[rl] != 0))
        return srv_reply_error(r, 404, NULL, "not found");
    int fd = open(real, O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
    if (fd < 0)
        return srv_reply_error(r, 404, NULL, "not found");
    struct stat sb;
    if (fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode)) {
        close(fd);
        return srv_reply_error(r, 404, NULL, "not found");
    }
    if ((uint64_t)sb.st_size > STATIC_MAX_FILE) {
        close(fd);
        return srv_reply_error(r, 500, NULL, "file too large to serve");
    }
    size_t len = (size_t)sb.st_size;
    uint8_t *buf = malloc(len ? len : 1);
    if (!buf) {
        close(fd);
        return srv_reply_error(r, 503, NULL, "out of memory");
    }
    size_t got = 0;
    while (got < len) {
        ssize_t n = read(fd, buf + got, len - got);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0)
            break;
        got += (size_t)n;
    }
    close(fd);
    if (got != len) {
        free(buf);
        return srv_reply_error(r, 500, NULL, "read error");
    }
    char etag[40];
    srv_etag_of(buf, len, etag);
    int compress = 0;
    const char *type = type_of(real, &compress);
    return srv_reply_body(r, 200, type, buf, len, SRV_BODY_FREE, etag, SRV_CC_SHORT, compress);
}

static enum MHD_Result serve_asset(srv_request *r, srv_static *st)
{
    if (!st->assets)
        return srv_reply_error(r, 503, "assets_unavailable", "%s", st->assets_error);
    if (r->nsegs == 2 && !strcmp(r->segs[1], "index.json")) {
        if (!st->index_json)
            return srv_reply_error(r, 500, NULL, "out of memory");
        return srv_reply_body(r, 200, "application/json", st->index_json, strlen(st->index_json),
                              SRV_BODY_STATIC, st->index_etag, SRV_CC_SHORT, 1);
    }
    char path[PATH_MAX];
    size_t o = 0;
    for (int i = 1; i < r->nsegs; i++) {
        int n = snprintf(path + o, sizeof path - o, "%s%s", i > 1 ? "/" : "", r->segs[i]);
        if (n < 0 || (size_t)n >= sizeof path - o)
            return srv_reply_error(r, 414, NULL, "path too long");
        o += (size_t)n;
    }
    if (o == 0 || r->trailing_slash)
        return srv_reply_error(r, 404, NULL, "not found");
    for (size_t i = 0; i < st->nentries; i++) {
        asset_entry *a = &st->entries[i];
        if (strcmp(a->path, path))
            continue;
        if (srv_etag_matches(r, a->etag) || srv_etag_matches(r, a->etag_gz)) {
            int gz = a->gz && srv_accepts_gzip(r);
            return srv_reply_not_modified(r, gz ? a->etag_gz : a->etag, SRV_CC_SHORT, a->gz != NULL);
        }
        if (a->gz && r->method != SRV_HEAD && srv_accepts_gzip(r))
            return srv_reply_response(r, 200, a->gz);
        return srv_reply_response(r, 200, a->plain);
    }
    return srv_reply_error(r, 404, NULL, "no asset '%.200s' (see /assets/index.json)", path);
}

enum MHD_Result srv_static_handle(srv_request *r)
{
    srv_static *st = r->srv->statics;
    if (r->method != SRV_GET && r->method != SRV_HEAD)
        return srv_reply_method(r, "GET, HEAD, OPTIONS");
    switch (r->route) {
    case SRV_ROUTE_ROOT:
        return serve_file(r, st->web_root, 0, "index.html");
    case SRV_ROUTE_WEB:
        return serve_file(r, st->web_root, 1, NULL);
    case SRV_ROUTE_VENDOR: {
        if (r->nsegs < 3)
            return srv_reply_error(r, 404, NULL, "not found");
        for (const char *const *p = vendor_allowlist; *p; p++) {
            if (strcmp(*p, r->segs[1]))
                continue;
            char root[PATH_MAX * 2], real[PATH_MAX];
            if (!st->vendor_root[0])
                return srv_reply_error(r, 404, NULL, "not found (no vendor directory)");
            snprintf(root, sizeof root, "%s/%s", st->vendor_root, *p);
            if (!realpath(root, real))
                return srv_reply_error(r, 404, NULL, "package '%s' is not installed", *p);
            return serve_file(r, real, 2, NULL);
        }
        return srv_reply_error(r, 404, NULL, "package '%.100s' is not served", r->segs[1]);
    }
    case SRV_ROUTE_ASSETS:
        return serve_asset(r, st);
    default:
        return srv_reply_error(r, 404, NULL, "not found");
    }
}
