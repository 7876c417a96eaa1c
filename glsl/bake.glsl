// bumpbake's bake shader, shared by the bake_*.comp entry points.
//
// One invocation bakes one texel of a rectangle of the height field. The input buffer holds that
// rectangle plus a halo of HALO texels on every side, already resolved by the edge rules at true
// image edges and copied from neighbouring texels elsewhere, so the shader never asks where the
// rectangle lies in the image: a whole-image bake and one tile of a larger bake run the same code.
//
// Options are specialization constants, so each pipeline carries only the kernel and convention
// its bake uses; the compiler folds the branches on them away. Which results are written is chosen
// by the entry point (WRITE_NORMALS / WRITE_DERIVATIVES), so no buffer exists for an unused result.

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z = 1) in;

// Kernel ids match math::Kernel: 0 forward, 1 central, 2 prewitt, 3 sobel, 4 scharr.
layout(constant_id = 2) const uint KERNEL = 3;
// 1: +Y points down (DirectX); 0: +Y up (OpenGL).
layout(constant_id = 3) const uint GREEN_DOWN = 0;
// Texels the input rectangle extends past the output rectangle on each side.
layout(constant_id = 4) const uint HALO = 1;

layout(push_constant, std430) uniform Push {
    uint width;      // output rectangle width in texels
    uint height;     // output rectangle height in texels
    uint in_stride;  // row stride of the input, width + 2 * HALO
    float scale_x;   // B_u = scale_x * gx
    float scale_y;   // B_v = scale_y * gy
} pc;

layout(set = 0, binding = 0, std430) readonly buffer Heights { float h[]; } heights;
#if WRITE_NORMALS
// Packed x, y, z per texel (a float array: vec3 arrays would pad to 16 bytes).
layout(set = 0, binding = 1, std430) writeonly buffer Normals { float n[]; } normals;
#endif
#if WRITE_DERIVATIVES
// Packed B_u, B_v per texel.
layout(set = 0, binding = 2, std430) writeonly buffer Derivs { float d[]; } derivs;
#endif

// Height at (x + dx, y + dy) of the output rectangle; dy grows downward, as rows do.
float height_at(uint x, uint y, int dx, int dy) {
    uint ix = uint(int(x + HALO) + dx);
    uint iy = uint(int(y + HALO) + dy);
    return heights.h[iy * pc.in_stride + ix];
}

// (gx, gy) = (dh/dX, dh/dY) with Y up, in height units per texel (see math/kernels.rs).
vec2 gradient(uint x, uint y) {
    if (KERNEL == 0u) {
        float h0 = height_at(x, y, 0, 0);
        return vec2(height_at(x, y, 1, 0) - h0, height_at(x, y, 0, -1) - h0);
    }
    // Cross-axis smoothing weights (w, c, w); divisor 2 * (2w + c).
    float w = KERNEL == 1u ? 0.0 : KERNEL == 2u ? 1.0 : KERNEL == 3u ? 1.0 : 3.0;
    float c = KERNEL == 1u ? 1.0 : KERNEL == 2u ? 1.0 : KERNEL == 3u ? 2.0 : 10.0;
    float inv = 1.0 / (2.0 * (2.0 * w + c));
    float gx = c * (height_at(x, y, 1, 0) - height_at(x, y, -1, 0));
    float gy = c * (height_at(x, y, 0, -1) - height_at(x, y, 0, 1));
    if (KERNEL != 1u) {
        gx += w * ((height_at(x, y, 1, -1) - height_at(x, y, -1, -1))
                 + (height_at(x, y, 1, 1) - height_at(x, y, -1, 1)));
        gy += w * ((height_at(x, y, -1, -1) - height_at(x, y, -1, 1))
                 + (height_at(x, y, 1, -1) - height_at(x, y, 1, 1)));
    }
    return vec2(gx, gy) * inv;
}

void main() {
    uint x = gl_GlobalInvocationID.x;
    uint y = gl_GlobalInvocationID.y;
    if (x >= pc.width || y >= pc.height) {
        return;
    }
    vec2 g = gradient(x, y);
    vec2 b = vec2(pc.scale_x, pc.scale_y) * g;
    uint o = y * pc.width + x;
#if WRITE_NORMALS
    // normalize(-B_u, -B_v, 1), divided by its largest component first so steep slopes do not
    // overflow the squared length (math::flat_normal does the same).
    float m = max(max(abs(b.x), abs(b.y)), 1.0);
    vec3 v = vec3(-b / m, 1.0 / m);
    vec3 n = v / length(v);
    if (GREEN_DOWN != 0u) {
        n.y = -n.y;
    }
    normals.n[3u * o] = n.x;
    normals.n[3u * o + 1u] = n.y;
    normals.n[3u * o + 2u] = n.z;
#endif
#if WRITE_DERIVATIVES
    derivs.d[2u * o] = b.x;
    derivs.d[2u * o + 1u] = b.y;
#endif
}
