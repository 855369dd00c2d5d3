/* cmd_generate.c - `understory generate`: generate one scene into a
 * directory: DIR/manifest.json plus the blobs it names (docs/formats.md),
 * and/or the scene as one binary glTF file (--glb, render/ur_gltf.h: the
 * ground baked through the headless context, the same bytes as
 * GET /v1/scenes/{seed}/scene.glb on one machine).
 * Every file is written atomically (temporary file, fsync, rename; then the
 * directory is fsync'd), and the manifest last, so a manifest on disk always
 * names complete blobs. */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "cli_assets.h"
#include "cli_scene.h"
#include "commands.h"
#include "fs.h"
#include "headless.h"
#include "ug.h"
#include "ur_gltf.h"

#define GEN_MAX_THREADS 64
#define GEN_MAX_BENCH 1000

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

/* Write dir/name atomically (fs.h): dir/.name.tmp.PID, fsync, rename,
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

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

static double cpu_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* --glb: bake and write through the headless context (plat_headless_glb);
 * with bench_n > 0, time that many exports of the uploaded scene first. */
static int write_glb(const ug_scene *scene, const cli_scene *in, const char *path, int texture, int plain,
                     const char *tex_dir, const char *backend_want, int bench_n, const ur_assetset *pack)
{
    char err[UG_ERR_SIZE] = "", backend[256] = "";
    int rc = 1;
    uint8_t *glb = NULL;
    size_t len = 0;
    double *t = NULL;
    plat_headless *hl = NULL;
    ur_assets_desc ad = {.texture_dir = tex_dir};
    ur_assets *assets = ur_assets_create(&ad, err);
    if (!assets) {
        fprintf(stderr, "understory generate: %s\n", err);
        return 1;
    }
    hl = plat_headless_create(backend_want, assets, 0, backend, sizeof backend, err);
    if (!hl) {
        fprintf(stderr, "understory generate: --glb bakes the ground through the headless renderer, "
                        "which is unavailable: %s\n", err);
        goto done;
    }
    ur_gltf_options opt = {.texture = texture, .plain_nodes = plain, .map_id = in->map_id,
                           .recipe_id = in->recipe_id, .pack = pack};
    if (plat_headless_glb(hl, scene, &opt, &glb, &len, err)) {
        fprintf(stderr, "understory generate: --glb: %s\n", err);
        goto done;
    }
    if (bench_n > 0) {
        t = calloc((size_t)bench_n, sizeof *t);
        if (!t) goto done;
        double c0 = cpu_ms();
        for (int i = 0; i < bench_n; i++) {
            free(glb);
            glb = NULL;
            double t0 = now_ms();
            int st = plat_headless_glb(hl, scene, &opt, &glb, &len, err);
            t[i] = now_ms() - t0;
            if (st) {
                fprintf(stderr, "understory generate: --glb: %s\n", err);
                goto done;
            }
        }
        double cpu = (cpu_ms() - c0) / bench_n;
        qsort(t, (size_t)bench_n, sizeof *t, cmp_double);
        int n = bench_n;
        double med = n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]);
        printf("glb benchmark: seed %u, texture %d, instancing %d, backend %s\n", (unsigned)scene->seed,
               texture ? texture : UR_GLTF_TEXTURE_DEFAULT, !plain, backend);
        printf("%-44s median %8.1f ms   min %8.1f   max %8.1f   (n=%d)\n", "cached scene: bake + write GLB", med,
               t[0], t[n - 1], n);
        printf("  (process CPU time per export, all threads: %.1f ms)\n", cpu);
        printf("GLB size %zu bytes (%.2f MB)\n", len, (double)len / 1e6);
    }
    char tmp[4200], werr[512];
    if (snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid()) >= (int)sizeof tmp) {
        fprintf(stderr, "understory generate: --glb path too long\n");
        goto done;
    }
    if (svc_write_file_atomic(path, tmp, glb, len, 0, werr, sizeof werr) != 0) {
        fprintf(stderr, "understory generate: cannot write %s: %s\n", path, werr);
        goto done;
    }
    rc = 0;
done:
    free(t);
    free(glb);
    plat_headless_destroy(hl);
    ur_assets_destroy(assets);
    return rc;
}

int cmd_generate(int argc, char **argv)
{
    uint32_t seed = 0;
    const char *out = NULL, *map_path = NULL, *recipe_path = NULL;
    const char *glb_path = NULL, *tex_dir = NULL, *backend = "auto", *pack_path = NULL, *asset_dir = NULL;
    int threads = 1, texture = UR_GLTF_TEXTURE_DEFAULT, instancing = 1, bench_n = 0;
    int glb_opts = 0;   /* options that need --glb, given */
    const cli_option opts[] = {
        {.name = "seed", .type = CLI_SEED, .out = &seed, .arg = "N",
         .help = "scene seed, a decimal integer in [0, 4294967295] (required)"},
        {.name = "out", .type = CLI_PATH, .out = &out, .arg = "DIR",
         .help = "output directory (created if missing): manifest.json, height.f32, variant.f32, "
         "leaf_layer.f32, height.png, instances/{sapling,bush,shrub,tree}.bin (this or --glb required)"},
        {.name = "map", .type = CLI_PATH, .out = &map_path, .arg = "FILE",
         .help = "scene map PNG [the built-in default map]"},
        {.name = "recipe", .type = CLI_PATH, .out = &recipe_path, .arg = "FILE",
         .help = "recipe JSON [the reference recipe, id \"default\"]"},
        {.name = "threads", .type = CLI_INT, .out = &threads, .arg = "N",
         .help = "worker threads; output does not depend on it [1]", .lo = 1, .hi = GEN_MAX_THREADS},
        {.name = "glb", .type = CLI_PATH, .out = &glb_path, .arg = "FILE",
         .help = "the scene as one binary glTF 2.0 file (docs/formats.md), its ground texture baked by the "
         "headless renderer; fails when it cannot render"},
        {.name = "texture", .type = CLI_INT, .out = &texture, .arg = "N",
         .help = "ground texture side for --glb [2048]", .lo = UR_GLTF_TEXTURE_MIN, .hi = UR_GLTF_TEXTURE_MAX,
         .given = &glb_opts},
        {.name = "instancing", .type = CLI_INT, .out = &instancing, .arg = "B",
         .help = "--glb: 1 EXT_mesh_gpu_instancing, 0 one node per instance [1]", .lo = 0, .hi = 1,
         .given = &glb_opts},
        {.name = "textures", .type = CLI_PATH, .out = &tex_dir, .arg = "DIR",
         .help = "--glb: PNG files that replace generated textures by name, as for render", .given = &glb_opts},
        {.name = "assets", .type = CLI_PATH, .out = &pack_path, .arg = "PACK.json",
         .help = "--glb: an asset pack (docs/assets.md) whose models and textures the file carries (its files "
         "in --asset-dir, found by their SHA-256)", .given = &glb_opts},
        {.name = "asset-dir", .type = CLI_PATH, .out = &asset_dir, .arg = "DIR",
         .help = "--glb: where the pack's files are [the pack file's directory]", .given = &glb_opts},
        {.name = "backend", .type = CLI_CHOICE, .out = &backend, .arg = "B", .choices = plat_backend_names,
         .help = "--glb: the headless GL backend [auto]", .given = &glb_opts},
        {.name = "bench", .type = CLI_INT, .out = &bench_n, .arg = "N",
         .help = "--glb: time N more exports of the cached scene (bake + write): median/min/max, CPU time, size",
         .lo = 1, .hi = GEN_MAX_BENCH, .given = &glb_opts},
    };
    static const char *const required[] = {"seed", NULL};
    const cli_command cmd = {"understory generate", "--seed N (--out DIR | --glb FILE) [options]",
                             "Generate one scene into a directory and/or a binary glTF file (docs/formats.md).",
                             opts, sizeof opts / sizeof opts[0], required};
    int pr = cli_parse(&cmd, argc, argv);
    if (pr)
        return pr == 1 ? 0 : 2;
    if (!out && !glb_path) {
        fprintf(stderr, "understory generate: --out is required (or --glb FILE)\n");
        cli_usage(&cmd, stderr);
        return 2;
    }
    if (!glb_path && glb_opts) {
        fprintf(stderr, "understory generate: --texture, --instancing, --textures, --assets, --asset-dir, "
                        "--backend and --bench go with --glb\n");
        cli_usage(&cmd, stderr);
        return 2;
    }

    char err[UG_ERR_SIZE] = "";
    int rc = 1;
    ug_scene *scene = NULL;
    ur_assetset *pack = NULL;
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

    if (asset_dir && !pack_path) {
        fprintf(stderr, "understory generate: --asset-dir goes with --assets\n");
        rc = 2;
        goto done;
    }
    if (pack_path && cli_assets_load("understory generate", pack_path, asset_dir, &pack))
        goto done;
    if (glb_path && write_glb(scene, &in, glb_path, texture, !instancing, tex_dir, backend, bench_n, pack) != 0)
        goto done;
    if (!out) {
        rc = 0;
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
    ur_assetset_release(pack);   /* after write_glb: its renderer is gone */
    ug_scene_destroy(scene);
    cli_scene_free(&in);
    return rc;
}
