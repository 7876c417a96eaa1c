//! How outputs are encoded: the format an output's extension names, and the encoders' options
//! (EXR sample type and compression, PNG bits and deflate effort).

use crate::error::Result;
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
    /// The image format `path`'s extension names (case-insensitive), if it is one.
    pub fn from_path(path: &Path) -> Option<Self> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("exr") => Some(OutputFormat::Exr),
            Some("png") => Some(OutputFormat::Png),
            _ => None,
        }
    }
}

/// Sample type of EXR normal maps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub enum ExrDepth {
    /// Half floats (the default: 11 bits of mantissa, ~0.03° of angle).
    #[default]
    F16,
    /// Full floats.
    F32,
}

/// EXR compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub enum Compression {
    /// Uncompressed.
    None,
    /// Run-length.
    Rle,
    /// Lossless zlib over blocks of 16 scan lines: the default, OpenEXR's own, because
    /// `bench --codecs` measured its write → read round trip the fastest of the lossless codecs
    /// that shrink the file, and its files the smallest, for bumpbake's float outputs (a 4096²
    /// f16 normal map: 1.14 s and 72.2 MiB against PIZ's 1.26 s and 73.8 MiB; f32 heights
    /// 0.87 s and 48.0 MiB against 1.19 s and 53.7 MiB). See docs/conventions.md.
    #[default]
    Zip,
    /// Lossless wavelet over blocks of 32 scan lines.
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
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

/// PNG deflate effort (the png crate's levels), chosen by `make bench`'s measurements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub enum PngCompression {
    /// Stored blocks, no compression.
    None,
    /// The png crate's `Fastest`.
    Fastest,
    /// The png crate's `Fast` (fdeflate): the default (see the README's benchmark table).
    #[default]
    Fast,
    /// The png crate's `Balanced` (zlib level 6 with adaptive filters).
    Balanced,
    /// The png crate's `High`.
    High,
}

impl PngCompression {
    /// Every level, fastest first.
    pub const ALL: [PngCompression; 5] =
        [PngCompression::None, PngCompression::Fastest, PngCompression::Fast, PngCompression::Balanced, PngCompression::High];

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            PngCompression::None => "none",
            PngCompression::Fastest => "fastest",
            PngCompression::Fast => "fast",
            PngCompression::Balanced => "balanced",
            PngCompression::High => "high",
        }
    }

    /// The row filter, where it is not the png crate's choice for the level: 8-bit `fast` rows
    /// get Paeth, which `bumpbake bench`'s codec table measured as small as the adaptive
    /// choice and 9–12 % faster (8192², terrain and smooth maps). 16-bit rows keep adaptive.
    pub(crate) fn filter(self, bits: PngBits) -> Option<png::Filter> {
        (self == PngCompression::Fast && bits == PngBits::Eight).then_some(png::Filter::Paeth)
    }

    pub(crate) fn png(self) -> png::Compression {
        match self {
            PngCompression::None => png::Compression::NoCompression,
            PngCompression::Fastest => png::Compression::Fastest,
            PngCompression::Fast => png::Compression::Fast,
            PngCompression::Balanced => png::Compression::Balanced,
            PngCompression::High => png::Compression::High,
        }
    }
}

impl FromStr for PngCompression {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        PngCompression::ALL
            .into_iter()
            .find(|c| c.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| format!("unknown PNG compression '{s}' (expected none, fastest, fast, balanced or high)"))
    }
}

/// How to encode outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct EncodeOptions {
    /// EXR normal-map sample type.
    pub depth: ExrDepth,
    /// EXR compression.
    pub compression: Compression,
    /// PNG bits.
    pub bits: PngBits,
    /// PNG deflate effort.
    pub png_compression: PngCompression,
}
