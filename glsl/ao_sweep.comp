#version 450
// The horizons of one AO slice by sweeps (Timonen and Westerholm 2010), whose cost does not
// grow with the radius. One invocation walks one line of the slice (math::ao::Slice: a texel
// along the major axis and `slope` along the other per step), sampling the bilinear surface
// where it crosses each major grid line, and finds at every sample the steepest rise over the
// `reach` samples behind it: the horizon toward the way it came from.
//
// Exact within the radius: the samples behind sample i are split by blocks of `reach` samples
// into the tail of the previous block and the head of the current one. The head's upper convex
// hull grows as a stack (a sample hides what it pops, for every later sample too). The tail's
// hull is built right to left at the block's start, each addition logged, and undone one
// addition per step as the window's left end moves on; the tangent from sample i to it is
// found by bisection. Each sample costs O(log reach), whatever the radius.
//
// Line j's sample at major index x lies at minor j + slope·X, X = x + major0 the map's index;
// it is stored at entry r = j − floor(−slope·X) of column (or row) x, at minor r − f with
// f = fract(−slope·X), the layout ao_gather.comp reads back.

#include "wrap.glsl"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(std430, binding = 0) readonly buffer Heights { float heights[]; };
// Per entry, how many steps away the horizon's point lies, toward +major and toward −major.
layout(std430, binding = 1) writeonly buffer Plus { uint plus_k[]; };
layout(std430, binding = 2) writeonly buffer Minus { uint minus_k[]; };
layout(std430, binding = 3) buffer Scratch { uvec2 scratch[]; };

// The slice's shape and the sweep's way are specialized, not pushed: lavapipe runs every arm
// of a branch, even one no invocation takes.
layout(constant_id = 0) const uint ROWS_MAJOR = 0u; // 1: the major axis is the rows
layout(constant_id = 1) const uint WRAP_U = WRAP_CLAMP;
layout(constant_id = 2) const uint WRAP_V = WRAP_CLAMP;
// 0: horizons toward +major (written to plus_k), 1: toward −major.
layout(constant_id = 3) const uint TOWARD = 0u;

layout(push_constant, std430) uniform Push {
    uint width;
    uint height;
    float slope;     // minor texels per major texel
    int major0;      // the map's index of major index 0 (a band's first row), where the lines lie
    float z_scale;   // units of length per unit of height
    uint reach;      // samples within the radius (≥ 1)
    int line0;       // the first line j of this dispatch
    uint lines;      // lines in this dispatch (their scratch is interleaved)
} pc;

const bool ROWS = ROWS_MAJOR == 1u;

float h_at(int major, int minor) {
    int c = ROWS ? minor : major;
    int r = ROWS ? major : minor;
    uint x = wrap_texel(float(c), float(pc.width), WRAP_U);
    uint y = wrap_texel(float(r), float(pc.height), WRAP_V);
    return heights[y * pc.width + x];
}

// This line's scratch, slot by slot, the dispatch's lines interleaved (neighbouring
// invocations touch neighbouring slots), each slot a sample's index and z: the current and the
// previous block's samples (2K slots), the head's stack (K + 1), the tail's hull (K) and its
// undo log (2K: the hull's size before and the slot written, then what that slot held). No
// integer division: on lavapipe it is scalar, lane by lane.
uint lane;
uint K;
uint HEAD;
uint HULL;
uint UNDO;

uvec2 get(uint slot) {
    return scratch[slot * pc.lines + lane];
}

void put(uint slot, uvec2 v) {
    scratch[slot * pc.lines + lane] = v;
}

// > 0 where B lies above the line through A and C (A, B, C in increasing index; x the index,
// y z's bits).
float above(uvec2 a, uvec2 b, uvec2 c) {
    float za = uintBitsToFloat(a.y);
    return (uintBitsToFloat(b.y) - za) * float(c.x - a.x) - (uintBitsToFloat(c.y) - za) * float(b.x - a.x);
}

// The line's state between samples.
int j;
int dir;
int first;
int major_n;
int minor_n;
int head_top;
int hull_top;

// Sample n of the line, m-th of its block (whose samples sit at slots `cur`), with the tail's
// hull in place where `tail`: finds its horizon, writes it, and pushes the sample.
void take(uint n, uint m, uint cur, bool tail) {
    int x = first + dir * int(n);
    float a = -pc.slope * float(x + pc.major0);
    float fl = floor(a);
    float f = a - fl;
    int r = j - int(fl);
    float z = pc.z_scale * mix(h_at(x, r - 1), h_at(x, r), 1.0 - f);
    uvec2 here = uvec2(n, floatBitsToUint(z));
    float best = -1.0e30;
    uint best_at = n;
    // The head: pop what this sample hides.
    while (head_top >= 1) {
        if (above(get(HEAD + uint(head_top - 1)), get(HEAD + uint(head_top)), here) > 0.0) {
            break;
        }
        --head_top;
    }
    if (head_top >= 0) {
        uvec2 t = get(HEAD + uint(head_top));
        best_at = t.x;
        best = (uintBitsToFloat(t.y) - z) / float(n - t.x);
    }
    // The tail: bisect its hull (left to right: entries hull_top down to 0) for the tangent.
    if (tail && hull_top >= 0) {
        int lo_i = 0;
        int hi_i = hull_top;
        while (lo_i < hi_i) {
            int mid = (lo_i + hi_i) >> 1;
            uint sv = HULL + uint(hull_top - mid);
            if (above(get(sv), get(sv - 1u), here) >= 0.0) {
                lo_i = mid + 1;
            } else {
                hi_i = mid;
            }
        }
        uvec2 t = get(HULL + uint(hull_top - lo_i));
        float e = (uintBitsToFloat(t.y) - z) / float(n - t.x);
        if (e > best) {
            best = e;
            best_at = t.x;
        }
    }
    ++head_top;
    put(HEAD + uint(head_top), here);
    put(cur + m, here);
    if (x >= 0 && x < major_n && r >= 0 && r <= minor_n) {
        // Where, not the angle: the gather looks there from the texel itself.
        uint at = uint(x) * uint(minor_n + 1) + uint(r);
        if (TOWARD == 0u) {
            plus_k[at] = n - best_at;
        } else {
            minus_k[at] = n - best_at;
        }
    }
}

void main() {
    lane = gl_GlobalInvocationID.x;
    if (lane >= pc.lines) {
        return;
    }
    K = pc.reach;
    HEAD = 2u * K;
    HULL = HEAD + K + 1u;
    UNDO = HULL + K;
    j = pc.line0 + int(lane);
    major_n = int(ROWS ? pc.height : pc.width);
    minor_n = int(ROWS ? pc.width : pc.height);
    // The major indices where this line has entries (r in 0..=minor_n), a texel to spare.
    int x_lo = 0;
    int x_hi = major_n - 1;
    if (pc.slope != 0.0) {
        float a = (-1.0 - float(j)) / pc.slope;
        float b = (float(minor_n) + 1.0 - float(j)) / pc.slope;
        // Clamped as floats: a slope near zero puts them far beyond an int's range.
        x_lo = int(clamp(floor(min(a, b)) - 1.0 - float(pc.major0), 0.0, float(major_n)));
        x_hi = int(clamp(ceil(max(a, b)) + 1.0 - float(pc.major0), -1.0, float(major_n - 1)));
    } else if (j < 0 || j > minor_n) {
        return;
    }
    if (x_lo > x_hi) {
        return;
    }
    // Horizons toward +major look at larger indices: the sweep runs from high to low, starting
    // K samples early so that the first entry sees its whole radius.
    dir = TOWARD == 0u ? -1 : 1;
    first = dir > 0 ? x_lo - int(K) : x_hi + int(K);
    uint count = uint(x_hi - x_lo + 1) + K;
    // Blocks of K samples, the first without a tail. The loops are the blocks' structure, not
    // branches on the sample's place in its block: every line starts together, so lavapipe
    // would otherwise run a block's set-up, masked, at every sample.
    head_top = -1;
    hull_top = -1;
    uint n = 0u;
    for (uint m = 0u; m < K && n < count; ++m, ++n) {
        take(n, m, 0u, false);
    }
    for (uint blk = 1u; n < count; ++blk) {
        uint cur = (blk & 1u) * K;
        uint prev = K - cur;
        head_top = -1;
        hull_top = -1;
        // The tail's hull: the previous block's samples added right to left.
        for (int q = int(K) - 1; q >= 0; --q) {
            uvec2 p = get(prev + uint(q));
            int before = hull_top;
            while (hull_top >= 1) {
                if (above(p, get(HULL + uint(hull_top)), get(HULL + uint(hull_top - 1))) > 0.0) {
                    break;
                }
                --hull_top;
            }
            ++hull_top;
            uint slot = UNDO + 2u * uint(q);
            put(slot, uvec2(uint(before + 1), uint(hull_top)));
            put(slot + 1u, get(HULL + uint(hull_top)));
            put(HULL + uint(hull_top), p);
        }
        for (uint m = 0u; m < K && n < count; ++m, ++n) {
            take(n, m, cur, true);
            // The window's left end moves past the tail's sample m: undo its addition (the
            // last one's undo is harmless: the next block builds its own hull).
            uint slot = UNDO + 2u * m;
            uvec2 undo = get(slot);
            put(HULL + undo.y, get(slot + 1u));
            hull_top = int(undo.x) - 1;
        }
    }
}
