#version 450
// Encodes one level of the mip chain, over one band of rows, into the bytes of a texture file:
// BC5 (two BC4 blocks, x then y) or BC4 by blocks of 4×4 texels, or uncompressed texels. The
// content is the normal map or the roughness of each texel (chain.glsl has what a level holds).
//
// A BC4 channel tries the 8-value mode (e0 > e1) and the 6-value mode with the two extremes
// (e0 ≤ e1), each from the block's range and refined by least squares over the texels'
// assignments, every rounding of the endpoints tried. Its error is weighted by how much a
// change of that channel turns the normal rebuilt with z = √(1 − x² − y²): 1 + c²/z². A
// BC5 block then takes, of the two best encodings of each channel, the pair whose decoded
// normals lie closest in angle to the true ones (the sum of the angles over the block).

#extension GL_EXT_control_flow_attributes : require

// Which encoder this module holds (build.rs compiles one module per value; a module with all
// three took lavapipe 360–420 ms to create, as the bake shader's paths did): ENCODE_BC5,
// ENCODE_BC4, or ENCODE_RAW (the uncompressed formats, which FORMAT below tells apart).
// variants: ENCODE BC5 BC4 RAW
#ifndef ENCODE
#error "ENCODE is set by build.rs"
#endif

#include "chain.glsl"
#include "round.glsl"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

// What the bytes hold: 0 BC5, 1 BC4, 2 RG8, 3 RGBA8, 4 RG16, 5 RGBA16F, 6 R32F, 7 RGB32F.
layout(constant_id = 1) const uint FORMAT = 0;
// 1: BC5/BC4 with signed endpoints (x = code / 127).
layout(constant_id = 2) const uint SNORM = 0;
// 0: the normal map; 1: the roughness.
layout(constant_id = 3) const uint CONTENT = 0;
// 1: a level's normal is that of its mean slope (--mip-normals slope); 0: its mean normal.
layout(constant_id = 4) const uint SLOPE = 0;

layout(set = 0, binding = 2, std430) writeonly buffer Out { uint w[]; } outw;

layout(push_constant, std430) uniform Push {
    uint map_w;       // level 0's size
    uint map_h;
    uint level;       // 0: the bake's normals (and roughness-in); else the sums
    uint src_off;     // the level's texel offset in the sums
    uint w;           // its size within this band
    uint h;
    uint row0;        // the map row of its first row here
    uint out_off;     // first word written
    float base_rough; // perceptual roughness of level 0 where no roughness map is given
} pc;

// The normal of texel (x, y) of the level.
vec3 normal_at(uint x, uint y) {
    uint i = y * pc.w + x;
    if (pc.level == 0u) {
        return vec3(level0.n[3u * i], level0.n[3u * i + 1u], level0.n[3u * i + 2u]);
    }
    Texel t = sums_texel(pc.src_off, i, 1.0);
    if (SLOPE != 0u) {
        float count = covered(x, pc.level, pc.map_w) * covered(pc.row0 + y, pc.level, pc.map_h);
        return normalize(vec3(t.slope / count, 1.0));
    }
    float len = length(t.s);
    return len > 0.0 ? t.s / len : vec3(0.0, 0.0, 1.0);
}

// The perceptual roughness of texel (x, y) of the level: α₀ from the base or the artist's map
// (its mean over the footprint), widened by the spread of the normals: r = |mean n|,
// κ = (3r − r³)/(1 − r²), α = √(α₀² + 2/κ), then √α clamped to [0, 1]. 1 − r² is D/N, the
// scatter (never a difference of nearly equal numbers).
float roughness_at(uint x, uint y) {
    uint i = y * pc.w + x;
    if (pc.level == 0u) {
        return clamp(HAS_ROUGH_IN != 0u ? rough_in.r[i] : pc.base_rough, 0.0, 1.0);
    }
    float count = covered(x, pc.level, pc.map_w) * covered(pc.row0 + y, pc.level, pc.map_h);
    Texel t = sums_texel(pc.src_off, i, count);
    float p0 = clamp(HAS_ROUGH_IN != 0u ? t.rough / count : pc.base_rough, 0.0, 1.0);
    float a0 = p0 * p0;
    float spread = clamp(t.d / count, 0.0, 1.0);  // 1 − r²
    float r = sqrt(1.0 - spread);
    float widen = r > 0.0 ? 2.0 * spread / (r * (3.0 - r * r)) : 1e30;  // 2/κ
    return clamp(sqrt(sqrt(a0 * a0 + widen)), 0.0, 1.0);
}

// ---- BC4 ----

const float LO = SNORM != 0u ? -127.0 : 0.0;
const float HI = SNORM != 0u ? 127.0 : 255.0;

// The decoded value of index `idx` for endpoint codes e0, e1 (as decoders compute it).
float palette(int e0, int e1, uint idx) {
    float a = float(e0), b = float(e1);
    if (idx == 0u) return a;
    if (idx == 1u) return b;
    float t = float(idx - 1u);
    if (e0 > e1) return ((7.0 - t) * a + t * b) / 7.0;
    if (idx <= 5u) return ((5.0 - t) * a + t * b) / 5.0;
    return idx == 6u ? LO : HI;
}

struct Bc4 {
    int e0;
    int e1;
    float err;
    uint lo;  // index bits 0–31
    uint hi;  // index bits 32–47
};

float v[16];
float wt[16];
bool valid[16];

// Encodes the channel in v[] with endpoints e0, e1: each texel takes its nearest value. The
// interpolated values are evenly spaced, so the nearest is a rounding, not a search.
Bc4 with_endpoints(int e0, int e1) {
    Bc4 b = Bc4(e0, e1, 0.0, 0u, 0u);
    float a0 = float(e0), a1 = float(e1);
    // Not unrolled: this body is inlined at every call (some twenty), and unrolled copies of
    // it were most of what the driver had to translate when creating the pipeline.
    [[dont_unroll]] for (uint t = 0u; t < 16u; t++) {
        uint idx;
        float value;
        if (e0 > e1) {
            // 8 values from e1 (q = 0) to e0 (q = 7).
            float q = clamp(round_half_away((v[t] - a1) * (7.0 / (a0 - a1))), 0.0, 7.0);
            idx = q == 7.0 ? 0u : q == 0.0 ? 1u : 8u - uint(q);
            value = palette(e0, e1, idx);
        } else {
            // 6 values from e0 (q = 0) to e1 (q = 5), and the two extremes.
            float q = e1 > e0 ? clamp(round_half_away((v[t] - a0) * (5.0 / (a1 - a0))), 0.0, 5.0) : 0.0;
            idx = q == 0.0 ? 0u : q == 5.0 ? 1u : uint(q) + 1u;
            value = palette(e0, e1, idx);
            if (abs(v[t] - LO) < abs(v[t] - value)) {
                idx = 6u;
                value = LO;
            }
            if (abs(v[t] - HI) < abs(v[t] - value)) {
                idx = 7u;
                value = HI;
            }
        }
        if (valid[t]) {
            b.err += wt[t] * (v[t] - value) * (v[t] - value);
        }
        uint p = 3u * t;
        if (p < 32u) b.lo |= idx << p;
        if (p + 3u > 32u) b.hi |= p < 32u ? idx >> (32u - p) : idx << (p - 32u);
    }
    return b;
}

// The position of index `idx` along e1 → e0 (8-value mode, 0…7) or e0 → e1 (6-value mode,
// 0…5); −1 for the 6-value mode's extremes.
float position(bool eight, uint idx) {
    if (eight) return idx == 0u ? 7.0 : idx == 1u ? 0.0 : 8.0 - float(idx);
    return idx == 0u ? 0.0 : idx == 1u ? 5.0 : idx <= 5u ? float(idx) - 1.0 : -1.0;
}

// Least squares for the endpoints (lo, hi) of b's mode given its assignments, then every
// rounding of them; the best of those and b.
Bc4 refine(Bc4 b) {
    bool eight = b.e0 > b.e1;
    float steps = eight ? 7.0 : 5.0;
    float aa = 0.0, ab = 0.0, bb = 0.0, av = 0.0, bv = 0.0;
    for (uint t = 0u; t < 16u; t++) {
        if (!valid[t]) continue;
        uint p = 3u * t;
        uint idx = p < 30u ? (b.lo >> p) & 7u : p == 30u ? ((b.lo >> 30u) | (b.hi << 2u)) & 7u : (b.hi >> (p - 32u)) & 7u;
        float q = position(eight, idx);
        if (q < 0.0) continue;
        float wb = q / steps, wa = 1.0 - wb;
        aa += wt[t] * wa * wa;
        ab += wt[t] * wa * wb;
        bb += wt[t] * wb * wb;
        av += wt[t] * wa * v[t];
        bv += wt[t] * wb * v[t];
    }
    float det = aa * bb - ab * ab;
    if (abs(det) < 1e-12 * max(aa * bb, 1e-30)) return b;
    float lo = clamp((av * bb - bv * ab) / det, LO, HI);
    float hi = clamp((bv * aa - av * ab) / det, LO, HI);
    Bc4 best = b;
    [[dont_unroll]] for (uint r = 0u; r < 4u; r++) {
        int l = int((r & 1u) != 0u ? ceil(lo) : floor(lo));
        int h = int((r & 2u) != 0u ? ceil(hi) : floor(hi));
        // 8-value mode wants e0 > e1 (e0 = hi), 6-value mode e0 ≤ e1 (e0 = lo).
        if (eight && h <= l) continue;
        if (!eight && l > h) continue;
        Bc4 c = eight ? with_endpoints(h, l) : with_endpoints(l, h);
        if (c.err < best.err) best = c;
    }
    return best;
}

// The best of b and its endpoints moved by one code each way (the mode kept).
Bc4 nudge(Bc4 b) {
    Bc4 best = b;
    [[dont_unroll]] for (int d0 = -1; d0 <= 1; d0++) {
        [[dont_unroll]] for (int d1 = -1; d1 <= 1; d1++) {
            int e0 = clamp(b.e0 + d0, int(LO), int(HI)), e1 = clamp(b.e1 + d1, int(LO), int(HI));
            if ((d0 == 0 && d1 == 0) || (e0 > e1) != (b.e0 > b.e1)) continue;
            Bc4 c = with_endpoints(e0, e1);
            if (c.err < best.err) best = c;
        }
    }
    return best;
}

// The two best encodings of the channel in v[]: [0] the best.
void encode_bc4(out Bc4 first, out Bc4 second) {
    float mn = 1e30, mx = -1e30, imn = 1e30, imx = -1e30;
    for (uint t = 0u; t < 16u; t++) {
        if (!valid[t]) continue;
        mn = min(mn, v[t]);
        mx = max(mx, v[t]);
        // The 6-value mode's own range leaves out what its extremes serve.
        if (v[t] > LO + 2.0 && v[t] < HI - 2.0) {
            imn = min(imn, v[t]);
            imx = max(imx, v[t]);
        }
    }
    // The codes around the block's range, so that a flat block between two codes (x = 0 in
    // UNORM is code 127.5) still gets the 8-value mode's steps between them.
    int h = int(ceil(mx)), l = int(floor(mn));
    Bc4 c[3];
    c[0] = h > l ? with_endpoints(h, l) : with_endpoints(l, l);
    c[1] = h > l ? nudge(refine(c[0])) : c[0];
    // The 6-value mode only where a value lies at an extreme, which it then holds exactly.
    bool extremes = mn <= LO + 2.0 || mx >= HI - 2.0;
    c[2] = extremes && imn <= imx ? refine(with_endpoints(int(floor(imn)), int(ceil(imx)))) : c[1];
    // The best two, the better first.
    uint a = 0u;
    for (uint i = 1u; i < 3u; i++) {
        if (c[i].err < c[a].err) a = i;
    }
    uint b = a == 0u ? 1u : 0u;
    for (uint i = 0u; i < 3u; i++) {
        if (i != a && c[i].err < c[b].err) b = i;
    }
    first = c[a];
    second = c[b];
}

uint byte_of(int code) {
    return uint(code) & 0xffu;
}

// The two words of a BC4 block.
uvec2 bc4_words(Bc4 b) {
    return uvec2(byte_of(b.e0) | (byte_of(b.e1) << 8u) | ((b.lo & 0xffffu) << 16u), (b.lo >> 16u) | (b.hi << 16u));
}

// Decoded code of texel t.
float decoded(Bc4 b, uint t) {
    uint p = 3u * t;
    uint idx = p < 30u ? (b.lo >> p) & 7u : p == 30u ? ((b.lo >> 30u) | (b.hi << 2u)) & 7u : (b.hi >> (p - 32u)) & 7u;
    return palette(b.e0, b.e1, idx);
}

float to_unit(float code) {
    return SNORM != 0u ? code / 127.0 : code / 255.0 * 2.0 - 1.0;
}

float to_code(float x) {
    return clamp(SNORM != 0u ? x * 127.0 : (x + 1.0) * 127.5, LO, HI);
}

// The normal a renderer rebuilds from x, y.
vec3 rebuilt(float x, float y) {
    float zz = 1.0 - x * x - y * y;
    return zz > 0.0 ? vec3(x, y, sqrt(zz)) : normalize(vec3(x, y, 0.0) + vec3(0.0, 0.0, 1e-30));
}

void bc_block(uint bx, uint by) {
    vec3 n[16];
    float rough[16];
    for (uint t = 0u; t < 16u; t++) {
        uint x = 4u * bx + (t & 3u), y = 4u * by + (t >> 2u);
        valid[t] = x < pc.w && y < pc.h;
        // Texels past the edge repeat the last ones (and do not count).
        x = min(x, pc.w - 1u);
        y = min(y, pc.h - 1u);
        if (CONTENT == 0u) {
            n[t] = normal_at(x, y);
        } else {
            rough[t] = roughness_at(x, y);
        }
    }
    uint blocks_w = (pc.w + 3u) / 4u;
#if ENCODE == ENCODE_BC4
    {
        for (uint t = 0u; t < 16u; t++) {
            v[t] = CONTENT == 0u ? to_code(n[t].x) : clamp(SNORM != 0u ? rough[t] * 127.0 : rough[t] * 255.0, LO, HI);
            wt[t] = 1.0;
        }
        Bc4 a, b;
        encode_bc4(a, b);
        uvec2 words = bc4_words(a);
        uint o = pc.out_off + 2u * (by * blocks_w + bx);
        outw.w[o] = words.x;
        outw.w[o + 1u] = words.y;
        return;
    }
#else
    Bc4 xs[2], ys[2];
    [[dont_unroll]] for (uint c = 0u; c < 2u; c++) {
        for (uint t = 0u; t < 16u; t++) {
            float z2 = max(n[t].z * n[t].z, 1e-4);
            float own = c == 0u ? n[t].x : n[t].y;
            v[t] = to_code(own);
            wt[t] = 1.0 + own * own / z2;
        }
        // One call site: the encoder is inlined once, not once per channel.
        Bc4 first, second;
        encode_bc4(first, second);
        if (c == 0u) {
            xs[0] = first;
            xs[1] = second;
        } else {
            ys[0] = first;
            ys[1] = second;
        }
    }
    // The pair whose rebuilt normals are closest in angle.
    uint best = 0u;
    float best_angle = 1e30;
    for (uint pair = 0u; pair < 4u; pair++) {
        Bc4 bx4 = xs[pair & 1u], by4 = ys[pair >> 1u];
        float angle = 0.0;
        for (uint t = 0u; t < 16u; t++) {
            if (!valid[t]) continue;
            vec3 r = rebuilt(to_unit(decoded(bx4, t)), to_unit(decoded(by4, t)));
            angle += 2.0 * asin(min(0.5 * length(r - n[t]), 1.0));
        }
        if (angle < best_angle) {
            best_angle = angle;
            best = pair;
        }
    }
    uvec2 wx = bc4_words(xs[best & 1u]), wy = bc4_words(ys[best >> 1u]);
    uint o = pc.out_off + 4u * (by * blocks_w + bx);
    outw.w[o] = wx.x;
    outw.w[o + 1u] = wx.y;
    outw.w[o + 2u] = wy.x;
    outw.w[o + 3u] = wy.y;
#endif
}

// ---- Uncompressed ----

uint unorm8(float x) {
    return uint(round_half_away(clamp(x * 0.5 + 0.5, 0.0, 1.0) * 255.0));
}

uint unorm16(float x) {
    return uint(round_half_away(clamp(x * 0.5 + 0.5, 0.0, 1.0) * 65535.0));
}

// Word j of the level's texels, row-major and tightly packed.
void texel_word(uint j) {
    uint texels = pc.w * pc.h;
    if (FORMAT == 2u) {
        // RG8: two texels a word.
        if (2u * j >= texels) return;
        uint word = 0u;
        for (uint k = 0u; k < 2u; k++) {
            uint i = 2u * j + k;
            if (i < texels) {
                vec3 n = normal_at(i % pc.w, i / pc.w);
                word |= (unorm8(n.x) | (unorm8(n.y) << 8u)) << (16u * k);
            }
        }
        outw.w[pc.out_off + j] = word;
        return;
    }
    if (j >= texels) return;
    uint x = j % pc.w, y = j / pc.w;
    if (FORMAT == 6u) {
        outw.w[pc.out_off + j] = floatBitsToUint(roughness_at(x, y));
        return;
    }
    vec3 n = normal_at(x, y);
    if (FORMAT == 7u) {
        outw.w[pc.out_off + 3u * j] = floatBitsToUint(n.x);
        outw.w[pc.out_off + 3u * j + 1u] = floatBitsToUint(n.y);
        outw.w[pc.out_off + 3u * j + 2u] = floatBitsToUint(n.z);
        return;
    }
    if (FORMAT == 3u) {
        outw.w[pc.out_off + j] = unorm8(n.x) | (unorm8(n.y) << 8u) | (unorm8(n.z) << 16u) | (255u << 24u);
    } else if (FORMAT == 4u) {
        outw.w[pc.out_off + j] = unorm16(n.x) | (unorm16(n.y) << 16u);
    } else {
        outw.w[pc.out_off + 2u * j] = packHalf2x16(n.xy);
        outw.w[pc.out_off + 2u * j + 1u] = packHalf2x16(vec2(n.z, 1.0));
    }
}

void main() {
    // Dispatches wider than a grid row fold onto the y axis.
    uint g = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 64u;
#if ENCODE != ENCODE_RAW
    uint blocks_w = (pc.w + 3u) / 4u;
    uint blocks = blocks_w * ((pc.h + 3u) / 4u);
    if (g < blocks) {
        bc_block(g % blocks_w, g / blocks_w);
    }
#else
    texel_word(g);
#endif
}
