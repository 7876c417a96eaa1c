//! AO and curvature on the GPU (`glsl/ao.comp`, `glsl/curvature.comp`; their definitions and
//! f64 references are `math::ao` and `math::curvature`): whole-map passes beside the core bake,
//! run on a map held in memory.

use crate::bake::device::Gpu;
use crate::bake::passes::Shader;
use crate::error::{Error, Result};
use crate::math::ao::{self as ao_math, AoSettings};
use crate::math::curvature::CurvatureSettings;
use crate::shaders::{ao, curvature};
use crate::vk::{BufferSpec, MemoryUse};
use crate::vocab::{BakeSettings, GrayMap, Green, HeightField, NormalMap, Wrap};
use std::time::Duration;

/// Rows of one AO submission, so that no single dispatch runs for long on a real GPU.
const AO_BAND_ROWS: u32 = 256;

/// A pass's map with its GPU time, where the device has timestamps.
pub struct Timed {
    /// The map.
    pub map: GrayMap,
    /// GPU time of its dispatches.
    pub gpu: Option<Duration>,
}

/// The surface passes of a bake.
pub(super) struct SurfacePasses<'a> {
    /// The device and what it keeps.
    pub(super) gpu: &'a mut Gpu,
}

fn wrap_id(w: Wrap) -> u32 {
    match w {
        Wrap::Clamp => 0,
        Wrap::Repeat => 1,
        Wrap::Mirror => 2,
    }
}

/// Refuses what the surface passes do not define: a surface other than the tangent frame, or
/// a texture transform.
pub fn check_settings(settings: &BakeSettings) -> Result<()> {
    if !settings.surface.is_tangent() {
        return Err(Error::Usage("AO and curvature are of a tangent-space bake's surface, not a sphere or another frame".into()));
    }
    if !settings.uv.is_identity() {
        return Err(Error::Usage("AO and curvature are of the map's own surface: they take no texture transform".into()));
    }
    Ok(())
}

impl SurfacePasses<'_> {
    /// The AO of `field` baked with `settings` (see `math::ao`).
    pub(super) fn ao(&mut self, field: &HeightField, settings: &BakeSettings, s: &AoSettings) -> Result<Timed> {
        check_settings(settings)?;
        let (w, h) = (field.width(), field.height());
        let bytes = w as u64 * h as u64 * 4;
        let specs = [
            BufferSpec { size: bytes, usage: MemoryUse::Upload, name: "AO heights" },
            BufferSpec { size: bytes, usage: MemoryUse::Readback, name: "AO" },
        ];
        let [mut heights, mut out] = self.gpu.checked_group(&specs, &format!("AO of a {w}x{h} map holds it whole"))?;
        heights.as_f32_mut()[..field.texels().len()].copy_from_slice(field.texels());
        heights.flush()?;
        let mut spec = vec![(ao::KERNEL, settings.kernel as u32), (ao::HALO, settings.kernel.halo())];
        spec.extend(crate::bake::pipelines::kernel_constants(settings.kernel));
        let key = self.gpu.passes.ensure(&self.gpu.ctx, Shader::Ao, &spec)?;
        let pipeline = self.gpu.passes.get(&key)?;
        pipeline.bind(&[&heights, &out]);
        let (_, aspect) = ao_math::geometry(settings);
        let mut gpu = Some(Duration::ZERO);
        for row0 in (0..h).step_by(AO_BAND_ROWS as usize) {
            let rows = AO_BAND_ROWS.min(h - row0);
            let push = ao::Push {
                width: w,
                height: h,
                wrap_u: wrap_id(settings.wrap_u),
                wrap_v: wrap_id(settings.wrap_v),
                scale_x: settings.scale.x as f32,
                scale_y: settings.scale.y as f32,
                row_step: (1.0 / aspect) as f32,
                steps: s.steps(),
                directions: s.directions,
                row0,
            };
            let t = self.gpu.submitter.submit(|rec| rec.dispatch(pipeline, &push.words(), [w.div_ceil(8), rows.div_ceil(8), 1]))?;
            gpu = gpu.zip(t).map(|(a, b)| a + b);
        }
        let texels = out.read_f32()?[..field.texels().len()].to_vec();
        Ok(Timed { map: GrayMap { width: w, height: h, texels }, gpu })
    }

    /// The curvature of the surface whose tangent-space `normals` (with `green`) these are,
    /// rows `aspect` column texels apart, edges by `wraps` (see `math::curvature`).
    pub(super) fn curvature(
        &mut self,
        normals: &NormalMap,
        green: Green,
        aspect: f64,
        wraps: [Wrap; 2],
        s: &CurvatureSettings,
    ) -> Result<Timed> {
        let (w, h) = (normals.width, normals.height);
        let n = w as u64 * h as u64;
        let specs = [
            BufferSpec { size: n * 8, usage: MemoryUse::Upload, name: "curvature normals" },
            BufferSpec { size: n * 4, usage: MemoryUse::Readback, name: "curvature" },
        ];
        let [mut input, mut out] = self.gpu.checked_group(&specs, &format!("curvature of a {w}x{h} map holds it whole"))?;
        let flip = if green == Green::Down { -1.0 } else { 1.0 };
        for (dst, t) in input.as_f32_mut().chunks_exact_mut(2).zip(&normals.texels) {
            dst.copy_from_slice(&[t[0], flip * t[1]]);
        }
        input.flush()?;
        let key = self.gpu.passes.ensure(&self.gpu.ctx, Shader::Curvature, &[])?;
        let pipeline = self.gpu.passes.get(&key)?;
        pipeline.bind(&[&input, &out]);
        let push = curvature::Push {
            width: w,
            height: h,
            wrap_u: wrap_id(wraps[0]),
            wrap_v: wrap_id(wraps[1]),
            aspect: aspect as f32,
            r0: s.radius as f32,
        };
        let gpu = self.gpu.submitter.submit(|rec| rec.dispatch(pipeline, &push.words(), [w.div_ceil(8), h.div_ceil(8), 1]))?;
        let texels = out.read_f32()?[..n as usize].to_vec();
        Ok(Timed { map: GrayMap { width: w, height: h, texels }, gpu })
    }
}
