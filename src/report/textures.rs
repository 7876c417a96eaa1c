//! `bumpbake report`'s compressed formats: what BC5 costs in degrees and milliseconds. Each
//! variant (BC5 unorm or snorm, each mip rule) bakes the analytic fields (16-bit, Sobel) with
//! its chain on the device; its blocks are decoded by `bcdec_rs`, z rebuilt, and compared with
//! the exact normals at level 0, with bumpbake's own f32 normals at level 0, and with the f64
//! definition of every smaller level. The plain min/max encoder, fed the same f32 normals, is
//! the baseline row.

use super::accuracy::AngleStats;
use super::bc::{decode_bc5, plain_bc5};
use super::fields::{self, AnalyticField};
use super::spread::median;
use crate::bake::{Baker, MipContent, MipEncode, MipPiece, MipPlan, Request};
use crate::error::Result;
use crate::io::texture::full_chain;
use crate::io::TextureFormat;
use crate::math::mips::reference_chain;
use crate::vocab::Kernel;
use crate::vocab::MipNormals;
use crate::vocab::SampleDepth;
use crate::vocab::{BakeSettings, Green, Outputs, Scale};
use serde::Serialize;
use std::time::Instant;

/// One texture variant measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Variant {
    /// `bc5`, `bc5-snorm`, or `plain bc5` (the CPU min/max baseline, level 0 only).
    pub format: &'static str,
    /// `average` or `slope`.
    pub mips: &'static str,
}

const VARIANTS: [(TextureFormat, MipNormals); 4] = [
    (TextureFormat::Bc5, MipNormals::Average),
    (TextureFormat::Bc5Snorm, MipNormals::Average),
    (TextureFormat::Bc5, MipNormals::Slope),
    (TextureFormat::Bc5Snorm, MipNormals::Slope),
];

fn rule_name(r: MipNormals) -> &'static str {
    match r {
        MipNormals::Average => "average",
        MipNormals::Slope => "slope",
    }
}

/// The error of one variant on one field.
#[derive(Debug, Clone, Serialize)]
pub struct TextureRow {
    /// The analytic field.
    pub field: String,
    /// The variant.
    pub variant: Variant,
    /// Level 0 against the exact normals.
    pub exact: AngleStats,
    /// Level 0 against bumpbake's own f32 normals (what the encoding alone costs).
    pub encoding: AngleStats,
    /// Mean angle of levels 1… against their f64 definition (encoding and filter), degrees.
    pub mips_mean: Option<f64>,
}

/// The run time of one variant: bake, chain and encode of the timing map.
#[derive(Debug, Clone, Serialize)]
pub struct TextureTiming {
    /// The variant.
    pub variant: Variant,
    /// Wall time per megapixel, ms (median).
    pub wall_ms_per_mpx: f64,
    /// GPU time per megapixel, ms (median), where the device has timestamps.
    pub gpu_ms_per_mpx: Option<f64>,
}

fn settings(field: &AnalyticField, range: f64) -> BakeSettings {
    BakeSettings {
        kernel: Kernel::Sobel,
        wrap_u: field.wrap,
        wrap_v: field.wrap,
        scale: Scale::strength(range),
        green: Green::Up,
        ..Default::default()
    }
}

fn chain(format: TextureFormat, rule: MipNormals, levels: u32) -> MipPlan {
    MipPlan { levels, encodes: vec![MipEncode { format, content: MipContent::Normals, levels }], normals: rule, base_roughness: 0.0 }
}

/// Bakes `field` with the chain of `format` and `rule`; its pieces and the f32 normals.
fn bake(
    baker: &mut Baker,
    field: &AnalyticField,
    format: TextureFormat,
    rule: MipNormals,
) -> Result<(Vec<MipPiece>, crate::vocab::NormalMap, u32)> {
    let (height, range) = field.quantized(SampleDepth::U16);
    let (w, h) = (height.width(), height.height());
    let levels = full_chain(w, h);
    let request = Request { mips: Some(chain(format, rule, levels)), ..Request::new(&height, settings(field, range), Outputs::NORMALS) };
    let baked = baker.bake_request(&height, request)?;
    let normals = baked.normals.ok_or_else(|| crate::error::Error::Internal("normals planned".into()))?;
    Ok((baked.mips, normals, levels))
}

/// The error rows over the suite of analytic fields of side `size`.
pub fn errors(baker: &mut Baker, size: u32, mut progress: impl FnMut(&str)) -> Result<Vec<TextureRow>> {
    let mut rows = Vec::new();
    for field in fields::suite(size) {
        progress(&format!("textures: {}", field.name));
        let mut plain_done = false;
        for (format, rule) in VARIANTS {
            let (pieces, normals, levels) = bake(baker, &field, format, rule)?;
            let (w, h) = (normals.width, normals.height);
            let snorm = format == TextureFormat::Bc5Snorm;
            let bytes = MipPiece::levels(pieces.into_iter().filter(|p| p.encode == 0), format, (w, h), levels)?;
            let own: Vec<[f64; 3]> = normals.texels.iter().map(|n| n.map(|c| c as f64)).collect();
            let stats = |decoded: &[[f64; 3]], against: &[[f64; 3]]| {
                let f32s: Vec<[f32; 3]> = decoded.iter().map(|n| n.map(|c| c as f32)).collect();
                AngleStats::between(&f32s, against)
            };
            let level0 = decode_bc5(&bytes[0], w, h, snorm);
            if !plain_done {
                let plain = decode_bc5(&plain_bc5(&normals.texels, w, h), w, h, false);
                let variant = Variant { format: "plain bc5", mips: "-" };
                rows.push(TextureRow {
                    field: field.name.clone(),
                    variant,
                    exact: stats(&plain, &field.exact),
                    encoding: stats(&plain, &own),
                    mips_mean: None,
                });
                plain_done = true;
            }
            let reference = reference_chain(&normals.texels, w, h, levels, rule, 0.0, None);
            let mips: Vec<f64> = (1..levels as usize)
                .map(|k| stats(&decode_bc5(&bytes[k], reference[k].width, reference[k].height, snorm), &reference[k].normals).mean)
                .collect();
            rows.push(TextureRow {
                field: field.name.clone(),
                variant: Variant { format: format.name(), mips: rule_name(rule) },
                exact: stats(&level0, &field.exact),
                encoding: stats(&level0, &own),
                mips_mean: (!mips.is_empty()).then(|| mips.iter().sum::<f64>() / mips.len() as f64),
            });
        }
    }
    Ok(rows)
}

/// The timings on a `size`² sinusoid, `repeats` each (after a warm-up).
pub fn timings(baker: &mut Baker, size: u32, repeats: usize) -> Result<Vec<TextureTiming>> {
    let field = fields::sinusoid(size, 32.0, 45.0);
    let mpx = (size as f64).powi(2) / 1e6;
    let mut out = Vec::new();
    for (format, rule) in VARIANTS {
        bake(baker, &field, format, rule)?;
        let (height, range) = field.quantized(SampleDepth::U16);
        let levels = full_chain(size, size);
        let request = || Request {
            mips: Some(chain(format, rule, levels)),
            read_normals: false,
            ..Request::new(&height, settings(&field, range), Outputs::NORMALS)
        };
        let plan = baker.plan(&request())?;
        let (mut wall, mut gpu) = (Vec::new(), Vec::new());
        for _ in 0..repeats {
            let t = Instant::now();
            let baked = baker.run(&height, &plan, request())?;
            wall.push(t.elapsed().as_secs_f64() * 1e3 / mpx);
            gpu.extend(baked.stats.dispatch_gpu.map(|d| d.as_secs_f64() * 1e3 / mpx));
        }
        out.push(TextureTiming {
            variant: Variant { format: format.name(), mips: rule_name(rule) },
            wall_ms_per_mpx: median(wall),
            gpu_ms_per_mpx: (!gpu.is_empty()).then(|| median(gpu)),
        });
    }
    Ok(out)
}

/// The compressed formats' part of `bumpbake report`.
#[derive(Debug, Clone, Serialize)]
pub struct TextureReport {
    /// Errors, per field and variant.
    pub rows: Vec<TextureRow>,
    /// Run times, per variant.
    pub timings: Vec<TextureTiming>,
}

/// Measures the compressed formats on the fields of side `size` and times them on a
/// `timing_size`² map, `repeats` each.
pub fn run(baker: &mut Baker, size: u32, timing_size: u32, repeats: usize, mut progress: impl FnMut(&str)) -> Result<TextureReport> {
    let rows = errors(baker, size, &mut progress)?;
    progress("timing: textures");
    Ok(TextureReport { rows, timings: timings(baker, timing_size, repeats)? })
}

/// The compressed formats beside 8-bit PNG and half-float EXR of `report` (16-bit input,
/// Sobel), means over the suite: what BC5 costs in degrees and milliseconds.
pub fn table(textures: &TextureReport, report: &super::AccuracyReport) -> String {
    let mut out = format!(
        "{:<10} {:<8} {:>11} {:>12} {:>12} {:>11} {:>11}\n",
        "format", "mips", "mean° exact", "mean° vs f32", "p99° vs f32", "mean° mips", "wall ms/Mpx"
    );
    let mean = |v: Vec<f64>| v.iter().sum::<f64>() / v.len().max(1) as f64;
    for precision in ["exr-f16", "png8"] {
        let rows: Vec<_> =
            report.errors.iter().filter(|e| e.depth == "16-bit" && e.kernel == "sobel" && e.precision == precision).collect();
        let wall = report.timings.iter().find(|t| t.kernel == "sobel" && t.precision == precision).map(|t| t.wall_ms_per_mpx);
        out.push_str(&format!(
            "{:<10} {:<8} {:>11.4} {:>12} {:>12} {:>11} {:>11}\n",
            precision,
            "-",
            mean(rows.iter().map(|e| e.angle.mean).collect()),
            "-",
            "-",
            "-",
            wall.map(|w| format!("{w:.2}")).unwrap_or_default()
        ));
    }
    let mut variants: Vec<Variant> = Vec::new();
    for r in &textures.rows {
        if !variants.contains(&r.variant) {
            variants.push(r.variant);
        }
    }
    for v in variants {
        let rows: Vec<&TextureRow> = textures.rows.iter().filter(|r| r.variant == v).collect();
        let mips: Vec<f64> = rows.iter().filter_map(|r| r.mips_mean).collect();
        let wall = textures.timings.iter().find(|t| t.variant == v).map(|t| format!("{:.2}", t.wall_ms_per_mpx));
        out.push_str(&format!(
            "{:<10} {:<8} {:>11.4} {:>12.4} {:>12.4} {:>11} {:>11}\n",
            v.format,
            v.mips,
            mean(rows.iter().map(|r| r.exact.mean).collect()),
            mean(rows.iter().map(|r| r.encoding.mean).collect()),
            mean(rows.iter().map(|r| r.encoding.p99).collect()),
            if mips.is_empty() { "-".to_string() } else { format!("{:.4}", mean(mips)) },
            wall.unwrap_or_else(|| "-".into())
        ));
    }
    out
}
