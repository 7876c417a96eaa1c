//! Normal maps to OpenEXR (R, G, B = raw components in [−1, 1]) or PNG (RGB, each component
//! stored as round((n · 0.5 + 0.5) · max)), and derivatives to OpenEXR channels `B_u`, `B_v`.

use super::formats::{Compression, EncodeOptions, ExrDepth, OutputFormat, PngBits};
use crate::error::{Error, Result};
use crate::io::AtomicFile;
use crate::vocab::{Derivatives, NormalMap};
use std::io::{Seek, Write};

pub use super::samples::{SampleRows, Samples};

/// The PNG code of a normal component: round((n · 0.5 + 0.5) · max), clamped to [0, max].
pub fn png_code(n: f32, bits: PngBits) -> u16 {
    let max = bits.max();
    ((n * 0.5 + 0.5) * max).round().clamp(0.0, max) as u16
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

pub(crate) use super::exr::write_exr_rows;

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
