#version 300 es
// foliage.frag - albedo (texture times u_color), alpha test or sharpened
// alpha-to-coverage, half-Lambert light and the height darkening.
// The consumer inserts the material's variant right after the #version line
// (docs/rendering.md), exactly one of
//   #define UR_OPAQUE 1              trunks and saplings: no alpha code
//   #define UR_ALPHA_TEST 1          leaves, single-sampled: discard alpha <= 0.5
//   #define UR_ALPHA_TO_COVERAGE 1   leaves, multisampled: sharpened alpha
// and for an untextured material also "#define UR_FLAT 1" (albedo = u_color,
// or u_color2 where the model's u is 1).
// Compile-time variants rather than uniforms: a software rasteriser
// (llvmpipe) runs both sides of every branch, so dead fetches cost time.
precision highp float;
precision highp int;

#if !defined(UR_OPAQUE) && !defined(UR_ALPHA_TEST) && !defined(UR_ALPHA_TO_COVERAGE)
#error "foliage.frag: define UR_OPAQUE, UR_ALPHA_TEST or UR_ALPHA_TO_COVERAGE"
#endif

uniform sampler2D u_albedo;       // bark, leaf_bush, leaf_shrub (not read with UR_FLAT)
uniform vec4 u_color;             // multiplies the albedo; with UR_FLAT the albedo itself
uniform vec4 u_color2;            // UR_FLAT only: the albedo where u = 1 (sapling leaves)

in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
in float v_ao;                    // ambient occlusion, 1 = open (foliage.vert)

out vec4 o_color;

const float LOD_BIAS = -1.5;
const float ALPHA_CUT = 0.5;
const vec3 LIGHT = vec3(0.40824829, 0.40824829, 0.81649658);  // normalize(0.5, 0.5, 1)

void main()
{
#ifdef UR_FLAT
    vec4 c = mix(u_color, u_color2, v_uv.x);   // u = 0: stem, u = 1: leaf
#else
    vec4 c = texture(u_albedo, v_uv, LOD_BIAS) * u_color;
#endif
    float a = 1.0;
#if defined(UR_ALPHA_TO_COVERAGE)
    a = clamp((c.a - ALPHA_CUT) / max(fwidth(c.a), 1e-4) + 0.5, 0.0, 1.0);
    if (a <= 0.0) discard;
#elif defined(UR_ALPHA_TEST)
    if (c.a <= ALPHA_CUT) discard;
#endif
    vec3 n = normalize(v_normal);
    // two-sided leaves: the back face mirrors the horizontal part only, so
    // upward-leaning card normals stay upward
    if (!gl_FrontFacing) n = vec3(-n.xy, n.z);
    vec3 col = c.rgb * (0.5 * clamp(dot(n, LIGHT), 0.0, 1.0) + 0.5);
    col *= clamp(0.3 + 2.0 * v_world.z, 0.0, 1.0);
    col *= v_ao;
    o_color = vec4(col, a);
}
