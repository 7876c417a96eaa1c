//! The benchmark's floor of a transfer's rays (`glsl/ray_probe.comp`): the rays a transfer
//! casts, made on the host, cast at the high mesh's acceleration structure, built as the pass
//! builds it (its triangles in Morton order), by a shader that does nothing else. Not part of a
//! bake.

use crate::bake::device::passes::Shader;
use crate::bake::device::Gpu;
use crate::bake::mesh::linear_groups;
use crate::error::Result;
use crate::math::mesh::transfer::{spatially_sorted, HighMesh};
use crate::shaders::ray_probe;
use crate::vk::accel::{build_instances, build_triangles, IDENTITY};
use crate::vk::{BufferSpec, MemoryUse};
use std::time::Duration;

/// Rays a dispatch at most.
const CHUNK: usize = 1 << 22;


/// The probe.
pub(in crate::bake) struct RayProbe<'a> {
    /// The device and what it keeps.
    pub(in crate::bake) gpu: &'a mut Gpu,
}

impl RayProbe<'_> {
    /// Casts `rays` (origin xyz and length, direction xyz and 0) at `high`, `repeats` times:
    /// the GPU time of each run (`None` without timestamps) and the rays that hit.
    pub(in crate::bake) fn run(&mut self, high: &HighMesh, rays: &[[f32; 8]], repeats: usize) -> Result<(Vec<Option<Duration>>, u64)> {
        let ctx = &self.gpu.ctx;
        let sorted = spatially_sorted(&high.positions, &high.indices);
        let (blas, _) = build_triangles(ctx, &high.positions, &sorted, "ray probe high mesh")?;
        let tlas = build_instances(ctx, &[(&blas, IDENTITY, 0)], "ray probe top level")?;
        let n = rays.len().clamp(1, CHUNK) as u64;
        let specs = [
            BufferSpec { size: n * 32, usage: MemoryUse::Upload, name: "ray probe rays" },
            BufferSpec { size: n * 4, usage: MemoryUse::Readback, name: "ray probe hits" },
        ];
        let [mut ray_buf, mut hit_buf] = self.gpu.checked_group(&specs, "the ray probe")?;
        let key = self.gpu.passes.ensure(&self.gpu.ctx, Shader::RayProbe, &[])?;
        let pipeline = self.gpu.passes.get(&key)?;
        pipeline.bind(&[&ray_buf, &hit_buf]);
        let [as_lo, as_hi] = tlas.address_words();
        let (mut times, mut hit) = (Vec::new(), 0u64);
        for k in 0..repeats.max(1) {
            let mut total = Some(Duration::ZERO);
            for chunk in rays.chunks(CHUNK) {
                ray_buf.as_f32_mut()[..8 * chunk.len()].copy_from_slice(chunk.as_flattened());
                ray_buf.flush()?;
                let (groups, stride) = linear_groups(chunk.len() as u64);
                let push = ray_probe::Push { count: chunk.len() as u32, row_stride: stride, as_lo, as_hi };
                let t = self.gpu.submitter.submit(|rec| rec.dispatch(pipeline, &push.words(), groups))?;
                total = total.zip(t).map(|(a, b)| a + b);
                if k == 0 {
                    hit += hit_buf.read_f32()?[..chunk.len()].iter().filter(|&&t| t >= 0.0).count() as u64;
                }
            }
            times.push(total);
        }
        drop((ray_buf, hit_buf, tlas, blas));
        Ok((times, hit))
    }
}
