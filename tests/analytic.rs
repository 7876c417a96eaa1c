//! Analytic surfaces with known gradients: each kernel's error against the exact normals is its
//! known truncation error, and shrinks at the kernel's order as the wavelength grows.

mod common;

use bumpbake::{BakeSettings, Green, HeightField, Kernel, Outputs, SampleDepth, Scale, Wrap};
use common::{angle_deg, assert_no_validation_messages, baker, widen};
use std::f64::consts::PI;

/// h = A sin(kX) cos(kY) on texel centres X = c, Y = −r, with A = 1/k so the steepest slope is
/// 45° at strength 1. Returns the field and the exact normals.
fn sinusoid(size: u32, wavelength: f64) -> (HeightField, Vec<[f64; 3]>, f64) {
    let k = 2.0 * PI / wavelength;
    let a = 1.0 / k;
    let h = |x: f64, y: f64| a * (k * x).sin() * (k * y).cos();
    let field = HeightField::from_fn(size, size, SampleDepth::F32, |c, r| h(c as f64, -(r as f64)) as f32);
    let mut exact = Vec::new();
    for r in 0..size {
        for c in 0..size {
            let (x, y) = (c as f64, -(r as f64));
            let gx = a * k * (k * x).cos() * (k * y).cos();
            let gy = -a * k * (k * x).sin() * (k * y).sin();
            exact.push(bumpbake::math::flat_normal(gx, gy));
        }
    }
    (field, exact, k)
}

/// The largest angle (radians) by which the kernel's gradient can miss the exact one on this
/// surface. A central kernel with difference taps t_j (D = Σ t_j (h_j − h_−j)) and smoothing
/// weights w_d measures exactly F·∇h, with F = (Σ 2 t_j sin(jk) / k)·(Σ w_d cos(dk) / Σ w_d), so
/// |Δ∇h| ≤ A·k·|1 − F|; for the forward difference Taylor's remainder bounds each component by
/// A·k²/2. Angles between normals of the plane z = 1 are at most the distance between the
/// gradients (strength 1). The taps are written out here, independently of the library's tables.
fn truncation_bound(kernel: Kernel, k: f64) -> f64 {
    let a = 1.0 / k;
    let (taps, weights): (&[f64], &[f64]) = match kernel {
        Kernel::Forward => return 2f64.sqrt() * a * k * k / 2.0,
        Kernel::Central => (&[0.5], &[1.0]),
        Kernel::Prewitt => (&[0.5], &[1.0, 1.0, 1.0]),
        Kernel::Sobel => (&[0.5], &[1.0, 2.0, 1.0]),
        Kernel::Scharr => (&[0.5], &[3.0, 10.0, 3.0]),
        Kernel::Central4 => (&[8.0 / 12.0, -1.0 / 12.0], &[1.0]),
        Kernel::Smooth5 => (&[8.0 / 12.0, -1.0 / 12.0], &[1.0, 4.0, 6.0, 4.0, 1.0]),
    };
    let diff: f64 = taps.iter().zip(1..).map(|(t, j)| 2.0 * t * (j as f64 * k).sin()).sum::<f64>() / k;
    let r = (weights.len() / 2) as i64;
    let smooth = weights.iter().zip(-r..=r).map(|(w, d)| w * (d as f64 * k).cos()).sum::<f64>() / weights.iter().sum::<f64>();
    a * k * (1.0 - diff * smooth).abs()
}

#[test]
fn each_kernel_lands_within_its_truncation_error_and_converges_at_its_order() {
    let Some(mut baker) = baker() else { return };
    for kernel in Kernel::ALL {
        let mut errors = Vec::new();
        for wavelength in [16.0, 32.0] {
            // Wavelengths divide the size, so repeat makes the field exactly periodic.
            let (field, exact, k) = sinusoid(64, wavelength);
            let s = BakeSettings {
                kernel,
                wrap_u: Wrap::Repeat,
                wrap_v: Wrap::Repeat,
                scale: Scale::strength(1.0),
                green: Green::Up,
                ..Default::default()
            };
            let baked = baker.bake(&field, &s, Outputs::NORMALS).unwrap().into_normals().unwrap();
            let worst = baked.texels.iter().zip(&exact).map(|(g, e)| angle_deg(widen(*g), *e)).fold(0.0, f64::max);
            let bound = truncation_bound(kernel, k).to_degrees();
            assert!(worst <= bound + 1e-3, "{kernel} λ={wavelength}: {worst}° exceeds its truncation bound {bound}°");
            // The error is the kernel's, not noise: it is a sizeable share of the bound.
            assert!(worst >= 0.3 * bound, "{kernel} λ={wavelength}: {worst}° is suspiciously far below {bound}°");
            eprintln!("{kernel} λ={wavelength}: max error {worst:.4}°, bound {bound:.4}°");
            errors.push(worst);
        }
        let ratio = errors[0] / errors[1];
        // Forward is first order; central4 fourth order; the rest second order (smooth5's
        // binomial smoothing is itself a second-order error on this surface).
        let (lo, hi) = match kernel {
            Kernel::Forward => (1.5, 2.6),
            Kernel::Central4 => (12.0, 20.0),
            _ => (3.3, 4.6),
        };
        assert!((lo..hi).contains(&ratio), "{kernel}: doubling λ cut the error by {ratio}, expected {lo}..{hi}");
    }
    assert_no_validation_messages(&baker);
}

#[test]
fn a_white_bump_leans_outward_in_the_opengl_and_directx_conventions() {
    let Some(mut baker) = baker() else { return };
    // A Gaussian bump centred on texel (16, 16).
    let field = HeightField::from_fn(33, 33, SampleDepth::F32, |c, r| {
        let d2 = (c as f64 - 16.0).powi(2) + (r as f64 - 16.0).powi(2);
        (-d2 / 40.0).exp() as f32
    });
    for green in [Green::Up, Green::Down] {
        let s = BakeSettings { green, scale: Scale::strength(4.0), ..BakeSettings::default() };
        let n = baker.bake(&field, &s, Outputs::NORMALS).unwrap().into_normals().unwrap();
        let at = |c: usize, r: usize| n.texels[r * 33 + c];
        assert!(at(22, 16)[0] > 0.1, "right flank leans right");
        assert!(at(10, 16)[0] < -0.1, "left flank leans left");
        let up = if green == Green::Up { 1.0 } else { -1.0 };
        assert!(at(16, 10)[1] * up > 0.1, "upper flank ({green:?})");
        assert!(at(16, 22)[1] * up < -0.1, "lower flank ({green:?})");
        assert!((at(16, 16)[2] - 1.0).abs() < 1e-6, "the top is flat");
    }
    assert_no_validation_messages(&baker);
}
