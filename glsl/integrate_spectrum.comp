#version 450
// Height from normals, the transform solves (bake/integrate/fourier.rs): the least-squares
// heights frequency by frequency, and the steps between the FFTs.
//
// FOURIER (a map repeating along both axes):
// On a map that repeats along both axes every channel of math::integrate is a periodic
// convolution, so its symbol σ_c(k) = Σ_taps w e^(i θ·d) diagonalises it, and the normal
// equations' solution is H(k) = Σ_c conj(σ_c) T_c(k) / Σ_c |σ_c|², with T_c the transform of
// channel c's target (the Nyquist channels' targets are 0), and H(0) = 0 (the zero-mean
// solution). The two targets come in as one complex field t_x + i t_y, whose transform F gives
// T_x(k) = (F(k) + conj F(−k)) / 2 and T_y(k) = (F(k) − conj F(−k)) / 2i.
//
// Each invocation solves k and −k together, H(−k) = conj H(k) (the heights are real), so the
// spectrum is solved in place.
//
// COSINE (a map clamped along both axes, a 3 × 3 kernel): the clamp is the half-sample
// reflection there, so the normal equations are the cosine transform's (DCT-II), with the
// same symbols at θ = πk/N, and H = DCT(Dᵀt) / Σ_c |σ_c|². The right side Dᵀt comes from the
// targets in the complex field (RIGHT: each texel gathers the taps that read it, the clamp's
// folds included). The DCT goes through one complex
// FFT of the reordered right side (Makhoul): v = x[0], x[2], …, x[3], x[1] along each axis,
// X(k) = ½ Re(a_x a_y V(kx, ky) + a_x conj(a_y) V(kx, −ky)) with a = e^(−iπk/2N); its inverse
// is the inverse FFT of conj(a_x a_y) ((X(k) − X(N−k)) − i (X(Nx−kx, ky) + X(kx, Ny−ky))), X
// being 0 at index N, un-reordered.
#include "integrate_taps.glsl"
#include "parts.glsl"

// One row of texels a workgroup, so that a workgroup's texels (and their −k) lie in one part.
layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

// 0 SOLVE: field = H / (width · height) from field = F, in place. 1 REAL: real = Re field.
// 2 REORDER: field = the reordered real, imaginary 0. 3 COSINE: real = H from field = V.
// 4 PRETWIDDLE: field = the inverse's spectrum of real = H, over width · height.
// 5 UNREORDER: real = Re field, un-reordered. 6 RIGHT: real = Dᵀt from field = t_x + i t_y.
layout(constant_id = 0) const uint MODE = 0u;

// The complex field (parts.glsl).
// Parts of each field.
layout(constant_id = 31) const uint PARTS = 1u;

PARTED(vec2, field, , 0)
PARTED_READ(vec2, field, PARTS)
PARTED_WRITE(vec2, field, PARTS)
// From `symbols`: channel c's taps in row dy, Σ w e^(i θx dx), at (c · 5 + dy + 2) · width + kx;
// from `shifts`: e^(i θy dy) at (dy + 2) · height + ky; from `halves` (COSINE): e^(−iπkx/2W)
// for kx < width, then e^(−iπky/2H) for ky < height.
layout(std430, binding = 4) readonly buffer Tables { vec2 tables[]; };
// The real field, parted as the complex one: the heights, or (COSINE's) the right side and the
// solved spectrum.
PARTED(float, real, , 5)
PARTED_READ(float, real, PARTS)
PARTED_WRITE(float, real, PARTS)

layout(push_constant, std430) uniform Push {
    uint width;
    uint height;
    uint symbols;
    uint shifts;
    uint halves;
} pc;

vec2 cmul(vec2 a, vec2 b) {
    return vec2(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
}

vec2 conj(vec2 a) {
    return vec2(a.x, -a.y);
}

// Σ_c conj(σ_c) t_c and Σ_c |σ_c|² at (kx, ky), the Nyquist channels' targets 0.
void symbols(uint kx, uint ky, vec2 tx, vec2 ty, out vec2 num, out float den) {
    num = vec2(0.0);
    den = 0.0;
    for (uint c = 0u; c < 4u; ++c) {
        vec2 s = vec2(0.0);
        for (uint dy = 0u; dy < 5u; ++dy) {
            s += cmul(tables[pc.symbols + (c * 5u + dy) * pc.width + kx], tables[pc.shifts + dy * pc.height + ky]);
        }
        den += dot(s, s);
        if (c == 0u) {
            num += cmul(conj(s), tx);
        } else if (c == 1u) {
            num += cmul(conj(s), ty);
        }
    }
}

// Makhoul's reordering: position m of an axis of n holds texel 2m (m < n/2) or 2n − 1 − 2m.
uint reordered(uint m, uint n) {
    return 2u * m < n ? 2u * m : 2u * n - 1u - 2u * m;
}

// The real field's (kx, ky), 0 at an index of n.
float at_k(uint kx, uint ky) {
    return kx >= pc.width || ky >= pc.height ? 0.0 : real_at(ky * pc.width + kx);
}

// RIGHT's tap (dx, dy): texel (c, r) gathers the targets of every texel i that reads it through
// the tap, i = (c − dx, r − dy) inside the map, and the edge texel itself where the tap reaches
// past a clamped edge (a one-texel clamp reads texel −1 as 0 and N as N − 1).
#define RIGHT_TAP(dx, dy) {                                                                   \
        vec2 wt = vec2(gradient_weight(0u, dx, dy), gradient_weight(1u, dx, dy));             \
        if (wt != vec2(0.0)) {                                                                \
            int x1 = c - (dx), y1 = r - (dy);                                                 \
            bool xin = x1 >= 0 && x1 < w, yin = y1 >= 0 && y1 < h;                            \
            bool xfold = ((dx) == -1 && c == 0) || ((dx) == 1 && c == w - 1);                 \
            bool yfold = ((dy) == -1 && r == 0) || ((dy) == 1 && r == h - 1);                 \
            vec2 s = vec2(0.0);                                                               \
            if (xin && yin) { s += field_at(uint(y1 * w + x1)); }                             \
            if (xfold && yin) { s += field_at(uint(y1 * w + c)); }                            \
            if (xin && yfold) { s += field_at(uint(r * w + x1)); }                            \
            if (xfold && yfold) { s += field_at(uint(r * w + c)); }                           \
            sum += dot(wt, s);                                                                \
        } }
#define RIGHT_ROW(dy) RIGHT_TAP(-1, dy) RIGHT_TAP(0, dy) RIGHT_TAP(1, dy)

void main() {
    uint kx = gl_GlobalInvocationID.x, ky = gl_GlobalInvocationID.y;
    uint w = pc.width, h = pc.height;
    if (kx >= w || ky >= h) {
        return;
    }
    uint i = ky * w + kx;
    if (MODE == 6u) {
        int c = int(kx), r = int(ky), w = int(pc.width), h = int(pc.height);
        float sum = 0.0;
        RIGHT_ROW(-1) RIGHT_ROW(0) RIGHT_ROW(1)
        real_put(i, sum);
        return;
    }
    if (MODE == 1u) {
        real_put(i, field_at(i).x);
        return;
    }
    if (MODE == 2u) {
        field_put(i, vec2(real_at(reordered(ky, h) * w + reordered(kx, w)), 0.0));
        return;
    }
    if (MODE == 5u) {
        real_put(reordered(ky, h) * w + reordered(kx, w), field_at(i).x);
        return;
    }
    if (MODE == 3u || MODE == 4u) {
        vec2 ax = tables[pc.halves + kx], ay = tables[pc.halves + w + ky];
        if (MODE == 3u) {
            vec2 v = cmul(cmul(ax, ay), field_at(i)) + cmul(cmul(ax, conj(ay)), field_at((ky == 0u ? 0u : h - ky) * w + kx));
            vec2 num;
            float den;
            // The right side is real: it enters as the gradient channel's own target would,
            // through Σ|σ|² alone (Dᵀt is already applied).
            symbols(kx, ky, vec2(0.0), vec2(0.0), num, den);
            real_put(i, i == 0u ? 0.0 : 0.5 * v.x / den);
            return;
        }
        float a = at_k(kx, ky) - at_k(w - kx, h - ky);
        float b = at_k(w - kx, ky) + at_k(kx, h - ky);
        field_put(i, cmul(conj(cmul(ax, ay)), vec2(a, -b)) * (1.0 / (float(w) * float(h))));
        return;
    }
    // SOLVE, k with −k: the invocation of the smaller index writes both.
    uint m = (ky == 0u ? 0u : h - ky) * w + (kx == 0u ? 0u : w - kx);
    if (m < i) {
        return;
    }
    vec2 f = field_at(i);
    vec2 fm = conj(field_at(m));
    vec2 tx = 0.5 * (f + fm);
    vec2 d = 0.5 * (f - fm);
    vec2 ty = vec2(d.y, -d.x);
    vec2 num;
    float den;
    symbols(kx, ky, tx, ty, num, den);
    // Only the constant has no term at all (every other frequency has a gradient or a Nyquist
    // term); its den is not exactly 0 in f32, where the symbols' sums leave a rounding.
    vec2 hk = i == 0u ? vec2(0.0) : num * (1.0 / (den * float(w) * float(h)));
    field_put(i, hk);
    if (m != i) {
        field_put(m, conj(hk));
    }
}
