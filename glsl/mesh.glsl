// Shared by the mesh passes: the UV-space fill rule (the same as math::mesh::covers) and the
// octahedral packing of unit normals into one uint (two 16-bit snorms).

#include "unit.glsl"
#include "wrap.glsl"

const uint EMPTY = 0x80008000u;  // never produced by packSnorm2x16, which stops at -32767
const uint NO_TRIANGLE = 0xFFFFFFFFu;

// Whether a comes before b in the fixed order of edge end points: smaller y, then smaller x.
bool before(vec2 a, vec2 b) {
    return a.y < b.y || (a.y == b.y && a.x < b.x);
}

// The edge function of (a, b) at p with the end points in the fixed order, so two triangles
// sharing the edge compute the same number; s is +1 where the order was kept, d the fixed
// direction.
float edge_fn(vec2 a, vec2 b, vec2 p, out float s, out vec2 d) {
    s = 1.0;
    if (!before(a, b)) {
        vec2 t = a;
        a = b;
        b = t;
        s = -1.0;
    }
    d = b - a;
    precise float e = (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
    return e;
}

// Whether p is on the inner side of edge (a, b) of a triangle of orientation sigma, or on the
// edge and the triangle wins it by the top-left rule.
bool inside_edge(vec2 a, vec2 b, vec2 p, float sigma) {
    float s;
    vec2 d;
    float e = edge_fn(a, b, p, s, d);
    float side = sigma * s;
    if (e == 0.0) {
        return d.y == 0.0 ? side > 0.0 : side < 0.0;
    }
    return side * e > 0.0;
}

// Whether texel-space point p is in triangle (v0, v1, v2) under the top-left rule. (No loop:
// lavapipe caps the loop iterations of one invocation at 65535, so the rasterizers keep their
// loops short: see `spans` in bake/mesh.rs.)
bool covers(vec2 v0, vec2 v1, vec2 v2, vec2 p) {
    float s0;
    vec2 d0;
    float area = edge_fn(v0, v1, v2, s0, d0);
    if (area == 0.0 || isinf(area) || isnan(area)) {
        return false;
    }
    float sigma = sign(area * s0);
    return inside_edge(v1, v2, p, sigma) && inside_edge(v2, v0, p, sigma) && inside_edge(v0, v1, p, sigma);
}

uint oct_pack(vec3 n) {
    n /= abs(n.x) + abs(n.y) + abs(n.z);
    vec2 e = n.xy;
    if (n.z < 0.0) {
        e = (1.0 - abs(n.yx)) * vec2(n.x >= 0.0 ? 1.0 : -1.0, n.y >= 0.0 ? 1.0 : -1.0);
    }
    return packSnorm2x16(e);
}

vec3 oct_unpack(uint u) {
    vec2 e = unpackSnorm2x16(u);
    vec3 n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    float t = max(-n.z, 0.0);
    n.x += n.x >= 0.0 ? -t : t;
    n.y += n.y >= 0.0 ? -t : t;
    return normalize(n);
}

// Texel index i along an axis of n texels, wrapped (repeat) or -1 off the map.
int wrap_index(int i, int n, uint repeat_axis) {
    if (repeat_axis != 0u) {
        return wrap_repeat(i, n);
    }
    return (i >= 0 && i < n) ? i : -1;
}

// The barycentrics of p in triangle (v0, v1, v2), clamped to the triangle and normalized
// (math::mesh::uv_raster::barycentric).
vec3 lambdas(vec2 v0, vec2 v1, vec2 v2, vec2 p) {
    float area = (v1.x - v0.x) * (v2.y - v0.y) - (v1.y - v0.y) * (v2.x - v0.x);
    vec3 l;
    l.x = ((v2.x - v1.x) * (p.y - v1.y) - (v2.y - v1.y) * (p.x - v1.x)) / area;
    l.y = ((v0.x - v2.x) * (p.y - v2.y) - (v0.y - v2.y) * (p.x - v2.x)) / area;
    l.z = ((v1.x - v0.x) * (p.y - v0.y) - (v1.y - v0.y) * (p.x - v0.x)) / area;
    l = clamp(l, 0.0, 1.0);
    return l / (l.x + l.y + l.z);
}
