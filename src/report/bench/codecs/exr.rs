//! `bumpbake bench --codecs`'s OpenEXR rows: bumpbake's writes, whole reads and streamed reads
//! against the OpenEXR library's own (PyPI's `OpenEXR` bindings, `bench/openexr_peer.py`, one
//! Python process kept up so its start-up is never timed), on the same data and the same
//! files, the two sides alternating run by run.
//!
//! The data: the bench terrain at W² baked to a normal map (3 channels, R G B) and its
//! heights (1 channel, Y), each as f16 and f32, in every compression bumpbake writes. Reads
//! are of bumpbake's files; each side's values are checked against the other's (the f64 sum of
//! every channel and the bits of 64 fixed texels).

use crate::report::spread::{secs, Spread};
use crate::error::{Error, Result};
use crate::io::{self, Compression, DecodeOptions, EncodeOptions, ExrDepth, NormalImage, OutputFormat};
use crate::vocab::NormalMap;
use serde::Serialize;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::time::Instant;

/// One task on one file layout, both sides.
#[derive(Debug, Clone, Serialize)]
pub struct ExrRow {
    /// "write", "read whole" or "read streamed".
    pub task: String,
    /// 1 (heights, Y) or 3 (normals, R G B).
    pub channels: usize,
    /// "f16" or "f32".
    pub depth: String,
    /// none, rle, zip or piz.
    pub compression: String,
    /// Side of the image.
    pub size: u32,
    /// bumpbake's file.
    pub bytes: u64,
    /// OpenEXR's file (writes).
    pub openexr_bytes: Option<u64>,
    /// bumpbake's wall time.
    pub bumpbake: Spread,
    /// OpenEXR's, or why there is none.
    pub openexr: std::result::Result<Spread, String>,
    /// Whether bumpbake read the values OpenEXR read (reads).
    pub same_values: Option<bool>,
}

/// What `bench --codecs` measured of OpenEXR.
#[derive(Debug, Clone, Serialize)]
pub struct ExrBench {
    /// The OpenEXR bindings' version, or why they did not run.
    pub openexr: String,
    /// Every row.
    pub rows: Vec<ExrRow>,
}

/// A Python with PyPI's OpenEXR bindings: `target/venv/bin/python` (what `make venv` makes),
/// else `python3`.
pub(crate) fn openexr_python() -> Option<PathBuf> {
    let venv = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/venv/bin/python");
    [venv, PathBuf::from("python3")]
        .into_iter()
        .find(|p| Command::new(p).args(["-c", "import OpenEXR, numpy"]).output().is_ok_and(|o| o.status.success()))
}

/// The peer process.
struct Peer {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
    version: String,
}

impl Peer {
    fn start() -> std::result::Result<Peer, String> {
        let python = openexr_python().ok_or("no Python with PyPI's OpenEXR bindings (make venv installs them in target/venv)")?;
        let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("bench/openexr_peer.py");
        let mut child = Command::new(&python)
            .arg(&script)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .map_err(|e| format!("{}: {e}", python.display()))?;
        let stdin = child.stdin.take().ok_or("no stdin")?;
        let stdout = BufReader::new(child.stdout.take().ok_or("no stdout")?);
        let mut peer = Peer { child, stdin, stdout, version: String::new() };
        let ready = peer.answer()?;
        peer.version = ready["openexr"].as_str().unwrap_or("?").to_string();
        Ok(peer)
    }

    fn answer(&mut self) -> std::result::Result<serde_json::Value, String> {
        let mut line = String::new();
        self.stdout.read_line(&mut line).map_err(|e| e.to_string())?;
        let v: serde_json::Value = serde_json::from_str(&line).map_err(|_| format!("openexr_peer.py said {line:?}"))?;
        match v.get("error").and_then(|e| e.as_str()) {
            Some(e) => Err(e.to_string()),
            None => Ok(v),
        }
    }

    fn ask(&mut self, command: serde_json::Value) -> std::result::Result<serde_json::Value, String> {
        writeln!(self.stdin, "{command}").and_then(|()| self.stdin.flush()).map_err(|e| e.to_string())?;
        self.answer()
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A channel's f64 sum and the bits of 64 fixed texels (as the peer computes them).
#[derive(Debug, PartialEq)]
struct Probe {
    sum: f64,
    bits: Vec<u32>,
}

fn probe(plane: &[f32]) -> Probe {
    let n = plane.len() as u64;
    let bits = (0..64u64).map(|i| plane[((i * 2654435761) % n) as usize].to_bits()).collect();
    Probe { sum: plane.iter().map(|&v| v as f64).sum(), bits }
}

fn same(ours: &[(String, Probe)], theirs: &serde_json::Value) -> bool {
    ours.iter().all(|(name, p)| {
        let t = &theirs["channels"][name];
        let bits: Vec<u32> = t["bits"].as_array().map_or(Vec::new(), |a| a.iter().filter_map(|v| v.as_u64()).map(|v| v as u32).collect());
        let sum = t["sum"].as_f64().unwrap_or(f64::NAN);
        bits == p.bits && (sum - p.sum).abs() <= 1e-9 * p.sum.abs().max(1.0)
    })
}

/// The layouts measured.
const COMPRESSIONS: [(&str, Compression); 4] =
    [("none", Compression::None), ("rle", Compression::Rle), ("zip", Compression::Zip), ("piz", Compression::Piz)];

/// Writes the map or the heights as an EXR at `path`.
fn write(path: &Path, data: &Data<'_>, depth: ExrDepth, compression: Compression) -> Result<()> {
    let mut out = BufWriter::with_capacity(1 << 20, std::fs::File::create(path).map_err(|e| Error::io(path, e))?);
    match data {
        Data::Normals(map) => io::encode_normals(&mut out, map, OutputFormat::Exr, &EncodeOptions { depth, compression, ..Default::default() })?,
        Data::Heights(w, texels) => {
            let sample = match depth {
                ExrDepth::F16 => exr::meta::attribute::SampleType::F16,
                ExrDepth::F32 => exr::meta::attribute::SampleType::F32,
            };
            io::encode::write_exr_rows(&mut out, *w, *w, &[("Y", sample)], compression, std::iter::once(*texels)).map_err(Error::Codec)?
        }
    }
    out.flush().map_err(|e| Error::io(path, e))
}

/// What is written: a normal map, or `w`² heights.
enum Data<'a> {
    Normals(&'a NormalMap),
    Heights(u32, &'a [f32]),
}

/// What a whole read gave.
enum Read {
    Normals(NormalImage),
    Heights(crate::vocab::HeightField),
}

/// Reads `path` whole as `bake` (heights) or `height` (a normal map) does.
fn read_whole(path: &Path, channels: usize) -> Result<Read> {
    Ok(match channels {
        3 => Read::Normals(NormalImage::load(path)?),
        _ => Read::Heights(io::load_height(path, &DecodeOptions::default())?),
    })
}

/// Each channel's probe of what a whole read gave (untimed).
fn probes(read: Read) -> Vec<(String, Probe)> {
    match read {
        Read::Normals(image) => {
            let map = image.into_map();
            let plane = |k: usize| map.texels.iter().map(|t| t[k]).collect::<Vec<f32>>();
            ["R", "G", "B"].iter().enumerate().map(|(k, n)| (n.to_string(), probe(&plane(k)))).collect()
        }
        Read::Heights(field) => vec![("Y".into(), probe(field.texels()))],
    }
}

/// Streams the height channel (Y, or R) through the streamed reader, 256 rows a band.
fn read_streamed(path: &Path) -> Result<f64> {
    let mut rows = io::open_rows(path, &DecodeOptions::default(), None)?;
    let mut band = Vec::new();
    let mut sum = 0.0;
    for _ in (0..rows.height()).step_by(256) {
        band.clear();
        rows.read_rows(256, &mut band)?;
        sum += band[0] as f64;
    }
    Ok(sum)
}

/// Runs every row at side `size`: `map` is the terrain's normals and `heights` its heights.
pub fn run(dir: &Path, size: u32, map: &NormalMap, heights: &[f32], repeats: usize, progress: &mut dyn FnMut(&str)) -> Result<ExrBench> {
    let dir = dir.join("exr");
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let mut peer = Peer::start();
    let openexr = match &peer {
        Ok(p) => format!("OpenEXR bindings {}", p.version),
        Err(e) => e.clone(),
    };
    let mut rows = Vec::new();
    let spread = |v: Vec<f64>| Spread::of(v);
    for channels in [3usize, 1] {
        let data = if channels == 3 { Data::Normals(map) } else { Data::Heights(size, heights) };
        let tag = if channels == 3 { "normals" } else { "heights" };
        // The f32 uncompressed file is what the peer's writes start from.
        let source = dir.join(format!("{tag}_source.exr"));
        write(&source, &data, ExrDepth::F32, Compression::None)?;
        for (depth_name, depth) in [("f16", ExrDepth::F16), ("f32", ExrDepth::F32)] {
            for (c_name, c) in COMPRESSIONS {
                progress(&format!("OpenEXR: {tag}, {depth_name}, {c_name} at {size}² ..."));
                let ours_path = dir.join(format!("{tag}_{depth_name}_{c_name}.exr"));
                let theirs_path = dir.join(format!("{tag}_{depth_name}_{c_name}_openexr.exr"));
                let row = |task: &str, bytes: u64| ExrRow {
                    task: task.into(),
                    channels,
                    depth: depth_name.into(),
                    compression: c_name.into(),
                    size,
                    bytes,
                    openexr_bytes: None,
                    bumpbake: Spread { median: 0.0, min: 0.0, max: 0.0 },
                    openexr: Err(String::new()),
                    same_values: None,
                };
                // Writes, alternating.
                let (mut ours, mut theirs, mut theirs_bytes, mut why) = (Vec::new(), Vec::new(), None, None);
                for _ in 0..repeats {
                    let t = Instant::now();
                    write(&ours_path, &data, depth, c)?;
                    ours.push(secs(t.elapsed()));
                    if let Ok(p) = peer.as_mut() {
                        let cmd = serde_json::json!({"op": "write", "from": source, "path": theirs_path, "compression": c_name, "depth": depth_name});
                        match p.ask(cmd) {
                            Ok(a) => {
                                theirs.push(a["seconds"].as_f64().unwrap_or(f64::NAN));
                                theirs_bytes = a["bytes"].as_u64();
                            }
                            Err(e) => why = Some(e),
                        }
                    }
                }
                let bytes = std::fs::metadata(&ours_path).map_err(|e| Error::io(&ours_path, e))?.len();
                let down = peer.as_ref().err().cloned();
                let side = |theirs: Vec<f64>, why: &Option<String>| match (&down, why) {
                    (Some(e), _) => Err(e.clone()),
                    (_, Some(e)) => Err(e.clone()),
                    _ => Ok(spread(theirs)),
                };
                rows.push(ExrRow { bumpbake: spread(ours), openexr: side(theirs, &why), openexr_bytes: theirs_bytes, ..row("write", bytes) });
                let _ = std::fs::remove_file(&theirs_path);

                // Whole reads of bumpbake's file, alternating, each side's values checked.
                let (mut ours, mut theirs, mut why, mut agree) = (Vec::new(), Vec::new(), None, None);
                for _ in 0..repeats {
                    let t = Instant::now();
                    let read = read_whole(&ours_path, channels)?;
                    ours.push(secs(t.elapsed()));
                    let mine = probes(read);
                    if let Ok(p) = peer.as_mut() {
                        match p.ask(serde_json::json!({"op": "read", "path": ours_path})) {
                            Ok(a) => {
                                theirs.push(a["seconds"].as_f64().unwrap_or(f64::NAN));
                                agree = Some(same(&mine, &a));
                            }
                            Err(e) => why = Some(e),
                        }
                    }
                }
                let openexr_read = side(theirs, &why);
                rows.push(ExrRow { bumpbake: spread(ours), openexr: openexr_read.clone(), same_values: agree, ..row("read whole", bytes) });

                // Streamed reads (the bake's), against the same OpenEXR whole reads.
                let mut ours = Vec::new();
                for _ in 0..repeats {
                    let t = Instant::now();
                    read_streamed(&ours_path)?;
                    ours.push(secs(t.elapsed()));
                }
                rows.push(ExrRow { bumpbake: spread(ours), openexr: openexr_read, ..row("read streamed", bytes) });
                let _ = std::fs::remove_file(&ours_path);
            }
        }
        let _ = std::fs::remove_file(&source);
    }
    Ok(ExrBench { openexr, rows })
}

/// The table `bench --codecs` prints (Markdown).
pub fn table(r: &ExrBench) -> String {
    let mut s = format!(
        "OpenEXR against the OpenEXR library ({}; whole reads with `separate_channels=True`, its faster form), median wall s (min–max) of alternating runs; reads are of bumpbake's file, streamed reads against the same whole reads:\n\n",
        r.openexr
    );
    s += "| task | channels | depth | compression | size | MiB bumpbake | MiB OpenEXR | bumpbake s | OpenEXR s | ratio | same values |\n";
    s += "|---|---|---|---|---|---|---|---|---|---|---|\n";
    let mib = |b: u64| format!("{:.1}", b as f64 / (1 << 20) as f64);
    for row in &r.rows {
        let (theirs, ratio) = match &row.openexr {
            Ok(t) => (format!("{:.3} ({:.3}–{:.3})", t.median, t.min, t.max), format!("{:.2}", row.bumpbake.median / t.median)),
            Err(e) => (format!("— ({e})"), "—".into()),
        };
        s += &format!(
            "| {} | {} | {} | {} | {}² | {} | {} | {:.3} ({:.3}–{:.3}) | {theirs} | {ratio} | {} |\n",
            row.task,
            row.channels,
            row.depth,
            row.compression,
            row.size,
            mib(row.bytes),
            row.openexr_bytes.map_or("—".into(), mib),
            row.bumpbake.median,
            row.bumpbake.min,
            row.bumpbake.max,
            match row.same_values {
                Some(true) => "yes",
                Some(false) => "**no**",
                None => "—",
            }
        );
    }
    // The measure the default compression of float outputs is chosen by.
    s += "\nbumpbake's write → read round trip (whole read) of each compression, medians:\n\n";
    s += "| channels | depth | compression | write + read s | MiB |\n|---|---|---|---|---|\n";
    for w in r.rows.iter().filter(|w| w.task == "write") {
        let read = r.rows.iter().find(|x| x.task == "read whole" && (x.channels, &x.depth, &x.compression) == (w.channels, &w.depth, &w.compression));
        if let Some(read) = read {
            s += &format!(
                "| {} | {} | {} | {:.3} | {} |\n",
                w.channels,
                w.depth,
                w.compression,
                w.bumpbake.median + read.bumpbake.median,
                mib(w.bytes)
            );
        }
    }
    s
}
