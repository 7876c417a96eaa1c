//! Writing OpenEXR: one scan-line layer from chunks of rows, its blocks built and compressed
//! on every core, a run of them at a time (at least 32 lines, so a file of one-line blocks is
//! not a hand-over per line), and written in increasing line order (so the bytes do not depend
//! on the thread count) through exr's chunk writer, which writes the header and the offset
//! table.
//!
//! ZIP is compressed here with libdeflate at level 4, OpenEXR's own library and level (the
//! same sizes as OpenEXR's files; miniz_oxide, exr's, took 2.5× as long); the other codecs are
//! exr's.

use super::parallel::threads;
use crate::io::samples::{SampleRows, Samples};
use crate::io::formats::Compression;
use exr::block::chunk::{Chunk, CompressedBlock, CompressedScanLineBlock};
use exr::meta::attribute::SampleType;
use exr::meta::header::Header;
use half::slice::HalfFloatSliceExt;
use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::sync::{mpsc, Arc, Mutex};

/// libdeflate's level for ZIP blocks: OpenEXR's default.
const ZIP_LEVEL: i32 = 4;

/// Lines a thread builds and compresses at a time, at least.
const BATCH_ROWS: usize = 32;

fn exr_compression(c: Compression) -> exr::compression::Compression {
    match c {
        Compression::None => exr::compression::Compression::Uncompressed,
        Compression::Rle => exr::compression::Compression::RLE,
        Compression::Zip => exr::compression::Compression::ZIP16,
        Compression::Piz => exr::compression::Compression::PIZ,
    }
}

/// The file's blocks and how each channel takes its samples from the texels.
struct Layout {
    width: usize,
    height: usize,
    lines: usize,
    /// Components a texel.
    components: usize,
    /// Per channel in the file's (name) order: the texel component and its sample type.
    channels: Vec<(usize, SampleType)>,
    compression: Compression,
    headers: [Header; 1],
    bytes_per_line: usize,
}

/// A run of blocks' texels, their components in order: floats, or the half bits the bake
/// shader packed, copied from the rows; or where they lie in a map given whole.
enum Texels {
    Floats(Vec<f32>),
    Halves(Vec<u16>),
    Whole(std::ops::Range<usize>),
}

/// Texel components to build blocks from.
#[derive(Clone, Copy)]
enum View<'a> {
    Floats(&'a [f32]),
    Halves(&'a [u16]),
}

impl View<'_> {
    /// Components in all.
    fn len(&self) -> usize {
        match self {
            View::Floats(v) => v.len(),
            View::Halves(v) => v.len(),
        }
    }
}

/// Writes an EXR of one scan-line layer whose channels (name, sample type) are the components
/// of each texel in the rows, in that order.
pub(crate) fn write_exr_rows<W: Write + Seek, T: SampleRows>(
    out: &mut W,
    width: u32,
    height: u32,
    channels: &[(&str, SampleType)],
    compression: Compression,
    rows: impl Iterator<Item = T>,
) -> Result<(), String> {
    use exr::meta::attribute::{ChannelDescription, LineOrder};
    use exr::meta::header::LayerAttributes;
    use exr::meta::BlockDescription;
    let (w, h) = (width as usize, height as usize);
    // OpenEXR stores channels sorted by name; `order[i]` is the texel component of channel i.
    let mut order: Vec<usize> = (0..channels.len()).collect();
    order.sort_by_key(|&i| channels[i].0);
    let list = order.iter().map(|&i| ChannelDescription::named(channels[i].0, channels[i].1)).collect();
    let codec = exr_compression(compression);
    let mut header = Header::new("".into(), (w, h), list).with_encoding(codec, BlockDescription::ScanLines, LineOrder::Increasing);
    header.own_attributes = LayerAttributes::default();
    let layout = Arc::new(Layout {
        width: w,
        height: h,
        lines: codec.scan_lines_per_block(),
        components: channels.len(),
        channels: order.iter().map(|&i| (i, channels[i].1)).collect(),
        compression,
        headers: [header.clone()],
        bytes_per_line: w * channels.iter().map(|c| c.1.bytes_per_sample()).sum::<usize>(),
    });
    let mut mismatch = false;
    let written = exr::block::write(out, smallvec::smallvec![header], true, |_, writer| {
        write_blocks(&layout, rows, writer, &mut mismatch).map_err(|e| exr::error::Error::Invalid(e.into()))
    });
    if mismatch {
        return Err("internal: the packed samples do not fit this EXR's channels".into());
    }
    written.map_err(|e| e.to_string())
}

/// Cuts the rows into runs of blocks, compresses them on worker threads and writes the chunks
/// in line order, at most a few runs in flight.
fn write_blocks<T: SampleRows>(
    layout: &Arc<Layout>,
    rows: impl Iterator<Item = T>,
    writer: &mut impl exr::block::writer::ChunksWriter,
    mismatch: &mut bool,
) -> Result<(), String> {
    let per = BATCH_ROWS.div_ceil(layout.lines).max(1);
    let blocks = layout.height.div_ceil(layout.lines);
    let runs = blocks.div_ceil(per);
    // A run's texel components: its lines × width × components.
    let run_len = |r: usize| {
        let first = r * per * layout.lines;
        (layout.height.min(first + per * layout.lines) - first) * layout.width * layout.components
    };
    // A map given as one chunk (a whole normal map, heights, a pack) is read in place by the
    // workers; rows that come in bands are copied a run at a time.
    let mut rows = rows;
    let first = rows.next();
    let total = layout.width * layout.height * layout.components;
    let unpacked_whole: Vec<u16>;
    let whole = match first.as_ref().map(|c| c.samples()) {
        Some(Samples::F32(v)) if v.len() == total => Some(View::Floats(v)),
        Some(Samples::Half(words)) if layout.components == 3 && words.len() / 2 * 3 == total => {
            unpacked_whole = unpack_halves(words);
            Some(View::Halves(&unpacked_whole))
        }
        _ => None,
    };
    // Uncompressed blocks cost the workers little and the writing thread as much: one core is
    // left to the writer (4096² f16 normals: 0.10 s with one worker, 0.12 s with two; ZIP and
    // RLE take half the time with two).
    let workers = match layout.compression {
        Compression::None => threads().saturating_sub(1).max(1),
        _ => threads(),
    };
    let (jobs, queue) = mpsc::sync_channel::<(usize, Texels)>(threads());
    let queue = Arc::new(Mutex::new(queue));
    let (done, finished) = mpsc::channel::<Result<Vec<(usize, Chunk)>, String>>();
    std::thread::scope(|s| {
        for _ in 0..workers.min(runs).max(1) {
            let (queue, done, layout) = (queue.clone(), done.clone(), layout.clone());
            s.spawn(move || loop {
                let job = queue.lock().unwrap_or_else(|p| p.into_inner()).recv();
                let Ok((r, texels)) = job else { break };
                let view = match (&texels, whole) {
                    (Texels::Floats(v), _) => View::Floats(v),
                    (Texels::Halves(v), _) => View::Halves(v),
                    (Texels::Whole(range), Some(View::Floats(v))) => View::Floats(&v[range.clone()]),
                    (Texels::Whole(range), Some(View::Halves(v))) => View::Halves(&v[range.clone()]),
                    (Texels::Whole(_), None) => View::Floats(&[]),
                };
                if done.send(compress_run(&layout, r * per, view)).is_err() {
                    break;
                }
            });
        }
        drop(done);
        let mut sender = Sender { jobs, finished, ready: BTreeMap::new(), runs, sent: 0, received: 0, written: 0, limit: 2 * threads() };
        if whole.is_some() {
            let mut at = 0;
            for r in 0..runs {
                sender.send(Texels::Whole(at..at + run_len(r)), writer)?;
                at += run_len(r);
            }
            return sender.finish(writer);
        }
        let mut pending = (Vec::new(), Vec::new());
        if let Some(chunk) = &first {
            if !feed_chunk(chunk.samples(), layout.components, &mut pending, &run_len, &mut sender, writer)? {
                *mismatch = true;
                return sender.finish(writer);
            }
        }
        while sender.sent < runs {
            // None: the producer failed and reports why; exr then finds the file incomplete.
            let Some(chunk) = rows.next() else { break };
            if !feed_chunk(chunk.samples(), layout.components, &mut pending, &run_len, &mut sender, writer)? {
                *mismatch = true;
                break;
            }
        }
        sender.finish(writer)
    })
}

/// Hands one chunk's samples on (`false`: samples these channels cannot take).
fn feed_chunk(
    samples: Samples<'_>,
    components: usize,
    (floats, halves): &mut (Vec<f32>, Vec<u16>),
    run_len: &dyn Fn(usize) -> usize,
    sender: &mut Sender,
    writer: &mut impl exr::block::writer::ChunksWriter,
) -> Result<bool, String> {
    match samples {
        Samples::F32(v) => feed(v, floats, run_len, sender, writer, Texels::Floats)?,
        Samples::Half(words) if components == 3 => feed(&unpack_halves(words), halves, run_len, sender, writer, Texels::Halves)?,
        _ => return Ok(false),
    }
    Ok(true)
}

/// The bake shader's packed halves (x | y << 16, then z, per texel) as one half a component.
fn unpack_halves(words: &[u32]) -> Vec<u16> {
    words.chunks_exact(2).flat_map(|t| [t[0] as u16, (t[0] >> 16) as u16, t[1] as u16]).collect()
}

/// Hands `v` on a run at a time: a whole run straight from the chunk (one copy), a run split
/// across chunks through `pending`.
fn feed<V: Copy>(
    v: &[V],
    pending: &mut Vec<V>,
    run_len: &dyn Fn(usize) -> usize,
    sender: &mut Sender,
    writer: &mut impl exr::block::writer::ChunksWriter,
    wrap: fn(Vec<V>) -> Texels,
) -> Result<(), String> {
    let mut at = 0;
    while at < v.len() && sender.sent < sender.runs {
        let want = run_len(sender.sent) - pending.len();
        let take = want.min(v.len() - at);
        if pending.is_empty() && take == want {
            sender.send(wrap(v[at..at + want].to_vec()), writer)?;
        } else {
            pending.extend_from_slice(&v[at..at + take]);
            if take == want {
                sender.send(wrap(std::mem::take(pending)), writer)?;
            }
        }
        at += take;
    }
    Ok(())
}

/// The runs handed to the workers and their chunks written back in order.
struct Sender {
    jobs: mpsc::SyncSender<(usize, Texels)>,
    finished: mpsc::Receiver<Result<Vec<(usize, Chunk)>, String>>,
    /// Chunks compressed ahead of their turn.
    ready: BTreeMap<usize, Chunk>,
    /// Runs in all; handed out; come back; chunks written.
    runs: usize,
    sent: usize,
    received: usize,
    written: usize,
    /// Runs in flight at most.
    limit: usize,
}

impl Sender {
    fn send(&mut self, texels: Texels, writer: &mut impl exr::block::writer::ChunksWriter) -> Result<(), String> {
        self.jobs.send((self.sent, texels)).map_err(|_| "internal: the OpenEXR compression threads stopped".to_string())?;
        self.sent += 1;
        while self.in_flight() > self.limit {
            self.take_one(writer)?;
        }
        Ok(())
    }

    /// Runs handed out whose chunks have not come back.
    fn in_flight(&self) -> usize {
        self.sent - self.received
    }

    /// Waits for one run's chunks and writes what is next in line.
    fn take_one(&mut self, writer: &mut impl exr::block::writer::ChunksWriter) -> Result<(), String> {
        let chunks = self.finished.recv().map_err(|_| "internal: the OpenEXR compression threads stopped".to_string())??;
        self.received += 1;
        self.ready.extend(chunks);
        while let Some(chunk) = self.ready.remove(&self.written) {
            writer.write_chunk(self.written, chunk).map_err(|e| e.to_string())?;
            self.written += 1;
        }
        Ok(())
    }

    /// Writes every run handed out.
    fn finish(mut self, writer: &mut impl exr::block::writer::ChunksWriter) -> Result<(), String> {
        while self.in_flight() > 0 {
            self.take_one(writer)?;
        }
        Ok(())
    }
}

/// Builds and compresses the blocks of a run, the first block `first`.
fn compress_run(layout: &Layout, first: usize, texels: View<'_>) -> Result<Vec<(usize, Chunk)>, String> {
    let (w, n) = (layout.width, layout.components);
    let per_block = layout.lines * w * n;
    let mut out = Vec::new();
    // One line's components, deinterleaved once: as floats, or as the shader's halves.
    let mut floats = vec![vec![0f32; w]; n];
    let mut bits = vec![vec![0u16; w]; n];
    let mut halves = vec![half::f16::ZERO; w];
    let blocks = texels.len().div_ceil(per_block);
    for k in 0..blocks {
        let b = first + k;
        let range = k * per_block..((k + 1) * per_block).min(texels.len());
        let lines = range.len() / (w * n);
        let mut data = Vec::with_capacity(lines * layout.bytes_per_line);
        for y in 0..lines {
            let at = range.start + y * w * n;
            match texels {
                View::Floats(v) => deinterleave(&v[at..at + w * n], &mut floats),
                View::Halves(v) => deinterleave(&v[at..at + w * n], &mut bits),
            }
            for &(component, sample) in &layout.channels {
                match (sample, texels) {
                    (SampleType::F16, View::Halves(_)) => data.extend(bits[component].iter().flat_map(|h| h.to_le_bytes())),
                    (SampleType::F16, View::Floats(_)) => {
                        halves.convert_from_f32_slice(&floats[component]);
                        data.extend(halves.iter().flat_map(|h| h.to_bits().to_le_bytes()));
                    }
                    (_, View::Floats(_)) => data.extend(floats[component].iter().flat_map(|x| x.to_bits().to_le_bytes())),
                    (_, View::Halves(_)) => {
                        data.extend(bits[component].iter().flat_map(|&h| half::f16::from_bits(h).to_f32().to_bits().to_le_bytes()))
                    }
                }
            }
        }
        out.push((b, compress_block(layout, b * layout.lines, lines, data)?));
    }
    Ok(out)
}

/// A line of texels (its components interleaved) into one line per component.
fn deinterleave<V: Copy>(texels: &[V], out: &mut [Vec<V>]) {
    match out {
        [only] => only.copy_from_slice(texels),
        [a, b] => {
            for ((t, a), b) in texels.chunks_exact(2).zip(a.iter_mut()).zip(b.iter_mut()) {
                (*a, *b) = (t[0], t[1]);
            }
        }
        [a, b, c] => {
            for (((t, a), b), c) in texels.chunks_exact(3).zip(a.iter_mut()).zip(b.iter_mut()).zip(c.iter_mut()) {
                (*a, *b, *c) = (t[0], t[1], t[2]);
            }
        }
        _ => {
            let n = out.len();
            for (x, t) in texels.chunks_exact(n).enumerate() {
                for (o, &v) in out.iter_mut().zip(t) {
                    o[x] = v;
                }
            }
        }
    }
}

/// Compresses one block's bytes (per line, each channel's samples in turn, little-endian).
fn compress_block(layout: &Layout, y: usize, lines: usize, mut data: Vec<u8>) -> Result<Chunk, String> {
    let stored = match layout.compression {
        Compression::None => data,
        Compression::Zip => zip(&data),
        Compression::Rle | Compression::Piz => {
            // exr's codecs take the machine's byte order.
            if cfg!(target_endian = "big") {
                swap_to_native(&mut data, layout);
            }
            let index = exr::block::BlockIndex {
                layer: 0,
                pixel_position: exr::math::Vec2(0, y),
                pixel_size: exr::math::Vec2(layout.width, lines),
                level: exr::math::Vec2(0, 0),
            };
            return exr::block::UncompressedBlock { index, data }.compress_to_chunk(&layout.headers).map_err(|e| e.to_string());
        }
    };
    Ok(Chunk {
        layer_index: 0,
        compressed_block: CompressedBlock::ScanLine(CompressedScanLineBlock { y_coordinate: y as i32, compressed_pixels_le: stored }),
    })
}

/// OpenEXR's ZIP: the bytes split into even and odd halves, each stored as its difference to
/// the one before plus 128, deflated; stored raw where that would not shrink them.
fn zip(data: &[u8]) -> Vec<u8> {
    let mut split = vec![0u8; data.len()];
    let (even, odd) = split.split_at_mut(data.len().div_ceil(2));
    for ((e, o), pair) in even.iter_mut().zip(odd.iter_mut()).zip(data.chunks_exact(2)) {
        *e = pair[0];
        *o = pair[1];
    }
    if data.len() % 2 == 1 {
        even[even.len() - 1] = data[data.len() - 1];
    }
    for i in (1..split.len()).rev() {
        split[i] = split[i].wrapping_sub(split[i - 1]).wrapping_add(128);
    }
    let level = libdeflater::CompressionLvl::new(ZIP_LEVEL).unwrap_or_default();
    let mut deflate = libdeflater::Compressor::new(level);
    let mut packed = vec![0u8; deflate.zlib_compress_bound(split.len())];
    match deflate.zlib_compress(&split, &mut packed) {
        Ok(n) if n < data.len() => {
            packed.truncate(n);
            packed
        }
        _ => data.to_vec(),
    }
}

/// Little-endian samples to the machine's order (big-endian machines only).
fn swap_to_native(data: &mut [u8], layout: &Layout) {
    let mut at = 0;
    while at < data.len() {
        for &(_, sample) in &layout.channels {
            let size = sample.bytes_per_sample();
            for s in data[at..at + size * layout.width].chunks_exact_mut(size) {
                s.reverse();
            }
            at += size * layout.width;
        }
    }
}
