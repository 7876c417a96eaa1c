//! AO and curvature on the GPU (`glsl/ao_sweep.comp`, `glsl/ao_gather.comp` and
//! `glsl/curvature.comp`; their definitions and f64 references are `math::ao` and
//! `math::curvature`): passes beside the core bake, run on a map held in memory, in row bands
//! (`bands.rs`) where the device cannot hold it at once.

mod bands;

use crate::bake::device::Gpu;
use crate::bake::device::passes::{PassKey, Shader};
use crate::bake::shader::pipelines::wrap_id;
use bands::{bands, run_bands};
use crate::error::{Error, Result};
use crate::math::ao::{self as ao_math, AoSettings, Slice};
use crate::math::curvature::CurvatureSettings;
use crate::shaders::{ao_gather, ao_sweep, curvature};
use crate::vk::{BufferSpec, MemoryUse};
use crate::vocab::{BakeSettings, GrayMap, Green, HeightField, NormalMap, Wrap};
use std::collections::HashMap;
use std::time::Duration;

/// The most scratch one AO sweep dispatch keeps (its hulls): lines beyond it wait for the next.
const AO_SCRATCH_BYTES: u64 = 64 << 20;

/// What one buffer of a group may take beyond its size, for its alignment.
const BUFFER_SLOP: u64 = 256;

/// `glsl/ao_gather.comp`'s steps.
const STEP_SLOPES: u32 = 0;
const STEP_SLICE: u32 = 1;

/// One AO band's run: its size, the map row of its row 0, its vertical edge rule (the map's for
/// the whole map, clamp for a band, whose halo holds everything its kept rows see), the slices
/// and the scratch the sweeps may keep.
struct AoRun<'a> {
    w: u32,
    h: u32,
    row0: i32,
    wrap_v: Wrap,
    slices: &'a [Slice],
    scratch: u64,
}

impl AoRun<'_> {
    /// The map's index of slice `c`'s major index 0: where the lines lie depends on it, so a
    /// band's lines are the whole map's.
    fn major0(&self, c: &Slice) -> i32 {
        if c.rows_major {
            self.row0
        } else {
            0
        }
    }
}

/// The first line and the count of lines of slice `c` that cross a `w`×`h` map whose major
/// index 0 is the map's `major0`: line j meets major index x at entry j − ⌊−slope·(x +
/// major0)⌋ (`glsl/ao_sweep.comp`), computed in f32 as the shaders do, with one line to spare
/// at each end.
fn lines_of(c: &Slice, w: u32, h: u32, major0: i32) -> (i32, u32) {
    let (major_n, minor_n) = if c.rows_major { (h, w) } else { (w, h) };
    let fl = |x: u32| (-(c.slope as f32) * (x as i32 + major0) as f32).floor() as i32;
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
    /// A map the device cannot hold at once runs in row bands with the radius as their halo.
    pub(super) fn ao(&mut self, field: &HeightField, settings: &BakeSettings, s: &AoSettings) -> Result<Timed> {
        check_settings(settings)?;
        let (w, h) = (field.width(), field.height());
        let (_, aspect) = ao_math::geometry(settings);
        let slices: Vec<Slice> = (0..s.directions).map(|k| s.slice(k, aspect)).collect();
        let budget = self.gpu.limits.memory_budget;
        let scratch = AO_SCRATCH_BYTES.min(budget / 4);
        // Per row: heights, two horizon entries, two slopes, the sum and the AO, 4 bytes each;
        // the horizons have a row more, and each of the 8 buffers may round up to its alignment.
        let by_range = (self.gpu.info().limits.max_storage_buffer_range / (4 * (w as u64 + 1))).saturating_sub(1);
        let fixed = scratch + 8 * (w as u64 + 1) + 8 * BUFFER_SLOP;
        let fit = by_range.min(budget.saturating_sub(fixed) / (28 * (w as u64 + 1))).min(u32::MAX as u64) as u32;
        // The rows the radius reaches, one more for the bilinear surface, and the kernel's.
        let halo = ((s.radius / aspect).ceil() as u32).saturating_add(settings.kernel.halo() + 2);
        let bands = bands(h, halo, fit, &format!("AO of radius {} on a {w}x{h} map", s.radius))?;
        let (texels, gpu) = run_bands(field.texels(), (w, h), 1, settings.wrap_v, bands, |heights, band, wrap_v| {
            let run = AoRun { w, h: band.rows, row0: band.first as i32, wrap_v, slices: &slices, scratch };
            self.ao_band(heights, settings, s, &run)
        })?;
        Ok(Timed { map: GrayMap { width: w, height: h, texels }, gpu })
    }

    /// The AO of one band of `run.h` rows of heights (all its rows; the caller keeps some).
    fn ao_band(&mut self, field: &[f32], settings: &BakeSettings, s: &AoSettings, run: &AoRun) -> Result<(Vec<f32>, Option<Duration>)> {
        let (w, h) = (run.w, run.h);
        let bytes = w as u64 * h as u64 * 4;
        let entries = (w as u64 * (h as u64 + 1)).max(h as u64 * (w as u64 + 1));
        let (z_scale, _) = ao_math::geometry(settings);
        let reach = run.slices.iter().map(|c| c.reach).max().unwrap_or(0);
        let stride = 6 * reach + 1;
        let lines_most = run.slices.iter().map(|c| lines_of(c, w, h, run.major0(c)).1).max().unwrap_or(1);
        let batch = (run.scratch / (stride as u64 * 8)).clamp(1, lines_most as u64) as u32;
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
            self.gpu.checked_group(&specs, &format!("AO of a band of {w}x{h} texels"))?;
        heights.as_f32_mut()[..field.len()].copy_from_slice(field);
        heights.flush()?;
        let (wrap_u, wrap_v) = (wrap_id(settings.wrap_u), wrap_id(run.wrap_v));
        // One gather pipeline per step and slice shape (`glsl/ao_gather.comp` says why), made
        // and bound once: the slopes' first, then each slice's.
        let mut by_shape: HashMap<(u32, bool, bool), PassKey> = HashMap::new();
        let mut gather_keys = Vec::with_capacity(run.slices.len() + 1);
        for c in std::iter::once(None).chain(run.slices.iter().map(Some)) {
            let shape = (
                if c.is_some() { STEP_SLICE } else { STEP_SLOPES },
                c.is_some_and(|c| c.rows_major),
                c.is_some_and(|c| c.reach > 0),
            );
            if let std::collections::hash_map::Entry::Vacant(e) = by_shape.entry(shape) {
                let mut spec = vec![(ao_gather::KERNEL, settings.kernel as u32), (ao_gather::HALO, settings.kernel.halo())];
                spec.extend(crate::bake::shader::pipelines::kernel_constants(settings.kernel));
                spec.extend([
                    (ao_gather::STEP, shape.0),
                    (ao_gather::WRAP_U, wrap_u),
                    (ao_gather::WRAP_V, wrap_v),
                    (ao_gather::ROWS_MAJOR, shape.1 as u32),
                    (ao_gather::HORIZONS, shape.2 as u32),
                ]);
                let key = self.gpu.passes.ensure(&self.gpu.ctx, Shader::AoGather, &spec)?;
                self.gpu.passes.get(&key)?.bind(&[&heights, &plus, &minus, &sx, &sy, &sum, &out]);
                e.insert(key);
            }
            gather_keys.push(by_shape[&shape].clone());
        }
        // The sweep pipelines by major axis, then way (`glsl/ao_sweep.comp`).
        let mut sweep_keys = Vec::with_capacity(4);
        for (rows, toward) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            let spec =
                [(ao_sweep::ROWS_MAJOR, rows), (ao_sweep::WRAP_U, wrap_u), (ao_sweep::WRAP_V, wrap_v), (ao_sweep::TOWARD, toward)];
            let key = self.gpu.passes.ensure(&self.gpu.ctx, Shader::AoSweep, &spec)?;
            self.gpu.passes.get(&key)?.bind(&[&heights, &plus, &minus, &scratch]);
            sweep_keys.push(key);
        }
        let groups = [w.div_ceil(8), h.div_ceil(8), 1];
        let gather_push = |c: Option<&Slice>, last: bool| {
            let c = c.copied();
            ao_gather::Push {
                width: w,
                height: h,
                scale_x: settings.scale.x as f32,
                scale_y: settings.scale.y as f32,
                slope: c.map_or(0.0, |c| c.slope as f32),
                major0: c.map_or(0, |c| run.major0(&c)),
                plus_major: c.is_some_and(|c| c.major_sign > 0) as u32,
                step_len: c.map_or(1.0, |c| c.step as f32),
                cos_phi: c.map_or(1.0, |c| c.cos as f32),
                sin_phi: c.map_or(0.0, |c| c.sin as f32),
                directions: s.directions,
                last: last as u32,
            }
            .words()
        };
        let slopes = self.gpu.passes.get(&gather_keys[0])?;
        let mut gpu = self.gpu.submitter.submit(|rec| rec.dispatch(slopes, &gather_push(None, false), groups))?;
        for (k, c) in run.slices.iter().enumerate() {
            let major0 = run.major0(c);
            let (line0, lines) = lines_of(c, w, h, major0);
            let gather = self.gpu.passes.get(&gather_keys[k + 1])?;
            let sweep = |toward: usize| self.gpu.passes.get(&sweep_keys[2 * c.rows_major as usize + toward]);
            let sweeps = [sweep(0)?, sweep(1)?];
            let last = k + 1 == run.slices.len();
            let t = self.gpu.submitter.submit(|rec| {
                if c.reach > 0 {
                    for sweep in sweeps {
                        for first in (0..lines).step_by(batch as usize) {
                            let push = ao_sweep::Push {
                                width: w,
                                height: h,
                                slope: c.slope as f32,
                                major0,
                                z_scale: z_scale as f32,
                                reach: c.reach,
                                line0: line0 + first as i32,
                                lines: batch.min(lines - first),
                            };
                            rec.dispatch(sweep, &push.words(), [batch.min(lines - first).div_ceil(64), 1, 1]);
                            rec.barrier();
                        }
                    }
                }
                rec.dispatch(gather, &gather_push(Some(c), last), groups);
            })?;
            gpu = gpu.zip(t).map(|(a, b)| a + b);
            crate::bake::progress::report(&mut self.gpu.progress, "ao", k as u64 + 1, run.slices.len() as u64)?;
        }
        Ok((out.read_f32()?[..field.len()].to_vec(), gpu))
    }

    /// The curvature of the surface whose tangent-space `normals` (with `green`) these are,
    /// rows `aspect` column texels apart, edges by `wraps` (see `math::curvature`), in row
    /// bands where the device cannot hold the map at once.
    pub(super) fn curvature(
        &mut self,
        normals: &NormalMap,
        green: Green,
        aspect: f64,
        wraps: [Wrap; 2],
        s: &CurvatureSettings,
    ) -> Result<Timed> {
        let (w, h) = (normals.width, normals.height);
        let flip = if green == Green::Down { -1.0 } else { 1.0 };
        let nxy: Vec<f32> = normals.texels.iter().flat_map(|t| [t[0], flip * t[1]]).collect();
        // Per row: (n_x, n_y) in, the curvature out.
        let by_range = self.gpu.info().limits.max_storage_buffer_range / (8 * w as u64);
        let fit = by_range.min(self.gpu.limits.memory_budget.saturating_sub(2 * BUFFER_SLOP) / (12 * w as u64)).min(u32::MAX as u64) as u32;
        let bands = bands(h, 2, fit, &format!("curvature of a {w}x{h} map"))?;
        let (texels, gpu) = run_bands(&nxy, (w, h), 2, wraps[1], bands, |input, band, wrap_v| {
            let push = curvature::Push { width: w, height: band.rows, aspect: aspect as f32, r0: s.radius as f32 };
            self.curvature_band(input, &push, [wrap_id(wraps[0]), wrap_id(wrap_v)])
        })?;
        Ok(Timed { map: GrayMap { width: w, height: h, texels }, gpu })
    }

    /// The curvature of one band's (n_x, n_y) pairs, `push` saying its size, with the edge
    /// rules' shader values `wraps`.
    fn curvature_band(&mut self, nxy: &[f32], push: &curvature::Push, wraps: [u32; 2]) -> Result<(Vec<f32>, Option<Duration>)> {
        let (w, h) = (push.width, push.height);
        let n = w as u64 * h as u64;
        let specs = [
            BufferSpec { size: n * 8, usage: MemoryUse::Upload, name: "curvature normals" },
            BufferSpec { size: n * 4, usage: MemoryUse::Readback, name: "curvature" },
        ];
        let [mut input, mut out] = self.gpu.checked_group(&specs, &format!("curvature of a band of {w}x{h} texels"))?;
        input.as_f32_mut()[..nxy.len()].copy_from_slice(nxy);
        input.flush()?;
        let spec = [(curvature::WRAP_U, wraps[0]), (curvature::WRAP_V, wraps[1])];
        let key = self.gpu.passes.ensure(&self.gpu.ctx, Shader::Curvature, &spec)?;
        let pipeline = self.gpu.passes.get(&key)?;
        pipeline.bind(&[&input, &out]);
        let gpu = self.gpu.submitter.submit(|rec| rec.dispatch(pipeline, &push.words(), [w.div_ceil(8), h.div_ceil(8), 1]))?;
        Ok((out.read_f32()?[..n as usize].to_vec(), gpu))
    }
}
