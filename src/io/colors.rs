//! Colour maps as output (a transfer's vertex colours, textures and IDs): a PNG holds codes,
//! sRGB-encoded for colour or as they are for data, 8 or 16 bits; an EXR holds linear values
//! (one channel, gray, RGB or RGBA); a DDS or KTX2 holds RGBA8 codes with the whole mip chain,
//! each level the box average in linear light of the one above (`math::mesh::texture`): KTX2
//! says sRGB (`R8G8B8A8_SRGB`) for colour, a DDS has the legacy RGBA bit masks every reader
//! takes, as the packs' do.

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
    /// A KTX2's zstd supercompression level.
    pub zstd: Option<i32>,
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
        None if super::Container::of(&path).is_some() => {
            let container = super::Container::of(&path).expect("checked");
            write_color_texture(file, width, height, texels, how, container)
        }
        None => Err(Error::Internal(format!("{}: a colour map is a .png, .exr, .dds or .ktx2 (resolve checks it)", path.display()))),
    }
}

/// A colour map as RGBA8 with its mip chain in `container`.
fn write_color_texture(file: &mut AtomicFile, width: u32, height: u32, texels: &[[f32; 4]], how: ColorFile, container: super::Container) -> Result<()> {
    let srgb = SrgbEncoder::new();
    let code = |v: f32, k: usize| if how.srgb && k < 3 { srgb.code(v) } else { (v.clamp(0.0, 1.0) * 255.0).round() as u8 };
    let bytes: Vec<u8> = texels
        .iter()
        .flat_map(|t| match how.channels {
            1 => [code(t[0], 0), code(t[0], 1), code(t[0], 2), 255],
            3 => [code(t[0], 0), code(t[1], 1), code(t[2], 2), 255],
            _ => [code(t[0], 0), code(t[1], 1), code(t[2], 2), code(t[3], 3)],
        })
        .collect();
    let chain = crate::math::mesh::texture::pyramid(width, height, bytes, how.srgb);
    let format = if how.srgb { super::TextureFormat::Rgba8Srgb } else { super::TextureFormat::Rgba8 };
    let zstd = if container == super::Container::Ktx2 { how.zstd } else { None };
    let layout = super::TextureLayout { container, format, width, height, levels: chain.levels, legacy: true, zstd };
    let mut writer = super::TextureWriter::new(file, layout)?;
    let mut at = 0;
    for k in 0..chain.levels {
        let (w, h) = crate::math::mesh::texture::level_size(width, height, k);
        let n = w as usize * h as usize;
        let level: Vec<u8> = chain.texels[at..at + n].iter().flat_map(|t| t.to_le_bytes()).collect();
        writer.write(k, 0, &level)?;
        at += n;
    }
    writer.finish()
}
