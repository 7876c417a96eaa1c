//! Height from normals: the least-squares inverse of the bake, and its f64 reference.
//!
//! A tangent-space normal n stands for the slopes (B_u, B_v) = (−n_x/n_z, −n_y/n_z) (n_z clamped
//! as layers clamp it, [`crate::math::layers::normal_slopes`]), and the bake made them as
//! B = S · D_K h, with D_K the kernel's discrete gradient under the map's edge rules
//! ([`crate::math::reference::gradient`]). The height whose bake is closest to the map minimises
//!
//! ```text
//! E(h) = Σ_texels |D_K h − B/S|²  +  λ Σ_texels (Q_x h)² + (Q_y h)²
//! ```
//!
//! The second term fixes the null space the kernels leave. Every central kernel's symbol
//! vanishes at Nyquist (Sobel, Prewitt and Scharr on the whole lines ω_x = π and ω_y = π), so
//! without it the checkerboard components of 8-bit noise would grow without bound. Q_x is the
//! fourth difference along X over 16, (h₋₂ − 4h₋₁ + 6h₀ − 4h₁ + h₂)/16, whose symbol
//! sin⁴(ω/2) is 1 at Nyquist and ω⁴/16 near 0: it moves a smooth map's height by a relative
//! λω⁶/16 or so, far below f32's rounding, and bounds the noise gain at Nyquist. Its weight and
//! its edge depend on the axis's edge rule:
//! - `repeat`: λ = [`REGULARIZATION`], at every texel, its taps wrapping;
//! - `clamp`, without a mask: λ = [`CLAMPED_REGULARIZATION`], at every texel, its taps past the
//!   edge reading the map reflected about the edge (texel −1 reads 0, −2 reads 1: the half-sample reflection,
//!   which a one-texel clamp agrees with). This is what makes a clamped map's normal equations
//!   the cosine transform's (`bake/integrate/dct.rs`). The reflection puts a kink at the edge
//!   wherever the surface has a slope there, which Q sees; the small λ keeps that from biasing
//!   the edge's slopes (λ = 4 moved a 192×160 map's re-bake by 0.044°, 1/64 by 0.001°);
//! - `mirror`, and `clamp` with a mask: λ = [`REGULARIZATION`], only where its five taps lie in
//!   the map (a term reaching past the edge would penalise the edge's slope itself). A mask's
//!   islands are solved by conjugate gradients alone, whose multigrid preconditioner does not
//!   see the Nyquist modes: with λ = 1/16 a 20×18 masked map did not reach 1e-6 in 200
//!   iterations.
//!
//! `forward` has no null space but the constant, and no λ.
//!
//! The constant is the null space left: the solver returns the zero-mean solution and the
//! caller shifts it so that its minimum is 0.
//!
//! Every term is a *channel*: a stencil of taps (dx, dy, weight) applied with the edge rules
//! wherever the channel is valid. The GPU (`glsl/integrate_grad.comp`) applies the channels
//! and their exact adjoint; [`solve_reference`] builds the normal equations from the same
//! channels in f64 and solves them directly.

use crate::vocab::{Kernel, Wrap};

/// λ, the weight of the Nyquist terms (see the module doc). Measured on 256² closed-form maps
/// (numpy, PCG with the same preconditioner): λ = 1 took 9–17 iterations to 1e-5, λ = 4 8–16,
/// λ = 16 17–29; the height error stayed below 7e-7 of the range for each.
pub const REGULARIZATION: f64 = 4.0;

/// λ along a clamped axis (see the module doc): small enough that the reflected edge moves the
/// slopes by less than the targets allow (numpy, 192×160 closed-form map: re-bake 0.001° with
/// 1/64, 0.003° with 1/16, 0.044° with 4), and still bounding the Nyquist gain at 1/(2√λ) = 4.
pub const CLAMPED_REGULARIZATION: f64 = 1.0 / 16.0;

/// How far any channel reaches from its texel, in texels, along either axis.
pub const REACH: i32 = 2;

/// The channels of the least-squares problem, in order: gx, gy, then (for kernels with a
/// near-null space) the two Nyquist terms.
pub const CHANNELS: usize = 4;

/// One tap of a channel: weight `w` on the texel `dx` columns right and `dy` rows down.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tap {
    /// Columns right.
    pub dx: i32,
    /// Rows down.
    pub dy: i32,
    /// Weight.
    pub w: f64,
}

/// The channels' stencils for `kernel` on a map with edge rules `wraps`: gx and gy exactly as the
/// bake weighs them (X right, Y up, so `gy` reads the row above with +), then Q_x and Q_y scaled
/// by each axis's √λ (empty for `forward`).
pub fn channels(kernel: Kernel, wraps: [Wrap; 2], masked: bool) -> [Vec<Tap>; CHANNELS] {
    let mut gx = Vec::new();
    let mut gy = Vec::new();
    let add = |v: &mut Vec<Tap>, dx: i32, dy: i32, w: f64| match v.iter_mut().find(|t| t.dx == dx && t.dy == dy) {
        Some(t) => t.w += w,
        None => v.push(Tap { dx, dy, w }),
    };
    match (kernel.difference_taps(), kernel.smoothing_weights()) {
        (Some((taps, divisor)), Some(weights)) => {
            let r = (weights.len() / 2) as i32;
            let norm = divisor * weights.iter().sum::<f64>();
            for (wd, d) in weights.iter().zip(-r..=r) {
                for (t, k) in taps.iter().zip(1..) {
                    let w = wd * t / norm;
                    add(&mut gx, k, d, w);
                    add(&mut gx, -k, d, -w);
                    add(&mut gy, d, -k, w);
                    add(&mut gy, d, k, -w);
                }
            }
        }
        _ => {
            gx = vec![Tap { dx: 1, dy: 0, w: 1.0 }, Tap { dx: 0, dy: 0, w: -1.0 }];
            gy = vec![Tap { dx: 0, dy: -1, w: 1.0 }, Tap { dx: 0, dy: 0, w: -1.0 }];
        }
    }
    let line = |wrap: Wrap, along: fn(i32) -> (i32, i32)| -> Vec<Tap> {
        match regularization(kernel, wrap, masked) {
            0.0 => Vec::new(),
            lambda => {
                let q = lambda.sqrt() / 16.0;
                [(-2, 1.0), (-1, -4.0), (0, 6.0), (1, -4.0), (2, 1.0)]
                    .iter()
                    .map(|&(d, w)| {
                        let (dx, dy) = along(d);
                        Tap { dx, dy, w: w * q }
                    })
                    .collect()
            }
        }
    };
    let (qx, qy) = (line(wraps[0], |d| (d, 0)), line(wraps[1], |d| (0, d)));
    [gx, gy, qx, qy]
}

/// λ for `kernel` along an axis with edge rule `wrap`: 0 for `forward` (no near-null space),
/// [`CLAMPED_REGULARIZATION`] on a clamped axis of a map without a mask, [`REGULARIZATION`]
/// otherwise.
pub fn regularization(kernel: Kernel, wrap: Wrap, masked: bool) -> f64 {
    match (kernel, wrap, masked) {
        (Kernel::Forward, _, _) => 0.0,
        (_, Wrap::Clamp, false) => CLAMPED_REGULARIZATION,
        _ => REGULARIZATION,
    }
}

/// The texel index `i` of an axis of `n` reads for a tap of channel `k`: the edge rule, but
/// on a clamped axis the Nyquist channels (k ≥ 2) read the half-sample reflection (see the
/// module doc).
pub fn resolve_tap(k: usize, i: i64, n: usize, wrap: Wrap) -> usize {
    if k >= 2 && wrap == Wrap::Clamp {
        let period = 2 * n as i64;
        let m = i.rem_euclid(period);
        (if m < n as i64 { m } else { period - 1 - m }) as usize
    } else {
        wrap.resolve(i, n)
    }
}

/// The texel (column, row) tap `t` of channel `k` at (c, r) reads ([`resolve_tap`]).
fn source(k: usize, t: &Tap, c: usize, r: usize, w: usize, h: usize, wraps: [Wrap; 2]) -> (usize, usize) {
    (resolve_tap(k, c as i64 + t.dx as i64, w, wraps[0]), resolve_tap(k, r as i64 + t.dy as i64, h, wraps[1]))
}

/// Whether channel `k` may have a term at texel (c, r) of a `w` × `h` map by the edge rules: gx
/// and gy everywhere (the bake's edge rules stand in past the edges), Q_x where its taps lie in
/// the map, or X repeats, or X is clamped and there is no mask; Q_y likewise along Y. A mask
/// takes more away ([`terms`]).
pub fn valid(k: usize, c: i64, r: i64, w: usize, h: usize, wraps: [Wrap; 2], masked: bool) -> bool {
    let inside = |i: i64, n: usize, wrap: Wrap| {
        wrap == Wrap::Repeat || (wrap == Wrap::Clamp && !masked) || (i >= REACH as i64 && i + (REACH as i64) < n as i64)
    };
    match k {
        0 | 1 => true,
        2 => inside(c, w, wraps[0]),
        _ => inside(r, h, wraps[1]),
    }
}

/// The per-texel target of each channel: (B_u/S_x, B_v/S_y, 0, 0).
pub fn targets(slopes: &[[f32; 2]], scale: [f64; 2]) -> [Vec<f64>; 2] {
    [slopes.iter().map(|s| s[0] as f64 / scale[0]).collect(), slopes.iter().map(|s| s[1] as f64 / scale[1]).collect()]
}

/// Which channels have a term at each texel, one bit per channel (bit k for channel k): where
/// [`valid`] says so and, with a `mask` (row-major, true inside), every tap of the term reads a
/// texel inside it, so that no slope across the mask's edge is used (a free boundary).
pub fn terms(w: usize, h: usize, kernel: Kernel, wraps: [Wrap; 2], mask: Option<&[bool]>) -> Vec<u32> {
    let chans = channels(kernel, wraps, mask.is_some());
    let mut out = vec![0u32; w * h];
    for r in 0..h {
        for c in 0..w {
            if mask.is_some_and(|m| !m[r * w + c]) {
                continue;
            }
            for (k, taps) in chans.iter().enumerate() {
                if taps.is_empty() || !valid(k, c as i64, r as i64, w, h, wraps, mask.is_some()) {
                    continue;
                }
                let inside = mask.is_none_or(|m| {
                    taps.iter().all(|t| {
                        let (cc, rr) = source(k, t, c, r, w, h, wraps);
                        m[rr * w + cc]
                    })
                });
                if inside {
                    out[r * w + c] |= 1 << k;
                }
            }
        }
    }
    out
}

/// The texels some term reads: the ones the slopes determine. (Inside a mask, a rim thinner
/// than the kernel may leave a texel no term reads; the solve leaves it where the
/// preconditioner's smoothing puts it, near its neighbours, and the direct solve at 0.)
pub fn determined(w: usize, h: usize, kernel: Kernel, wraps: [Wrap; 2], mask: Option<&[bool]>) -> Vec<bool> {
    let mut out = vec![false; w * h];
    for (row, _) in rows(w, h, kernel, wraps, &[vec![0.0; w * h], vec![0.0; w * h]], mask) {
        for (j, _) in row {
            out[j] = true;
        }
    }
    out
}

/// Texels this far from an edge are the adjoint's interior: each tap there has the one
/// preimage (c − dx, r − dy). (A mirrored index 2 past the edge reads texel 2, so 3.)
pub const INTERIOR: usize = REACH as usize + 1;

/// Whether texel (c, r) is outside the adjoint's interior.
pub fn is_edge(c: usize, r: usize, w: usize, h: usize) -> bool {
    c < INTERIOR || c + INTERIOR >= w || r < INTERIOR || r + INTERIOR >= h
}

/// The adjoint's gathers at the texels outside its interior, as a compressed sparse list:
/// texel `texels[t]` gathers, for each entry in `offsets[t]..offsets[t + 1]`, weight × channel
/// k at texel i, entries as (i, k, weight).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EdgeGathers {
    /// The edge texels, row-major order.
    pub texels: Vec<u32>,
    /// Each texel's first entry, and one past the last.
    pub offsets: Vec<u32>,
    /// (source texel, channel, weight).
    pub entries: Vec<(u32, u32, f32)>,
}

impl EdgeGathers {
    /// The words `glsl/integrate_grad.comp` reads: the count of texels and of entries, the
    /// offsets, the texels, each entry's source (channel << 30 | texel), then its weight's bits.
    pub fn words(&self) -> Vec<u32> {
        let mut words = vec![self.texels.len() as u32, self.entries.len() as u32];
        words.extend(&self.offsets);
        words.extend(&self.texels);
        words.extend(self.entries.iter().map(|&(i, k, _)| k << 30 | i));
        words.extend(self.entries.iter().map(|&(_, _, wt)| wt.to_bits()));
        words
    }
}

/// [`EdgeGathers`] of a map.
/// Only terms that exist (`bits`, [`terms`]) are listed; an entry appears once per tap whose
/// edge-resolved source is the texel, so a clamped edge gathers several taps of one term.
pub fn edge_gathers(w: usize, h: usize, kernel: Kernel, wraps: [Wrap; 2], masked: bool, bits: &[u32]) -> EdgeGathers {
    let chans = channels(kernel, wraps, masked);
    let mut lists: std::collections::BTreeMap<usize, Vec<(u32, u32, f32)>> = Default::default();
    let band = |n: usize| -> Vec<usize> {
        let mut v: Vec<usize> = (0..n.min(INTERIOR + REACH as usize + 1)).collect();
        v.extend(n.saturating_sub(INTERIOR + REACH as usize + 1)..n);
        v.sort_unstable();
        v.dedup();
        v
    };
    // A term at texel i reaches an edge texel only if i lies within REACH of the edge band, so
    // the sources scanned are the band widened by REACH, plus every row (column) of it.
    let (cols, rows) = (band(w), band(h));
    let mut visit = |c: usize, r: usize| {
        let i = r * w + c;
        for (k, taps) in chans.iter().enumerate() {
            if bits[i] & (1 << k) == 0 {
                continue;
            }
            for t in taps {
                let (cc, rr) = source(k, t, c, r, w, h, wraps);
                if is_edge(cc, rr, w, h) {
                    lists.entry(rr * w + cc).or_default().push((i as u32, k as u32, t.w as f32));
                }
            }
        }
    };
    for r in 0..h {
        if rows.binary_search(&r).is_ok() {
            (0..w).for_each(|c| visit(c, r));
        } else {
            cols.iter().for_each(|&c| visit(c, r));
        }
    }
    let mut texels = Vec::new();
    let mut offsets = vec![0u32];
    let mut entries = Vec::new();
    for r in 0..h {
        for c in 0..w {
            if is_edge(c, r, w, h) {
                texels.push((r * w + c) as u32);
                entries.extend(lists.remove(&(r * w + c)).unwrap_or_default());
                offsets.push(entries.len() as u32);
            }
        }
    }
    EdgeGathers { texels, offsets, entries }
}

/// The rows of the least-squares system: for each (channel, texel) with a term, its taps'
/// texel indices (edge rules applied, repeated indices summed) and weights, with the target.
fn rows(
    w: usize,
    h: usize,
    kernel: Kernel,
    wraps: [Wrap; 2],
    targets: &[Vec<f64>; 2],
    mask: Option<&[bool]>,
) -> Vec<(Vec<(usize, f64)>, f64)> {
    let chans = channels(kernel, wraps, mask.is_some());
    let bits = terms(w, h, kernel, wraps, mask);
    let mut out = Vec::new();
    for (k, taps) in chans.iter().enumerate() {
        for r in 0..h {
            for c in 0..w {
                if bits[r * w + c] & (1 << k) == 0 {
                    continue;
                }
                let mut row: Vec<(usize, f64)> = Vec::new();
                for t in taps {
                    let (cc, rr) = source(k, t, c, r, w, h, wraps);
                    let j = rr * w + cc;
                    match row.iter_mut().find(|(i, _)| *i == j) {
                        Some(e) => e.1 += t.w,
                        None => row.push((j, t.w)),
                    }
                }
                let target = if k < 2 { targets[k][r * w + c] } else { 0.0 };
                out.push((row, target));
            }
        }
    }
    out
}

/// Applies every channel to `heights` (row-major, `w` × `h`) where it has a term (no mask):
/// the residual's first half, D h.
pub fn apply(w: usize, h: usize, kernel: Kernel, wraps: [Wrap; 2], heights: &[f64]) -> [Vec<f64>; CHANNELS] {
    let chans = channels(kernel, wraps, false);
    let bits = terms(w, h, kernel, wraps, None);
    std::array::from_fn(|k| {
        let mut out = vec![0.0; w * h];
        for r in 0..h {
            for c in 0..w {
                if bits[r * w + c] & (1 << k) == 0 {
                    continue;
                }
                out[r * w + c] = chans[k]
                    .iter()
                    .map(|t| {
                        let (cc, rr) = source(k, t, c, r, w, h, wraps);
                        t.w * heights[rr * w + cc]
                    })
                    .sum();
            }
        }
        out
    })
}

/// The least-squares heights by a direct solve in f64 (the oracle the device is tested
/// against): the normal equations AᵀA h = Aᵀt, with a ridge of 1e-10 of the largest diagonal
/// entry so that the null space (the constant; with a mask, one per island and every texel
/// outside) comes out 0: each island's mean is 0, and every texel outside is 0. By Cholesky,
/// dense: for maps up to a few thousand texels.
pub fn solve_reference(w: usize, h: usize, kernel: Kernel, wraps: [Wrap; 2], targets: &[Vec<f64>; 2], mask: Option<&[bool]>) -> Vec<f64> {
    let n = w * h;
    let mut a = vec![0.0; n * n];
    let mut b = vec![0.0; n];
    for (row, t) in rows(w, h, kernel, wraps, targets, mask) {
        for &(i, wi) in &row {
            b[i] += wi * t;
            for &(j, wj) in &row {
                a[i * n + j] += wi * wj;
            }
        }
    }
    let ridge = 1e-10 * (0..n).map(|i| a[i * n + i]).fold(0.0, f64::max).max(1e-300);
    for i in 0..n {
        a[i * n + i] += ridge;
    }
    // Cholesky: a = L Lᵀ, L stored in the lower triangle.
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        let d = d.max(1e-300).sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    let mut y = b;
    for i in 0..n {
        for k in 0..i {
            y[i] -= a[i * n + k] * y[k];
        }
        y[i] /= a[i * n + i];
    }
    for i in (0..n).rev() {
        for k in i + 1..n {
            y[i] -= a[k * n + i] * y[k];
        }
        y[i] /= a[i * n + i];
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gradient_channels_are_the_bakes_kernel() {
        // On a plane h = 3c − 2r (rows down), every kernel reads gx = 3 and gy = +2 (Y up).
        let (w, h) = (9, 9);
        let heights: Vec<f64> = (0..w * h).map(|i| 3.0 * (i % w) as f64 - 2.0 * (i / w) as f64).collect();
        for kernel in Kernel::ALL {
            let d = apply(w, h, kernel, [Wrap::Clamp; 2], &heights);
            let centre = 4 * w + 4;
            assert!(
                (d[0][centre] - 3.0).abs() < 1e-12 && (d[1][centre] - 2.0).abs() < 1e-12,
                "{kernel}: {} {}",
                d[0][centre],
                d[1][centre]
            );
            // The Nyquist terms see nothing of a plane.
            assert!(d[2][centre].abs() < 1e-12 && d[3][centre].abs() < 1e-12);
        }
    }

    #[test]
    fn the_reference_inverts_an_exact_bake() {
        // Targets made by the channels themselves from a known height: the solve gives it back.
        for (kernel, wraps) in
            [(Kernel::Sobel, [Wrap::Clamp; 2]), (Kernel::Central4, [Wrap::Repeat, Wrap::Mirror]), (Kernel::Forward, [Wrap::Repeat; 2])]
        {
            // Periodic on the map, so that a repeating axis has no seam, flat at the half-sample
            // edges, so that a clamped axis's reflection has no kink for the Nyquist terms to
            // see, and smooth enough that they move it by less than 1e-4.
            let (w, h) = (24, 20);
            let tau = std::f64::consts::TAU;
            let wave = |i: usize, n: usize| (tau * (i as f64 + 0.5) / n as f64).cos();
            let truth: Vec<f64> = (0..w * h).map(|i| wave(i % w, w) + 0.5 * wave(i / w, h)).collect();
            let d = apply(w, h, kernel, wraps, &truth);
            let got = solve_reference(w, h, kernel, wraps, &[d[0].clone(), d[1].clone()], None);
            let mean = truth.iter().sum::<f64>() / truth.len() as f64;
            let err = got.iter().zip(&truth).map(|(g, t)| (g - (t - mean)).abs()).fold(0.0, f64::max);
            assert!(err < 1e-3, "{kernel} {wraps:?}: {err}");
        }
    }
}
