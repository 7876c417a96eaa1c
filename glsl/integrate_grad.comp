#version 450
// Height from normals (math/integrate.rs): the least-squares problem's channels and their exact
// adjoint. FORWARD applies each channel's stencil to the heights, with the bake's edge rules,
// where the channel has a term (zero elsewhere): the residual's D h. ADJOINT gathers Dᵀ c: for
// every texel j, the weight of every (texel i, tap) whose edge-resolved source is j, times
// channel value c[i]. The gradient channels are the bake's kernel (kernel.glsl's constants, set
// from math/kernels.rs); the Nyquist channels are Q_WEIGHT_X and Q_WEIGHT_Y times the fourth
// difference, whose taps past a clamped edge read the half-sample reflection
// (math::integrate::resolve_tap). Every weight is a specialization constant, so each loop
// below unrolls to the kernel's own taps.

#include "integrate_taps.glsl"
#include "wrap.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

// 0: FORWARD, heights -> channels (zero where a channel has no term). 1: ADJOINT, channels ->
// heights, away from the edges (math::integrate::INTERIOR), where each tap has one preimage.
// 2: the adjoint at the edge texels, from the sparse gathers the host listed
// (math::integrate::edge_gathers; a general gather in the shader cost some 40 µs an edge texel
// on lavapipe), one invocation per edge texel.
layout(constant_id = 0) const uint MODE = 0u;
// √λ / 16 of X's and of Y's Nyquist channel (math::integrate::channels); 0: none.
layout(constant_id = 20) const float Q_WEIGHT_X = 0.125;
layout(constant_id = 22) const float Q_WEIGHT_Y = 0.125;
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

// The edge rules (WRAP_CLAMP, WRAP_REPEAT or WRAP_MIRROR), specialized: lavapipe runs every
// arm of a branch, so a pushed rule cost every rule's arithmetic at each of the forward step's
// ten resolves.
layout(constant_id = 40) const uint WRAP_U = WRAP_CLAMP;
layout(constant_id = 41) const uint WRAP_V = WRAP_CLAMP;

layout(push_constant, std430) uniform Push {
    uint width;
    uint height;
} pc;

// The texel index i of an axis of n reads (wrap.glsl's float form: lavapipe runs both arms of
// every branch and scalarizes integer division, so an integer `%` here cost the forward step
// more than all its taps).
int resolve(int i, int n, uint rule) {
    return int(wrap_texel(float(i), float(n), rule));
}

// The texel a Nyquist channel's tap at index i reads: the edge rule, but the half-sample
// reflection on a clamped axis (texel −1 reads 0, −2 reads 1).
int resolve_q(int i, int n, uint rule) {
    if (rule != WRAP_CLAMP) {
        return resolve(i, n, rule);
    }
    float period = 2.0 * float(n);
    float k = wrap_repeat(float(i), period);
    return int(k < float(n) ? k : period - 1.0 - k);
}

// Channel k's weight on the texel dx columns right and dy rows down (math::integrate::channels):
// the gradient channels (integrate_taps.glsl), Q the fourth difference.
float weight_at(uint k, int dx, int dy) {
    if (k < 2u) {
        return gradient_weight(k, dx, dy);
    }
    int along = k == 2u ? dx : dx == 0 ? dy : 99;
    int other = k == 2u ? dy : 0;
    if (other != 0 || abs(along) > 2) {
        return 0.0;
    }
    int a = abs(along);
    return (k == 2u ? Q_WEIGHT_X : Q_WEIGHT_Y) * (a == 0 ? 6.0 : a == 1 ? -4.0 : 1.0);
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

// Every tap of the 5 × 5 window, written out: the weights are constants, so a tap with none
// vanishes at compile time. (As loops, lavapipe left them rolled and evaluated every weight at
// run time: the forward step cost some 200 ns a texel, the adjoint 400.)
#define TAPS_ROW(TAP, dy) TAP(-2, dy) TAP(-1, dy) TAP(0, dy) TAP(1, dy) TAP(2, dy)
#define TAPS(TAP) TAPS_ROW(TAP, -2) TAPS_ROW(TAP, -1) TAPS_ROW(TAP, 0) TAPS_ROW(TAP, 1) TAPS_ROW(TAP, 2)

// FORWARD's tap: the gradient channels' weights on the texel (dx, dy) away.
#define FORWARD_TAP(dx, dy) { \
        vec2 wt = vec2(weight_at(0u, dx, dy), weight_at(1u, dx, dy)); \
        if (wt != vec2(0.0)) { sum += wt * field[rows[(dy) + REACH] + cols[(dx) + REACH]]; } }

// ADJOINT's taps of channel K (buffer C): the texel i = j − (dx, dy) reads j through tap (dx, dy).
#define ADJOINT_TAP(K, C, dx, dy) { \
        float wt = weight_at(K, dx, dy); \
        if (K < USED && wt != 0.0) { sum += wt * C[at - (dy) * w - (dx)]; } }
#define ADJOINT_TAP0(dx, dy) ADJOINT_TAP(0u, c0, dx, dy)
#define ADJOINT_TAP1(dx, dy) ADJOINT_TAP(1u, c1, dx, dy)
#define ADJOINT_TAP2(dx, dy) ADJOINT_TAP(2u, c2, dx, dy)
#define ADJOINT_TAP3(dx, dy) ADJOINT_TAP(3u, c3, dx, dy)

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
    int at = r * w + c;
    if (MODE == 0u) {
        uint u = WRAP_U, v = WRAP_V;
        int cols[5] = int[5](resolve(c - 2, w, u), resolve(c - 1, w, u), c, resolve(c + 1, w, u), resolve(c + 2, w, u));
        int rows[5] = int[5](resolve(r - 2, h, v) * w, resolve(r - 1, h, v) * w, r * w, resolve(r + 1, h, v) * w,
                             resolve(r + 2, h, v) * w);
        uint bits = terms[at];
        vec2 sum = vec2(0.0);
        TAPS(FORWARD_TAP)
        // The Nyquist channels, each along its axis, with its own reflection.
        float qx = 0.0, qy = 0.0;
        if (Q_WEIGHT_X != 0.0) {
            int row = r * w;
            qx = Q_WEIGHT_X * (field[row + resolve_q(c - 2, w, u)] - 4.0 * field[row + resolve_q(c - 1, w, u)] + 6.0 * field[at] -
                               4.0 * field[row + resolve_q(c + 1, w, u)] + field[row + resolve_q(c + 2, w, u)]);
        }
        if (Q_WEIGHT_Y != 0.0) {
            qy = Q_WEIGHT_Y * (field[resolve_q(r - 2, h, v) * w + c] - 4.0 * field[resolve_q(r - 1, h, v) * w + c] + 6.0 * field[at] -
                               4.0 * field[resolve_q(r + 1, h, v) * w + c] + field[resolve_q(r + 2, h, v) * w + c]);
        }
        c0[at] = (bits & 1u) != 0u ? sum.x : 0.0;
        c1[at] = (bits & 2u) != 0u ? sum.y : 0.0;
        c2[at] = (bits & 4u) != 0u ? qx : 0.0;
        c3[at] = (bits & 8u) != 0u ? qy : 0.0;
        return;
    }
    // ADJOINT's interior (channels are 0 where they have no term, so no test is needed).
    if (c < REACH + 1 || c + REACH + 1 >= w || r < REACH + 1 || r + REACH + 1 >= h) {
        return;
    }
    float sum = 0.0;
    TAPS(ADJOINT_TAP0)
    TAPS(ADJOINT_TAP1)
    TAPS(ADJOINT_TAP2)
    TAPS(ADJOINT_TAP3)
    field[at] = sum;
}
