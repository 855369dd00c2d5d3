/* test_render_camera.c - the reference camera, its bob, the ground rule
 * that keeps the default camera above the ground (ur_camera_fit_ground: on
 * synthetic grids, a map whose red channel is 1 everywhere and the default
 * map) and the matrices.
 *
 * `test_render_camera --fit HEIGHT.f32 W H EX EY ex ey ez tx ty tz FIT`
 * prints the fitted eye and target (%.9g each, one line): tests/web compares
 * web/js/camera.js fitGround with it. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "ug.h"
#include "ur.h"
#include "ur_camera.h"

static void test_reference(void)
{
    ur_camera c;
    ur_camera_reference(&c, 0.0f);
    CHECK_NEAR(c.eye[0], 1.0 + 0.1 * sin(1.0), 1e-6);
    CHECK_NEAR(c.eye[1], 1.0 + 0.03 * sin(2.0), 1e-6);
    CHECK_NEAR(c.eye[2], 2.0 + 0.05 * sin(3.0), 1e-6);
    CHECK(c.target[0] == 3.5f && c.target[1] == 3.5f && c.target[2] == 0.3f);
    CHECK(c.up[0] == 0.0f && c.up[1] == 0.0f && c.up[2] == 1.0f);
    CHECK(c.fov_y_deg == 65.0f && c.near_z == 0.1f && c.far_z == 50.0f);
    ur_camera_reference(&c, 10.0f);
    CHECK_NEAR(c.eye[0], 1.0 + 0.1 * sin(0.32 * 10 + 1), 1e-6);
    CHECK_NEAR(c.eye[1], 1.0 + 0.03 * sin(0.33 * 10 + 2), 1e-6);
    CHECK_NEAR(c.eye[2], 2.0 + 0.05 * sin(0.34 * 10 + 3), 1e-6);
}

static void test_view_proj(void)
{
    ur_camera c;
    ur_camera_reference(&c, 0.0f);
    float m[16], clip[4];
    ur_camera_view_proj(&c, 16.0f / 9.0f, m);
    /* the target projects to the centre of the image */
    ur_camera_project(m, c.target, clip);
    CHECK(clip[3] > 0.0f);
    CHECK_NEAR(clip[0] / clip[3], 0.0, 1e-5);
    CHECK_NEAR(clip[1] / clip[3], 0.0, 1e-5);
    /* a point above the target is higher on screen; one to the right of the
     * view direction (x - y > 0 from this corner) is to the right */
    float up[3] = {3.5f, 3.5f, 1.3f}, right[3] = {4.0f, 3.0f, 0.3f}, behind[3] = {0.0f, 0.0f, 2.0f};
    ur_camera_project(m, up, clip);
    CHECK(clip[1] / clip[3] > 0.05f);
    ur_camera_project(m, right, clip);
    CHECK(clip[0] / clip[3] > 0.05f);
    ur_camera_project(m, behind, clip);
    CHECK(clip[3] < 0.0f);
    /* near and far planes map to -1 and 1 */
    float dir[3] = {c.target[0] - c.eye[0], c.target[1] - c.eye[1], c.target[2] - c.eye[2]};
    float l = sqrtf(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    float pn[3], pf[3];
    for (int i = 0; i < 3; i++) {
        pn[i] = c.eye[i] + dir[i] / l * c.near_z;
        pf[i] = c.eye[i] + dir[i] / l * c.far_z;
    }
    ur_camera_project(m, pn, clip);
    CHECK_NEAR(clip[2] / clip[3], -1.0, 1e-4);
    ur_camera_project(m, pf, clip);
    CHECK_NEAR(clip[2] / clip[3], 1.0, 1e-3);
    /* vertical field of view: a point at the top edge of the view */
    float half = 65.0f * 3.14159265f / 360.0f;
    ur_camera_reference(&c, 0.0f);
    c.eye[0] = 0; c.eye[1] = 0; c.eye[2] = 0;
    c.target[0] = 1; c.target[1] = 0; c.target[2] = 0;
    ur_camera_view_proj(&c, 1.0f, m);
    float top[3] = {1.0f, 0.0f, tanf(half)};
    ur_camera_project(m, top, clip);
    CHECK_NEAR(clip[1] / clip[3], 1.0, 1e-4);
}

static void test_valid(void)
{
    ur_camera c;
    ur_camera_reference(&c, 0.0f);
    CHECK(ur_camera_valid(&c));
    c.target[0] = c.eye[0]; c.target[1] = c.eye[1]; c.target[2] = c.eye[2];
    CHECK(!ur_camera_valid(&c));
    ur_camera_reference(&c, 0.0f);
    c.target[0] = c.eye[0]; c.target[1] = c.eye[1]; c.target[2] = 0.0f;   /* straight down */
    CHECK(!ur_camera_valid(&c));
    ur_camera_reference(&c, 0.0f);
    c.fov_y_deg = 180.0f;
    CHECK(!ur_camera_valid(&c));
    ur_camera_reference(&c, 0.0f);
    c.eye[1] = NAN;
    CHECK(!ur_camera_valid(&c));
    ur_camera_reference(&c, 0.0f);
    c.near_z = 0.0f;
    CHECK(!ur_camera_valid(&c));
}

/* The rule on synthetic grids: raised exactly to ground + clearance, never
 * lowered, only the bits asked for, explicit cameras untouched. */
static void test_fit_rule(void)
{
    enum { N = 16 };
    float hm[N * N];
    const float ext[2] = {15.0f, 15.0f};
    for (int i = 0; i < N * N; i++) hm[i] = 3.0f;
    ur_camera c;
    ur_camera_reference(&c, 0.0f);
    CHECK(c.fit == (UR_FIT_EYE | UR_FIT_TARGET));
    ur_camera_fit_ground(&c, hm, N, N, ext);
    CHECK(c.eye[2] == 3.0f + UR_EYE_CLEARANCE);
    CHECK(c.target[2] == 3.0f + UR_TARGET_CLEARANCE);
    CHECK(c.eye[0] == 1.0f + 0.1f * sinf(1.0f) && c.target[0] == 3.5f);   /* x, y untouched */
    /* low ground: nothing moves */
    for (int i = 0; i < N * N; i++) hm[i] = -5.0f;
    ur_camera_reference(&c, 0.0f);
    ur_camera d = c;
    ur_camera_fit_ground(&d, hm, N, N, ext);
    CHECK(!memcmp(&c, &d, sizeof c));
    /* one bit at a time; fit 0 = as given */
    for (int i = 0; i < N * N; i++) hm[i] = 3.0f;
    ur_camera_reference(&c, 0.0f);
    c.fit = UR_FIT_TARGET;
    float eye_z = c.eye[2];
    ur_camera_fit_ground(&c, hm, N, N, ext);
    CHECK(c.eye[2] == eye_z && c.target[2] == 3.0f + UR_TARGET_CLEARANCE);
    ur_camera_reference(&c, 0.0f);
    c.fit = 0;
    d = c;
    ur_camera_fit_ground(&d, hm, N, N, ext);
    CHECK(!memcmp(&c, &d, sizeof c));
    /* a slope: the ground under the eye is ug_ground_height's */
    for (int j = 0; j < N; j++)
        for (int i = 0; i < N; i++) hm[j * N + i] = 0.8f + 0.4f * (float)i;
    ur_camera_reference(&c, 0.0f);
    ur_camera_fit_ground(&c, hm, N, N, ext);
    float g = ug_ground_height(hm, N, N, ext, c.eye[0], c.eye[1]);
    CHECK(g > 0.5f && c.eye[2] == g + UR_EYE_CLEARANCE);
    /* no grid: nothing happens */
    ur_camera_reference(&c, 0.0f);
    d = c;
    ur_camera_fit_ground(&d, NULL, N, N, ext);
    CHECK(!memcmp(&c, &d, sizeof c));
}

/* The default camera over real scenes: a map whose red channel is 1
 * everywhere (2 m of base height and more: the original demo's eye at 2 m
 * would be under the ground) and the default map, over a minute of bob:
 * the eye at least 1.2 m above the ground under it, the target above the
 * ground under it. */
static void check_scene_camera(const ug_image *map, const char *what)
{
    ug_generate_desc gd = {.seed = 13, .map = map, .threads = 2};
    ug_scene *s = NULL;
    char err[UG_ERR_SIZE];
    CHECK_MSG(ug_scene_generate(&gd, &s, err) == UG_OK, "%s: %s", what, err);
    if (!s) return;
    float worst = 1e9f, worst_target = 1e9f;
    for (int k = 0; k <= 120; k++) {
        ur_camera c;
        ur_camera_reference(&c, 0.5f * (float)k);
        ur_camera_fit_ground(&c, s->height_map, s->width, s->height, s->extent);
        float ge = ug_ground_height(s->height_map, s->width, s->height, s->extent, c.eye[0], c.eye[1]);
        float gt = ug_ground_height(s->height_map, s->width, s->height, s->extent, c.target[0], c.target[1]);
        if (c.eye[2] - ge < worst) worst = c.eye[2] - ge;
        if (c.target[2] - gt < worst_target) worst_target = c.target[2] - gt;
        CHECK(ur_camera_valid(&c));
    }
    CHECK_MSG(worst >= UR_EYE_CLEARANCE - 1e-5f, "%s: the eye comes within %g m of the ground", what,
              (double)worst);
    CHECK_MSG(worst_target > 0.0f, "%s: the target comes within %g m of the ground", what, (double)worst_target);
    printf("  %s: ground %.2f..%.2f m, eye clearance >= %.3f m, target clearance >= %.3f m\n", what,
           (double)s->height_min, (double)s->height_max, (double)worst, (double)worst_target);
    ug_scene_destroy(s);
}

static void test_fit_scenes(void)
{
    enum { M = 64 };
    static uint8_t px[M * M * 4];
    for (int i = 0; i < M * M; i++) {
        px[i * 4 + 0] = 255;   /* red 1: base height 2 m everywhere */
        px[i * 4 + 1] = 128;
        px[i * 4 + 2] = 40;
        px[i * 4 + 3] = 255;
    }
    ug_image red = {M, M, px};
    check_scene_camera(&red, "red = 1 map");
    size_t len;
    const uint8_t *png = ug_default_map_png(&len);
    ug_image def = {0};
    char err[UG_ERR_SIZE];
    CHECK(ug_png_decode(png, len, &def, err) == UG_OK);
    check_scene_camera(&def, "default map");
    ug_image_free(&def);
}

static int print_fit(char **a)
{
    FILE *f = fopen(a[0], "rb");
    int w = atoi(a[1]), h = atoi(a[2]);
    if (!f || w < 1 || h < 1 || w > UG_MAX_GRID || h > UG_MAX_GRID) {
        fprintf(stderr, "cannot read %s (%dx%d)\n", a[0], w, h);
        if (f) fclose(f);
        return 2;
    }
    float *hm = malloc((size_t)w * (size_t)h * sizeof *hm);
    size_t got = hm ? fread(hm, sizeof *hm, (size_t)w * (size_t)h, f) : 0;
    fclose(f);
    if (got != (size_t)w * (size_t)h) {
        fprintf(stderr, "%s: short\n", a[0]);
        free(hm);
        return 2;
    }
    float ext[2] = {strtof(a[3], NULL), strtof(a[4], NULL)};
    ur_camera c;
    ur_camera_reference(&c, 0.0f);
    for (int i = 0; i < 3; i++) {
        c.eye[i] = strtof(a[5 + i], NULL);
        c.target[i] = strtof(a[8 + i], NULL);
    }
    c.fit = (unsigned)atoi(a[11]);
    ur_camera_fit_ground(&c, hm, w, h, ext);
    printf("%.9g %.9g %.9g %.9g %.9g %.9g\n", (double)c.eye[0], (double)c.eye[1], (double)c.eye[2],
           (double)c.target[0], (double)c.target[1], (double)c.target[2]);
    free(hm);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc == 14 && !strcmp(argv[1], "--fit")) return print_fit(argv + 2);
    RUN(test_reference);
    RUN(test_view_proj);
    RUN(test_valid);
    RUN(test_fit_rule);
    RUN(test_fit_scenes);
    return REPORT();
}
