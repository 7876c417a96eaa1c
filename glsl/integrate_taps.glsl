// Height from normals (math/integrate.rs): the gradient channels' weights, the bake's kernel
// (kernel.glsl's constants, set from math/kernels.rs). integrate_grad.comp applies them and their
// adjoint; integrate_spectrum.comp's RIGHT mode the adjoint on a clamped map.

#include "kernel.glsl"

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

// Gradient channel k's (0: gx, 1: gy) weight on the texel dx columns right and dy rows down
// (math::integrate::channels): gx = Σ smooth(dy)·diff(dx), gy the same across with Y up.
float gradient_weight(uint k, int dx, int dy) {
    if (k == 0u) {
        if (KERNEL == 0u) {
            return dy != 0 ? 0.0 : dx == 1 ? 1.0 : dx == 0 ? -1.0 : 0.0;
        }
        return smooth_w(dy) * diff_w(dx) / (smooth_total() * DIFF_DIVISOR);
    }
    if (KERNEL == 0u) {
        return dx != 0 ? 0.0 : dy == -1 ? 1.0 : dy == 0 ? -1.0 : 0.0;
    }
    return smooth_w(dx) * diff_w(-dy) / (smooth_total() * DIFF_DIVISOR);
}
