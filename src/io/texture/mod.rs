//! Texture outputs (DDS, KTX2): the texel formats they carry, the size of every mip level, and
//! the settings a job's texture outputs share. The bytes of each level are made on the device
//! (`glsl/encode.comp`); `dds.rs` and `ktx2.rs` write the containers' heads around them,
//! `writer.rs` the files, and `roughness.rs` the roughness chain as EXR or PNG.

pub mod dds;
pub mod ktx2;
pub mod roughness;
pub mod writer;

use crate::error::{Error, Result};
pub use crate::vocab::MipNormals;
use std::path::Path;

/// How a texture's texels are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum TextureFormat {
    /// BC5 (two BC4 channels, x and y), unsigned: x = code / 255 · 2 − 1.
    Bc5,
    /// BC5 with signed endpoints: x = code / 127 (0 is exact).
    #[cfg_attr(feature = "cli", value(name = "bc5-snorm"))]
    Bc5Snorm,
    /// Two 8-bit unsigned channels, x and y.
    Rg8,
    /// Four 8-bit unsigned channels, x, y, z and 255.
    Rgba8,
    /// Four 8-bit channels, sRGB-encoded colour and linear alpha (a transfer's colour maps in
    /// KTX2).
    #[cfg_attr(feature = "cli", value(skip))]
    Rgba8Srgb,
    /// Two 16-bit unsigned channels, x and y.
    Rg16,
    /// Four half floats, x, y, z and 1.
    Rgba16f,
    /// BC4, one unsigned channel (the roughness in DDS and KTX2).
    #[cfg_attr(feature = "cli", value(skip))]
    Bc4,
    /// One 32-bit float (the roughness as EXR and PNG take it).
    #[cfg_attr(feature = "cli", value(skip))]
    R32f,
    /// Three 32-bit floats, x, y and z: a chain's normals as floats, for a program that takes
    /// the levels as arrays (`job::memory`); no file output takes it.
    #[cfg_attr(feature = "cli", value(skip))]
    Rgb32f,
}

impl TextureFormat {
    /// The formats `--format` takes, by name (BC4 and R32F are the roughness's own).
    pub const NAMED: &'static [(&'static str, TextureFormat)] = &[
        ("bc5", TextureFormat::Bc5),
        ("bc5-snorm", TextureFormat::Bc5Snorm),
        ("rg8", TextureFormat::Rg8),
        ("rgba8", TextureFormat::Rgba8),
        ("rg16", TextureFormat::Rg16),
        ("rgba16f", TextureFormat::Rgba16f),
    ];

    /// `FORMAT` and `SNORM` in `glsl/encode.comp`.
    pub fn shader_ids(self) -> (u32, u32) {
        match self {
            TextureFormat::Bc5 => (0, 0),
            TextureFormat::Bc5Snorm => (0, 1),
            TextureFormat::Bc4 => (1, 0),
            TextureFormat::Rg8 => (2, 0),
            TextureFormat::Rgba8 | TextureFormat::Rgba8Srgb => (3, 0),
            TextureFormat::Rg16 => (4, 0),
            TextureFormat::Rgba16f => (5, 0),
            TextureFormat::R32f => (6, 0),
            TextureFormat::Rgb32f => (7, 0),
        }
    }

    /// Bytes of a 4×4 block, for the block-compressed formats.
    pub fn block_bytes(self) -> Option<u64> {
        match self {
            TextureFormat::Bc5 | TextureFormat::Bc5Snorm => Some(16),
            TextureFormat::Bc4 => Some(8),
            _ => None,
        }
    }

    /// Bytes of a texel, for the uncompressed formats.
    pub fn texel_bytes(self) -> u64 {
        match self {
            TextureFormat::Rg8 => 2,
            TextureFormat::Rgba8 | TextureFormat::Rgba8Srgb | TextureFormat::Rg16 | TextureFormat::R32f => 4,
            TextureFormat::Rgba16f => 8,
            TextureFormat::Rgb32f => 12,
            TextureFormat::Bc5 | TextureFormat::Bc5Snorm | TextureFormat::Bc4 => 0,
        }
    }

    /// Rows of texels one row of storage holds: 4 for blocks, else 1.
    pub fn rows_per_unit(self) -> u32 {
        if self.block_bytes().is_some() {
            4
        } else {
            1
        }
    }

    /// Bytes of one row of storage (a row of blocks, or of texels) of a level `width` wide.
    pub fn unit_row_bytes(self, width: u32) -> u64 {
        match self.block_bytes() {
            Some(b) => width.div_ceil(4) as u64 * b,
            None => width as u64 * self.texel_bytes(),
        }
    }

    /// Bytes of a `width` × `height` level.
    pub fn level_bytes(self, width: u32, height: u32) -> u64 {
        self.unit_row_bytes(width) * height.div_ceil(self.rows_per_unit()) as u64
    }

    /// Whether it stores x and y only, so that a renderer rebuilds z = √(1 − x² − y²).
    pub fn two_channel(self) -> bool {
        matches!(self, TextureFormat::Bc5 | TextureFormat::Bc5Snorm | TextureFormat::Rg8 | TextureFormat::Rg16)
    }

    /// Its name on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            TextureFormat::Bc5 => "bc5",
            TextureFormat::Bc5Snorm => "bc5-snorm",
            TextureFormat::Rg8 => "rg8",
            TextureFormat::Rgba8 => "rgba8",
            TextureFormat::Rgba8Srgb => "rgba8-srgb",
            TextureFormat::Rg16 => "rg16",
            TextureFormat::Rgba16f => "rgba16f",
            TextureFormat::Bc4 => "bc4",
            TextureFormat::R32f => "r32f",
            TextureFormat::Rgb32f => "rgb32f",
        }
    }
}

/// The container a texture output's extension names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Container {
    /// `.dds`
    Dds,
    /// `.ktx2`
    Ktx2,
}

impl Container {
    /// The container of `path`, if its extension names one.
    pub fn of(path: &Path) -> Option<Container> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("dds") => Some(Container::Dds),
            Some("ktx2") => Some(Container::Ktx2),
            _ => None,
        }
    }
}

/// What a job's texture outputs share.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TextureSettings {
    /// The normal map's texel format in DDS and KTX2.
    pub format: TextureFormat,
    /// Levels written at most, level 0 included (`None`: the full chain).
    pub mips: Option<u32>,
    /// How levels' normals are made.
    pub mip_normals: MipNormals,
    /// DDS: the legacy FourCC header (ATI2 / ATI1) instead of DX10.
    pub dds_legacy: bool,
    /// KTX2: zstd supercompression at this level.
    pub zstd: Option<i32>,
    /// Perceptual roughness of level 0 where no roughness map is given.
    pub base_roughness: f32,
    /// An artist's roughness map (perceptual, same size), as the cache names it.
    pub roughness_in: Option<String>,
}

impl TextureSettings {
    /// Levels of a `width` × `height` map's chain.
    pub fn levels(&self, width: u32, height: u32) -> u32 {
        let full = full_chain(width, height);
        self.mips.map_or(full, |m| m.clamp(1, full))
    }
}

/// Levels of a full chain for a `width` × `height` map: down to 1×1.
pub fn full_chain(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

/// The size of level `k`: max(1, floor(size / 2^k)) along each axis (a high mesh's textures'
/// mips are sized alike).
pub use crate::math::mesh::texture::level_size;

/// Refuses a texture format a map's normals cannot use: the two-channel formats rebuild z ≥ 0,
/// which holds in tangent space only.
pub fn check_format(format: TextureFormat, tangent_space: bool) -> Result<()> {
    if format.two_channel() && !tangent_space {
        return Err(Error::Usage(format!(
            "{} stores x and y and a renderer rebuilds z ≥ 0, which only tangent-space normals have; use --format rgba8 or rgba16f",
            format.name()
        )));
    }
    Ok(())
}
