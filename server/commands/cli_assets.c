/* cli_assets.c - an asset pack from local files (cli_assets.h). */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "cli_assets.h"
#include "ur_image.h"

#define CLI_ASSET_MAX_FILES 4096   /* files of DIR looked at */

typedef struct dir_index {
    char (*id)[65];
    char **path;
    size_t n;
} dir_index;

static void index_free(dir_index *x)
{
    for (size_t i = 0; i < x->n; i++) free(x->path[i]);
    free(x->path);
    free(x->id);
}

/* The SHA-256 of every regular file of dir up to the asset file limit. */
static int index_dir(const char *prog, const char *dir, dir_index *x)
{
    memset(x, 0, sizeof *x);
    DIR *d = opendir(dir);
    if (!d) {
        fprintf(stderr, "%s: --asset-dir %s: cannot open it\n", prog, dir);
        return -1;
    }
    x->id = calloc(CLI_ASSET_MAX_FILES, sizeof *x->id);
    x->path = calloc(CLI_ASSET_MAX_FILES, sizeof *x->path);
    if (!x->id || !x->path) {
        closedir(d);
        index_free(x);
        fprintf(stderr, "%s: out of memory\n", prog);
        return -1;
    }
    struct dirent *e;
    while ((e = readdir(d)) && x->n < CLI_ASSET_MAX_FILES) {
        if (e->d_name[0] == '.') continue;
        size_t pl = strlen(dir) + strlen(e->d_name) + 2;
        char *p = malloc(pl);
        if (!p) break;
        snprintf(p, pl, "%s/%s", dir, e->d_name);
        struct stat st;
        if (stat(p, &st) || !S_ISREG(st.st_mode) || st.st_size <= 0 || (uint64_t)st.st_size > UR_IMAGE_MAX_BYTES) {
            free(p);
            continue;
        }
        FILE *f = fopen(p, "rb");
        uint8_t *buf = f ? malloc((size_t)st.st_size) : NULL;
        size_t got = buf ? fread(buf, 1, (size_t)st.st_size, f) : 0;
        if (f) fclose(f);
        if (!buf || got != (size_t)st.st_size) {
            free(buf);
            free(p);
            continue;
        }
        ug_sha256_hex(buf, got, x->id[x->n]);
        free(buf);
        x->path[x->n++] = p;
    }
    closedir(d);
    return 0;
}

typedef struct fetch_ctx {
    const char *prog;
    dir_index *index;
} fetch_ctx;

static int fetch_file(void *user, const char *id, uint8_t **data, size_t *len, char *err)
{
    const fetch_ctx *c = user;
    for (size_t i = 0; i < c->index->n; i++) {
        if (strcmp(c->index->id[i], id)) continue;
        FILE *f = fopen(c->index->path[i], "rb");
        uint8_t *buf = f ? malloc(UR_IMAGE_MAX_BYTES) : NULL;
        size_t got = buf ? fread(buf, 1, UR_IMAGE_MAX_BYTES, f) : 0;
        if (f) fclose(f);
        if (!buf || !got) {
            free(buf);
            ug_errf(err, "cannot read %.200s", c->index->path[i]);
            return -1;
        }
        char again[65];
        ug_sha256_hex(buf, got, again);
        if (strcmp(again, id)) {   /* changed since it was indexed */
            free(buf);
            ug_errf(err, "%.200s changed while it was read", c->index->path[i]);
            return -1;
        }
        *data = buf;
        *len = got;
        return 0;
    }
    return 1;
}

int cli_assets_load(const char *prog, const char *pack_path, const char *dir, ur_assetset **out)
{
    *out = NULL;
    size_t len = 0;
    uint8_t *json = cli_read_file(prog, pack_path, UR_PACK_MAX_BYTES, &len);
    if (!json) return -1;
    ur_pack pack;
    char err[UG_ERR_SIZE] = "";
    ug_status st = ur_pack_parse((const char *)json, len, &pack, err);
    free(json);
    if (st != UG_OK) {
        fprintf(stderr, "%s: --assets %s: %s\n", prog, pack_path, err);
        return -1;
    }
    char pdir[4096];
    if (!dir) {
        snprintf(pdir, sizeof pdir, "%s", pack_path);
        char *slash = strrchr(pdir, '/');
        if (slash) *slash = 0;
        else snprintf(pdir, sizeof pdir, ".");
        dir = pdir;
    }
    dir_index x;
    if (!ur_pack_is_empty(&pack) && index_dir(prog, dir, &x)) return -1;
    if (ur_pack_is_empty(&pack)) memset(&x, 0, sizeof x);
    fetch_ctx c = {.prog = prog, .index = &x};
    ur_assetset_desc d = {.pack = &pack, .fetch = fetch_file, .fetch_user = &c};
    ur_assetset_report rep;
    int rc = ur_assetset_create(&d, out, &rep, err);
    index_free(&x);
    if (rc == UR_ASSET_MISSING) {
        fprintf(stderr, "%s: --assets %s: %s: no file in %s has the id the pack names there (the SHA-256 of "
                "the file's bytes; --asset-dir says where the files are)\n", prog, pack_path, rep.failed_slot, dir);
        return -1;
    }
    if (rc != UR_ASSET_OK) {
        fprintf(stderr, "%s: --assets %s: %s\n", prog, pack_path, err);
        return -1;
    }
    for (int i = 0; i < rep.warning_count; i++)
        fprintf(stderr, "%s: warning: %s: %s\n", prog, rep.warning[i].slot, rep.warning[i].message);
    return 0;
}
