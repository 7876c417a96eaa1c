//! `bumpbake bench --decode`: bakes whose input is the slow stage, against that stage alone. For
//! each size, the smooth map (16-bit, slow to inflate) and the fractal terrain, as 16-bit PNGs:
//! a whole `bumpbake bake IN -o OUT.png --bits 8` process against Pillow (libpng) decoding the
//! same file, alternated so both see the same machine, and normal-heights' bake of it where it
//! is installed (reported, not a target: no schedule beats the decode). The target is a wall
//! time of at most 1.25× the decode alone at 8192², 1.35× at 4096².

use crate::report::bench::peers::{find, time};
use crate::report::spread::Spread;
use crate::error::{Error, Result};
use serde::Serialize;
use std::path::Path;
use std::process::Command;

/// One map at one size.
#[derive(Debug, Clone, Serialize)]
pub struct DecodeRow {
    /// `smooth` or `terrain`.
    pub map: String,
    /// Its side.
    pub size: u32,
    /// The PNG's size.
    pub bytes: u64,
    /// The whole bake, s.
    pub bake: Spread,
    /// Pillow's decode of the same file (`Image.load`, timed inside the interpreter), s.
    pub decode: Option<Spread>,
    /// bake / decode (medians).
    pub ratio: Option<f64>,
    /// The target for that ratio.
    pub target: f64,
    /// normal-heights' bake of the same file, s, where it is installed.
    pub normal_heights: Option<Spread>,
}

/// What `bench --decode` measured.
#[derive(Debug, Clone, Serialize)]
pub struct DecodeBench {
    /// The machine.
    pub machine: String,
    /// Runs per row.
    pub repeats: usize,
    /// Per map and size.
    pub rows: Vec<DecodeRow>,
}

/// The Python that has Pillow: Debian's (`python3-pil`), which a pyenv `python3` on PATH may
/// hide.
fn pillow_python() -> Option<&'static str> {
    ["/usr/bin/python3", "python3"]
        .into_iter()
        .find(|p| Command::new(p).args(["-c", "import PIL.Image"]).output().is_ok_and(|o| o.status.success()))
}

/// Pillow's decode time of `path`, s, timed by the interpreter around `load()` alone.
fn pillow_decode(python: &str, path: &Path) -> Result<f64> {
    let script = "import sys, time\nfrom PIL import Image\nim = Image.open(sys.argv[1])\nt = time.perf_counter()\nim.load()\nprint(time.perf_counter() - t)";
    let out = Command::new(python).args(["-c", script]).arg(path).output().map_err(|e| Error::Internal(format!("{python}: {e}")))?;
    String::from_utf8_lossy(&out.stdout).trim().parse().map_err(|_| {
        Error::Internal(format!("Pillow could not decode {}: {}", path.display(), String::from_utf8_lossy(&out.stderr).trim()))
    })
}

/// Measures every size in `sizes` with `repeats` runs a row, inputs under `dir/inputs`.
pub fn run(dir: &Path, sizes: &[u32], repeats: usize, progress: &mut dyn FnMut(&str)) -> Result<DecodeBench> {
    let me = std::env::current_exe().map_err(|e| Error::io(Path::new("bumpbake"), e))?;
    let python = pillow_python();
    let normal_heights = find("normal-heights", dir);
    let out = dir.join("decode_out.png");
    let mut rows = Vec::new();
    for &size in sizes {
        let (smooth, range) = crate::report::bench::terrain::smooth_input(dir, size)?;
        let terrain = crate::report::bench::terrain::input_for(dir, size, progress)?;
        for (map, input, strength) in [("smooth", smooth, range), ("terrain", terrain, 4.0)] {
            let bytes = std::fs::metadata(&input).map_err(|e| Error::io(&input, e))?.len();
            let bake = || -> Result<f64> {
                let mut cmd = Command::new(&me);
                cmd.arg("bake").arg(&input).arg("-o").arg(&out).args(["--bits", "8", "--strength"]).arg(strength.to_string());
                cmd.env_remove("BUMPBAKE_VALIDATION");
                time(&mut cmd).map(|d| d.as_secs_f64()).map_err(|e| Error::Internal(format!("bench's decode-bound bake: {e}")))
            };
            // One of each first, not counted: the page cache warms up.
            bake()?;
            if let Some(p) = python {
                pillow_decode(p, &input)?;
            }
            let (mut bakes, mut decodes, mut peers) = (Vec::new(), Vec::new(), Vec::new());
            for _ in 0..repeats {
                bakes.push(bake()?);
                if let Some(p) = python {
                    decodes.push(pillow_decode(p, &input)?);
                }
                if let Some(nh) = &normal_heights {
                    let mut cmd = Command::new(nh);
                    cmd.arg(&input).arg(dir.join("decode_nh.png"));
                    peers.push(time(&mut cmd).map(|d| d.as_secs_f64()).map_err(|e| Error::Internal(format!("normal-heights: {e}")))?);
                }
            }
            let bake = Spread::of(bakes);
            let decode = (!decodes.is_empty()).then(|| Spread::of(decodes));
            rows.push(DecodeRow {
                map: map.to_string(),
                size,
                bytes,
                bake,
                decode,
                ratio: decode.map(|d| bake.median / d.median),
                target: if size >= 8192 { 1.25 } else { 1.35 },
                normal_heights: (!peers.is_empty()).then(|| Spread::of(peers)),
            });
        }
    }
    let _ = std::fs::remove_file(&out);
    Ok(DecodeBench { machine: crate::report::machine(), repeats, rows })
}

/// The table `bench --decode` prints (Markdown).
pub fn table(r: &DecodeBench) -> String {
    let mut s = format!(
        "Decode-bound bakes on {} (median of {}): a whole `bumpbake bake IN -o OUT.png --bits 8` against Pillow decoding IN.\n\n",
        r.machine, r.repeats
    );
    s += "| map | size | PNG MB | bake s | Pillow decode s | ratio | target | normal-heights s |\n|---|---|---|---|---|---|---|---|\n";
    let opt = |v: Option<f64>, digits: usize| v.map_or("—".to_string(), |v| format!("{v:.digits$}"));
    for row in &r.rows {
        s += &format!(
            "| {} | {}² | {:.1} | {:.2} | {} | {} | {:.2} | {} |\n",
            row.map,
            row.size,
            row.bytes as f64 / 1e6,
            row.bake.median,
            opt(row.decode.map(|d| d.median), 2),
            opt(row.ratio, 2),
            row.target,
            opt(row.normal_heights.map(|d| d.median), 2),
        );
    }
    s
}
