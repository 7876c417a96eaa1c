//! `bumpbake bench --height`: height from normals against the usual answer, a numpy
//! Frankot–Chellappa FFT integration (`bench/frankot_chellappa.py`), on the same 8-bit
//! normal map in the same run.
//!
//! Three maps per size:
//! - a closed-form smooth surface that does not tile (a bump and a sinusoid with no period on
//!   the map), whose true heights give both methods' height error, baked and solved with
//!   `clamp`;
//! - the synthetic terrain, standing in for a shipped texture, whose heights give the
//!   correlation, with `clamp`;
//! - a closed-form surface that tiles, baked and solved with `repeat` (a tiling texture, the
//!   case Frankot–Chellappa assumes, and bumpbake's transform solve).
//!
//! Each is baked by bumpbake (Sobel) into an 8-bit PNG. Each method integrates that PNG,
//! and its heights are baked back the same way for the re-bake angle against the PNG's normals.
//! Times: bumpbake's solve (pipelines, uploads, iterations) and numpy's FFTs, neither counting
//! the decode.

use crate::bake::HeightRequest;
use crate::error::{Error, Result};
use crate::io::{self, AtomicFile, EncodeOptions, OutputFormat, PngBits};
use crate::math::layers::normal_slopes;
use crate::math::normal::angle_deg;
use crate::vocab::{HeightField, NormalMap, SampleDepth};
use crate::{BakeSettings, Baker, BakerOptions, Kernel, Outputs, Scale, Wrap};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// One method on one map.
#[derive(Debug, Clone, Serialize)]
pub struct Method {
    /// Seconds (see the module doc).
    pub seconds: f64,
    /// Mean angle between the PNG's normals and the bake of the heights, degrees.
    pub rebake_deg: f64,
    /// RMS height error over the true range (the closed-form map).
    pub height_error: Option<f64>,
    /// Correlation with the true heights.
    pub correlation: f64,
    /// Conjugate-gradient iterations (bumpbake).
    pub iterations: Option<u32>,
    /// How bumpbake solved it: `multigrid` or `fourier`.
    pub solver: Option<String>,
}

/// One map at one size.
#[derive(Debug, Clone, Serialize)]
pub struct HeightRow {
    /// `smooth`, `terrain` or `tile`.
    pub map: String,
    /// The edge rule both axes were baked and solved with.
    pub wrap: String,
    /// The side.
    pub size: u32,
    /// The bake's strength.
    pub strength: f64,
    /// bumpbake height, or why it did not run.
    pub bumpbake: std::result::Result<Method, String>,
    /// numpy Frankot–Chellappa, or why it did not run.
    pub numpy: std::result::Result<Method, String>,
}

/// What `bench --height` measured.
#[derive(Debug, Clone, Serialize)]
pub struct HeightBench {
    /// The machine.
    pub machine: String,
    /// The device.
    pub device: String,
    /// Per map and size.
    pub rows: Vec<HeightRow>,
    /// The float pipeline end to end, at the sizes up to 4096².
    pub end_to_end: Vec<crate::report::bench::height::exr::EndToEndRow>,
}

/// The numpy interpreter, where it has numpy and Pillow.
fn numpy_python() -> Option<&'static str> {
    ["/usr/bin/python3", "python3"]
        .into_iter()
        .find(|p| Command::new(p).args(["-c", "import numpy, PIL.Image"]).output().is_ok_and(|o| o.status.success()))
}

fn mean_angle(a: &NormalMap, b: &NormalMap) -> f64 {
    let w = |n: [f32; 3]| n.map(|v| v as f64);
    a.texels.iter().zip(&b.texels).map(|(x, y)| angle_deg(w(*x), w(*y))).sum::<f64>() / a.texels.len() as f64
}

/// RMS of (got − truth) after removing the mean difference, over the truth's range; and the
/// correlation.
fn compare(got: &[f32], truth: &[f64]) -> (f64, f64) {
    let n = got.len() as f64;
    let mg = got.iter().map(|&v| v as f64).sum::<f64>() / n;
    let mt = truth.iter().sum::<f64>() / n;
    let (mut e2, mut sgt, mut sgg, mut stt) = (0.0, 0.0, 0.0, 0.0);
    for (g, t) in got.iter().zip(truth) {
        let (a, b) = (*g as f64 - mg, t - mt);
        e2 += (a - b).powi(2);
        sgt += a * b;
        sgg += a * a;
        stt += b * b;
    }
    let range = truth.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - truth.iter().cloned().fold(f64::INFINITY, f64::min);
    ((e2 / n).sqrt() / range, sgt / (sgg * stt).sqrt().max(1e-300))
}

/// Runs both methods on both maps at every size, files under `dir`.
pub fn run(dir: &Path, device: Option<usize>, sizes: &[u32], progress: &mut dyn FnMut(&str)) -> Result<HeightBench> {
    let mut baker = Baker::new(&BakerOptions { device, ..Default::default() })?;
    let python = numpy_python();
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("bench/frankot_chellappa.py");
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let png = dir.join("height_input.png");
    let raw = dir.join("height_numpy.f32");
    let mut rows = Vec::new();
    for &size in sizes {
        for map in ["smooth", "terrain", "tile"] {
            progress(&format!("height from normals: the {map} map at {size}²"));
            let (truth, strength, wrap) = match map {
                "smooth" => (crate::report::fields::integration_surface(size, size, false), size as f64 / 32.0, Wrap::Clamp),
                "tile" => (crate::report::fields::integration_surface(size, size, true), size as f64 / 32.0, Wrap::Repeat),
                _ => ((0..size * size).map(|i| crate::report::bench::terrain::terrain(i % size, i / size, size, 1)).collect(), 4.0, Wrap::Clamp),
            };
            let settings =
                BakeSettings { kernel: Kernel::Sobel, scale: Scale::strength(strength), wrap_u: wrap, wrap_v: wrap, ..Default::default() };
            let field = HeightField::new(size, size, truth.iter().map(|&v| v as f32).collect(), SampleDepth::F32)
                .ok_or_else(|| Error::Internal("an empty bench map".into()))?;
            let baked = baker.bake(&field, &settings, Outputs::NORMALS)?;
            let mut file = AtomicFile::create(&png)?;
            io::write_normals(
                &mut file,
                baked.normals()?,
                OutputFormat::Png,
                &EncodeOptions { bits: PngBits::Eight, ..Default::default() },
            )?;
            file.commit()?;
            drop(baked);
            let (input, _) = io::load_normal_map(&png)?;
            let judge = |heights: Vec<f32>, seconds: f64, solved: Option<(u32, &str)>, baker: &mut Baker| -> Result<Method> {
                let (error, correlation) = compare(&heights, &truth);
                let field = HeightField::new(size, size, heights, SampleDepth::F32)
                    .ok_or_else(|| Error::Internal("heights of another size".into()))?;
                let again = baker.bake(&field, &settings, Outputs::NORMALS)?;
                Ok(Method {
                    seconds,
                    rebake_deg: mean_angle(again.normals()?, &input),
                    height_error: (map != "terrain").then_some(error),
                    correlation,
                    iterations: solved.map(|s| s.0),
                    solver: solved.map(|s| s.1.to_string()),
                })
            };
            let slopes: Vec<[f32; 2]> = input.texels.iter().map(|&n| normal_slopes(n)).collect();
            let request = HeightRequest::new(size, size, &slopes, Kernel::Sobel, settings.scale, [wrap; 2]);
            let ours = match baker.plan_height(&request) {
                Err(e) => Err(e.to_string()),
                Ok(_) => {
                    let t = Instant::now();
                    let h = baker.integrate(&request)?;
                    let seconds = t.elapsed().as_secs_f64();
                    Ok(judge(h.texels, seconds, Some((h.iterations, h.solver)), &mut baker)?)
                }
            };
            drop(slopes);
            let numpy = match python {
                None => Err("no python3 with numpy and Pillow (make deps installs python3-numpy)".to_string()),
                Some(p) => {
                    let out = Command::new(p)
                        .arg(&script)
                        .arg(&png)
                        .arg(&raw)
                        .arg("--strength")
                        .arg(strength.to_string())
                        .output()
                        .map_err(|e| Error::Internal(format!("{p}: {e}")))?;
                    if !out.status.success() {
                        Err(format!("frankot_chellappa.py failed: {}", String::from_utf8_lossy(&out.stderr).trim()))
                    } else {
                        let line: serde_json::Value = serde_json::from_slice(&out.stdout)
                            .map_err(|e| Error::Internal(format!("frankot_chellappa.py printed no JSON: {e}")))?;
                        let seconds = line["seconds"].as_f64().unwrap_or(f64::NAN);
                        let bytes = std::fs::read(&raw).map_err(|e| Error::io(&raw, e))?;
                        let heights: Vec<f32> = bytes.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
                        Ok(judge(heights, seconds, None, &mut baker)?)
                    }
                }
            };
            rows.push(HeightRow { map: map.to_string(), wrap: wrap.name().to_string(), size, strength, bumpbake: ours, numpy });
        }
    }
    let _ = std::fs::remove_file(&png);
    let _ = std::fs::remove_file(&raw);
    let small: Vec<u32> = sizes.iter().copied().filter(|&s| s <= 4096).collect();
    let end_to_end = crate::report::bench::height::exr::run(dir, &mut baker, &small, progress)?;
    Ok(HeightBench { machine: crate::report::machine(), device: baker.device().label(), rows, end_to_end })
}

/// The table `bench --height` prints (Markdown).
pub fn table(r: &HeightBench) -> String {
    let mut s = format!(
        "Height from normals on {} ({}): `bumpbake height` (Sobel) against numpy Frankot–Chellappa on the same 8-bit normal map, one run each.\n\n",
        r.machine, r.device
    );
    s += "| map | wrap | size | bumpbake s | solver (iterations) | numpy s | time ratio | re-bake ° bumpbake | re-bake ° numpy | height error bumpbake | height error numpy | correlation bumpbake | correlation numpy |\n";
    s += "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    let e = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.1e}"));
    // Each side's cells on their own: a size one method refuses still shows the other's numbers.
    let cells = |m: &std::result::Result<Method, String>| match m {
        Ok(m) => [format!("{:.2}", m.seconds), format!("{:.3}", m.rebake_deg), e(m.height_error), format!("{:.4}", m.correlation)],
        Err(why) => [format!("refused: {why}"), "—".into(), "—".into(), "—".into()],
    };
    for row in &r.rows {
        let (b, n) = (cells(&row.bumpbake), cells(&row.numpy));
        let iterations = match row.bumpbake.as_ref().ok().map(|m| (m.solver.as_deref(), m.iterations)) {
            Some((Some(solver @ ("fourier" | "cosine")), _)) => format!("{solver} (direct)"),
            Some((Some(solver), Some(i))) => format!("{solver} ({i})"),
            _ => "—".to_string(),
        };
        let ratio = match (&row.bumpbake, &row.numpy) {
            (Ok(b), Ok(n)) => format!("{:.1}×", b.seconds / n.seconds),
            _ => "—".into(),
        };
        s += &format!(
            "| {} | {} | {}² | {} | {iterations} | {} | {ratio} | {} | {} | {} | {} | {} | {} |\n",
            row.map, row.wrap, row.size, b[0], n[0], b[1], n[1], b[2], n[2], b[3], n[3]
        );
    }
    if !r.end_to_end.is_empty() {
        s += "\n";
        s += &crate::report::bench::height::exr::table(&r.end_to_end);
    }
    s
}
