//! The KTX 2.0 file head around level bytes made elsewhere, through the `ktx2` crate's header,
//! level index and Data Format Descriptor types, with its key/value data written here by the
//! specification (§3.11: sorted keys, NUL-terminated, 4-byte padding).

use super::TextureFormat;
use crate::error::{Error, Result};

/// Its `VkFormat`.
fn vk_format(format: TextureFormat) -> ktx2::Format {
    match format {
        TextureFormat::Bc5 => ktx2::Format::BC5_UNORM_BLOCK,
        TextureFormat::Bc5Snorm => ktx2::Format::BC5_SNORM_BLOCK,
        TextureFormat::Bc4 => ktx2::Format::BC4_UNORM_BLOCK,
        TextureFormat::Rg8 => ktx2::Format::R8G8_UNORM,
        TextureFormat::Rgba8 => ktx2::Format::R8G8B8A8_UNORM,
        TextureFormat::Rgba8Srgb => ktx2::Format::R8G8B8A8_SRGB,
        TextureFormat::Rg16 => ktx2::Format::R16G16_UNORM,
        TextureFormat::Rgba16f => ktx2::Format::R16G16B16A16_SFLOAT,
        TextureFormat::R32f => ktx2::Format::R32_SFLOAT,
        TextureFormat::Rgb32f => ktx2::Format::R32G32B32_SFLOAT,
    }
}

/// The bytes of a KTX2 file before its level data: the header, the level index, the DFD and
/// the key/value data, for `levels` (level 0 first: offset in the file, stored length,
/// uncompressed length). Its length does not depend on the levels' values.
pub fn ktx2_head(format: TextureFormat, width: u32, height: u32, levels: &[(u64, u64, u64)], zstd: bool) -> Result<Vec<u8>> {
    let (dfd, type_size) = ktx2::dfd::Basic::from_format(vk_format(format))
        .map_err(|e| Error::Internal(format!("KTX2 data format descriptor of {}: {e:?}", format.name())))?;
    let block = ktx2::dfd::Block::Basic(dfd).to_vec();
    let mut dfd_bytes = ((4 + block.len()) as u32).to_le_bytes().to_vec();
    dfd_bytes.extend_from_slice(&block);
    let kvd = key_values(&[("KTXorientation", "rd"), ("KTXwriter", concat!("bumpbake ", env!("CARGO_PKG_VERSION")))]);
    let index_end = (ktx2::Header::LENGTH + levels.len() * ktx2::LevelIndex::LENGTH) as u32;
    let kvd_offset = index_end + dfd_bytes.len() as u32;
    let header = ktx2::Header {
        format: Some(vk_format(format)),
        type_size,
        pixel_width: width,
        pixel_height: height,
        pixel_depth: 0,
        layer_count: 0,
        face_count: 1,
        level_count: levels.len() as u32,
        supercompression_scheme: zstd.then_some(ktx2::SupercompressionScheme::Zstandard),
        index: ktx2::Index {
            dfd_byte_offset: index_end,
            dfd_byte_length: dfd_bytes.len() as u32,
            kvd_byte_offset: kvd_offset,
            kvd_byte_length: kvd.len() as u32,
            sgd_byte_offset: 0,
            sgd_byte_length: 0,
        },
    };
    let mut bytes = header.as_bytes().to_vec();
    for &(byte_offset, byte_length, uncompressed_byte_length) in levels {
        bytes.extend_from_slice(&ktx2::LevelIndex { byte_offset, byte_length, uncompressed_byte_length }.as_bytes());
    }
    bytes.extend_from_slice(&dfd_bytes);
    bytes.extend_from_slice(&kvd);
    Ok(bytes)
}

/// Where a KTX2 file's first level may start after `head_len` bytes, and the alignment of
/// every level: lcm(texel block size, 4) uncompressed, 1 supercompressed (§3.9.7).
pub fn ktx2_alignment(format: TextureFormat, zstd: bool) -> u64 {
    if zstd {
        return 1;
    }
    let block = format.block_bytes().unwrap_or(format.texel_bytes());
    let gcd = |mut a: u64, mut b: u64| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a
    };
    block * 4 / gcd(block, 4)
}

/// Key/value entries in the order given (which must be sorted by key): each its length, key,
/// NUL, value, NUL, padded to 4 bytes.
fn key_values(entries: &[(&str, &str)]) -> Vec<u8> {
    let mut out = Vec::new();
    for (key, value) in entries {
        let len = key.len() + 1 + value.len() + 1;
        out.extend_from_slice(&(len as u32).to_le_bytes());
        out.extend_from_slice(key.as_bytes());
        out.push(0);
        out.extend_from_slice(value.as_bytes());
        out.push(0);
        out.resize(out.len().next_multiple_of(4), 0);
    }
    out
}
