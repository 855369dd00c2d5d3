/* fmath.c - deterministic sin/cos (see fmath.h). */
#include "fmath.h"

void ug_sincos_turns(float t, float *s, float *c)
{
    t = ug_clamp_coord(t);
    float x = t - (float)ug_floor_i(t); /* [0, 1], exact */
    float q = x * 4.0f;                 /* quarter turns, exact */
    int32_t k = ug_floor_i(q + 0.5f);   /* nearest quadrant 0..4 */
    float r = (q - (float)k) * (UG_PI_F * 0.5f); /* [-pi/4, pi/4] */
    float r2 = r * r;
    /* Cephes sinf / cosf minimax coefficients. */
    float sr = r + r * r2 * (-1.6666654611e-1f + r2 * (8.3321608736e-3f + r2 * -1.9515295891e-4f));
    float cr = 1.0f - 0.5f * r2 +
               r2 * r2 * (4.166664568298827e-2f + r2 * (-1.388731625493765e-3f + r2 * 2.443315711809948e-5f));
    switch (k & 3) {
    case 0: *s = sr; *c = cr; break;
    case 1: *s = cr; *c = -sr; break;
    case 2: *s = -sr; *c = -cr; break;
    default: *s = -cr; *c = sr; break;
    }
}

float ug_sinf(float x)
{
    float s, c;
    ug_sincos_turns(x * 0.15915494309189535f, &s, &c);
    return s;
}

float ug_cosf(float x)
{
    float s, c;
    ug_sincos_turns(x * 0.15915494309189535f, &s, &c);
    return c;
}
