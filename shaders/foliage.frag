#version 300 es
// foliage.frag - albedo (texture times u_color), alpha test or sharpened
// alpha-to-coverage, half-Lambert light and the height darkening.
precision highp float;
precision highp int;

uniform sampler2D u_albedo;       // bark, leaf_bush, leaf_shrub, or 1x1 white (sapling)
uniform vec4 u_color;             // multiplies the albedo: sapling (92, 63, 83) / 255
uniform int u_alpha_test;         // 1: leaves (discard alpha <= 0.5), 0: opaque
uniform int u_alpha_to_coverage;  // 1: output sharpened alpha for GL_SAMPLE_ALPHA_TO_COVERAGE

in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;

out vec4 o_color;

const float LOD_BIAS = -1.5;
const float ALPHA_CUT = 0.5;
const vec3 LIGHT = vec3(0.40824829, 0.40824829, 0.81649658);  // normalize(0.5, 0.5, 1)

void main()
{
    vec4 c = texture(u_albedo, v_uv, LOD_BIAS) * u_color;
    float a = 1.0;
    if (u_alpha_test == 1) {
        if (u_alpha_to_coverage == 1) {
            a = clamp((c.a - ALPHA_CUT) / max(fwidth(c.a), 1e-4) + 0.5, 0.0, 1.0);
            if (a <= 0.0) discard;
        } else if (c.a <= ALPHA_CUT) {
            discard;
        }
    }
    vec3 n = normalize(v_normal);
    // two-sided leaves: the back face mirrors the horizontal part only, so
    // upward-leaning card normals stay upward
    if (!gl_FrontFacing) n = vec3(-n.xy, n.z);
    vec3 col = c.rgb * (0.5 * clamp(dot(n, LIGHT), 0.0, 1.0) + 0.5);
    col *= clamp(0.3 + 2.0 * v_world.z, 0.0, 1.0);
    o_color = vec4(col, a);
}
