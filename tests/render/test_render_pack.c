/* test_render_pack.c - the renderer drawing asset packs (ur_renderer_use_assets)
 * in its own headless EGL context (surfaceless Mesa; llvmpipe here), on the
 * default scene of seed 13 from the reference camera, small frames:
 *   - a pure red bark texture turns the trunks red and changes nothing else:
 *     outside the pixels a pure blue bark changes, the red frame is the
 *     built-in frame byte for byte; inside, trunk texels are pure red;
 *   - switching back to the built-in assets gives the built-in frame again;
 *   - a tree model written Y-up at twice the size, with "up": "y" and
 *     "scale": 0.5, draws exactly as the same model written Z-up in metres;
 *     a user sapling draws whole (no stem-only far level of detail);
 *   - uploads per renderer are bounded (sets, bytes), least recently used
 *     evicted, a re-uploaded pack draws the same frame. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "egl_ctx.h"
#include "ug.h"
#include "ur.h"
#include "ur_assetset.h"

#define W 320
#define H 180

/* ------------------------------------------------------------ a store */

#define STORE_MAX 16
static struct {
    char id[65];
    char *data;
    size_t len;
} store[STORE_MAX];
static int nstore;

static const char *put(const void *data, size_t len)
{
    char id[65];
    ug_sha256_hex(data, len, id);
    for (int i = 0; i < nstore; i++)
        if (!strcmp(store[i].id, id)) return store[i].id;
    memcpy(store[nstore].id, id, 65);
    store[nstore].data = malloc(len);
    memcpy(store[nstore].data, data, len);
    store[nstore].len = len;
    return store[nstore++].id;
}

static int fetch(void *user, const char *id, uint8_t **data, size_t *len, char *err)
{
    (void)user;
    (void)err;
    for (int i = 0; i < nstore; i++)
        if (!strcmp(store[i].id, id)) {
            *data = malloc(store[i].len);
            memcpy(*data, store[i].data, store[i].len);
            *len = store[i].len;
            return 0;
        }
    return 1;
}

static const char *solid_png(int r, int g, int b)
{
    uint8_t px[16 * 16 * 4];
    for (int i = 0; i < 16 * 16; i++) {
        px[i * 4] = (uint8_t)r;
        px[i * 4 + 1] = (uint8_t)g;
        px[i * 4 + 2] = (uint8_t)b;
        px[i * 4 + 3] = 255;
    }
    uint8_t *out;
    size_t len;
    char err[UG_ERR_SIZE];
    CHECK(ug_png_encode_rgba8(px, 16, 16, 64, 6, -1, &out, &len, err) == UG_OK);
    const char *id = put(out, len);
    free(out);
    return id;
}

/* A tapered six-sided trunk of quads with caps (n-gons), as OBJ; `yup`
 * writes each Z-up point (X, Y, Z) as (X, Z, -Y), `mul` multiplies the
 * coordinates. usemtl / o / s lines as Blender writes them. */
static const char *trunk(int yup, float mul, float height)
{
    static char t[8192];
    int o = snprintf(t, sizeof t, "# test trunk\nmtllib t.mtl\no Trunk\n");
    static const float c6[6][2] = {{1, 0}, {0.5f, 0.8660254f}, {-0.5f, 0.8660254f}, {-1, 0}, {-0.5f, -0.8660254f}, {0.5f, -0.8660254f}};
    for (int ring = 0; ring < 2; ring++)
        for (int i = 0; i < 6; i++) {
            float r = ring ? 0.15f : 0.45f, X = r * c6[i][0], Y = r * c6[i][1], Z = ring ? height : -0.3f;
            X *= mul;
            Y *= mul;
            Z *= mul;
            /* %.9g: the float back bit for bit, so both files hold the same points */
            if (yup) o += snprintf(t + o, sizeof t - (size_t)o, "v %.9g %.9g %.9g\n", (double)X, (double)Z, (double)-Y);
            else o += snprintf(t + o, sizeof t - (size_t)o, "v %.9g %.9g %.9g\n", (double)X, (double)Y, (double)Z);
        }
    for (int i = 0; i < 6; i++) {
        float nx = c6[i][0], ny = c6[i][1];
        if (yup) o += snprintf(t + o, sizeof t - (size_t)o, "vn %.9g 0 %.9g\n", (double)nx, (double)-ny);
        else o += snprintf(t + o, sizeof t - (size_t)o, "vn %.9g %.9g 0\n", (double)nx, (double)ny);
    }
    o += snprintf(t + o, sizeof t - (size_t)o, "vt 0 0\nvt 1 0\nvt 1 4\nvt 0 4\ns 1\nusemtl Bark\n");
    for (int i = 0; i < 6; i++) {
        int a = i + 1, b = (i + 1) % 6 + 1;
        o += snprintf(t + o, sizeof t - (size_t)o, "f %d/1/%d %d/2/%d %d/3/%d %d/4/%d\n", a, a, b, b, b + 6, b, a + 6, a);
    }
    o += snprintf(t + o, sizeof t - (size_t)o, "usemtl Cap\nf 7 8 9 10 11 12\nf -7 -8 -9 -10 -11 -12\n");
    (void)o;
    return put(t, strlen(t));
}

/* ------------------------------------------------------------ frames */

static ur_renderer *ren;
static ur_camera cam;

static uint8_t *frame(void)
{
    uint8_t *px = malloc(W * H * 4);
    char err[UG_ERR_SIZE] = "";
    CHECK_MSG(ur_renderer_draw_rgba(ren, &cam, W, H, px, err) == 0, "%s", err);
    return px;
}

static ur_assetset *make_set(const ur_pack *p)
{
    ur_assetset *s = NULL;
    char err[UG_ERR_SIZE] = "";
    ur_assetset_desc d = {.pack = p, .fetch = fetch};
    CHECK_MSG(ur_assetset_create(&d, &s, NULL, err) == UR_ASSET_OK, "%s", err);
    return s;
}

static uint8_t *frame_with(const ur_pack *p)
{
    ur_assetset *s = make_set(p);
    char err[UG_ERR_SIZE] = "";
    CHECK_MSG(ur_renderer_use_assets(ren, s, err) == 0, "%s", err);
    ur_assetset_release(s);   /* the renderer keeps its upload, not the set */
    return frame();
}

/* UNDERSTORY_PACK_FRAMES=DIR writes the frames as PNGs to look at. */
static void dump(const char *name, const uint8_t *px)
{
    const char *dir = getenv("UNDERSTORY_PACK_FRAMES");
    if (!dir) return;
    uint8_t *png;
    size_t len;
    char err[UG_ERR_SIZE], path[512];
    if (ug_png_encode_rgba8(px, W, H, W * 4, 6, -1, &png, &len, err) != UG_OK) return;
    snprintf(path, sizeof path, "%s/%s.png", dir, name);
    FILE *f = fopen(path, "wb");
    if (f) {
        fwrite(png, 1, len, f);
        fclose(f);
    }
    free(png);
}

static int px_same(const uint8_t *a, const uint8_t *b, int i)
{
    return !memcmp(a + i * 4, b + i * 4, 4);
}

static uint8_t *builtin;

static void test_red_bark(void)
{
    ur_pack red, blue;
    ur_pack_init(&red);
    memcpy(red.texture[3], solid_png(255, 0, 0), 65);
    ur_pack_init(&blue);
    memcpy(blue.texture[3], solid_png(0, 0, 255), 65);
    uint8_t *r = frame_with(&red), *b = frame_with(&blue);
    dump("builtin", builtin);
    dump("bark_red", r);
    dump("bark_blue", b);
    int bark = 0, red_changed = 0, outside = 0, pure_red = 0;
    for (int i = 0; i < W * H; i++) {
        int in = !px_same(builtin, b, i);   /* where bark shows */
        bark += in;
        if (!px_same(builtin, r, i)) red_changed++;
        if (!in && !px_same(builtin, r, i)) outside++;
        if (in && r[i * 4 + 1] == 0 && r[i * 4 + 2] == 0 && r[i * 4] > 0) pure_red++;
    }
    CHECK_MSG(bark > W * H / 200, "bark on only %d pixels", bark);
    CHECK_MSG(outside == 0, "%d pixels changed where the bark does not show", outside);
    CHECK_MSG(red_changed > bark * 9 / 10, "%d of %d bark pixels changed with red bark", red_changed, bark);
    CHECK_MSG(pure_red > bark / 2, "%d of %d bark pixels are pure red", pure_red, bark);
    printf("     bark pixels %d of %d, pure red %d\n", bark, W * H, pure_red);
    /* back to the built-in assets: the built-in frame */
    char err[UG_ERR_SIZE];
    CHECK(ur_renderer_use_assets(ren, NULL, err) == 0);
    uint8_t *again = frame();
    CHECK(!memcmp(again, builtin, W * H * 4));
    /* the empty pack is the built-in look too */
    ur_pack empty;
    ur_pack_init(&empty);
    uint8_t *e = frame_with(&empty);
    CHECK(!memcmp(e, builtin, W * H * 4));
    free(e);
    free(again);
    free(r);
    free(b);
}

static void test_model_axes(void)
{
    ur_pack z, y;
    ur_pack_init(&z);
    memcpy(z.model[3].file, trunk(0, 1.0f, 6.0f), 65);
    ur_pack_init(&y);
    memcpy(y.model[3].file, trunk(1, 2.0f, 6.0f), 65);
    y.model[3].up_y = 1;
    y.model[3].scale = 0.5f;
    uint8_t *fz = frame_with(&z), *fy = frame_with(&y);
    dump("tree_trunk", fz);
    int changed = 0;
    for (int i = 0; i < W * H; i++) changed += !px_same(fz, builtin, i);
    CHECK_MSG(changed > W * H / 400, "the user tree changed %d pixels", changed);
    CHECK_MSG(!memcmp(fz, fy, W * H * 4), "Y-up x2 with up y, scale 0.5 differs from Z-up");
    /* its report: no warnings for a 6 m trunk */
    ur_assetset *s;
    ur_assetset_report rep;
    char err[UG_ERR_SIZE];
    ur_assetset_desc d = {.pack = &y, .fetch = fetch};
    CHECK(ur_assetset_create(&d, &s, &rep, err) == UR_ASSET_OK);
    CHECK_MSG(rep.warning_count == 0, "%s", rep.warning[0].message);
    CHECK(rep.model[3].triangles == 6 * 2 + 4 * 2);
    ur_assetset_release(s);
    /* a user sapling: drawn whole at every distance */
    ur_pack sp;
    ur_pack_init(&sp);
    memcpy(sp.model[0].file, trunk(0, 1.0f, 0.7f), 65);
    sp.model[0].scale = 0.05f;
    uint8_t *fs = frame_with(&sp);
    dump("sapling_user", fs);
    int diff = 0;
    for (int i = 0; i < W * H; i++) diff += !px_same(fs, builtin, i);
    CHECK_MSG(diff > 0, "the user sapling changed nothing");
    free(fs);
    free(fz);
    free(fy);
}

static void test_upload_bounds(void)
{
    char err[UG_ERR_SIZE];
    ur_renderer_asset_stats st0, st;
    ur_renderer_get_asset_stats(ren, &st0);
    CHECK(st0.sets <= 2 && st0.evictions > 0);   /* max_asset_sets = 2, five packs used so far */
    ur_pack a, b, c;
    ur_pack_init(&a);
    memcpy(a.texture[0], solid_png(200, 30, 30), 65);
    ur_pack_init(&b);
    memcpy(b.texture[1], solid_png(30, 200, 30), 65);
    ur_pack_init(&c);
    memcpy(c.texture[2], solid_png(30, 30, 200), 65);
    uint8_t *fa = frame_with(&a);
    free(frame_with(&b));
    ur_renderer_get_asset_stats(ren, &st);
    CHECK(st.sets == 2 && st.active == 1);
    unsigned long up = st.uploads;
    free(frame_with(&b));   /* in use: reused, no upload */
    ur_renderer_get_asset_stats(ren, &st);
    CHECK(st.uploads == up && st.reuses > st0.reuses);
    free(frame_with(&c));   /* a third pack: a, the least recent, goes */
    ur_renderer_get_asset_stats(ren, &st);
    CHECK(st.sets == 2 && st.uploads == up + 1);
    uint8_t *fa2 = frame_with(&a);   /* uploaded again, the same frame */
    ur_renderer_get_asset_stats(ren, &st);
    CHECK(st.uploads == up + 2 && st.sets == 2);
    CHECK(!memcmp(fa, fa2, W * H * 4));
    CHECK(memcmp(fa, builtin, W * H * 4) != 0);
    /* GPU bytes: 16 x 16 RGBA with its mips, per set */
    CHECK_MSG(st.bytes > 2 * 16 * 16 * 4 && st.bytes < 2 * 16 * 16 * 4 * 2, "%zu bytes", st.bytes);
    CHECK(ur_renderer_use_assets(ren, NULL, err) == 0);
    ur_renderer_get_asset_stats(ren, &st);
    CHECK(st.active == 0 && st.sets == 2);   /* kept for their next use */
    free(fa);
    free(fa2);
}

int main(void)
{
    EGLDisplay dpy;
    EGLContext ctx;
    char err[UG_ERR_SIZE] = "";
    if (egl_ctx_start(&dpy, &ctx, err, sizeof err)) {
        fprintf(stderr, "EGL: %s\n", err);
        return 1;
    }
    ur_assets *assets = ur_assets_create(NULL, err);
    if (!assets) {
        fprintf(stderr, "assets: %s\n", err);
        return 1;
    }
    ur_desc rd = {.getproc = egl_ctx_getproc, .assets = assets, .max_asset_sets = 2};
    ren = ur_renderer_create(&rd, err);
    if (!ren) {
        fprintf(stderr, "renderer: %s\n", err);
        return 1;
    }
    size_t mlen;
    const uint8_t *mpng = ug_default_map_png(&mlen);
    ug_image map;
    ug_scene *scene = NULL;
    CHECK(ug_png_decode(mpng, mlen, &map, err) == UG_OK);
    ug_generate_desc gd = {.seed = 13, .map = &map, .threads = 2};
    CHECK_MSG(ug_scene_generate(&gd, &scene, err) == UG_OK, "%s", err);
    ur_scene_data sd;
    ur_scene_data_from_ug(&sd, scene);
    CHECK_MSG(ur_renderer_set_scene(ren, &sd, err) == 0, "%s", err);
    ur_camera_reference(&cam, 0.0f);
    builtin = frame();
    RUN(test_red_bark);
    RUN(test_model_axes);
    RUN(test_upload_bounds);
    free(builtin);
    ur_renderer_destroy(ren);
    ug_scene_destroy(scene);
    ug_image_free(&map);
    ur_assets_destroy(assets);
    egl_ctx_end(dpy, ctx);
    for (int i = 0; i < nstore; i++) free(store[i].data);
    return REPORT();
}
