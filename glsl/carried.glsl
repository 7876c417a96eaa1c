// What the transfer reads off the high mesh at a hit besides its normal (included by
// transfer.comp after its bindings): the high mesh's textures, sampled as a GPU samples a
// texture (bilinear in linear light, sRGB codes decoded before filtering (srgb_table), trilinear between
// the mips of a level of detail), from one buffer read by device address.
//
// A slot record (Slots, three uvec4): (address lo, hi, width, height), (levels, flags,
// channel, ·) with flags bit 0 a texture, bit 1 sRGB, bits 2–3 wrap u, 4–5 wrap v (0 repeat,
// 1 clamp, 2 mirror) and channel 4 for all four, then the factor's four floats' bits. The
// texels are RGBA8, level 0 then each mip, row-major, R in the low byte.

#extension GL_EXT_buffer_reference : require
#extension GL_EXT_buffer_reference_uvec2 : require

layout(buffer_reference, std430, buffer_reference_align = 4) readonly buffer Texels { uint t[]; };

// Index i on an axis of n texels, by a sampler's wrap mode m (glTF's: repeat, clamp to edge,
// or mirrored repeat, whose period is 2n with the edge texel doubled, unlike the bake's mirror).
int sampler_wrap(int i, int n, uint m) {
    if (m == 1u) {
        return wrap_clamp(i, n);
    }
    if (m == 2u) {
        int p = wrap_repeat(i, 2 * n);
        return p < n ? p : 2 * n - 1 - p;
    }
    return wrap_repeat(i, n);
}

// Texel v (RGBA8), its colour channels decoded from sRGB where srgb.
vec4 texel(uint v, bool srgb) {
    vec4 c = unpackUnorm4x8(v);
    if (srgb) {
        c.rgb = vec3(srgb_table.v[v & 0xFFu], srgb_table.v[(v >> 8u) & 0xFFu], srgb_table.v[(v >> 16u) & 0xFFu]);
    }
    return c;
}

// Bilinear at level k of the texture of record (a, b), at uv (v up).
vec4 bilinear(uvec4 a, uvec4 b, uint k, vec2 uv) {
    uint base = 0u;
    for (uint j = 0u; j < k; j++) {
        base += max(a.z >> j, 1u) * max(a.w >> j, 1u);
    }
    int w = int(max(a.z >> k, 1u)), h = int(max(a.w >> k, 1u));
    vec2 xy = vec2(uv.x * float(w), (1.0 - uv.y) * float(h)) - 0.5;
    vec2 f = fract(xy);
    ivec2 i0 = ivec2(floor(xy));
    uint wu = (b.y >> 2u) & 3u, wv = (b.y >> 4u) & 3u;
    int x0 = sampler_wrap(i0.x, w, wu), x1 = sampler_wrap(i0.x + 1, w, wu);
    int y0 = sampler_wrap(i0.y, h, wv), y1 = sampler_wrap(i0.y + 1, h, wv);
    Texels t = Texels(a.xy);
    bool srgb = (b.y & 2u) != 0u;
    vec4 c00 = texel(t.t[base + uint(y0 * w + x0)], srgb);
    vec4 c10 = texel(t.t[base + uint(y0 * w + x1)], srgb);
    vec4 c01 = texel(t.t[base + uint(y1 * w + x0)], srgb);
    vec4 c11 = texel(t.t[base + uint(y1 * w + x1)], srgb);
    return mix(mix(c00, c10, f.x), mix(c01, c11, f.x), f.y);
}

// Slot record r at uv, the level of detail log2(texels of level 0 a sample) being
// lod0 + log2(√(width·height)): the texture times the factor (or the factor alone), one channel
// as gray where the record picks one.
vec4 sample_slot(uint r, vec2 uv, float lod0) {
    uvec4 a = slots.s[3u * r], b = slots.s[3u * r + 1u];
    vec4 v = uintBitsToFloat(slots.s[3u * r + 2u]);
    if ((b.y & 1u) != 0u) {
        float lod = clamp(lod0 + 0.5 * log2(float(a.z) * float(a.w)), 0.0, float(b.x - 1u));
        uint k = uint(floor(lod));
        float f = lod - float(k);
        vec4 c = bilinear(a, b, k, uv);
        if (f > 0.0 && k + 1u < b.x) {
            c = mix(c, bilinear(a, b, k + 1u, uv), f);
        }
        v *= c;
    }
    return b.z < 4u ? vec4(vec3(v[b.z]), 1.0) : v;
}
