//! One block of a scan-line OpenEXR, decoded straight into f32 rows of the channels a caller
//! wants. bumpbake decodes what it writes and OpenEXR's defaults itself (none, RLE, ZIP, ZIPS,
//! PIZ; inflate by libdeflate, as OpenEXR itself does) and leaves the lossy codecs (PXR24,
//! B44, DWA) to exr. Each block's samples go once from the codec's output to the rows: no
//! second copy in scan-line order, no per-sample iterator.

use super::file::ExrFile;
use super::piz::{self, Plane};
use exr::compression::Compression;
use exr::meta::attribute::SampleType;
use half::slice::{HalfBitsSliceExt, HalfFloatSliceExt};
use std::ops::Range;

/// A thread's reusable buffers for decoding blocks.
pub(crate) struct BlockDecoder {
    stored: Vec<u8>,
    bytes: Vec<u8>,
    spare: Vec<u8>,
    words: Vec<u16>,
    inflate: libdeflater::Decompressor,
}

/// The byte order of a decoded block: the file's (little-endian) or, from exr's codecs, the
/// machine's.
#[derive(Clone, Copy)]
enum Order {
    Little,
    Native,
}

impl BlockDecoder {
    pub(crate) fn new() -> Self {
        Self { stored: Vec::new(), bytes: Vec::new(), spare: Vec::new(), words: Vec::new(), inflate: libdeflater::Decompressor::new() }
    }

    /// Reads and decodes the run of blocks `blocks` of `file`: channel `want[k]`'s rows of the
    /// run go to `out[k]` (the run's rows × the width).
    pub(crate) fn decode(&mut self, file: &ExrFile, blocks: Range<usize>, want: &[usize], out: &mut [&mut [f32]]) -> Result<(), String> {
        let mut stored = std::mem::take(&mut self.stored);
        let spans = file.read_batch(blocks.clone(), &mut stored);
        let result = spans.and_then(|spans| {
            let first = file.rows(blocks.start).start;
            for (b, span) in blocks.zip(spans) {
                let rows = file.rows(b);
                let w = file.width;
                let mut parts: Vec<&mut [f32]> =
                    out.iter_mut().map(|o| &mut o[(rows.start - first) * w..(rows.end - first) * w]).collect();
                self.decode_block(file, b, &stored[span], want, &mut parts)
                    .map_err(|e| format!("cannot read OpenEXR: the block at row {}: {e}", rows.start))?;
            }
            Ok(())
        });
        self.stored = stored;
        result
    }

    /// Decodes block `b`, whose stored bytes are `stored`, into `out`.
    fn decode_block(&mut self, file: &ExrFile, b: usize, stored: &[u8], want: &[usize], out: &mut [&mut [f32]]) -> Result<(), String> {
        let lines = file.rows(b).len();
        let raw = lines * file.line_bytes();
        // A writer stores a block raw where its codec would not shrink it.
        if stored.len() == raw {
            return from_lines(stored, Order::Little, file, lines, want, out);
        }
        match file.compression {
            Compression::Uncompressed => Err(format!("it holds {} bytes, not the {raw} of its lines", stored.len())),
            Compression::RLE => {
                unpack_runs(stored, raw, &mut self.spare)?;
                unpredict(&mut self.spare);
                interleave(&self.spare, &mut self.bytes);
                from_lines(&self.bytes, Order::Little, file, lines, want, out)
            }
            Compression::ZIP1 | Compression::ZIP16 => {
                self.spare.resize(raw, 0);
                let n = self.inflate.zlib_decompress(stored, &mut self.spare).map_err(|e| format!("its zlib data is corrupt ({e:?})"))?;
                if n != raw {
                    return Err(format!("it inflates to {n} bytes, not the {raw} of its lines"));
                }
                unpredict(&mut self.spare);
                interleave(&self.spare, &mut self.bytes);
                from_lines(&self.bytes, Order::Little, file, lines, want, out)
            }
            Compression::PIZ => {
                let planes: Vec<Plane> = file
                    .channels
                    .iter()
                    .map(|c| Plane { width: file.width, lines, words: c.bytes() / 2 })
                    .collect();
                piz::decompress(stored, &planes, &mut self.words)?;
                from_planes(&self.words, file, lines, want, out);
                Ok(())
            }
            _ => {
                use exr::block::chunk::{Chunk, CompressedBlock, CompressedScanLineBlock};
                let y = file.meta.headers[0].own_attributes.layer_position.y() + file.rows(b).start as i32;
                let chunk = Chunk {
                    layer_index: 0,
                    compressed_block: CompressedBlock::ScanLine(CompressedScanLineBlock {
                        y_coordinate: y,
                        compressed_pixels_le: stored.to_vec(),
                    }),
                };
                let block = exr::block::UncompressedBlock::decompress_chunk(chunk, &file.meta, false).map_err(|e| e.to_string())?;
                if block.data.len() != raw {
                    return Err(format!("it decodes to {} bytes, not the {raw} of its lines", block.data.len()));
                }
                from_lines(&block.data, Order::Native, file, lines, want, out)
            }
        }
    }
}

/// Scan-line order (per line, each channel's samples in turn) to the wanted rows.
fn from_lines(bytes: &[u8], order: Order, file: &ExrFile, lines: usize, want: &[usize], out: &mut [&mut [f32]]) -> Result<(), String> {
    let w = file.width;
    let mut at = 0;
    for y in 0..lines {
        for (c, channel) in file.channels.iter().enumerate() {
            let n = w * channel.bytes();
            let samples = bytes.get(at..at + n).ok_or("it is shorter than its lines")?;
            at += n;
            for (k, _) in want.iter().enumerate().filter(|(_, &i)| i == c) {
                convert(samples, channel.sample, order, &mut out[k][y * w..(y + 1) * w]);
            }
        }
    }
    Ok(())
}

/// PIZ's words, each channel's lines in turn, to the wanted rows.
fn from_planes(words: &[u16], file: &ExrFile, lines: usize, want: &[usize], out: &mut [&mut [f32]]) {
    let w = file.width;
    let mut start = 0;
    for (c, channel) in file.channels.iter().enumerate() {
        let per = channel.bytes() / 2;
        let plane = &words[start..start + lines * w * per];
        start += plane.len();
        for (k, _) in want.iter().enumerate().filter(|(_, &i)| i == c) {
            match channel.sample {
                SampleType::F16 => plane.reinterpret_cast::<half::f16>().convert_to_f32_slice(&mut out[k][..lines * w]),
                SampleType::F32 => {
                    for (d, p) in out[k].iter_mut().zip(plane.chunks_exact(2)) {
                        *d = f32::from_bits(p[0] as u32 | (p[1] as u32) << 16);
                    }
                }
                SampleType::U32 => {
                    for (d, p) in out[k].iter_mut().zip(plane.chunks_exact(2)) {
                        *d = (p[0] as u32 | (p[1] as u32) << 16) as f32;
                    }
                }
            }
        }
    }
}

/// One line of one channel's samples to floats.
fn convert(samples: &[u8], sample: SampleType, order: Order, dst: &mut [f32]) {
    let u16_of = |b: &[u8]| match order {
        Order::Little => u16::from_le_bytes([b[0], b[1]]),
        Order::Native => u16::from_ne_bytes([b[0], b[1]]),
    };
    let u32_of = |b: &[u8]| match order {
        Order::Little => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        Order::Native => u32::from_ne_bytes([b[0], b[1], b[2], b[3]]),
    };
    match sample {
        SampleType::F16 => {
            // Halves through a small stack buffer, so the slice conversion (F16C where the
            // processor has it) does the work.
            let mut bits = [0u16; 512];
            for (src, dst) in samples.chunks(1024).zip(dst.chunks_mut(512)) {
                let bits = &mut bits[..dst.len()];
                for (b, s) in bits.iter_mut().zip(src.chunks_exact(2)) {
                    *b = u16_of(s);
                }
                bits.reinterpret_cast::<half::f16>().convert_to_f32_slice(dst);
            }
        }
        SampleType::F32 => {
            for (d, s) in dst.iter_mut().zip(samples.chunks_exact(4)) {
                *d = f32::from_bits(u32_of(s));
            }
        }
        SampleType::U32 => {
            for (d, s) in dst.iter_mut().zip(samples.chunks_exact(4)) {
                *d = u32_of(s) as f32;
            }
        }
    }
}

/// OpenEXR's RLE: a signed count byte, then |count| literal bytes (negative) or one byte
/// repeated count + 1 times. Fills `out` with exactly `raw` bytes.
fn unpack_runs(data: &[u8], raw: usize, out: &mut Vec<u8>) -> Result<(), String> {
    out.clear();
    let mut at = 0;
    while at < data.len() {
        let count = data[at] as i8 as isize;
        at += 1;
        if count < 0 {
            let n = (-count) as usize;
            let literal = data.get(at..at + n).ok_or("its RLE data is cut short")?;
            out.extend_from_slice(literal);
            at += n;
        } else {
            let value = *data.get(at).ok_or("its RLE data is cut short")?;
            at += 1;
            out.resize(out.len() + count as usize + 1, value);
        }
        if out.len() > raw {
            return Err(format!("its RLE data unpacks past the {raw} bytes of its lines"));
        }
    }
    if out.len() != raw {
        return Err(format!("its RLE data unpacks to {} bytes, not the {raw} of its lines", out.len()));
    }
    Ok(())
}

/// Undoes the ZIP and RLE predictor: each byte was stored as its difference to the one before,
/// plus 128.
fn unpredict(bytes: &mut [u8]) {
    let mut previous = match bytes.first() {
        Some(&b) => b,
        None => return,
    };
    for b in &mut bytes[1..] {
        previous = previous.wrapping_add(b.wrapping_sub(128));
        *b = previous;
    }
}

/// Undoes the byte split: the first half of `separated` holds the even bytes, the second the odd.
fn interleave(separated: &[u8], out: &mut Vec<u8>) {
    out.clear();
    out.resize(separated.len(), 0);
    let (even, odd) = separated.split_at(separated.len().div_ceil(2));
    for ((pair, &e), &o) in out.chunks_exact_mut(2).zip(even).zip(odd) {
        pair[0] = e;
        pair[1] = o;
    }
    if separated.len() % 2 == 1 {
        out[separated.len() - 1] = even[even.len() - 1];
    }
}
