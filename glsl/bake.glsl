// bumpbake's bake shader, shared by the bake_*.comp entry points.
//
// One invocation bakes one texel of a rectangle of the height field. The input buffer holds that
// rectangle plus a halo of HALO texels on every side, already resolved by the edge rules at true
// image edges and copied from neighbouring texels elsewhere, so the shader never asks where the
// rectangle lies in the image: a whole-image bake and one tile of a larger bake run the same code.
//
// Options are specialization constants, so each pipeline carries only the kernel and convention
// its bake uses; the compiler folds the branches on them away. Which results are written is chosen
// by the entry point (WRITE_NORMALS / WRITE_DERIVATIVES), so no buffer exists for an unused result.

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z = 1) in;

// Kernel ids match math::Kernel: 0 forward, 1 central, 2 prewitt, 3 sobel, 4 scharr,
// 5 central4, 6 smooth5.
layout(constant_id = 2) const uint KERNEL = 3;
// 1: +Y points down (DirectX); 0: +Y up (OpenGL).
layout(constant_id = 3) const uint GREEN_DOWN = 0;
// Texels the input rectangle extends past the output rectangle on each side (2 for the
// fourth-order kernels, else 1).
layout(constant_id = 4) const uint HALO = 1;

// The host picks these so nothing overflows whatever the strength (see bake/baker.rs): with the
// heights prescaled by a power of two, B = sigma * g, K = max(|sigma_x|, |sigma_y|, 1), and the
// shader normalizes (-c * g, tau) with c = sigma / K and tau = 1 / K, which is (-B, 1) / K.
layout(push_constant, std430) uniform Push {
    uint width;      // output rectangle width in texels
    uint height;     // output rectangle height in texels
    uint in_stride;  // row stride of the input, width + 2 * HALO
    float c_x;       // sigma_x / K, in [-1, 1]
    float c_y;       // sigma_y / K, in [-1, 1]
    float tau;       // 1 / K, in (0, 1]; may underflow to 0 at the largest strengths
    float d_x;       // sigma_x, saturated to the float range: B_u = d_x * gx
    float d_y;       // sigma_y, saturated: B_v = d_y * gy
} pc;

layout(set = 0, binding = 0, std430) readonly buffer Heights { float h[]; } heights;
#if WRITE_NORMALS
// Packed x, y, z per texel (a float array: vec3 arrays would pad to 16 bytes).
layout(set = 0, binding = 1, std430) writeonly buffer Normals { float n[]; } normals;
#endif
#if WRITE_DERIVATIVES
// Packed B_u, B_v per texel.
layout(set = 0, binding = 2, std430) writeonly buffer Derivs { float d[]; } derivs;
#endif

// Height at (x + dx, y + dy) of the output rectangle; dy grows downward, as rows do.
float height_at(uint x, uint y, int dx, int dy) {
    uint ix = uint(int(x + HALO) + dx);
    uint iy = uint(int(y + HALO) + dy);
    return heights.h[iy * pc.in_stride + ix];
}

const bool FOURTH_ORDER = KERNEL == 5u || KERNEL == 6u;
// Radius of the cross-axis smoothing.
const int SMOOTH_RADIUS = KERNEL == 6u ? 2 : (KERNEL >= 2u && KERNEL <= 4u) ? 1 : 0;

// Cross-axis smoothing weight at offset d (|d| <= SMOOTH_RADIUS); folded per kernel.
float weight(int d) {
    int a = abs(d);
    if (KERNEL == 2u) return 1.0;
    if (KERNEL == 3u) return a == 0 ? 2.0 : 1.0;
    if (KERNEL == 4u) return a == 0 ? 10.0 : 3.0;
    if (KERNEL == 6u) return a == 0 ? 6.0 : a == 1 ? 4.0 : 1.0;
    return 1.0;
}

// Numerators of the one-dimensional difference along X at row offset dy, and along Y (up) at
// column offset dx. Taps and weights are integers and the division comes once, at the end, so a
// gradient that cancels exactly stays exactly zero (see math::Kernel::difference_taps).
const float DIFF_DIVISOR = FOURTH_ORDER ? 12.0 : 2.0;

float diff_x(uint x, uint y, int dy) {
    float d1 = height_at(x, y, 1, dy) - height_at(x, y, -1, dy);
    if (FOURTH_ORDER) {
        return 8.0 * d1 - (height_at(x, y, 2, dy) - height_at(x, y, -2, dy));
    }
    return d1;
}

float diff_y(uint x, uint y, int dx) {
    float d1 = height_at(x, y, dx, -1) - height_at(x, y, dx, 1);
    if (FOURTH_ORDER) {
        return 8.0 * d1 - (height_at(x, y, dx, -2) - height_at(x, y, dx, 2));
    }
    return d1;
}

// (gx, gy) = (dh/dX, dh/dY) with Y up, in height units per texel (see math/kernels.rs).
vec2 gradient(uint x, uint y) {
    if (KERNEL == 0u) {
        float h0 = height_at(x, y, 0, 0);
        return vec2(height_at(x, y, 1, 0) - h0, height_at(x, y, 0, -1) - h0);
    }
    vec2 g = vec2(0.0);
    float total = 0.0;
    for (int d = -SMOOTH_RADIUS; d <= SMOOTH_RADIUS; ++d) {
        float w = weight(d);
        g += w * vec2(diff_x(x, y, d), diff_y(x, y, d));
        total += w;
    }
    return g / (total * DIFF_DIVISOR);
}

void main() {
    uint x = gl_GlobalInvocationID.x;
    uint y = gl_GlobalInvocationID.y;
    if (x >= pc.width || y >= pc.height) {
        return;
    }
    vec2 g = gradient(x, y);
    uint o = y * pc.width + x;
#if WRITE_NORMALS
    // a = B / K, |a| bounded by the prescaled gradient. Divide by the largest component before
    // normalizing (math::flat_normal does the same), so the length lies in [1, sqrt(3)].
    vec2 a = vec2(pc.c_x, pc.c_y) * g;
    float m = max(max(abs(a.x), abs(a.y)), pc.tau);
    vec3 n = vec3(0.0, 0.0, 1.0);
    if (m > 0.0) {
        vec3 v = vec3(-a / m, pc.tau / m);
        n = v / length(v);
    }
    if (GREEN_DOWN != 0u) {
        n.y = -n.y;
    }
    normals.n[3u * o] = n.x;
    normals.n[3u * o + 1u] = n.y;
    normals.n[3u * o + 2u] = n.z;
#endif
#if WRITE_DERIVATIVES
    // Saturate rather than overflow: the derivatives of a huge strength are huge, never Inf.
    const float FLT_MAX = 3.4028234663852886e38;
    vec2 b = clamp(vec2(pc.d_x, pc.d_y) * g, vec2(-FLT_MAX), vec2(FLT_MAX));
    derivs.d[2u * o] = b.x;
    derivs.d[2u * o + 1u] = b.y;
#endif
}
