//! `bumpbake bench`'s codec table: the PNG decoders and encoders a bake could use, each on the
//! same real-looking maps (the fractal terrain and the smooth closed-form map) at the bench's
//! sizes, with wall time, CPU seconds (every thread of the process), size, and whether it
//! streams and gives the same bytes every time. The 8-bit PNG encoders get the baked normal
//! map's codes from memory, as the bake's encoder thread gets them band by band.

use crate::report::spread::{median, secs, Spread};
use crate::error::{Error, Result};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// One codec on one map.
#[derive(Debug, Clone, Serialize)]
pub struct CodecRow {
    /// "decode 16-bit gray" or "encode 8-bit RGB".
    pub task: String,
    /// The codec and its settings.
    pub codec: String,
    /// "terrain" or "smooth".
    pub map: String,
    /// Side of the map.
    pub size: u32,
    /// Wall time.
    pub seconds: Spread,
    /// CPU seconds of the whole process over the run (median).
    pub cpu_seconds: f64,
    /// Encoded bytes (encoders), or the file's size (decoders).
    pub bytes: u64,
    /// Whether it takes or gives rows as they come, in bounded memory.
    pub streamed: bool,
    /// Whether two runs (and, for a threaded encoder, one thread against all) gave the same bytes.
    pub deterministic: bool,
}

/// CPU seconds this process has used so far, every thread.
pub(crate) fn cpu_seconds() -> f64 {
    // SAFETY: getrusage fills the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: as above; RUSAGE_SELF is always valid.
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) };
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

/// Runs `f` `repeats` times: its wall spread, median CPU seconds, and the last result.
fn timed<T>(repeats: usize, mut f: impl FnMut() -> Result<T>) -> Result<(Spread, f64, T)> {
    let (mut walls, mut cpus, mut last) = (Vec::new(), Vec::new(), None);
    for _ in 0..repeats.max(1) {
        let (t, c) = (Instant::now(), cpu_seconds());
        last = Some(f()?);
        walls.push(secs(t.elapsed()));
        cpus.push(cpu_seconds() - c);
    }
    Ok((Spread::of(walls), median(cpus), last.expect("ran at least once")))
}

fn png_err(path: &Path) -> impl Fn(png::DecodingError) -> Error + '_ {
    move |e| Error::Decode { path: path.to_path_buf(), message: e.to_string() }
}

/// The png crate, row by row (what `bumpbake bake` uses).
fn decode_png_rows(path: &Path) -> Result<u64> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut reader = png::Decoder::new(std::io::BufReader::with_capacity(1 << 20, file)).read_info().map_err(png_err(path))?;
    let mut sum = 0u64;
    while let Some(row) = reader.next_row().map_err(png_err(path))? {
        sum += row.data()[0] as u64;
    }
    Ok(sum)
}

/// zune-png, the whole image at once (it has no row interface).
fn decode_zune(path: &Path) -> Result<u64> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let mut decoder = zune_png::PngDecoder::new(zune_core::bytestream::ZCursor::new(&bytes));
    let pixels = decoder.decode_raw().map_err(|e| Error::Decode { path: path.to_path_buf(), message: format!("{e:?}") })?;
    Ok(pixels[0] as u64)
}

/// An 8-bit RGB PNG encoder under test.
#[derive(Debug, Clone, Copy)]
enum Encoder {
    /// The png crate with fdeflate and one filter (Adaptive tries each per row).
    Png(png::Filter),
    /// mtpng with zlib level 1, in stripes of one zlib stream, on `threads` threads.
    Mt { filter: Option<MtFilter>, threads: usize },
}

/// The fixed filters tried with mtpng.
#[derive(Debug, Clone, Copy)]
enum MtFilter {
    Up,
    Paeth,
}

impl Encoder {
    fn name(self) -> String {
        match self {
            Encoder::Png(f) => format!("png fdeflate, filter {f:?}"),
            Encoder::Mt { filter, threads } => {
                format!("mtpng zlib-1, filter {}, {threads} thread(s)", filter.map_or("adaptive".into(), |f| format!("{f:?}")))
            }
        }
    }

    /// Encodes `rgb` (rows of 3 bytes a texel) in bands of 256 rows, as the bake feeds it.
    fn encode(self, rgb: &[u8], width: u32, height: u32) -> std::result::Result<Vec<u8>, String> {
        let band = 256 * width as usize * 3;
        match self {
            Encoder::Png(filter) => {
                let mut out = Vec::new();
                {
                    let mut e = png::Encoder::new(&mut out, width, height);
                    e.set_color(png::ColorType::Rgb);
                    e.set_depth(png::BitDepth::Eight);
                    e.set_compression(png::Compression::Fast);
                    e.set_filter(filter);
                    let mut w = e.write_header().map_err(|e| e.to_string())?;
                    let mut s = w.stream_writer().map_err(|e| e.to_string())?;
                    for chunk in rgb.chunks(band) {
                        std::io::Write::write_all(&mut s, chunk).map_err(|e| e.to_string())?;
                    }
                    s.finish().map_err(|e| e.to_string())?;
                }
                Ok(out)
            }
            Encoder::Mt { filter, threads } => {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| e.to_string())?;
                let mut options = mtpng::encoder::Options::new();
                let e = |e: std::io::Error| e.to_string();
                options.set_thread_pool(&pool).map_err(e)?;
                options.set_compression_level(mtpng::CompressionLevel::Fast).map_err(e)?;
                options.set_streaming(true).map_err(e)?;
                if let Some(f) = filter {
                    let f = match f {
                        MtFilter::Up => mtpng::Filter::Up,
                        MtFilter::Paeth => mtpng::Filter::Paeth,
                    };
                    options.set_filter_mode(mtpng::Mode::Fixed(f)).map_err(e)?;
                }
                let mut header = mtpng::Header::new();
                header.set_size(width, height).map_err(e)?;
                header.set_color(mtpng::ColorType::Truecolor, 8).map_err(e)?;
                let mut enc = mtpng::encoder::Encoder::new(Vec::new(), &options);
                enc.write_header(&header).map_err(e)?;
                for chunk in rgb.chunks(band) {
                    enc.write_image_rows(chunk).map_err(e)?;
                }
                enc.finish().map_err(e)
            }
        }
    }
}

/// The codec rows for one map: `input` is its 16-bit PNG, `rgb` its baked normals' 8-bit codes.
pub fn run_map(map: &str, size: u32, input: &Path, rgb: &[u8], repeats: usize) -> Result<Vec<CodecRow>> {
    let mut rows = Vec::new();
    let file_bytes = std::fs::metadata(input).map_err(|e| Error::io(input, e))?.len();
    let decode = |name: &str, streamed: bool, f: &dyn Fn(&Path) -> Result<u64>| -> Result<CodecRow> {
        let (seconds, cpu_seconds, a) = timed(repeats, || f(input))?;
        Ok(CodecRow {
            task: "decode 16-bit gray".into(),
            codec: name.into(),
            map: map.into(),
            size,
            seconds,
            cpu_seconds,
            bytes: file_bytes,
            streamed,
            deterministic: f(input)? == a,
        })
    };
    rows.push(decode("png, row by row", true, &decode_png_rows)?);
    rows.push(decode("zune-png, whole image", false, &decode_zune)?);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let encoders = [
        Encoder::Png(png::Filter::Adaptive),
        Encoder::Png(png::Filter::Up),
        Encoder::Png(png::Filter::Sub),
        Encoder::Png(png::Filter::Paeth),
        Encoder::Mt { filter: None, threads: cores },
        Encoder::Mt { filter: Some(MtFilter::Up), threads: cores },
        Encoder::Mt { filter: Some(MtFilter::Paeth), threads: cores },
    ];
    for enc in encoders {
        let fail = |m: String| Error::Encode { path: Path::new("(memory)").to_path_buf(), message: m };
        let (seconds, cpu_seconds, bytes) = timed(repeats, || enc.encode(rgb, size, size).map_err(fail))?;
        let again = match enc {
            Encoder::Mt { filter, .. } => Encoder::Mt { filter, threads: 1 },
            other => other,
        };
        let deterministic = again.encode(rgb, size, size).map_err(fail)? == bytes;
        rows.push(CodecRow {
            task: "encode 8-bit RGB".into(),
            codec: enc.name(),
            map: map.into(),
            size,
            seconds,
            cpu_seconds,
            bytes: bytes.len() as u64,
            streamed: true,
            deterministic,
        });
    }
    Ok(rows)
}

/// The table `bumpbake bench` prints.
pub fn table(rows: &[CodecRow]) -> String {
    let mut s = String::from(
        "| task | codec | map | size | wall s (min–max) | CPU s | MiB | streamed | same bytes |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        s += &format!(
            "| {} | {} | {} | {}² | {:.3} ({:.3}–{:.3}) | {:.3} | {:.1} | {} | {} |\n",
            r.task,
            r.codec,
            r.map,
            r.size,
            r.seconds.median,
            r.seconds.min,
            r.seconds.max,
            r.cpu_seconds,
            r.bytes as f64 / (1 << 20) as f64,
            if r.streamed { "yes" } else { "no" },
            if r.deterministic { "yes" } else { "no" }
        );
    }
    s
}

/// What `bench --codecs` measured: the PNG codec rows and the OpenEXR rows.
#[derive(Debug, Clone, Serialize)]
pub struct CodecBench {
    /// The machine.
    pub machine: String,
    /// The device that baked the maps.
    pub device: String,
    /// PNG decoders and encoders on the terrain and the smooth map at each size.
    pub png: Vec<CodecRow>,
    /// OpenEXR against the OpenEXR library, on the terrain at each size.
    pub exr: Vec<crate::report::bench::codecs::exr::ExrBench>,
}

/// The codec tables alone (`bench --codecs`) at each of `sizes`, files under `dir`.
pub fn run_codecs(
    dir: &Path,
    device: Option<usize>,
    sizes: &[u32],
    repeats: usize,
    progress: &mut dyn FnMut(&str),
) -> Result<CodecBench> {
    use crate::io::{DecodeOptions, PngBits};
    let mut baker = crate::Baker::new(&crate::BakerOptions { device, ..Default::default() })?;
    let (mut png, mut exr) = (Vec::new(), Vec::new());
    for &size in sizes {
        let input = crate::report::bench::terrain::input_for(dir, size, progress)?;
        let map = crate::report::bench::terrain::baked_normals(&mut baker, &input, 4.0)?;
        let heights = crate::io::load_height(&input, &DecodeOptions::default())?;
        exr.push(crate::report::bench::codecs::exr::run(dir, size, &map, heights.texels(), repeats, progress)?);
        let (smooth, range) = crate::report::bench::terrain::smooth_input(dir, size)?;
        for (name, input, map) in [("terrain", input, Some(map)), ("smooth", smooth, None)] {
            progress(&format!("PNG codecs on the {name} map at {size}² ..."));
            let map = match map {
                Some(m) => m,
                None => crate::report::bench::terrain::baked_normals(&mut baker, &input, range)?,
            };
            let rgb: Vec<u8> = map.texels.as_flattened().iter().map(|&c| crate::io::png_code(c, PngBits::Eight) as u8).collect();
            drop(map);
            png.extend(run_map(name, size, &input, &rgb, repeats)?);
        }
    }
    Ok(CodecBench { machine: crate::report::machine(), device: baker.device().label(), png, exr })
}

/// The tables `bench --codecs` prints.
pub fn codecs_table(r: &CodecBench) -> String {
    let mut s = format!("Codecs on {} ({}).\n\n", r.machine, r.device);
    for e in &r.exr {
        s += &crate::report::bench::codecs::exr::table(e);
        s += "\n";
    }
    s += "PNG codecs on the same maps (decoders from the file, encoders from the baked codes in memory, in bands of 256 rows), median of runs:\n\n";
    s += &table(&r.png);
    s
}
