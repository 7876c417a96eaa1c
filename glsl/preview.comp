#version 450
// Lit preview of a normal map: Lambert diffuse plus Blinn-Phong specular from a directional
// light, viewer along +Z, orthographic. VIEW 0 shows the map on a plane (one pixel per texel),
// VIEW 1 on a lat/long sphere seen from +Z. SPACE 0 reads tangent-space normals (on the sphere
// carried by its frame), SPACE 1 object-space ones. Output: RGBA8, sRGB-encoded, packed in a
// uint (R in the low byte). The CPU reference is math::shading::render.

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(constant_id = 0) const uint VIEW = 0;
layout(constant_id = 1) const uint SPACE = 0;

layout(push_constant, std430) uniform Push {
    uint out_w;
    uint out_h;
    uint map_w;
    uint map_h;
    float l_x, l_y, l_z;     // unit direction toward the light
    float h_x, h_y, h_z;     // Blinn's half vector
    float lc_r, lc_g, lc_b;  // light colour
    float al_r, al_g, al_b;  // albedo
    float ambient;
    float specular;
    float shininess;
    float yaw;               // sphere: longitude at the disc's centre, radians
} pc;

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
    return (1.0 - fx) * (1.0 - fy) * texel(ca, ra) + fx * (1.0 - fy) * texel(cb, ra)
         + (1.0 - fx) * fy * texel(ca, rb) + fx * fy * texel(cb, rb);
}

float srgb(float v) {
    v = clamp(v, 0.0, 1.0);
    return v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1.0 / 2.4) - 0.055;
}

vec3 shade(vec3 n) {
    vec3 l = vec3(pc.l_x, pc.l_y, pc.l_z);
    vec3 h = vec3(pc.h_x, pc.h_y, pc.h_z);
    vec3 light = vec3(pc.lc_r, pc.lc_g, pc.lc_b);
    float ndl = max(dot(n, l), 0.0);
    float spec = ndl > 0.0 ? pow(max(dot(n, h), 0.0), pc.shininess) : 0.0;
    return vec3(pc.al_r, pc.al_g, pc.al_b) * light * (pc.ambient + ndl) + light * (pc.specular * spec);
}

uint pack(vec3 c, float alpha) {
    uvec4 q = uvec4(round(vec4(srgb(c.r), srgb(c.g), srgb(c.b), alpha) * 255.0));
    return q.r | (q.g << 8) | (q.b << 16) | (q.a << 24);
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    uint j = gl_GlobalInvocationID.y;
    if (i >= pc.out_w || j >= pc.out_h) {
        return;
    }
    uint o = j * pc.out_w + i;
    if (VIEW == 0u) {
        pixels.px[o] = pack(shade(safe_normalize(texel(i, j), vec3(0.0, 0.0, 1.0))), 1.0);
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
    if (SPACE == 1u) {
        // Object space turned into the view's: rotate about +Y by -yaw.
        float s = sin(-pc.yaw), k = cos(-pc.yaw);
        world = vec3(k * m.x + s * m.z, m.y, -s * m.x + k * m.z);
    } else {
        vec3 t = vec3(cl, 0.0, -sl);
        vec3 b = vec3(-sp * sl, cp, -sp * cl);
        world = safe_normalize(t * m.x + b * m.y + nrm * m.z, nrm);
    }
    pixels.px[o] = pack(shade(world), 1.0);
}
