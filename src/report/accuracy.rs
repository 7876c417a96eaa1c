//! `bumpbake report`: error against run time for every kernel, input depth and output precision.

use super::fields::{self, AnalyticField};
use super::spread::median;
use crate::bake::Baker;
use crate::error::Result;
use crate::io::{decode_normals, encode_normals, Compression, EncodeOptions, ExrDepth, OutputFormat, PngBits};
use crate::vocab::Kernel;
use crate::vocab::SampleDepth;
use crate::vocab::{BakeSettings, Green, Outputs, Scale};
use serde::Serialize;
use std::time::{Duration, Instant};

/// An output encoding, measured by reading the encoded bytes back.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Precision {
    /// OpenEXR, 32-bit float.
    ExrF32,
    /// OpenEXR, half float.
    ExrF16,
    /// PNG, 16 bits per sample.
    Png16,
    /// PNG, 8 bits per sample.
    Png8,
}

impl Precision {
    /// Every precision, finest first.
    pub const ALL: [Precision; 4] = [Precision::ExrF32, Precision::ExrF16, Precision::Png16, Precision::Png8];

    /// Table name.
    pub fn name(self) -> &'static str {
        match self {
            Precision::ExrF32 => "exr-f32",
            Precision::ExrF16 => "exr-f16",
            Precision::Png16 => "png16",
            Precision::Png8 => "png8",
        }
    }

    fn encoding(self) -> (OutputFormat, EncodeOptions) {
        let zip = Compression::Zip;
        match self {
            Precision::ExrF32 => (
                OutputFormat::Exr,
                EncodeOptions { depth: ExrDepth::F32, compression: zip, bits: PngBits::Sixteen, ..EncodeOptions::default() },
            ),
            Precision::ExrF16 => (
                OutputFormat::Exr,
                EncodeOptions { depth: ExrDepth::F16, compression: zip, bits: PngBits::Sixteen, ..EncodeOptions::default() },
            ),
            Precision::Png16 => (OutputFormat::Png, EncodeOptions { bits: PngBits::Sixteen, ..Default::default() }),
            Precision::Png8 => (OutputFormat::Png, EncodeOptions { bits: PngBits::Eight, ..Default::default() }),
        }
    }
}

/// The name of an input depth in tables.
pub fn depth_name(d: SampleDepth) -> &'static str {
    match d {
        SampleDepth::U8 => "8-bit",
        SampleDepth::U16 => "16-bit",
        SampleDepth::F32 => "float",
    }
}

/// Angle statistics over every texel centre, in degrees.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct AngleStats {
    /// Mean angle.
    pub mean: f64,
    /// Root mean square.
    pub rms: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest.
    pub max: f64,
}

pub use crate::math::normal::angle_deg;

impl AngleStats {
    /// Statistics of the angles between `got` and `exact`, texel by texel.
    pub fn between(got: &[[f32; 3]], exact: &[[f64; 3]]) -> Self {
        let mut angles: Vec<f64> = got.iter().zip(exact).map(|(g, e)| angle_deg([g[0] as f64, g[1] as f64, g[2] as f64], *e)).collect();
        if angles.is_empty() {
            return Self::default();
        }
        let n = angles.len() as f64;
        let mean = angles.iter().sum::<f64>() / n;
        let rms = (angles.iter().map(|a| a * a).sum::<f64>() / n).sqrt();
        angles.sort_by(f64::total_cmp);
        let p99 = angles[((angles.len() - 1) as f64 * 0.99).round() as usize];
        Self { mean, rms, p99, max: *angles.last().unwrap_or(&0.0) }
    }
}

/// Error of one field × depth × kernel × precision.
#[derive(Debug, Clone, Serialize)]
pub struct ErrorRow {
    /// The analytic field.
    pub field: String,
    /// Input depth.
    pub depth: &'static str,
    /// Kernel name.
    pub kernel: &'static str,
    /// Output precision.
    pub precision: &'static str,
    /// Angle against the exact normals.
    pub angle: AngleStats,
}

/// Run time of one kernel × precision, per megapixel, medians over repeats.
#[derive(Debug, Clone, Serialize)]
pub struct TimingRow {
    /// Kernel name.
    pub kernel: &'static str,
    /// Output precision.
    pub precision: &'static str,
    /// GPU time of the dispatch per megapixel (timestamp queries, median over every repeat of
    /// every precision of this kernel), ms; null without timestamps.
    pub gpu_ms_per_mpx: Option<f64>,
    /// Wall time per megapixel of upload, dispatch, readback and encoding, ms.
    pub wall_ms_per_mpx: f64,
}

/// Everything `bumpbake report` measured.
#[derive(Debug, Clone, Serialize)]
pub struct AccuracyReport {
    /// The device the bakes ran on.
    pub device: String,
    /// Side of the analytic fields, texels.
    pub size: u32,
    /// Side of the map the timings used, texels.
    pub timing_size: u32,
    /// Repeats per timing (the median is kept).
    pub repeats: usize,
    /// Errors.
    pub errors: Vec<ErrorRow>,
    /// Timings.
    pub timings: Vec<TimingRow>,
}

/// What the report measures.
#[derive(Debug, Clone, Copy)]
pub struct ReportOptions {
    /// Side of the analytic fields (the sinusoids whose wavelength divides it are used).
    pub size: u32,
    /// Side of the timing map.
    pub timing_size: u32,
    /// Timing repeats.
    pub repeats: usize,
}

impl Default for ReportOptions {
    fn default() -> Self {
        Self { size: 256, timing_size: 1024, repeats: 5 }
    }
}

const DEPTHS: [SampleDepth; 3] = [SampleDepth::U8, SampleDepth::U16, SampleDepth::F32];

/// Runs the report. `progress` hears one line per stage.
pub fn run(baker: &mut Baker, options: &ReportOptions, mut progress: impl FnMut(&str)) -> Result<AccuracyReport> {
    let suite = fields::suite(options.size);
    let mut errors = Vec::new();
    for field in &suite {
        progress(&format!("error: {}", field.name));
        for depth in DEPTHS {
            errors.extend(measure_field(baker, field, depth)?);
        }
    }

    let mut timings = Vec::new();
    let timing_field = fields::sinusoid(options.timing_size, 32.0, 45.0);
    let (height, range) = timing_field.quantized(SampleDepth::U16);
    let mpx = (options.timing_size as f64).powi(2) / 1e6;
    for kernel in Kernel::ALL {
        progress(&format!("timing: {kernel}"));
        let settings = settings(kernel, timing_field.wrap, range);
        let request = || crate::bake::Request::new(&height, settings, Outputs::NORMALS);
        let plan = baker.plan(&request())?;
        baker.run(&height, &plan, request())?; // warm-up: pipeline creation is not the bake's cost
                                               // The dispatch does not depend on the precision: its GPU time is pooled per kernel.
        let mut gpu = Vec::new();
        let mut walls = Vec::new();
        for precision in Precision::ALL {
            let (format, enc) = precision.encoding();
            let mut wall = Vec::new();
            for _ in 0..options.repeats {
                let t = Instant::now();
                let baked = baker.run(&height, &plan, request())?;
                let normals = baked.normals.expect("normals planned");
                let mut bytes = std::io::Cursor::new(Vec::new());
                encode_normals(&mut bytes, &normals, format, &enc)?;
                wall.push(t.elapsed().as_secs_f64() * 1e3 / mpx);
                gpu.extend(baked.stats.dispatch_gpu.map(|d: Duration| d.as_secs_f64() * 1e3 / mpx));
            }
            walls.push((precision, median(wall)));
        }
        let gpu_ms_per_mpx = (!gpu.is_empty()).then(|| median(gpu));
        for (precision, wall_ms_per_mpx) in walls {
            timings.push(TimingRow { kernel: kernel.name(), precision: precision.name(), gpu_ms_per_mpx, wall_ms_per_mpx });
        }
    }
    Ok(AccuracyReport {
        device: baker.device().label(),
        size: options.size,
        timing_size: options.timing_size,
        repeats: options.repeats,
        errors,
        timings,
    })
}

fn settings(kernel: Kernel, wrap: crate::vocab::Wrap, range: f64) -> BakeSettings {
    BakeSettings { kernel, wrap_u: wrap, wrap_v: wrap, scale: Scale::strength(range), green: Green::Up, ..Default::default() }
}

fn measure_field(baker: &mut Baker, field: &AnalyticField, depth: SampleDepth) -> Result<Vec<ErrorRow>> {
    let (height, range) = field.quantized(depth);
    let mut rows = Vec::new();
    for kernel in Kernel::ALL {
        let baked = baker.bake(&height, &settings(kernel, field.wrap, range), Outputs::NORMALS)?;
        let normals = baked.normals.expect("normals planned");
        for precision in Precision::ALL {
            let (format, enc) = precision.encoding();
            let mut bytes = std::io::Cursor::new(Vec::new());
            encode_normals(&mut bytes, &normals, format, &enc)?;
            let back = decode_normals(bytes.get_ref())?;
            rows.push(ErrorRow {
                field: field.name.clone(),
                depth: depth_name(depth),
                kernel: kernel.name(),
                precision: precision.name(),
                angle: AngleStats::between(&back.texels, &field.exact),
            });
        }
    }
    Ok(rows)
}

/// One line of the summary: a depth × kernel × precision over the whole suite.
#[derive(Debug, Clone, Serialize)]
pub struct SummaryRow {
    /// Input depth.
    pub depth: &'static str,
    /// Kernel.
    pub kernel: &'static str,
    /// Output precision.
    pub precision: &'static str,
    /// RMS angle pooled over every field (each field weighs the same), degrees.
    pub rms_all: f64,
    /// RMS angle on the λ = 32, 45° sinusoid, degrees.
    pub rms_sin32: f64,
    /// Largest angle on the λ = 32, 45° sinusoid, degrees.
    pub max_sin32: f64,
    /// GPU ms per megapixel.
    pub gpu_ms_per_mpx: Option<f64>,
    /// Wall ms per megapixel.
    pub wall_ms_per_mpx: f64,
    /// Whether no other choice at this depth is both faster (wall) and more accurate (rms_all).
    pub pareto_all: bool,
    /// The same on the λ = 32 sinusoid (rms_sin32).
    pub pareto_sin32: bool,
}

impl AccuracyReport {
    /// The summary table, one row per depth × kernel × precision.
    pub fn summary(&self) -> Vec<SummaryRow> {
        let mut rows = Vec::new();
        for depth in DEPTHS.map(depth_name) {
            let start = rows.len();
            for kernel in Kernel::ALL.map(Kernel::name) {
                for precision in Precision::ALL.map(Precision::name) {
                    let mine: Vec<&ErrorRow> =
                        self.errors.iter().filter(|e| e.depth == depth && e.kernel == kernel && e.precision == precision).collect();
                    let sin32 = mine.iter().find(|e| e.field == "sin λ=32 45°").map(|e| e.angle).unwrap_or_default();
                    let rms_all = (mine.iter().map(|e| e.angle.rms.powi(2)).sum::<f64>() / mine.len().max(1) as f64).sqrt();
                    let t = self.timings.iter().find(|t| t.kernel == kernel && t.precision == precision);
                    rows.push(SummaryRow {
                        depth,
                        kernel,
                        precision,
                        rms_all,
                        rms_sin32: sin32.rms,
                        max_sin32: sin32.max,
                        gpu_ms_per_mpx: t.and_then(|t| t.gpu_ms_per_mpx),
                        wall_ms_per_mpx: t.map(|t| t.wall_ms_per_mpx).unwrap_or(f64::NAN),
                        pareto_all: false,
                        pareto_sin32: false,
                    });
                }
            }
            let group = rows[start..].to_vec();
            let dominated = |row: &SummaryRow, err: fn(&SummaryRow) -> f64| {
                group.iter().any(|o| {
                    o.wall_ms_per_mpx <= row.wall_ms_per_mpx
                        && err(o) <= err(row)
                        && (o.wall_ms_per_mpx < row.wall_ms_per_mpx || err(o) < err(row))
                })
            };
            for row in &mut rows[start..] {
                row.pareto_all = !dominated(row, |r| r.rms_all);
                row.pareto_sin32 = !dominated(row, |r| r.rms_sin32);
            }
        }
        rows
    }

    /// The full error table as CSV, one row per field × depth × kernel × precision, with the
    /// kernel × precision timings repeated on each row.
    pub fn to_csv(&self) -> String {
        let mut out = String::from("field,depth,kernel,precision,mean_deg,rms_deg,p99_deg,max_deg,gpu_ms_per_mpx,wall_ms_per_mpx\n");
        for e in &self.errors {
            let t = self.timings.iter().find(|t| t.kernel == e.kernel && t.precision == e.precision);
            out.push_str(&format!(
                "{},{},{},{},{:.6},{:.6},{:.6},{:.6},{},{}\n",
                e.field,
                e.depth,
                e.kernel,
                e.precision,
                e.angle.mean,
                e.angle.rms,
                e.angle.p99,
                e.angle.max,
                t.and_then(|t| t.gpu_ms_per_mpx).map(|v| format!("{v:.4}")).unwrap_or_default(),
                t.map(|t| format!("{:.4}", t.wall_ms_per_mpx)).unwrap_or_default(),
            ));
        }
        out
    }
}
