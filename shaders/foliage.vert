#version 300 es
// foliage.vert - the four instanced kinds (docs/rendering.md). One draw per
// kind; the model matrix is a per-instance attribute (divisor 1).
precision highp float;

layout(location = 0) in vec3 a_position;   // model space, metres, z up
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;         // OBJ convention: v = 0 is the image's bottom row
layout(location = 3) in mat4 a_model;      // locations 3..6: columns of the instance matrix

uniform mat4 u_view_proj;
uniform float u_uv_world;   // > 0: shift uv by the instance's world xy times this (bush)
uniform highp sampler2D u_ao;  // R32F, W x H: the ground's ambient occlusion (terrain.vert)
uniform float u_ao_on;      // 1: ambient occlusion applied, 0: off
uniform vec3 u_ao_kind;     // x: darkening at the foot, y: metres over which it fades,
                            // z: share of the ground's occlusion left at the top
uniform ivec2 u_grid;       // the ground grid: W, H
uniform vec2 u_extent;      // metres

out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
out float v_ao;

void main()
{
    vec4 wp = a_model * vec4(a_position, 1.0);
    mat3 m = mat3(a_model);
    // cofactor matrix = det(m) * inverse(transpose(m)): correct normals under
    // the non-uniform z stretch, no inverse needed
    mat3 cof = mat3(cross(m[1], m[2]), cross(m[2], m[0]), cross(m[0], m[1]));
    v_normal = cof * a_normal;
    v_uv = vec2(a_uv.x, 1.0 - a_uv.y) + u_uv_world * a_model[3].xy;
    v_world = wp.xyz;
    // ambient occlusion: the ground's at the instance's foot, darker at the
    // foot (bush undersides, trunk feet), fading over u_ao_kind.y metres up
    ivec2 ti = clamp(ivec2(a_model[3].xy / u_extent * vec2(u_grid)), ivec2(0), u_grid - 1);
    float g = texelFetch(u_ao, ti, 0).r;
    float up = smoothstep(0.0, u_ao_kind.y, wp.z - a_model[3].z);
    float ao = mix(g * u_ao_kind.x, mix(1.0, g, u_ao_kind.z), up);
    v_ao = mix(1.0, ao, u_ao_on);
    gl_Position = u_view_proj * wp;
}
