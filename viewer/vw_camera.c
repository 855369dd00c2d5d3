/* vw_camera.c - reference camera + fly camera. See vw_camera.h. */
#include "vw_camera.h"
#include "uc_constants.h"

#include <math.h>
#include <string.h>

#define SPEED 2.0f          /* metres per second */
#define LOOK 0.004f         /* radians per pixel of drag */
#define PITCH_MAX 1.55f

void vw_camera_reset(vw_camera *c)
{
    memset(c, 0, sizeof *c);
    ur_camera r;
    ur_camera_reference(&r, 0.0f);
    c->fov_y_deg = r.fov_y_deg > 0.0f ? r.fov_y_deg : UC_CAMERA_FOV_Y_DEG;
    c->near_z = r.near_z > 0.0f ? r.near_z : 0.1f;
    c->far_z = r.far_z > 0.0f ? r.far_z : 50.0f;
}

static void start_flying(vw_camera *c, const ur_camera *from)
{
    ur_camera r = *from;
    float d[3] = {r.target[0] - r.eye[0], r.target[1] - r.eye[1], r.target[2] - r.eye[2]};
    float len = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    memcpy(c->pos, r.eye, sizeof c->pos);
    if (len > 0.0f) {
        c->yaw = atan2f(d[1], d[0]);
        c->pitch = asinf(d[2] / len);
    }
    c->flying = 1;
}

void vw_camera_update(vw_camera *c, const vw_camera_input *in, float dt, const ur_camera *from)
{
    int moving = in->forward != 0.0f || in->right != 0.0f || in->up != 0.0f ||
                 in->look_dx != 0.0f || in->look_dy != 0.0f;
    if (!moving)
        return;
    if (!c->flying)
        start_flying(c, from);
    c->yaw -= in->look_dx * LOOK;
    c->pitch -= in->look_dy * LOOK;
    if (c->pitch > PITCH_MAX)
        c->pitch = PITCH_MAX;
    if (c->pitch < -PITCH_MAX)
        c->pitch = -PITCH_MAX;
    float cy = cosf(c->yaw), sy = sinf(c->yaw), cp = cosf(c->pitch), sp = sinf(c->pitch);
    float fwd[3] = {cy * cp, sy * cp, sp};
    float right[3] = {sy, -cy, 0.0f};
    float step = SPEED * (in->fast > 0.0f ? in->fast : 1.0f) * dt;
    for (int i = 0; i < 3; i++)
        c->pos[i] += step * (in->forward * fwd[i] + in->right * right[i]);
    c->pos[2] += step * in->up;
}

void vw_camera_get(const vw_camera *c, float t, ur_camera *out)
{
    ur_camera_reference(out, t);
    if (!c->flying)
        return;
    float cy = cosf(c->yaw), sy = sinf(c->yaw), cp = cosf(c->pitch), sp = sinf(c->pitch);
    memcpy(out->eye, c->pos, sizeof out->eye);
    out->target[0] = c->pos[0] + cy * cp;
    out->target[1] = c->pos[1] + sy * cp;
    out->target[2] = c->pos[2] + sp;
    out->up[0] = 0.0f;
    out->up[1] = 0.0f;
    out->up[2] = 1.0f;
    out->fov_y_deg = c->fov_y_deg;
    out->near_z = c->near_z;
    out->far_z = c->far_z;
    out->fit = 0;
}
