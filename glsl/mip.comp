#version 450
// One level of the mip chain from the one before it, over one band of rows (chain.glsl has the
// footprint rule and what a texel holds). Level 1 reads the bake's unit normals; every later
// level reads the sums of the level before.

#include "chain.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(push_constant, std430) uniform Push {
    uint map_w;     // level 0's size
    uint map_h;
    uint level;     // k ≥ 1, the level made
    uint src_off;   // the source level's texel offset in the sums (level k−1 ≥ 1)
    uint src_w;     // its size within this band
    uint src_h;
    uint src_row0;  // the map row of its first row here
    uint dst_off;
    uint dst_w;
    uint dst_h;
} pc;

Texel source(uint x, uint y) {
    if (pc.level == 1u) {
        return level0_texel(y * pc.src_w + x);
    }
    uint k = pc.level - 1u;
    float count = covered(x, k, pc.map_w) * covered(pc.src_row0 + y, k, pc.map_h);
    return sums_texel(pc.src_off, y * pc.src_w + x, count);
}

void main() {
    uvec2 p = gl_GlobalInvocationID.xy;
    if (p.x >= pc.dst_w || p.y >= pc.dst_h) {
        return;
    }
    // Children along each axis: 2i and 2i+1 where they exist, and 2i+2 for the last texel of
    // an odd level.
    uint x_end = min(2u * p.x + 2u, pc.src_w);
    if (p.x + 1u == pc.dst_w) {
        x_end = pc.src_w > 2u * p.x + 2u ? 2u * p.x + 3u : x_end;
    }
    uint y_end = min(2u * p.y + 2u, pc.src_h);
    if (p.y + 1u == pc.dst_h) {
        y_end = pc.src_h > 2u * p.y + 2u ? 2u * p.y + 3u : y_end;
    }
    Texel t;
    if (x_end == 2u * p.x + 2u && y_end == 2u * p.y + 2u) {
        // Four children (all but an odd level's last row and column): the scatter of the
        // union is theirs plus each one's count times its mean's squared distance from the
        // union's mean (deviations from the mean, so nothing cancels).
        Texel c0 = source(2u * p.x, 2u * p.y), c1 = source(2u * p.x + 1u, 2u * p.y);
        Texel c2 = source(2u * p.x, 2u * p.y + 1u), c3 = source(2u * p.x + 1u, 2u * p.y + 1u);
        vec3 s = c0.s + c1.s + c2.s + c3.s;
        float n = c0.n + c1.n + c2.n + c3.n;
        vec3 m = s / n;
        vec3 d0 = c0.s / c0.n - m, d1 = c1.s / c1.n - m, d2 = c2.s / c2.n - m, d3 = c3.s / c3.n - m;
        float d = c0.d + c1.d + c2.d + c3.d + c0.n * dot(d0, d0) + c1.n * dot(d1, d1) + c2.n * dot(d2, d2) + c3.n * dot(d3, d3);
        t = Texel(s, d, n, c0.rough + c1.rough + c2.rough + c3.rough, c0.slope + c1.slope + c2.slope + c3.slope);
    } else {
        t = source(2u * p.x, 2u * p.y);
        for (uint y = 2u * p.y; y < y_end; y++) {
            for (uint x = 2u * p.x; x < x_end; x++) {
                if (x != 2u * p.x || y != 2u * p.y) {
                    t = merge(t, source(x, y));
                }
            }
        }
    }
    uint i = pc.dst_off + p.y * pc.dst_w + p.x;
    sums.v[2u * i] = vec4(t.s, t.d);
    sums.v[2u * i + 1u] = vec4(t.rough, t.slope, 0.0);
}
