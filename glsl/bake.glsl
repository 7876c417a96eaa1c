// bumpbake's bake shader, shared by the bake_*.comp entry points.
//
// One invocation bakes TEXELS consecutive texels of a row of a rectangle of the height field. The input buffer holds that
// rectangle plus a halo of HALO texels on every side, already resolved by the edge rules at true
// image edges and copied from neighbouring texels elsewhere, so the shader never asks where the
// rectangle lies in the image: a whole-image bake and one tile of a larger bake run the same code.
//
// Options are specialization constants, so each pipeline carries only the kernel and convention
// its bake uses; the compiler folds the branches on them away. Which results are written is chosen
// by the entry point (WRITE_NORMALS / WRITE_DERIVATIVES), so no buffer exists for an unused result.
//
// How heights are read is READ, a macro: build.rs compiles each entry point once per value (the
// `variants:` line of the bake_*.comp files). Each path inlines the kernel and the normal into its
// own code, so a module holding every path is some 40 times larger than one path. The driver
// translates and inlines the whole module before it folds the specialization constants, and on
// lavapipe that made creating the pipeline cost 100 ms (bench's start-up); one path costs 8.
//   READ_TEXEL   one texel an invocation, straight from the buffer;
//   READ_BLOCK   TEXELS x ROWS texels an invocation from a block of registers;
//   READ_SHARED  one texel an invocation from the workgroup's tile in shared memory;
//   READ_SAMPLED a texture transform maps each output texel to a point of the (repeating) bump
//                map, whose gradient is blended bilinearly from the four nearest texels and
//                carried by the chain rule J (one texel an invocation);
//   READ_SLOPES  a layered bake's last pass: binding 0 holds the summed slopes B of the output
//                rectangle (two floats a texel, no halo; glsl/layer.comp adds the layers to
//                them), and only the normal is computed (one texel an invocation).
#ifndef READ
#error "READ and READ_TEXEL … READ_SLOPES are set by build.rs (see the variants: line of the entry point)"
#endif

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z = 1) in;

// 1: +Y points down (DirectX); 0: +Y up (OpenGL).
layout(constant_id = 3) const uint GREEN_DOWN = 0;
// 0: the tangent frame (the plain path); 1: another flat frame P_s, P_t; 2: the lat/long sphere.
layout(constant_id = 5) const uint SURFACE = 0;
// Texels per invocation along x (1, 2, 4 or 8) with READ_BLOCK: the invocation loads its block
// of heights plus halo into registers once and every texel's kernel reads it there: on CPU
// devices (lavapipe) this is what the benchmark shows fastest.
layout(constant_id = 7) const uint TEXELS = 1;
// What the normals buffer receives, so readback moves only the bytes the one encoder needs:
// 0 three floats a texel; 1 the 8-bit PNG codes (r | g << 8 | b << 16); 2 the 16-bit PNG codes
// (r | g << 16, then b); 3 IEEE half floats (x | y << 16, then z), rounded to nearest even.
// The codes are computed exactly as io::png_code and half::f16::from_f32 compute them, so the
// bytes match the float path's (tested).
layout(constant_id = 8) const uint PACK = 0;
// Rows of TEXELS texels each invocation bakes (1 or 2) from the same READ_BLOCK: a taller block
// shares its halo rows between them.
layout(constant_id = 10) const uint ROWS = 1;
#include "kernel.glsl"
#include "round.glsl"
#include "unit.glsl"
#include "wrap.glsl"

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
    uint origin_x;   // the output rectangle's place in the map
    uint origin_y;
    uint map_w;      // the whole map's size
    uint map_h;
    float j00, j01, j10, j11;  // chain rule: g_out = J g_in (READ_SAMPLED)
    float m00, m01, m10, m11;  // (s, t) = M (u, v) + o (READ_SAMPLED)
    float o_s, o_t;
    float ps_x, ps_y, ps_z;    // the flat frame (SURFACE 1)
    float pt_x, pt_y, pt_z;
    float radius;              // the sphere (SURFACE 2)
} pc;

layout(set = 0, binding = 0, std430) readonly buffer Heights { float h[]; } heights;
#if WRITE_NORMALS
// Per texel: x, y, z as float bits, or the packed words of PACK (a uint array: vec3 arrays
// would pad to 16 bytes, and uint stores keep every bit).
layout(set = 0, binding = 1, std430) writeonly buffer Normals { uint n[]; } normals;

// round((c * 0.5 + 0.5) * max), half away from zero, clamped: io::png_code's arithmetic, one
// rounding per operation (precise: no fused multiply-add).
uint png_code(float c, float max_code) {
    precise float v = c * 0.5 + 0.5;
    precise float scaled = v * max_code;
    return uint(clamp(round_half_away(scaled), 0.0, max_code));
}

// IEEE binary16 bits of v, rounded to nearest even (what half::f16::from_f32 does), for the
// normals' range |v| <= 1: normal and subnormal halves, signed zero.
uint half_bits(float v) {
    uint b = floatBitsToUint(v);
    uint sign = (b >> 16) & 0x8000u;
    uint mag = b & 0x7FFFFFFFu;
    int e = int(mag >> 23) - 127;
    if (e < -25) {
        return sign; // rounds to zero (also flushes f32 denormals)
    }
    uint mant = (mag & 0x7FFFFFu) | 0x800000u; // with the implicit bit
    uint shift;
    uint base;
    if (e < -14) {
        // Subnormal half: value = mant * 2^(e - 23) = m * 2^-24.
        shift = uint(-1 - e); // 13 + (-14 - e)
        base = 0u;
    } else {
        shift = 13u;
        base = uint(e + 15) << 10;
        mant &= 0x7FFFFFu;
    }
    uint kept = mant >> shift;
    uint rest = mant & ((1u << shift) - 1u);
    uint halfway = 1u << (shift - 1u);
    uint h = base + kept;
    if (rest > halfway || (rest == halfway && (kept & 1u) != 0u)) {
        h += 1u; // a carry into the exponent is still the right half
    }
    return sign | h;
}
#endif
#if WRITE_DERIVATIVES
// Packed B_u, B_v per texel.
layout(set = 0, binding = 2, std430) writeonly buffer Derivs { float d[]; } derivs;
#endif

// The block of an invocation that bakes ROWS x TEXELS texels from (block_x0, block_y0): rows
// block_y0 - HALO .. block_y0 + ROWS - 1 + HALO, columns block_x0 - HALO .. block_x0 + TEXELS -
// 1 + HALO (at most 6 x 12).
#if READ == READ_BLOCK
const uint MAX_BLOCK_ROWS = 6u;
const uint MAX_BLOCK_COLS = 12u;
float block[MAX_BLOCK_ROWS][MAX_BLOCK_COLS];
uint block_x0 = 0u;
uint block_y0 = 0u;

void load_block(uint x0, uint y0) {
    block_x0 = x0;
    block_y0 = y0;
    // Columns and rows past the input's edges (a last, partial block) read its last column or
    // row: in bounds, and those texels are never written.
    uint last = pc.in_stride - 1u;
    uint last_row = pc.height + 2u * HALO - 1u;
    for (uint r = 0u; r < ROWS + 2u * HALO; ++r) {
        uint row = min(y0 + r, last_row) * pc.in_stride;
        for (uint c = 0u; c < TEXELS + 2u * HALO; ++c) {
            block[r][c] = heights.h[row + min(x0 + c, last)];
        }
    }
}

#endif

#if READ == READ_SHARED
// The workgroup's heights plus halo: up to (16 + 4) x (16 + 4).
const uint MAX_SHARED_SIDE = 20u;
shared float tile[MAX_SHARED_SIDE * MAX_SHARED_SIDE];

// Copies the workgroup's rectangle plus halo into `tile`, every invocation a share of it;
// texels past the input's edges (a partial workgroup) repeat its last column or row.
void load_shared() {
    uint side_x = gl_WorkGroupSize.x + 2u * HALO;
    uint side_y = gl_WorkGroupSize.y + 2u * HALO;
    uint x0 = gl_WorkGroupID.x * gl_WorkGroupSize.x;
    uint y0 = gl_WorkGroupID.y * gl_WorkGroupSize.y;
    uint last_x = pc.in_stride - 1u;
    uint last_y = pc.height + 2u * HALO - 1u;
    uint count = gl_WorkGroupSize.x * gl_WorkGroupSize.y;
    for (uint i = gl_LocalInvocationIndex; i < side_x * side_y; i += count) {
        uint ix = min(x0 + i % side_x, last_x);
        uint iy = min(y0 + i / side_x, last_y);
        tile[(i / side_x) * MAX_SHARED_SIDE + i % side_x] = heights.h[iy * pc.in_stride + ix];
    }
    barrier();
}
#endif

// Height at (x + dx, y + dy) of the output rectangle; dy grows downward, as rows do.
float height_at(uint x, uint y, int dx, int dy) {
#if READ == READ_SHARED
    uint lx = uint(int(gl_LocalInvocationID.x + HALO) + dx);
    uint ly = uint(int(gl_LocalInvocationID.y + HALO) + dy);
    return tile[ly * MAX_SHARED_SIDE + lx];
#elif READ == READ_BLOCK
    return block[uint(int(y - block_y0 + HALO) + dy)][uint(int(x - block_x0 + HALO) + dx)];
#else
    uint ix = uint(int(x + HALO) + dx);
    uint iy = uint(int(y + HALO) + dy);
    return heights.h[iy * pc.in_stride + ix];
#endif
}

#include "gradient.glsl"

#if READ == READ_SAMPLED
// The gradient per output texel at output texel (x, y) of this rectangle.
vec2 output_gradient(uint x, uint y) {
    // The input is the whole map; (x, y) is the output texel, placed by the origin.
    float w = float(pc.map_w);
    float h = float(pc.map_h);
    float u = (float(pc.origin_x + x) + 0.5) / w;
    float v = 1.0 - (float(pc.origin_y + y) + 0.5) / h;
    float s = pc.m00 * u + pc.m01 * v + pc.o_s;
    float t = pc.m10 * u + pc.m11 * v + pc.o_t;
    vec2 p = vec2(s * w - 0.5, (1.0 - t) * h - 0.5);
    vec2 p0 = floor(p);
    vec2 f = p - p0;
    uint c0 = wrap_texel(p0.x, w, WRAP_REPEAT);
    uint c1 = wrap_texel(p0.x + 1.0, w, WRAP_REPEAT);
    uint r0 = wrap_texel(p0.y, h, WRAP_REPEAT);
    uint r1 = wrap_texel(p0.y + 1.0, h, WRAP_REPEAT);
    vec2 g = (1.0 - f.x) * (1.0 - f.y) * gradient(c0, r0) + f.x * (1.0 - f.y) * gradient(c1, r0)
           + (1.0 - f.x) * f.y * gradient(c0, r1) + f.x * f.y * gradient(c1, r1);
    return vec2(pc.j00 * g.x + pc.j01 * g.y, pc.j10 * g.x + pc.j11 * g.y);
}
#elif READ == READ_SLOPES
// The summed slopes B of output texel (x, y), per output texel (the host pushes d = 1).
vec2 output_gradient(uint x, uint y) {
    uint o = y * pc.width + x;
    return vec2(heights.h[2u * o], heights.h[2u * o + 1u]);
}
#else
vec2 output_gradient(uint x, uint y) {
    return gradient(x, y);
}
#endif

// Blinn on the frame (P_s, P_t): (N + B_u (N^ x P_t) - B_v (N^ x P_s)) / K, from a = B / K and
// tau = 1 / K, then divided by its largest component and normalized.
vec3 frame_normal(vec3 ps, vec3 pt, vec2 a, float tau) {
    vec3 nn = cross(ps, pt);
    vec3 nh = normalize(nn);
    return unit(tau * nn + a.x * cross(nh, pt) - a.y * cross(nh, ps), nh);
}

void bake_texel(uint x, uint y) {
    vec2 g = output_gradient(x, y);
    uint o = y * pc.width + x;
#if WRITE_NORMALS
#if READ == READ_SLOPES
    // g is B itself: K = max(|B_u|, |B_v|, 1) per texel, as the host's K is per bake.
    float k = max(max(abs(g.x), abs(g.y)), 1.0);
    vec2 a = g / k;
    float tau = 1.0 / k;
#else
    // a = B / K, |a| bounded by the prescaled gradient.
    vec2 a = vec2(pc.c_x, pc.c_y) * g;
    float tau = pc.tau;
#endif
    vec3 n = vec3(0.0, 0.0, 1.0);
    if (SURFACE == 0u) {
        // The tangent frame: normalize(-a, tau).
        n = unit(vec3(-a, tau), n);
    } else if (SURFACE == 1u) {
        n = frame_normal(vec3(pc.ps_x, pc.ps_y, pc.ps_z), vec3(pc.pt_x, pc.pt_y, pc.pt_z), a, tau);
    } else {
        // Longitude across the columns, latitude down the rows (top row north), at the centre.
        const float PI = 3.14159265358979;
        float lon = -PI + (float(pc.origin_x + x) + 0.5) * (2.0 * PI / float(pc.map_w));
        float lat = 0.5 * PI - (float(pc.origin_y + y) + 0.5) * (PI / float(pc.map_h));
        float sl = sin(lon), cl = cos(lon), sp = sin(lat), cp = cos(lat);
        vec3 ps = pc.radius * vec3(cp * cl, 0.0, -cp * sl);
        vec3 pt = pc.radius * vec3(-sp * sl, cp, -sp * cl);
        n = frame_normal(ps, pt, a, tau);
    }
    if (GREEN_DOWN != 0u) {
        n.y = -n.y;
    }
    if (PACK == 1u) {
        normals.n[o] = png_code(n.x, 255.0) | (png_code(n.y, 255.0) << 8) | (png_code(n.z, 255.0) << 16);
    } else if (PACK == 2u) {
        normals.n[2u * o] = png_code(n.x, 65535.0) | (png_code(n.y, 65535.0) << 16);
        normals.n[2u * o + 1u] = png_code(n.z, 65535.0);
    } else if (PACK == 3u) {
        normals.n[2u * o] = half_bits(n.x) | (half_bits(n.y) << 16);
        normals.n[2u * o + 1u] = half_bits(n.z);
    } else {
        normals.n[3u * o] = floatBitsToUint(n.x);
        normals.n[3u * o + 1u] = floatBitsToUint(n.y);
        normals.n[3u * o + 2u] = floatBitsToUint(n.z);
    }
#endif
#if WRITE_DERIVATIVES
    // Saturate rather than overflow: the derivatives of a huge strength are huge, never Inf.
    const float FLT_MAX = 3.4028234663852886e38;
    vec2 b = clamp(vec2(pc.d_x, pc.d_y) * g, vec2(-FLT_MAX), vec2(FLT_MAX));
    derivs.d[2u * o] = b.x;
    derivs.d[2u * o + 1u] = b.y;
#endif
}

void main() {
    uint y = gl_GlobalInvocationID.y;
#if READ == READ_SHARED
    // Every invocation reaches the barrier, in range or not.
    load_shared();
    uint x = gl_GlobalInvocationID.x;
    if (x < pc.width && y < pc.height) {
        bake_texel(x, y);
    }
#elif READ == READ_BLOCK
    uint x0 = gl_GlobalInvocationID.x * TEXELS;
    uint y0 = gl_GlobalInvocationID.y * ROWS;
    if (x0 >= pc.width || y0 >= pc.height) {
        return;
    }
    load_block(x0, y0);
    for (uint r = 0u; r < ROWS; ++r) {
        for (uint t = 0u; t < TEXELS; ++t) {
            if (x0 + t < pc.width && y0 + r < pc.height) {
                bake_texel(x0 + t, y0 + r);
            }
        }
    }
#else
    uint x = gl_GlobalInvocationID.x;
    if (x >= pc.width || y >= pc.height) {
        return;
    }
    bake_texel(x, y);
#endif
}
