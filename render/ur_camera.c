/* ur_camera.c - the reference camera and its bob (docs/reference.md), the camera
 * rule that keeps the default camera above the ground, and the
 * view-projection matrix the shaders take (column-major, GL clip space). */
#include <math.h>

#include "uc_constants.h"
#include "ur.h"
#include "ur_camera.h"

void ur_camera_reference(ur_camera *c, float t)
{
    /* the values: assets/constants.json's "camera" (uc_constants.h) */
    static const float eye[3] = UC_CAMERA_EYE, target[3] = UC_CAMERA_TARGET, up[3] = UC_CAMERA_UP;
    static const float amp[3] = UC_CAMERA_BOB_AMPLITUDE, freq[3] = UC_CAMERA_BOB_FREQUENCY,
                       phase[3] = UC_CAMERA_BOB_PHASE;
    for (int i = 0; i < 3; i++) {
        c->eye[i] = eye[i] + amp[i] * sinf(freq[i] * t + phase[i]);
        c->target[i] = target[i];
        c->up[i] = up[i];
    }
    c->fov_y_deg = UC_CAMERA_FOV_Y_DEG;
    c->near_z = UC_CAMERA_NEAR_Z;
    c->far_z = UC_CAMERA_FAR_Z;
    c->fit = UR_FIT_EYE | UR_FIT_TARGET;
}

void ur_camera_fit_ground(ur_camera *c, const float *height_map, int width, int height, const float extent[2])
{
    if (!c || !height_map || width < 1 || height < 1) return;
    if (c->fit & UR_FIT_EYE) {
        float g = ug_ground_height(height_map, width, height, extent, c->eye[0], c->eye[1]) + UR_EYE_CLEARANCE;
        if (c->eye[2] < g) c->eye[2] = g;
    }
    if (c->fit & UR_FIT_TARGET) {
        float g = ug_ground_height(height_map, width, height, extent, c->target[0], c->target[1]) +
                  UR_TARGET_CLEARANCE;
        if (c->target[2] < g) c->target[2] = g;
    }
}

static void normalize3(float v[3])
{
    float l = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (l > 0.0f) {
        v[0] /= l;
        v[1] /= l;
        v[2] /= l;
    }
}

static void cross3(float o[3], const float a[3], const float b[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

int ur_camera_valid(const ur_camera *c)
{
    float f[3] = {c->target[0] - c->eye[0], c->target[1] - c->eye[1], c->target[2] - c->eye[2]};
    float s[3];
    cross3(s, f, c->up);
    for (int i = 0; i < 3; i++)
        if (!isfinite(c->eye[i]) || !isfinite(c->target[i]) || !isfinite(c->up[i])) return 0;
    if (!(f[0] * f[0] + f[1] * f[1] + f[2] * f[2] > 1e-12f)) return 0;
    if (!(s[0] * s[0] + s[1] * s[1] + s[2] * s[2] > 1e-12f)) return 0;
    if (!(c->fov_y_deg > 0.0f && c->fov_y_deg < 180.0f)) return 0;
    if (!(c->near_z > 0.0f && c->far_z > c->near_z)) return 0;
    return 1;
}

void ur_camera_view_proj(const ur_camera *c, float aspect, float m[16])
{
    /* view = lookAt(eye, target, up), as gl-matrix mat4.lookAt */
    float f[3] = {c->target[0] - c->eye[0], c->target[1] - c->eye[1], c->target[2] - c->eye[2]};
    normalize3(f);
    float s[3], u[3];
    cross3(s, f, c->up);
    normalize3(s);
    cross3(u, s, f);
    float v[16] = {s[0], u[0], -f[0], 0.0f, s[1], u[1], -f[1], 0.0f, s[2], u[2], -f[2], 0.0f,
                   -(s[0] * c->eye[0] + s[1] * c->eye[1] + s[2] * c->eye[2]),
                   -(u[0] * c->eye[0] + u[1] * c->eye[1] + u[2] * c->eye[2]),
                   f[0] * c->eye[0] + f[1] * c->eye[1] + f[2] * c->eye[2], 1.0f};
    /* projection = perspective(fovy, aspect, near, far), as mat4.perspective */
    float ft = 1.0f / tanf(c->fov_y_deg * 3.14159265358979f / 360.0f);
    float nf = 1.0f / (c->near_z - c->far_z);
    float p[16] = {ft / aspect, 0, 0, 0, 0, ft, 0, 0, 0, 0, (c->far_z + c->near_z) * nf, -1.0f,
                   0, 0, 2.0f * c->far_z * c->near_z * nf, 0};
    for (int col = 0; col < 4; col++)
        for (int row = 0; row < 4; row++) {
            float acc = 0.0f;
            for (int k = 0; k < 4; k++) acc += p[k * 4 + row] * v[col * 4 + k];
            m[col * 4 + row] = acc;
        }
}

void ur_camera_project(const float m[16], const float p[3], float clip[4])
{
    for (int row = 0; row < 4; row++)
        clip[row] = m[0 * 4 + row] * p[0] + m[1 * 4 + row] * p[1] + m[2 * 4 + row] * p[2] + m[3 * 4 + row];
}
