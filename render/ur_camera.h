/* ur_camera.h - camera matrices (private to render/, used by its tests). */
#ifndef UR_CAMERA_H
#define UR_CAMERA_H
#include "ur.h"

/* ur_camera_valid: ur.h. */
/* projection * view, column-major (m[col * 4 + row]), GL clip space. */
void ur_camera_view_proj(const ur_camera *c, float aspect, float m[16]);
/* clip = m * (p, 1). */
void ur_camera_project(const float m[16], const float p[3], float clip[4]);
#endif
