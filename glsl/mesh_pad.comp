#version 450
// One round of edge padding: an EMPTY texel with filled neighbours (of its 8, wrapped or
// clipped by the map's edge rule) takes their normalized mean. Rounds alternate between the
// two buffers (PARITY in the push constants). The CPU reference is math::mesh::dilate.

#include "mesh.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(push_constant, std430) uniform Push {
    uint width;
    uint height;
    uint repeat_u;
    uint repeat_v;
    uint parity;  // 0: A → B, 1: B → A
} pc;

layout(set = 0, binding = 0, std430) buffer A { uint v[]; } a;
layout(set = 0, binding = 1, std430) buffer B { uint v[]; } b;

uint rd(uint i) {
    return pc.parity == 0u ? a.v[i] : b.v[i];
}

void wr(uint i, uint x) {
    if (pc.parity == 0u) {
        b.v[i] = x;
    } else {
        a.v[i] = x;
    }
}

void main() {
    uint c = gl_GlobalInvocationID.x;
    uint r = gl_GlobalInvocationID.y;
    if (c >= pc.width || r >= pc.height) {
        return;
    }
    uint i = r * pc.width + c;
    uint here = rd(i);
    if (here != EMPTY) {
        wr(i, here);
        return;
    }
    vec3 sum = vec3(0.0);
    vec3 first = vec3(0.0);
    bool any = false;
    for (int dr = -1; dr <= 1; dr++) {
        int rr = wrap_index(int(r) + dr, int(pc.height), pc.repeat_v);
        for (int dc = -1; dc <= 1; dc++) {
            int cc = wrap_index(int(c) + dc, int(pc.width), pc.repeat_u);
            if (rr < 0 || cc < 0) {
                continue;
            }
            uint q = rd(uint(rr) * pc.width + uint(cc));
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
    wr(i, any ? oct_pack(length(sum) > 0.0 ? sum : first) : EMPTY);
}
