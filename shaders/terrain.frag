#version 300 es
// terrain.frag - triplanar ground and the berry-leaf layer, docs/rendering.md.
// The consumer inserts the variant right after the #version line
// (docs/rendering.md), one of
//   #define UR_GROUND 1       the ground: no discard, so a software
//                             rasteriser (llvmpipe) tests depth before shading
//   #define UR_LEAF_LAYER 1   the leaf layer, alpha-tested (discard below the cut)
//   #define UR_LEAF_LAYER 1 and #define UR_ALPHA_TO_COVERAGE 1
//                             the leaf layer, multisampled: sharpened alpha
//   #define UR_GROUND 1 and #define UR_BAKE 1
//                             the ground's base colour for the glTF export
//                             (render/ur_bake.c, docs/formats.md): drawn
//                             top-down into the ground's texture square; the
//                             same albedo and height darkening, no light term
//                             (the engine lights the mesh), LOD bias 0 (the
//                             texels are the bake's, seen face-on)
// Compile-time variants rather than uniforms: llvmpipe runs both sides of
// every branch, so the leaf layer would pay for the ground's fetches.
precision highp float;
precision highp int;

uniform sampler2D u_moss;    // top-down, low variant, 1.6 repeats / m
uniform sampler2D u_soil;    // top-down, high variant, 1.5 repeats / m, rotated 45 degrees
uniform sampler2D u_rock;    // sides (the yz or the xz plane), 0.8 repeats / m
uniform sampler2D u_leaf;    // leaf layer top-down, 1.6 repeats / m (alpha mask)
#if defined(UR_GROUND) == defined(UR_LEAF_LAYER)
#error "terrain.frag: define exactly one of UR_GROUND and UR_LEAF_LAYER"
#endif
#if defined(UR_BAKE) && !defined(UR_GROUND)
#error "terrain.frag: UR_BAKE is a variant of UR_GROUND"
#endif

in vec3 v_world;
in vec3 v_normal;
in float v_variant;
in float v_ao;               // ambient occlusion, 1 = open (terrain.vert)
in vec2 v_tint;              // large-scale patches: brightness, dryness (terrain.vert)

out vec4 o_color;

#ifdef UR_BAKE
const float LOD_BIAS = 0.0;
const float GRAD_SCALE = 1.0;          // 2^LOD_BIAS
#else
const float LOD_BIAS = -1.5;
const float GRAD_SCALE = 0.35355339;   // 2^LOD_BIAS
#endif
const float ALPHA_CUT = 0.6;
const vec3 LIGHT = vec3(0.40824829, 0.40824829, 0.81649658);  // normalize(0.5, 0.5, 1)

float quintic(float t)
{
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

void main()
{
    vec3 n = normalize(v_normal);
    // the top-down textures on slopes up to about 28 degrees, rock from
    // about 42 (docs/reference.md: the reference's |n|^8 weights show rock only past 45: too
    // few of the floor's slopes)
    float top_w = smoothstep(0.74, 0.88, n.z);
    vec3 w = vec3(0.5 * (1.0 - top_w), 0.5 * (1.0 - top_w), top_w);
    vec2 xy = v_world.xy;
    float variant = clamp(v_variant, 0.0, 1.0);
    vec4 top, side;
#ifdef UR_GROUND
    {
        vec4 moss = texture(u_moss, 1.6 * xy, LOD_BIAS);
        vec2 r45 = vec2(xy.x - xy.y, xy.x + xy.y) * 0.70710678;
        vec4 soil = texture(u_soil, 1.5 * r45, LOD_BIAS);
        // large-scale patches the textures' repeats cannot show: lighter
        // and darker moss, dry yellow-brown moss
        moss.rgb = mix(moss.rgb, moss.rgb * vec3(1.12, 0.94, 0.62), v_tint.y) * v_tint.x;
        top = mix(moss, soil, quintic(clamp((variant - 0.25) * 2.5, 0.0, 1.0)));
        // one rock fetch, from the side plane the normal faces most; its
        // gradients are those of that plane's own continuous mapping, so the
        // switch along |n.x| = |n.y| leaves no mip seam (textureGrad takes no
        // bias: the gradients are scaled by 2^LOD_BIAS instead)
        vec2 uv_x = 0.8 * v_world.yz, uv_y = 0.8 * v_world.xz;
        bool plane_x = abs(n.x) > abs(n.y);
        vec2 uv = plane_x ? uv_x : uv_y;
        vec2 gx = GRAD_SCALE * (plane_x ? dFdx(uv_x) : dFdx(uv_y));
        vec2 gy = GRAD_SCALE * (plane_x ? dFdy(uv_x) : dFdy(uv_y));
        side = textureGrad(u_rock, uv, gx, gy);
    }
#else
    {
        vec4 leaf = texture(u_leaf, 1.6 * xy, LOD_BIAS);
        // leaves only where variant > 0.55 (the renderer skips cells whose
        // corners are all below: keep UR_LEAF_MASK_MIN in ur_renderer.c equal)
        float mask = smoothstep(0.55, 0.75, variant);
        top = vec4(leaf.rgb, leaf.a * mask);
        side = vec4(0.0);
    }
#endif
    vec4 c = w.z * top + (w.x + w.y) * side;
#ifdef UR_LEAF_LAYER
    c.rgb = top.rgb;   // transparent sides only fade alpha
#endif

    float a = 1.0;
#if defined(UR_LEAF_LAYER) && defined(UR_ALPHA_TO_COVERAGE)
    // sharpened alpha: a hard edge at the cut, one pixel of coverage ramp
    a = clamp((c.a - ALPHA_CUT) / max(fwidth(c.a), 1e-4) + 0.5, 0.0, 1.0);
    if (a <= 0.0) discard;
#elif defined(UR_LEAF_LAYER)
    if (c.a < ALPHA_CUT) discard;
#endif
    vec3 col = c.rgb;
#ifndef UR_BAKE
    col *= clamp(0.5 * dot(LIGHT, n) + 0.5, 0.0, 1.0);
#endif
    col *= clamp(0.3 + 2.0 * v_world.z, 0.0, 1.0);
    col *= v_ao;
    o_color = vec4(col, a);
}
