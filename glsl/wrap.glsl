// The edge rules (vocab::Wrap, math::wrap): which texel an index outside 0..n of an axis reads.
// Shared by the bake, layer and mesh shaders. Float versions take integer-valued floats: on
// lavapipe integer division made a layer pass some 40 % slower.
#ifndef WRAP_GLSL
#define WRAP_GLSL

// The shader value of each rule (bake/pipelines.rs `wrap_id`).
const uint WRAP_CLAMP = 0u;
const uint WRAP_REPEAT = 1u;
const uint WRAP_MIRROR = 2u;

// i mod n in [0, n). GLSL's division may be off by an ulp or two, so a quotient just below an
// integer is corrected by one period.
float wrap_repeat(float i, float n) {
    float k = i - n * floor(i / n);
    return k >= n ? k - n : (k < 0.0 ? k + n : k);
}

int wrap_repeat(int i, int n) {
    return ((i % n) + n) % n;
}

int wrap_clamp(int i, int n) {
    return clamp(i, 0, n - 1);
}

// The in-range index that index i of an axis of n texels reads under `rule` (Wrap::resolve).
uint wrap_texel(float i, float n, uint rule) {
    if (rule == WRAP_REPEAT) {
        return uint(wrap_repeat(i, n));
    }
    if (rule == WRAP_MIRROR && n > 1.0) {
        // Reflection about the edge texels has period 2(n - 1).
        float period = 2.0 * (n - 1.0);
        float k = wrap_repeat(i, period);
        return uint(k < n ? k : period - k);
    }
    return uint(clamp(i, 0.0, n - 1.0));
}

#endif
