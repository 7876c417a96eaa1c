//! The transform solve, for a map without a mask that repeats along both axes and whose sides
//! are powers of two: there every channel of `math::integrate` is a periodic convolution, so
//! the discrete Fourier transform diagonalises the normal equations and solves them directly,
//! with no iteration (`glsl/integrate_spectrum.comp` has the formula). On the device, in f32:
//! the two targets as one complex field, its forward FFT (Stockham stages of radix 8, 4 or 2
//! along the rows, then the columns: `glsl/integrate_fft.comp`), the division by the symbols,
//! the inverse FFT, and the real part. It minimises exactly the objective the conjugate
//! gradients do (`run.rs`), so both give the same heights to f32 rounding.

use super::plan::SolvePlan;
use super::run::Solution;
use crate::bake::device::Gpu;
use crate::bake::passes::Shader;
use crate::error::{Error, Result};
use crate::math::integrate::channels;
use crate::shaders::{integrate_fft as fft, integrate_spectrum as spectrum};
use crate::vk::{Buffer, BufferSpec};
use std::time::Instant;

/// Rows of taps a channel's symbol table holds, dy = −2..=2 (math::integrate::REACH).
const ROWS: usize = 5;

/// Whether the transform solve applies to a `width` × `height` map: both sides powers of two,
/// both axes repeating and no mask.
pub fn applies(width: u32, height: u32, wraps: [crate::vocab::Wrap; 2], masked: bool) -> bool {
    use crate::vocab::Wrap;
    !masked && wraps == [Wrap::Repeat; 2] && width.is_power_of_two() && height.is_power_of_two()
}

/// The radices of the stages along an axis of `n` = 2^m texels: eights, then one four or two
/// for what is left.
pub fn radices(n: u32) -> Vec<u32> {
    let mut m = n.trailing_zeros();
    let mut out = Vec::new();
    while m >= 3 {
        out.push(8);
        m -= 3;
    }
    if m > 0 {
        out.push(1 << m);
    }
    out
}

/// The f32 tables the shaders read, as (re, im) pairs: the twiddles e^(−2πi t/N) of X then of
/// Y, each channel's symbol rows Σ w e^(iθx dx) per dy, and the shifts e^(iθy dy). Returns the
/// tables and the offsets (in pairs) of the Y twiddles, the symbols and the shifts.
pub fn tables(plan: &SolvePlan) -> (Vec<[f32; 2]>, [u32; 3]) {
    let (w, h) = (plan.width as usize, plan.height as usize);
    let tau = std::f64::consts::TAU;
    let turn = |a: f64| [a.cos() as f32, a.sin() as f32];
    let mut out: Vec<[f32; 2]> = (0..w).map(|t| turn(-tau * t as f64 / w as f64)).collect();
    let y_twiddles = out.len() as u32;
    out.extend((0..h).map(|t| turn(-tau * t as f64 / h as f64)));
    let symbols = out.len() as u32;
    for taps in channels(plan.kernel) {
        for dy in -2..=2 {
            for kx in 0..w {
                let theta = tau * kx as f64 / w as f64;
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
        out.extend((0..h).map(|ky| turn(tau * ky as f64 * dy as f64 / h as f64)));
    }
    debug_assert_eq!(out.len(), w + h + 4 * ROWS * w + ROWS * h);
    (out, [y_twiddles, symbols, shifts])
}

/// The number of (re, im) pairs [`tables`] holds for a `width` × `height` map.
pub fn table_pairs(width: u32, height: u32) -> u64 {
    let (w, h) = (width as u64, height as u64);
    w + h + 4 * ROWS as u64 * w + ROWS as u64 * h
}

/// Solves `plan` (one [`applies`] to) for the targets (B_u/S_x, B_v/S_y per texel).
pub(in crate::bake) fn solve(gpu: &mut Gpu, plan: &SolvePlan, targets: [&[f32]; 2]) -> Result<Solution> {
    let t_setup = Instant::now();
    let (w, h) = (plan.width, plan.height);
    let n = w as usize * h as usize;
    if targets.iter().any(|t| t.len() != n) || !applies(w, h, plan.wraps, plan.masked) {
        return Err(Error::Internal(format!("a {w}x{h} transform solve was handed {} and {} targets", targets[0].len(), targets[1].len())));
    }
    let (x_radices, y_radices) = (radices(w), radices(h));
    let mut stage_keys = Vec::new();
    for inverse in 0..2u32 {
        for (axis, radices) in [&x_radices, &y_radices].into_iter().enumerate() {
            for &radix in radices {
                let spec = [(fft::RADIX, radix), (fft::AXIS, axis as u32), (fft::INVERSE, inverse)];
                stage_keys.push((gpu.passes.ensure(&gpu.ctx, Shader::IntegrateFft, &spec)?, axis, radix));
            }
        }
    }
    let solve_key = gpu.passes.ensure(&gpu.ctx, Shader::IntegrateSpectrum, &[(spectrum::MODE, 0)])?;
    let real_key = gpu.passes.ensure(&gpu.ctx, Shader::IntegrateSpectrum, &[(spectrum::MODE, 1)])?;

    let specs: Vec<BufferSpec> = plan.buffers.iter().map(|b| BufferSpec { size: b.bytes, usage: b.usage, name: b.name }).collect();
    let mut buffers = Buffer::group(&gpu.ctx, &specs, gpu.min_block())?.into_iter();
    let mut next = || buffers.next().ok_or_else(|| Error::Internal("the transform solve's buffers came back short".into()));
    let (mut field, scratch, mut heights, mut table) = (next()?, next()?, next()?, next()?);
    // The targets as one complex field, t_x + i t_y.
    for ((dst, x), y) in field.as_f32_mut()[..2 * n].chunks_exact_mut(2).zip(targets[0]).zip(targets[1]) {
        dst[0] = *x;
        dst[1] = *y;
    }
    field.flush()?;
    let (pairs, [y_twiddles, symbols, shifts]) = tables(plan);
    for (dst, v) in table.as_f32_mut().chunks_exact_mut(2).zip(&pairs) {
        dst.copy_from_slice(v);
    }
    table.flush()?;
    drop(pairs);

    // Each stage reads one of the two fields and writes the other: set 0 reads `field`, set 1
    // `scratch`.
    let mut stages = Vec::with_capacity(stage_keys.len());
    for (key, axis, radix) in &stage_keys {
        let pipeline = gpu.passes.get(key)?;
        let sets = pipeline.sets(2, "integrate fft")?;
        sets.bind(0, &[&field, &scratch, &table]);
        sets.bind(1, &[&scratch, &field, &table]);
        stages.push((pipeline, sets, *axis, *radix));
    }
    let solve_pass = gpu.passes.get(&solve_key)?;
    let solve_sets = solve_pass.sets(2, "integrate spectrum")?;
    solve_sets.bind(0, &[&field, &scratch, &table, &heights]);
    solve_sets.bind(1, &[&scratch, &field, &table, &heights]);
    let real_pass = gpu.passes.get(&real_key)?;
    let real_sets = real_pass.sets(2, "integrate real part")?;
    real_sets.bind(0, &[&field, &scratch, &table, &heights]);
    real_sets.bind(1, &[&scratch, &field, &table, &heights]);
    let setup = t_setup.elapsed();

    let t_solve = Instant::now();
    let half = stages.len() / 2;
    let texels = [w.div_ceil(8), h.div_ceil(8), 1];
    let gpu_time = gpu.submitter.submit(|rec| {
        // Which field holds the data: 0 `field`, 1 `scratch`.
        let mut at = 0usize;
        let run = |stages: &[(&crate::vk::pipeline::ComputePipeline, crate::vk::pipeline::DescriptorSets, usize, u32)],
                       at: &mut usize| {
            let mut p = [1u32, 1u32];
            for (pipeline, sets, axis, radix) in stages {
                let twiddles = if *axis == 0 { 0 } else { y_twiddles };
                let push = fft::Push { width: w, height: h, p: p[*axis], twiddle_offset: twiddles }.words();
                let (along, lines) = if *axis == 0 { (w, h) } else { (h, w) };
                let butterflies = along / radix;
                let groups = if *axis == 0 { [butterflies.div_ceil(64), lines, 1] } else { [lines.div_ceil(64), butterflies, 1] };
                rec.dispatch_at(pipeline, sets, *at, &push, groups);
                rec.barrier();
                *at ^= 1;
                p[*axis] *= radix;
            }
        };
        run(&stages[..half], &mut at);
        let push = spectrum::Push { width: w, height: h, symbols, shifts }.words();
        rec.dispatch_at(solve_pass, &solve_sets, at, &push, texels);
        rec.barrier();
        at ^= 1;
        run(&stages[half..], &mut at);
        rec.dispatch_at(real_pass, &real_sets, at, &push, texels);
    })?;
    crate::bake::progress::report(&mut gpu.progress, "height", 1, 1)?;
    let heights = heights.read_f32()?[..n].to_vec();
    Ok(Solution { heights, iterations: 0, relative_residual: None, gpu: gpu_time, setup, solve: t_solve.elapsed() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_radices_multiply_to_the_side() {
        for m in 0..15u32 {
            let r = radices(1 << m);
            assert_eq!(r.iter().product::<u32>(), 1 << m, "{r:?}");
            assert!(r.iter().rev().skip(1).all(|&x| x == 8), "{r:?}");
        }
    }
}

#[cfg(test)]
mod symbol_tests {
    use super::*;
    use crate::vocab::{Kernel, Wrap};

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
                method: super::super::plan::Method::Fourier,
                buffers: Vec::new(),
            };
            let (t, [_, symbols, shifts]) = tables(&plan);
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
            for ch in 0..4 {
                for ky in 0..h {
                    for kx in 0..w {
                        let (mut sr, mut si) = (0.0f64, 0.0f64);
                        for dy in 0..5 {
                            let a = t[symbols as usize + (ch * 5 + dy) * w + kx];
                            let b = t[shifts as usize + dy * h + ky];
                            sr += a[0] as f64 * b[0] as f64 - a[1] as f64 * b[1] as f64;
                            si += a[0] as f64 * b[1] as f64 + a[1] as f64 * b[0] as f64;
                        }
                        let (fr, fi) = dft(&field, kx, ky);
                        let (ar, ai) = dft(&applied[ch], kx, ky);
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
                        let (mut sr, mut si) = (0.0f64, 0.0f64);
                        for dy in 0..5 {
                            let a = t[symbols as usize + (ch * 5 + dy) * w + kx];
                            let b = t[shifts as usize + dy * h + ky];
                            sr += a[0] as f64 * b[0] as f64 - a[1] as f64 * b[1] as f64;
                            si += a[0] as f64 * b[1] as f64 + a[1] as f64 * b[0] as f64;
                        }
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
