#version 300 es
// terrain.frag - triplanar ground (u_layer 0) and the berry-leaf layer
// (u_layer 1), docs/rendering.md.
// A consumer may compile the ground with "#define UR_GROUND 1" inserted after
// the #version line: the layer is then fixed at 0 and the shader contains no
// discard, so software rasterisers (llvmpipe) can test depth before shading.
// The picture is the same either way (ground textures are opaque).
precision highp float;
precision highp int;

uniform sampler2D u_moss;    // top-down, low variant, 1.6 repeats / m
uniform sampler2D u_soil;    // top-down, high variant, 1.5 repeats / m, rotated 45 degrees
uniform sampler2D u_rock;    // sides (xz and yz planes), 0.8 repeats / m
uniform sampler2D u_leaf;    // leaf layer top-down, 1.6 repeats / m (alpha mask)
#ifdef UR_GROUND
const int u_layer = 0;
#else
uniform int u_layer;         // 0 = ground, 1 = leaf layer
#endif
uniform int u_alpha_to_coverage;  // 1: output sharpened alpha for GL_SAMPLE_ALPHA_TO_COVERAGE

in vec3 v_world;
in vec3 v_normal;
in float v_variant;

out vec4 o_color;

const float LOD_BIAS = -1.5;
const float ALPHA_CUT = 0.6;
const vec3 LIGHT = vec3(0.40824829, 0.40824829, 0.81649658);  // normalize(0.5, 0.5, 1)

float quintic(float t)
{
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

void main()
{
    vec3 n = normalize(v_normal);
    vec3 w = n * n;
    w *= w;
    w *= w;                    // |n|^8
    w /= (w.x + w.y + w.z);
    vec2 xy = v_world.xy;
    float variant = clamp(v_variant, 0.0, 1.0);
    vec4 top, side_x, side_y;
    if (u_layer == 0) {
        vec4 moss = texture(u_moss, 1.6 * xy, LOD_BIAS);
        vec2 r45 = vec2(xy.x - xy.y, xy.x + xy.y) * 0.70710678;
        vec4 soil = texture(u_soil, 1.5 * r45, LOD_BIAS);
        top = mix(moss, soil, quintic(variant));
        side_x = texture(u_rock, 0.8 * v_world.yz, LOD_BIAS);
        side_y = texture(u_rock, 0.8 * v_world.xz, LOD_BIAS);
    } else {
        vec4 leaf = texture(u_leaf, 1.6 * xy, LOD_BIAS);
        // leaves only where variant > 0.42 (the renderer skips cells whose
        // corners are all below: keep UR_LEAF_MASK_MIN in ur_renderer.c equal)
        float mask = smoothstep(0.42, 0.62, variant);
        top = vec4(leaf.rgb, leaf.a * mask);
        side_x = vec4(0.0);
        side_y = vec4(0.0);
    }
    vec4 c = w.z * top + w.x * side_x + w.y * side_y;
    if (u_layer == 1) c.rgb = top.rgb;   // transparent sides only fade alpha

    float a = 1.0;
#ifndef UR_GROUND
    if (u_alpha_to_coverage == 1) {
        // sharpened alpha: a hard edge at the cut, one pixel of coverage ramp
        a = clamp((c.a - ALPHA_CUT) / max(fwidth(c.a), 1e-4) + 0.5, 0.0, 1.0);
        if (a <= 0.0) discard;
    } else if (c.a < ALPHA_CUT) {
        discard;
    }
#endif
    vec3 col = c.rgb;
    col *= clamp(0.5 * dot(LIGHT, n) + 0.5, 0.0, 1.0);
    col *= clamp(0.3 + 2.0 * v_world.z, 0.0, 1.0);
    o_color = vec4(col, a);
}
