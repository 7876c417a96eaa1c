#version 450
// Height from normals, the transform solve (bake/integrate/fourier.rs): the least-squares
// heights frequency by frequency, and their real part.
//
// On a map that repeats along both axes every channel of math::integrate is a periodic
// convolution, so its symbol σ_c(k) = Σ_taps w e^(i θ·d) diagonalises it, and the normal
// equations' solution is H(k) = Σ_c conj(σ_c) T_c(k) / Σ_c |σ_c|², with T_c the transform of
// channel c's target (the Nyquist channels' targets are 0), and H(0) = 0 (the zero-mean
// solution). The two targets come in as one complex field t_x + i t_y, whose transform F gives
// T_x(k) = (F(k) + conj F(−k)) / 2 and T_y(k) = (F(k) − conj F(−k)) / 2i.

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

// 0 SOLVE: dst = H / (width · height) from src = F. 1 REAL: heights = Re src.
layout(constant_id = 0) const uint MODE = 0u;

layout(std430, binding = 0) readonly buffer Src { vec2 src[]; };
layout(std430, binding = 1) writeonly buffer Dst { vec2 dst[]; };
// From `symbols`: channel c's taps in row dy, Σ w e^(i θx dx), at (c · 5 + dy + 2) · width + kx;
// from `shifts`: e^(i θy dy) at (dy + 2) · height + ky.
layout(std430, binding = 2) readonly buffer Tables { vec2 tables[]; };
layout(std430, binding = 3) writeonly buffer Heights { float heights[]; };

layout(push_constant, std430) uniform Push {
    uint width;
    uint height;
    uint symbols;
    uint shifts;
} pc;

vec2 cmul(vec2 a, vec2 b) {
    return vec2(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
}

vec2 conj(vec2 a) {
    return vec2(a.x, -a.y);
}

void main() {
    uint kx = gl_GlobalInvocationID.x, ky = gl_GlobalInvocationID.y;
    uint w = pc.width, h = pc.height;
    if (kx >= w || ky >= h) {
        return;
    }
    uint i = ky * w + kx;
    if (MODE == 1u) {
        heights[i] = src[i].x;
        return;
    }
    vec2 f = src[i];
    // −k, with both sizes powers of two.
    vec2 fm = conj(src[((h - ky) & (h - 1u)) * w + ((w - kx) & (w - 1u))]);
    vec2 tx = 0.5 * (f + fm);
    vec2 d = 0.5 * (f - fm);
    vec2 ty = vec2(d.y, -d.x);
    vec2 num = vec2(0.0);
    float den = 0.0;
    for (uint c = 0u; c < 4u; ++c) {
        vec2 s = vec2(0.0);
        for (uint dy = 0u; dy < 5u; ++dy) {
            s += cmul(tables[pc.symbols + (c * 5u + dy) * w + kx], tables[pc.shifts + dy * h + ky]);
        }
        den += dot(s, s);
        if (c == 0u) {
            num += cmul(conj(s), tx);
        } else if (c == 1u) {
            num += cmul(conj(s), ty);
        }
    }
    // Only the constant has no term at all (every other frequency has a gradient or a Nyquist
    // term); its den is not exactly 0 in f32, where the symbols' sums leave a rounding.
    dst[i] = i == 0u ? vec2(0.0) : num * (1.0 / (den * float(w) * float(h)));
}
