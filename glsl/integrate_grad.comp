#version 450
// Height from normals (math/integrate.rs): the least-squares problem's channels and their exact
// adjoint. FORWARD applies each channel's stencil to the heights, with the bake's edge rules,
// where the channel has a term (zero elsewhere): the residual's D h. ADJOINT gathers Dᵀ c: for
// every texel j, the weight of every (texel i, tap) whose edge-resolved source is j, times
// channel value c[i]. Both passes read the stencils from one small buffer the host fills from
// math::integrate::channels, so the kernel's weights are written once.

#include "wrap.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

// 0: FORWARD, heights -> channels. 1: ADJOINT, channels -> heights.
layout(constant_id = 0) const uint MODE = 0u;

const uint MAX_TAPS = 25u;
const int REACH = 2;

// counts[k], then for channel k at 4 + 3·(k·MAX_TAPS + t): dx, dy, weight.
layout(std430, binding = 0) readonly buffer Stencil { float stencil[]; };
layout(std430, binding = 1) buffer Field { float field[]; };
layout(std430, binding = 2) buffer C0 { float c0[]; };
layout(std430, binding = 3) buffer C1 { float c1[]; };
layout(std430, binding = 4) buffer C2 { float c2[]; };
layout(std430, binding = 5) buffer C3 { float c3[]; };
// Bit k: channel k has a term at the texel (math::integrate::terms: the edge rules and the mask).
layout(std430, binding = 6) readonly buffer Terms { uint terms[]; };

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

bool valid(uint k, int c, int r) {
    return (terms[r * int(pc.width) + c] & (1u << k)) != 0u;
}

float channel(uint k, uint i) {
    return k == 0u ? c0[i] : k == 1u ? c1[i] : k == 2u ? c2[i] : c3[i];
}

void set_channel(uint k, uint i, float v) {
    if (k == 0u) { c0[i] = v; } else if (k == 1u) { c1[i] = v; } else if (k == 2u) { c2[i] = v; } else { c3[i] = v; }
}

uint taps(uint k) {
    return uint(stencil[k]);
}

void tap(uint k, uint t, out int dx, out int dy, out float w) {
    uint o = 4u + 3u * (k * MAX_TAPS + t);
    dx = int(stencil[o]);
    dy = int(stencil[o + 1u]);
    w = stencil[o + 2u];
}

// The texels i of an axis of n whose tap at offset d reads texel j: i = j - d where that lies in
// the axis, and i = v - d for each index v past an edge (|v - edge| <= REACH) that resolves to j.
int preimages(int j, int d, int n, uint rule, out int list[5]) {
    int count = 0;
    if (j - d >= 0 && j - d < n) {
        list[count++] = j - d;
    }
    for (int e = 0; e < 4; ++e) {
        int v = e < 2 ? e - 2 : n + e - 2;
        int i = v - d;
        if (i >= 0 && i < n && resolve(v, n, rule) == j) {
            list[count++] = i;
        }
    }
    return count;
}

void main() {
    int c = int(gl_GlobalInvocationID.x), r = int(gl_GlobalInvocationID.y);
    int w = int(pc.width), h = int(pc.height);
    if (c >= w || r >= h) {
        return;
    }
    uint at = uint(r * w + c);
    if (MODE == 0u) {
        for (uint k = 0u; k < 4u; ++k) {
            float sum = 0.0;
            if (valid(k, c, r)) {
                for (uint t = 0u; t < taps(k); ++t) {
                    int dx, dy;
                    float wt;
                    tap(k, t, dx, dy, wt);
                    sum += wt * field[resolve(r + dy, h, pc.wrap_v) * w + resolve(c + dx, w, pc.wrap_u)];
                }
            }
            set_channel(k, at, sum);
        }
        return;
    }
    // ADJOINT. Away from the edges (3 texels: a mirrored index 2 past the edge reads texel 2)
    // each tap has the one preimage (c - dx, r - dy).
    bool interior = c >= REACH + 1 && c + REACH + 1 < w && r >= REACH + 1 && r + REACH + 1 < h;
    float sum = 0.0;
    for (uint k = 0u; k < 4u; ++k) {
        for (uint t = 0u; t < taps(k); ++t) {
            int dx, dy;
            float wt;
            tap(k, t, dx, dy, wt);
            if (interior) {
                int ic = c - dx, ir = r - dy;
                if (valid(k, ic, ir)) {
                    sum += wt * channel(k, uint(ir * w + ic));
                }
                continue;
            }
            int xs[5], ys[5];
            int nx = preimages(c, dx, w, pc.wrap_u, xs);
            int ny = preimages(r, dy, h, pc.wrap_v, ys);
            for (int a = 0; a < ny; ++a) {
                for (int b = 0; b < nx; ++b) {
                    if (valid(k, xs[b], ys[a])) {
                        sum += wt * channel(k, uint(ys[a] * w + xs[b]));
                    }
                }
            }
        }
    }
    field[at] = sum;
}
