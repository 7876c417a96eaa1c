#version 450
// Ambient occlusion from the sweeps' horizons (ao_sweep.comp; math/ao.rs has the definition and
// the f64 march this is tested against). Step 0 stores each texel's slopes (the bake's normal,
// kernel.glsl's constants set from math/kernels.rs, so AO sees the surface the normal map
// shows) and clears the sum; each slice then adds its closed-form cosine-weighted visibility
// between its two horizons. The two lines that pass either side of the texel each name how far
// their horizon point lies; the texel looks that far along its own ray and keeps the steeper,
// which is the exact horizon wherever its own ray's steepest point is one of those two (a lower
// bound otherwise). The last slice writes the mean.

#include "kernel.glsl"
#include "unit.glsl"
#include "wrap.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(std430, binding = 0) readonly buffer Heights { float heights[]; };
layout(std430, binding = 1) readonly buffer Plus { uint plus_k[]; };
layout(std430, binding = 2) readonly buffer Minus { uint minus_k[]; };
layout(std430, binding = 3) buffer SlopeX { float slope_x[]; };
layout(std430, binding = 4) buffer SlopeY { float slope_y[]; };
layout(std430, binding = 5) buffer Sum { float sum[]; };
layout(std430, binding = 6) writeonly buffer Occlusion { float ao[]; };

const uint STEP_SLOPES = 0u;
const uint STEP_SLICE = 1u;

// What a dispatch does is specialized, not pushed: lavapipe runs every arm of a branch, even
// one no invocation takes, so a pushed step or edge rule costs every arm's reads.
layout(constant_id = 40) const uint STEP = STEP_SLOPES;
layout(constant_id = 41) const uint WRAP_U = WRAP_CLAMP;
layout(constant_id = 42) const uint WRAP_V = WRAP_CLAMP;
// The slice's major axis (math::ao::Slice): 1 where it is the rows.
layout(constant_id = 43) const uint ROWS_MAJOR = 0u;
// 0 where no sample lies within the radius.
layout(constant_id = 44) const uint HORIZONS = 1u;

layout(push_constant, std430) uniform Push {
    uint width;
    uint height;
    float scale_x;    // S_x, S_y: the bake's slopes, B = S g; z = S_x h
    float scale_y;
    float slope;      // the slice's minor texels per major texel
    int major0;       // the map's index of major index 0 (ao_sweep.comp)
    uint plus_major;  // 1 where the slice's +d points toward +major
    float step_len;   // units of length per step
    float cos_phi;    // the slice's azimuth
    float sin_phi;
    uint directions;  // slices
    uint last;        // 1 in the last slice's dispatch, which writes the mean
} pc;

const float PI = 3.14159265358979;

float height_at(uint x, uint y, int dx, int dy) {
    uint c = wrap_texel(float(x) + float(dx), float(pc.width), WRAP_U);
    uint r = wrap_texel(float(y) + float(dy), float(pc.height), WRAP_V);
    return heights[r * pc.width + c];
}

#include "gradient.glsl"

// z on the bilinear surface `k` steps from texel (x, y) along the major axis (signed), where the
// slice crosses that axis's grid line: a mix of two heights.
float along(uint x, uint y, int k) {
    const bool rows = ROWS_MAJOR == 1u;
    float major = float(rows ? y : x) + float(k);
    float minor = float(rows ? x : y) + pc.slope * float(k);
    float m0 = floor(minor);
    float lo = rows ? height_at(x, y, int(m0) - int(x), k) : height_at(x, y, k, int(m0) - int(y));
    float hi = rows ? height_at(x, y, int(m0) + 1 - int(x), k) : height_at(x, y, k, int(m0) + 1 - int(y));
    return pc.scale_x * mix(lo, hi, minor - m0);
}

// The tangent of the horizon's elevation from texel (x, y), height z0, toward `side` (±1 along
// the major axis): the steeper of the two lines' horizon points, each seen from the texel on
// its own ray (the same steps away, on the texel's own line).
float horizon(uint x, uint y, float z0, int side, uint k0, uint k1) {
    float best = (along(x, y, side * int(k0)) - z0) / float(k0);
    if (k1 != k0) {
        best = max(best, (along(x, y, side * int(k1)) - z0) / float(k1));
    }
    return best / pc.step_len;
}

void main() {
    uint x = gl_GlobalInvocationID.x;
    uint y = gl_GlobalInvocationID.y;
    if (x >= pc.width || y >= pc.height) {
        return;
    }
    uint i = y * pc.width + x;
    if (STEP == STEP_SLOPES) {
        vec2 g = gradient(x, y);
        slope_x[i] = -pc.scale_x * g.x;
        slope_y[i] = -pc.scale_y * g.y;
        sum[i] = 0.0;
        return;
    }
    vec3 n = unit(vec3(slope_x[i], slope_y[i], 1.0), vec3(0.0, 0.0, 1.0));
    // Tangents of the horizons' elevations; none within the radius is the hemisphere's edge.
    float t_major = -1.0e30;
    float t_back = -1.0e30;
    if (HORIZONS == 1u) {
        const bool rows = ROWS_MAJOR == 1u;
        uint major = rows ? y : x;
        uint minor = rows ? x : y;
        uint minor_n = rows ? pc.width : pc.height;
        float a = -pc.slope * float(int(major) + pc.major0);
        float f = a - floor(a);
        uint at = major * (minor_n + 1u) + minor;
        float z0 = pc.scale_x * heights[i];
        // Both lines' points, the nearer line's first (it decides a tie of the two).
        bool near = f <= 0.5;
        t_major = horizon(x, y, z0, 1, plus_k[near ? at : at + 1u], plus_k[near ? at + 1u : at]);
        t_back = horizon(x, y, z0, -1, minus_k[near ? at : at + 1u], minus_k[near ? at + 1u : at]);
    }
    float t_plus = pc.plus_major == 1u ? t_major : t_back;
    float t_minus = pc.plus_major == 1u ? t_back : t_major;
    // math::ao::slice_visibility without its angles: with γ the normal's angle in the slice
    // (tan γ = n_d / n_z), horizons clamped to the hemisphere about n, and
    // cos(2e ± γ) = cos 2e cos γ ∓ sin 2e sin γ from t = tan e, only e₋ − e₊ needs an atan.
    float n_d = n.x * pc.cos_phi + n.y * pc.sin_phi;
    float len = sqrt(n_d * n_d + n.z * n.z);
    float tan_g = n_d / n.z;
    t_plus = max(t_plus, -tan_g);
    t_minus = max(t_minus, tan_g);
    float sg = n_d / len;
    float cg = n.z / len;
    float q_plus = 2.0 / (1.0 + t_plus * t_plus);
    float q_minus = 2.0 / (1.0 + t_minus * t_minus);
    float c_plus = (q_plus - 1.0) * cg - q_plus * t_plus * sg;
    float c_minus = (q_minus - 1.0) * cg + q_minus * t_minus * sg;
    float spread = atan(t_minus - t_plus, 1.0 + t_minus * t_plus);
    float visible = 0.25 * len * (c_plus + c_minus + 2.0 * cg + 2.0 * spread * sg);
    float total = sum[i] + visible;
    if (pc.last == 1u) {
        ao[i] = clamp(total / float(pc.directions), 0.0, 1.0);
    } else {
        sum[i] = total;
    }
}
