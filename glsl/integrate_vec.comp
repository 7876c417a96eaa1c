#version 450
// Height from normals: the conjugate gradients' vector steps, each with the sums the host needs
// next, one pair of partial sums per workgroup (the host adds them in f64).

layout(local_size_x = 256, local_size_y = 1, local_size_z = 1) in;

// 0 UPDATE: x += α p, r −= α q. 1 CURVATURE: sums p·q. 2 PRECONDITIONED: sums r·z, z, r and
// r·r. 3 DIRECTION: p = (z − mean) + β p (β = 0: p = z − mean, p not read).
layout(constant_id = 0) const uint MODE = 0u;

layout(std430, binding = 0) buffer X { float x[]; };
layout(std430, binding = 1) buffer R { float r[]; };
layout(std430, binding = 2) buffer P { float p[]; };
layout(std430, binding = 3) buffer Q { float q[]; };
layout(std430, binding = 4) buffer Z { float z[]; };
// Four sums per workgroup.
layout(std430, binding = 5) buffer Partials { float partials[]; };

layout(push_constant, std430) uniform Push {
    uint count;
    float alpha;
    float beta;
    float mean;
} pc;

shared vec4 sums[256];

void main() {
    uint lane = gl_LocalInvocationID.x;
    uint stride = gl_NumWorkGroups.x * 256u;
    vec4 s = vec4(0.0);
    for (uint i = gl_GlobalInvocationID.x; i < pc.count; i += stride) {
        if (MODE == 0u) {
            x[i] += pc.alpha * p[i];
            r[i] -= pc.alpha * q[i];
        } else if (MODE == 1u) {
            s.x += p[i] * q[i];
        } else if (MODE == 2u) {
            s += vec4(r[i] * z[i], z[i], r[i], r[i] * r[i]);
        } else {
            float d = z[i] - pc.mean;
            p[i] = pc.beta == 0.0 ? d : d + pc.beta * p[i];
        }
    }
    if (MODE == 0u || MODE == 3u) {
        return;
    }
    sums[lane] = s;
    barrier();
    for (uint half_ = 128u; half_ > 0u; half_ >>= 1u) {
        if (lane < half_) {
            sums[lane] += sums[lane + half_];
        }
        barrier();
    }
    if (lane == 0u) {
        uint g = 4u * gl_WorkGroupID.x;
        partials[g] = sums[0].x;
        partials[g + 1u] = sums[0].y;
        partials[g + 2u] = sums[0].z;
        partials[g + 3u] = sums[0].w;
    }
}
