//! The report's height-from-normals table: for every kernel and edge rule, the closed-form
//! surface ([`super::fields::integration_surface`], periodic for `repeat`) baked to f32 normals
//! by bumpbake, integrated back on the device, and measured against its true heights: the RMS
//! height error over the range, the re-bake angle against the normals, the iterations and the
//! solve's wall time per megatexel.

use crate::bake::HeightRequest;
use crate::error::{Error, Result};
use crate::math::layers::normal_slopes;
use crate::math::normal::angle_deg;
use crate::vocab::{HeightField, SampleDepth};
use crate::{BakeSettings, Baker, Kernel, Outputs, Scale, Wrap};
use serde::Serialize;
use std::time::Instant;

/// One kernel and edge rule.
#[derive(Debug, Clone, Serialize)]
pub struct IntegrationRow {
    /// The kernel.
    pub kernel: Kernel,
    /// The edge rule on both axes.
    pub wrap: Wrap,
    /// RMS height error over the true range.
    pub height_error: f64,
    /// Mean angle between the normals and the bake of the heights, degrees.
    pub rebake_deg: f64,
    /// Conjugate-gradient iterations.
    pub iterations: u32,
    /// `multigrid` or `fourier` (the direct transform solve).
    pub solver: &'static str,
    /// The solve's wall time per megatexel, ms.
    pub ms_per_mpx: f64,
}

/// Runs the table on `size`² surfaces.
pub fn run(baker: &mut Baker, size: u32, mut progress: impl FnMut(&str)) -> Result<Vec<IntegrationRow>> {
    let strength = (size as f64 / 32.0).max(1.0);
    let mut rows = Vec::new();
    for wrap in Wrap::ALL {
        progress(&format!("height from normals, {wrap}"));
        let truth = super::fields::integration_surface(size, size, wrap == Wrap::Repeat);
        let range = truth.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - truth.iter().cloned().fold(f64::INFINITY, f64::min);
        let field = HeightField::new(size, size, truth.iter().map(|&v| v as f32).collect(), SampleDepth::F32)
            .ok_or_else(|| Error::Usage(format!("a {size}x{size} surface is empty")))?;
        for kernel in Kernel::ALL {
            let settings = BakeSettings { kernel, scale: Scale::strength(strength), wrap_u: wrap, wrap_v: wrap, ..Default::default() };
            let baked = baker.bake(&field, &settings, Outputs::NORMALS)?;
            let normals = baked.normals()?.clone();
            let slopes: Vec<[f32; 2]> = normals.texels.iter().map(|&n| normal_slopes(n)).collect();
            let t = Instant::now();
            let heights = baker.integrate(&HeightRequest::new(size, size, &slopes, kernel, settings.scale, [wrap; 2]))?;
            let seconds = t.elapsed().as_secs_f64();
            let n = truth.len() as f64;
            let shift = heights.texels.iter().zip(&truth).map(|(g, t)| *g as f64 - t).sum::<f64>() / n;
            let error = (heights.texels.iter().zip(&truth).map(|(g, t)| (*g as f64 - t - shift).powi(2)).sum::<f64>() / n).sqrt() / range;
            let again = baker.bake(
                &HeightField::new(size, size, heights.texels, SampleDepth::F32)
                    .ok_or_else(|| Error::Internal("the heights have another size than the map".into()))?,
                &settings,
                Outputs::NORMALS,
            )?;
            let wide = |v: [f32; 3]| v.map(f64::from);
            let angle = again.normals()?.texels.iter().zip(&normals.texels).map(|(a, b)| angle_deg(wide(*a), wide(*b))).sum::<f64>() / n;
            rows.push(IntegrationRow {
                kernel,
                wrap,
                height_error: error,
                rebake_deg: angle,
                iterations: heights.iterations,
                solver: heights.solver,
                ms_per_mpx: seconds * 1e3 / (n / 1e6),
            });
        }
    }
    Ok(rows)
}

/// The table as Markdown.
pub fn table(rows: &[IntegrationRow]) -> String {
    let mut s = String::from(
        "| kernel | wrap | RMS height error / range | re-bake mean ° | solver (iterations) | solve ms/Mpx |\n|---|---|---|---|---|---|\n",
    );
    for r in rows {
        s += &format!(
            "| {} | {} | {:.1e} | {:.5} | {} | {:.0} |\n",
            r.kernel,
            r.wrap,
            r.height_error,
            r.rebake_deg,
            match r.solver {
                solver @ ("fourier" | "cosine") => format!("{solver} (direct)"),
                solver => format!("{solver} ({})", r.iterations),
            },
            r.ms_per_mpx
        );
    }
    s
}
