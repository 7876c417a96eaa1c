//! Normal maps to OpenEXR (R, G, B = raw components in [−1, 1]) or PNG (RGB, each component
//! stored as round((n · 0.5 + 0.5) · max)), and derivatives to OpenEXR channels `B_u`, `B_v`.

use super::formats::{Compression, EncodeOptions, ExrDepth, OutputFormat, PngBits};
use crate::error::{Error, Result};
use crate::io::AtomicFile;
use crate::vocab::{Derivatives, NormalMap};
use std::io::{Seek, Write};

/// One chunk of whole rows for an encoder: floats (x, y, z per texel for normals, B_u, B_v for
/// derivatives), or the words the bake shader packed for exactly this output (see `PACK` in
/// glsl/bake.glsl), which the encoder copies without converting.
#[derive(Debug, Clone, Copy)]
pub enum Samples<'a> {
    /// Float components.
    F32(&'a [f32]),
    /// 8-bit PNG codes, r | g << 8 | b << 16 per texel.
    Png8(&'a [u32]),
    /// 16-bit PNG codes, r | g << 16 then b per texel.
    Png16(&'a [u32]),
    /// Half floats, x | y << 16 then z per texel.
    Half(&'a [u32]),
}

/// What an encoder's row chunks can be.
pub trait SampleRows {
    /// The chunk's samples.
    fn samples(&self) -> Samples<'_>;
}

impl SampleRows for &[f32] {
    fn samples(&self) -> Samples<'_> {
        Samples::F32(self)
    }
}

impl SampleRows for Vec<f32> {
    fn samples(&self) -> Samples<'_> {
        Samples::F32(self)
    }
}

/// The PNG code of a normal component: round((n · 0.5 + 0.5) · max), clamped to [0, max].
pub fn png_code(n: f32, bits: PngBits) -> u16 {
    let max = bits.max();
    ((n * 0.5 + 0.5) * max).round().clamp(0.0, max) as u16
}

fn exr_compression(c: Compression) -> exr::compression::Compression {
    match c {
        self::Compression::None => exr::compression::Compression::Uncompressed,
        self::Compression::Rle => exr::compression::Compression::RLE,
        self::Compression::Zip => exr::compression::Compression::ZIP16,
        self::Compression::Piz => exr::compression::Compression::PIZ,
    }
}

/// Writes `map` to `file` in `format`.
pub fn write_normals(file: &mut AtomicFile, map: &NormalMap, format: OutputFormat, options: &EncodeOptions) -> Result<()> {
    let path = file.target().to_path_buf();
    encode_normals(file, map, format, options).map_err(|e| e.writing(&path))
}

/// Encodes `map` in `format` to any seekable writer (a file, or memory for round trips).
pub fn encode_normals<W: Write + Seek>(out: &mut W, map: &NormalMap, format: OutputFormat, options: &EncodeOptions) -> Result<()> {
    let rows = std::iter::once(map.texels.as_flattened());
    encode_normal_rows(out, map.width, map.height, format, options, rows)
}

/// Encodes a normal map that arrives as chunks of whole rows, top to bottom (x, y, z per
/// texel), so only a band of it need be in memory: PNG through the png crate's streaming
/// writer, EXR by scan-line blocks compressed in parallel. The bytes are the same however the
/// rows are chunked.
pub fn encode_normal_rows<W: Write + Seek, T: SampleRows>(
    out: &mut W,
    width: u32,
    height: u32,
    format: OutputFormat,
    options: &EncodeOptions,
    rows: impl Iterator<Item = T>,
) -> Result<()> {
    match format {
        OutputFormat::Png => write_png_rows(out, width, height, options, rows).map_err(|e| Error::Codec(e.to_string())),
        OutputFormat::Exr => {
            let sample = match options.depth {
                ExrDepth::F16 => exr::meta::attribute::SampleType::F16,
                ExrDepth::F32 => exr::meta::attribute::SampleType::F32,
            };
            write_exr_rows(out, width, height, &[("R", sample), ("G", sample), ("B", sample)], options.compression, rows)
                .map_err(Error::Codec)
        }
    }
}

/// Writes an EXR of one scan-line layer whose channels (name, sample type) are the components
/// of each texel in the rows, in that order. Blocks are compressed on exr's thread pool and
/// written in increasing line order, so the bytes do not depend on the thread count.
pub(crate) fn write_exr_rows<W: Write + Seek, T: SampleRows>(
    out: &mut W,
    width: u32,
    height: u32,
    channels: &[(&str, exr::meta::attribute::SampleType)],
    compression: Compression,
    rows: impl Iterator<Item = T>,
) -> std::result::Result<(), String> {
    use exr::block::writer::ChunksWriter;
    use exr::meta::attribute::{ChannelDescription, LineOrder, SampleType};
    use exr::meta::header::{Header, LayerAttributes};
    use exr::meta::BlockDescription;
    let (w, h) = (width as usize, height as usize);
    // OpenEXR stores channels sorted by name; `order[i]` is the texel component of channel i.
    let mut order: Vec<usize> = (0..channels.len()).collect();
    order.sort_by_key(|&i| channels[i].0);
    let list = order.iter().map(|&i| ChannelDescription::named(channels[i].0, channels[i].1)).collect();
    let compression = exr_compression(compression);
    let mut header = Header::new("".into(), (w, h), list).with_encoding(compression, BlockDescription::ScanLines, LineOrder::Increasing);
    header.own_attributes = LayerAttributes::default();
    let lines_per_block = compression.scan_lines_per_block();
    let n = channels.len();
    let samples: Vec<(usize, SampleType)> = order.iter().map(|&i| (i, channels[i].1)).collect();
    let bytes_per_texel: usize = samples.iter().map(|(_, s)| s.bytes_per_sample()).sum();
    let block_count = h.div_ceil(lines_per_block);
    // Sample bits per component, in row order: f32 bits, or f16 bits where the shader packed
    // halves.
    let mut pending: Vec<u32> = Vec::new();
    let mut half_input = false;
    let mut consumed = 0usize;
    let mut rows = rows;
    let mut next_block = 0usize;
    let mut mismatch = false;
    // Whole blocks are cut from the incoming rows; a block's bytes are, per line, each
    // channel's samples in native endianness (exr converts when compressing).
    let blocks = std::iter::from_fn(|| {
        if next_block == block_count {
            return None;
        }
        let y = next_block * lines_per_block;
        let lines = lines_per_block.min(h - y);
        let want = lines * w * n;
        while pending.len() - consumed < want {
            let Some(chunk) = rows.next() else {
                // The producer failed and reports why; exr then finds the file incomplete.
                return None;
            };
            // Drop what earlier blocks used before appending (never per block: a whole map
            // arrives as one chunk).
            pending.drain(..consumed);
            consumed = 0;
            match chunk.samples() {
                Samples::F32(v) => pending.extend(v.iter().map(|x| x.to_bits())),
                Samples::Half(words) if n == 3 => {
                    half_input = true;
                    for t in words.chunks_exact(2) {
                        pending.extend([t[0] & 0xFFFF, t[0] >> 16, t[1] & 0xFFFF]);
                    }
                }
                _ => {
                    mismatch = true;
                    return None;
                }
            }
        }
        let mut data = Vec::with_capacity(lines * w * bytes_per_texel);
        for line in pending[consumed..consumed + want].chunks_exact(w * n) {
            for &(component, sample) in &samples {
                let values = line.iter().skip(component).step_by(n);
                match (sample, half_input) {
                    (SampleType::F16, true) => values.for_each(|&b| data.extend_from_slice(&(b as u16).to_ne_bytes())),
                    (SampleType::F16, false) => {
                        values.for_each(|&b| data.extend_from_slice(&half::f16::from_f32(f32::from_bits(b)).to_ne_bytes()))
                    }
                    _ => values.for_each(|&b| data.extend_from_slice(&b.to_ne_bytes())),
                }
            }
        }
        consumed += want;
        let index = exr::block::BlockIndex {
            layer: 0,
            pixel_position: exr::math::Vec2(0, y),
            pixel_size: exr::math::Vec2(w, lines),
            level: exr::math::Vec2(0, 0),
        };
        next_block += 1;
        Some((next_block - 1, exr::block::UncompressedBlock { index, data }))
    });
    let written = exr::block::write(out, smallvec::smallvec![header], true, |meta, chunks| {
        chunks.on_progress(|_| ()).compress_all_blocks_parallel(&meta, blocks)
    });
    if mismatch {
        return Err("internal: the packed samples do not fit this EXR's channels".into());
    }
    written.map_err(|e| e.to_string())
}

/// Reads a normal map written by [`encode_normals`] back: EXR R, G, B as they are, PNG codes
/// as code / max · 2 − 1.
pub fn decode_normals(bytes: &[u8]) -> Result<NormalMap> {
    read_normals(bytes).map_err(Error::Codec)
}

fn read_normals(bytes: &[u8]) -> std::result::Result<NormalMap, String> {
    if bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        use exr::prelude::*;
        let image = read()
            .no_deep_data()
            .largest_resolution_level()
            .rgb_channels(
                |res, _| NormalMap { width: res.x() as u32, height: res.y() as u32, texels: vec![[0.0; 3]; res.area()] },
                |map: &mut NormalMap, p: Vec2<usize>, (r, g, b): (f32, f32, f32)| {
                    let w = map.width as usize;
                    map.texels[p.y() * w + p.x()] = [r, g, b];
                },
            )
            .first_valid_layer()
            .all_attributes()
            .from_buffered(std::io::Cursor::new(bytes))
            .map_err(|e| e.to_string())?;
        return Ok(image.layer_data.channel_data.pixels);
    }
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().map_err(|e| e.to_string())?;
    let mut buf = vec![0; reader.output_buffer_size().ok_or("PNG too large")?];
    let info = reader.next_frame(&mut buf).map_err(|e| e.to_string())?;
    if info.color_type != png::ColorType::Rgb {
        return Err(format!("expected an RGB normal map, found {:?}", info.color_type));
    }
    let data = &buf[..info.buffer_size()];
    let codes: Vec<f32> = match info.bit_depth {
        png::BitDepth::Eight => data.iter().map(|&b| b as f32 / 255.0).collect(),
        png::BitDepth::Sixteen => data.chunks_exact(2).map(|c| u16::from_be_bytes([c[0], c[1]]) as f32 / 65535.0).collect(),
        d => return Err(format!("unexpected PNG depth {d:?}")),
    };
    let texels = codes.chunks_exact(3).map(|c| [c[0] * 2.0 - 1.0, c[1] * 2.0 - 1.0, c[2] * 2.0 - 1.0]).collect();
    Ok(NormalMap { width: info.width, height: info.height, texels })
}

/// Writes the derivatives as a float EXR with channels `B_u` and `B_v` (always f32: they are
/// data with no fixed range, not colours).
pub fn write_derivatives(file: &mut AtomicFile, d: &Derivatives, compression: Compression) -> Result<()> {
    let path = file.target().to_path_buf();
    encode_derivative_rows(file, d.width, d.height, compression, std::iter::once(d.texels.as_flattened())).map_err(|e| e.writing(&path))
}

/// Encodes derivatives arriving as chunks of whole rows (B_u, B_v per texel), as
/// [`write_derivatives`] writes them.
pub fn encode_derivative_rows<W: Write + Seek, T: SampleRows>(
    out: &mut W,
    width: u32,
    height: u32,
    compression: Compression,
    rows: impl Iterator<Item = T>,
) -> Result<()> {
    use exr::meta::attribute::SampleType;
    write_exr_rows(out, width, height, &[("B_u", SampleType::F32), ("B_v", SampleType::F32)], compression, rows).map_err(Error::Codec)
}

fn write_png_rows<W: Write, T: SampleRows>(
    out: &mut W,
    width: u32,
    height: u32,
    options: &EncodeOptions,
    rows: impl Iterator<Item = T>,
) -> std::result::Result<(), png::EncodingError> {
    let bits = options.bits;
    let mut encoder = png::Encoder::new(out, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(match bits {
        PngBits::Eight => png::BitDepth::Eight,
        PngBits::Sixteen => png::BitDepth::Sixteen,
    });
    encoder.set_compression(options.png_compression.png());
    if let Some(filter) = options.png_compression.filter(bits) {
        encoder.set_filter(filter);
    }
    let mut writer = encoder.write_header()?;
    let mut stream = writer.stream_writer()?;
    let mut bytes = Vec::new();
    let mut written = 0u64;
    let mismatch = || png::EncodingError::IoError(std::io::Error::other("internal: packed codes of another PNG depth"));
    for chunk in rows {
        bytes.clear();
        let samples = match (chunk.samples(), bits) {
            (Samples::F32(v), PngBits::Eight) => {
                bytes.extend(v.iter().map(|&c| png_code(c, bits) as u8));
                v.len()
            }
            (Samples::F32(v), PngBits::Sixteen) => {
                v.iter().for_each(|&c| bytes.extend_from_slice(&png_code(c, bits).to_be_bytes()));
                v.len()
            }
            (Samples::Png8(words), PngBits::Eight) => {
                words.iter().for_each(|&t| bytes.extend_from_slice(&t.to_le_bytes()[..3]));
                3 * words.len()
            }
            (Samples::Png16(words), PngBits::Sixteen) => {
                for t in words.chunks_exact(2) {
                    for code in [t[0] & 0xFFFF, t[0] >> 16, t[1]] {
                        bytes.extend_from_slice(&(code as u16).to_be_bytes());
                    }
                }
                3 * (words.len() / 2)
            }
            _ => return Err(mismatch()),
        };
        stream.write_all(&bytes)?;
        written += samples as u64;
    }
    if written != width as u64 * height as u64 * 3 {
        // The producer failed and reports why; never finish a short image.
        return Err(png::EncodingError::IoError(std::io::Error::new(std::io::ErrorKind::UnexpectedEof, "the rows of the map ended early")));
    }
    stream.finish()?;
    Ok(())
}

/// Writes an RGBA8 image (a preview) as PNG.
pub fn write_rgba_png(file: &mut AtomicFile, width: u32, height: u32, pixels: &[[u8; 4]]) -> Result<()> {
    let path = file.target().to_path_buf();
    let encode = |out: &mut AtomicFile| -> std::result::Result<(), png::EncodingError> {
        let mut encoder = png::Encoder::new(out, width, height);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(pixels.as_flattened())?;
        writer.finish()
    };
    encode(file).map_err(|e| Error::Encode { path, message: e.to_string() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_codes_round_to_nearest() {
        assert_eq!(png_code(-1.0, PngBits::Eight), 0);
        assert_eq!(png_code(1.0, PngBits::Eight), 255);
        assert_eq!(png_code(0.0, PngBits::Eight), 128); // 127.5 rounds away from zero
        assert_eq!(png_code(0.0, PngBits::Sixteen), 32768);
        // 0.5 + 0.5·n = 200.6/255 must give 201, not the truncated 200.
        let n = (200.6f32 / 255.0 - 0.5) * 2.0;
        assert_eq!(png_code(n, PngBits::Eight), 201);
        assert_eq!(png_code(1.5, PngBits::Sixteen), 65535);
    }
}
