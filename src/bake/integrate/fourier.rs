//! The transform solves, for a map without a mask whose sides have no prime factor above 7
//! (2048, 1920, 1000; not 1021), with no iteration (`glsl/integrate_spectrum.comp` has the formulas):
//! - **fourier**, both axes repeating: every channel of `math::integrate` is a periodic
//!   convolution, so the discrete Fourier transform diagonalises the normal equations. The two
//!   targets go in as one complex field; its forward FFT, the division by the symbols, the
//!   inverse FFT and the real part give the heights.
//! - **cosine**, both axes clamped and a 3 × 3 kernel: a one-texel clamp is the half-sample
//!   reflection, and the Nyquist channels read that reflection too on a clamped axis without a
//!   mask, so the normal equations are the cosine transform's (DCT-II). The targets go in as
//!   one complex field too; the right side Dᵀt gathered from them (the spectrum shader's
//!   RIGHT), its DCT through one complex FFT (Makhoul's reordering), the division, the inverse
//!   DCT the same way, give the heights.
//!
//! On the device, in f32; the FFTs are Stockham stages of radix 8, 4 or 2, then 3, 5 and 7,
//! along the rows, then the columns (`glsl/integrate_fft.comp`), a band of lines at a time
//! through two scratch bands. The complex and the real field are split into up to four storage
//! buffers each (`plan::Parts`, `glsl/parts.glsl`). Each minimises exactly the objective the
//! conjugate gradients do (`run.rs`), so both give the same heights to f32 rounding.

use super::plan::{method, radices, Method, SolvePlan};
use super::run::Solution;
use crate::bake::device::Gpu;
use crate::bake::device::passes::Shader;
use crate::error::{Error, Result};
use crate::math::integrate::channels;
use crate::shaders::{integrate_fft as fft, integrate_spectrum as spectrum};
use crate::vk::pipeline::{ComputePipeline, DescriptorSets};
use crate::vk::commands::Copy as BufferCopy;
use crate::vk::{Buffer, BufferSpec, MemoryUse, Recording};
#[cfg(test)]
use crate::vocab::Wrap;
use std::time::Instant;

// integrate_spectrum.comp's modes.
const SOLVE: u32 = 0;
const REAL: u32 = 1;
const REORDER: u32 = 2;
const COSINE: u32 = 3;
const PRETWIDDLE: u32 = 4;
const UNREORDER: u32 = 5;
const RIGHT: u32 = 6;

/// Where each table starts in [`tables`], in (re, im) pairs.
#[derive(Debug, Clone, Copy)]
pub struct Offsets {
    /// The Y twiddles (the X twiddles are at 0).
    pub y_twiddles: u32,
    /// The channels' symbol rows.
    pub symbols: u32,
    /// The row shifts.
    pub shifts: u32,
    /// The half twiddles e^(−iπk/2N) of X then Y (cosine).
    pub halves: u32,
}

/// The f32 tables the shaders read, as (re, im) pairs: the FFT's twiddles e^(−2πi t/N) of X then
/// of Y; each channel's symbol rows Σ w e^(iθx dx) per dy and the shifts e^(iθy dy), at the
/// method's frequencies (θ = 2πk/N for fourier, πk/N for cosine); and the half twiddles.
pub fn tables(plan: &SolvePlan) -> (Vec<[f32; 2]>, Offsets) {
    let (w, h) = (plan.width as usize, plan.height as usize);
    let (tau, pi) = (std::f64::consts::TAU, std::f64::consts::PI);
    let turn = |a: f64| [a.cos() as f32, a.sin() as f32];
    let step = if plan.method == Method::Cosine { pi } else { tau };
    let mut out: Vec<[f32; 2]> = (0..w).map(|t| turn(-tau * t as f64 / w as f64)).collect();
    let y_twiddles = out.len() as u32;
    out.extend((0..h).map(|t| turn(-tau * t as f64 / h as f64)));
    let symbols = out.len() as u32;
    for taps in channels(plan.kernel, plan.wraps, false) {
        for dy in -2..=2 {
            for kx in 0..w {
                let theta = step * kx as f64 / w as f64;
                let (mut re, mut im) = (0.0f64, 0.0f64);
                for t in taps.iter().filter(|t| t.dy == dy) {
                    re += t.w * (theta * t.dx as f64).cos();
                    im += t.w * (theta * t.dx as f64).sin();
                }
                out.push([re as f32, im as f32]);
            }
        }
    }
    let shifts = out.len() as u32;
    for dy in -2..=2i32 {
        out.extend((0..h).map(|ky| turn(step * ky as f64 * dy as f64 / h as f64)));
    }
    let halves = out.len() as u32;
    out.extend((0..w).map(|k| turn(-pi * k as f64 / (2 * w) as f64)));
    out.extend((0..h).map(|k| turn(-pi * k as f64 / (2 * h) as f64)));
    debug_assert_eq!(out.len() as u64, super::plan::table_pairs(plan.width, plan.height));
    (out, Offsets { y_twiddles, symbols, shifts, halves })
}

/// What writes the targets of row r into its slice.
pub(in crate::bake) type TargetRows<'a> = dyn FnMut(u32, &mut [[f32; 2]]) -> Result<()> + 'a;

/// Where an FFT stage reads or writes: the field, or one of the two scratch bands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Place {
    Field = 0,
    A = 1,
    B = 2,
}

/// Where stage `s` of an axis's `count` stages reads and writes: the first reads the field, the
/// last writes it, and the stages between go from one scratch band to the other.
fn places(s: usize, count: usize) -> (Place, Place) {
    let src = if s == 0 { Place::Field } else if s % 2 == 1 { Place::A } else { Place::B };
    let dst = if s + 1 == count { Place::Field } else if s % 2 == 0 { Place::A } else { Place::B };
    (src, dst)
}

/// One FFT stage's pipeline (specialized for the parts of what it reads and writes) and its
/// descriptor set.
struct Stage<'a> {
    pipeline: &'a ComputePipeline,
    sets: DescriptorSets,
    radix: u32,
}

/// Records one direction's FFT along `axis` (0: the rows, 1: the columns) band by band: each
/// band's first stage reads the field, its last writes it, the stages between run through the
/// scratch bands, so no stage writes what another invocation of it reads.
fn record_axis(rec: &Recording<'_>, stages: &[Stage<'_>], axis: usize, plan: &SolvePlan, twiddle_offset: u32) {
    let (w, h) = (plan.width, plan.height);
    let (along, lines) = if axis == 0 { (w, h) } else { (h, w) };
    let per_band = ((plan.parts.scratch / along as u64).min(lines as u64) as u32).max(1);
    let mut line0 = 0;
    while line0 < lines {
        let band_lines = per_band.min(lines - line0);
        let mut p = 1u32;
        for (s, stage) in stages.iter().enumerate() {
            let (src, dst) = places(s, stages.len());
            let push = fft::Push {
                width: w,
                height: h,
                p,
                twiddle_offset,
                line0,
                band_lines,
                src_field: u32::from(src == Place::Field),
                dst_field: u32::from(dst == Place::Field),
            }
            .words();
            let butterflies = along / stage.radix;
            let groups = if axis == 0 { [butterflies.div_ceil(64), band_lines, 1] } else { [band_lines.div_ceil(64), butterflies, 1] };
            rec.dispatch_at(stage.pipeline, &stage.sets, 0, &push, groups);
            rec.barrier();
            p *= stage.radix;
        }
        line0 += band_lines;
    }
}

/// The stages' radices along an axis of `n`: at least two stages (a copy after a lone one), so
/// that the first reads the field and the last writes it.
fn axis_radices(n: u32) -> Option<Vec<u32>> {
    let mut r = radices(n)?;
    if r.len() == 1 {
        r.push(1);
    }
    Some(r)
}

/// Solves `plan` (a transform [`Method`]) for the targets (B_u/S_x, B_v/S_y per texel), which
/// `targets` writes a row at a time (row, its texels) straight into the field's buffers.
pub(in crate::bake) fn solve(
    gpu: &mut Gpu,
    plan: &SolvePlan,
    targets: &mut TargetRows<'_>,
) -> Result<Solution> {
    let t_setup = Instant::now();
    let (w, h) = (plan.width, plan.height);
    let n = w as u64 * h as u64;
    let cosine = plan.method == Method::Cosine;
    if method(w, h, plan.kernel, plan.wraps, plan.masked) != Some(plan.method) {
        return Err(Error::Internal(format!("a {w}x{h} solve by {} is no transform solve", plan.method.name())));
    }
    let missing = || Error::Internal(format!("a {w}x{h} transform solve has a side with a prime factor above 7"));
    let (x_radices, y_radices) = (axis_radices(w).ok_or_else(missing)?, axis_radices(h).ok_or_else(missing)?);
    let parts = plan.parts;
    // Per direction (forward, inverse) and axis, its stages' pipeline keys: the field's parts
    // where a stage reads or writes the field, one part for a scratch band.
    let parts_of = |p: Place| if p == Place::Field { parts.count } else { 1 };
    let mut stage_keys = Vec::new();
    for inverse in 0..2u32 {
        for (axis, radices) in [&x_radices, &y_radices].into_iter().enumerate() {
            let mut keys = Vec::new();
            for (s, &radix) in radices.iter().enumerate() {
                let (src, dst) = places(s, radices.len());
                let spec = [
                    (fft::RADIX, radix),
                    (fft::AXIS, axis as u32),
                    (fft::INVERSE, inverse),
                    (fft::PART_SHIFT, parts.shift),
                    (fft::SRC_PARTS, parts_of(src)),
                    (fft::DST_PARTS, parts_of(dst)),
                ];
                keys.push((gpu.passes.ensure(&gpu.ctx, Shader::IntegrateFft, &spec)?, radix, src, dst));
            }
            stage_keys.push(keys);
        }
    }
    let modes: &[u32] = if cosine { &[RIGHT, REORDER, COSINE, PRETWIDDLE, UNREORDER] } else { &[SOLVE, REAL] };
    let mut mode_keys = Vec::new();
    for &mode in modes {
        let mut spec = vec![(spectrum::MODE, mode), (spectrum::KERNEL, plan.kernel as u32), (spectrum::HALO, plan.kernel.halo())];
        spec.extend(crate::bake::shader::pipelines::kernel_constants(plan.kernel));
        spec.extend([(spectrum::PART_SHIFT, parts.shift), (spectrum::PARTS, parts.count)]);
        mode_keys.push(gpu.passes.ensure(&gpu.ctx, Shader::IntegrateSpectrum, &spec)?);
    }

    let specs: Vec<BufferSpec> = plan.buffers.iter().map(|b| BufferSpec { size: b.bytes, usage: b.usage, name: b.name }).collect();
    let mut buffers = Buffer::group(&gpu.ctx, &specs, gpu.min_block())?;
    let count = parts.count as usize;
    // The staging path's fields are device-local (plan.rs), with host copies after the rest.
    let staging = plan.buffers[0].usage == MemoryUse::Device;
    if buffers.len() != 2 * count + 3 + if staging { 2 * count } else { 0 } {
        return Err(Error::Internal("the transform solve's buffers came back short".into()));
    }
    // plan.rs: the complex field's parts, the real field's, TRANSFORM's scratch bands and
    // tables, then on the staging path the host copies of both fields' parts.
    let mut host = if staging { buffers.split_off(2 * count + 3) } else { Vec::new() };
    let mut rest = buffers.split_off(2 * count);
    let mut table = rest.pop().ok_or_else(|| Error::Internal("no tables".into()))?;
    let (pairs, offsets) = tables(plan);
    for (dst, v) in table.as_f32_mut().chunks_exact_mut(2).zip(&pairs) {
        dst.copy_from_slice(v);
    }
    table.flush()?;
    drop(pairs);
    let mut real = buffers.split_off(count);
    let mut field = buffers;
    let mut host_real = host.split_off(host.len() / 2);
    write_targets(if staging { &mut host } else { &mut field }, parts.shift, w, h, targets)?;

    let (field4, real4) = (four(&field), four(&real));
    let (scratch_a, scratch_b) = (&rest[0], &rest[1]);
    let place = |p: Place| -> [&Buffer; 4] {
        match p {
            Place::Field => field4,
            Place::A => [scratch_a; 4],
            Place::B => [scratch_b; 4],
        }
    };
    let mut stages: Vec<Vec<Stage<'_>>> = Vec::new();
    for keys in &stage_keys {
        let mut axis = Vec::new();
        for (key, radix, src, dst) in keys {
            let pipeline = gpu.passes.get(key)?;
            let sets = pipeline.sets(1, "integrate fft")?;
            let bound: Vec<&Buffer> = place(*src).into_iter().chain(place(*dst)).chain([&table]).collect();
            sets.bind(0, &bound);
            axis.push(Stage { pipeline, sets, radix: *radix });
        }
        stages.push(axis);
    }
    let mut passes = Vec::with_capacity(mode_keys.len());
    for key in &mode_keys {
        let pipeline = gpu.passes.get(key)?;
        let bound: Vec<&Buffer> = field4.into_iter().chain([&table]).chain(real4).collect();
        pipeline.bind(&bound);
        passes.push(pipeline);
    }
    let setup = t_setup.elapsed();

    let t_solve = Instant::now();
    let push = spectrum::Push { width: w, height: h, symbols: offsets.symbols, shifts: offsets.shifts, halves: offsets.halves }.words();
    // On the staging path the targets are copied up before the passes, the heights down after.
    let upload: Vec<BufferCopy<'_>> = host.iter().zip(&field).map(|(src, dst)| BufferCopy { src, dst }).collect();
    let readback: Vec<BufferCopy<'_>> = real.iter().zip(&host_real).map(|(src, dst)| BufferCopy { src, dst }).collect();
    gpu.submitter.start_staged(0, &upload, &readback, |rec| {
        let spectral = |rec: &Recording<'_>, k: usize| {
            rec.dispatch(passes[k], &push, [w.div_ceil(64), h, 1]);
            rec.barrier();
        };
        let fft = |rec: &Recording<'_>, inverse: usize| {
            record_axis(rec, &stages[2 * inverse], 0, plan, 0);
            record_axis(rec, &stages[2 * inverse + 1], 1, plan, offsets.y_twiddles);
        };
        if cosine {
            // RIGHT, REORDER; the DCT; COSINE, PRETWIDDLE; the inverse; UNREORDER.
            spectral(rec, 0);
            spectral(rec, 1);
            fft(rec, 0);
            spectral(rec, 2);
            spectral(rec, 3);
            fft(rec, 1);
            spectral(rec, 4);
        } else {
            fft(rec, 0);
            spectral(rec, 0);
            fft(rec, 1);
            spectral(rec, 1);
        }
    })?;
    let gpu_time = gpu.submitter.wait(0)?;
    drop((upload, readback));
    crate::bake::progress::report(&mut gpu.progress, "height", 1, 1)?;
    drop((stages, passes));
    drop((field, rest, host));
    let mut heights = Vec::with_capacity(n as usize);
    for (k, part) in if staging { &mut host_real } else { &mut real }.iter_mut().enumerate() {
        let count = parts.texels(k as u32, n) as usize;
        heights.extend_from_slice(&part.read_f32()?[..count]);
    }
    Ok(Solution { heights, iterations: 0, relative_residual: None, gpu: gpu_time, setup, solve: t_solve.elapsed() })
}

/// The four bindings of a parted field: its parts, then the first again (never read past the
/// last part).
fn four(parts: &[Buffer]) -> [&Buffer; 4] {
    std::array::from_fn(|k| &parts[if k < parts.len() { k } else { 0 }])
}

/// Writes the targets, a row at a time from `targets`, into the complex field's parts as
/// t_x + i t_y (a row may run on into the next part).
fn write_targets(
    field: &mut [Buffer],
    shift: u32,
    w: u32,
    h: u32,
    targets: &mut TargetRows<'_>,
) -> Result<()> {
    let part = 1usize << shift;
    let mut row = vec![[0.0f32; 2]; w as usize];
    for r in 0..h {
        targets(r, &mut row)?;
        let mut at = r as usize * w as usize;
        let mut from = 0usize;
        while from < row.len() {
            let (k, o) = (at >> shift, at & (part - 1));
            let take = (part - o).min(row.len() - from);
            let dst = &mut field[k].as_f32_mut()[2 * o..2 * (o + take)];
            for (d, t) in dst.chunks_exact_mut(2).zip(&row[from..from + take]) {
                d.copy_from_slice(t);
            }
            from += take;
            at += take;
        }
    }
    for part in field.iter() {
        part.flush()?;
    }
    Ok(())
}

#[cfg(test)]
mod symbol_tests {
    use super::*;
    use crate::vocab::Kernel;

    /// Each channel's symbol from [`tables`] times the DFT of a field is the DFT of the channel
    /// applied to it (a naive f64 DFT).
    #[test]
    fn the_symbols_are_the_channels_transforms() {
        let (w, h) = (8usize, 4usize);
        for kernel in Kernel::ALL {
            let plan = SolvePlan {
                width: w as u32,
                height: h as u32,
                kernel,
                wraps: [Wrap::Repeat; 2],
                levels: Vec::new(),
                masked: false,
                method: Method::Fourier,
                parts: crate::bake::integrate::plan::Parts::WHOLE,
                buffers: Vec::new(),
            };
            let (t, Offsets { symbols, shifts, .. }) = tables(&plan);
            let field: Vec<f64> = (0..w * h).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
            let applied = crate::math::integrate::solve::apply(w, h, kernel, [Wrap::Repeat; 2], &field);
            let tau = std::f64::consts::TAU;
            let dft = |v: &[f64], kx: usize, ky: usize| -> (f64, f64) {
                let (mut re, mut im) = (0.0, 0.0);
                for r in 0..h {
                    for c in 0..w {
                        let a = -tau * (kx * c) as f64 / w as f64 - tau * (ky * r) as f64 / h as f64;
                        re += v[r * w + c] * a.cos();
                        im += v[r * w + c] * a.sin();
                    }
                }
                (re, im)
            };
            // Channel ch's symbol at (kx, ky), from the tables as the shader sums it.
            let symbol = |ch: usize, kx: usize, ky: usize| -> (f64, f64) {
                let (mut sr, mut si) = (0.0f64, 0.0f64);
                for dy in 0..5 {
                    let a = t[symbols as usize + (ch * 5 + dy) * w + kx];
                    let b = t[shifts as usize + dy * h + ky];
                    sr += a[0] as f64 * b[0] as f64 - a[1] as f64 * b[1] as f64;
                    si += a[0] as f64 * b[1] as f64 + a[1] as f64 * b[0] as f64;
                }
                (sr, si)
            };
            for (ch, channel) in applied.iter().enumerate() {
                for ky in 0..h {
                    for kx in 0..w {
                        let (sr, si) = symbol(ch, kx, ky);
                        let (fr, fi) = dft(&field, kx, ky);
                        let (ar, ai) = dft(channel, kx, ky);
                        let (pr, pi) = (sr * fr - si * fi, sr * fi + si * fr);
                        assert!((pr - ar).abs() < 1e-3 && (pi - ai).abs() < 1e-3, "{kernel} channel {ch} at ({kx}, {ky}): {pr},{pi} against {ar},{ai}");
                    }
                }
            }
            // The formula against the direct solve.
            let tx: Vec<f64> = (0..w * h).map(|i| ((i * 31) % 7) as f64 * 0.1 - 0.3).collect();
            let ty: Vec<f64> = (0..w * h).map(|i| ((i * 17) % 5) as f64 * 0.1 - 0.2).collect();
            let reference = crate::math::integrate::solve::solve_reference(w, h, kernel, [Wrap::Repeat; 2], &[tx.clone(), ty.clone()], None);
            let mut spec = vec![(0.0f64, 0.0f64); w * h];
            for ky in 0..h {
                for kx in 0..w {
                    let (mut num_r, mut num_i, mut den) = (0.0, 0.0, 0.0);
                    for ch in 0..4 {
                        let (sr, si) = symbol(ch, kx, ky);
                        den += sr * sr + si * si;
                        if ch < 2 {
                            let (fr, fi) = dft(if ch == 0 { &tx } else { &ty }, kx, ky);
                            num_r += sr * fr + si * fi;
                            num_i += sr * fi - si * fr;
                        }
                    }
                    spec[ky * w + kx] = if den > 1e-12 { (num_r / den, num_i / den) } else { (0.0, 0.0) };
                }
            }
            for r in 0..h {
                for c in 0..w {
                    let mut v = 0.0;
                    for ky in 0..h {
                        for kx in 0..w {
                            let a = tau * (kx * c) as f64 / w as f64 + tau * (ky * r) as f64 / h as f64;
                            v += spec[ky * w + kx].0 * a.cos() - spec[ky * w + kx].1 * a.sin();
                        }
                    }
                    v /= (w * h) as f64;
                    assert!((v - reference[r * w + c]).abs() < 1e-6, "{kernel} texel ({c}, {r}): {v} against {}", reference[r * w + c]);
                }
            }
        }
    }
}
