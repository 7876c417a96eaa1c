//! Gradient kernels. Each estimates gx = dh/dX and gy = dh/dY at a texel centre, with X to the
//! right (growing column c) and Y up (shrinking row r), in height units per texel.
//!
//! The 3×3 kernels are a central difference across one axis, smoothed along the other with row
//! weights (w₋₁, w₀, w₁), and normalized by 2·Σw so that every kernel reports the same slope on a
//! smooth surface:
//!
//! ```text
//! gx = Σ_d w_d · (h[r+d][c+1] − h[r+d][c−1]) / (2·Σw)
//! gy = Σ_d w_d · (h[r−1][c+d] − h[r+1][c+d]) / (2·Σw)
//! ```
//!
//! | kernel  | weights   | divisor |
//! |---------|-----------|---------|
//! | central | 0, 1, 0   | 2       |
//! | prewitt | 1, 1, 1   | 6       |
//! | sobel   | 1, 2, 1   | 8       |
//! | scharr  | 3, 10, 3  | 32      |
//!
//! `forward` is the simple one-sided difference of the course notes:
//! `gx = h[r][c+1] − h[r][c]`, `gy = h[r−1][c] − h[r][c]`.
//!
//! Beyond 3×3, two fourth-order kernels read two texels each side:
//!
//! | kernel   | difference along the axis                   | smoothing across | divisor |
//! |----------|---------------------------------------------|------------------|---------|
//! | central4 | (−h₂ + 8h₁ − 8h₋₁ + h₋₂) / 12               | none             | 1       |
//! | smooth5  | the same                                    | 1, 4, 6, 4, 1    | 16      |
//!
//! In general `gx = Σ_d w_d · D(h[r+d][·]) / Σw`, with D the kernel's one-dimensional difference
//! at column c and w its smoothing weights; gy is the same with rows and columns swapped (and
//! Y up).

use crate::vocab::Kernel;

/// The kernels' definitions: the taps and weights of the module doc's tables.
impl Kernel {
    /// The one-dimensional difference as integer antisymmetric taps and their divisor:
    /// `D(h) = Σ_k t_k (h[k] − h[−k]) / divisor` for k = 1, 2, …; `None` for `forward`, which is
    /// one-sided.
    ///
    /// Taps and weights are integers so that the GPU and the reference sum exact numerators and
    /// divide once: where a gradient cancels to exactly zero (a symmetric or Nyquist pattern),
    /// it stays exactly zero instead of becoming rounding noise that a large strength would
    /// magnify into a tilt.
    pub fn difference_taps(self) -> Option<(&'static [f64], f64)> {
        match self {
            Kernel::Forward => None,
            Kernel::Central | Kernel::Prewitt | Kernel::Sobel | Kernel::Scharr => Some((&[1.0], 2.0)),
            Kernel::Central4 | Kernel::Smooth5 => Some((&[8.0, -1.0], 12.0)),
        }
    }

    /// Cross-axis smoothing weights, centred (w₋ᵣ … w₀ … wᵣ), not normalized; `None` for
    /// `forward`.
    pub fn smoothing_weights(self) -> Option<&'static [f64]> {
        match self {
            Kernel::Forward => None,
            Kernel::Central | Kernel::Central4 => Some(&[1.0]),
            Kernel::Prewitt => Some(&[1.0, 1.0, 1.0]),
            Kernel::Sobel => Some(&[1.0, 2.0, 1.0]),
            Kernel::Scharr => Some(&[3.0, 10.0, 3.0]),
            Kernel::Smooth5 => Some(&[1.0, 4.0, 6.0, 4.0, 1.0]),
        }
    }

    /// The kernel's exact response to a sinusoid of angular frequency `k` (radians per texel)
    /// along its axis and along the other: the measured gradient of
    /// h = sin(kX)·cos(kY) is F · ∇h for the central kernels. `None` for `forward`, whose
    /// response is off centre and so not a real factor.
    pub fn sinusoid_response(self, k: f64) -> Option<f64> {
        let (taps, divisor) = self.difference_taps()?;
        let w = self.smoothing_weights()?;
        let diff: f64 = taps.iter().enumerate().map(|(i, t)| 2.0 * t * ((i + 1) as f64 * k).sin()).sum::<f64>() / (divisor * k);
        let r = (w.len() / 2) as i64;
        let smooth: f64 = w.iter().zip(-r..=r).map(|(wd, d)| wd * (d as f64 * k).cos()).sum::<f64>() / w.iter().sum::<f64>();
        Some(diff * smooth)
    }
}

#[cfg(test)]
mod tests {
    use super::Kernel;

    #[test]
    fn every_kernel_reports_unit_slope_on_a_smooth_surface() {
        // As k → 0 the response F → 1: the normalization the module doc promises.
        for kernel in Kernel::ALL.into_iter().filter(|&k| k != Kernel::Forward) {
            let f = kernel.sinusoid_response(1e-4).unwrap();
            assert!((f - 1.0).abs() < 1e-7, "{kernel}: {f}");
        }
    }

    #[test]
    fn fourth_order_kernels_converge_faster() {
        let k = 2.0 * std::f64::consts::PI / 16.0;
        let err = |kernel: Kernel| (1.0 - kernel.sinusoid_response(k).unwrap()).abs();
        assert!(err(Kernel::Central4) < err(Kernel::Central) / 10.0);
        // Halving k divides a fourth-order error by about 16.
        let e2 = (1.0 - Kernel::Central4.sinusoid_response(k / 2.0).unwrap()).abs();
        assert!((14.0..18.0).contains(&(err(Kernel::Central4) / e2)));
    }
}
