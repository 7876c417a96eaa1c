//! Offscreen views of a mesh lit by its baked normal map (`glsl/mesh_view.comp`): the
//! previews' lighting model (`math::shading`) on the mesh, orthographic or perspective.

use super::baker::Baker;
use super::mesh::{linear_groups, oct_pack, spans};
use super::preview::Preview;
use crate::error::Result;
use crate::field::NormalMap;
use crate::math::mesh::Mesh;
use crate::math::shading::PreviewSettings;
use crate::math::Wrap;
use crate::settings::{BakeSettings, Green};
use crate::vk::pipeline::ComputePipeline;
use crate::vk::{BufferSpec, MemoryUse};
use glam::DVec3;

pub use crate::math::mesh::{Camera, MeshView, Projection};

const PUSH_WORDS: usize = 26;

impl Baker {
    /// Renders `mesh` lit by `normals` (object space, or tangent space carried by the mesh's
    /// frames, `baked.green` applied), `s.size` pixels square, seen as `view` says; the map is
    /// sampled with `baked`'s edge rules.
    pub fn preview_mesh(
        &mut self,
        mesh: &Mesh,
        normals: &NormalMap,
        object_space: bool,
        baked: &BakeSettings,
        s: &PreviewSettings,
        view: &MeshView,
    ) -> Result<Preview> {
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
        let mut group =
            self.checked_group(&specs, &format!("a {size}² view of {tris} triangles over a {}x{} map", normals.width, normals.height))?;
        let mut span_buf = group.pop().expect("seven buffers");
        span_buf.as_u32_mut()[..4 * spans.len()].copy_from_slice(spans.as_flattened());
        let mut out = group.pop().expect("seven buffers");
        let mut ids = group.pop().expect("seven buffers");
        let mut depth = group.pop().expect("seven buffers");
        let mut map = group.pop().expect("seven buffers");
        let mut attrs = group.pop().expect("seven buffers");
        let mut screen = group.pop().expect("seven buffers");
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
            e.insert(ComputePipeline::new(
                &self.ctx,
                "mesh view",
                crate::shaders::MESH_VIEW,
                &[0, 1, 2, 3, 4, 5, 6],
                &[],
                (PUSH_WORDS * 4) as u32,
            )?);
        }
        let pipeline = &self.mesh_pipelines[&("view", 0)];
        pipeline.bind(&[&screen, &attrs, &map, &depth, &ids, &out, &span_buf]);
        let (l, half) = s.light_and_half();
        let (l, half) = (cam.to_object(l), cam.to_object(half));
        let repeat = |w: Wrap| (w == Wrap::Repeat) as u32;
        let push = |pass: u32, count: u64, stride: u32| -> Vec<u32> {
            let mut words = vec![
                pass,
                size,
                count as u32,
                stride,
                normals.width,
                normals.height,
                repeat(wraps.0),
                repeat(wraps.1),
                object_space as u32,
                green_down as u32,
                cam.perspective as u32,
            ];
            let floats = [
                l.x,
                l.y,
                l.z,
                half.x,
                half.y,
                half.z,
                s.light_colour[0],
                s.light_colour[1],
                s.light_colour[2],
                s.albedo[0],
                s.albedo[1],
                s.albedo[2],
                s.ambient,
                s.specular,
                s.shininess,
            ];
            words.extend(floats.map(|v| (v as f32).to_bits()));
            debug_assert_eq!(words.len(), PUSH_WORDS);
            words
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
