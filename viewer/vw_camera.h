/*
 * vw_camera.h - the viewer's camera: the reference camera (ur.h, bobbing with
 * time) until the user moves, then a fly camera (position + yaw/pitch) that
 * starts where the reference camera was. vw_camera_reset goes back.
 * Not part of any generated output: libm is fine here.
 */
#ifndef VW_CAMERA_H
#define VW_CAMERA_H

#include "ur.h"

typedef struct vw_camera {
    int flying;          /* 0: reference camera at bob time t */
    float pos[3];        /* fly camera eye */
    float yaw, pitch;    /* radians; yaw from +x towards +y, pitch up from the xy plane */
    float fov_y_deg, near_z, far_z;
} vw_camera;

typedef struct vw_camera_input {
    float forward, right, up;  /* -1..1 each (keys) */
    float fast;                /* 1 normal, >1 faster */
    float look_dx, look_dy;    /* mouse drag in pixels */
} vw_camera_input;

void vw_camera_reset(vw_camera *c);
/* Move by input over dt seconds; leaves reference mode on any input, starting
 * from `from`, the camera drawn now (the reference camera after the ground
 * rule: ur_renderer_camera). */
void vw_camera_update(vw_camera *c, const vw_camera_input *in, float dt, const ur_camera *from);
/* The ur_camera to draw with at bob time t: the reference camera (fit bits
 * set: the renderer keeps it above the ground) or the fly camera (fit 0:
 * drawn where the user flew it). */
void vw_camera_get(const vw_camera *c, float t, ur_camera *out);

#endif
