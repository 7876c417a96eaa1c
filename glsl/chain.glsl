// The mip chain's shared definitions (mip.comp, encode.comp): what a level's texel holds, and
// how many level-0 texels it covers.
//
// Level k is max(1, floor(W / 2^k)) × max(1, floor(H / 2^k)). Along each axis texel i of level
// k covers level-0 texels [i·2^k, (i+1)·2^k), and the last texel also the remainder up to the
// edge, so every level-0 texel counts exactly once at every level (math/mips.rs says the same).
// Level k is made from level k−1: texels 2i and 2i+1 (and 2i+2 for the last texel of an odd
// level), which is the same footprint.
//
// A texel of level k ≥ 1 holds two vec4s:
//   [0] = (Σ n, D): the sum of the unit normals over its footprint, and their scatter
//         D = Σ |n − mean|² (merged pairwise as Chan's parallel variance, so a flat region's D
//         is 0 and not the difference of two nearly equal numbers);
//   [1] = (Σ roughness-in, Σ n.x/n.z, Σ n.y/n.z, 0): the artist's roughness, and the slopes
//         whose mean is the gradient of the box-filtered height field.

layout(set = 0, binding = 0, std430) readonly buffer Level0 { float n[]; } level0;
layout(set = 0, binding = 1, std430) buffer Sums { vec4 v[]; } sums;
layout(set = 0, binding = 3, std430) readonly buffer RoughIn { float r[]; } rough_in;

layout(constant_id = 0) const uint HAS_ROUGH_IN = 0;

// Level-0 texels covered along an axis by texel `i` of level `k`, on a level-0 axis of `len`.
float covered(uint i, uint k, uint len) {
    uint size = max(1u, len >> k);
    return float(i + 1u < size ? (1u << k) : len - i * (1u << k));
}

struct Texel {
    vec3 s;       // Σ n
    float d;      // scatter
    float n;      // level-0 texels covered
    float rough;  // Σ roughness-in
    vec2 slope;   // Σ n.xy / n.z
};

// Level-0 texel `i` of the band (row-major, the map's width).
Texel level0_texel(uint i) {
    vec3 n = vec3(level0.n[3u * i], level0.n[3u * i + 1u], level0.n[3u * i + 2u]);
    float rough = HAS_ROUGH_IN != 0u ? rough_in.r[i] : 0.0;
    return Texel(n, 0.0, 1.0, rough, n.xy / max(n.z, 1e-30));
}

// Texel `i` of a level at texel offset `off` of the sums, covering `count` level-0 texels.
Texel sums_texel(uint off, uint i, float count) {
    vec4 a = sums.v[2u * (off + i)];
    vec4 b = sums.v[2u * (off + i) + 1u];
    return Texel(a.xyz, a.w, count, b.x, b.yz);
}

// a ∪ b, the scatter by Chan et al.'s pairwise update.
Texel merge(Texel a, Texel b) {
    vec3 delta = b.s / b.n - a.s / a.n;
    float d = a.d + b.d + dot(delta, delta) * (a.n * b.n / (a.n + b.n));
    return Texel(a.s + b.s, d, a.n + b.n, a.rough + b.rough, a.slope + b.slope);
}
