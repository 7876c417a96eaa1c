#version 450
// An offscreen view of a mesh lit by its baked normal map, rasterized in compute with the UV
// passes' fill rule. PASS 0: per triangle, the nearest depth per pixel (atomicMin on the
// float's bits; depths are positive). PASS 1: per triangle, the lowest triangle at that depth.
// PASS 2: per pixel, the winner's perspective-correct UV, the map sampled bilinearly (object
// space as is; tangent space carried by the interpolated frame), and the previews' lighting:
// shading.glsl, light and half vector given in object space.

#include "mesh.glsl"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

// 0: per triangle span, the nearest depth; 1: per span, the lowest triangle at that depth;
// 2: per pixel, shading.
layout(constant_id = 0) const uint PASS = 0;
// The map's edge rules: 1 repeat, 0 clamp.
layout(constant_id = 1) const uint REPEAT_U = 0;
layout(constant_id = 2) const uint REPEAT_V = 0;
// 0 tangent space, 1 object space (shading.glsl).
layout(constant_id = 3) const uint SPACE = 0;
// 1: the map's +Y points down (DirectX).
layout(constant_id = 4) const uint GREEN_DOWN = 0;
// 1: a pinhole camera (perspective-correct interpolation); 0: orthographic.
layout(constant_id = 5) const uint PERSPECTIVE = 1;
// 1: the surface's colour is the albedo map's (a transfer's --albedo or --color), sampled as
// the normal map is, rather than the settings' one.
layout(constant_id = 6) const uint ALBEDO = 0;

#define PASS_PUSH \
    uint size; \
    uint triangles;  /* PASS 0 and 1: spans */ \
    uint row_stride; \
    uint map_w; \
    uint map_h;

#include "shading.glsl"

// Per corner (screen x, screen y, depth, 0), pixel centres at +0.5, y down.
layout(set = 0, binding = 0, std430) readonly buffer Screen { vec4 p[]; } screen;
// Per corner three vec4s: (u, v, w, 0), (n, 0), (t, 0), object space, v up.
layout(set = 0, binding = 1, std430) readonly buffer Attrs { vec4 a[]; } attrs;
layout(set = 0, binding = 2, std430) readonly buffer Map { uint n[]; } map;
layout(set = 0, binding = 3, std430) buffer Depth { uint d[]; } depth;
layout(set = 0, binding = 4, std430) buffer Ids { uint id[]; } ids;
layout(set = 0, binding = 5, std430) writeonly buffer Pixels { uint px[]; } pixels;
// PASS 0 and 1: (triangle, row, first column, last column) runs of pixels (bake/mesh.rs `spans`).
layout(set = 0, binding = 6, std430) readonly buffer Spans { ivec4 s[]; } spans;
// ALBEDO: per texel of the map, its colour as sRGB RGBA8 (R in the low byte).
layout(set = 0, binding = 7, std430) readonly buffer Albedo { uint c[]; } albedo;

// The albedo map's texel (c, r), linear, at the normal map's edge rules.
vec3 albedo_texel(int c, int r) {
    int w = int(pc.map_w);
    int h = int(pc.map_h);
    c = REPEAT_U != 0u ? wrap_repeat(c, w) : wrap_clamp(c, w);
    r = REPEAT_V != 0u ? wrap_repeat(r, h) : wrap_clamp(r, h);
    vec3 s = unpackUnorm4x8(albedo.c[uint(r) * pc.map_w + uint(c)]).rgb;
    return mix(s / 12.92, pow((s + 0.055) / 1.055, vec3(2.4)), greaterThan(s, vec3(0.04045)));
}

vec3 texel(int c, int r) {
    int w = int(pc.map_w);
    int h = int(pc.map_h);
    c = REPEAT_U != 0u ? wrap_repeat(c, w) : wrap_clamp(c, w);
    r = REPEAT_V != 0u ? wrap_repeat(r, h) : wrap_clamp(r, h);
    uint q = map.n[uint(r) * pc.map_w + uint(c)];
    return q == EMPTY ? vec3(0.0) : oct_unpack(q);
}

void main() {
    uint g = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * pc.row_stride;
    if (PASS == 2u) {
        if (g >= pc.size * pc.size) {
            return;
        }
        uint t = ids.id[g];
        if (t == NO_TRIANGLE) {
            pixels.px[g] = 0xFF1E1E1Eu;
            return;
        }
        vec2 p = vec2(float(g % pc.size) + 0.5, float(g / pc.size) + 0.5);
        vec4 s0 = screen.p[3u * t], s1 = screen.p[3u * t + 1u], s2 = screen.p[3u * t + 2u];
        vec3 l = lambdas(s0.xy, s1.xy, s2.xy, p);
        // Perspective-correct weights: the depths are view-space distances along the axis.
        vec3 lp = l;
        if (PERSPECTIVE != 0u) {
            lp = l / vec3(s0.z, s1.z, s2.z);
            lp /= lp.x + lp.y + lp.z;
        }
        uint a = 9u * t;
        vec2 uv = lp.x * attrs.a[a].xy + lp.y * attrs.a[a + 3u].xy + lp.z * attrs.a[a + 6u].xy;
        float x = uv.x * float(pc.map_w) - 0.5;
        float y = (1.0 - uv.y) * float(pc.map_h) - 0.5;
        int c0 = int(floor(x));
        int r0 = int(floor(y));
        float fx = x - float(c0);
        float fy = y - float(r0);
        vec3 m = bilinear(texel(c0, r0), texel(c0 + 1, r0), texel(c0, r0 + 1), texel(c0 + 1, r0 + 1), fx, fy);
        vec3 nrm = lp.x * attrs.a[a + 1u].xyz + lp.y * attrs.a[a + 4u].xyz + lp.z * attrs.a[a + 7u].xyz;
        vec3 n_hat = length(nrm) > 0.0 ? normalize(nrm) : vec3(0.0, 0.0, 1.0);
        vec3 n;
        if (SPACE == OBJECT_SPACE) {
            n = length(m) > 0.0 ? normalize(m) : n_hat;
        } else {
            vec3 tan = lp.x * attrs.a[a + 2u].xyz + lp.y * attrs.a[a + 5u].xyz + lp.z * attrs.a[a + 8u].xyz;
            vec3 t_hat = tan - n_hat * dot(n_hat, tan);
            t_hat = length(t_hat) > 0.0 ? normalize(t_hat) : vec3(1.0, 0.0, 0.0);
            float wsum = attrs.a[a].z + attrs.a[a + 3u].z + attrs.a[a + 6u].z;
            vec3 b_hat = (wsum < 0.0 ? -1.0 : 1.0) * cross(n_hat, t_hat);
            if (GREEN_DOWN != 0u) {
                m.y = -m.y;
            }
            vec3 v = m.x * t_hat + m.y * b_hat + m.z * n_hat;
            n = length(v) > 0.0 ? normalize(v) : n_hat;
        }
        vec3 colour = ALBEDO != 0u
            ? bilinear(albedo_texel(c0, r0), albedo_texel(c0 + 1, r0), albedo_texel(c0, r0 + 1), albedo_texel(c0 + 1, r0 + 1), fx, fy)
            : vec3(pc.al_r, pc.al_g, pc.al_b);
        pixels.px[g] = pack_rgba(shade_with(n, colour), 1.0);
        return;
    }
    if (g >= pc.triangles) {
        return;
    }
    ivec4 span = spans.s[g];
    uint t = uint(span.x);
    vec4 s0 = screen.p[3u * t], s1 = screen.p[3u * t + 1u], s2 = screen.p[3u * t + 2u];
    int r = span.y;
    for (int c = span.z; c <= span.w; c++) {
        vec2 p = vec2(float(c) + 0.5, float(r) + 0.5);
        if (!covers(s0.xy, s1.xy, s2.xy, p)) {
            continue;
        }
        vec3 l = lambdas(s0.xy, s1.xy, s2.xy, p);
        // In perspective 1/z is linear in screen space; orthographically z is.
        precise float z = PERSPECTIVE != 0u ? 1.0 / (l.x / s0.z + l.y / s1.z + l.z / s2.z)
                                               : l.x * s0.z + l.y * s1.z + l.z * s2.z;
        uint i = uint(r) * pc.size + uint(c);
        uint bits = floatBitsToUint(z);
        if (PASS == 0u) {
            atomicMin(depth.d[i], bits);
        } else if (depth.d[i] == bits) {
            atomicMin(ids.id[i], t);
        }
    }
}
