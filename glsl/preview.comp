#version 450
// Lit preview of a normal map (the lighting of shading.glsl), viewer along +Z, orthographic.
// VIEW 0 shows the map on a plane (one pixel per texel), VIEW 1 on a lat/long sphere seen from
// +Z. SPACE 0 reads tangent-space normals (on the sphere carried by its frame), SPACE 1
// object-space ones. Output: RGBA8, sRGB-encoded, packed in a uint (R in the low byte). The CPU
// reference is math::shading::render.

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(constant_id = 0) const uint VIEW = 0;
// 0 tangent space, 1 object space (shading.glsl).
layout(constant_id = 1) const uint SPACE = 0;

#define PASS_PUSH \
    uint out_w; \
    uint out_h; \
    uint map_w; \
    uint map_h; \
    float yaw;  /* sphere: longitude at the disc's centre, radians */

#include "shading.glsl"

layout(set = 0, binding = 0, std430) readonly buffer Normals { float n[]; } normals;
layout(set = 0, binding = 1, std430) writeonly buffer Pixels { uint px[]; } pixels;

const float PI = 3.14159265358979;

vec3 texel(uint c, uint r) {
    uint i = 3u * (r * pc.map_w + c);
    return vec3(normals.n[i], normals.n[i + 1u], normals.n[i + 2u]);
}

vec3 safe_normalize(vec3 v, vec3 fallback) {
    float len = length(v);
    return len > 0.0 ? v / len : fallback;
}

// Bilinear on the lat/long map: columns repeat, rows clamp.
vec3 sample_map(float c, float r) {
    float c0 = floor(c);
    float r0 = floor(r);
    float fx = c - c0;
    float fy = r - r0;
    float w = float(pc.map_w);
    float hm = float(pc.map_h) - 1.0;
    uint ca = uint(c0 - w * floor(c0 / w));
    uint cb = uint((c0 + 1.0) - w * floor((c0 + 1.0) / w));
    uint ra = uint(clamp(r0, 0.0, hm));
    uint rb = uint(clamp(r0 + 1.0, 0.0, hm));
    return bilinear(texel(ca, ra), texel(cb, ra), texel(ca, rb), texel(cb, rb), fx, fy);
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    uint j = gl_GlobalInvocationID.y;
    if (i >= pc.out_w || j >= pc.out_h) {
        return;
    }
    uint o = j * pc.out_w + i;
    if (VIEW == 0u) {
        pixels.px[o] = pack_rgba(shade(safe_normalize(texel(i, j), vec3(0.0, 0.0, 1.0))), 1.0);
        return;
    }
    float size = float(pc.out_w);
    float x = (float(i) + 0.5) / size * 2.0 - 1.0;
    float y = 1.0 - (float(j) + 0.5) / size * 2.0;
    float rr = x * x + y * y;
    if (rr >= 1.0) {
        pixels.px[o] = 0u;
        return;
    }
    float z = sqrt(1.0 - rr);
    float local_long = atan(x, z);
    float lat = asin(clamp(y, -1.0, 1.0));
    float lon = local_long + pc.yaw;
    float c = (lon + PI) / (2.0 * PI) * float(pc.map_w) - 0.5;
    float r = (0.5 * PI - lat) / PI * float(pc.map_h) - 0.5;
    vec3 m = safe_normalize(sample_map(c, r), vec3(0.0, 0.0, 1.0));
    float sl = sin(local_long), cl = cos(local_long), sp = sin(lat), cp = cos(lat);
    vec3 nrm = vec3(cp * sl, sp, cp * cl);
    vec3 world;
    if (SPACE == OBJECT_SPACE) {
        // Object space turned into the view's: rotate about +Y by -yaw.
        float s = sin(-pc.yaw), k = cos(-pc.yaw);
        world = vec3(k * m.x + s * m.z, m.y, -s * m.x + k * m.z);
    } else {
        vec3 t = vec3(cl, 0.0, -sl);
        vec3 b = vec3(-sp * sl, cp, -sp * cl);
        world = safe_normalize(t * m.x + b * m.y + nrm * m.z, nrm);
    }
    pixels.px[o] = pack_rgba(shade(world), 1.0);
}
