//! AO and curvature on the GPU (`glsl/ao_sweep.comp` and `ao_gather.comp`, `glsl/curvature.comp`; their definitions and
//! f64 references are `math::ao` and `math::curvature`): whole-map passes beside the core bake,
//! run on a map held in memory.

use crate::bake::device::Gpu;
use crate::bake::passes::Shader;
use crate::error::{Error, Result};
use crate::math::ao::{self as ao_math, AoSettings, Slice};
use crate::math::curvature::CurvatureSettings;
use crate::shaders::{ao_gather, ao_sweep, curvature};
use crate::vk::{BufferSpec, MemoryUse};
use crate::vocab::{BakeSettings, GrayMap, Green, HeightField, NormalMap, Wrap};
use std::time::Duration;

/// The most scratch one AO sweep dispatch keeps (its hulls): lines beyond it wait for the next.
const AO_SCRATCH_BYTES: u64 = 64 << 20;

/// `glsl/ao_gather.comp`'s steps.
const STEP_SLOPES: u32 = 0;
const STEP_SLICE: u32 = 1;
const STEP_LAST: u32 = 2;

/// The first line and the count of lines of slice `c` that cross a `w`×`h` map: line j meets
/// major index x at entry j − ⌊−slope·x⌋ (`glsl/ao_sweep.comp`), computed in f32 as the
/// shaders do, with one line to spare at each end.
fn lines_of(c: &Slice, w: u32, h: u32) -> (i32, u32) {
    let (major_n, minor_n) = if c.rows_major { (h, w) } else { (w, h) };
    let fl = |x: u32| (-(c.slope as f32) * x as f32).floor() as i32;
    let (a, b) = (fl(0), fl(major_n - 1));
    let first = a.min(b) - 1;
    let last = minor_n as i32 + a.max(b) + 1;
    (first, (last - first + 1) as u32)
}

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
    /// The AO of `field` baked with `settings` (see `math::ao`): per slice, two sweeps find
    /// every line's horizons (`glsl/ao_sweep.comp`) and a gather adds each texel's visibility
    /// (`glsl/ao_gather.comp`), so the cost grows with the map and the slices, not the radius.
    pub(super) fn ao(&mut self, field: &HeightField, settings: &BakeSettings, s: &AoSettings) -> Result<Timed> {
        check_settings(settings)?;
        let (w, h) = (field.width(), field.height());
        let texels = w as u64 * h as u64;
        let bytes = texels * 4;
        let entries = (w as u64 * (h as u64 + 1)).max(h as u64 * (w as u64 + 1));
        let (z_scale, aspect) = ao_math::geometry(settings);
        let slices: Vec<Slice> = (0..s.directions).map(|k| s.slice(k, aspect)).collect();
        let reach = slices.iter().map(|c| c.reach).max().unwrap_or(0);
        let stride = 6 * reach + 1;
        let lines_most = slices.iter().map(|c| lines_of(c, w, h).1).max().unwrap_or(1);
        let batch = (AO_SCRATCH_BYTES / (stride as u64 * 8)).clamp(1, lines_most as u64) as u32;
        let specs = [
            BufferSpec { size: bytes, usage: MemoryUse::Upload, name: "AO heights" },
            BufferSpec { size: entries * 4, usage: MemoryUse::Device, name: "AO horizons toward +major" },
            BufferSpec { size: entries * 4, usage: MemoryUse::Device, name: "AO horizons toward -major" },
            BufferSpec { size: bytes, usage: MemoryUse::Device, name: "AO slopes x" },
            BufferSpec { size: bytes, usage: MemoryUse::Device, name: "AO slopes y" },
            BufferSpec { size: bytes, usage: MemoryUse::Device, name: "AO sum" },
            BufferSpec { size: bytes, usage: MemoryUse::Readback, name: "AO" },
            BufferSpec { size: batch as u64 * stride as u64 * 8, usage: MemoryUse::Device, name: "AO sweep scratch" },
        ];
        let [mut heights, plus, minus, sx, sy, sum, mut out, scratch] =
            self.gpu.checked_group(&specs, &format!("AO of a {w}x{h} map holds it whole"))?;
        heights.as_f32_mut()[..field.texels().len()].copy_from_slice(field.texels());
        heights.flush()?;
        let mut spec = vec![(ao_gather::KERNEL, settings.kernel as u32), (ao_gather::HALO, settings.kernel.halo())];
        spec.extend(crate::bake::pipelines::kernel_constants(settings.kernel));
        let gather_key = self.gpu.passes.ensure(&self.gpu.ctx, Shader::AoGather, &spec)?;
        let sweep_key = self.gpu.passes.ensure(&self.gpu.ctx, Shader::AoSweep, &[])?;
        let gather = self.gpu.passes.get(&gather_key)?;
        let sweep = self.gpu.passes.get(&sweep_key)?;
        gather.bind(&[&heights, &plus, &minus, &sx, &sy, &sum, &out]);
        sweep.bind(&[&heights, &plus, &minus, &scratch]);
        let (wrap_u, wrap_v) = (wrap_id(settings.wrap_u), wrap_id(settings.wrap_v));
        let groups = [w.div_ceil(8), h.div_ceil(8), 1];
        let gather_push = |step: u32, c: Option<&Slice>| {
            let c = c.copied();
            ao_gather::Push {
                width: w,
                height: h,
                wrap_u,
                wrap_v,
                scale_x: settings.scale.x as f32,
                scale_y: settings.scale.y as f32,
                step,
                rows_major: c.is_some_and(|c| c.rows_major) as u32,
                slope: c.map_or(0.0, |c| c.slope as f32),
                plus_major: c.is_some_and(|c| c.major_sign > 0) as u32,
                horizons: c.is_some_and(|c| c.reach > 0) as u32,
                step_len: c.map_or(1.0, |c| c.step as f32),
                cos_phi: c.map_or(1.0, |c| c.cos as f32),
                sin_phi: c.map_or(0.0, |c| c.sin as f32),
                directions: s.directions,
            }
            .words()
        };
        let mut gpu = self.gpu.submitter.submit(|rec| rec.dispatch(gather, &gather_push(STEP_SLOPES, None), groups))?;
        for (k, c) in slices.iter().enumerate() {
            let (line0, lines) = lines_of(c, w, h);
            let last = k + 1 == slices.len();
            let t = self.gpu.submitter.submit(|rec| {
                if c.reach > 0 {
                    for toward in 0..2 {
                        for first in (0..lines).step_by(batch as usize) {
                            let push = ao_sweep::Push {
                                width: w,
                                height: h,
                                wrap_u,
                                wrap_v,
                                rows_major: c.rows_major as u32,
                                slope: c.slope as f32,
                                z_scale: z_scale as f32,
                                reach: c.reach,
                                toward,
                                line0: line0 + first as i32,
                                lines: batch.min(lines - first),
                            };
                            rec.dispatch(sweep, &push.words(), [batch.min(lines - first).div_ceil(64), 1, 1]);
                            rec.barrier();
                        }
                    }
                }
                rec.dispatch(gather, &gather_push(if last { STEP_LAST } else { STEP_SLICE }, Some(c)), groups);
            })?;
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
