/* golden_driver.c - prints the SHA-256 of every raw output array of a few
 * scenes, one line each:
 *     <seed> <map> <array> <count> <sha256 of the little-endian bytes>
 * maps: "default" (the embedded assets/default-map.png), "none" (NULL map)
 * and "synthetic" (a map made here, independent of the PNG decoder).
 * Arrays: height, variant, leaf_layer (float32 grids) and instances.<kind>
 * (count * 16 float32). The golden file tests/golden/digests.txt is this
 * output; every build (compiler, optimisation, sanitizers) must reproduce it.
 *
 * usage: golden_driver [THREADS]           (default 2; output must not depend on it)
 *        golden_driver THREADS --world   world tiles instead (gen/ug_world.h):
 *     <seed> <map> <recipe> <level>/<tx>/<ty> <array> <count> <sha256>
 * with the arrays above plus "manifest" (the tile manifest's bytes; count =
 * its length). The golden file is tests/golden/world_digests.txt. */
#include <openssl/evp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ug.h"
#include "ug_world.h"

static void sha256_floats_le(const float *v, size_t n, char out[65])
{
    EVP_MD_CTX *ctx = EVP_MD_CTX_new();
    unsigned char md[32], buf[4096];
    unsigned int len = 0;
    EVP_DigestInit_ex(ctx, EVP_sha256(), NULL);
    size_t used = 0;
    for (size_t i = 0; i < n; i++) {
        uint32_t u;
        memcpy(&u, &v[i], 4);
        buf[used++] = (unsigned char)(u & 0xffu);
        buf[used++] = (unsigned char)((u >> 8) & 0xffu);
        buf[used++] = (unsigned char)((u >> 16) & 0xffu);
        buf[used++] = (unsigned char)(u >> 24);
        if (used == sizeof buf) {
            EVP_DigestUpdate(ctx, buf, used);
            used = 0;
        }
    }
    EVP_DigestUpdate(ctx, buf, used);
    EVP_DigestFinal_ex(ctx, md, &len);
    EVP_MD_CTX_free(ctx);
    for (int i = 0; i < 32; i++)
        snprintf(out + 2 * i, 3, "%02x", md[i]);
}

static ug_image synthetic_map(void)
{
    ug_image m = {48, 40, malloc(48 * 40 * 4)};
    for (int v = 0; v < m.height; v++)
        for (int u = 0; u < m.width; u++) {
            uint8_t *p = m.rgba + (v * m.width + u) * 4;
            p[0] = (uint8_t)(255 - v * 6);
            p[1] = (uint8_t)((u * 5 + v * 3) & 0xff);
            p[2] = (uint8_t)(u > 30 || v < 8 ? 230 : 20);
            p[3] = 255;
        }
    return m;
}

/* World tiles: a few seeds, maps, recipes, levels and places (the origin,
 * negative, far away, the int32 corners). */
static int world_digests(int threads, const ug_image *def, const ug_image *syn)
{
    ug_recipe rdef, rmir;
    ug_recipe_default(&rdef);
    ug_recipe_default(&rmir);
    rmir.world.map.outside = UG_OUTSIDE_MIRROR;
    rmir.world.map.extent[0] = 40.0f;
    rmir.world.map.extent[1] = 25.0f;
    rmir.grid[0] = rmir.grid[1] = 120;
    static const struct {
        uint32_t seed;
        int map, recipe, level;
        int32_t tx, ty;
    } tiles[] = {
        {13u, 0, 0, 0, 0, 0},
        {13u, 0, 0, 0, -1, -1},
        {13u, 0, 0, 1, 0, 0},
        {13u, 0, 0, 3, -2, 1},
        {7u, 1, 0, 0, 1000000, -1000000},
        {4294967295u, 0, 0, 4, INT32_MIN, INT32_MAX},
        {0u, 2, 1, 2, 3, -5},
        {0u, 2, 1, 0, -7, 2},
        {99u, 0, 0, 8, 123456, -654321},
    };
    const char *map_names[3] = {"default", "none", "synthetic"};
    const ug_image *maps[3] = {def, NULL, syn};
    const char *recipe_names[2] = {"default", "mirror40x25grid120"};
    const ug_recipe *recipes[2] = {&rdef, &rmir};
    char err[UG_ERR_SIZE], hex[65];
    printf("# %s %s\n", UG_GENERATOR_VERSION, UG_WORLD_VERSION);
    for (size_t i = 0; i < sizeof tiles / sizeof tiles[0]; i++) {
        ug_tile *t = NULL;
        ug_tile_desc d = {.seed = tiles[i].seed, .map = maps[tiles[i].map], .recipe = recipes[tiles[i].recipe],
                          .level = tiles[i].level, .tx = tiles[i].tx, .ty = tiles[i].ty, .threads = threads};
        if (ug_tile_generate(&d, &t, err) != UG_OK) {
            fprintf(stderr, "golden_driver: tile %zu: %s\n", i, err);
            return 1;
        }
        char key[160];
        snprintf(key, sizeof key, "%u %s %s %d/%ld/%ld", tiles[i].seed, map_names[tiles[i].map],
                 recipe_names[tiles[i].recipe], tiles[i].level, (long)tiles[i].tx, (long)tiles[i].ty);
        size_t cells = (size_t)t->scene.width * (size_t)t->scene.height;
        const float *grids[3] = {t->scene.height_map, t->scene.variant_map, t->scene.leaf_layer_map};
        const char *grid_names[3] = {"height", "variant", "leaf_layer"};
        for (int g = 0; g < 3; g++) {
            sha256_floats_le(grids[g], cells, hex);
            printf("%s %s %zu %s\n", key, grid_names[g], cells, hex);
        }
        for (int k = 0; k < UG_KIND_COUNT; k++) {
            sha256_floats_le(t->scene.foliage[k].matrices, (size_t)t->scene.foliage[k].count * 16, hex);
            printf("%s instances.%s %d %s\n", key, ug_kind_name((ug_kind)k), t->scene.foliage[k].count, hex);
        }
        char *m = ug_tile_manifest_json(t, map_names[tiles[i].map], recipe_names[tiles[i].recipe], "", "");
        if (!m) {
            fprintf(stderr, "golden_driver: tile %zu: no manifest\n", i);
            return 1;
        }
        ug_sha256_hex(m, strlen(m), hex);
        printf("%s manifest %zu %s\n", key, strlen(m), hex);
        free(m);
        ug_tile_destroy(t);
    }
    return 0;
}

int main(int argc, char **argv)
{
    int threads = argc > 1 ? atoi(argv[1]) : 2;
    int world = argc > 2 && !strcmp(argv[2], "--world");
    char err[UG_ERR_SIZE];
    size_t png_len = 0;
    const uint8_t *png = ug_default_map_png(&png_len);
    ug_image def = {0};
    if (ug_png_decode(png, png_len, &def, err) != UG_OK) {
        fprintf(stderr, "golden_driver: default map: %s\n", err);
        return 1;
    }
    ug_image syn = synthetic_map();
    if (world) {
        int rc = world_digests(threads, &def, &syn);
        ug_image_free(&def);
        free(syn.rgba);
        return rc;
    }
    const uint32_t seeds[3] = {0u, 13u, 4294967295u};
    const char *map_names[3] = {"default", "none", "synthetic"};
    const ug_image *maps[3] = {&def, NULL, &syn};
    printf("# %s\n", UG_GENERATOR_VERSION);
    for (int m = 0; m < 3; m++)
        for (int s = 0; s < 3; s++) {
            ug_scene *sc = NULL;
            ug_generate_desc d = {.seed = seeds[s], .map = maps[m], .threads = threads};
            if (ug_scene_generate(&d, &sc, err) != UG_OK) {
                fprintf(stderr, "golden_driver: seed %u map %s: %s\n", seeds[s], map_names[m], err);
                return 1;
            }
            char hex[65];
            size_t cells = (size_t)sc->width * (size_t)sc->height;
            const float *grids[3] = {sc->height_map, sc->variant_map, sc->leaf_layer_map};
            const char *grid_names[3] = {"height", "variant", "leaf_layer"};
            for (int g = 0; g < 3; g++) {
                sha256_floats_le(grids[g], cells, hex);
                printf("%u %s %s %zu %s\n", seeds[s], map_names[m], grid_names[g], cells, hex);
            }
            for (int k = 0; k < UG_KIND_COUNT; k++) {
                sha256_floats_le(sc->foliage[k].matrices, (size_t)sc->foliage[k].count * 16, hex);
                printf("%u %s instances.%s %d %s\n", seeds[s], map_names[m], ug_kind_name((ug_kind)k),
                       sc->foliage[k].count, hex);
            }
            ug_scene_destroy(sc);
        }
    ug_image_free(&def);
    free(syn.rgba);
    return 0;
}
