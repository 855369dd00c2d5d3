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

#include "cli.h"
#include "cli_scene.h"
#include "commands.h"
#include "fs.h"
#include "ug.h"

#define GEN_MAX_THREADS 64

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

/* Write dir/name atomically (srv_fs.h): dir/.name.tmp.PID, fsync, rename,
 * fsync dir. */
static int write_atomic(const char *dir, const char *name, const void *data, size_t len)
{
    char path[4200], tmp[4300], err[512];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    const char *slash = strrchr(name, '/');
    if (slash)
        snprintf(tmp, sizeof tmp, "%s/%.*s/.%s.tmp.%ld", dir, (int)(slash - name), name, slash + 1,
                 (long)getpid());
    else
        snprintf(tmp, sizeof tmp, "%s/.%s.tmp.%ld", dir, name, (long)getpid());
    if (svc_write_file_atomic(path, tmp, data, len, 0, err, sizeof err) != 0) {
        fprintf(stderr, "understory generate: cannot write %s: %s\n", path, err);
        return -1;
    }
    return 0;
}

int cmd_generate(int argc, char **argv)
{
    uint32_t seed = 0;
    const char *out = NULL, *map_path = NULL, *recipe_path = NULL;
    int threads = 1;
    const cli_option opts[] = {
        {.name = "seed", .type = CLI_SEED, .out = &seed, .arg = "N",
         .help = "scene seed, a decimal integer in [0, 4294967295] (required)"},
        {.name = "out", .type = CLI_PATH, .out = &out, .arg = "DIR",
         .help = "output directory (created if missing): manifest.json, height.f32, variant.f32, "
         "leaf_layer.f32, height.png, instances/{sapling,bush,shrub,tree}.bin (required)"},
        {.name = "map", .type = CLI_PATH, .out = &map_path, .arg = "FILE",
         .help = "scene map PNG [the built-in default map]"},
        {.name = "recipe", .type = CLI_PATH, .out = &recipe_path, .arg = "FILE",
         .help = "recipe JSON [the reference recipe, id \"default\"]"},
        {.name = "threads", .type = CLI_INT, .out = &threads, .arg = "N",
         .help = "worker threads; output does not depend on it [1]", .lo = 1, .hi = GEN_MAX_THREADS},
    };
    static const char *const required[] = {"seed", "out", NULL};
    const cli_command cmd = {"understory generate", "--seed N --out DIR [options]",
                             "Generate one scene into a directory (docs/formats.md).", opts,
                             sizeof opts / sizeof opts[0], required};
    int pr = cli_parse(&cmd, argc, argv);
    if (pr)
        return pr == 1 ? 0 : 2;

    char err[UG_ERR_SIZE] = "";
    int rc = 1;
    ug_scene *scene = NULL;
    char *manifest = NULL;
    cli_scene in;
    if (cli_scene_load(&in, "understory generate", map_path, recipe_path) != 0)
        return 1;

    ug_generate_desc desc = {
        .seed = seed, .map = &in.map, .recipe = &in.recipe, .threads = threads};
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
    manifest = ug_manifest_json(scene, in.map_id, in.recipe_id, "", "");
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
    cli_scene_free(&in);
    return rc;
}
