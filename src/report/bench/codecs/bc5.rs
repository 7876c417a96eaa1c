//! `bumpbake bench`'s texture pipeline: a smooth closed-form 16-bit PNG height map to a BC5
//! DDS with its full mip chain, three ways, each timed as whole commands in the same run:
//! bumpbake alone (`-o n.dds`), the two-step pipeline studios use (bumpbake's 8-bit PNG, then
//! `nvcompress -normal -bc5`), and `nvcompress -tonormal -bc5` from the heights. Level 0 of
//! each is decoded by `bcdec_rs` (z rebuilt) and compared with the exact normals and with
//! bumpbake's own f32 normals.

use crate::report::bc::decode_bc5;
use crate::report::bench::peers::{find, time};
use crate::report::spread::Spread;
use crate::report::bench::terrain::{smooth_field, smooth_input};
use crate::error::{Error, Result};
use crate::report::accuracy::angle_deg;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::Command;

/// One pipeline at one size.
#[derive(Debug, Clone, Serialize)]
pub struct Bc5Row {
    /// The pipeline.
    pub pipeline: String,
    /// Map side.
    pub size: u32,
    /// Wall time of its commands together (median, min, max), or `None` where it could not run.
    pub seconds: Option<Spread>,
    /// Level 0's mean angle to the exact normals, degrees.
    pub exact_mean: Option<f64>,
    /// Level 0's mean angle to bumpbake's own f32 normals, degrees.
    pub f32_mean: Option<f64>,
    /// Its wall time over bumpbake's, where both ran.
    pub ratio: Option<f64>,
    /// Why it is missing, or what to read into it.
    pub note: String,
}

impl Bc5Row {
    /// A pipeline that could not run, and why.
    fn missing(pipeline: &str, size: u32, note: String) -> Self {
        Bc5Row { pipeline: pipeline.into(), size, seconds: None, exact_mean: None, f32_mean: None, ratio: None, note }
    }
}

/// Level 0 of a BC5 DDS, decoded, with the file's size.
fn level0(path: &Path) -> Result<(Vec<[f64; 3]>, u32, u32)> {
    let dds = crate::report::bc::read_dds(path)?;
    let level = dds.levels.first().ok_or_else(|| Error::Decode { path: path.to_path_buf(), message: "no levels".into() })?;
    Ok((decode_bc5(level, dds.width, dds.height, dds.snorm), dds.width, dds.height))
}

fn mean_angle(a: &[[f64; 3]], b: impl Iterator<Item = [f64; 3]>) -> f64 {
    let (sum, n) = a.iter().zip(b).fold((0.0, 0usize), |(s, n), (x, y)| (s + angle_deg(*x, y), n + 1));
    sum / n.max(1) as f64
}

/// A pipeline: its name, its commands (program, arguments), the DDS it writes, a note.
type Pipeline<'a> = (&'a str, Vec<(PathBuf, Vec<String>)>, &'a PathBuf, &'a str);

/// Every pipeline at each of `sizes`, `repeats` runs each.
pub fn run(dir: &Path, sizes: &[u32], repeats: usize, progress: &mut dyn FnMut(&str)) -> Result<Vec<Bc5Row>> {
    let out = dir.join("out");
    std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, e))?;
    let me = std::env::current_exe().map_err(|e| Error::io(Path::new("bumpbake"), e))?;
    let nv = find("nvcompress", dir);
    let mut rows = Vec::new();
    for &size in sizes {
        progress(&format!("BC5 pipelines at {size}² ..."));
        let f = smooth_field(size);
        let (input, range) = smooth_input(dir, size)?;
        let s = |p: &Path| p.to_string_lossy().to_string();
        let bake = |extra: &[String]| {
            let mut args =
                vec!["bake".to_string(), s(&input), "--strength".into(), crate::vocab::shortest(range), "--wrap".into(), "repeat".into()];
            args.extend_from_slice(extra);
            args
        };
        // bumpbake's own f32 normals, once, untimed.
        let f32_path = out.join("bc5_f32.exr");
        time(Command::new(&me).args(bake(&["-o".into(), s(&f32_path), "--depth".into(), "f32".into()])).env_remove("BUMPBAKE_VALIDATION"))
            .map_err(|e| Error::Internal(format!("bumpbake's f32 bake for the BC5 benchmark: {e}")))?;
        let own = crate::io::decode_normals(&std::fs::read(&f32_path).map_err(|e| Error::io(&f32_path, e))?)?;
        let own_iter = || own.texels.iter().map(|n| n.map(|c| c as f64));
        let (dds, png8, two, tonormal) = (out.join("bb.dds"), out.join("bb8.png"), out.join("two.dds"), out.join("tonormal.dds"));
        let pipelines: Vec<Pipeline<'_>> = vec![
            ("bumpbake -o n.dds (BC5, full mips)", vec![(me.clone(), bake(&["-o".into(), s(&dds)]))], &dds, ""),
            (
                "bumpbake 8-bit PNG → nvcompress -normal -bc5",
                vec![
                    (me.clone(), bake(&["-o".into(), s(&png8), "--bits".into(), "8".into()])),
                    (nv.clone().unwrap_or_default(), vec!["-normal".into(), "-bc5".into(), "-nocuda".into(), s(&png8), s(&two)]),
                ],
                &two,
                "",
            ),
            (
                "nvcompress -tonormal -bc5",
                vec![(nv.clone().unwrap_or_default(), vec!["-tonormal".into(), "-bc5".into(), "-nocuda".into(), s(&input), s(&tonormal)])],
                &tonormal,
                "its own height scale, so its angles measure that, not the encoder",
            ),
        ];
        let mut ours = None;
        for (name, commands, output, note) in pipelines {
            if nv.is_none() && commands.iter().any(|(p, _)| p.as_os_str().is_empty()) {
                rows.push(Bc5Row::missing(name, size, "nvcompress is not installed (make bench installs it)".into()));
                continue;
            }
            let mut runs = Vec::new();
            let mut failed = String::new();
            'runs: for _ in 0..repeats {
                let mut total = 0.0;
                for (program, args) in &commands {
                    match time(Command::new(program).args(args).env_remove("BUMPBAKE_VALIDATION")) {
                        Ok(t) => total += t.as_secs_f64(),
                        Err(e) => {
                            failed = e;
                            break 'runs;
                        }
                    }
                }
                runs.push(total);
            }
            if !failed.is_empty() {
                rows.push(Bc5Row::missing(name, size, failed));
                continue;
            }
            let spread = Spread::of_runs(runs);
            let (decoded, _, _) = level0(output)?;
            let exact_mean = mean_angle(&decoded, f.exact.iter().copied());
            let f32_mean = mean_angle(&decoded, own_iter());
            let ours_s = *ours.get_or_insert(spread.median);
            rows.push(Bc5Row {
                pipeline: name.into(),
                size,
                seconds: Some(spread),
                exact_mean: Some(exact_mean),
                f32_mean: Some(f32_mean),
                ratio: Some(spread.median / ours_s),
                note: note.into(),
            });
        }
        // The f32 EXR itself, for scale.
        rows.push(Bc5Row {
            pipeline: "bumpbake f32 EXR (untimed; the reference for \"vs f32\")".into(),
            size,
            seconds: None,
            exact_mean: Some(mean_angle(&own_iter().collect::<Vec<_>>(), f.exact.iter().copied())),
            f32_mean: Some(0.0),
            ratio: None,
            note: String::new(),
        });
    }
    Ok(rows)
}

/// The rows as a Markdown table.
pub fn table(rows: &[Bc5Row]) -> String {
    let mut s = String::from("| pipeline | size | wall s (min–max) | ÷ bumpbake | level 0 mean° vs exact | mean° vs bumpbake f32 | note |\n|---|---|---|---|---|---|---|\n");
    let num = |v: Option<f64>, p: usize| v.map_or("–".to_string(), |v| format!("{v:.p$}"));
    for r in rows {
        let t = r.seconds.map_or("–".into(), |t| format!("{:.3} ({:.3}–{:.3})", t.median, t.min, t.max));
        s += &format!(
            "| {} | {}² | {} | {} | {} | {} | {} |\n",
            r.pipeline,
            r.size,
            t,
            num(r.ratio, 2),
            num(r.exact_mean, 4),
            num(r.f32_mean, 4),
            r.note
        );
    }
    s
}
