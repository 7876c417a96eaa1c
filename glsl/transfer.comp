#version 460
#extension GL_EXT_ray_query : require
// High poly to low poly, one invocation per texel of a band of rows: for each of SIDE×SIDE
// stratified sub-texel positions, the band's raster of the samples (mesh_raster.comp over the
// grid SIDE times finer, the mesh bake's fill rule: the lowest covering triangle) gives the low
// triangle, and its texel-space corners the barycentrics; the low surface point p, normal
// n̂ and the shading frame the engine decodes with follow; then a ray from the cage (p + F·r̂
// with r̂ the ray normal, or the cage mesh's matching point) towards p and on for B finds the
// first hit on the high mesh, whose interpolated vertex normal is written through the inverse
// of the shading frame (tangent space) or as it is (object space). Misses keep the low normal.
// The hits' colours, textures, curvature and IDs are read as they are made (CARRIED). The
// definitions are math::mesh::transfer and math::mesh::frames.

#include "mesh.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

// 0 tangent space, 1 object space.
layout(constant_id = 0) const uint SPACE = 0;
// Tangent space: 1 when +Y points down (DirectX).
layout(constant_id = 1) const uint GREEN_DOWN = 0;
// 1 when rays start on a cage mesh's matching point instead of p + F·n̂.
layout(constant_id = 2) const uint CAGE = 0;
// Sub-texel positions per side (SIDE² samples a texel).
layout(constant_id = 3) const uint SIDE = 1;
// The maps cast from the hit (bits): 1 ambient occlusion and bent normals, 2 thickness. Each
// texel casts pc.map_rays rays from its samples' hits, ray k from sample k mod SIDE², their
// directions a rotated Fibonacci lattice (stratified, the rotation a hash of the texel: the
// same bytes on every run) cosine-distributed about the high normal (AO) or its opposite
// (thickness). math::transfer holds the definitions.
layout(constant_id = 4) const uint MAPS = 0;
// 1 when AO's rays see every part (--ao-scope all) rather than the texel's own.
layout(constant_id = 5) const uint AO_ALL = 0;
// The shading frame a tangent map is written in: 0 orthonormal (Gram–Schmidt), 1 MikkTSpace's
// (T and N interpolated, unnormalized, B = w·cross(N, T) per pixel), 2 vertex bitangents
// (B = w·cross(n, t) per corner, interpolated).
layout(constant_id = 6) const uint FRAME = 1;
// 1 when rays point along the per-corner ray normals (averaged over shared positions) rather
// than the shading normal.
layout(constant_id = 7) const uint RAY_NORMALS = 0;
// 1 when the normals' and AO's rays skip hits whose high normal faces away from their origin
// (--backfaces ignore): the triangles are then not opaque, and each candidate is confirmed
// only where its interpolated normal faces the ray.
layout(constant_id = 8) const uint CULL = 0;
// What is read off the high mesh at the hits (glsl/carried.glsl): 1 when its vertex colours
// are, the count of texture slots sampled through its UVs (at most 4), 1 when its curvature and
// the IDs (material and part) are.
layout(constant_id = 9) const uint CARRY_COLOR = 0;
layout(constant_id = 10) const uint CARRY_SLOTS = 0;
layout(constant_id = 11) const uint CARRY_MISC = 0;
const uint CARRIED = CARRY_COLOR + CARRY_SLOTS + CARRY_MISC;

layout(push_constant, std430) uniform Push {
    uint width;
    uint height;
    uint row0;       // the band's first row
    uint rows;       // the band's rows
    float front;     // F: how far in front of p rays start (no cage)
    float back;      // B: how far past p they reach
    uint map_rays;   // MAPS: rays a texel
    float ao_distance;     // AO: a hit within this occludes
    float thickness_distance;  // thickness: rays reach this far
    float offset;    // how far off the hit the map rays start, along its normal
    uint all_lo;     // AO_ALL: the top level of every part, device address
    uint all_hi;
    float reach;     // an open high mesh's bounding-box diagonal (0 for a closed one): an
                     // inward ray that meets nothing within it has left the mesh
} pc;

// Per low corner: position (xyz, ·), normal (xyz, ·), tangent (xyz, w); three corners a triangle.
layout(set = 0, binding = 0, std430) readonly buffer Low { vec4 c[]; } low;
// Per low corner, the cage's position (CAGE 1; else unused).
layout(set = 0, binding = 1, std430) readonly buffer Cage { vec4 p[]; } cage;
// The high mesh's triangles (three vertex indices each) and its vertex normals (xyz each).
layout(set = 0, binding = 2, std430) readonly buffer HighIndices { uint i[]; } high_indices;
layout(set = 0, binding = 3, std430) readonly buffer HighNormals { float n[]; } high_normals;
// Per texel of the band: (normal, fraction of covered samples whose ray hit).
layout(set = 0, binding = 4, std430) writeonly buffer OutNormals { vec4 v[]; } out_normals;
// Per texel: (mean hit distance from p towards the cage, mean hit position).
layout(set = 0, binding = 5, std430) writeonly buffer OutHits { vec4 v[]; } out_hits;
// Per texel: the packed normal for the padding passes (EMPTY where no sample is covered), and
// (the first covering low triangle, NO_TRIANGLE for none; covered samples | hits << 16).
layout(set = 0, binding = 6, std430) writeonly buffer OutPacked { uint v[]; } out_packed;
layout(set = 0, binding = 7, std430) writeonly buffer OutIds { uvec2 v[]; } out_ids;
// Per low triangle, the device address of the top level its rays see: the whole high mesh, or
// under name matching its part's (whose instance's custom index is the part's first triangle).
layout(set = 0, binding = 8, std430) readonly buffer Sees { uvec2 v[]; } sees;
// MAPS: per texel two vec4: (bent-normal sum in the output's space, unoccluded AO rays), and
// (thickness sum, thickness rays that left the mesh, AO rays cast, thickness rays cast).
layout(set = 0, binding = 9, std430) writeonly buffer OutMaps { vec4 v[]; } out_maps;
// RAY_NORMALS: per low corner, the direction its rays take (xyz, ·).
layout(set = 0, binding = 10, std430) readonly buffer RayNormals { vec4 n[]; } ray_normals;
// Per sample of the band (rows × SIDE by width × SIDE), the lowest low triangle covering it.
layout(set = 0, binding = 11, std430) readonly buffer SampleIds { uint id[]; } sample_ids;
// Per low corner, its texel-space position (x = u·W, y = (1 − v)·H), two floats.
layout(set = 0, binding = 12, std430) readonly buffer Corners { float xy[]; } corners;

// CARRIED: per texel CARRIED uvec4s, each a mean over the hits: the colour (linear RGBA), each
// slot's value, then (curvature, the ID of the hit nearest the texel centre: material | part
// << 16, NO_TRIANGLE for none, ·, ·), floats as their bits.
layout(set = 0, binding = 13, std430) writeonly buffer OutCarried { uvec4 v[]; } out_carried;
// Per high vertex: its colour (linear RGBA, four unorm16), its UV (v up), its mean curvature.
layout(set = 0, binding = 14, std430) readonly buffer HighColors { uvec2 c[]; } high_colors;
layout(set = 0, binding = 15, std430) readonly buffer HighUvs { vec2 uv[]; } high_uvs;
layout(set = 0, binding = 16, std430) readonly buffer HighCurvature { float k[]; } high_curvature;
// Per high triangle (in the order the structures are built in): (material | part << 16, UV
// units per unit of length: √(UV area / area)).
layout(set = 0, binding = 17, std430) readonly buffer HighTriangles { uvec2 m[]; } high_triangles;
// Per material, CARRY_SLOTS slot records (glsl/carried.glsl).
layout(set = 0, binding = 18, std430) readonly buffer Slots { uvec4 s[]; } slots;
// The linear value of each 8-bit sRGB code (a table: a pow a channel a tap is the sampling's
// largest cost on a CPU device).
layout(set = 0, binding = 19, std430) readonly buffer SrgbTable { float v[256]; } srgb_table;

#include "carried.glsl"

// Units of length a texel of the map spans on low triangle t: √(area / texel-space area).
float units_per_texel(uint t) {
    uint f = 9u * t, k = 6u * t;
    vec3 e1 = low.c[f + 3u].xyz - low.c[f].xyz, e2 = low.c[f + 6u].xyz - low.c[f].xyz;
    vec2 a = vec2(corners.xy[k], corners.xy[k + 1u]);
    vec2 d1 = vec2(corners.xy[k + 2u], corners.xy[k + 3u]) - a, d2 = vec2(corners.xy[k + 4u], corners.xy[k + 5u]) - a;
    return sqrt(length(cross(e1, e2)) / max(abs(d1.x * d2.y - d1.y * d2.x), 1e-30));
}

// The ray flags of the normals' and AO's rays.
const uint FACING = CULL != 0u ? gl_RayFlagsNoOpaqueEXT : gl_RayFlagsOpaqueEXT;

// A unit vector's orthonormal complement (Duff et al. 2017).
void basis(vec3 n, out vec3 t, out vec3 b) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float c = n.x * n.y * a;
    t = vec3(1.0 + s * n.x * n.x * a, s * c, -s * n.x);
    b = vec3(c, s + n.y * n.y * a, -n.y);
}

// A texel's rotation of the lattice: two values in [0, 1) from its column and row.
vec2 rotation(uint c, uint r) {
    uint h = c * 0x8da6b343u ^ r * 0xd8163841u ^ 0x9e3779b9u;
    h ^= h >> 16; h *= 0x7feb352du; h ^= h >> 15; h *= 0x846ca68bu; h ^= h >> 16;
    uint g = h * 0x2c1b3c6du; g ^= g >> 12; g *= 0x297a2d39u; g ^= g >> 15;
    return vec2(float(h >> 8), float(g >> 8)) * (1.0 / 16777216.0);
}

// Ray k of n's direction in the unit hemisphere about +z, cosine-distributed.
vec3 lattice(uint k, uint n, vec2 rot) {
    float u1 = fract((float(k) + 0.5) / float(n) + rot.x);
    float u2 = fract(float(k) * 0.61803398875 + rot.y);
    float rr = sqrt(u1);
    float phi = 6.28318530718 * u2;
    return vec3(rr * cos(phi), rr * sin(phi), sqrt(max(0.0, 1.0 - u1)));
}

// The barycentrics of texel-space point p in low triangle t.
vec3 barycentric(uint t, vec2 p) {
    uint k = 6u * t;
    return lambdas(vec2(corners.xy[k], corners.xy[k + 1u]), vec2(corners.xy[k + 2u], corners.xy[k + 3u]), vec2(corners.xy[k + 4u], corners.xy[k + 5u]), p);
}

vec3 high_normal(uint t, vec2 b) {
    vec3 l = vec3(1.0 - b.x - b.y, b.x, b.y);
    vec3 n = vec3(0.0);
    for (uint k = 0u; k < 3u; k++) {
        uint v = high_indices.i[3u * t + k];
        n += l[k] * vec3(high_normals.n[3u * v], high_normals.n[3u * v + 1u], high_normals.n[3u * v + 2u]);
    }
    return n;
}

// Whether the high mesh at triangle t, barycentrics b faces a ray along dir.
bool faces(uint t, vec2 b, vec3 dir) {
    return dot(high_normal(t, b), dir) <= 0.0;
}

// Runs query Q of the normals' or AO's rays, along DIR, to its end (a query cannot be passed to
// a function). Under CULL a candidate counts only where the high normal faces the ray's origin.
#define TRACE(Q, DIR) \
    while (rayQueryProceedEXT(Q)) { \
        if (CULL != 0u && rayQueryGetIntersectionTypeEXT(Q, false) == gl_RayQueryCandidateIntersectionTriangleEXT \
            && faces(uint(rayQueryGetIntersectionInstanceCustomIndexEXT(Q, false) + rayQueryGetIntersectionPrimitiveIndexEXT(Q, false)), \
                     rayQueryGetIntersectionBarycentricsEXT(Q, false), DIR)) { \
            rayQueryConfirmIntersectionEXT(Q); \
        } \
    }

void main() {
    uint c = gl_GlobalInvocationID.x;
    uint r = gl_GlobalInvocationID.y;
    if (c >= pc.width || r >= pc.rows) {
        return;
    }
    uint i = r * pc.width + c;
    vec3 sum = vec3(0.0);
    vec3 first_n = vec3(0.0, 0.0, 1.0);
    vec4 hits = vec4(0.0);
    uint covered = 0u;
    uint hit = 0u;
    uint first_t = NO_TRIANGLE;
    vec3 bent = vec3(0.0);
    float open = 0.0, thick = 0.0, escaped = 0.0, ao_cast = 0.0, thick_cast = 0.0;
    vec2 rot = MAPS != 0u ? rotation(c, pc.row0 + r) : vec2(0.0);
    vec4 carried[5] = vec4[5](vec4(0.0), vec4(0.0), vec4(0.0), vec4(0.0), vec4(0.0));
    float curvature = 0.0, nearest = 1e30;
    uint id = NO_TRIANGLE;
    vec2 centre = vec2(float(c) + 0.5, float(pc.row0 + r) + 0.5);
    for (uint s = 0u; s < SIDE * SIDE; s++) {
        vec2 at = vec2(float(c) + (float(s % SIDE) + 0.5) / float(SIDE), float(pc.row0 + r) + (float(s / SIDE) + 0.5) / float(SIDE));
        uint t = sample_ids.id[(r * SIDE + s / SIDE) * pc.width * SIDE + c * SIDE + s % SIDE];
        if (t == NO_TRIANGLE) {
            continue;
        }
        vec3 l = barycentric(t, at);
        uint f = 9u * t;
        vec3 p = l.x * low.c[f].xyz + l.y * low.c[f + 3u].xyz + l.z * low.c[f + 6u].xyz;
        vec3 nrm = l.x * low.c[f + 1u].xyz + l.y * low.c[f + 4u].xyz + l.z * low.c[f + 7u].xyz;
        vec3 tan = l.x * low.c[f + 2u].xyz + l.y * low.c[f + 5u].xyz + l.z * low.c[f + 8u].xyz;
        float wsum = low.c[f + 2u].w + low.c[f + 5u].w + low.c[f + 8u].w;
        float nl = length(nrm);
        vec3 n_hat = nl > 0.0 ? nrm / nl : vec3(0.0, 0.0, 1.0);
        vec3 t_hat = tan - n_hat * dot(n_hat, tan);
        float tl = length(t_hat);
        t_hat = tl > 0.0 ? t_hat / tl : normalize(abs(n_hat.x) < 0.9 ? cross(n_hat, vec3(1.0, 0.0, 0.0)) : cross(n_hat, vec3(0.0, 1.0, 0.0)));
        vec3 b_hat = (wsum < 0.0 ? -1.0 : 1.0) * cross(n_hat, t_hat);
        // The rows the map's texel is made with: the orthonormal frame's transpose, or the
        // adjugate of [T B N] times the sign of its determinant (mikktspace.h's sampler), a
        // positive multiple of its inverse. A degenerate frame keeps the orthonormal one.
        vec3 row0 = t_hat, row1 = b_hat, row2 = n_hat;
        if (FRAME != 0u) {
            vec3 bt = FRAME == 1u
                ? (l.x * low.c[f + 2u].w + l.y * low.c[f + 5u].w + l.z * low.c[f + 8u].w) * cross(nrm, tan)
                : l.x * low.c[f + 2u].w * cross(low.c[f + 1u].xyz, low.c[f + 2u].xyz)
                    + l.y * low.c[f + 5u].w * cross(low.c[f + 4u].xyz, low.c[f + 5u].xyz)
                    + l.z * low.c[f + 8u].w * cross(low.c[f + 7u].xyz, low.c[f + 8u].xyz);
            vec3 r0 = cross(bt, nrm), r1 = cross(nrm, tan), r2 = cross(tan, bt);
            float det = dot(tan, r0);
            if (det != 0.0) {
                float s = det < 0.0 ? -1.0 : 1.0;
                row0 = s * r0;
                row1 = s * r1;
                row2 = s * r2;
            }
        }

        vec3 r_hat = n_hat;
        if (RAY_NORMALS != 0u) {
            vec3 rn = l.x * ray_normals.n[3u * t].xyz + l.y * ray_normals.n[3u * t + 1u].xyz + l.z * ray_normals.n[3u * t + 2u].xyz;
            float rl = length(rn);
            r_hat = rl > 0.0 ? rn / rl : n_hat;
        }
        vec3 origin = p + pc.front * r_hat;
        vec3 dir = -r_hat;
        float start = pc.front;  // distance from the origin to p
        if (CAGE != 0u) {
            vec3 o = l.x * cage.p[3u * t].xyz + l.y * cage.p[3u * t + 1u].xyz + l.z * cage.p[3u * t + 2u].xyz;
            vec3 d = p - o;
            float len = length(d);
            if (len > 0.0) {
                origin = o;
                dir = d / len;
                start = len;
            } else {
                origin = p;
                start = 0.0;
            }
        }
        rayQueryEXT h;
        rayQueryInitializeEXT(h, accelerationStructureEXT(sees.v[t]), FACING, 0xFF, origin, 0.0, dir, start + pc.back);
        TRACE(h, dir)
        vec3 n;  // this sample's normal in the output's space
        if (rayQueryGetIntersectionTypeEXT(h, true) == gl_RayQueryCommittedIntersectionTriangleEXT) {
            float d = rayQueryGetIntersectionTEXT(h, true);
            uint ht = uint(rayQueryGetIntersectionInstanceCustomIndexEXT(h, true) + rayQueryGetIntersectionPrimitiveIndexEXT(h, true));
            vec3 nh = unit(high_normal(ht, rayQueryGetIntersectionBarycentricsEXT(h, true)), n_hat);
            n = SPACE == 0u ? vec3(dot(nh, row0), dot(nh, row1), dot(nh, row2)) : nh;
            // The adjugate's rows scale by |det M|, which differs between samples: each
            // sample's texel is made unit before they are averaged.
            if (SPACE == 0u && FRAME != 0u) {
                n = unit(n, vec3(0.0, 0.0, 1.0));
            }
            hits += vec4(start - d, origin + d * dir);
            hit++;
            if (CARRIED != 0u) {
                vec2 hb = rayQueryGetIntersectionBarycentricsEXT(h, true);
                vec3 lh = vec3(1.0 - hb.x - hb.y, hb.x, hb.y);
                uvec3 vi = uvec3(high_indices.i[3u * ht], high_indices.i[3u * ht + 1u], high_indices.i[3u * ht + 2u]);
                uvec2 tri = high_triangles.m[ht];
                if (CARRY_COLOR != 0u) {
                    for (uint k = 0u; k < 3u; k++) {
                        uvec2 q = high_colors.c[vi[k]];
                        carried[0] += lh[k] * vec4(unpackUnorm2x16(q.x), unpackUnorm2x16(q.y));
                    }
                }
                if (CARRY_SLOTS != 0u) {
                    vec2 uv = lh.x * high_uvs.uv[vi.x] + lh.y * high_uvs.uv[vi.y] + lh.z * high_uvs.uv[vi.z];
                    // A sample spans 1/SIDE of a texel each way: that footprint in level 0's
                    // texels (less the texture's side, added per slot) is the level of detail.
                    float lod0 = log2(max(units_per_texel(t) / float(SIDE) * uintBitsToFloat(tri.y), 1e-30));
                    uint material = tri.x & 0xFFFFu;
                    for (uint j = 0u; j < CARRY_SLOTS; j++) {
                        carried[CARRY_COLOR + j] += sample_slot(material * CARRY_SLOTS + j, uv, lod0);
                    }
                }
                if (CARRY_MISC != 0u) {
                    curvature += dot(lh, vec3(high_curvature.k[vi.x], high_curvature.k[vi.y], high_curvature.k[vi.z]));
                    float dc = distance(at, centre);
                    if (dc < nearest) {
                        nearest = dc;
                        id = tri.x;
                    }
                }
            }
            if (MAPS != 0u) {
                vec3 x = origin + d * dir;
                vec3 bt, bb;
                basis(nh, bt, bb);
                for (uint k = s; k < pc.map_rays; k += SIDE * SIDE) {
                    vec3 l = lattice(k, pc.map_rays, rot);
                    vec3 w = l.x * bt + l.y * bb + l.z * nh;
                    if ((MAPS & 1u) != 0u) {
                        rayQueryEXT a;
                        uvec2 level = AO_ALL != 0u ? uvec2(pc.all_lo, pc.all_hi) : sees.v[t];
                        rayQueryInitializeEXT(a, accelerationStructureEXT(level), FACING | gl_RayFlagsTerminateOnFirstHitEXT, 0xFF, x + pc.offset * nh, 0.0, w, pc.ao_distance);
                        TRACE(a, w)
                        ao_cast += 1.0;
                        if (rayQueryGetIntersectionTypeEXT(a, true) != gl_RayQueryCommittedIntersectionTriangleEXT) {
                            open += 1.0;
                            bent += SPACE == 0u ? vec3(dot(w, row0), dot(w, row1) * (GREEN_DOWN != 0u ? -1.0 : 1.0), dot(w, row2)) : w;
                        }
                    }
                    if ((MAPS & 2u) != 0u) {
                        vec3 wi = -(l.x * bt + l.y * bb) - l.z * nh;
                        rayQueryEXT b;
                        rayQueryInitializeEXT(b, accelerationStructureEXT(sees.v[t]), gl_RayFlagsOpaqueEXT, 0xFF, x - pc.offset * nh, 0.0, wi, pc.thickness_distance);
                        while (rayQueryProceedEXT(b)) {
                        }
                        thick_cast += 1.0;
                        if (rayQueryGetIntersectionTypeEXT(b, true) == gl_RayQueryCommittedIntersectionTriangleEXT) {
                            // The ray starts the offset o inside, off x along −n̂, so it runs
                            // parallel to the line from x: where it leaves through a far side of
                            // normal m, the line from x leaves o·(n̂·−m)/(w·m) further on (exact
                            // for a plane; a grazing exit adds o).
                            float ts = rayQueryGetIntersectionTEXT(b, true);
                            uint ft = uint(rayQueryGetIntersectionInstanceCustomIndexEXT(b, true) + rayQueryGetIntersectionPrimitiveIndexEXT(b, true));
                            vec3 m = unit(high_normal(ft, rayQueryGetIntersectionBarycentricsEXT(b, true)), -nh);
                            float cm = dot(wi, m);
                            thick += min(ts + (cm > 1e-3 ? -pc.offset * dot(nh, m) / cm : pc.offset), pc.thickness_distance);
                        } else {
                            // Beyond D it counts D. On an open mesh (reach > 0) a ray that meets
                            // nothing up to its diagonal has left it: counted, for the warning. A
                            // closed one has no way out, and casts no probe.
                            thick += pc.thickness_distance;
                            if (pc.reach > 0.0) {
                                rayQueryEXT e;
                                rayQueryInitializeEXT(e, accelerationStructureEXT(sees.v[t]), gl_RayFlagsOpaqueEXT | gl_RayFlagsTerminateOnFirstHitEXT, 0xFF, x - pc.offset * nh, pc.thickness_distance, wi, pc.reach);
                                while (rayQueryProceedEXT(e)) {
                                }
                                if (rayQueryGetIntersectionTypeEXT(e, true) != gl_RayQueryCommittedIntersectionTriangleEXT) {
                                    escaped += 1.0;
                                }
                            }
                        }
                    }
                }
            }
        } else {
            n = SPACE == 0u ? vec3(0.0, 0.0, 1.0) : n_hat;
        }
        if (SPACE == 0u && GREEN_DOWN != 0u) {
            n.y = -n.y;
        }
        if (covered == 0u) {
            first_n = n;
            first_t = t;
        }
        sum += n;
        covered++;
    }
    if (covered == 0u) {
        out_normals.v[i] = vec4(0.0);
        out_hits.v[i] = vec4(0.0);
        out_packed.v[i] = EMPTY;
        out_ids.v[i] = uvec2(NO_TRIANGLE, 0u);
        if (MAPS != 0u) {
            out_maps.v[2u * i] = vec4(0.0);
            out_maps.v[2u * i + 1u] = vec4(0.0);
        }
        for (uint j = 0u; j < CARRIED; j++) {
            out_carried.v[CARRIED * i + j] = uvec4(0u, CARRY_MISC != 0u && j + 1u == CARRIED ? NO_TRIANGLE : 0u, 0u, 0u);
        }
        return;
    }
    if (CARRIED != 0u) {
        float inv = hit > 0u ? 1.0 / float(hit) : 0.0;
        for (uint j = 0u; j < CARRY_COLOR + CARRY_SLOTS; j++) {
            out_carried.v[CARRIED * i + j] = floatBitsToUint(carried[j] * inv);
        }
        if (CARRY_MISC != 0u) {
            out_carried.v[CARRIED * i + CARRIED - 1u] = uvec4(floatBitsToUint(curvature * inv), id, 0u, 0u);
        }
    }
    if (MAPS != 0u) {
        out_maps.v[2u * i] = vec4(bent, open);
        out_maps.v[2u * i + 1u] = vec4(thick, escaped, ao_cast, thick_cast);
    }
    vec3 n = unit(sum, first_n);
    out_normals.v[i] = vec4(n, float(hit) / float(covered));
    out_hits.v[i] = hit > 0u ? hits / float(hit) : vec4(0.0);
    out_packed.v[i] = oct_pack(n);
    out_ids.v[i] = uvec2(first_t, covered | (hit << 16));
}
