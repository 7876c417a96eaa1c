//! Polygon meshes: the frames a mesh carries, its rasterization in UV space, edge padding, and
//! the plain-f64 reference of a mesh bake that the GPU passes (`glsl/mesh_*.comp`) are tested
//! against.
//!
//! # The frame at a texel
//!
//! A triangle covering a texel gives, by barycentric interpolation at the texel's centre, the
//! mesh's normal N̂ (normalized) and tangent T, and its bitangent sign w. The tangent is made
//! orthogonal to N̂ (Gram–Schmidt: t̂ = normalize(T − N̂(N̂·T))) and the bitangent is
//! b̂ = w (N̂ × t̂), as glTF defines it and as Blender, Unity and Unreal reconstruct it.
//!
//! Blinn's P_s and P_t are the triangle's position derivatives along u and v. Their lengths
//! L_u = |∂P/∂u| and L_v = |∂P/∂v| are the triangle's, averaged at each vertex over the
//! triangles sharing it and interpolated like the normal ([`corner_factors`]); their directions
//! are the mesh's tangent frame. So the frame turns smoothly across triangle edges as the
//! shading normal does: P_s = L_u t̂, P_t = L_v b̂. (Where a mesh supplies no tangents, MikkTSpace makes them from
//! the same derivatives, averaged over the triangles sharing a vertex.) Then
//!
//! ```text
//! N' = N + B_u (N̂ × P_t) − B_v (N̂ × P_s),   N = P_s × P_t,
//! ```
//!
//! turned to face N̂ where N faces away (mirrored UVs, w = −1): the height displaces the surface
//! outward along the mesh normal either way.
//!
//! With P_s = L_u t̂ and P_t = L_v b̂ this is N' ∝ N̂ − (B_u/L_u) t̂ − (B_v/L_v) b̂: the
//! tangent-space normal (−B_u/L_u, −B_v/L_v, 1) carried by the frame (t̂, b̂, N̂). A unitless
//! strength S means, as on a flat map, that h = 1 is S texels tall: B_u = S·L_u·g_x and
//! B_v = S·L_v·g_y (g the gradient per texel), so the object-space map is exactly the
//! tangent-space bake carried by the mesh's frames. A height range H in world units is
//! physical: B_u = H·W·g_x and B_v = H·H_px·g_y per unit of u and v, so the slope grows where
//! the texture is dense on the surface, as the analytic sphere bake's does.
//!
//! # Rasterization
//!
//! Texel (c, r) is covered by a triangle when its centre (c + ½, r + ½) lies inside the
//! triangle in texel space, x = u·W, y = (1 − v)·H (rows down; v up as in OBJ, glTF's v is
//! flipped on reading). Edge functions are evaluated with each edge's end points in a fixed
//! order (the one with smaller y, then smaller x, first), so two triangles sharing an edge
//! compute the very same number with opposite signs. A centre exactly on an edge belongs to
//! one triangle by the top-left rule of Direct3D and Vulkan: to the triangle below a
//! horizontal edge and to the triangle right of any other edge. Shared edges therefore have
//! neither cracks nor double coverage, in float as in f64.
//!
//! Under a `repeat` wrap, triangles outside [0, 1] cover the texels their position wraps to;
//! under `clamp` and `mirror` the part of a triangle outside the map is not baked. Where UV
//! islands overlap, a texel takes the first triangle in the file's order that covers it.

use crate::math::mesh::uv_raster::{barycentric, dilate, rasterize, unwrapped_centre, Coverage};
use crate::vocab::Wrap;
use glam::{DVec2, DVec3};


/// A triangle mesh, as triangle corners (three per triangle, in the file's order), in object
/// space (node transforms applied).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Corner positions.
    pub positions: Vec<[f32; 3]>,
    /// Corner normals, unit length.
    pub normals: Vec<[f32; 3]>,
    /// Corner texture coordinates, v up (OBJ's convention; glTF's v is flipped on reading).
    pub uvs: Vec<[f32; 2]>,
    /// Corner tangents (x, y, z) with the bitangent sign w = ±1.
    pub tangents: Vec<[f32; 4]>,
    /// Per corner, the file's vertex it came from (corners sharing one are the same vertex);
    /// may be left empty, and corners with equal position and UV are the same vertex then.
    pub vertices: Vec<u32>,
}

impl Mesh {
    /// How many triangles.
    pub fn triangles(&self) -> usize {
        self.positions.len() / 3
    }

    /// Corner `k` (0..3) of triangle `t`'s position, as f64.
    pub fn position(&self, t: usize, k: usize) -> DVec3 {
        DVec3::from_array(self.positions[3 * t + k].map(f64::from))
    }

    /// Corner `k` of triangle `t`'s texture coordinate, as f64.
    pub fn uv(&self, t: usize, k: usize) -> DVec2 {
        DVec2::from_array(self.uvs[3 * t + k].map(f64::from))
    }
}

/// How heights become B_u and B_v on a mesh (see the module's documentation).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum MeshScale {
    /// Unitless: h = 1 is S texels tall on the surface; the object-space map is the
    /// tangent-space bake carried by the mesh's frames.
    Strength(f64),
    /// World units of height per unit of h.
    HeightRange(f64),
}

/// Texel-space corners x = u·W, y = (1 − v)·H, two f32 per corner: what the GPU rasterizes and
/// the reference reads, computed once so both see the same numbers.
pub fn texel_corners(mesh: &Mesh, w: u32, h: u32) -> Vec<[f32; 2]> {
    mesh.uvs.iter().map(|&[u, v]| [u * w as f32, (1.0 - v) * h as f32]).collect()
}

/// The triangle's position derivatives (∂P/∂u, ∂P/∂v), or `None` where its UVs are degenerate.
pub fn position_derivatives(p: [DVec3; 3], uv: [DVec2; 3]) -> Option<(DVec3, DVec3)> {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let (d1, d2) = (uv[1] - uv[0], uv[2] - uv[0]);
    let det = d1.x * d2.y - d2.x * d1.y;
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    Some(((e1 * d2.y - e2 * d1.y) / det, (e2 * d1.x - e1 * d2.x) / det))
}

/// The scale factors (k_u, k_v) with B_u = k_u·g_x and B_v = k_v·g_y on a triangle whose
/// position derivatives have lengths `l_u`, `l_v`, on a `w` × `h` map.
pub fn derivative_factors(scale: MeshScale, l_u: f64, l_v: f64, w: u32, h: u32) -> (f64, f64) {
    match scale {
        MeshScale::Strength(s) => (s * l_u, s * l_v),
        MeshScale::HeightRange(r) => (r * w as f64, r * h as f64),
    }
}

/// Blinn's perturbed normal on a mesh: N = P_s × P_t, N' = N + B_u (N̂ × P_t) − B_v (N̂ × P_s)
/// with `n_hat` the mesh's unit normal, turned to face `n_hat`, normalized.
pub fn mesh_normal(n_hat: DVec3, p_s: DVec3, p_t: DVec3, b_u: f64, b_v: f64) -> DVec3 {
    let n = p_s.cross(p_t);
    let mut v = n + b_u * n_hat.cross(p_t) - b_v * n_hat.cross(p_s);
    if n.dot(n_hat) < 0.0 {
        v = -v;
    }
    let m = v.abs().max_element();
    if m == 0.0 || !m.is_finite() {
        return n_hat;
    }
    (v / m).normalize()
}

/// The unit frame (t̂, b̂, N̂) at barycentric position `bary` of triangle `t`.
pub fn texel_frame(mesh: &Mesh, t: usize, bary: [f64; 3]) -> (DVec3, DVec3, DVec3) {
    let mut n = DVec3::ZERO;
    let mut tan = DVec3::ZERO;
    let mut w = 0.0;
    for (k, b) in bary.iter().enumerate() {
        n += *b * DVec3::from_array(mesh.normals[3 * t + k].map(f64::from));
        let q = mesh.tangents[3 * t + k];
        tan += *b * DVec3::new(q[0] as f64, q[1] as f64, q[2] as f64);
        w += q[3] as f64;
    }
    let n = n.normalize_or(DVec3::Z);
    let t_hat = (tan - n * n.dot(tan)).normalize_or(n.any_orthonormal_vector());
    let sign = if w < 0.0 { -1.0 } else { 1.0 };
    (t_hat, sign * n.cross(t_hat), n)
}

/// Per corner, what the shading pass interpolates: (k_u, k_v, L_u, L_v), with B_u = k_u·g_x,
/// B_v = k_v·g_y and L = |∂P/∂u|, |∂P/∂v|. The lengths are the triangles' own, averaged at
/// each vertex (corners with the same position and UV) over the triangles sharing it, weighted
/// by their angle there, so that the frame has no steps at triangle edges, as the
/// interpolated normal has none; where texel density is uniform they are the triangle's own.
/// Zero for corners of triangles degenerate in UV or in space.
pub fn corner_factors(mesh: &Mesh, scale: MeshScale, w: u32, h: u32) -> Vec<[f64; 4]> {
    use std::collections::HashMap;
    use std::hash::{BuildHasherDefault, Hasher};
    /// A multiply-rotate hash (as rustc's FxHash) with a finalizer: the keys are float bits,
    /// not attacker input, and SipHash made this a quarter of a 261k-triangle bake's passes.
    #[derive(Default)]
    struct Fx(u64);
    impl Hasher for Fx {
        fn write(&mut self, bytes: &[u8]) {
            for chunk in bytes.chunks(8) {
                let mut word = [0u8; 8];
                word[..chunk.len()].copy_from_slice(chunk);
                self.0 = (self.0.rotate_left(5) ^ u64::from_le_bytes(word)).wrapping_mul(0x517c_c1b7_2722_0a95);
            }
        }
        fn finish(&self) -> u64 {
            // murmur3's finalizer: the table indexes by the low bits, which the multiplies
            // alone leave depending on the low input bits only.
            let mut h = self.0;
            h ^= h >> 33;
            h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
            h ^= h >> 33;
            h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
            h ^ (h >> 33)
        }
    }
    // Each corner's vertex as a dense slot: the file's vertex index, or equal position and UV.
    let slots: Vec<u32> = if mesh.vertices.len() == mesh.positions.len() {
        mesh.vertices.clone()
    } else {
        let mut seen: HashMap<[u32; 5], u32, BuildHasherDefault<Fx>> =
            HashMap::with_capacity_and_hasher(mesh.positions.len(), Default::default());
        (0..mesh.positions.len())
            .map(|i| {
                let (p, t) = (mesh.positions[i], mesh.uvs[i]);
                let key = [p[0].to_bits(), p[1].to_bits(), p[2].to_bits(), t[0].to_bits(), t[1].to_bits()];
                let next = seen.len() as u32;
                *seen.entry(key).or_insert(next)
            })
            .collect()
    };
    let mut sums = vec![[0.0f64; 3]; slots.iter().max().map_or(0, |&m| m as usize + 1)];
    let mut own = vec![None; mesh.triangles()];
    for (t, own) in own.iter_mut().enumerate() {
        let p = [0, 1, 2].map(|k| mesh.position(t, k));
        let uv = [0, 1, 2].map(|k| mesh.uv(t, k));
        let Some((du, dv)) = position_derivatives(p, uv) else { continue };
        let (lu, lv) = (du.length(), dv.length());
        if !(lu > 0.0 && lv > 0.0 && lu.is_finite() && lv.is_finite()) {
            continue;
        }
        *own = Some((lu, lv));
        for k in 0..3 {
            let angle = (p[(k + 1) % 3] - p[k]).angle_between(p[(k + 2) % 3] - p[k]);
            let angle = if angle.is_finite() && angle > 0.0 { angle } else { 1e-12 };
            let e = &mut sums[slots[3 * t + k] as usize];
            e[0] += angle * lu;
            e[1] += angle * lv;
            e[2] += angle;
        }
    }
    let mut out = vec![[0.0; 4]; mesh.positions.len()];
    for (t, own) in own.iter().enumerate() {
        if own.is_none() {
            continue;
        }
        for k in 0..3 {
            let [su, sv, sw] = sums[slots[3 * t + k] as usize];
            let (lu, lv) = (su / sw, sv / sw);
            let (ku, kv) = derivative_factors(scale, lu, lv, w, h);
            out[3 * t + k] = [ku, kv, lu, lv];
        }
    }
    out
}

/// [`corner_factors`] interpolated at barycentric position `bary` of triangle `t`.
pub fn interpolate_factors(factors: &[[f64; 4]], t: usize, bary: [f64; 3]) -> [f64; 4] {
    let mut f = [0.0; 4];
    for (k, b) in bary.iter().enumerate() {
        for j in 0..4 {
            f[j] += b * factors[3 * t + k][j];
        }
    }
    f
}

/// What a texel outside every island and its padding holds: the zero vector in object space,
/// the unperturbed normal (0, 0, 1) in tangent space.
pub fn background(object_space: bool) -> [f64; 3] {
    if object_space {
        [0.0; 3]
    } else {
        [0.0, 0.0, 1.0]
    }
}

/// The reference mesh bake from per-texel gradients `g` (g_x, g_y per texel, Y up; for
/// tangent space the core bake's normals `tangent`), in f64: coverage, per-texel Blinn on the
/// mesh's frames (object space) or the core normals masked (tangent space), then padding.
/// Returns the normals and the coverage.
#[allow(clippy::too_many_arguments)]
pub fn reference_bake(
    mesh: &Mesh,
    g: &[[f64; 2]],
    tangent: Option<&[[f64; 3]]>,
    w: u32,
    h: u32,
    scale: MeshScale,
    wraps: (Wrap, Wrap),
    padding: u32,
) -> (Vec<[f64; 3]>, Coverage) {
    let corners = texel_corners(mesh, w, h);
    let cov = rasterize(&corners, w, h, wraps.0, wraps.1);
    let factors = corner_factors(mesh, scale, w, h);
    let mut normals: Vec<Option<DVec3>> = vec![None; w as usize * h as usize];
    for r in 0..h {
        for c in 0..w {
            let i = (r * w + c) as usize;
            let t = cov.ids[i];
            if t == Coverage::NONE {
                continue;
            }
            let t = t as usize;
            if let Some(core) = tangent {
                normals[i] = Some(DVec3::from_array(core[i]));
                continue;
            }
            let v = [0, 1, 2].map(|k| DVec2::new(corners[3 * t + k][0] as f64, corners[3 * t + k][1] as f64));
            let bary = barycentric(v, unwrapped_centre(v, c, r, w, h, wraps));
            let [ku, kv, lu, lv] = interpolate_factors(&factors, t, bary);
            if !(lu > 0.0 && lv > 0.0) {
                continue;
            }
            let (t_hat, b_hat, n_hat) = texel_frame(mesh, t, bary);
            let [gx, gy] = g[i];
            normals[i] = Some(mesh_normal(n_hat, lu * t_hat, lv * b_hat, ku * gx, kv * gy));
        }
    }
    dilate(&mut normals, w, h, wraps.0, wraps.1, padding);
    let bg = background(tangent.is_none());
    (normals.into_iter().map(|n| n.map_or(bg, |n| n.to_array())).collect(), cov)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirrored_frames_still_displace_outward() {
        // Height rising along +u must tilt the normal toward −t̂ for either bitangent sign.
        for sign in [1.0, -1.0] {
            let (t, n) = (DVec3::X, DVec3::Z);
            let b = sign * n.cross(t);
            let m = mesh_normal(n, 2.0 * t, 3.0 * b, 2.0 * 0.5, 3.0 * 0.25);
            let expect = (n - 0.5 * t - 0.25 * b).normalize();
            assert!((m - expect).length() < 1e-12, "w = {sign}: {m} vs {expect}");
        }
    }

    #[test]
    fn derivatives_of_a_scaled_quad() {
        let p = [DVec3::ZERO, DVec3::new(4.0, 0.0, 0.0), DVec3::new(0.0, 0.0, -2.0)];
        let uv = [DVec2::ZERO, DVec2::X, DVec2::Y];
        let (du, dv) = position_derivatives(p, uv).unwrap();
        assert_eq!((du, dv), (DVec3::new(4.0, 0.0, 0.0), DVec3::new(0.0, 0.0, -2.0)));
    }
}
