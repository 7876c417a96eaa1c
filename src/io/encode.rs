//! Normal maps to OpenEXR (R, G, B = raw components in [−1, 1]) or PNG (RGB, each component
//! stored as round((n · 0.5 + 0.5) · max)), and derivatives to OpenEXR channels `B_u`, `B_v`.

use crate::error::{Error, Result};
use crate::field::{Derivatives, NormalMap};
use crate::io::AtomicFile;
use std::io::{Seek, Write};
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
    encode_normals(file, map, format, options).map_err(|message| Error::Encode { path, message })
}

/// Encodes `map` in `format` to any seekable writer (a file, or memory for round trips).
pub fn encode_normals<W: Write + Seek>(
    out: &mut W,
    map: &NormalMap,
    format: OutputFormat,
    options: &EncodeOptions,
) -> std::result::Result<(), String> {
    match format {
        OutputFormat::Png => write_png(out, map, options.bits).map_err(|e| e.to_string()),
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
                    Image::from_encoded_channels((w, h), encoding, channels).write().to_buffered(out)
                }
                ExrDepth::F32 => {
                    let channels = SpecificChannels::rgb(|p| {
                        let n = at(p);
                        (n[0], n[1], n[2])
                    });
                    Image::from_encoded_channels((w, h), encoding, channels).write().to_buffered(out)
                }
            };
            result.map_err(|e| e.to_string())
        }
    }
}

/// Reads a normal map written by [`encode_normals`] back: EXR R, G, B as they are, PNG codes
/// as code / max · 2 − 1.
pub fn decode_normals(bytes: &[u8]) -> std::result::Result<NormalMap, String> {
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

fn write_png<W: Write>(out: &mut W, map: &NormalMap, bits: PngBits) -> std::result::Result<(), png::EncodingError> {
    let mut encoder = png::Encoder::new(out, map.width, map.height);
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
