//! Colour maps as output (a transfer's vertex colours, textures and IDs): a PNG holds codes,
//! sRGB-encoded for colour or as they are for data, 8 or 16 bits; an EXR holds linear values.
//! One channel (gray), RGB or RGBA.

use super::atomic::AtomicFile;
use super::formats::{Compression, ExrDepth, OutputFormat, PngBits, PngCompression};
use crate::error::{Error, Result};
use crate::math::mesh::carried::SrgbEncoder;

/// How a colour map is written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColorFile {
    /// 1 (gray: the R channel), 3 (RGB) or 4 (RGBA).
    pub channels: usize,
    /// Whether a PNG's codes are sRGB (colour) rather than the values (data).
    pub srgb: bool,
    /// A PNG's bits.
    pub bits: PngBits,
    /// An EXR's samples.
    pub depth: ExrDepth,
    /// An EXR's compression.
    pub compression: Compression,
    /// A PNG's deflate effort (and row filter), as the normal map's.
    pub png: PngCompression,
}

/// Writes `texels` (linear RGBA, row-major) to `file` by its extension.
pub fn write_color(file: &mut AtomicFile, width: u32, height: u32, texels: &[[f32; 4]], how: ColorFile) -> Result<()> {
    let path = file.target().to_path_buf();
    let n = how.channels;
    match OutputFormat::from_path(&path) {
        Some(OutputFormat::Exr) => {
            use exr::meta::attribute::SampleType;
            let sample = match how.depth {
                ExrDepth::F16 => SampleType::F16,
                ExrDepth::F32 => SampleType::F32,
            };
            let names: &[&str] = match n {
                1 => &["Y"],
                3 => &["R", "G", "B"],
                _ => &["R", "G", "B", "A"],
            };
            let channels: Vec<(&str, SampleType)> = names.iter().map(|c| (*c, sample)).collect();
            let values: Vec<f32> = texels.iter().flat_map(|t| t[..n].iter().copied()).collect();
            super::encode::write_exr_rows(file, width, height, &channels, how.compression, std::iter::once(values.as_slice()))
                .map_err(Error::Codec)
                .map_err(|e| e.writing(&path))
        }
        Some(OutputFormat::Png) => {
            let max = how.bits.max();
            let srgb = SrgbEncoder::new();
            let code = |v: f32, k: usize| {
                let v = if how.srgb && k < 3 { srgb.encode(v) } else { v.clamp(0.0, 1.0) };
                (v * max).round() as u16
            };
            let encode = |out: &mut AtomicFile| -> std::result::Result<(), png::EncodingError> {
                let mut encoder = png::Encoder::new(out, width, height);
                encoder.set_color(match n {
                    1 => png::ColorType::Grayscale,
                    3 => png::ColorType::Rgb,
                    _ => png::ColorType::Rgba,
                });
                encoder.set_depth(match how.bits {
                    PngBits::Eight => png::BitDepth::Eight,
                    PngBits::Sixteen => png::BitDepth::Sixteen,
                });
                if how.srgb {
                    encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
                }
                encoder.set_compression(how.png.png());
                if let Some(filter) = how.png.filter(how.bits) {
                    encoder.set_filter(filter);
                }
                let mut writer = encoder.write_header()?;
                let mut stream = writer.stream_writer()?;
                let mut row = Vec::with_capacity(width as usize * n * 2);
                for chunk in texels.chunks_exact(width as usize) {
                    row.clear();
                    for t in chunk {
                        for (k, &v) in t[..n].iter().enumerate() {
                            match how.bits {
                                PngBits::Eight => row.push(code(v, k) as u8),
                                PngBits::Sixteen => row.extend_from_slice(&code(v, k).to_be_bytes()),
                            }
                        }
                    }
                    std::io::Write::write_all(&mut stream, &row)?;
                }
                stream.finish()
            };
            encode(file).map_err(|e| Error::Encode { path, message: e.to_string() })
        }
        _ => Err(Error::Internal(format!("{}: a colour map is a .png or .exr (resolve checks it)", path.display()))),
    }
}
