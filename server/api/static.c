/* static.c - files for the web page: GET /, /web/<path>, /vendor/<pkg>/<path>
 * (node_modules packages on an allowlist) and the renderer's assets
 * (/assets/index.json, /assets/<path> from ur_assets) (api.h).
 *
 * Paths arrive as decoded segments already free of "", ".", "..", '/', NUL
 * and control characters (http_parse.h); here a file must also resolve
 * (realpath) inside its root, be a regular file, and not be hidden (no
 * segment starting with '.'). Every file gets a strong ETag (SHA-256 of its
 * bytes) and "Cache-Control: public, max-age=60". */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <pthread.h>

#include <cjson/cJSON.h>

#include "api.h"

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
    uint8_t *gz;                  /* gzip form, NULL when it does not pay */
    size_t gz_len;
    int vary;
} asset_entry;

struct api_static {
    char web_root[PATH_MAX];      /* realpath, "" when missing */
    char vendor_root[PATH_MAX];
    pthread_mutex_t lock;         /* building the asset index, once */
    int built;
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

static void build_assets(api_static *st, const ur_assets *assets)
{
    size_t n = ur_assets_count(assets);
    st->entries = calloc(n ? n : 1, sizeof *st->entries);
    if (!st->entries)
        return;
    cJSON *root = cJSON_CreateObject();
    cJSON *files = cJSON_AddArrayToObject(root, "files");
    for (size_t i = 0; i < n; i++) {
        const char *path = ur_assets_path(assets, i);
        asset_entry *a = &st->entries[st->nentries];
        const char *ctype = NULL;
        if (!path || ur_assets_file(assets, path, &a->data, &a->len, &ctype) != 0)
            continue;
        a->path = path;
        int compress = 0;
        const char *guess = type_of(path, &compress);
        a->type = ctype ? ctype : guess;
        http_etag_of(a->data, a->len, a->etag);
        if (compress && a->len >= HTTP_GZIP_MIN) {
            size_t zlen = 0;
            uint8_t *z = ug_gzip(a->data, a->len, 9, &zlen);
            if (z && zlen < a->len - a->len / 10) {
                a->gz = z;
                a->gz_len = zlen;
            } else {
                free(z);
            }
            a->vary = 1;
        }
        http_etag_gz(a->etag, a->etag_gz);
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
        http_etag_of(st->index_json, strlen(st->index_json), st->index_etag);
}

api_static *api_static_create(const char *web_root, const char *vendor_root)
{
    api_static *st = calloc(1, sizeof *st);
    if (!st)
        return NULL;
    pthread_mutex_init(&st->lock, NULL);
    if (!web_root || !realpath(web_root, st->web_root))
        st->web_root[0] = 0;
    if (!vendor_root || !realpath(vendor_root, st->vendor_root))
        st->vendor_root[0] = 0;
    if (!st->web_root[0])
        fprintf(stderr, "HTTP: warning: web root %s not found: / and /web/ answer 404\n",
                web_root ? web_root : "(none)");
    /* What the page cannot start without (web/index.html and its import
     * map): say so at start rather than leave a blank page. */
    static const struct {
        int vendor;
        const char *rel, *hint;
    } needs[] = {
        {0, "index.html", "/ answers 404"},
        {0, "js/main.js", "the page cannot start"},
        {1, "gl-matrix/esm/index.js", "the page cannot load its modules (run `npm ci`)"},
    };
    for (size_t i = 0; i < sizeof needs / sizeof needs[0]; i++) {
        const char *root = needs[i].vendor ? st->vendor_root : st->web_root;
        char path[PATH_MAX + 64];
        struct stat sb;
        if (!root[0] && !needs[i].vendor)
            continue;   /* said above */
        snprintf(path, sizeof path, "%s/%s", root, needs[i].rel);
        if (!root[0] || stat(path, &sb) != 0 || !S_ISREG(sb.st_mode))
            fprintf(stderr, "HTTP: warning: %s root %s lacks %s: %s\n", needs[i].vendor ? "vendor" : "web",
                    root[0] ? root : (vendor_root ? vendor_root : "(none)"), needs[i].rel, needs[i].hint);
    }
    return st;
}

void api_static_destroy(api_static *st)
{
    if (!st)
        return;
    for (size_t i = 0; i < st->nentries; i++)
        free(st->entries[i].gz);
    free(st->entries);
    free(st->index_json);
    pthread_mutex_destroy(&st->lock);
    free(st);
}

/* Serve root/rel (rel: '/'-joined decoded segments); 404 for anything that
 * is not a regular, visible file inside root. */
static http_outcome serve_file(http_req *r, const char *root, const char *rel)
{
    if (!root[0])
        return http_reply_error(r, 404, NULL, "not found (no such directory on this server)");
    if (!rel || !rel[0] || rel[0] == '.' || strstr(rel, "/."))
        return http_reply_error(r, 404, NULL, "not found");
    char full[PATH_MAX * 2], real[PATH_MAX];
    int n = snprintf(full, sizeof full, "%s/%s", root, rel);
    if (n < 0 || (size_t)n >= PATH_MAX)
        return http_reply_error(r, 414, "uri_too_long", "path too long");
    if (!realpath(full, real))
        return http_reply_error(r, 404, NULL, "not found");
    size_t rl = strlen(root);
    if (strncmp(real, root, rl) != 0 || (real[rl] != '/' && real[rl] != 0))
        return http_reply_error(r, 404, NULL, "not found");
    /* O_NONBLOCK: a FIFO (or device) under the root must not block a worker
     * in open(); only regular files are served. */
    int fd = open(real, O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
    if (fd < 0)
        return http_reply_error(r, 404, NULL, "not found");
    struct stat sb;
    if (fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode)) {
        close(fd);
        return http_reply_error(r, 404, NULL, "not found");
    }
    if ((uint64_t)sb.st_size > STATIC_MAX_FILE) {
        close(fd);
        return http_reply_error(r, 500, NULL, "file too large to serve");
    }
    size_t len = (size_t)sb.st_size;
    uint8_t *buf = malloc(len ? len : 1);
    if (!buf) {
        close(fd);
        return http_reply_error(r, 503, NULL, "out of memory");
    }
    size_t got = 0;
    while (got < len) {
        ssize_t k = read(fd, buf + got, len - got);
        if (k < 0 && errno == EINTR)
            continue;
        if (k <= 0)
            break;
        got += (size_t)k;
    }
    close(fd);
    if (got != len) {
        free(buf);
        return http_reply_error(r, 500, NULL, "read error");
    }
    char etag[40];
    http_etag_of(buf, len, etag);
    int compress = 0;
    const char *type = type_of(real, &compress);
    return http_reply(r, 200, &(http_body){.type = type, .data = buf, .len = len,
                                           .mem = HTTP_MEM_FREE, .etag = etag,
                                           .cache_control = API_CC_SHORT, .compress = compress});
}

http_outcome api_static_file(http_req *r)
{
    api_static *st = api_statics(r);
    switch (*(const int *)http_route_arg(r)) {
    case API_STATIC_ROOT:
        return serve_file(r, st->web_root, "index.html");
    case API_STATIC_WEB:
        return serve_file(r, st->web_root, http_param(r, "path"));
    default: {
        const char *pkg = http_param(r, "package");
        for (const char *const *p = vendor_allowlist; *p; p++) {
            if (strcmp(*p, pkg))
                continue;
            char root[PATH_MAX * 2], real[PATH_MAX];
            if (!st->vendor_root[0])
                return http_reply_error(r, 404, NULL, "not found (no vendor directory)");
            snprintf(root, sizeof root, "%s/%s", st->vendor_root, *p);
            if (!realpath(root, real))
                return http_reply_error(r, 404, NULL, "package '%s' is not installed", *p);
            return serve_file(r, real, http_param(r, "path"));
        }
        return http_reply_error(r, 404, NULL, "package '%.100s' is not served", pkg);
    }
    }
}

static http_outcome serve_asset(http_req *r)
{
    api_static *st = api_statics(r);
    const char *why = NULL;
    const ur_assets *assets = svc_assets(api_svc(r), &why);
    if (!assets)
        return http_reply_error(r, 503, "assets_unavailable", "%s", why && why[0] ? why : "assets unavailable");
    pthread_mutex_lock(&st->lock);
    if (!st->built) {
        build_assets(st, assets);
        st->built = 1;
    }
    pthread_mutex_unlock(&st->lock);
    const char *path = http_param(r, "path");
    if (!path) {   /* /assets/index.json */
        if (!st->index_json)
            return http_reply_error(r, 503, NULL, "out of memory");
        return http_reply(r, 200, &(http_body){.type = "application/json", .data = st->index_json,
                                               .len = strlen(st->index_json),
                                               .etag = st->index_etag,
                                               .cache_control = API_CC_SHORT, .compress = 1});
    }
    for (size_t i = 0; i < st->nentries; i++) {
        asset_entry *a = &st->entries[i];
        if (strcmp(a->path, path))
            continue;
        int gz = a->gz && http_accepts_gzip(r);
        if (http_etag_matches(r, a->etag) || http_etag_matches(r, a->etag_gz))
            return http_reply_not_modified(r, gz ? a->etag_gz : a->etag, API_CC_SHORT, a->vary);
        return http_reply(r, 200, &(http_body){.type = a->type, .data = gz ? a->gz : a->data,
                                               .len = gz ? a->gz_len : a->len,
                                               .etag = gz ? a->etag_gz : a->etag,
                                               .cache_control = API_CC_SHORT, .vary = a->vary,
                                               .encoding = gz ? "gzip" : NULL});
    }
    return http_reply_error(r, 404, NULL, "no asset '%.200s' (see /assets/index.json)", path);
}

http_outcome api_asset(http_req *r)
{
    /* The assets are made by the service's background start. */
    return api_after_start(r, serve_asset);
}
