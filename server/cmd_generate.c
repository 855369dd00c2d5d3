/* cmd_generate.c - `understory generate`: generate one scene into a
 * directory: DIR/manifest.json plus the blobs it names (docs/formats.md).
 * Every file is written atomically (temporary file, fsync, rename; then the
 * directory is fsync'd), and the manifest last, so a manifest on disk always
 * names complete blobs. */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "commands.h"
#include "ug.h"

#define GEN_MAX_THREADS 64

static void usage(FILE *f)
{
    fprintf(f,
            "usage: understory generate --seed N --out DIR [--map FILE.png] [--recipe FILE.json]\n"
            "                           [--threads N]\n"
            "  --seed N         scene seed, a decimal integer in [0, 4294967295]\n"
            "  --out DIR        output directory (created if missing): manifest.json,\n"
            "                   height.f32, variant.f32, leaf_layer.f32, height.png,\n"
            "                   instances/{sapling,bush,shrub,tree}.bin\n"
            "  --map FILE       scene map PNG (default: the built-in default map)\n"
            "  --recipe FILE    recipe JSON (default: the reference recipe, id \"default\")\n"
            "  --threads N      worker threads, 1..%d (default 1; output does not depend on it)\n",
            GEN_MAX_THREADS);
}

/* Strict decimal uint32: digits only, no sign, no spaces, at most 4294967295. */
static int parse_u32(const char *s, uint32_t *out)
{
    if (!s || !*s)
        return -1;
    unsigned long long v = 0;
    for (const char *p = s; *p; p++) {
        if (*p < '0' || *p > '9')
            return -1;
        v = v * 10 + (unsigned)(*p - '0');
        if (v > 0xffffffffull)
            return -1;
    }
    *out = (uint32_t)v;
    return 0;
}

/* Read a whole regular file of at most `limit` bytes. malloc'd (+1 NUL). */
static uint8_t *read_file(const char *path, size_t limit, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "understory generate: cannot open %s: %s\n", path, strerror(errno));
        return NULL;
    }
    struct stat st;
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
        fprintf(stderr, "understory generate: %s is not a regular file\n", path);
        fclose(f);
        return NULL;
    }
    if ((unsigned long long)st.st_size > limit) {
        fprintf(stderr, "understory generate: %s is %lld bytes, the limit is %zu bytes\n", path,
                (long long)st.st_size, limit);
        fclose(f);
        return NULL;
    }
    uint8_t *buf = malloc((size_t)st.st_size + 2);
    size_t n = buf ? fread(buf, 1, (size_t)st.st_size + 1, f) : 0;
    int bad = !buf || ferror(f);
    fclose(f);
    if (bad || n > limit) {
        fprintf(stderr, "understory generate: cannot read %s%s\n", path,
                n > limit ? " (it grew past the limit)" : "");
        free(buf);
        return NULL;
    }
    buf[n] = 0;
    *len = n;
    return buf;
}

static int mkdir_p(const char *dir)
{
    char path[4096];
    size_t n = strlen(dir);
    if (n == 0 || n >= sizeof path)
        return -1;
    memcpy(path, dir, n + 1);
    for (size_t i = 1; i <= n; i++) {
        if (path[i] == '/' || path[i] == '\0') {
            char c = path[i];
            path[i] = '\0';
            if (mkdir(path, 0777) != 0 && errno != EEXIST)
                return -1;
            struct stat st;
            if (stat(path, &st) != 0 || !S_ISDIR(st.st_mode)) {
                errno = ENOTDIR;
                return -1;
            }
            path[i] = c;
        }
    }
    return 0;
}

static int fsync_dir(const char *dir)
{
    int fd = open(dir, O_RDONLY | O_DIRECTORY);
    if (fd < 0)
        return -1;
    int rc = fsync(fd);
    close(fd);
    return rc;
}

/* Write dir/name atomically: dir/.name.tmp.PID, fsync, rename, fsync dir. */
static int write_atomic(const char *dir, const char *name, const void *data, size_t len)
{
    char path[4200], tmp[4300], parent[4200];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    const char *slash = strrchr(name, '/');
    if (slash) {
        snprintf(parent, sizeof parent, "%s/%.*s", dir, (int)(slash - name), name);
        snprintf(tmp, sizeof tmp, "%s/.%s.tmp.%ld", parent, slash + 1, (long)getpid());
    } else {
        snprintf(parent, sizeof parent, "%s", dir);
        snprintf(tmp, sizeof tmp, "%s/.%s.tmp.%ld", dir, name, (long)getpid());
    }
    int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0)
        goto fail;
    const uint8_t *p = data;
    size_t left = len;
    while (left) {
        ssize_t w = write(fd, p, left);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0) {
            close(fd);
            goto fail_unlink;
        }
        p += w;
        left -= (size_t)w;
    }
    if (fsync(fd) != 0) {
        close(fd);
        goto fail_unlink;
    }
    if (close(fd) != 0)
        goto fail_unlink;
    if (rename(tmp, path) != 0)
        goto fail_unlink;
    if (fsync_dir(parent) != 0)
        goto fail;
    return 0;
fail_unlink : {
    int e = errno;
    unlink(tmp);
    errno = e;
}
fail:
    fprintf(stderr, "understory generate: cannot write %s: %s\n", path, strerror(errno));
    return -1;
}

int cmd_generate(int argc, char **argv)
{
    const char *seed_s = NULL, *out = NULL, *map_path = NULL, *recipe_path = NULL;
    const char *threads_s = NULL;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return 0;
        }
        const char **slot = !strcmp(a, "--seed")      ? &seed_s
                            : !strcmp(a, "--out")     ? &out
                            : !strcmp(a, "--map")     ? &map_path
                            : !strcmp(a, "--recipe")  ? &recipe_path
                            : !strcmp(a, "--threads") ? &threads_s
                                                      : NULL;
        if (!slot) {
            fprintf(stderr, "understory generate: unknown argument '%s'\n", a);
            usage(stderr);
            return 2;
        }
        if (i + 1 >= argc) {
            fprintf(stderr, "understory generate: %s needs a value\n", a);
            usage(stderr);
            return 2;
        }
        if (*slot) {
            fprintf(stderr, "understory generate: %s given twice\n", a);
            usage(stderr);
            return 2;
        }
        *slot = argv[++i];
    }
    uint32_t seed = 0, threads = 1;
    if (!seed_s || parse_u32(seed_s, &seed) != 0) {
        fprintf(stderr, "understory generate: %s\n",
                seed_s ? "--seed: expected a decimal integer in [0, 4294967295]"
                       : "--seed is required");
        usage(stderr);
        return 2;
    }
    if (!out || !*out) {
        fprintf(stderr, "understory generate: --out is required\n");
        usage(stderr);
        return 2;
    }
    if (threads_s && (parse_u32(threads_s, &threads) != 0 || threads < 1 ||
                      threads > GEN_MAX_THREADS)) {
        fprintf(stderr, "understory generate: --threads: expected an integer in [1, %d]\n",
                GEN_MAX_THREADS);
        usage(stderr);
        return 2;
    }
    if ((map_path && !*map_path) || (recipe_path && !*recipe_path)) {
        fprintf(stderr, "understory generate: empty file name\n");
        usage(stderr);
        return 2;
    }

    char err[UG_ERR_SIZE] = "";
    int rc = 1;
    ug_image map = {0};
    ug_scene *scene = NULL;
    char *manifest = NULL;
    uint8_t *map_bytes = NULL;
    char map_id[65] = "default", recipe_id[65] = "default";

    /* map: content id = SHA-256 of the file's bytes */
    size_t map_len = 0;
    const uint8_t *png;
    if (map_path) {
        map_bytes = read_file(map_path, UG_MAP_MAX_BYTES, &map_len);
        if (!map_bytes)
            goto done;
        png = map_bytes;
        ug_sha256_hex(png, map_len, map_id);
    } else {
        png = ug_default_map_png(&map_len);
    }
    if (ug_png_decode(png, map_len, &map, err) != UG_OK) {
        fprintf(stderr, "understory generate: %s: %s\n", map_path ? map_path : "default map",
                err);
        goto done;
    }

    ug_recipe recipe;
    ug_recipe_default(&recipe);
    if (recipe_path) {
        size_t len = 0;
        uint8_t *json = read_file(recipe_path, UG_RECIPE_MAX_BYTES, &len);
        if (!json)
            goto done;
        ug_status s = ug_recipe_parse((const char *)json, len, &recipe, err);
        free(json);
        if (s != UG_OK) {
            fprintf(stderr, "understory generate: %s: %s\n", recipe_path, err);
            goto done;
        }
        ug_recipe_id(&recipe, recipe_id);
    }

    ug_generate_desc desc = {
        .seed = seed, .map = &map, .recipe = &recipe, .threads = (int)threads};
    if (ug_scene_generate(&desc, &scene, err) != UG_OK) {
        fprintf(stderr, "understory generate: %s\n", err);
        goto done;
    }

    char inst_dir[4200];
    snprintf(inst_dir, sizeof inst_dir, "%s/instances", out);
    if (mkdir_p(out) != 0 || mkdir_p(inst_dir) != 0) {
        fprintf(stderr, "understory generate: cannot create %s: %s\n", inst_dir,
                strerror(errno));
        goto done;
    }
    for (int b = 0; b < UG_BLOB_COUNT; b++) {
        uint8_t *data = NULL;
        size_t len = 0;
        if (ug_scene_blob(scene, (ug_blob)b, &data, &len, err) != UG_OK) {
            fprintf(stderr, "understory generate: %s: %s\n", ug_blob_name((ug_blob)b), err);
            goto done;
        }
        int w = write_atomic(out, ug_blob_name((ug_blob)b), data, len);
        free(data);
        if (w != 0)
            goto done;
    }
    manifest = ug_manifest_json(scene, map_id, recipe_id, "", "");
    if (!manifest) {
        fprintf(stderr, "understory generate: out of memory\n");
        goto done;
    }
    if (write_atomic(out, "manifest.json", manifest, strlen(manifest)) != 0)
        goto done;
    rc = 0;
done:
    free(manifest);
    ug_scene_destroy(scene);
    ug_image_free(&map);
    free(map_bytes);
    return rc;
}
