/* test_render_camera.c - the reference camera, its bob and the matrices. */
#include <math.h>
#include <stdio.h>

#include "check.h"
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

int main(void)
{
    RUN(test_reference);
    RUN(test_view_proj);
    RUN(test_valid);
    return REPORT();
}
