//! Offscreen views of a mesh lit by its baked normal map (`glsl/mesh_view.comp`): the
//! previews' lighting model (`math::shading`) on the mesh, orthographic or perspective.

use crate::bake::device::Gpu;
use crate::bake::mesh::{linear_groups, oct_pack, spans};
use crate::bake::device::passes::Shader;
use crate::bake::preview::{lit, Light, Preview};
use crate::error::Result;
use crate::math::mesh::Mesh;
use crate::math::shading::PreviewSettings;
use crate::shaders::mesh_view;
use crate::vk::{BufferSpec, MemoryUse};
use crate::vocab::NormalMap;
use crate::vocab::Wrap;
use crate::vocab::{BakeSettings, Green};
use glam::DVec3;

/// `glsl/mesh_view.comp`'s `PASS`: the nearest depth per pixel, the lowest triangle at it, then
/// the shading of the winner.
const DEPTH: u32 = 0;
const IDS: u32 = 1;
const SHADE: u32 = 2;

pub use crate::math::mesh::view::{Camera, MeshView};

/// The lit view of a mesh.
pub(in crate::bake) struct MeshPreview<'a> {
    /// The device and what it keeps.
    pub(in crate::bake) gpu: &'a mut Gpu,
}

impl MeshPreview<'_> {
    /// Renders `mesh` lit by `normals` (object space, or tangent space carried by the mesh's
    /// frames, `baked.green` applied), `s.size` pixels square, seen as `view` says; the map is
    /// sampled with `baked`'s edge rules. With `albedo` (linear RGBA, a texel of the map each)
    /// the surface takes its colour, sampled as the normals are, instead of `s`'s.
    #[allow(clippy::too_many_arguments)]
    pub(in crate::bake) fn render(
        &mut self,
        mesh: &Mesh,
        normals: &NormalMap,
        albedo: Option<&[[f32; 4]]>,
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
            BufferSpec { size: if albedo.is_some() { texels * 4 } else { 16 }, usage: MemoryUse::Upload, name: "view albedo map" },
        ];
        let what = format!("a {size}² view of {tris} triangles over a {}x{} map", normals.width, normals.height);
        let [mut screen, mut attrs, mut map, mut depth, mut ids, mut out, mut span_buf, mut albedo_buf] = self.gpu.checked_group(&specs, &what)?;
        if let Some(albedo) = albedo {
            let e = crate::math::mesh::carried::SrgbEncoder::new();
            for (dst, c) in albedo_buf.as_u32_mut().iter_mut().zip(albedo) {
                *dst = u32::from_le_bytes([e.code(c[0]), e.code(c[1]), e.code(c[2]), 255]);
            }
        }
        span_buf.as_u32_mut()[..4 * spans.len()].copy_from_slice(spans.as_flattened());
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
            *dst = if zero { crate::bake::mesh::EMPTY } else { oct_pack(*n) };
        }
        depth.as_u32_mut().fill(u32::MAX);
        ids.as_u32_mut().fill(u32::MAX);
        for b in [&screen, &attrs, &map, &depth, &ids, &span_buf, &albedo_buf] {
            b.flush()?;
        }
        let repeat = |w: Wrap| (w == Wrap::Repeat) as u32;
        let spec = |pass: u32| {
            [
                (mesh_view::PASS, pass),
                (mesh_view::REPEAT_U, repeat(wraps.0)),
                (mesh_view::REPEAT_V, repeat(wraps.1)),
                (mesh_view::SPACE, object_space as u32),
                (mesh_view::GREEN_DOWN, green_down as u32),
                (mesh_view::PERSPECTIVE, cam.perspective as u32),
                (mesh_view::ALBEDO, albedo.is_some() as u32),
            ]
        };
        let keys = [DEPTH, IDS, SHADE].map(|pass| self.gpu.passes.ensure(&self.gpu.ctx, Shader::MeshView, &spec(pass)));
        let [depth_pass, id_pass, shade_pass] = keys;
        let passes = [self.gpu.passes.get(&depth_pass?)?, self.gpu.passes.get(&id_pass?)?, self.gpu.passes.get(&shade_pass?)?];
        for pipeline in passes {
            pipeline.bind(&[&screen, &attrs, &map, &depth, &ids, &out, &span_buf, &albedo_buf]);
        }
        let (l, half) = s.light_and_half();
        let light = Light::new(s, cam.to_object(l), cam.to_object(half));
        let push = |count: u64, stride: u32| {
            lit!(
                mesh_view::Push { size: size, triangles: count as u32, row_stride: stride, map_w: normals.width, map_h: normals.height },
                light
            )
            .words()
        };
        let n_spans = spans.len() as u64;
        let ((sg, ss), (pg, ps)) = (linear_groups(n_spans), linear_groups(pixels));
        self.gpu.submitter.submit(|rec| {
            rec.dispatch(passes[0], &push(n_spans, ss), sg);
            rec.barrier();
            rec.dispatch(passes[1], &push(n_spans, ss), sg);
            rec.barrier();
            rec.dispatch(passes[2], &push(pixels, ps), pg);
        })?;
        let pixels = out.read_u32()?.into_iter().take(pixels as usize).map(u32::to_le_bytes).collect();
        Ok(Preview { width: size, height: size, pixels })
    }
}
