//! Offscreen views of a mesh lit by its baked normal map (`glsl/mesh_view.comp`): the
//! previews' lighting model (`math::shading`) on the mesh, orthographic or perspective.

use super::baker::Baker;
use super::mesh::{linear_groups, oct_pack, spans};
use super::preview::Preview;
use crate::error::{Error, Result};
use crate::field::NormalMap;
use crate::math::mesh::Mesh;
use crate::math::shading::PreviewSettings;
use crate::math::Wrap;
use crate::settings::{BakeSettings, Green};
use crate::vk::pipeline::ComputePipeline;
use crate::vk::{Buffer, BufferSpec, MemoryUse};
use glam::DVec3;

/// How the camera projects.
#[derive(Debug, Clone, Copy, PartialEq)]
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
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshView {
    /// The projection.
    pub projection: Projection,
    /// Direction from the mesh toward the camera, object space.
    pub from: [f64; 3],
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
            Projection::Orthographic => Camera { axes: [right, up, back], eye: centre + back * 2.0 * radius, extent: radius, perspective: false },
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

const PUSH_WORDS: usize = 26;

impl Baker {
    /// Renders `mesh` lit by `normals` (object space, or tangent space carried by the mesh's
    /// frames, `baked.green` applied), `s.size` pixels square, seen as `view` says; the map is
    /// sampled with `baked`'s edge rules.
    pub fn preview_mesh(&mut self, mesh: &Mesh, normals: &NormalMap, object_space: bool, baked: &BakeSettings, s: &PreviewSettings, view: &MeshView) -> Result<Preview> {
        let wraps = (baked.wrap_u, baked.wrap_v);
        let green_down = baked.green == Green::Down;
        let size = s.size;
        let tris = mesh.triangles() as u64;
        let pixels = size as u64 * size as u64;
        let texels = normals.width as u64 * normals.height as u64;
        let cam = Camera::new(mesh, view);
        let projected: Vec<[f64; 3]> = mesh.positions.iter().map(|p| cam.project(DVec3::from_array(p.map(f64::from)), size)).collect();
        let xy: Vec<[f32; 2]> = projected.iter().map(|p| [p[0] as f32, p[1] as f32]).collect();
        let spans = spans(&xy, size, size, false, false);
        let specs = [
            BufferSpec { size: tris * 48, usage: MemoryUse::Upload, name: "view corners" },
            BufferSpec { size: tris * 144, usage: MemoryUse::Upload, name: "view attributes" },
            BufferSpec { size: texels * 4, usage: MemoryUse::Upload, name: "view normal map" },
            BufferSpec { size: pixels * 4, usage: MemoryUse::Readback, name: "view depth" },
            BufferSpec { size: pixels * 4, usage: MemoryUse::Readback, name: "view triangle ids" },
            BufferSpec { size: pixels * 4, usage: MemoryUse::Readback, name: "view pixels" },
            BufferSpec { size: spans.len().max(1) as u64 * 16, usage: MemoryUse::Upload, name: "view spans" },
        ];
        let range = self.device().limits.max_storage_buffer_range;
        if specs.iter().any(|b| b.size > range) || specs.iter().map(|b| b.size).sum::<u64>() > self.limits.memory_budget {
            return Err(Error::TooLarge { width: normals.width as u64, height: normals.height as u64, limit: format!("what a mesh preview holds in {range}-byte storage buffers") });
        }
        let mut group = Buffer::group(&self.ctx, &specs, self.min_block())?;
        let mut span_buf = group.pop().expect("seven buffers");
        for (dst, s) in span_buf.as_u32_mut().chunks_exact_mut(4).zip(&spans) {
            dst.copy_from_slice(&s.map(|v| v as u32));
        }
        let mut out = group.pop().expect("six buffers");
        let mut ids = group.pop().expect("six buffers");
        let mut depth = group.pop().expect("six buffers");
        let mut map = group.pop().expect("six buffers");
        let mut attrs = group.pop().expect("six buffers");
        let mut screen = group.pop().expect("six buffers");
        for (dst, &[x, y, z]) in screen.as_f32_mut().chunks_exact_mut(4).zip(&projected) {
            dst.copy_from_slice(&[x as f32, y as f32, z as f32, 0.0]);
        }
        for (i, dst) in attrs.as_f32_mut().chunks_exact_mut(12).enumerate() {
            let [u, v] = mesh.uvs[i];
            let [n0, n1, n2] = mesh.normals[i];
            let [t0, t1, t2, w] = mesh.tangents[i];
            dst.copy_from_slice(&[u, v, w, 0.0, n0, n1, n2, 0.0, t0, t1, t2, 0.0]);
        }
        for (dst, n) in map.as_u32_mut().iter_mut().zip(&normals.texels) {
            let zero = n.iter().all(|&v| v == 0.0);
            *dst = if zero { super::mesh::EMPTY } else { oct_pack(*n) };
        }
        depth.as_u32_mut().fill(u32::MAX);
        ids.as_u32_mut().fill(u32::MAX);
        for b in [&screen, &attrs, &map, &depth, &ids, &span_buf] {
            b.flush()?;
        }
        if let std::collections::hash_map::Entry::Vacant(e) = self.mesh_pipelines.entry(("view", 0)) {
            e.insert(ComputePipeline::new(&self.ctx, "mesh view", crate::shaders::MESH_VIEW, &[0, 1, 2, 3, 4, 5, 6], &[], (PUSH_WORDS * 4) as u32)?);
        }
        let pipeline = &self.mesh_pipelines[&("view", 0)];
        pipeline.bind(&[&screen, &attrs, &map, &depth, &ids, &out, &span_buf]);
        let (l, half) = s.light_and_half();
        let (l, half) = (cam.to_object(l), cam.to_object(half));
        let repeat = |w: Wrap| (w == Wrap::Repeat) as u32;
        let push = |pass: u32, count: u64, stride: u32| -> Vec<u8> {
            let mut words = vec![pass, size, count as u32, stride, normals.width, normals.height, repeat(wraps.0), repeat(wraps.1), object_space as u32, green_down as u32, cam.perspective as u32];
            let floats = [l.x, l.y, l.z, half.x, half.y, half.z, s.light_colour[0], s.light_colour[1], s.light_colour[2], s.albedo[0], s.albedo[1], s.albedo[2], s.ambient, s.specular, s.shininess];
            words.extend(floats.map(|v| (v as f32).to_bits()));
            debug_assert_eq!(words.len(), PUSH_WORDS);
            words.iter().flat_map(|w| w.to_ne_bytes()).collect()
        };
        let n_spans = spans.len() as u64;
        let ((sg, ss), (pg, ps)) = (linear_groups(n_spans), linear_groups(pixels));
        self.submitter.submit(|rec| {
            rec.dispatch(pipeline, &push(0, n_spans, ss), sg);
            rec.barrier();
            rec.dispatch(pipeline, &push(1, n_spans, ss), sg);
            rec.barrier();
            rec.dispatch(pipeline, &push(2, pixels, ps), pg);
        })?;
        let pixels = out.read_u32()?.into_iter().take(pixels as usize).map(u32::to_le_bytes).collect();
        Ok(Preview { width: size, height: size, pixels })
    }
}
