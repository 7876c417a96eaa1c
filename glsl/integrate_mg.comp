#version 450
// Height from normals: one step of the multigrid V-cycle that preconditions the conjugate
// gradients (bake/integrate/run.rs). Each level is a weighted graph Laplacian on a grid,
// (L u)_i = Σ_j w_ij (u_i − u_j) over the four neighbours, with the weight of the edge to the
// right in `wr` and to the row below in `wd` (0 where there is no edge; indices wrap, so a
// repeating axis's edge across the seam is an ordinary one). Coarser levels aggregate 2×2
// cells, their weights the Galerkin sums (bake/integrate/levels.rs).

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

// 0 JACOBI0: t = ω b / diag (one sweep from zero). 1 JACOBI: t = x + ω (b − L x) / diag.
// 2 RESIDUAL: t = b − L x. 3 RESTRICT (over the coarse level): b = Σ of the fine residual
// `other` over the cell's children. 4 PROLONG (over the fine level): x += factor · other[parent].
layout(constant_id = 0) const uint MODE = 0u;
// The finest level of a map without a mask: every edge weighs 1, and only a clamped or mirrored
// border has none (levels.rs `finest`), so the sweeps need not read `wr` and `wd` (on lavapipe
// those four loads were some 40 % of a sweep).
layout(constant_id = 1) const uint UNIT = 0u;

layout(std430, binding = 0) buffer X { float x[]; };
layout(std430, binding = 1) buffer B { float b[]; };
layout(std430, binding = 2) buffer T { float t[]; };
layout(std430, binding = 3) readonly buffer WR { float wr[]; };
layout(std430, binding = 4) readonly buffer WD { float wd[]; };
layout(std430, binding = 5) buffer Other { float other[]; };

layout(push_constant, std430) uniform Push {
    uint width;
    uint height;
    uint other_width;   // RESTRICT: the fine level's size; PROLONG: the coarse level's
    uint other_height;
    float factor;       // ω for the sweeps, the correction's factor for PROLONG
    uint seams;         // UNIT: bit 0, the columns wrap (an edge across the seam); bit 1, the rows
} pc;

void main() {
    uint c = gl_GlobalInvocationID.x, r = gl_GlobalInvocationID.y;
    uint w = pc.width, h = pc.height;
    if (c >= w || r >= h) {
        return;
    }
    uint i = r * w + c;
    if (MODE == 3u) {
        float sum = 0.0;
        for (uint dy = 0u; dy < 2u; ++dy) {
            for (uint dx = 0u; dx < 2u; ++dx) {
                uint fc = 2u * c + dx, fr = 2u * r + dy;
                if (fc < pc.other_width && fr < pc.other_height) {
                    sum += other[fr * pc.other_width + fc];
                }
            }
        }
        b[i] = sum;
        return;
    }
    if (MODE == 4u) {
        x[i] += pc.factor * other[(r / 2u) * pc.other_width + c / 2u];
        return;
    }
    // Neighbours with wrapped indices (no integer division: it is slow on lavapipe).
    uint left = r * w + (c == 0u ? w - 1u : c - 1u), right = r * w + (c + 1u == w ? 0u : c + 1u);
    uint up = (r == 0u ? h - 1u : r - 1u) * w + c, down = (r + 1u == h ? 0u : r + 1u) * w + c;
    float w_right, w_left, w_down, w_up;
    if (UNIT != 0u) {
        bool across = (pc.seams & 1u) != 0u, down_across = (pc.seams & 2u) != 0u;
        w_right = c + 1u < w || across ? 1.0 : 0.0;
        w_left = c > 0u || across ? 1.0 : 0.0;
        w_down = r + 1u < h || down_across ? 1.0 : 0.0;
        w_up = r > 0u || down_across ? 1.0 : 0.0;
    } else {
        w_right = wr[i];
        w_left = wr[left];
        w_down = wd[i];
        w_up = wd[up];
    }
    float diag = w_right + w_left + w_down + w_up;
    if (MODE == 0u) {
        t[i] = diag > 0.0 ? pc.factor * b[i] / diag : 0.0;
        return;
    }
    float u = x[i];
    float lu = w_right * (u - x[right]) + w_left * (u - x[left]) + w_down * (u - x[down]) + w_up * (u - x[up]);
    if (MODE == 1u) {
        t[i] = diag > 0.0 ? u + pc.factor * (b[i] - lu) / diag : 0.0;
    } else {
        t[i] = b[i] - lu;
    }
}
