// The one rounding rule of every code the shaders write (PNG codes, BC endpoints and indices,
// the uncompressed formats, preview pixels): to the nearest integer, halves away from zero, as
// Rust's f32::round and io::png_code. `x - floor(x)` is exact, so no sum of x and 0.5 rounds
// first.
#ifndef ROUND_GLSL
#define ROUND_GLSL

float round_half_away(float x) {
    float a = abs(x);
    float f = floor(a);
    float r = (a - f >= 0.5) ? f + 1.0 : f;
    return x < 0.0 ? -r : r;
}

vec4 round_half_away(vec4 x) {
    return vec4(round_half_away(x.x), round_half_away(x.y), round_half_away(x.z), round_half_away(x.w));
}

#endif
