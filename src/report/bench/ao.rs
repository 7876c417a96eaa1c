//! `bumpbake bench --ao`: what AO and curvature cost on the device against the plain bake of
//! the same map, in the same run. A terrain map in memory; GPU times from the timestamps, as
//! medians: the plain bake, AO per radius (16 slices) and per slice count (radius 32), and
//! curvature, each also as a multiple of the plain bake.

use crate::report::spread::median;
use crate::report::bench::terrain::terrain;
use crate::error::{Error, Result};
use crate::math::ao::AoSettings;
use crate::math::curvature::CurvatureSettings;
use crate::vocab::{HeightField, SampleDepth};
use crate::{BakeSettings, Baker, BakerOptions, Outputs, Scale};
use serde::Serialize;
use std::time::Duration;

/// One measured pass.
#[derive(Debug, Clone, Serialize)]
pub struct AoBenchRow {
    /// What ran.
    pub pass: String,
    /// Median GPU ms.
    pub gpu_ms: f64,
    /// Its multiple of the plain bake's GPU time.
    pub bakes: f64,
}

/// What `bench --ao` measured.
#[derive(Debug, Clone, Serialize)]
pub struct AoBench {
    /// The device.
    pub device: String,
    /// The map's side.
    pub size: u32,
    /// Repeats per row.
    pub repeats: usize,
    /// The plain bake first.
    pub rows: Vec<AoBenchRow>,
}

/// The radii of the radius rows, texels. The first reaches one sample a step: the sweeps walk
/// their lines with almost no hull to keep, which is the floor of the slices' cost.
pub const RADII: [f64; 5] = [1.5, 8.0, 32.0, 128.0, 256.0];
/// The slice counts of the slice rows.
pub const DIRECTIONS: [u32; 5] = [4, 8, 16, 32, 64];

/// Runs the table on `device` for a `size`² terrain, `repeats` times a row.
pub fn run(device: Option<usize>, size: u32, repeats: usize, say: &mut dyn FnMut(&str)) -> Result<AoBench> {
    let mut baker = Baker::new(&BakerOptions { device, ..Default::default() })?;
    let field = HeightField::from_fn(size, size, SampleDepth::F32, |x, y| terrain(x, y, size, 1) as f32);
    let settings = BakeSettings { scale: Scale::strength(size as f64 / 16.0), ..Default::default() };
    let no_time = || Error::Usage("the device has no timestamps: bench --ao measures GPU time".into());
    let timed = |runs: Vec<Option<Duration>>| -> Result<f64> {
        Ok(median(runs.into_iter().map(|d| d.map(|d| d.as_secs_f64() * 1e3).ok_or_else(no_time)).collect::<Result<_>>()?))
    };
    say("the plain bake");
    let bake =
        timed((0..repeats).map(|_| baker.bake(&field, &settings, Outputs::NORMALS).map(|b| b.stats.dispatch_gpu)).collect::<Result<_>>()?)?;
    let mut rows = vec![AoBenchRow { pass: "plain bake (normals)".into(), gpu_ms: bake, bakes: 1.0 }];
    let mut ao = |radius: f64, directions: u32, say: &mut dyn FnMut(&str)| -> Result<AoBenchRow> {
        say(&format!("AO, radius {radius}, {directions} slices"));
        let s = AoSettings { radius, directions };
        let ms = timed((0..repeats).map(|_| baker.ao(&field, &settings, &s).map(|t| t.gpu)).collect::<Result<_>>()?)?;
        Ok(AoBenchRow { pass: format!("AO, radius {radius}, {directions} slices"), gpu_ms: ms, bakes: ms / bake })
    };
    for r in RADII {
        rows.push(ao(r, 16, say)?);
    }
    for d in DIRECTIONS.into_iter().filter(|&d| d != 16) {
        rows.push(ao(32.0, d, say)?);
    }
    say("curvature");
    let normals = baker.bake(&field, &settings, Outputs::NORMALS)?.normals()?.clone();
    let c = CurvatureSettings::default();
    let ms = timed((0..repeats).map(|_| baker.curvature(&normals, &settings, &c).map(|t| t.gpu)).collect::<Result<_>>()?)?;
    rows.push(AoBenchRow { pass: "curvature".into(), gpu_ms: ms, bakes: ms / bake });
    Ok(AoBench { device: baker.device().label(), size, repeats, rows })
}

/// The table as Markdown.
pub fn table(b: &AoBench) -> String {
    let mut s = format!(
        "{}² terrain, GPU time from the timestamps, median of {}; `bakes` is the multiple of the plain bake's GPU time in the same run.\n\n| pass | GPU ms | bakes |\n|---|---|---|\n",
        b.size, b.repeats
    );
    for r in &b.rows {
        s += &format!("| {} | {:.1} | {:.1} |\n", r.pass, r.gpu_ms, r.bakes);
    }
    s
}
