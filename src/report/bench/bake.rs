//! `bumpbake bench`: throughput and per-stage times by map size, the bake shader against a copy
//! shader (roofline), end-to-end against decode + encode alone, the compression levels of each
//! format, start-up costs, and other normal-map bakers on the same input, each timed in the same
//! run. Medians with min and max; written to `results.json` and printed as a table.

use crate::report::bench::peers::PeerRow;
use crate::report::spread::{median, secs, Spread};
use crate::bake::{Baker, BakerOptions, Shape};
use crate::error::{Error, Result};
use crate::io::{self, Compression, DecodeOptions, EncodeOptions, ExrDepth, OutputFormat, PngBits, PngCompression};
use crate::job::{open, resolve, run_job, JobPlan, JobSpec, Origin};
use serde::Serialize;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// What to measure.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// Where inputs are generated (and kept) and outputs written.
    pub dir: PathBuf,
    /// Square map sizes for the stage table.
    pub sizes: Vec<u32>,
    /// Runs per measurement (the median is reported).
    pub repeats: usize,
    /// Sizes the other bakers run on; empty skips them.
    pub peer_sizes: Vec<u32>,
    /// Sizes the BC5 pipelines run on (`report/bench_bc5.rs`); empty skips them.
    pub bc5_sizes: Vec<u32>,
    /// Sizes of the codec table (`report/bench/codecs/png.rs`); empty skips it.
    pub codec_sizes: Vec<u32>,
    /// Device to bake on.
    pub device: Option<usize>,
    /// Measure only the roofline probe (for shader tuning).
    pub roofline_only: bool,
}

/// One size's row of the stage table.
#[derive(Debug, Clone, Serialize)]
pub struct SizeRow {
    /// Side of the map.
    pub size: u32,
    /// End to end: 16-bit PNG in, f16 EXR and 16-bit PNG out (the defaults), seconds.
    pub total: Spread,
    /// Megatexels per second end to end (median).
    pub mpx_per_s: f64,
    /// Decoding alone (every row, discarded).
    pub decode_alone: Spread,
    /// Encoding the same two outputs alone, from memory, both at once (sizes up to 8192).
    pub encode_alone: Option<Spread>,
    /// total / (decode alone + encode alone).
    pub overhead_ratio: Option<f64>,
    /// Medians of the bake's own stage times, seconds: gather/upload, GPU dispatch
    /// (timestamps), readback, waiting for the decoder, encoding after the last band.
    pub upload: f64,
    /// GPU time by timestamps.
    pub dispatch_gpu: f64,
    /// Readback copies.
    pub readback: f64,
    /// Waiting for the decoder.
    pub decode_wait: f64,
    /// Encoding after the last band.
    pub encode_tail: f64,
    /// Dispatches.
    pub tiles: usize,
    /// The GPU time in the pipeline over the same shader's time alone (the roofline probe's
    /// rate for the baker's shape, scaled to this size); the target is 1.5 or less.
    pub gpu_vs_alone: Option<f64>,
}

/// The roofline probe at one texels-per-invocation setting.
#[derive(Debug, Clone, Serialize)]
pub struct RooflineRow {
    /// The shader shape: "N texels" per invocation from registers, or "shared" memory tiles.
    pub shape: String,
    /// Bake dispatch, Mpx/s by GPU timestamps.
    pub bake_mpx_per_s: f64,
    /// Copy dispatch, Mpx/s.
    pub copy_mpx_per_s: f64,
    /// Bake / copy throughput.
    pub ratio: f64,
    /// Bytes per second the bake moves (16 B a texel).
    pub bake_gb_per_s: f64,
}

/// One compression setting's cost on a real-looking map.
#[derive(Debug, Clone, Serialize)]
pub struct CompressionRow {
    /// Format and level.
    pub name: String,
    /// Encode time.
    pub seconds: Spread,
    /// File size, bytes.
    pub bytes: u64,
}

/// Everything `bumpbake bench` measured.
#[derive(Debug, Clone, Serialize)]
pub struct BenchResults {
    /// The device.
    pub device: String,
    /// The machine (CPU model and cores).
    pub machine: String,
    /// Texels per invocation the baker chose for this device.
    pub texels_per_invocation: u32,
    /// The shader shape the baker chose for this device.
    pub shape: String,
    /// Per size.
    pub sizes: Vec<SizeRow>,
    /// Bake against copy, 2048×2048, per texels-per-invocation.
    pub roofline: Vec<RooflineRow>,
    /// Compression levels on the 4096² map's normals.
    pub compression: Vec<CompressionRow>,
    /// Start-up: opening the instance and device, and the first dispatch (shader compile on
    /// lavapipe) against a later one, seconds.
    pub startup: Startup,
    /// Other bakers, and bumpbake's CLI on the same inputs and output depth.
    pub peers: Vec<PeerRow>,
    /// The BC5 texture pipelines.
    pub bc5: Vec<crate::report::bench::codecs::bc5::Bc5Row>,
    /// PNG decoders and encoders on the same maps.
    pub codecs: Vec<crate::report::bench::codecs::CodecRow>,
}

/// What the first bake pays.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Startup {
    /// Whole processes, alternated: `bumpbake devices` (opens the instance, lists the devices)
    /// and `bumpbake bake` of a 256² 16-bit PNG to a 16-bit PNG (not with --roofline-only).
    pub processes: Option<crate::report::bench::startup::StartupProcesses>,
    /// Instance + device + submitter, in process.
    pub open: f64,
    /// First dispatch of a pipeline (GPU time), 2048².
    pub first_dispatch: f64,
    /// Median later dispatch, 2048².
    pub later_dispatch: f64,
}

fn file(path: &Path) -> Result<BufWriter<File>> {
    Ok(BufWriter::with_capacity(1 << 20, File::create(path).map_err(|e| Error::io(path, e))?))
}

/// The job `bumpbake bake IN -o n.exr -o n.png --strength 4` runs, in process, through the
/// same [`run_job`] (atomic writes included).
fn bake_once(baker: &mut Baker, input: &Path, out: &Path) -> Result<(Duration, crate::bake::BakeStats)> {
    let t = Instant::now();
    let spec = JobSpec { output: vec![out.join("n.exr"), out.join("n.png")], strength: Some(4.0), ..Default::default() };
    let job = resolve(&spec, input.to_path_buf(), input.display().to_string(), &Origin::Flags)?;
    let plan = JobPlan::new(&job)?;
    let opened = open(&job, &plan, false)?;
    let run = run_job(baker, &job, &plan, opened)?;
    Ok((t.elapsed(), run.stats))
}

fn decode_alone(input: &Path) -> Result<Duration> {
    let t = Instant::now();
    let mut source = io::open_rows(input, &DecodeOptions::default(), None)?;
    let mut rows = Vec::new();
    for _ in (0..source.height()).step_by(256) {
        rows.clear();
        source.read_rows(256, &mut rows)?;
    }
    Ok(t.elapsed())
}

/// Both encoders at once from a map in memory, in bands of 256 rows, as the bake feeds them.
fn encode_alone(map: &crate::vocab::NormalMap, out: &Path, options: &EncodeOptions) -> Result<Duration> {
    let t = Instant::now();
    let band = 256 * map.width as usize * 3;
    std::thread::scope(|s| -> Result<()> {
        let jobs: Vec<_> = [(OutputFormat::Exr, "e.exr"), (OutputFormat::Png, "e.png")]
            .into_iter()
            .map(|(format, name)| {
                let path = out.join(name);
                s.spawn(move || -> Result<()> {
                    let mut f = file(&path)?;
                    io::encode_normal_rows(&mut f, map.width, map.height, format, options, map.texels.as_flattened().chunks(band))
                        .map_err(|e| e.writing(&path))?;
                    f.flush().map_err(|e| Error::io(&path, e))
                })
            })
            .collect();
        for j in jobs {
            j.join().map_err(|_| Error::Internal("an encoder panicked".into()))??;
        }
        Ok(())
    })?;
    Ok(t.elapsed())
}

fn shape_name(shape: Shape) -> String {
    match shape {
        Shape::Texels(n) => format!("{n} texel(s), registers"),
        Shape::Block(n, r) => format!("{n}×{r} texels, registers"),
        Shape::Shared => "1 texel, shared-memory tile".into(),
    }
}

/// Runs the whole benchmark.
pub fn run(options: &BenchOptions, progress: &mut dyn FnMut(&str)) -> Result<BenchResults> {
    let dir = &options.dir;
    let out = dir.join("out");
    std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, e))?;
    let repeats = options.repeats.max(1);

    let t = Instant::now();
    let mut baker = Baker::new(&BakerOptions { device: options.device, ..Default::default() })?;
    let open = secs(t.elapsed());
    let device = baker.device().label();

    let mut sizes = Vec::new();
    for &size in options.sizes.iter().filter(|_| !options.roofline_only) {
        let input = crate::report::bench::terrain::input_for(dir, size, progress)?;
        progress(&format!("{size}² ..."));
        let mut totals = Vec::new();
        let mut stats = Vec::new();
        let mut decodes = Vec::new();
        for _ in 0..repeats {
            let (wall, s) = bake_once(&mut baker, &input, &out)?;
            totals.push(secs(wall));
            stats.push(s);
            decodes.push(secs(decode_alone(&input)?));
        }
        let encode = if size <= 8192 {
            let map = crate::report::bench::terrain::baked_normals(&mut baker, &input, 4.0)?;
            let runs: Result<Vec<f64>> = (0..repeats).map(|_| encode_alone(&map, &out, &EncodeOptions::default()).map(secs)).collect();
            Some(Spread::of(runs?))
        } else {
            None
        };
        let total = Spread::of(totals);
        let decode_alone = Spread::of(decodes);
        let pick = |f: &dyn Fn(&crate::bake::BakeStats) -> Duration| median(stats.iter().map(|s| secs(f(s))).collect());
        sizes.push(SizeRow {
            size,
            mpx_per_s: size as f64 * size as f64 / 1e6 / total.median,
            overhead_ratio: encode.map(|e| total.median / (decode_alone.median + e.median)),
            total,
            decode_alone,
            encode_alone: encode,
            upload: pick(&|s| s.upload),
            dispatch_gpu: pick(&|s| s.dispatch_gpu.unwrap_or_default()),
            readback: pick(&|s| s.readback),
            decode_wait: pick(&|s| s.decode_wait),
            encode_tail: pick(&|s| s.encode_tail),
            tiles: stats[0].tiles,
            gpu_vs_alone: None,
        });
    }

    progress("roofline ...");
    let side = 2048u32;
    let mpx = side as f64 * side as f64 / 1e6;
    let mut roofline = Vec::new();
    let processes = match options.roofline_only {
        true => None,
        false => Some(crate::report::bench::startup::run(&out, repeats, &crate::report::bench::terrain::input_for(dir, 256, progress)?)?),
    };
    let mut startup = Startup { processes, open, first_dispatch: 0.0, later_dispatch: 0.0 };
    for shape in
        [Shape::Texels(1), Shape::Texels(2), Shape::Texels(4), Shape::Texels(8), Shape::Block(4, 2), Shape::Block(8, 2), Shape::Shared]
    {
        if let Some(r) = baker.probe_roofline(side, side, shape, repeats)? {
            if shape == baker.shape() {
                startup.first_dispatch = secs(r.first_bake);
                startup.later_dispatch = secs(r.bake);
            }
            // Each size against the shape it bakes with (small maps may use another).
            let alone_mpx_per_s = mpx / secs(r.bake);
            for z in sizes.iter_mut().filter(|z| z.dispatch_gpu > 0.0 && baker.shape_for_size(z.size, z.size) == shape) {
                z.gpu_vs_alone = Some(z.dispatch_gpu / (z.size as f64 * z.size as f64 / 1e6 / alone_mpx_per_s));
            }
            roofline.push(RooflineRow {
                shape: shape_name(shape),
                bake_mpx_per_s: mpx / secs(r.bake),
                copy_mpx_per_s: mpx / secs(r.copy),
                ratio: secs(r.copy) / secs(r.bake),
                bake_gb_per_s: mpx * 1e6 * 16.0 / secs(r.bake) / 1e9,
            });
        }
    }

    if options.roofline_only {
        let none = Vec::new();
        return Ok(BenchResults {
            device,
            machine: crate::report::machine(),
            texels_per_invocation: baker.texels_per_invocation(),
            shape: shape_name(baker.shape()),
            sizes,
            roofline,
            compression: none,
            startup,
            peers: Vec::new(),
            bc5: Vec::new(),
            codecs: Vec::new(),
        });
    }
    progress("compression ...");
    let input = crate::report::bench::terrain::input_for(dir, 4096, progress)?;
    let map = crate::report::bench::terrain::baked_normals(&mut baker, &input, 4.0)?;
    let mut compression = Vec::new();
    let mut levels: Vec<(String, OutputFormat, EncodeOptions)> = Vec::new();
    for c in PngCompression::ALL {
        for bits in [PngBits::Eight, PngBits::Sixteen] {
            let n = if bits == PngBits::Eight { 8 } else { 16 };
            levels.push((
                format!("png{n} {}", c.name()),
                OutputFormat::Png,
                EncodeOptions { bits, png_compression: c, ..Default::default() },
            ));
        }
    }
    for (name, c) in [("none", Compression::None), ("rle", Compression::Rle), ("zip", Compression::Zip), ("piz", Compression::Piz)] {
        levels.push((
            format!("exr f16 {name}"),
            OutputFormat::Exr,
            EncodeOptions { depth: ExrDepth::F16, compression: c, ..Default::default() },
        ));
    }
    for (name, format, enc) in levels {
        let path = out.join("c.bin");
        let mut runs = Vec::new();
        // The slow levels once only: they are there to show why they are not the default.
        let n = if name.contains("high") || name.contains("balanced") { 1 } else { repeats };
        for _ in 0..n {
            let t = Instant::now();
            let mut f = file(&path)?;
            io::encode_normals(&mut f, &map, format, &enc)?;
            f.flush().map_err(|e| Error::io(&path, e))?;
            runs.push(secs(t.elapsed()));
        }
        let bytes = std::fs::metadata(&path).map_err(|e| Error::io(&path, e))?.len();
        compression.push(CompressionRow { name, seconds: Spread::of(runs), bytes });
    }
    drop(map);

    let mut codecs = Vec::new();
    for &size in &options.codec_sizes {
        let (smooth, range) = crate::report::bench::terrain::smooth_input(dir, size)?;
        for (name, input, strength) in [("terrain", crate::report::bench::terrain::input_for(dir, size, progress)?, 4.0), ("smooth", smooth, range)] {
            progress(&format!("codecs on the {name} map at {size}² ..."));
            let map = crate::report::bench::terrain::baked_normals(&mut baker, &input, strength)?;
            let rgb: Vec<u8> = map.texels.as_flattened().iter().map(|&c| io::png_code(c, PngBits::Eight) as u8).collect();
            drop(map);
            codecs.extend(crate::report::bench::codecs::run_map(name, size, &input, &rgb, repeats)?);
        }
    }

    let peers = crate::report::bench::peers::run(dir, &options.peer_sizes, repeats, progress)?;
    let bc5 = crate::report::bench::codecs::bc5::run(dir, &options.bc5_sizes, repeats, progress)?;
    Ok(BenchResults {
        device,
        machine: crate::report::machine(),
        texels_per_invocation: baker.texels_per_invocation(),
        shape: shape_name(baker.shape()),
        sizes,
        roofline,
        compression,
        startup,
        peers,
        bc5,
        codecs,
    })
}

/// The results as the table `bumpbake bench` prints (Markdown, for the README).
pub fn table(r: &BenchResults) -> String {
    let mut s = String::new();
    let ms = |v: f64| format!("{:.0}", v * 1e3);
    s += &format!("Device: {}; machine: {}; bake shader: {} per invocation.\n\n", r.device, r.machine, r.shape);
    s += "| size | total s (min–max) | Mpx/s | decode alone s | encode alone s | total ÷ (decode+encode) | upload ms | GPU ms | GPU ÷ alone | readback ms | decoder wait ms | encode tail ms | tiles |\n";
    s += "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for z in &r.sizes {
        s += &format!(
            "| {}² | {:.3} ({:.3}–{:.3}) | {:.1} | {:.3} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            z.size,
            z.total.median,
            z.total.min,
            z.total.max,
            z.mpx_per_s,
            z.decode_alone.median,
            z.encode_alone.map_or("–".into(), |e| format!("{:.3}", e.median)),
            z.overhead_ratio.map_or("–".into(), |v| format!("{v:.2}")),
            ms(z.upload),
            ms(z.dispatch_gpu),
            z.gpu_vs_alone.map_or("–".into(), |v| format!("{v:.2}")),
            ms(z.readback),
            ms(z.decode_wait),
            ms(z.encode_tail),
            z.tiles
        );
    }
    s += "\nRoofline (2048², GPU timestamps): the bake shader against a copy of the same bytes.\n\n";
    s += "| per invocation | bake Mpx/s | copy Mpx/s | bake ÷ copy | bake GB/s |\n|---|---|---|---|---|\n";
    for x in &r.roofline {
        s += &format!("| {} | {:.0} | {:.0} | {:.2} | {:.2} |\n", x.shape, x.bake_mpx_per_s, x.copy_mpx_per_s, x.ratio, x.bake_gb_per_s);
    }
    s += "\nEncoding the 4096² normal map (median s, size):\n\n| format | s (min–max) | MiB |\n|---|---|---|\n";
    for c in &r.compression {
        s += &format!(
            "| {} | {:.3} ({:.3}–{:.3}) | {:.1} |\n",
            c.name,
            c.seconds.median,
            c.seconds.min,
            c.seconds.max,
            c.bytes as f64 / (1 << 20) as f64
        );
    }
    if let Some(p) = &r.startup.processes {
        s += &format!(
        "\nStart-up, whole processes (medians, alternated runs): `bumpbake devices` {:.1} ms, a 256² `bumpbake bake` {:.1} ms ({:.1}–{:.1}): **{:.2}×** (target ≤ 1.5×).\n",
            p.devices.median * 1e3,
            p.bake.median * 1e3,
            p.bake.min * 1e3,
            p.bake.max * 1e3,
            p.ratio
        );
    }
    s += &format!(
        "In process: instance + device {:.1} ms; first dispatch {:.1} ms (shader compile), later {:.1} ms (2048², GPU time).\n",
        r.startup.open * 1e3,
        r.startup.first_dispatch * 1e3,
        r.startup.later_dispatch * 1e3
    );
    if !r.codecs.is_empty() {
        s += "\nPNG codecs on the same maps (decoders from the file, encoders from the baked codes in memory, in bands of 256 rows), median of runs:\n\n";
        s += &crate::report::bench::codecs::table(&r.codecs);
    }
    if !r.peers.is_empty() {
        s += "\nOther bakers, same 16-bit input, wall time of the whole command (median of runs):\n\n| tool | size | map | output | s (min–max) | note |\n|---|---|---|---|---|---|\n";
        for p in &r.peers {
            let t = p.seconds.map_or("–".into(), |t| format!("{:.3} ({:.3}–{:.3})", t.median, t.min, t.max));
            s += &format!("| {} | {}² | {} | {} | {} | {} |\n", p.tool, p.size, p.map, p.output, t, p.note);
        }
        let ratios = crate::report::bench::peers::ratios(&r.peers);
        if !ratios.is_empty() {
            s += "\nbumpbake's 8-bit PNG bake over the fastest peer with 8-bit output (targets: ≤ 0.33 at 4096², ≤ 0.25 at 8192²):\n\n| size | map | ratio | fastest peer |\n|---|---|---|---|\n";
            for (size, map, ratio, tool) in ratios {
                s += &format!("| {size}² | {map} | {ratio:.2} | {tool} |\n");
            }
        }
    }
    if !r.bc5.is_empty() {
        s += "\nA 16-bit PNG height map (smooth, closed form) to a BC5 DDS with its full mip chain, whole commands, median of runs:\n\n";
        s += &crate::report::bench::codecs::bc5::table(&r.bc5);
    }
    s
}
