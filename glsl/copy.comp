#version 450
// The roofline probe of `bumpbake bench`: moves the bytes a normals bake moves (4 in, 12 out per
// texel, the same input layout with its halo and the same texels per invocation) and computes
// nothing, so bake time / copy time says how far the bake is from the memory bound.

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z = 1) in;
layout(constant_id = 4) const uint HALO = 1;
layout(constant_id = 7) const uint TEXELS = 1;
layout(constant_id = 10) const uint ROWS = 1;

layout(push_constant, std430) uniform Push {
    uint width;
    uint height;
    uint in_stride;
} pc;

layout(set = 0, binding = 0, std430) readonly buffer Heights { float h[]; } heights;
layout(set = 0, binding = 1, std430) writeonly buffer Normals { float n[]; } normals;

void main() {
    uint y0 = gl_GlobalInvocationID.y * ROWS;
    uint x0 = gl_GlobalInvocationID.x * TEXELS;
    if (x0 >= pc.width || y0 >= pc.height) {
        return;
    }
    for (uint r = 0u; r < ROWS; ++r)
    for (uint t = 0u; t < TEXELS; ++t) {
        uint x = x0 + t;
        uint y = y0 + r;
        if (x < pc.width && y < pc.height) {
            float v = heights.h[(y + HALO) * pc.in_stride + x + HALO];
            uint o = 3u * (y * pc.width + x);
            normals.n[o] = v;
            normals.n[o + 1u] = v;
            normals.n[o + 2u] = v;
        }
    }
}
