/* ur_camera.h - camera matrices (private to render/, used by its tests). */
#ifndef UR_CAMERA_H
#define UR_CAMERA_H
#include "ur.h"

/* 1 when eye, target, up are finite, eye != target, up not parallel to the
 * view direction, 0 < fov < 180 and 0 < near < far. */
int ur_camera_valid(const ur_camera *c);
/* projection * view, column-major (m[col * 4 + row]), GL clip space. */
void ur_camera_view_proj(const ur_camera *c, float aspect, float m[16]);
/* clip = m * (p, 1). */
void ur_camera_project(const float m[16], const float p[3], float clip[4]);
#endif
