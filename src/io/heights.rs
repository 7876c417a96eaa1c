//! Height maps as output (height from normals): an EXR holds the heights as they are (one
//! channel, `Y`), a PNG holds h / range in one gray channel, so that a bake with the strength
//! times the range gives the same slopes back. AO and curvature maps, values in [0, 1], are
//! written the same way (f32 EXR, or range 1).

use super::atomic::AtomicFile;
use super::formats::{Compression, ExrDepth, PngBits};
use crate::error::{Error, Result};
use std::io::Write;

/// Writes `texels` (row-major, `width` × `height`) as a one-channel EXR, channel `Y`.
pub fn write_height_exr(file: &mut AtomicFile, width: u32, height: u32, texels: &[f32], depth: ExrDepth) -> Result<()> {
    use exr::meta::attribute::SampleType;
    let path = file.target().to_path_buf();
    let sample = match depth {
        ExrDepth::F16 => SampleType::F16,
        ExrDepth::F32 => SampleType::F32,
    };
    super::encode::write_exr_rows(file, width, height, &[("Y", sample)], Compression::default(), std::iter::once(texels))
        .map_err(Error::Codec)
        .map_err(|e| e.writing(&path))
}

/// Writes a map of values in [0, 1] (AO, curvature) as a one-channel f32 EXR, channel `Y`.
pub fn write_gray_exr(file: &mut AtomicFile, width: u32, height: u32, texels: &[f32], compression: Compression) -> Result<()> {
    use exr::meta::attribute::SampleType;
    let path = file.target().to_path_buf();
    super::encode::write_exr_rows(file, width, height, &[("Y", SampleType::F32)], compression, std::iter::once(texels))
        .map_err(Error::Codec)
        .map_err(|e| e.writing(&path))
}

/// Writes an AO or curvature map as its content says: an f32 EXR (`compression`), or a gray
/// PNG of `bits` (range 1).
pub fn write_gray(
    file: &mut AtomicFile,
    map: &crate::vocab::GrayMap,
    content: super::Content,
    compression: Compression,
    bits: PngBits,
) -> Result<()> {
    match content.gray_format() {
        Some(super::OutputFormat::Exr) => write_gray_exr(file, map.width, map.height, &map.texels, compression),
        Some(super::OutputFormat::Png) => write_height_png(file, map.width, map.height, &map.texels, 1.0, bits),
        None => Err(Error::Internal(format!("{}: not an AO or curvature file", file.target().display()))),
    }
}

/// Writes object-space positions as a 3-channel (X, Y, Z) f32 EXR.
pub fn write_positions_exr(file: &mut AtomicFile, width: u32, height: u32, positions: &[[f32; 3]], compression: Compression) -> Result<()> {
    use exr::meta::attribute::SampleType;
    let path = file.target().to_path_buf();
    let channels = [("X", SampleType::F32), ("Y", SampleType::F32), ("Z", SampleType::F32)];
    super::encode::write_exr_rows(file, width, height, &channels, compression, std::iter::once(positions.as_flattened()))
        .map_err(Error::Codec)
        .map_err(|e| e.writing(&path))
}

/// Writes `texels / range` (0 where the range is 0) as a gray PNG of `bits`.
pub fn write_height_png(file: &mut AtomicFile, width: u32, height: u32, texels: &[f32], range: f64, bits: PngBits) -> Result<()> {
    let path = file.target().to_path_buf();
    let scale = if range > 0.0 { 1.0 / range } else { 0.0 };
    let max = bits.max() as f64;
    let code = |v: f32| ((v as f64 * scale).clamp(0.0, 1.0) * max).round() as u16;
    let encode = |out: &mut AtomicFile| -> std::result::Result<(), png::EncodingError> {
        let mut encoder = png::Encoder::new(out, width, height);
        encoder.set_color(png::ColorType::Grayscale);
        encoder.set_depth(match bits {
            PngBits::Eight => png::BitDepth::Eight,
            PngBits::Sixteen => png::BitDepth::Sixteen,
        });
        let mut writer = encoder.write_header()?;
        let mut stream = writer.stream_writer()?;
        let mut row = Vec::with_capacity(width as usize * 2);
        for chunk in texels.chunks_exact(width as usize) {
            row.clear();
            for &v in chunk {
                match bits {
                    PngBits::Eight => row.push(code(v) as u8),
                    PngBits::Sixteen => row.extend_from_slice(&code(v).to_be_bytes()),
                }
            }
            stream.write_all(&row)?;
        }
        stream.finish()
    };
    encode(file).map_err(|e| Error::Codec(e.to_string())).map_err(|e| e.writing(&path))
}
