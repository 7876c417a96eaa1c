//! The roughness chain as OpenEXR (one channel `Y`, f32, every level as an EXR mip map, sizes
//! rounded down like the chain's) or as a 16-bit gray PNG of level 0. DDS and KTX2 roughness
//! goes through [`crate::io::TextureWriter`] like the normals.

use crate::error::{Error as BakeError, Result};
use crate::io::AtomicFile;

/// One level: width, height, values row-major.
pub type Level = (u32, u32, Vec<f32>);

/// Writes `levels` (level 0 first, the full chain down to 1×1) as a mip-mapped EXR.
pub fn write_roughness_exr(file: &mut AtomicFile, levels: Vec<Level>) -> Result<()> {
    use exr::math::RoundingMode;
    use exr::prelude::*;
    let path = file.target().to_path_buf();
    let (w, h) = levels
        .first()
        .map(|l| (l.0 as usize, l.1 as usize))
        .ok_or_else(|| BakeError::Internal("a roughness chain without levels".into()))?;
    let data = levels.into_iter().map(|(_, _, v)| FlatSamples::F32(v)).collect();
    let channel = AnyChannel::new("Y", Levels::Mip { level_data: data, rounding_mode: RoundingMode::Down });
    // EXR mip maps are tiled.
    let encoding = Encoding { compression: Compression::ZIP16, blocks: Blocks::Tiles(Vec2(64, 64)), line_order: LineOrder::Increasing };
    let layer = Layer::new(Vec2(w, h), LayerAttributes::default(), encoding, AnyChannels::sort(smallvec::smallvec![channel]));
    let image = Image::from_layer(layer);
    image.write().non_parallel().to_buffered(file).map_err(|e| BakeError::Encode { path, message: e.to_string() })
}

/// Writes level 0 as a 16-bit gray PNG (code = round(65535 · roughness)).
pub fn write_roughness_png(file: &mut AtomicFile, width: u32, height: u32, values: &[f32]) -> Result<()> {
    let path = file.target().to_path_buf();
    let bytes: Vec<u8> = values.iter().flat_map(|&r| ((r.clamp(0.0, 1.0) * 65535.0).round() as u16).to_be_bytes()).collect();
    let encode = |out: &mut AtomicFile| -> std::result::Result<(), png::EncodingError> {
        let mut encoder = png::Encoder::new(out, width, height);
        encoder.set_color(png::ColorType::Grayscale);
        encoder.set_depth(png::BitDepth::Sixteen);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(&bytes)?;
        writer.finish()
    };
    encode(file).map_err(|e| BakeError::Encode { path, message: e.to_string() })
}
