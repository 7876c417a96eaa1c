#version 460
#extension GL_EXT_ray_query : require
// The benchmark's floor for a transfer's rays: one opaque ray query an invocation, from a list
// of rays made on the host (the same origins, directions and lengths a transfer casts), at the
// same acceleration structure, and nothing else: no raster, no frames, no normals, no writes
// but the hit distance. Not part of a bake (bake/transfer/probe.rs).

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(push_constant, std430) uniform Push {
    uint count;       // rays
    uint row_stride;  // invocations per row of the dispatch
    uint as_lo;       // the top level's device address
    uint as_hi;
} pc;

// Per ray: (origin, length), (direction, ·).
layout(set = 0, binding = 0, std430) readonly buffer Rays { vec4 r[]; } rays;
// Per ray: the hit distance, or −1 for a miss.
layout(set = 0, binding = 1, std430) writeonly buffer Hits { float t[]; } hits;

void main() {
    uint i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * pc.row_stride;
    if (i >= pc.count) {
        return;
    }
    vec4 o = rays.r[2u * i];
    vec4 d = rays.r[2u * i + 1u];
    rayQueryEXT q;
    rayQueryInitializeEXT(q, accelerationStructureEXT(uvec2(pc.as_lo, pc.as_hi)), gl_RayFlagsOpaqueEXT, 0xFF, o.xyz, 0.0, d.xyz, o.w);
    while (rayQueryProceedEXT(q)) {
    }
    hits.t[i] = rayQueryGetIntersectionTypeEXT(q, true) == gl_RayQueryCommittedIntersectionTriangleEXT ? rayQueryGetIntersectionTEXT(q, true) : -1.0;
}
