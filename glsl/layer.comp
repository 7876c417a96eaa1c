#version 450
// One layer of a layered bake (vocab::LayerSettings): its slopes at each texel of the output rectangle,
// combined into the rectangle's slope buffer B, which the base's bake wrote first and the last
// pass (bake.glsl's READ_SLOPES) turns into normals. A job without layers never runs this.
//
// Output texel (X, Y) of the map samples the layer at p = A (X, Y) + b, in the layer's texel
// coordinates (integers at texel centres): the four nearest texels' slopes are blended
// bilinearly, the neighbours past its edges chosen by its edge rules (WRAP_U, WRAP_V), and
// carried to the output's texels by J, the chain rule with the layer's scale folded in
// (math/layers.rs defines A, b and J, and the f64 reference this is tested against).
//
// Binding 1 holds the layer's slopes per texel of its own grid, two floats a texel: a height
// map's gradient, made once by the bake shader's derivatives entry point over the layer (heights
// times a power of two; J carries its inverse), or a detail normal map's (−n_x/n_z, −n_y/n_z),
// read on the host with n_z clamped (layer::MIN_NZ).

#include "unit.glsl"
#include "wrap.glsl"

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z = 1) in;

// Edge rules of the bilinear neighbours: WRAP_CLAMP, WRAP_REPEAT or WRAP_MIRROR (wrap.glsl).
layout(constant_id = 20) const uint WRAP_U = 0;
layout(constant_id = 21) const uint WRAP_V = 0;
// 1: binding 2 holds the layer's mask over the output rectangle, one float a texel.
layout(constant_id = 22) const uint HAS_MASK = 0;
// 0 add the slopes; 1 UDN; 2 whiteout; 3 RNM (vocab::Blend).
layout(constant_id = 23) const uint BLEND = 0;

layout(push_constant, std430) uniform Push {
    uint width;      // output rectangle
    uint height;
    uint origin_x;   // its place in the map
    uint origin_y;
    uint layer_w;    // the layer's size
    uint layer_h;
    float a00, a01, a10, a11, b0, b1;  // p = A (X, Y) + b
    float j00, j01, j10, j11;          // slopes per output texel = J slopes per layer texel
} pc;

layout(set = 0, binding = 0, std430) buffer Slopes { float b[]; } slopes;
layout(set = 0, binding = 1, std430) readonly buffer Layer { float v[]; } layer;
layout(set = 0, binding = 2, std430) readonly buffer Mask { float m[]; } mask;

// The smallest n_z a normal is turned back into slopes with (layer::MIN_NZ).
const float MIN_NZ = 1.0 / 1024.0;
const float FLT_MAX = 3.4028234663852886e38;

vec2 texel_slopes(uint c, uint r) {
    uint i = r * pc.layer_w + c;
    return vec2(layer.v[2u * i], layer.v[2u * i + 1u]);
}


// normalize(-s, 1), divided by its largest component first: finite for every finite s.
vec3 slope_normal(vec2 s) {
    return unit(vec3(-s, 1.0), vec3(0.0, 0.0, 1.0));
}

vec3 blended(vec3 n1, vec3 n2) {
    vec3 r;
    if (BLEND == 1u) {
        r = vec3(n1.xy + n2.xy, n1.z);
    } else if (BLEND == 2u) {
        r = vec3(n1.xy + n2.xy, n1.z * n2.z);
    } else {
        vec3 t = n1 + vec3(0.0, 0.0, 1.0);
        vec3 u = n2 * vec3(-1.0, -1.0, 1.0);
        r = t * (dot(t, u) / t.z) - u;
    }
    return normalize(r);
}

void main() {
    uint x = gl_GlobalInvocationID.x;
    uint y = gl_GlobalInvocationID.y;
    if (x >= pc.width || y >= pc.height) {
        return;
    }
    float X = float(pc.origin_x + x);
    float Y = float(pc.origin_y + y);
    vec2 p = vec2(pc.a00 * X + pc.a01 * Y + pc.b0, pc.a10 * X + pc.a11 * Y + pc.b1);
    vec2 p0 = floor(p);
    vec2 f = p - p0;
    float w = float(pc.layer_w);
    float h = float(pc.layer_h);
    uint c0 = wrap_texel(p0.x, w, WRAP_U);
    uint c1 = wrap_texel(p0.x + 1.0, w, WRAP_U);
    uint r0 = wrap_texel(p0.y, h, WRAP_V);
    uint r1 = wrap_texel(p0.y + 1.0, h, WRAP_V);
    // Texel centres (f = 0) read one texel alone: a zero weight times a finite slope is zero.
    vec2 g = (1.0 - f.x) * (1.0 - f.y) * texel_slopes(c0, r0) + f.x * (1.0 - f.y) * texel_slopes(c1, r0)
           + (1.0 - f.x) * f.y * texel_slopes(c0, r1) + f.x * f.y * texel_slopes(c1, r1);
    vec2 d = vec2(pc.j00 * g.x + pc.j01 * g.y, pc.j10 * g.x + pc.j11 * g.y);
    d = clamp(d, vec2(-FLT_MAX), vec2(FLT_MAX));
    uint o = y * pc.width + x;
    if (HAS_MASK != 0u) {
        d *= mask.m[o];
    }
    vec2 base = vec2(slopes.b[2u * o], slopes.b[2u * o + 1u]);
    vec2 sum;
    if (BLEND == 0u) {
        sum = base + d;
    } else {
        vec3 n = blended(slope_normal(base), slope_normal(d));
        sum = -n.xy / max(n.z, MIN_NZ);
    }
    // Saturate rather than overflow, as the bake's derivatives do.
    sum = clamp(sum, vec2(-FLT_MAX), vec2(FLT_MAX));
    slopes.b[2u * o] = sum.x;
    slopes.b[2u * o + 1u] = sum.y;
}
