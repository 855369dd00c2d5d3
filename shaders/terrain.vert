#version 300 es
// terrain.vert - ground and leaf layer (the same mesh, docs/rendering.md).
// The mesh is the (W+2) x (H+2) vertex grid of the ground-mesh contract:
// vertex (a, b) sits at the centre of texel (a-1, b-1), except the border
// ring a = 0 / W+1 (x = 0 / extent.x) and b = 0 / H+1 (y = 0 / extent.y),
// which takes the height of the nearest edge texel. Heights are R32F
// textures read with texelFetch only (float textures are not filterable in
// GLES 3.0 / WebGL2), so displacement is exact at every vertex and linear in
// between, as ug_ground_height() computes it.
precision highp float;
precision highp int;
precision highp sampler2D;

layout(location = 0) in vec2 a_grid;   // (a, b): 0 .. W+1, 0 .. H+1

uniform mat4 u_view_proj;
uniform highp sampler2D u_height;      // R32F, W x H, metres: ground or leaf layer
uniform highp sampler2D u_variant;     // R32F, W x H, [0, 1]
uniform highp sampler2D u_ao;          // R32F, W x H, [0, 1]: the ground's ambient occlusion
uniform float u_ao_on;                 // 1: ambient occlusion applied, 0: off
uniform ivec2 u_grid;                  // W, H
uniform vec2 u_extent;                 // metres

#ifdef UR_VERTEX_LAYOUT
// World tiles (docs/rendering.md, "Worlds"), "#define UR_VERTEX_LAYOUT 1"
// after the #version line: the grids are vertex-centred, (n+1) x (n+1)
// samples with u_grid = n+1, and the mesh is the (n+3) x (n+3) vertex grid
// where vertex (a, b) is sample (a-1, b-1) at (a-1, b-1) * u_spacing from
// the tile's corner; the ring a, b = 0 / n+2 repeats the edge samples
// u_skirt metres lower (skirts: they close the cracks between levels).
// Shading positions are relative to the frame's anchor (u_origin); for
// drawing, u_view_proj takes the tile's own frame (corner at 0, z
// absolute) to clip space, built from the tile's offset to the eye in
// double on the CPU: no world coordinate is ever a float.
uniform float u_spacing;               // metres between samples
uniform float u_skirt;                 // metres
uniform vec2 u_origin;                 // tile corner - anchor, metres
#endif

out vec3 v_world;
out vec3 v_normal;
out float v_variant;
out float v_ao;
out vec2 v_tint;                       // large-scale patches: brightness, dryness

// value noise on the integer lattice (lowbias32 hash), smooth interpolation,
// in [0, 1]: the ground's large-scale patches, per vertex
float lattice(ivec2 p)
{
    uint h = uint(p.x) * 0x8da6b343u ^ uint(p.y) * 0xd8163841u;
    h ^= h >> 16;
    h *= 0x7feb352du;
    h ^= h >> 15;
    h *= 0x846ca68bu;
    h ^= h >> 16;
    return float(h >> 8) * (1.0 / 16777216.0);
}

float vnoise(vec2 p)
{
    vec2 fl = floor(p), t = p - fl;
    t = t * t * (3.0 - 2.0 * t);
    ivec2 i = ivec2(fl);
    float a = mix(lattice(i), lattice(i + ivec2(1, 0)), t.x);
    float b = mix(lattice(i + ivec2(0, 1)), lattice(i + ivec2(1, 1)), t.x);
    return mix(a, b, t.y);
}

float fetch_h(ivec2 i)
{
    return texelFetch(u_height, clamp(i, ivec2(0), u_grid - 1), 0).r;
}

void main()
{
    ivec2 g = ivec2(a_grid + 0.5);
    ivec2 i = clamp(g - 1, ivec2(0), u_grid - 1);
#ifdef UR_VERTEX_LAYOUT
    vec2 cell = vec2(u_spacing);
    vec2 local = vec2(i) * u_spacing;
    vec2 xy = local + u_origin;
    bool ring = g.x == 0 || g.y == 0 || g.x == u_grid.x + 1 || g.y == u_grid.y + 1;
    float z = fetch_h(i) - (ring ? u_skirt : 0.0);
#else
    vec2 cell = u_extent / vec2(u_grid);
    vec2 xy = (vec2(g - 1) + 0.5) * cell;
    if (g.x == 0) xy.x = 0.0;
    if (g.x == u_grid.x + 1) xy.x = u_extent.x;
    if (g.y == 0) xy.y = 0.0;
    if (g.y == u_grid.y + 1) xy.y = u_extent.y;
    float z = fetch_h(i);
#endif

    // Normal: central differences of the neighbouring texels (one cell,
    // ~5.9 cm, each side; one-sided at the edges), n = (-dz/dx, -dz/dy, 1),
    // interpolated across triangles so shading is smooth everywhere.
    ivec2 l = max(i - ivec2(1, 0), ivec2(0)), r = min(i + ivec2(1, 0), u_grid - 1);
    ivec2 d = max(i - ivec2(0, 1), ivec2(0)), u = min(i + ivec2(0, 1), u_grid - 1);
    float dx = max(float(r.x - l.x) * cell.x, 1e-6);
    float dy = max(float(u.y - d.y) * cell.y, 1e-6);
    v_normal = vec3((fetch_h(l) - fetch_h(r)) / dx, (fetch_h(d) - fetch_h(u)) / dy, 1.0);

    v_variant = texelFetch(u_variant, i, 0).r;
    v_ao = mix(1.0, texelFetch(u_ao, i, 0).r, u_ao_on);
    float bright = smoothstep(0.2, 0.8, 0.45 * vnoise(xy * 0.55 + 3.7) + 0.35 * vnoise(xy * 1.7 + 11.3) +
                                          0.2 * vnoise(xy * 4.3 + 5.9));
    v_tint = vec2(0.85 + 0.4 * bright, 0.8 * smoothstep(0.5, 0.8, vnoise(xy * 0.45 + 23.1)));
    v_world = vec3(xy, z);
#ifdef UR_VERTEX_LAYOUT
    gl_Position = u_view_proj * vec4(local, z, 1.0);
#else
    gl_Position = u_view_proj * vec4(v_world, 1.0);
#endif
}
