//! The two frames of a mesh bake from a high mesh, kept apart.
//!
//! # The shading frame
//!
//! A tangent-space map is an encoding: the engine decodes a texel c at a point of the low mesh
//! with a frame M = [T B N] and draws n = normalize(c.x·T + c.y·B + c.z·N). The baker is right
//! only when it writes that decode's exact inverse, c = normalize(M⁻¹·n_high), in the frame the
//! engine builds ([`TangentFrame`]):
//!
//! - **MikkTSpace** (glTF, Blender, Unreal, Unity, Godot): T and N are the corners' tangents and
//!   normals interpolated by the barycentrics and not normalized, w the interpolated bitangent
//!   sign, and B = w·cross(N, T) per pixel;
//! - **vertex bitangent**: B = w·cross(n, t) at each corner, interpolated (engines that build B in
//!   the vertex shader; Substance's "per-pixel binormal" off);
//! - **orthonormal**: N̂ = normalize(N), t̂ = normalize(T − N̂(N̂·T)), b̂ = sign(w)·cross(N̂, t̂);
//!   the frame's inverse is its transpose.
//!
//! M⁻¹ is written with the rows of the adjugate (cross(B, N), cross(N, T), cross(T, B)) times
//! the sign of det M, as `mikktspace.h`'s sampler does: a positive multiple of M⁻¹·n, which the
//! normalization makes the same.
//!
//! # The ray's direction
//!
//! Where a low mesh splits its normals (a hard edge, an auto-smooth split), the faces either side
//! of the edge would cast their rays along their own normals and reach different points of the
//! high surface: a seam. With [`RayNormals::Averaged`] (Substance's "average normals", a
//! Marmoset or xNormal cage) each corner's ray direction, and the front distance's offset, is the
//! normal averaged over every corner at the same position; the shading frame keeps the split
//! normals. A corner whose average vanishes (two opposite faces on one point) keeps its own.

use super::bake::Mesh;
use glam::DVec3;
use std::collections::HashMap;

/// The frame a tangent-space map is written in: the engine's decode (see the module's
/// documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TangentFrame {
    /// T and N interpolated, unnormalized; B = w·cross(N, T) per pixel.
    #[default]
    Mikktspace,
    /// B = w·cross(n, t) per corner, interpolated.
    VertexBitangent,
    /// The Gram–Schmidt frame (t̂, b̂, N̂).
    Orthonormal,
}

impl TangentFrame {
    /// Every frame with its flag value, in `--help`'s order.
    pub const NAMED: [(&'static str, TangentFrame); 3] =
        [("mikktspace", TangentFrame::Mikktspace), ("vertex-bitangent", TangentFrame::VertexBitangent), ("orthonormal", TangentFrame::Orthonormal)];
}

/// Where a transfer's rays point (see the module's documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RayNormals {
    /// The normal averaged over the corners that share a position.
    #[default]
    Averaged,
    /// Each corner's own normal.
    Mesh,
}

/// The frame (T, B, N) the engine decodes with at barycentrics `l` of the triangle whose three
/// corners' normals and tangents (xyz, w) are `n` and `t`.
pub fn shading_frame(frame: TangentFrame, n: [[f32; 3]; 3], t: [[f32; 4]; 3], l: [f64; 3]) -> [DVec3; 3] {
    let v = |a: [f32; 3]| DVec3::from_array(a.map(f64::from));
    let tv = |k: usize| v([t[k][0], t[k][1], t[k][2]]);
    let big_n = l[0] * v(n[0]) + l[1] * v(n[1]) + l[2] * v(n[2]);
    let big_t = l[0] * tv(0) + l[1] * tv(1) + l[2] * tv(2);
    let w = l[0] * t[0][3] as f64 + l[1] * t[1][3] as f64 + l[2] * t[2][3] as f64;
    match frame {
        TangentFrame::Mikktspace => [big_t, w * big_n.cross(big_t), big_n],
        TangentFrame::VertexBitangent => {
            let b = (0..3).map(|k| l[k] * t[k][3] as f64 * v(n[k]).cross(tv(k))).sum();
            [big_t, b, big_n]
        }
        TangentFrame::Orthonormal => {
            let nh = big_n.normalize_or(DVec3::Z);
            let th = (big_t - nh * nh.dot(big_t)).normalize_or(nh.any_orthonormal_vector());
            [th, w.signum() * nh.cross(th), nh]
        }
    }
}

/// The engine's decode of a texel `c`: normalize(c.x·T + c.y·B + c.z·N).
pub fn decode(frame: [DVec3; 3], c: DVec3) -> DVec3 {
    (c.x * frame[0] + c.y * frame[1] + c.z * frame[2]).normalize()
}

/// What the baker writes for the object-space normal `n`: normalize(M⁻¹·n), the decode's exact
/// inverse (`None` where the frame is degenerate).
pub fn encode(frame: [DVec3; 3], n: DVec3) -> Option<DVec3> {
    let [t, b, nn] = frame;
    let rows = [b.cross(nn), nn.cross(t), t.cross(b)];
    let det = t.dot(rows[0]);
    (det != 0.0).then(|| (det.signum() * DVec3::new(n.dot(rows[0]), n.dot(rows[1]), n.dot(rows[2]))).normalize())
}

/// Each corner's ray direction under [`RayNormals::Averaged`]: the normalized sum of the normals
/// of every corner at its position (positions equal to the bit, −0 as 0). `None` where no two
/// corners at one position have different normals (a smooth mesh): the rays are the mesh's own.
/// Else the directions, and how many corners kept their own normal because the sum vanished.
pub fn averaged_normals(mesh: &Mesh) -> Option<(Vec<[f32; 3]>, usize)> {
    let key = |p: [f32; 3]| p.map(|v| (v + 0.0).to_bits());
    let mut first: HashMap<[u32; 3], [f32; 3]> = HashMap::with_capacity(mesh.positions.len());
    let mut split = false;
    for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
        let seen = first.entry(key(*p)).or_insert(*n);
        split |= seen.map(f32::to_bits) != n.map(f32::to_bits);
    }
    if !split {
        return None;
    }
    let mut sums: HashMap<[u32; 3], DVec3> = HashMap::with_capacity(first.len());
    for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
        *sums.entry(key(*p)).or_insert(DVec3::ZERO) += DVec3::from_array(n.map(f64::from));
    }
    let mut vanished = 0;
    let out = mesh
        .positions
        .iter()
        .zip(&mesh.normals)
        .map(|(p, n)| {
            let s = sums[&key(*p)];
            // A sum much shorter than one normal: the corners there face apart.
            if s.length() < 1e-3 {
                vanished += 1;
                *n
            } else {
                s.normalize().as_vec3().to_array()
            }
        })
        .collect();
    Some((out, vanished))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_frame_decodes_what_it_encodes() {
        let n = [[0.0, 0.0, 1.0], [0.6, 0.0, 0.8], [0.0, 0.6, 0.8]];
        let t = [[1.0, 0.0, 0.0, -1.0], [0.8, 0.0, -0.6, -1.0], [1.0, 0.0, 0.0, -1.0]];
        let high = DVec3::new(0.3, -0.2, 0.9).normalize();
        for (_, f) in TangentFrame::NAMED {
            let m = shading_frame(f, n, t, [0.2, 0.5, 0.3]);
            let c = encode(m, high).unwrap();
            assert!((decode(m, c) - high).length() < 1e-12, "{f:?}");
        }
    }

    #[test]
    fn a_hard_edge_averages_and_opposite_faces_keep_their_own() {
        let mesh = Mesh {
            positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0; 3], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
            normals: vec![[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [0.0, -1.0, 0.0], [0.0, -1.0, 0.0]],
            ..Mesh::default()
        };
        let (rays, vanished) = averaged_normals(&mesh).unwrap();
        let r = std::f32::consts::FRAC_1_SQRT_2;
        assert_eq!(vanished, 0);
        assert!((rays[0][1] + r).abs() < 1e-6 && (rays[0][2] - r).abs() < 1e-6, "{:?}", rays[0]);
        assert_eq!(rays[2], [0.0, 0.0, 1.0]);
        let smooth = Mesh { normals: vec![[0.0, 0.0, 1.0]; 6], ..mesh.clone() };
        assert!(averaged_normals(&smooth).is_none());
        let folded = Mesh { normals: [[0.0, 0.0, 1.0]; 3].into_iter().chain([[0.0, 0.0, -1.0]; 3]).collect(), ..mesh };
        assert_eq!(averaged_normals(&folded).unwrap().1, 4);
    }
}
