#version 450
// Height from normals, the transform solve (bake/integrate/fourier.rs): one stage of a Stockham
// radix-R FFT along the rows or the columns of a complex field, over one band of lines.
//
// Along an axis of N texels, a stage with `p` (the product of the radices of the stages before
// it) runs N / R butterflies a line: butterfly i reads src[i + j N/R] (j < R), turns each by
// the twiddle w^(j k), k = i mod p, w = e^(∓2πi / (p R)), takes their R-point DFT and writes
// output j to dst[(i − k) R + k + j p]. After the last stage (p R = N) the line holds its DFT
// in natural order (Bainville's formulation). The inverse turns the other way and is not
// scaled: the spectrum pass divides by the texel count.
//
// The field is parted (parts.glsl); the stages of a band run from the field through two
// scratch buffers of a band's lines and back into it, so the solve holds one complex field and
// two bands, not two fields. A source or destination is the field (its lines at their place,
// `line0` on) or a scratch (the band's lines packed, the lines' texels `band_lines` apart
// for the columns, so that neighbouring lanes read neighbouring texels either way).

#include "parts.glsl"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

// 2, 4 or 8 (written out), 3, 5 or 7 (a direct R-point DFT), or 1 (a copy: the second stage of
// an axis with one radix, which cannot write the field it reads).
layout(constant_id = 0) const uint RADIX = 8u;
// 0: along the rows (X), 1: along the columns (Y).
layout(constant_id = 1) const uint AXIS = 0u;
// 0: forward (e^−), 1: inverse (e^+).
layout(constant_id = 2) const uint INVERSE = 0u;

// Parts of the source and of the destination: the field's, or 1 for a scratch band.
layout(constant_id = 31) const uint SRC_PARTS = 1u;
layout(constant_id = 32) const uint DST_PARTS = 1u;

PARTED(vec2, src, readonly, 0)
PARTED(vec2, dst, writeonly, 4)
PARTED_READ(vec2, src, SRC_PARTS)
PARTED_WRITE(vec2, dst, DST_PARTS)
// e^(−2πi t / N) for t < N of this axis, at `twiddle_offset`.
layout(std430, binding = 8) readonly buffer Tables { vec2 tables[]; };

layout(push_constant, std430) uniform Push {
    uint width;
    uint height;
    uint p;
    uint twiddle_offset;
    // The band: its first line, and its lines.
    uint line0;
    uint band_lines;
    // 1 where the source (the destination) is the field, 0 where it is a scratch.
    uint src_field;
    uint dst_field;
} pc;

// Where the band's line l starts in the field or in a scratch, and how far apart its texels lie.
uvec2 line_at(bool field, uint l, uint n) {
    if (field) {
        uint line = pc.line0 + l;
        return AXIS == 0u ? uvec2(line * pc.width, 1u) : uvec2(line, pc.width);
    }
    return AXIS == 0u ? uvec2(l * n, 1u) : uvec2(l, pc.band_lines);
}

vec2 cmul(vec2 a, vec2 b) {
    return vec2(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
}

// a · (−i) forward, a · (+i) inverse: e^(∓iπ/2).
vec2 quarter(vec2 a) {
    return INVERSE == 0u ? vec2(a.y, -a.x) : vec2(-a.y, a.x);
}

void main() {
    uint n = AXIS == 0u ? pc.width : pc.height;
    uint butterflies = n / RADIX;
    // Lanes run along the line's butterflies for rows and across the lines for columns, so
    // that neighbouring lanes read neighbouring texels either way.
    uint i = AXIS == 0u ? gl_GlobalInvocationID.x : gl_GlobalInvocationID.y;
    uint line = AXIS == 0u ? gl_GlobalInvocationID.y : gl_GlobalInvocationID.x;
    if (i >= butterflies || line >= pc.band_lines) {
        return;
    }
    uvec2 from = line_at(pc.src_field != 0u, line, n), to = line_at(pc.dst_field != 0u, line, n);
    // i mod p, without the integer division where p is a power of two (lavapipe scalarizes it).
    uint k = (pc.p & (pc.p - 1u)) == 0u ? i & (pc.p - 1u) : i % pc.p;
    // Twiddle t of this axis is e^(−2πi t / N); w^(j k) is t = j k N / (p R).
    uint step = k * (n / (pc.p * RADIX));
    vec2 x[8];
    for (uint j = 0u; j < RADIX; ++j) {
        vec2 v = src_at(from.x + (i + j * butterflies) * from.y);
        if (j > 0u) {
            vec2 t = tables[pc.twiddle_offset + j * step];
            v = cmul(v, INVERSE == 0u ? t : vec2(t.x, -t.y));
        }
        x[j] = v;
    }
    vec2 y[8];
    if (RADIX == 1u) {
        y[0] = x[0];
    } else if (RADIX == 3u || RADIX == 5u || RADIX == 7u) {
        // y_m = Σ_j x_j e^(∓2πi jm/R), the roots being twiddles jm mod R times N/R.
        uint root = n / RADIX;
        for (uint m = 0u; m < RADIX; ++m) {
            vec2 sum = x[0];
            for (uint j = 1u; j < RADIX; ++j) {
                vec2 t = tables[pc.twiddle_offset + ((j * m) % RADIX) * root];
                sum += cmul(x[j], INVERSE == 0u ? t : vec2(t.x, -t.y));
            }
            y[m] = sum;
        }
    } else if (RADIX == 2u) {
        y[0] = x[0] + x[1];
        y[1] = x[0] - x[1];
    } else if (RADIX == 4u) {
        vec2 a0 = x[0] + x[2], a1 = x[0] - x[2], a2 = x[1] + x[3], a3 = quarter(x[1] - x[3]);
        y[0] = a0 + a2;
        y[1] = a1 + a3;
        y[2] = a0 - a2;
        y[3] = a1 - a3;
    } else {
        // Two 4-point DFTs, of the even and the odd inputs, then one radix-2 step with e^(∓iπm/4).
        vec2 a0 = x[0] + x[4], a1 = x[0] - x[4], a2 = x[2] + x[6], a3 = quarter(x[2] - x[6]);
        vec2 e0 = a0 + a2, e1 = a1 + a3, e2 = a0 - a2, e3 = a1 - a3;
        vec2 b0 = x[1] + x[5], b1 = x[1] - x[5], b2 = x[3] + x[7], b3 = quarter(x[3] - x[7]);
        vec2 o0 = b0 + b2, o1 = b1 + b3, o2 = b0 - b2, o3 = b1 - b3;
        const float c = 0.70710678118654752;
        float s = INVERSE == 0u ? -c : c;
        o1 = cmul(o1, vec2(c, s));
        o2 = quarter(o2);
        o3 = cmul(o3, vec2(-c, s));
        y[0] = e0 + o0;
        y[4] = e0 - o0;
        y[1] = e1 + o1;
        y[5] = e1 - o1;
        y[2] = e2 + o2;
        y[6] = e2 - o2;
        y[3] = e3 + o3;
        y[7] = e3 - o3;
    }
    uint out0 = (i - k) * RADIX + k;
    for (uint j = 0u; j < RADIX; ++j) {
        dst_put(to.x + (out0 + j * pc.p) * to.y, y[j]);
    }
}
