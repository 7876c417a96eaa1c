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

use crate::math::Wrap;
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

/// `b`'s place before `a` in the fixed order of edge end points: smaller y, then smaller x.
fn before(a: DVec2, b: DVec2) -> bool {
    a.y < b.y || (a.y == b.y && a.x < b.x)
}

/// The edge function of the edge (a, b) at p, with the end points put in the fixed order, so
/// both triangles sharing the edge compute the same number; then +1 where the order was kept
/// (−1 where swapped), and the fixed direction (for the tie rule).
fn edge(a: DVec2, b: DVec2, p: DVec2) -> (f64, f64, DVec2) {
    let (s, a, b) = if before(a, b) { (1.0, a, b) } else { (-1.0, b, a) };
    let e = (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
    (e, s, b - a)
}

/// Whether texel-space point `p` lies in triangle `v` under the fill rule (module docs), and
/// its barycentric coordinates.
pub fn covers(v: [DVec2; 3], p: DVec2) -> Option<[f64; 3]> {
    let (area, s0, _) = edge(v[0], v[1], v[2]);
    let sigma = (area * s0).signum();
    if area == 0.0 || !area.is_finite() {
        return None;
    }
    let mut lambdas = [0.0; 3];
    for i in 0..3 {
        let (e, s, d) = edge(v[(i + 1) % 3], v[(i + 2) % 3], p);
        let side = sigma * s;
        if e == 0.0 {
            let wins = if d.y == 0.0 { side > 0.0 } else { side < 0.0 };
            if !wins {
                return None;
            }
        } else if side * e < 0.0 {
            return None;
        }
        lambdas[i] = side * e;
    }
    let sum: f64 = lambdas.iter().sum();
    Some(lambdas.map(|l| l / sum))
}

/// Where a texel-space bounding interval [lo, hi] puts texel centres: the first and last index.
fn centre_range(lo: f64, hi: f64) -> (i64, i64) {
    ((lo - 0.5).ceil() as i64, (hi - 0.5).floor() as i64)
}

/// The texel index an unwrapped index `i` lands on along an axis of `n` texels, `None` when it
/// falls off a non-repeating map.
pub fn wrap_index(i: i64, n: u32, wrap: Wrap) -> Option<u32> {
    match wrap {
        Wrap::Repeat => Some(i.rem_euclid(n as i64) as u32),
        _ => (0..n as i64).contains(&i).then_some(i as u32),
    }
}

/// How many texels a triangle may span along one axis before the rasterizer stops (a triangle
/// wider than the map covers it whole under `repeat`).
pub const MAX_SPAN: i64 = 1 << 15;

/// Coverage of a map by a mesh's triangles in UV space.
#[derive(Debug, Clone, PartialEq)]
pub struct Coverage {
    /// Per texel, the first triangle covering it, or [`Coverage::NONE`].
    pub ids: Vec<u32>,
    /// Per texel, how many triangles cover it.
    pub counts: Vec<u32>,
}

impl Coverage {
    /// No triangle.
    pub const NONE: u32 = u32::MAX;
}

/// Rasterizes `corners` (from [`texel_corners`]) into a `w` × `h` map.
pub fn rasterize(corners: &[[f32; 2]], w: u32, h: u32, wrap_u: Wrap, wrap_v: Wrap) -> Coverage {
    let n = w as usize * h as usize;
    let mut cov = Coverage { ids: vec![Coverage::NONE; n], counts: vec![0; n] };
    for (t, tri) in corners.chunks_exact(3).enumerate() {
        let v = [0, 1, 2].map(|k| DVec2::new(tri[k][0] as f64, tri[k][1] as f64));
        let (c0, c1) = centre_range(v[0].x.min(v[1].x).min(v[2].x), v[0].x.max(v[1].x).max(v[2].x));
        let (r0, r1) = centre_range(v[0].y.min(v[1].y).min(v[2].y), v[0].y.max(v[1].y).max(v[2].y));
        for r in r0..=r1.min(r0 + MAX_SPAN) {
            let Some(rr) = wrap_index(r, h, wrap_v) else { continue };
            for c in c0..=c1.min(c0 + MAX_SPAN) {
                let Some(cc) = wrap_index(c, w, wrap_u) else { continue };
                if covers(v, DVec2::new(c as f64 + 0.5, r as f64 + 0.5)).is_some() {
                    let i = rr as usize * w as usize + cc as usize;
                    cov.ids[i] = cov.ids[i].min(t as u32);
                    cov.counts[i] += 1;
                }
            }
        }
    }
    cov
}

/// The unwrapped texel-space centre of texel (c, r) that triangle `v` covered: under `repeat`
/// the first copy of the texel in the triangle's bounding box, else the texel itself.
pub fn unwrapped_centre(v: [DVec2; 3], c: u32, r: u32, w: u32, h: u32, wraps: (Wrap, Wrap)) -> DVec2 {
    let (c0, _) = centre_range(v[0].x.min(v[1].x).min(v[2].x), v[0].x.max(v[1].x).max(v[2].x));
    let (r0, _) = centre_range(v[0].y.min(v[1].y).min(v[2].y), v[0].y.max(v[1].y).max(v[2].y));
    let shift = |i: i64, lo: i64, n: i64, wrap: Wrap| match wrap {
        Wrap::Repeat => i + n * (lo - i).div_euclid(n) + if (lo - i).rem_euclid(n) != 0 { n } else { 0 },
        _ => i,
    };
    DVec2::new(shift(c as i64, c0, w as i64, wraps.0) as f64 + 0.5, shift(r as i64, r0, h as i64, wraps.1) as f64 + 0.5)
}

/// Barycentric coordinates of `p` in triangle `v` (no fill rule; clamped to the triangle).
pub fn barycentric(v: [DVec2; 3], p: DVec2) -> [f64; 3] {
    let area = (v[1] - v[0]).perp_dot(v[2] - v[0]);
    let l = [(v[2] - v[1]).perp_dot(p - v[1]) / area, (v[0] - v[2]).perp_dot(p - v[2]) / area, (v[1] - v[0]).perp_dot(p - v[0]) / area]
        .map(|x| x.clamp(0.0, 1.0));
    let s: f64 = l.iter().sum();
    l.map(|x| x / s)
}

/// Fills texels outside every island by `passes` rounds of dilation: each round, an empty
/// texel with filled neighbours (of its 8, the wrap rule applied) takes their normalized mean.
pub fn dilate(normals: &mut [Option<DVec3>], w: u32, h: u32, wrap_u: Wrap, wrap_v: Wrap, passes: u32) {
    for _ in 0..passes {
        let before = normals.to_vec();
        for r in 0..h {
            for c in 0..w {
                let i = (r * w + c) as usize;
                if before[i].is_some() {
                    continue;
                }
                let mut sum = DVec3::ZERO;
                let mut first = None;
                for dr in -1..=1i64 {
                    for dc in -1..=1i64 {
                        let (Some(cc), Some(rr)) = (wrap_index(c as i64 + dc, w, wrap_u), wrap_index(r as i64 + dr, h, wrap_v)) else {
                            continue;
                        };
                        if let Some(n) = before[(rr * w + cc) as usize] {
                            sum += n;
                            first = first.or(Some(n));
                        }
                    }
                }
                if let Some(first) = first {
                    normals[i] = Some(sum.normalize_or(first));
                }
            }
        }
    }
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

/// How the camera projects.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Projection {
    /// A pinhole camera with this vertical field of view.
    Perspective {
        /// Degrees.
        fov_deg: f64,
    },
    /// Parallel rays.
    Orthographic,
}

/// Where the camera is: on the line from the mesh's bounding-box centre along `from`, far
/// enough to see the whole sphere about that centre through the farthest vertex, looking at the centre with +Y up (+Z where the view
/// is along Y).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MeshView {
    /// The projection.
    pub projection: Projection,
    /// Direction from the mesh toward the camera, object space.
    pub from: [f64; 3],
}

impl Default for MeshView {
    /// What `bake --mesh --preview` shows without view options: perspective, 35°, from
    /// (0.6, 0.5, 1).
    fn default() -> Self {
        MeshView { projection: Projection::Perspective { fov_deg: 35.0 }, from: [0.6, 0.5, 1.0] }
    }
}

/// The camera's frame (right, up, back = toward the camera) and position, and the half extent
/// the view spans at the centre (orthographic) or tan(fov/2) (perspective).
pub struct Camera {
    /// Unit vectors of the view's +X, +Y and +Z (toward the camera) in object space.
    pub axes: [DVec3; 3],
    /// The eye.
    pub eye: DVec3,
    /// Orthographic: half the view's side in world units; perspective: tan(fov/2).
    pub extent: f64,
    /// Perspective or not.
    pub perspective: bool,
}

impl Camera {
    /// The camera for `mesh` seen as `view` describes.
    pub fn new(mesh: &Mesh, view: &MeshView) -> Self {
        let (mut lo, mut hi) = (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN));
        for p in &mesh.positions {
            let p = DVec3::from_array(p.map(f64::from));
            lo = lo.min(p);
            hi = hi.max(p);
        }
        let centre = (lo + hi) / 2.0;
        let far = mesh.positions.iter().map(|p| (DVec3::from_array(p.map(f64::from)) - centre).length()).fold(0.0, f64::max);
        let radius = far.max(1e-30) * 1.05;
        let back = DVec3::from_array(view.from).normalize();
        let up_hint = if back.cross(DVec3::Y).length() < 1e-6 { DVec3::Z } else { DVec3::Y };
        let right = up_hint.cross(back).normalize();
        let up = back.cross(right);
        match view.projection {
            Projection::Perspective { fov_deg } => {
                let half = (fov_deg.to_radians() / 2.0).tan();
                let dist = radius / (fov_deg.to_radians() / 2.0).sin();
                Camera { axes: [right, up, back], eye: centre + back * dist, extent: half, perspective: true }
            }
            Projection::Orthographic => {
                Camera { axes: [right, up, back], eye: centre + back * 2.0 * radius, extent: radius, perspective: false }
            }
        }
    }

    /// Pixel coordinates (x right, y down; centres at +½) and the depth along the view of `p`
    /// in a `size`² image.
    pub fn project(&self, p: DVec3, size: u32) -> [f64; 3] {
        let q = p - self.eye;
        let (x, y, z) = (q.dot(self.axes[0]), q.dot(self.axes[1]), -q.dot(self.axes[2]));
        let (sx, sy) = if self.perspective { (x / (z * self.extent), y / (z * self.extent)) } else { (x / self.extent, y / self.extent) };
        let s = size as f64;
        [(sx * 0.5 + 0.5) * s, (0.5 - sy * 0.5) * s, z]
    }

    /// A view-space vector (the previews' light) in object space.
    pub fn to_object(&self, v: DVec3) -> DVec3 {
        self.axes[0] * v.x + self.axes[1] * v.y + self.axes[2] * v.z
    }
}

/// The reference of the mesh preview (`glsl/mesh_view.comp`): `mesh` seen through `cam`,
/// `s.size` pixels square, lit by the `w` × `h` map `normals` (object space, or tangent space
/// carried by the frames with `green_down` undone), sampled bilinearly with `wraps`. Returns
/// RGBA8 pixels and, per pixel, the triangle seen ([`Coverage::NONE`] for none).
#[allow(clippy::too_many_arguments)]
pub fn render_view(
    mesh: &Mesh,
    normals: &[[f32; 3]],
    (w, h): (u32, u32),
    object_space: bool,
    wraps: (Wrap, Wrap),
    green_down: bool,
    s: &crate::math::shading::PreviewSettings,
    cam: &Camera,
) -> (Vec<[u8; 4]>, Vec<u32>) {
    let size = s.size;
    let n = size as usize * size as usize;
    // The corners exactly as the shader gets them: f32 screen positions and depths.
    let screen: Vec<[f64; 3]> =
        mesh.positions.iter().map(|p| cam.project(DVec3::from_array(p.map(f64::from)), size).map(|v| v as f32 as f64)).collect();
    let depth_at = |t: usize, l: [f64; 3]| {
        let z = [0, 1, 2].map(|k| screen[3 * t + k][2]);
        if cam.perspective {
            1.0 / (l[0] / z[0] + l[1] / z[1] + l[2] / z[2])
        } else {
            l[0] * z[0] + l[1] * z[1] + l[2] * z[2]
        }
    };
    let mut depth = vec![f64::INFINITY; n];
    let mut ids = vec![Coverage::NONE; n];
    for t in 0..mesh.triangles() {
        let v = [0, 1, 2].map(|k| DVec2::new(screen[3 * t + k][0], screen[3 * t + k][1]));
        let (c0, c1) = centre_range(v[0].x.min(v[1].x).min(v[2].x), v[0].x.max(v[1].x).max(v[2].x));
        let (r0, r1) = centre_range(v[0].y.min(v[1].y).min(v[2].y), v[0].y.max(v[1].y).max(v[2].y));
        for r in r0.max(0)..=r1.min(size as i64 - 1) {
            for c in c0.max(0)..=c1.min(size as i64 - 1) {
                let p = DVec2::new(c as f64 + 0.5, r as f64 + 0.5);
                if covers(v, p).is_none() {
                    continue;
                }
                let z = depth_at(t, barycentric(v, p));
                let i = r as usize * size as usize + c as usize;
                if z < depth[i] {
                    depth[i] = z;
                    ids[i] = t as u32;
                }
            }
        }
    }
    let texel = |c: i64, r: i64| {
        let (Some(c), Some(r)) = (wrap_index_or_clamp(c, w, wraps.0), wrap_index_or_clamp(r, h, wraps.1)) else { unreachable!() };
        DVec3::from_array(normals[(r * w + c) as usize].map(f64::from))
    };
    let pixels = ids
        .iter()
        .enumerate()
        .map(|(i, &t)| {
            if t == Coverage::NONE {
                return [30, 30, 30, 255];
            }
            let t = t as usize;
            let p = DVec2::new((i % size as usize) as f64 + 0.5, (i / size as usize) as f64 + 0.5);
            let v = [0, 1, 2].map(|k| DVec2::new(screen[3 * t + k][0], screen[3 * t + k][1]));
            let mut l = barycentric(v, p);
            if cam.perspective {
                let q = [0, 1, 2].map(|k| l[k] / screen[3 * t + k][2]);
                let sum: f64 = q.iter().sum();
                l = q.map(|x| x / sum);
            }
            let uv = (0..3).fold(DVec2::ZERO, |acc, k| acc + l[k] * mesh.uv(t, k));
            let (x, y) = (uv.x * w as f64 - 0.5, (1.0 - uv.y) * h as f64 - 0.5);
            let (c0, r0) = (x.floor(), y.floor());
            let (fx, fy) = (x - c0, y - r0);
            let (c0, r0) = (c0 as i64, r0 as i64);
            let m = (1.0 - fx) * (1.0 - fy) * texel(c0, r0)
                + fx * (1.0 - fy) * texel(c0 + 1, r0)
                + (1.0 - fx) * fy * texel(c0, r0 + 1)
                + fx * fy * texel(c0 + 1, r0 + 1);
            let (t_hat, b_hat, n_hat) = texel_frame(mesh, t, l);
            let n = if object_space {
                m.try_normalize().unwrap_or(n_hat)
            } else {
                let m = if green_down { DVec3::new(m.x, -m.y, m.z) } else { m };
                (m.x * t_hat + m.y * b_hat + m.z * n_hat).try_normalize().unwrap_or(n_hat)
            };
            let view = DVec3::new(n.dot(cam.axes[0]), n.dot(cam.axes[1]), n.dot(cam.axes[2]));
            let rgb = crate::math::shading::shade(s, view);
            let q = |v: f64| (crate::math::shading::srgb_encode(v) * 255.0).round() as u8;
            [q(rgb.x), q(rgb.y), q(rgb.z), 255]
        })
        .collect();
    (pixels, ids)
}

/// [`wrap_index`], clamping instead of dropping on a non-repeating axis (how maps are sampled).
fn wrap_index_or_clamp(i: i64, n: u32, wrap: Wrap) -> Option<u32> {
    match wrap {
        Wrap::Repeat => wrap_index(i, n, wrap),
        _ => Some(i.clamp(0, n as i64 - 1) as u32),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad_corners(x0: f64, y0: f64, x1: f64, y1: f64) -> [[DVec2; 3]; 2] {
        let (a, b, c, d) = (DVec2::new(x0, y0), DVec2::new(x1, y0), DVec2::new(x1, y1), DVec2::new(x0, y1));
        [[a, b, c], [a, c, d]]
    }

    #[test]
    fn shared_edges_through_texel_centres_are_covered_once() {
        // A fan of triangles whose edges pass exactly through texel centres, both windings.
        let centre = DVec2::new(4.5, 4.5);
        let ring: Vec<DVec2> = [(0.5, 0.5), (4.5, 0.5), (8.5, 0.5), (8.5, 4.5), (8.5, 8.5), (4.5, 8.5), (0.5, 8.5), (0.5, 4.5)]
            .iter()
            .map(|&(x, y)| DVec2::new(x, y))
            .collect();
        for r in 0..10 {
            for c in 0..10 {
                let p = DVec2::new(c as f64 + 0.5, r as f64 + 0.5);
                let hits = (0..8)
                    .filter(|&i| {
                        let tri = if i % 2 == 0 { [centre, ring[i], ring[(i + 1) % 8]] } else { [ring[(i + 1) % 8], ring[i], centre] };
                        covers(tri, p).is_some()
                    })
                    .count();
                let inside = (0.5..8.5).contains(&p.x) && (0.5..8.5).contains(&p.y);
                assert_eq!(hits, inside as usize, "texel ({c},{r})");
            }
        }
        let [t0, t1] = quad_corners(1.0, 1.0, 3.0, 3.0);
        assert!(covers(t0, DVec2::new(2.5, 1.5)).is_some() ^ covers(t1, DVec2::new(2.5, 1.5)).is_some());
    }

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

    #[test]
    fn repeat_wraps_and_clamp_clips() {
        assert_eq!(wrap_index(-1, 8, Wrap::Repeat), Some(7));
        assert_eq!(wrap_index(-1, 8, Wrap::Clamp), None);
        let v = [DVec2::new(7.2, 0.2), DVec2::new(9.8, 0.2), DVec2::new(7.2, 2.8)];
        let repeat = (Wrap::Repeat, Wrap::Repeat);
        assert_eq!(unwrapped_centre(v, 0, 1, 8, 8, repeat), DVec2::new(8.5, 1.5));
        assert_eq!(unwrapped_centre(v, 7, 0, 8, 8, repeat), DVec2::new(7.5, 0.5));
        let wide = [DVec2::new(-7.0, 0.2), DVec2::new(5.0, 0.2), DVec2::new(-7.0, 2.8)];
        assert_eq!(unwrapped_centre(wide, 2, 0, 8, 8, (Wrap::Clamp, Wrap::Clamp)), DVec2::new(2.5, 0.5));
    }
}
