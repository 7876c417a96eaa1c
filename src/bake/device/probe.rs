//! The benchmark's roofline probe: the bake shader against a copy shader that moves the same
//! bytes (4 in, 12 out per texel) with the same texels per invocation, timed on the device by
//! timestamps. Not part of a bake.

use crate::bake::device::Gpu;
use crate::bake::device::passes::Shader;
use crate::bake::shader::pipelines::{create_pipeline, PipelineKey, Shape};
use crate::bake::plan::{Variant, WORKGROUP};
use crate::bake::shader::push::{FramePush, Push, ShaderScales};
use crate::error::Result;
use crate::shaders::copy;
use crate::vk::{Buffer, BufferSpec, MemoryUse};
use crate::vocab::BakeSettings;
use std::time::Duration;

/// Median GPU times of one `width` × `height` dispatch.
#[derive(Debug, Clone, Copy)]
pub struct Roofline {
    /// The normals bake (default settings: Sobel, tangent frame).
    pub bake: Duration,
    /// The copy shader.
    pub copy: Duration,
    /// The first bake dispatch, which on lavapipe includes compiling the shader.
    pub first_bake: Duration,
}

/// The roofline probe.
pub(in crate::bake) struct Probe<'a> {
    /// The device and what it keeps.
    pub(in crate::bake) gpu: &'a mut Gpu,
}

impl Probe<'_> {
    /// Times the bake and copy shaders on one `width` × `height` tile, `repeats` times each,
    /// in shader shape `shape` (the copy moves the same texels per invocation); `None` without
    /// timestamp support.
    pub(in crate::bake) fn roofline(&mut self, width: u32, height: u32, shape: Shape, repeats: usize) -> Result<Option<Roofline>> {
        let s = BakeSettings::default();
        let key = PipelineKey::new(Variant::Normals, &s, shape);
        let (texels, rows) = (key.texels, key.rows);
        let halo = s.kernel.halo();
        let (iw, ih) = ((width + 2 * halo) as u64, (height + 2 * halo) as u64);
        let mut buffers = Buffer::group(
            &self.gpu.ctx,
            &[
                BufferSpec { size: iw * ih * 4, usage: MemoryUse::Upload, name: "probe heights" },
                BufferSpec { size: width as u64 * height as u64 * 12, usage: MemoryUse::Readback, name: "probe normals" },
            ],
            self.gpu.min_block(),
        )?;
        for (i, h) in buffers[0].as_f32_mut().iter_mut().enumerate() {
            *h = ((i % 977) as f32 * 0.37).sin();
        }
        buffers[0].flush()?;
        let bake = create_pipeline(&self.gpu.ctx, key)?;
        let spec = [
            (copy::WORKGROUP_X, WORKGROUP[0]),
            (copy::WORKGROUP_Y, WORKGROUP[1]),
            (copy::HALO, halo),
            (copy::TEXELS, texels),
            (copy::ROWS, rows),
        ];
        let key = self.gpu.passes.ensure(&self.gpu.ctx, Shader::Copy, &spec)?;
        let copier = self.gpu.passes.get(&key)?;
        let refs: Vec<&Buffer> = buffers.iter().collect();
        bake.bind(&refs);
        copier.bind(&refs);
        let factors = ShaderScales::new(&s, width, height, 1.0);
        let push = Push {
            width,
            height,
            in_stride: width + 2 * halo,
            c: factors.c,
            tau: factors.tau,
            d: factors.d,
            origin: [0, 0],
            frame: FramePush::new(&s, width, height),
        }
        .words();
        let copy_push = copy::Push { width, height, in_stride: width + 2 * halo }.words();
        let groups = [width.div_ceil(WORKGROUP[0] * texels), height.div_ceil(WORKGROUP[1] * rows), 1];
        let Some(first_bake) = self.gpu.submitter.submit(|rec| rec.dispatch(&bake, &push, groups))? else {
            return Ok(None);
        };
        let _ = self.gpu.submitter.submit(|rec| rec.dispatch(copier, &copy_push, groups))?;
        let mut bakes = Vec::new();
        let mut copies = Vec::new();
        for _ in 0..repeats.max(1) {
            bakes.push(self.gpu.submitter.submit(|rec| rec.dispatch(&bake, &push, groups))?.unwrap_or_default());
            copies.push(self.gpu.submitter.submit(|rec| rec.dispatch(copier, &copy_push, groups))?.unwrap_or_default());
        }
        bakes.sort();
        copies.sort();
        Ok(Some(Roofline { bake: bakes[bakes.len() / 2], copy: copies[copies.len() / 2], first_bake }))
    }
}
