#version 450
// Height from normals (math/integrate.rs): the least-squares problem's channels and their exact
// adjoint. FORWARD applies each channel's stencil to the heights, with the bake's edge rules,
// where the channel has a term (zero elsewhere): the residual's D h. ADJOINT gathers Dᵀ c: for
// every texel j, the weight of every (texel i, tap) whose edge-resolved source is j, times
// channel value c[i]. The gradient channels are the bake's kernel (kernel.glsl's constants, set
// from math/kernels.rs); the Nyquist channels are Q_WEIGHT times the fourth difference. Every
// weight is a specialization constant, so each loop below unrolls to the kernel's own taps.

#include "kernel.glsl"
#include "wrap.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

// 0: FORWARD, heights -> channels (zero where a channel has no term). 1: ADJOINT, channels ->
// heights, away from the edges (math::integrate::INTERIOR), where each tap has one preimage.
// 2: the adjoint at the edge texels, from the sparse gathers the host listed
// (math::integrate::edge_gathers; a general gather in the shader cost some 40 µs an edge texel
// on lavapipe), one invocation per edge texel.
layout(constant_id = 0) const uint MODE = 0u;
// √λ / 16 (math::integrate::channels); 0: no Nyquist channels.
layout(constant_id = 20) const float Q_WEIGHT = 0.125;
// The channels the adjoint reads: 4, or 2 for the right side Dᵀ t (the targets of the Nyquist
// channels are 0).
layout(constant_id = 21) const uint USED = 4u;

const int REACH = 2;

layout(std430, binding = 1) buffer Field { float field[]; };
layout(std430, binding = 2) buffer C0 { float c0[]; };
layout(std430, binding = 3) buffer C1 { float c1[]; };
layout(std430, binding = 4) buffer C2 { float c2[]; };
layout(std430, binding = 5) buffer C3 { float c3[]; };
// Bit k: channel k has a term at the texel (math::integrate::terms: the edge rules and the mask).
layout(std430, binding = 6) readonly buffer Terms { uint terms[]; };
// The edge gathers: [count, entries, offsets (count + 1), texels (count), sources (entries:
// channel << 30 | texel), weights (entries, float bits)].
layout(std430, binding = 7) readonly buffer Edges { uint edges[]; };

layout(push_constant, std430) uniform Push {
    uint width;
    uint height;
    uint wrap_u;  // WRAP_CLAMP, WRAP_REPEAT or WRAP_MIRROR
    uint wrap_v;
} pc;

int resolve(int i, int n, uint rule) {
    if (rule == WRAP_REPEAT) {
        return wrap_repeat(i, n);
    }
    if (rule == WRAP_MIRROR && n > 1) {
        int period = 2 * (n - 1);
        int k = wrap_repeat(i, period);
        return k < n ? k : period - k;
    }
    return wrap_clamp(i, n);
}

// The smoothing weight at offset d (kernel.glsl), 0 past the radius.
float smooth_w(int d) {
    int a = abs(d);
    return a > SMOOTH_RADIUS ? 0.0 : a == 0 ? W0 : a == 1 ? W1 : W2;
}

// The difference's tap at offset d along its axis: +TAP_k at +k, -TAP_k at -k.
float diff_w(int d) {
    int a = abs(d);
    float t = a == 1 ? TAP1 : (a == 2 && HALO == 2u) ? TAP2 : 0.0;
    return d > 0 ? t : -t;
}

float smooth_total() {
    return W0 + (SMOOTH_RADIUS >= 1 ? 2.0 * W1 : 0.0) + (SMOOTH_RADIUS >= 2 ? 2.0 * W2 : 0.0);
}

// Channel k's weight on the texel dx columns right and dy rows down (math::integrate::channels):
// gx = Σ smooth(dy)·diff(dx), gy the same across with Y up, Q the fourth difference.
float weight_at(uint k, int dx, int dy) {
    if (k == 0u) {
        if (KERNEL == 0u) {
            return dy != 0 ? 0.0 : dx == 1 ? 1.0 : dx == 0 ? -1.0 : 0.0;
        }
        return smooth_w(dy) * diff_w(dx) / (smooth_total() * DIFF_DIVISOR);
    }
    if (k == 1u) {
        if (KERNEL == 0u) {
            return dx != 0 ? 0.0 : dy == -1 ? 1.0 : dy == 0 ? -1.0 : 0.0;
        }
        return smooth_w(dx) * diff_w(-dy) / (smooth_total() * DIFF_DIVISOR);
    }
    int along = k == 2u ? dx : dx == 0 ? dy : 99;
    int other = k == 2u ? dy : 0;
    if (other != 0 || abs(along) > 2) {
        return 0.0;
    }
    int a = abs(along);
    return Q_WEIGHT * (a == 0 ? 6.0 : a == 1 ? -4.0 : 1.0);
}

float channel(uint k, uint i) {
    return k == 0u ? c0[i] : k == 1u ? c1[i] : k == 2u ? c2[i] : c3[i];
}

void edge_gather() {
    uint t = gl_WorkGroupID.x * 64u + gl_LocalInvocationIndex;
    uint count = edges[0], entries = edges[1];
    if (t >= count) {
        return;
    }
    uint offsets = 2u, texels = offsets + count + 1u, sources = texels + count, weights = sources + entries;
    float sum = 0.0;
    for (uint e = edges[offsets + t]; e < edges[offsets + t + 1u]; ++e) {
        uint source = edges[sources + e];
        uint k = source >> 30u;
        if (k < USED) {
            sum += uintBitsToFloat(edges[weights + e]) * channel(k, source & 0x3FFFFFFFu);
        }
    }
    field[edges[texels + t]] = sum;
}

void main() {
    if (MODE == 2u) {
        edge_gather();
        return;
    }
    int c = int(gl_GlobalInvocationID.x), r = int(gl_GlobalInvocationID.y);
    int w = int(pc.width), h = int(pc.height);
    if (c >= w || r >= h) {
        return;
    }
    uint at = uint(r * w + c);
    if (MODE == 0u) {
        int cols[5], rows[5];
        for (int d = -REACH; d <= REACH; ++d) {
            cols[d + REACH] = resolve(c + d, w, pc.wrap_u);
            rows[d + REACH] = resolve(r + d, h, pc.wrap_v) * w;
        }
        uint bits = terms[at];
        vec4 sum = vec4(0.0);
        for (int dy = -REACH; dy <= REACH; ++dy) {
            for (int dx = -REACH; dx <= REACH; ++dx) {
                vec4 wt = vec4(weight_at(0u, dx, dy), weight_at(1u, dx, dy), weight_at(2u, dx, dy), weight_at(3u, dx, dy));
                if (wt != vec4(0.0)) {
                    sum += wt * field[rows[dy + REACH] + cols[dx + REACH]];
                }
            }
        }
        c0[at] = (bits & 1u) != 0u ? sum.x : 0.0;
        c1[at] = (bits & 2u) != 0u ? sum.y : 0.0;
        c2[at] = (bits & 4u) != 0u ? sum.z : 0.0;
        c3[at] = (bits & 8u) != 0u ? sum.w : 0.0;
        return;
    }
    // ADJOINT's interior (channels are 0 where they have no term, so no test is needed).
    if (c < REACH + 1 || c + REACH + 1 >= w || r < REACH + 1 || r + REACH + 1 >= h) {
        return;
    }
    float sum = 0.0;
    // Constant bounds (USED is tested inside), so that the loops unroll to the taps.
    for (uint k = 0u; k < 4u; ++k) {
        for (int dy = -REACH; dy <= REACH; ++dy) {
            for (int dx = -REACH; dx <= REACH; ++dx) {
                float wt = weight_at(k, dx, dy);
                if (k < USED && wt != 0.0) {
                    sum += wt * channel(k, uint((r - dy) * w + c - dx));
                }
            }
        }
    }
    field[at] = sum;
}
