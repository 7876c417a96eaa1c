//! The transform solves, for a map without a mask whose sides have no prime factor above 7
//! (2048, 1920, 1000; not 1021), with no iteration (`glsl/integrate_spectrum.comp` has the formulas):
//! - **fourier**, both axes repeating: every channel of `math::integrate` is a periodic
//!   convolution, so the discrete Fourier transform diagonalises the normal equations. The two
//!   targets go in as one complex field; its forward FFT, the division by the symbols, the
//!   inverse FFT and the real part give the heights.
//! - **cosine**, both axes clamped and a 3 × 3 kernel: a one-texel clamp is the half-sample
//!   reflection, and the Nyquist channels read that reflection too on a clamped axis without a
//!   mask, so the normal equations are the cosine transform's (DCT-II). The right side Dᵀt
//!   (`glsl/integrate_grad.comp`'s adjoint), its DCT through one complex FFT (Makhoul's
//!   reordering), the division, the inverse DCT the same way, give the heights.
//!
//! On the device, in f32; the FFTs are Stockham stages of radix 8, 4 or 2, then 3, 5 and 7,
//! along the rows, then the columns (`glsl/integrate_fft.comp`). Each minimises exactly the objective the conjugate
//! gradients do (`run.rs`), so both give the same heights to f32 rounding.

use super::plan::{method, radices, Method, SolvePlan};
use super::run::{grad_spec, Solution};
use crate::bake::device::Gpu;
use crate::bake::passes::Shader;
use crate::error::{Error, Result};
use crate::math::integrate::{channels, edge_gathers, terms};
use crate::shaders::{integrate_fft as fft, integrate_grad as grad, integrate_spectrum as spectrum};
use crate::vk::pipeline::{ComputePipeline, DescriptorSets};
use crate::vk::{Buffer, BufferSpec, MemoryUse, Recording};
use crate::vocab::Wrap;
use std::time::Instant;

// integrate_spectrum.comp's modes.
const SOLVE: u32 = 0;
const REAL: u32 = 1;
const REORDER: u32 = 2;
const COSINE: u32 = 3;
const PRETWIDDLE: u32 = 4;
const UNREORDER: u32 = 5;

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

type Stage<'a> = (&'a ComputePipeline, DescriptorSets, usize, u32);

/// Records the FFT `stages` (one direction, X then Y), flipping `at` (0: the data is in the
/// first complex field, 1: in the second) after each.
fn record_stages(rec: &Recording<'_>, stages: &[Stage<'_>], at: &mut usize, w: u32, h: u32, y_twiddles: u32) {
    let mut p = [1u32, 1u32];
    for (pipeline, sets, axis, radix) in stages {
        let twiddle_offset = if *axis == 0 { 0 } else { y_twiddles };
        let push = fft::Push { width: w, height: h, p: p[*axis], twiddle_offset }.words();
        let (along, lines) = if *axis == 0 { (w, h) } else { (h, w) };
        let butterflies = along / radix;
        let groups = if *axis == 0 { [butterflies.div_ceil(64), lines, 1] } else { [lines.div_ceil(64), butterflies, 1] };
        rec.dispatch_at(pipeline, sets, *at, &push, groups);
        rec.barrier();
        *at ^= 1;
        p[*axis] *= radix;
    }
}

/// Solves `plan` (a transform [`Method`]) for the targets (B_u/S_x, B_v/S_y per texel).
pub(in crate::bake) fn solve(gpu: &mut Gpu, plan: &SolvePlan, targets: [&[f32]; 2]) -> Result<Solution> {
    let t_setup = Instant::now();
    let (w, h) = (plan.width, plan.height);
    let n = w as usize * h as usize;
    let cosine = plan.method == Method::Cosine;
    if targets.iter().any(|t| t.len() != n) || method(w, h, plan.kernel, plan.wraps, plan.masked) != Some(plan.method) {
        return Err(Error::Internal(format!("a {w}x{h} transform solve was handed {} and {} targets", targets[0].len(), targets[1].len())));
    }
    let missing = || Error::Internal(format!("a {w}x{h} transform solve has a side with a prime factor above 7"));
    let (x_radices, y_radices) = (radices(w).ok_or_else(missing)?, radices(h).ok_or_else(missing)?);
    let mut stage_keys = Vec::new();
    for inverse in 0..2u32 {
        for (axis, radices) in [&x_radices, &y_radices].into_iter().enumerate() {
            for &radix in radices {
                let spec = [(fft::RADIX, radix), (fft::AXIS, axis as u32), (fft::INVERSE, inverse)];
                stage_keys.push((gpu.passes.ensure(&gpu.ctx, Shader::IntegrateFft, &spec)?, axis, radix));
            }
        }
    }
    let modes: &[u32] = if cosine { &[REORDER, COSINE, PRETWIDDLE, UNREORDER] } else { &[SOLVE, REAL] };
    let mode_keys =
        modes.iter().map(|&m| gpu.passes.ensure(&gpu.ctx, Shader::IntegrateSpectrum, &[(spectrum::MODE, m)])).collect::<Result<Vec<_>>>()?;
    // The cosine solve's right side Dᵀt: the conjugate gradients' own pipelines for it, the
    // adjoint of the gradient channels (interior, edges).
    let grad_keys = if cosine {
        [1u32, 2].iter().map(|&mode| gpu.passes.ensure(&gpu.ctx, Shader::IntegrateGrad, &grad_spec(plan, mode, 2))).collect::<Result<Vec<_>>>()?
    } else {
        Vec::new()
    };

    let mut specs: Vec<BufferSpec> = plan.buffers.iter().map(|b| BufferSpec { size: b.bytes, usage: b.usage, name: b.name }).collect();
    let mut edge_texels = 0u32;
    let edge_words = if cosine {
        let bits = terms(w as usize, h as usize, plan.kernel, plan.wraps, None);
        let g = edge_gathers(w as usize, h as usize, plan.kernel, plan.wraps, false, &bits);
        edge_texels = g.texels.len() as u32;
        let words = g.words();
        specs.push(BufferSpec { size: words.len() as u64 * 4, usage: MemoryUse::Upload, name: "integrate edge gathers" });
        words
    } else {
        Vec::new()
    };
    let mut buffers = Buffer::group(&gpu.ctx, &specs, gpu.min_block())?.into_iter();
    let mut next = || buffers.next().ok_or_else(|| Error::Internal("the transform solve's buffers came back short".into()));
    // plan.rs FOURIER or COSINE: the two complex fields, the heights and the tables; then the
    // cosine solve's targets, its right side and the edge gathers.
    let (mut field, scratch, mut heights, mut table) = (next()?, next()?, next()?, next()?);
    let (pairs, offsets) = tables(plan);
    for (dst, v) in table.as_f32_mut().chunks_exact_mut(2).zip(&pairs) {
        dst.copy_from_slice(v);
    }
    table.flush()?;
    drop(pairs);
    let mut extra = None;
    if cosine {
        let (mut tx, mut ty, right) = (next()?, next()?, next()?);
        let mut edges = next()?;
        for (buffer, values) in [(&mut tx, targets[0]), (&mut ty, targets[1])] {
            buffer.as_f32_mut()[..n].copy_from_slice(values);
            buffer.flush()?;
        }
        edges.as_u32_mut()[..edge_words.len()].copy_from_slice(&edge_words);
        edges.flush()?;
        extra = Some((tx, ty, right, edges));
    } else {
        // The targets as one complex field, t_x + i t_y.
        for ((dst, x), y) in field.as_f32_mut()[..2 * n].chunks_exact_mut(2).zip(targets[0]).zip(targets[1]) {
            dst[0] = *x;
            dst[1] = *y;
        }
        field.flush()?;
    }
    drop(edge_words);

    // Each stage reads one of the two complex fields and writes the other: set 0 reads `field`,
    // set 1 `scratch`.
    let mut stages = Vec::with_capacity(stage_keys.len());
    for (key, axis, radix) in &stage_keys {
        let pipeline = gpu.passes.get(key)?;
        let sets = pipeline.sets(2, "integrate fft")?;
        sets.bind(0, &[&field, &scratch, &table]);
        sets.bind(1, &[&scratch, &field, &table]);
        stages.push((pipeline, sets, *axis, *radix));
    }
    // Each spectrum pass likewise, with its real field: the heights, or the cosine solve's right
    // side for everything before the last pass.
    let mut passes = Vec::with_capacity(mode_keys.len());
    for (key, &mode) in mode_keys.iter().zip(modes) {
        let pipeline = gpu.passes.get(key)?;
        let sets = pipeline.sets(2, "integrate spectrum")?;
        let real = match (&extra, mode) {
            (Some((_, _, right, _)), REORDER | COSINE | PRETWIDDLE) => right,
            _ => &heights,
        };
        sets.bind(0, &[&field, &scratch, &table, real]);
        sets.bind(1, &[&scratch, &field, &table, real]);
        passes.push((pipeline, sets));
    }
    let mut adjoint = Vec::new();
    if let Some((tx, ty, right, edges)) = &extra {
        for key in &grad_keys {
            let pipeline = gpu.passes.get(key)?;
            // The Nyquist channels and the terms are not read for the right side: any buffer binds
            // (the terms a read-only one, which the synchronization validation tracks as read).
            pipeline.bind(&[right, tx, ty, tx, ty, edges, edges]);
            adjoint.push(pipeline);
        }
    }
    let edge_groups = edge_texels.div_ceil(64).max(1);
    let setup = t_setup.elapsed();

    let t_solve = Instant::now();
    let half = stages.len() / 2;
    let texels = [w.div_ceil(8), h.div_ceil(8), 1];
    let push = spectrum::Push { width: w, height: h, symbols: offsets.symbols, shifts: offsets.shifts, halves: offsets.halves }.words();
    let gpu_time = gpu.submitter.submit(|rec| {
        let mut at = 0usize;
        let spectral = |rec: &Recording<'_>, k: usize, at: usize| {
            rec.dispatch_at(passes[k].0, &passes[k].1, at, &push, texels);
            rec.barrier();
        };
        if cosine {
            let clamp = crate::bake::pipelines::wrap_id(Wrap::Clamp);
            let grad_push = grad::Push { width: w, height: h, wrap_u: clamp, wrap_v: clamp }.words();
            rec.dispatch(adjoint[0], &grad_push, [w.div_ceil(8), h.div_ceil(8), 1]);
            rec.dispatch(adjoint[1], &grad_push, [edge_groups, 1, 1]);
            rec.barrier();
            // REORDER and PRETWIDDLE write the other complex field; COSINE and UNREORDER the
            // real one.
            spectral(rec, 0, at);
            at ^= 1;
            record_stages(rec, &stages[..half], &mut at, w, h, offsets.y_twiddles);
            spectral(rec, 1, at);
            spectral(rec, 2, at);
            at ^= 1;
            record_stages(rec, &stages[half..], &mut at, w, h, offsets.y_twiddles);
            spectral(rec, 3, at);
        } else {
            record_stages(rec, &stages[..half], &mut at, w, h, offsets.y_twiddles);
            spectral(rec, 0, at);
            at ^= 1;
            record_stages(rec, &stages[half..], &mut at, w, h, offsets.y_twiddles);
            spectral(rec, 1, at);
        }
    })?;
    crate::bake::progress::report(&mut gpu.progress, "height", 1, 1)?;
    let heights = heights.read_f32()?[..n].to_vec();
    Ok(Solution { heights, iterations: 0, relative_residual: None, gpu: gpu_time, setup, solve: t_solve.elapsed() })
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
                buffers: Vec::new(),
            };
            let (t, Offsets { symbols, shifts, .. }) = tables(&plan);
            let field: Vec<f64> = (0..w * h).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
            let applied = crate::math::integrate::apply(w, h, kernel, [Wrap::Repeat; 2], &field);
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
            let reference = crate::math::integrate::solve_reference(w, h, kernel, [Wrap::Repeat; 2], &[tx.clone(), ty.clone()], None);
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
