// The previews' lighting, shared by preview.comp and mesh_view.comp: Lambert diffuse plus
// Blinn-Phong specular from a directional light, sRGB-encoded RGBA8 output, and bilinear
// blending. The CPU reference is math::shading.
//
// A shader defines PASS_PUSH, its own push constants, then includes this file, which declares
// the push-constant block `pc`: those, then the light (the same words for both previews).

#include "round.glsl"

layout(push_constant, std430) uniform Push {
    PASS_PUSH
    float l_x, l_y, l_z;     // unit direction toward the light
    float h_x, h_y, h_z;     // Blinn's half vector
    float lc_r, lc_g, lc_b;  // light colour, linear
    float al_r, al_g, al_b;  // albedo, linear
    float ambient;
    float specular;
    float shininess;
} pc;

// SPACE (a specialization constant of both previews): 0 tangent space, 1 object space, as in
// math::shading::Space.
const uint TANGENT_SPACE = 0u;
const uint OBJECT_SPACE = 1u;

float srgb(float v) {
    v = clamp(v, 0.0, 1.0);
    return v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1.0 / 2.4) - 0.055;
}

// The light reflected by a unit normal n of a surface of colour `albedo` (linear RGB).
vec3 shade_with(vec3 n, vec3 albedo) {
    vec3 l = vec3(pc.l_x, pc.l_y, pc.l_z);
    vec3 h = vec3(pc.h_x, pc.h_y, pc.h_z);
    vec3 light = vec3(pc.lc_r, pc.lc_g, pc.lc_b);
    float ndl = max(dot(n, l), 0.0);
    float spec = ndl > 0.0 ? pow(max(dot(n, h), 0.0), pc.shininess) : 0.0;
    return albedo * light * (pc.ambient + ndl) + light * (pc.specular * spec);
}

// The same for the settings' albedo.
vec3 shade(vec3 n) {
    return shade_with(n, vec3(pc.al_r, pc.al_g, pc.al_b));
}

// sRGB-encoded RGBA8 in a uint, R in the low byte.
uint pack_rgba(vec3 c, float alpha) {
    uvec4 q = uvec4(round_half_away(vec4(srgb(c.r), srgb(c.g), srgb(c.b), alpha) * 255.0));
    return q.r | (q.g << 8) | (q.b << 16) | (q.a << 24);
}

// Bilinear blend of the four texels around a point, (fx, fy) its fraction past t00.
vec3 bilinear(vec3 t00, vec3 t10, vec3 t01, vec3 t11, float fx, float fy) {
    return (1.0 - fx) * (1.0 - fy) * t00 + fx * (1.0 - fy) * t10 + (1.0 - fx) * fy * t01 + fx * fy * t11;
}
