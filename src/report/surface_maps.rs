//! The report's AO and curvature tables, error against run time: the device's AO with D slices
//! against the f64 horizon march with D = 256 on a rough periodic surface, and curvature of a closed-form surface against its
//! exact κ, for each kernel; GPU time per megatexel from the timestamps.

use crate::error::{Error, Result};
use crate::math::ao::AoSettings;
use crate::math::curvature::CurvatureSettings;
use crate::vocab::{HeightField, SampleDepth};
use crate::{BakeSettings, Baker, Kernel, Outputs, Scale, Wrap};
use serde::Serialize;
use std::f64::consts::TAU;

/// The slices of the AO rows, and of their reference.
pub const AO_DIRECTIONS: [u32; 5] = [4, 8, 16, 32, 64];
/// The reference's slices.
pub const AO_REFERENCE: u32 = 256;
/// The AO radius of every row, texels.
pub const AO_RADIUS: f64 = 32.0;

/// One AO row.
#[derive(Debug, Clone, Serialize)]
pub struct AoRow {
    /// Slices.
    pub directions: u32,
    /// Mean absolute difference from the reference.
    pub mean_abs: f64,
    /// GPU ms per megatexel, where the device has timestamps.
    pub gpu_ms_per_mpx: Option<f64>,
}

/// One curvature row.
#[derive(Debug, Clone, Serialize)]
pub struct CurvatureRow {
    /// The kernel of the normals.
    pub kernel: Kernel,
    /// Mean absolute error of κ·r₀ (r₀ = 8) against the exact κ.
    pub mean_abs: f64,
    /// GPU ms per megatexel, where the device has timestamps.
    pub gpu_ms_per_mpx: Option<f64>,
}

/// Both tables.
#[derive(Debug, Clone, Serialize)]
pub struct SurfaceMapsReport {
    /// The maps' side.
    pub size: u32,
    /// The AO surface's mean AO with the reference's slices.
    pub mean_ao: f64,
    /// AO, one row per slice count.
    pub ao: Vec<AoRow>,
    /// Curvature, one row per kernel.
    pub curvature: Vec<CurvatureRow>,
}

/// z = Σ a·sin(2π(k_x·c/w + k_y·r/h) + p) over `waves` (a, k_x, k_y, p), periodic on a `w` × `h`
/// map, and its derivatives in columns and rows: [z, z_c, z_r, z_cc, z_rr, z_cr].
pub fn sine_sum(c: f64, r: f64, (w, h): (u32, u32), waves: &[(f64, f64, f64, f64)]) -> [f64; 6] {
    let mut d = [0.0; 6];
    for &(a, kx, ky, p) in waves {
        let (wx, wy) = (TAU * kx / w as f64, TAU * ky / h as f64);
        let (s, co) = (wx * c + wy * r + p).sin_cos();
        d[0] += a * s;
        d[1] += a * wx * co;
        d[2] += a * wy * co;
        d[3] -= a * wx * wx * s;
        d[4] -= a * wy * wy * s;
        d[5] -= a * wx * wy * s;
    }
    d
}

/// The exact mean curvature κ = −½ ∇·(∇z/√(1+|∇z|²)) from z's derivatives as [`sine_sum`] gives
/// them (the formula is the same with Y up: each term has an even number of row derivatives).
pub fn exact_kappa(d: [f64; 6]) -> f64 {
    let g = 1.0 + d[1] * d[1] + d[2] * d[2];
    -((1.0 + d[2] * d[2]) * d[3] - 2.0 * d[1] * d[2] * d[5] + (1.0 + d[1] * d[1]) * d[4]) / (2.0 * g.powf(1.5))
}

/// The report's surface on an `n`² map: five waves, `amplitude` texels for the first.
fn waves(c: f64, r: f64, n: u32, amplitude: f64) -> [f64; 6] {
    let waves = [(1.0, 1.0, 0.0, 0.3), (0.5, 0.0, 2.0, 1.1), (0.25, 2.0, 3.0, 2.0), (0.12, 5.0, -4.0, 0.7), (0.06, 9.0, 7.0, 1.9)];
    sine_sum(c, r, (n, n), &waves.map(|(a, kx, ky, p)| (a * amplitude, kx, ky, p)))
}

fn field(n: u32, amplitude: f64) -> Result<HeightField> {
    let texels = (0..n * n).map(|i| waves((i % n) as f64, (i / n) as f64, n, amplitude)[0] as f32).collect();
    HeightField::new(n, n, texels, SampleDepth::F32).ok_or_else(|| Error::Usage(format!("a {n}x{n} surface is empty")))
}

/// Runs both tables on `size`² surfaces.
pub fn run(baker: &mut Baker, size: u32, mut progress: impl FnMut(&str)) -> Result<SurfaceMapsReport> {
    let mpx = (size as f64).powi(2) / 1e6;
    let per_mpx = |d: Option<std::time::Duration>| d.map(|d| d.as_secs_f64() * 1e3 / mpx);
    // AO of a steep surface (slopes to some 60°), repeating.
    progress("AO against the f64 march with 256 slices");
    let rough = field(size, size as f64 / 8.0)?;
    let settings = BakeSettings { scale: Scale::strength(1.0), wrap_u: Wrap::Repeat, wrap_v: Wrap::Repeat, ..Default::default() };
    let reference = crate::math::ao::reference(&rough, &settings, &AoSettings { radius: AO_RADIUS, directions: AO_REFERENCE });
    let mean_ao = reference.iter().sum::<f64>() / reference.len() as f64;
    let mut ao = Vec::new();
    for directions in AO_DIRECTIONS {
        let got = baker.ao(&rough, &settings, &AoSettings { radius: AO_RADIUS, directions })?;
        let mean_abs = got.map.texels.iter().zip(&reference).map(|(a, b)| (*a as f64 - b).abs()).sum::<f64>() / reference.len() as f64;
        ao.push(AoRow { directions, mean_abs, gpu_ms_per_mpx: per_mpx(got.gpu) });
    }
    // Curvature of a gentler one against its exact κ, r₀ = 8.
    progress("curvature against the exact κ");
    let amplitude = size as f64 / 24.0;
    let smooth = field(size, amplitude)?;
    let r0 = crate::math::curvature::DEFAULT_RADIUS;
    let mut curvature = Vec::new();
    for kernel in Kernel::ALL {
        let s = BakeSettings { kernel, ..settings };
        let normals = baker.bake(&smooth, &s, Outputs::NORMALS)?.normals()?.clone();
        let got = baker.curvature(&normals, &s, &CurvatureSettings { radius: r0 })?;
        let mut sum = 0.0;
        for (i, &v) in got.map.texels.iter().enumerate() {
            let kappa = exact_kappa(waves((i as u32 % size) as f64, (i as u32 / size) as f64, size, amplitude));
            // Unclamped values only: the surface keeps |κ·r₀| below 1.
            sum += (2.0 * (v as f64 - 0.5) - kappa * r0).abs();
        }
        curvature.push(CurvatureRow { kernel, mean_abs: sum / got.map.texels.len() as f64, gpu_ms_per_mpx: per_mpx(got.gpu) });
    }
    Ok(SurfaceMapsReport { size, mean_ao, ao, curvature })
}

fn ms(v: Option<f64>) -> String {
    v.map(|v| format!("{v:.0}")).unwrap_or_else(|| "-".into())
}

/// Both tables as Markdown.
pub fn table(r: &SurfaceMapsReport) -> String {
    let mut s = format!(
        "AO, radius {AO_RADIUS} texels, against the f64 horizon march with {AO_REFERENCE} slices (mean AO {:.3}):\n\n| slices | mean abs error | GPU ms/Mpx |\n|---|---|---|\n",
        r.mean_ao
    );
    for row in &r.ao {
        s += &format!("| {} | {:.5} | {} |\n", row.directions, row.mean_abs, ms(row.gpu_ms_per_mpx));
    }
    s += "\nCurvature against the exact κ of a sum of sinusoids (r₀ = 8):\n\n| kernel | mean abs error of κ·r₀ | GPU ms/Mpx |\n|---|---|---|\n";
    for row in &r.curvature {
        s += &format!("| {} | {:.5} | {} |\n", row.kernel, row.mean_abs, ms(row.gpu_ms_per_mpx));
    }
    s
}
