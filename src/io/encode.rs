//! Normal maps to OpenEXR (R, G, B = raw components in [−1, 1]) or PNG (RGB, each component
//! stored as round((n · 0.5 + 0.5) · max)), and derivatives to OpenEXR channels `B_u`, `B_v`.

use crate::error::{Error, Result};
use crate::field::{Derivatives, NormalMap};
use crate::io::AtomicFile;
use std::io::Write;
use std::path::Path;
use std::str::FromStr;

/// The file format an output path asks for, by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputFormat {
    /// `.exr`
    Exr,
    /// `.png`
    Png,
}

impl OutputFormat {
    /// The format for `path`'s extension (case-insensitive), or a usage error naming it.
    pub fn from_path(path: &Path) -> Result<Self> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("exr") => Ok(OutputFormat::Exr),
            Some("png") => Ok(OutputFormat::Png),
            Some(other) => Err(Error::Usage(format!(
                "{}: bumpbake cannot write .{other} files (use .exr or .png)",
                path.display()
            ))),
            None => Err(Error::Usage(format!("{}: no extension; use .exr or .png", path.display()))),
        }
    }
}

/// Sample type of EXR normal maps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ExrDepth {
    /// Half floats (the default: 11 bits of mantissa, ~0.03° of angle).
    #[default]
    F16,
    /// Full floats.
    F32,
}

/// EXR compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    /// Uncompressed.
    None,
    /// Run-length.
    Rle,
    /// Lossless zlib over blocks of 16 scan lines (the default: OpenEXR's own default codec).
    #[default]
    Zip,
    /// Lossless wavelet; best on noisy data.
    Piz,
}

impl FromStr for Compression {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "none" => Ok(Compression::None),
            "rle" => Ok(Compression::Rle),
            "zip" => Ok(Compression::Zip),
            "piz" => Ok(Compression::Piz),
            _ => Err(format!("unknown compression '{s}' (expected none, rle, zip or piz)")),
        }
    }
}

impl FromStr for ExrDepth {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "f16" | "half" => Ok(ExrDepth::F16),
            "f32" | "float" => Ok(ExrDepth::F32),
            _ => Err(format!("unknown depth '{s}' (expected f16 or f32)")),
        }
    }
}

/// Bits per PNG sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PngBits {
    /// 8 bits.
    Eight,
    /// 16 bits (the default).
    #[default]
    Sixteen,
}

impl PngBits {
    /// The largest code value.
    pub fn max(self) -> f32 {
        match self {
            PngBits::Eight => 255.0,
            PngBits::Sixteen => 65535.0,
        }
    }
}

/// How to encode outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EncodeOptions {
    /// EXR normal-map sample type.
    pub depth: ExrDepth,
    /// EXR compression.
    pub compression: Compression,
    /// PNG bits.
    pub bits: PngBits,
}

/// The PNG code of a normal component: round((n · 0.5 + 0.5) · max), clamped to [0, max].
pub fn png_code(n: f32, bits: PngBits) -> u16 {
    let max = bits.max();
    ((n * 0.5 + 0.5) * max).round().clamp(0.0, max) as u16
}

fn exr_encoding(c: Compression) -> exr::prelude::Encoding {
    use exr::prelude::*;
    let compression = match c {
        self::Compression::None => exr::compression::Compression::Uncompressed,
        self::Compression::Rle => exr::compression::Compression::RLE,
        self::Compression::Zip => exr::compression::Compression::ZIP16,
        self::Compression::Piz => exr::compression::Compression::PIZ,
    };
    // Increasing line order keeps the file bytes the same whatever the thread count.
    Encoding { compression, blocks: Blocks::ScanLines, line_order: LineOrder::Increasing }
}

/// Writes `map` to `file` in `format`.
pub fn write_normals(file: &mut AtomicFile, map: &NormalMap, format: OutputFormat, options: &EncodeOptions) -> Result<()> {
    let path = file.target().to_path_buf();
    let err = |message: String| Error::Encode { path: path.clone(), message };
    match format {
        OutputFormat::Png => write_png(file, map, options.bits).map_err(|e| err(e.to_string())),
        OutputFormat::Exr => {
            use exr::prelude::*;
            let (w, h) = (map.width as usize, map.height as usize);
            let at = |p: Vec2<usize>| map.texels[p.y() * w + p.x()];
            let encoding = exr_encoding(options.compression);
            let result = match options.depth {
                ExrDepth::F16 => {
                    let channels = SpecificChannels::rgb(|p| {
                        let n = at(p);
                        (f16::from_f32(n[0]), f16::from_f32(n[1]), f16::from_f32(n[2]))
                    });
                    Image::from_encoded_channels((w, h), encoding, channels).write().to_buffered(&mut *file)
                }
                ExrDepth::F32 => {
                    let channels = SpecificChannels::rgb(|p| {
                        let n = at(p);
                        (n[0], n[1], n[2])
                    });
                    Image::from_encoded_channels((w, h), encoding, channels).write().to_buffered(&mut *file)
                }
            };
            result.map_err(|e| err(e.to_string()))
        }
    }
}

/// Writes the derivatives as a float EXR with channels `B_u` and `B_v` (always f32: they are
/// data with no fixed range, not colours).
pub fn write_derivatives(file: &mut AtomicFile, d: &Derivatives, compression: Compression) -> Result<()> {
    use exr::prelude::*;
    let path = file.target().to_path_buf();
    let w = d.width as usize;
    let channels = SpecificChannels::build()
        .with_channel("B_u")
        .with_channel("B_v")
        .with_pixel_fn(|p: Vec2<usize>| {
            let t = d.texels[p.y() * w + p.x()];
            (t[0], t[1])
        });
    Image::from_encoded_channels((w, d.height as usize), exr_encoding(compression), channels)
        .write()
        .to_buffered(&mut *file)
        .map_err(|e| crate::Error::Encode { path, message: e.to_string() })
}

fn write_png(file: &mut AtomicFile, map: &NormalMap, bits: PngBits) -> std::result::Result<(), png::EncodingError> {
    let mut encoder = png::Encoder::new(&mut *file, map.width, map.height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(match bits {
        PngBits::Eight => png::BitDepth::Eight,
        PngBits::Sixteen => png::BitDepth::Sixteen,
    });
    let mut writer = encoder.write_header()?;
    let mut stream = writer.stream_writer()?;
    let bytes_per_sample = if bits == PngBits::Eight { 1 } else { 2 };
    let mut row = Vec::with_capacity(map.width as usize * 3 * bytes_per_sample);
    for texels in map.texels.chunks_exact(map.width as usize) {
        row.clear();
        for n in texels {
            for &c in n {
                let code = png_code(c, bits);
                match bits {
                    PngBits::Eight => row.push(code as u8),
                    PngBits::Sixteen => row.extend_from_slice(&code.to_be_bytes()),
                }
            }
        }
        stream.write_all(&row)?;
    }
    stream.finish()?;
    Ok(())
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
