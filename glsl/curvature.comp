#version 450
// Mean curvature from tangent-space normals (math/curvature.rs, the f64 reference):
// κ = ½ (∂n_x/∂x + ∂n_y/∂y), Y up, by central differences with the edge rules, rows `aspect`
// column texels apart; written as clamp(0.5 + 0.5 κ r₀, 0, 1). The whole map is one buffer.

#include "wrap.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

// (n_x, n_y) per texel, Y up.
layout(std430, binding = 0) readonly buffer Normals { vec2 nxy[]; };
layout(std430, binding = 1) writeonly buffer Curvature { float curvature[]; };

// The edge rules (WRAP_CLAMP, WRAP_REPEAT or WRAP_MIRROR), specialized: lavapipe runs every
// arm of a branch, so a pushed rule cost all three rules' arithmetic at every read.
layout(constant_id = 0) const uint WRAP_U = WRAP_CLAMP;
layout(constant_id = 1) const uint WRAP_V = WRAP_CLAMP;

layout(push_constant, std430) uniform Push {
    uint width;
    uint height;
    float aspect; // rows' spacing in column texels
    float r0;     // the radius that reads white, column texels
} pc;

vec2 at(int c, int r) {
    uint x = wrap_texel(float(c), float(pc.width), WRAP_U);
    uint y = wrap_texel(float(r), float(pc.height), WRAP_V);
    return nxy[y * pc.width + x];
}

void main() {
    uint x = gl_GlobalInvocationID.x;
    uint y = gl_GlobalInvocationID.y;
    if (x >= pc.width || y >= pc.height) {
        return;
    }
    int c = int(x);
    int r = int(y);
    float dx = (at(c + 1, r).x - at(c - 1, r).x) / 2.0;
    float dy = (at(c, r - 1).y - at(c, r + 1).y) / (2.0 * pc.aspect);
    float kappa = 0.5 * (dx + dy);
    curvature[y * pc.width + x] = clamp(0.5 + 0.5 * kappa * pc.r0, 0.0, 1.0);
}
