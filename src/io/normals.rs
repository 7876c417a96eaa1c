//! Tangent-space normal maps as input (height from normals, a layer's detail): R, G and B are
//! the components, 8/16-bit codes mapped to [−1, 1] (2·code/max − 1), floats as they are.

use super::decode::load_height;
use super::pixels::{Channel, DecodeOptions};
use crate::error::{Error, Result};
use crate::vocab::{HeightField, NormalMap, SampleDepth};
use std::path::Path;

/// Reads a normal map's raw components (not normalized, the green convention as stored), and
/// the depth of its samples. A one- or two-channel image (gray, gray and alpha), or an EXR
/// without R, G and B, is refused: it is not a normal map.
pub fn load_normal_map(path: &Path) -> Result<(NormalMap, SampleDepth)> {
    let channels = channel_count(path)?;
    if channels < 3 {
        return Err(Error::Decode {
            path: path.to_path_buf(),
            message: format!("is not a normal map: it has {channels} channel(s), and a normal map has R, G and B (a height map? bake it)"),
        });
    }
    let read = |channel| load_height(path, &DecodeOptions { channel, invert: false, srgb: false });
    let (x, y, z) = (read(Channel::R)?, read(Channel::G)?, read(Channel::B)?);
    let depth = x.depth();
    let unpack = |f: &HeightField, i: usize| match depth {
        SampleDepth::F32 => f.texels()[i],
        SampleDepth::U8 | SampleDepth::U16 => 2.0 * f.texels()[i] - 1.0,
    };
    let texels = (0..x.texels().len()).map(|i| [unpack(&x, i), unpack(&y, i), unpack(&z, i)]).collect();
    Ok((NormalMap { width: x.width(), height: x.height(), texels }, depth))
}

/// How many colour channels the image at `path` has: an EXR's R, G and B that it holds, or an
/// image's channel count (alpha included).
fn channel_count(path: &Path) -> Result<usize> {
    let decode = |message: String| Error::Decode { path: path.to_path_buf(), message };
    let mut magic = [0u8; 4];
    let n =
        std::io::Read::read(&mut std::fs::File::open(path).map_err(|e| Error::io(path, e))?, &mut magic).map_err(|e| Error::io(path, e))?;
    if n == 4 && magic == [0x76, 0x2f, 0x31, 0x01] {
        let meta = exr::meta::MetaData::read_from_file(path, false).map_err(|e| decode(format!("cannot read OpenEXR: {e}")))?;
        let header = meta.headers.first().ok_or_else(|| decode("has no OpenEXR layer".into()))?;
        let names: Vec<String> = header.channels.list.iter().map(|c| c.name.to_string()).collect();
        return Ok(["R", "G", "B"].iter().filter(|c| names.iter().any(|n| n == *c)).count());
    }
    let reader = image::ImageReader::open(path).map_err(|e| Error::io(path, e))?.with_guessed_format().map_err(|e| Error::io(path, e))?;
    let decoder = reader.into_decoder().map_err(|e| decode(e.to_string()))?;
    Ok(image::ImageDecoder::color_type(&decoder).channel_count() as usize)
}
