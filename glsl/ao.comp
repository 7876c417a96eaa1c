#version 450
// Ambient occlusion of a height field (math/ao.rs, whose f64 horizon march this is tested
// against): per texel, the mean over DIRECTIONS slices of the closed-form cosine-weighted
// visibility between the slice's two horizons, each found by marching `steps` units along the
// bilinear surface of the heights. The normal is the bake's (kernel.glsl's constants, set from
// math/kernels.rs), so AO sees the surface the normal map shows. The whole map is one buffer.

#include "kernel.glsl"
#include "unit.glsl"
#include "wrap.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(std430, binding = 0) readonly buffer Heights { float heights[]; };
layout(std430, binding = 1) writeonly buffer Occlusion { float ao[]; };

layout(push_constant, std430) uniform Push {
    uint width;
    uint height;
    uint wrap_u;      // WRAP_CLAMP, WRAP_REPEAT or WRAP_MIRROR
    uint wrap_v;
    float scale_x;    // S_x, S_y: the bake's slopes, B = S g; z = S_x h
    float scale_y;
    float row_step;   // rows per unit of length toward +Y: S_y / S_x (1 / aspect)
    uint steps;       // units marched each way
    uint directions;  // slices
    uint row0;        // the first row of this dispatch's band
} pc;

const float PI = 3.14159265358979;

float h_at(float c, float r) {
    uint x = wrap_texel(c, float(pc.width), pc.wrap_u);
    uint y = wrap_texel(r, float(pc.height), pc.wrap_v);
    return heights[y * pc.width + x];
}

float height_at(uint x, uint y, int dx, int dy) {
    return h_at(float(x) + float(dx), float(y) + float(dy));
}

#include "gradient.glsl"

// z on the bilinear surface at (c, r), columns and rows, in units of length.
float surface_z(float c, float r) {
    float c0 = floor(c);
    float r0 = floor(r);
    float fx = c - c0;
    float fy = r - r0;
    float top = mix(h_at(c0, r0), h_at(c0 + 1.0, r0), fx);
    float bottom = mix(h_at(c0, r0 + 1.0), h_at(c0 + 1.0, r0 + 1.0), fx);
    return pc.scale_x * mix(top, bottom, fy);
}

// The elevation (radians) of the horizon from (c, r), height z0, one unit a step along (dc, dr).
float horizon(float c, float r, float z0, float dc, float dr) {
    float steepest = -1.0e30;
    for (uint t = 1u; t <= pc.steps; ++t) {
        float ft = float(t);
        steepest = max(steepest, (surface_z(c + ft * dc, r + ft * dr) - z0) / ft);
    }
    return atan(steepest);
}

void main() {
    uint x = gl_GlobalInvocationID.x;
    uint y = pc.row0 + gl_GlobalInvocationID.y;
    if (x >= pc.width || y >= pc.height) {
        return;
    }
    vec2 g = gradient(x, y);
    vec3 n = unit(vec3(-pc.scale_x * g.x, -pc.scale_y * g.y, 1.0), vec3(0.0, 0.0, 1.0));
    float c = float(x);
    float r = float(y);
    float z0 = surface_z(c, r);
    float sum = 0.0;
    for (uint k = 0u; k < pc.directions; ++k) {
        float phi = (float(k) + 0.5) * PI / float(pc.directions);
        float s = sin(phi);
        float co = cos(phi);
        // One unit along d: +cos columns, sin up (rows decrease).
        float dc = co;
        float dr = -s * pc.row_step;
        float e_plus = horizon(c, r, z0, dc, dr);
        float e_minus = horizon(c, r, z0, -dc, -dr);
        // math::ao::slice_visibility.
        float n_d = n.x * co + n.y * s;
        float len = sqrt(n_d * n_d + n.z * n.z);
        float gamma = atan(n_d, n.z);
        e_plus = max(e_plus, -gamma);
        e_minus = max(e_minus, gamma);
        float sg = sin(gamma);
        float cg = cos(gamma);
        float a_plus = 0.25 * (cos(2.0 * e_plus + gamma) + cg + (PI - 2.0 * e_plus) * sg);
        float a_minus = 0.25 * (cos(2.0 * e_minus - gamma) + cg - (PI - 2.0 * e_minus) * sg);
        sum += len * (a_plus + a_minus);
    }
    ao[y * pc.width + x] = clamp(sum / float(pc.directions), 0.0, 1.0);
}
