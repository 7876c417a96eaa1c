//! Analytic height fields whose exact normals are known at every texel centre.

use crate::math::flat_normal;
use crate::vocab::Wrap;
use crate::vocab::{HeightField, SampleDepth};
use std::f64::consts::PI;

/// One analytic surface sampled at texel centres X = c, Y = −r (Y up), in texel units.
#[derive(Debug, Clone)]
pub struct AnalyticField {
    /// A short name for tables, e.g. `sin λ=32 45°`.
    pub name: String,
    /// Width and height in texels.
    pub size: u32,
    /// The edge rule under which the samples continue the surface.
    pub wrap: Wrap,
    /// Heights in texel units, row-major.
    pub heights: Vec<f64>,
    /// Exact unit normals at strength 1, row-major.
    pub exact: Vec<[f64; 3]>,
}

impl AnalyticField {
    fn new(name: String, size: u32, wrap: Wrap, f: impl Fn(f64, f64) -> (f64, f64, f64)) -> Self {
        let mut heights = Vec::with_capacity((size * size) as usize);
        let mut exact = Vec::with_capacity((size * size) as usize);
        for r in 0..size {
            for c in 0..size {
                let (h, gx, gy) = f(c as f64, -(r as f64));
                heights.push(h);
                exact.push(flat_normal(gx, gy));
            }
        }
        Self { name, size, wrap, heights, exact }
    }

    /// The field stored at `depth`: heights mapped to h ∈ [0, 1] (then quantized to 8 or 16 bits),
    /// and the strength that maps them back to texel units (the height range).
    pub fn quantized(&self, depth: SampleDepth) -> (HeightField, f64) {
        let lo = self.heights.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = self.heights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let range = if hi > lo { hi - lo } else { 1.0 };
        let q = |v: f64| -> f32 {
            let h = (v - lo) / range;
            match depth {
                SampleDepth::U8 => ((h * 255.0).round() / 255.0) as f32,
                SampleDepth::U16 => ((h * 65535.0).round() / 65535.0) as f32,
                SampleDepth::F32 => h as f32,
            }
        };
        let texels = self.heights.iter().map(|&v| q(v)).collect();
        (HeightField::new(self.size, self.size, texels, depth).expect("square field"), range)
    }
}

/// h = A·sin(kX)·cos(kY) with k = 2π/λ and A = tan(slope)/k, so the steepest slope is `slope_deg`.
pub fn sinusoid(size: u32, wavelength: f64, slope_deg: f64) -> AnalyticField {
    let k = 2.0 * PI / wavelength;
    let a = slope_deg.to_radians().tan() / k;
    AnalyticField::new(format!("sin λ={wavelength} {slope_deg}°"), size, Wrap::Repeat, |x, y| {
        let h = a * (k * x).sin() * (k * y).cos();
        (h, a * k * (k * x).cos() * (k * y).cos(), -a * k * (k * x).sin() * (k * y).sin())
    })
}

/// A Gaussian bump of width σ = size/10, steepest slope 45°.
pub fn gaussian(size: u32) -> AnalyticField {
    let s = size as f64 / 10.0;
    let a = s * 0.5f64.exp(); // max slope A/σ·e^(−1/2) = 1
    let (cx, cy) = (size as f64 / 2.0 - 0.5, -(size as f64 / 2.0 - 0.5));
    AnalyticField::new("gaussian".into(), size, Wrap::Clamp, |x, y| {
        let (dx, dy) = (x - cx, y - cy);
        let h = a * (-(dx * dx + dy * dy) / (2.0 * s * s)).exp();
        (h, -h * dx / (s * s), -h * dy / (s * s))
    })
}

/// A cone of slope 1 (45°) and radius size·0.3: slope discontinuities at its tip and rim. The tip
/// lies between texel centres.
pub fn cone(size: u32) -> AnalyticField {
    let radius = size as f64 * 0.3;
    let (cx, cy) = (size as f64 / 2.0 - 0.5, -(size as f64 / 2.0 - 0.5));
    AnalyticField::new("cone".into(), size, Wrap::Clamp, |x, y| {
        let (dx, dy) = (x - cx, y - cy);
        let d = (dx * dx + dy * dy).sqrt();
        if d < radius {
            (radius - d, -dx / d, -dy / d)
        } else {
            (0.0, 0.0, 0.0)
        }
    })
}

/// A one-texel-high cliff between columns size/2 − 1 and size/2: exactly flat at every texel
/// centre, so all error is the kernel smearing the edge.
pub fn step(size: u32) -> AnalyticField {
    let edge = size as f64 / 2.0 - 0.5;
    AnalyticField::new("step".into(), size, Wrap::Clamp, |x, _| (if x > edge { 1.0 } else { 0.0 }, 0.0, 0.0))
}

/// The report's set: sinusoids of λ = 4 … 128 at 45° and at 75°, a Gaussian, a cone, a step.
pub fn suite(size: u32) -> Vec<AnalyticField> {
    let mut fields = Vec::new();
    for slope in [45.0, 75.0] {
        for wavelength in [4.0, 8.0, 16.0, 32.0, 64.0, 128.0] {
            if size as f64 % wavelength == 0.0 {
                fields.push(sinusoid(size, wavelength, slope));
            }
        }
    }
    fields.push(gaussian(size));
    fields.push(cone(size));
    fields.push(step(size));
    fields
}

/// The closed-form surface height from normals is measured on (`tests/height.rs`, `report`,
/// `bench --height`), row-major: when `periodic`, sinusoids with whole periods on the map; else
/// a Gaussian bump and a sinusoid with no period on it. Heights within about ±1.25.
pub fn integration_surface(w: u32, h: u32, periodic: bool) -> Vec<f64> {
    let (fw, fh) = (w as f64, h as f64);
    let tau = std::f64::consts::TAU;
    (0..h)
        .flat_map(|r| {
            (0..w).map(move |c| {
                let (x, y) = (c as f64, r as f64);
                if periodic {
                    0.5 * (tau * 2.0 * x / fw).sin() * (tau * 3.0 * y / fh).cos() + 0.25 * (tau * 5.0 * (x / fw + y / fh)).sin()
                } else {
                    (-((x - 0.3 * fw).powi(2) + (y - 0.6 * fh).powi(2)) / (0.2 * fw).powi(2)).exp()
                        + 0.5 * (tau * 3.3 * x / fw + 1.0).sin() * (tau * 2.1 * y / fh).cos()
                }
            })
        })
        .collect()
}
