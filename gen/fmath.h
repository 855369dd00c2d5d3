/* fmath.h - the library's own deterministic float maths (internal).
 *
 * Only IEEE-754 binary32 additions, multiplications and conversions, in a
 * fixed order: the results are identical on every machine, compiler and
 * optimisation level (the build uses -ffp-contract=off). No libm
 * transcendental function is used anywhere in generated output.
 */
#ifndef UG_FMATH_H
#define UG_FMATH_H

#include <stdint.h>

#define UG_PI_F 3.14159265358979323846f

/* Largest |x| accepted by ug_floor_i; larger values (and NaN) are clamped so
 * the float -> int conversion is always defined. */
#define UG_FLOOR_LIMIT 1.0e9f

static inline float ug_clamp_coord(float x)
{
    if (!(x >= -UG_FLOOR_LIMIT)) /* also catches NaN */
        x = -UG_FLOOR_LIMIT;
    if (x > UG_FLOOR_LIMIT)
        x = UG_FLOOR_LIMIT;
    return x;
}

/* floor(x) as an int for |x| <= UG_FLOOR_LIMIT (branch-free, vectorisable:
 * truncate, then subtract one where truncation rounded up). */
static inline int32_t ug_floor_i(float x)
{
    int32_t i = (int32_t)x;
    return i - (int32_t)(x < (float)i);
}

/* Quintic fade 6t^5 - 15t^4 + 10t^3 (C2-continuous interpolation weight). */
static inline float ug_fade(float t) { return t * t * t * (t * (t * 6.0f - 15.0f) + 10.0f); }

static inline float ug_lerp(float a, float b, float t) { return a + (b - a) * t; }

static inline float ug_clampf(float x, float lo, float hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

/* ------------------------------------------------------------ 4-lane SIMD
 * GCC/Clang vector extensions (SSE2 on x86-64, NEON on arm64; plain scalar
 * code at -O0). Each lane does exactly the IEEE operation the scalar code
 * does, so vector and scalar paths give the same bits. */
typedef float ug_vf __attribute__((vector_size(16)));
typedef int32_t ug_vi __attribute__((vector_size(16)));
typedef uint32_t ug_vu __attribute__((vector_size(16)));
#define UG_VW 4

static inline ug_vf ug_vf1(float x) { return (ug_vf){x, x, x, x}; }
static inline ug_vu ug_vu1(uint32_t x) { return (ug_vu){x, x, x, x}; }
static inline ug_vf ug_vf_load(const float *p)
{
    ug_vf v;
    __builtin_memcpy(&v, p, sizeof v);
    return v;
}
static inline void ug_vf_store(float *p, ug_vf v) { __builtin_memcpy(p, &v, sizeof v); }
/* m ? a : b per lane, m a comparison result (all ones or zero). */
static inline ug_vf ug_vsel(ug_vi m, ug_vf a, ug_vf b)
{
    return (ug_vf)(((ug_vi)a & m) | ((ug_vi)b & ~m));
}
static inline ug_vf ug_vclamp_coord(ug_vf x)
{
    x = ug_vsel((ug_vi)(x >= ug_vf1(-UG_FLOOR_LIMIT)), x, ug_vf1(-UG_FLOOR_LIMIT));
    return ug_vsel((ug_vi)(x > ug_vf1(UG_FLOOR_LIMIT)), ug_vf1(UG_FLOOR_LIMIT), x);
}
static inline ug_vi ug_vfloor_i(ug_vf x)
{
    ug_vi i = __builtin_convertvector(x, ug_vi);
    return i + (ug_vi)(x < __builtin_convertvector(i, ug_vf));
}
static inline ug_vf ug_vi_to_f(ug_vi i) { return __builtin_convertvector(i, ug_vf); }
static inline ug_vf ug_vfade(ug_vf t)
{
    return t * t * t * (t * (t * ug_vf1(6.0f) - ug_vf1(15.0f)) + ug_vf1(10.0f));
}

/* sin and cos of 2*pi*t (t in turns, any finite value; accuracy about 1e-7
 * absolute for |t| < 2^20). Minimax polynomials on [-pi/4, pi/4] after exact
 * quadrant reduction. */
void ug_sincos_turns(float t, float *s, float *c);
/* sin / cos of x radians (x * (1 / 2pi) turns). */
float ug_sinf(float x);
float ug_cosf(float x);

#endif
