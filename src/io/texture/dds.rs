//! The DDS header around level bytes made elsewhere, through the `ddsfile` crate's header
//! types: DX10, or the legacy FourCC (`ATI2`, `BC5S`, `ATI1`) older loaders need, or for RGBA8
//! the legacy bit masks (packed textures).

use super::TextureFormat;
use crate::error::{Error, Result};

/// The DDS header of a `width` × `height` texture of `levels` levels: "DDS ", the 124-byte
/// header and, unless `legacy`, the DX10 header. Level 0 follows, then each smaller level.
pub fn dds_header(format: TextureFormat, width: u32, height: u32, levels: u32, legacy: bool) -> Result<Vec<u8>> {
    use ddsfile::{AlphaMode, D3D10ResourceDimension, DxgiFormat, FourCC, Header, Header10, PixelFormat, PixelFormatFlags};
    let dxgi = match format {
        TextureFormat::Bc5 => DxgiFormat::BC5_UNorm,
        TextureFormat::Bc5Snorm => DxgiFormat::BC5_SNorm,
        TextureFormat::Bc4 => DxgiFormat::BC4_UNorm,
        TextureFormat::Rg8 => DxgiFormat::R8G8_UNorm,
        TextureFormat::Rgba8 => DxgiFormat::R8G8B8A8_UNorm,
        TextureFormat::Rgba8Srgb => DxgiFormat::R8G8B8A8_UNorm_sRGB,
        TextureFormat::Rg16 => DxgiFormat::R16G16_UNorm,
        TextureFormat::Rgba16f => DxgiFormat::R16G16B16A16_Float,
        TextureFormat::R32f => DxgiFormat::R32_Float,
        TextureFormat::Rgb32f => DxgiFormat::R32G32B32_Float,
    };
    let dds_err = |e: ddsfile::Error| Error::Internal(format!("DDS header: {e}"));
    let mut header = Header::new_dxgi(height, width, None, dxgi, Some(levels), None, None).map_err(dds_err)?;
    let mut out = b"DDS ".to_vec();
    if legacy {
        if matches!(format, TextureFormat::Rgba8 | TextureFormat::Rgba8Srgb) {
            // Uncompressed RGBA8 by its bit masks (what every DDS reader reads).
            header.spf = PixelFormat {
                flags: PixelFormatFlags::RGB | PixelFormatFlags::ALPHA_PIXELS,
                rgb_bit_count: Some(32),
                r_bit_mask: Some(0x0000_00ff),
                g_bit_mask: Some(0x0000_ff00),
                b_bit_mask: Some(0x00ff_0000),
                a_bit_mask: Some(0xff00_0000),
                ..Default::default()
            };
            header.write(&mut out).map_err(dds_err)?;
            return Ok(out);
        }
        let fourcc = match format {
            TextureFormat::Bc5 => FourCC::ATI2,
            TextureFormat::Bc5Snorm => FourCC::BC5_SNORM,
            TextureFormat::Bc4 => FourCC::ATI1,
            other => {
                return Err(Error::Usage(format!("--dds-legacy: the legacy DDS header has no {} format (drop --dds-legacy)", other.name())))
            }
        };
        header.spf = PixelFormat { flags: PixelFormatFlags::FOURCC, fourcc: Some(FourCC(fourcc)), ..Default::default() };
        header.write(&mut out).map_err(dds_err)?;
    } else {
        header.write(&mut out).map_err(dds_err)?;
        Header10::new(dxgi, false, D3D10ResourceDimension::Texture2D, 1, AlphaMode::Unknown).write(&mut out).map_err(dds_err)?;
    }
    Ok(out)
}
