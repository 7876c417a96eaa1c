#version 450
// The mesh bake per texel: the covering triangle's frame interpolated at the texel centre
// and Blinn's perturbed normal on it (SPACE 1, object space), or the tangent-space normal
// from the core bake's derivatives (SPACE 0, which the mesh only masks). Texels no triangle
// covers are EMPTY, for the padding passes. The CPU reference is math::mesh::reference_bake.

#include "mesh.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

// 0 tangent space, 1 object space (as in the previews and math::shading::Space).
layout(constant_id = 0) const uint SPACE = 1;
// Texels per invocation along a row (the bake's own choice: more on CPU devices).
layout(constant_id = 1) const uint TEXELS = 1;

// The map's edge rules: 1 repeat, 0 clamp.
layout(constant_id = 2) const uint REPEAT_U = 0;
layout(constant_id = 3) const uint REPEAT_V = 0;
// Tangent space: 1 when +Y points down (DirectX).
layout(constant_id = 4) const uint GREEN_DOWN = 0;

layout(push_constant, std430) uniform Push {
    uint width;
    uint height;
} pc;

layout(set = 0, binding = 0, std430) readonly buffer Ids { uint id[]; } ids;
layout(set = 0, binding = 1, std430) readonly buffer Corners { float xy[]; } corners;
// Per corner three vec4s: (n, L_u), (t, L_v), (k_u, k_v, w, 0); see math::mesh::corner_factors.
layout(set = 0, binding = 2, std430) readonly buffer Frames { vec4 f[]; } frames;
// Per texel (g_x, g_y), Y up: gradients (SPACE 1) or the core bake's B_u, B_v (SPACE 0).
layout(set = 0, binding = 3, std430) readonly buffer Field { vec2 g[]; } field;
layout(set = 0, binding = 4, std430) writeonly buffer Out { uint n[]; } outn;


// The first texel-space copy of centre (c, r) in the triangle's box (repeat), else itself.
float unwrapped(int i, float lo, int n, uint repeat_axis) {
    if (repeat_axis == 0u) {
        return float(i) + 0.5;
    }
    int first = int(ceil(lo - 0.5));
    int k = first - i;
    int q = k >= 0 ? (k + n - 1) / n : -((-k) / n);
    return float(i + n * q) + 0.5;
}

void shade_texel(uint c, uint r) {
    uint i = r * pc.width + c;
    uint t = ids.id[i];
    if (t == NO_TRIANGLE) {
        outn.n[i] = EMPTY;
        return;
    }
    vec2 g = field.g[i];
    if (SPACE == 0u) {
        vec3 n = unit(vec3(-g.x, -g.y, 1.0), vec3(0.0, 0.0, 1.0));
        if (GREEN_DOWN != 0u) {
            n.y = -n.y;
        }
        outn.n[i] = oct_pack(n);
        return;
    }
    uint b = 6u * t;
    vec2 v0 = vec2(corners.xy[b], corners.xy[b + 1u]);
    vec2 v1 = vec2(corners.xy[b + 2u], corners.xy[b + 3u]);
    vec2 v2 = vec2(corners.xy[b + 4u], corners.xy[b + 5u]);
    vec2 p = vec2(unwrapped(int(c), min(v0.x, min(v1.x, v2.x)), int(pc.width), REPEAT_U),
                  unwrapped(int(r), min(v0.y, min(v1.y, v2.y)), int(pc.height), REPEAT_V));
    vec2 e1 = v1 - v0;
    vec2 e2 = v2 - v0;
    float area = e1.x * e2.y - e1.y * e2.x;
    vec3 l;
    l.x = ((v2.x - v1.x) * (p.y - v1.y) - (v2.y - v1.y) * (p.x - v1.x)) / area;
    l.y = ((v0.x - v2.x) * (p.y - v2.y) - (v0.y - v2.y) * (p.x - v2.x)) / area;
    l.z = ((v1.x - v0.x) * (p.y - v0.y) - (v1.y - v0.y) * (p.x - v0.x)) / area;
    l = clamp(l, 0.0, 1.0);
    l /= l.x + l.y + l.z;

    uint f = 9u * t;
    vec4 a0 = frames.f[f], a1 = frames.f[f + 1u], a2 = frames.f[f + 2u];
    vec4 b0 = frames.f[f + 3u], b1 = frames.f[f + 4u], b2 = frames.f[f + 5u];
    vec4 c0 = frames.f[f + 6u], c1 = frames.f[f + 7u], c2 = frames.f[f + 8u];
    vec4 nl_u = l.x * a0 + l.y * b0 + l.z * c0;  // (normal, L_u)
    vec4 tl_v = l.x * a1 + l.y * b1 + l.z * c1;  // (tangent, L_v)
    vec4 kk = l.x * a2 + l.y * b2 + l.z * c2;    // (k_u, k_v, ·, ·)
    float lu = nl_u.w, lv = tl_v.w, ku = kk.x, kv = kk.y;
    float wsum = a2.z + b2.z + c2.z;
    if (!(lu > 0.0 && lv > 0.0)) {
        outn.n[i] = EMPTY;
        return;
    }
    vec3 nrm = nl_u.xyz;
    vec3 tan = tl_v.xyz;
    float nl = length(nrm);
    vec3 n_hat = nl > 0.0 ? nrm / nl : vec3(0.0, 0.0, 1.0);
    vec3 t_hat = tan - n_hat * dot(n_hat, tan);
    float tl = length(t_hat);
    t_hat = tl > 0.0 ? t_hat / tl : normalize(abs(n_hat.x) < 0.9 ? cross(n_hat, vec3(1.0, 0.0, 0.0)) : cross(n_hat, vec3(0.0, 1.0, 0.0)));
    vec3 b_hat = (wsum < 0.0 ? -1.0 : 1.0) * cross(n_hat, t_hat);
    vec3 p_s = lu * t_hat;
    vec3 p_t = lv * b_hat;
    float bu = ku * g.x;
    float bv = kv * g.y;
    // Blinn: N' = N + B_u (N̂ × P_t) − B_v (N̂ × P_s), N = P_s × P_t, facing N̂. The terms are
    // divided by L_u L_v first so that large frames do not overflow.
    float inv = 1.0 / (lu * lv);
    vec3 nn = cross(p_s, p_t) * inv;
    vec3 v = nn + (bu * inv) * cross(n_hat, p_t) - (bv * inv) * cross(n_hat, p_s);
    if (dot(nn, n_hat) < 0.0) {
        v = -v;
    }
    outn.n[i] = oct_pack(unit(v, n_hat));
}

void main() {
    uint r = gl_GlobalInvocationID.y;
    for (uint k = 0u; k < TEXELS; k++) {
        uint c = gl_GlobalInvocationID.x * TEXELS + k;
        if (c < pc.width && r < pc.height) {
            shade_texel(c, r);
        }
    }
}
