#version 450
// One round of edge padding, in place: round k fills the texels at 8-neighbour (Chebyshev)
// distance k from the covered ones (a list made on the host, bake/mesh.rs `rings`), each with
// the normalized mean of its neighbours nearer than k (the map's edge rule applied). This is
// the iterative dilation of math::mesh::dilate, touching only the texels each round fills.

#include "mesh.glsl"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

// The map's edge rules: 1 repeat, 0 clamp.
layout(constant_id = 0) const uint REPEAT_U = 0;
layout(constant_id = 1) const uint REPEAT_V = 0;

layout(push_constant, std430) uniform Push {
    uint width;
    uint height;
    uint round_k;
    uint first;      // this round's slice of the ring list
    uint count;
    uint row_stride;
} pc;

layout(set = 0, binding = 0, std430) buffer Normals { uint v[]; } normals;
layout(set = 0, binding = 1, std430) readonly buffer Distance { uint d[]; } dist;
layout(set = 0, binding = 2, std430) readonly buffer Rings { uint i[]; } rings;

void main() {
    uint g = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * pc.row_stride;
    if (g >= pc.count) {
        return;
    }
    uint i = rings.i[pc.first + g];
    int c = int(i % pc.width);
    int r = int(i / pc.width);
    vec3 sum = vec3(0.0);
    vec3 first = vec3(0.0);
    bool any = false;
    for (int dr = -1; dr <= 1; dr++) {
        int rr = wrap_index(r + dr, int(pc.height), REPEAT_V);
        for (int dc = -1; dc <= 1; dc++) {
            int cc = wrap_index(c + dc, int(pc.width), REPEAT_U);
            if (rr < 0 || cc < 0) {
                continue;
            }
            uint j = uint(rr) * pc.width + uint(cc);
            if (dist.d[j] >= pc.round_k) {
                continue;  // not filled yet (or being filled in this round)
            }
            uint q = normals.v[j];
            if (q != EMPTY) {
                vec3 n = oct_unpack(q);
                if (!any) {
                    first = n;
                }
                sum += n;
                any = true;
            }
        }
    }
    if (any) {
        normals.v[i] = oct_pack(length(sum) > 0.0 ? sum : first);
    }
}
