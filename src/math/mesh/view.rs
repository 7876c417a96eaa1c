//! Seeing a mesh: the preview camera (perspective or orthographic, framing the whole mesh) and
//! the plain-f64 reference of the mesh preview (`glsl/mesh_view.comp`).

use crate::math::mesh::{texel_frame, Mesh};
use crate::math::mesh::uv_raster::{barycentric, centre_range, covers, wrap_index, Coverage};
use crate::vocab::Wrap;
use glam::{DVec2, DVec3};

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
