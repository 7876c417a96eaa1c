//! Other normal-map bakers on the benchmark's inputs, timed as whole commands beside
//! bumpbake's own CLI in the same run: `normal-heights` (a Rust CLI), NVIDIA Texture Tools'
//! `nvcompress -tonormal` and GEGL's `gegl:normal-map`. A tool that is not installed is
//! skipped with a note (`make bench` installs them); one that fails or runs past the time limit
//! is reported as such.

use crate::report::spread::Spread;
use crate::error::{Error, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Another baker on the same input.
#[derive(Debug, Clone, Serialize)]
pub struct PeerRow {
    /// The tool.
    pub tool: String,
    /// Map side.
    pub size: u32,
    /// "terrain" (fractal) or "smooth" (closed form).
    pub map: String,
    /// What it wrote.
    pub output: String,
    /// Wall time, or `None` where it failed.
    pub seconds: Option<Spread>,
    /// Why it is missing or failed.
    pub note: String,
}

/// The longest one peer run may take.
const LIMIT: Duration = Duration::from_secs(300);

pub(crate) fn find(tool: &str, dir: &Path) -> Option<PathBuf> {
    let local = dir.join("tools/bin").join(tool);
    if local.is_file() {
        return Some(local);
    }
    std::env::var_os("PATH").and_then(|paths| std::env::split_paths(&paths).map(|p| p.join(tool)).find(|p| p.is_file()))
}

/// Runs `cmd` once: wall time, or why it did not finish.
pub(crate) fn time(cmd: &mut Command) -> std::result::Result<Duration, String> {
    let t = Instant::now();
    let mut child = cmd.stdout(Stdio::null()).stderr(Stdio::piped()).spawn().map_err(|e| e.to_string())?;
    loop {
        if let Some(status) = child.try_wait().map_err(|e| e.to_string())? {
            let took = t.elapsed();
            if status.success() {
                return Ok(took);
            }
            let mut err = String::new();
            if let Some(mut e) = child.stderr.take() {
                use std::io::Read;
                let _ = e.read_to_string(&mut err);
            }
            let last = err.lines().last().unwrap_or("").trim().to_string();
            return Err(format!("failed ({status}): {last}"));
        }
        if t.elapsed() > LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("ran past {} s", LIMIT.as_secs()));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// bumpbake's 8-bit PNG bake over the fastest other baker with 8-bit output, per size and map:
/// (size, map, ratio, that peer).
pub fn ratios(rows: &[PeerRow]) -> Vec<(u32, String, f64, String)> {
    let mut out = Vec::new();
    for r in rows.iter().filter(|r| r.tool == "bumpbake" && r.output == "8-bit PNG") {
        let Some(me) = r.seconds else { continue };
        let fastest = rows
            .iter()
            .filter(|p| {
                p.tool != "bumpbake" && p.size == r.size && p.map == r.map && (p.output.contains("8-bit") || p.output.contains("RGBA8"))
            })
            .filter_map(|p| p.seconds.map(|t| (t.median, &p.tool)))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((t, tool)) = fastest {
            out.push((r.size, r.map.clone(), me.median / t, tool.clone()));
        }
    }
    out
}

/// Every peer (and bumpbake's CLI) on each size and map, `repeats` runs each.
pub fn run(dir: &Path, sizes: &[u32], repeats: usize, progress: &mut dyn FnMut(&str)) -> Result<Vec<PeerRow>> {
    let out = dir.join("out");
    let me = std::env::current_exe().map_err(|e| Error::io(Path::new("bumpbake"), e))?;
    let mut rows = Vec::new();
    for (&size, map) in sizes.iter().flat_map(|s| [(s, "terrain"), (s, "smooth")]) {
        let input = match map {
            "terrain" => dir.join("inputs").join(format!("terrain_{size}.png")),
            _ => crate::report::bench::terrain::smooth_input(dir, size)?.0,
        };
        if !input.exists() {
            crate::report::bench::terrain::write_terrain_png(&input, size, 1)?;
        }
        let i = input.to_string_lossy().to_string();
        let o = |name: &str| out.join(name).to_string_lossy().to_string();
        let tools: Vec<(&str, &str, Option<PathBuf>, Vec<String>)> = vec![
            (
                "bumpbake",
                "8-bit PNG",
                Some(me.clone()),
                vec!["bake".into(), i.clone(), "-o".into(), o("bb8.png"), "--bits".into(), "8".into()],
            ),
            ("bumpbake", "16-bit PNG", Some(me.clone()), vec!["bake".into(), i.clone(), "-o".into(), o("bb16.png")]),
            ("bumpbake", "f16 EXR", Some(me.clone()), vec!["bake".into(), i.clone(), "-o".into(), o("bb.exr")]),
            ("normal-heights", "8-bit PNG", find("normal-heights", dir), vec![i.clone(), o("nh.png")]),
            (
                "nvcompress -tonormal",
                "RGBA8 DDS",
                find("nvcompress", dir),
                vec!["-tonormal".into(), "-rgb".into(), "-nomips".into(), "-nocuda".into(), i.clone(), o("nv.dds")],
            ),
            (
                "gegl:normal-map",
                "8-bit PNG",
                find("gegl", dir),
                vec![i.clone(), "-o".into(), o("gegl.png"), "--".into(), "gegl:normal-map".into()],
            ),
        ];
        for (tool, output, path, args) in tools {
            progress(&format!("{tool} on the {map} map at {size}² ..."));
            let Some(path) = path else {
                rows.push(PeerRow {
                    tool: tool.into(),
                    size,
                    map: map.into(),
                    output: output.into(),
                    seconds: None,
                    note: "not installed (make bench installs it)".into(),
                });
                continue;
            };
            let mut runs = Vec::new();
            let mut note = String::new();
            for _ in 0..repeats {
                match time(Command::new(&path).args(&args).env_remove("BUMPBAKE_VALIDATION")) {
                    Ok(t) => runs.push(t.as_secs_f64()),
                    Err(e) => {
                        note = e;
                        break;
                    }
                }
            }
            let seconds = (note.is_empty() && !runs.is_empty()).then(|| Spread::of_runs(runs));
            rows.push(PeerRow { tool: tool.into(), size, map: map.into(), output: output.into(), seconds, note });
        }
    }
    Ok(rows)
}
