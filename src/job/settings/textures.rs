//! [`TextureSpec`]: how a job's normal map is written, the same flags and scene keys for every
//! command that writes one (`bake` and `transfer` flatten it): EXR and PNG samples, DDS/KTX2
//! textures with their mip chain, and the roughness the chain implies.

use crate::io::{Compression, ExrDepth, MipNormals, PngBits, PngCompression, TextureFormat};
use std::path::PathBuf;

#[cfg(feature = "cli")]
use super::numbers::parse_finite;

/// The encodings of a job's normal map and its texture chain. Each field is a flag and a scene
/// key of every command that writes normal maps; `None` (or `false`) means not given, and
/// `resolve` holds the defaults.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct TextureSpec {
    /// EXR normal-map sample type: f16 or f32 [default: f16].
    #[cfg_attr(feature = "cli", arg(long, value_name = "D"))]
    pub depth: Option<ExrDepth>,

    /// EXR compression: none, rle, zip or piz (all lossless; zip, OpenEXR's own default, measured
    /// the fastest write and read back and the smallest file of those that shrink it)
    /// [default: zip].
    #[cfg_attr(feature = "cli", arg(long, value_name = "C"))]
    pub compression: Option<Compression>,

    /// PNG bits per sample: 8 or 16 [default: 16].
    #[cfg_attr(feature = "cli", arg(long, value_name = "N", value_parser = parse_bits))]
    pub bits: Option<PngBits>,

    /// PNG deflate effort: none, fastest, fast, balanced or high (see the README's benchmark)
    /// [default: fast].
    #[cfg_attr(feature = "cli", arg(long, value_name = "C"))]
    pub png_compression: Option<PngCompression>,

    /// DDS/KTX2 texel format: bc5, bc5-snorm, rg8, rgba8, rg16 or rgba16f [default: bc5].
    #[cfg_attr(feature = "cli", arg(long, value_name = "F"))]
    pub format: Option<TextureFormat>,

    /// DDS: write the legacy FourCC header (ATI2) that older loaders need, not DX10.
    #[cfg_attr(feature = "cli", arg(long))]
    pub dds_legacy: bool,

    /// KTX2: zstd supercompression, at LEVEL 1…22 [default when given: 3].
    #[cfg_attr(feature = "cli", arg(long, value_name = "LEVEL", num_args = 0..=1, default_missing_value = "3"))]
    pub zstd: Option<i32>,

    /// DDS/KTX2: levels written, level 0 included (1 = no mips) [default: the full chain to 1×1].
    #[cfg_attr(feature = "cli", arg(long, value_name = "N"))]
    pub mips: Option<u32>,

    /// How each mip level's normals are made: average (the normalized mean of the level-0
    /// normals over its footprint) or slope (the normal of the mean slope, i.e. of the
    /// box-filtered heights; tangent space) [default: average].
    #[cfg_attr(feature = "cli", arg(long, value_name = "M"))]
    pub mip_normals: Option<MipNormals>,

    /// Also write the roughness each mip level's normals imply (specular anti-aliasing): .dds
    /// or .ktx2 (BC4, every level), .exr (every level, f32) or .png (level 0, 16-bit).
    #[cfg_attr(feature = "cli", arg(long, value_name = "OUT"))]
    pub roughness: Option<PathBuf>,

    /// The roughness of level 0, perceptual, 0…1 [default: 0].
    #[cfg_attr(feature = "cli", arg(long, value_name = "R", value_parser = parse_finite))]
    pub base_roughness: Option<f64>,
}

/// `--bits`: 8 or 16.
pub(crate) fn parse_bits(s: &str) -> Result<PngBits, String> {
    match s.trim() {
        "8" => Ok(PngBits::Eight),
        "16" => Ok(PngBits::Sixteen),
        _ => Err(format!("PNG bits must be 8 or 16, not {s}")),
    }
}
