//! `bench --height`'s float pipeline end to end: `bumpbake height` on the f32 EXR normal map
//! `bake -o n.exr --depth f32` writes, the whole command with its `--timings` stages, against
//! numpy Frankot–Chellappa reading the same file with PyPI's OpenEXR bindings and writing its
//! heights as EXR (`bench/frankot_chellappa.py`, its stages timed inside), each a process.

use crate::report::spread::secs;
use crate::error::{Error, Result};
use crate::io::{self, AtomicFile, EncodeOptions, ExrDepth, OutputFormat};
use crate::vocab::{HeightField, SampleDepth};
use crate::{BakeSettings, Baker, Outputs, Scale};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// One side's stages, seconds.
#[derive(Debug, Clone, Serialize)]
pub struct Stages {
    /// Reading the normal map (bumpbake: with its checks).
    pub read: f64,
    /// The solve (bumpbake: pipelines, uploads and the solve; numpy: the FFTs).
    pub solve: f64,
    /// What else the command did (bumpbake: the heights baked back for the residual).
    pub other: f64,
    /// Writing the heights.
    pub write: f64,
    /// The whole process, start-up included.
    pub total: f64,
}

/// One size.
#[derive(Debug, Clone, Serialize)]
pub struct EndToEndRow {
    /// The side.
    pub size: u32,
    /// The normal map's file size.
    pub bytes: u64,
    /// bumpbake, or why it did not run.
    pub bumpbake: std::result::Result<Stages, String>,
    /// numpy, or why it did not run.
    pub numpy: std::result::Result<Stages, String>,
}

/// Runs both at each of `sizes` on the bench terrain (strength 4, clamp), files under `dir`.
pub fn run(dir: &Path, baker: &mut Baker, sizes: &[u32], progress: &mut dyn FnMut(&str)) -> Result<Vec<EndToEndRow>> {
    let normals = dir.join("height_e2e_normals.exr");
    let (ours, theirs) = (dir.join("height_e2e_bumpbake.exr"), dir.join("height_e2e_numpy.exr"));
    let mut rows = Vec::new();
    for &size in sizes {
        progress(&format!("height end to end on a {size}² f32 EXR"));
        let heights = (0..size * size).map(|i| crate::report::bench::terrain::terrain(i % size, i / size, size, 1) as f32).collect();
        let field = HeightField::new(size, size, heights, SampleDepth::F32).ok_or_else(|| Error::Internal("an empty bench map".into()))?;
        let settings = BakeSettings { scale: Scale::strength(4.0), ..Default::default() };
        let baked = baker.bake(&field, &settings, Outputs::NORMALS)?;
        let mut file = AtomicFile::create(&normals)?;
        let options = EncodeOptions { depth: ExrDepth::F32, ..Default::default() };
        io::write_normals(&mut file, baked.normals()?, OutputFormat::Exr, &options)?;
        file.commit()?;
        drop(baked);
        let bytes = std::fs::metadata(&normals).map_err(|e| Error::io(&normals, e))?.len();
        rows.push(EndToEndRow { size, bytes, bumpbake: bumpbake(&normals, &ours), numpy: numpy(&normals, &theirs) });
    }
    for p in [&normals, &ours, &theirs] {
        let _ = std::fs::remove_file(p);
    }
    Ok(rows)
}

/// `bumpbake height N --strength 4 -o H --timings`: its stages from the timings it prints.
fn bumpbake(normals: &Path, out: &Path) -> std::result::Result<Stages, String> {
    let me = std::env::current_exe().map_err(|e| e.to_string())?;
    let t = Instant::now();
    let run = Command::new(me)
        .arg("height")
        .arg(normals)
        .args(["--strength", "4", "--timings", "-o"])
        .arg(out)
        .output()
        .map_err(|e| e.to_string())?;
    let total = secs(t.elapsed());
    let err = String::from_utf8_lossy(&run.stderr);
    if !run.status.success() {
        return Err(format!("bumpbake height failed: {}", err.trim()));
    }
    let stage = |name: &str| {
        err.lines()
            .find_map(|l| l.strip_prefix(name)?.split_whitespace().next()?.parse::<f64>().ok())
            .map_or(0.0, |ms| ms / 1e3)
    };
    Ok(Stages {
        read: stage("decode:"),
        solve: stage("setup:") + stage("solve:"),
        other: stage("residual:"),
        write: stage("encode:"),
        total,
    })
}

/// `frankot_chellappa.py N H` with the OpenEXR bindings: the stages it times.
fn numpy(normals: &Path, out: &Path) -> std::result::Result<Stages, String> {
    let python = crate::report::bench::codecs::exr::openexr_python().ok_or("no Python with PyPI's OpenEXR bindings (make venv)")?;
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("bench/frankot_chellappa.py");
    let t = Instant::now();
    let run = Command::new(&python).arg(&script).arg(normals).arg(out).args(["--strength", "4"]).output().map_err(|e| e.to_string())?;
    let total = secs(t.elapsed());
    if !run.status.success() {
        return Err(format!("frankot_chellappa.py failed: {}", String::from_utf8_lossy(&run.stderr).trim()));
    }
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).map_err(|e| format!("frankot_chellappa.py printed no JSON: {e}"))?;
    let f = |k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    Ok(Stages { read: f("read"), solve: f("seconds"), other: 0.0, write: f("write"), total })
}

/// The end-to-end table (Markdown).
pub fn table(rows: &[EndToEndRow]) -> String {
    let mut s = String::from(
        "End to end on the float pipeline: the f32 EXR normal map `bake -o n.exr --depth f32` writes (ZIP), heights out as f32 EXR; each a whole process, one run, stages in seconds (bumpbake's from `--timings`: read = decode and checks, solve = setup and solve, other = the residual's re-bake; numpy's read includes OpenEXR's read and the float64 stack):\n\n",
    );
    s += "| size | MiB | side | read | solve | other | write | whole process | bumpbake ÷ numpy |\n|---|---|---|---|---|---|---|---|---|\n";
    for r in rows {
        let ratio = match (&r.bumpbake, &r.numpy) {
            (Ok(b), Ok(n)) => format!("{:.2}×", b.total / n.total),
            _ => "—".into(),
        };
        for (side, stages) in [("bumpbake height", &r.bumpbake), ("numpy Frankot–Chellappa", &r.numpy)] {
            let cells = match stages {
                Ok(t) => format!("{:.2} | {:.2} | {:.2} | {:.2} | {:.2}", t.read, t.solve, t.other, t.write, t.total),
                Err(e) => format!("— | — | — | — | {e}"),
            };
            let shown = if side.starts_with("bumpbake") { ratio.clone() } else { String::new() };
            s += &format!("| {}² | {:.1} | {side} | {cells} | {shown} |\n", r.size, r.bytes as f64 / (1 << 20) as f64);
        }
    }
    s
}
