#version 450
// UV-space rasterization of a mesh, one invocation per span: a run of at most 256 texel
// centres of one row of one triangle's bounding box (made on the host, bake/mesh.rs `spans`),
// into a band of the map's rows from row0 (the mesh bake's band is the whole map; a transfer's
// is a band of its sample grid).
// PASS 0 claims texels: each keeps the lowest covering triangle (atomicMin) and counts its
// coverers. PASS 1 marks the triangles that lost a texel to another (the overlapping ones).
// The CPU reference is math::mesh::rasterize.

#include "mesh.glsl"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(constant_id = 0) const uint PASS = 0;
// The map's edge rules: 1 repeat, 0 clamp.
layout(constant_id = 1) const uint REPEAT_U = 0;
layout(constant_id = 2) const uint REPEAT_V = 0;

layout(push_constant, std430) uniform Push {
    uint width;
    uint height;
    uint row_stride;  // invocations per row of the dispatch
    uint spans;
    uint row0;        // the band's first row: ids and counts hold its rows only
} pc;

layout(set = 0, binding = 0, std430) readonly buffer Corners { float xy[]; } corners;
layout(set = 0, binding = 1, std430) buffer Ids { uint id[]; } ids;
layout(set = 0, binding = 2, std430) buffer Counts { uint count[]; } counts;
layout(set = 0, binding = 3, std430) buffer Lost { uint lost[]; } lost;
// (triangle, row, first column, last column), unwrapped texel indices.
layout(set = 0, binding = 4, std430) readonly buffer Spans { ivec4 s[]; } spans;

void main() {
    uint k = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * pc.row_stride;
    if (k >= pc.spans) {
        return;
    }
    ivec4 span = spans.s[k];
    uint t = uint(span.x);
    uint b = 6u * t;
    vec2 v0 = vec2(corners.xy[b], corners.xy[b + 1u]);
    vec2 v1 = vec2(corners.xy[b + 2u], corners.xy[b + 3u]);
    vec2 v2 = vec2(corners.xy[b + 4u], corners.xy[b + 5u]);
    int w = int(pc.width);
    int r = span.y;
    uint row = (uint(wrap_index(r, int(pc.height), REPEAT_V)) - pc.row0) * pc.width;
    for (int c = span.z; c <= span.w; c++) {
        if (!covers(v0, v1, v2, vec2(float(c) + 0.5, float(r) + 0.5))) {
            continue;
        }
        uint i = row + uint(wrap_index(c, w, REPEAT_U));
        if (PASS == 0u) {
            atomicMin(ids.id[i], t);
            atomicAdd(counts.count[i], 1u);
        } else if (ids.id[i] != t) {
            lost.lost[t] = 1u;
        }
    }
}
