//! Tangent-space normal maps as input (height from normals, a layer's detail): R, G and B are
//! the components, 8/16-bit codes mapped to [−1, 1] (2·code/max − 1), floats as they are.

use super::decode::EXR_MAGIC;
use super::pixels::{exr_channel_index, Channel};
use crate::error::{Error, Result};
use crate::vocab::{HeightField, NormalMap, SampleDepth};
use std::path::Path;

/// Reads a normal map's raw components (not normalized, the green convention as stored), and
/// the depth of its samples. A one- or two-channel image (gray, gray and alpha), or an EXR
/// without R, G and B, is refused: it is not a normal map.
pub fn load_normal_map(path: &Path) -> Result<(NormalMap, SampleDepth)> {
    let image = NormalImage::load(path)?;
    let depth = image.depth;
    Ok((image.into_map(), depth))
}

/// A normal map as decoded, its samples as stored (3 bytes a texel for 8-bit RGB, not the 12 of
/// its floats), served a row of raw components at a time: what `bumpbake height` holds of a
/// map of 8192² while the device solves it.
#[derive(Debug, Clone)]
pub(crate) struct NormalImage {
    pub(crate) width: u32,
    pub(crate) height: u32,
    pub(crate) depth: SampleDepth,
    samples: Stored,
}

/// The samples of a [`NormalImage`].
#[derive(Debug, Clone)]
enum Stored {
    /// Interleaved 8-bit codes, `channels` a texel (R, G, B first).
    U8(Vec<u8>, usize),
    /// Interleaved 16-bit codes.
    U16(Vec<u16>, usize),
    /// Interleaved floats.
    F32(Vec<f32>, usize),
    /// An EXR's R, G and B, one plane each.
    Planes([HeightField; 3]),
    /// Components already (a map handed over in memory).
    Texels(Vec<[f32; 3]>),
}

impl NormalImage {
    /// Decodes the normal map at `path` once (see [`load_normal_map`]).
    pub(crate) fn load(path: &Path) -> Result<Self> {
        let channels = channel_count(path)?;
        let bad = |message: String| Error::Decode { path: path.to_path_buf(), message };
        if channels < 3 {
            return Err(bad(format!(
                "is not a normal map: it has {channels} channel(s), and a normal map has R, G and B (a height map? bake it)"
            )));
        }
        let mut magic = [0u8; 16];
        let got = std::io::Read::read(&mut std::fs::File::open(path).map_err(|e| Error::io(path, e))?, &mut magic)
            .map_err(|e| Error::io(path, e))?;
        let format = image::guess_format(&magic[..got]).ok().filter(|_| magic[..4] != EXR_MAGIC);
        let Some(format) = format else {
            // R, G and B from one read of the file.
            let read = super::exr::read_planes(path, |names| {
                [Channel::R, Channel::G, Channel::B].into_iter().map(|c| exr_channel_index(names, c)).collect()
            })
            .map_err(bad)?;
            let (width, height) = (read.width as u32, read.height as u32);
            let field = |texels| HeightField::new(width, height, texels, SampleDepth::F32).ok_or_else(|| bad("has no texels".into()));
            let mut planes = read.planes.into_iter();
            let mut next = || field(planes.next().unwrap_or_default());
            let planes = [next()?, next()?, next()?];
            return Ok(Self { width, height, depth: SampleDepth::F32, samples: Stored::Planes(planes) });
        };
        let img = super::decode::decode_image(path, format).map_err(bad)?;
        let (width, height) = (img.width(), img.height());
        use image::DynamicImage as D;
        let (depth, samples) = match img {
            D::ImageRgb8(b) => (SampleDepth::U8, Stored::U8(b.into_raw(), 3)),
            D::ImageRgba8(b) => (SampleDepth::U8, Stored::U8(b.into_raw(), 4)),
            D::ImageRgb16(b) => (SampleDepth::U16, Stored::U16(b.into_raw(), 3)),
            D::ImageRgba16(b) => (SampleDepth::U16, Stored::U16(b.into_raw(), 4)),
            D::ImageRgb32F(b) => (SampleDepth::F32, Stored::F32(b.into_raw(), 3)),
            D::ImageRgba32F(b) => (SampleDepth::F32, Stored::F32(b.into_raw(), 4)),
            other => return Err(bad(format!("unsupported pixel layout {:?}", other.color()))),
        };
        Ok(Self { width, height, depth, samples })
    }

    /// A map already in memory, its components as they are (`depth` as it was stored).
    pub(crate) fn from_map(map: NormalMap, depth: SampleDepth) -> Self {
        Self { width: map.width, height: map.height, depth, samples: Stored::Texels(map.texels) }
    }

    /// Row `r`'s raw components (2·code/max − 1 for integer codes, floats as they are).
    pub(crate) fn row(&self, r: u32, out: &mut [[f32; 3]]) {
        let w = self.width as usize;
        let first = r as usize * w;
        let wide = |v: f32| 2.0 * v - 1.0;
        match &self.samples {
            Stored::U8(data, c) => {
                for (o, p) in out.iter_mut().zip(data[first * c..(first + w) * c].chunks_exact(*c)) {
                    *o = [0, 1, 2].map(|k| wide(SampleDepth::of_u8(p[k])));
                }
            }
            Stored::U16(data, c) => {
                for (o, p) in out.iter_mut().zip(data[first * c..(first + w) * c].chunks_exact(*c)) {
                    *o = [0, 1, 2].map(|k| wide(SampleDepth::of_u16(p[k])));
                }
            }
            Stored::F32(data, c) => {
                for (o, p) in out.iter_mut().zip(data[first * c..(first + w) * c].chunks_exact(*c)) {
                    *o = [p[0], p[1], p[2]];
                }
            }
            Stored::Planes([r, g, b]) => {
                let (r, g, b) = (&r.texels()[first..first + w], &g.texels()[first..first + w], &b.texels()[first..first + w]);
                for (o, ((&x, &y), &z)) in out.iter_mut().zip(r.iter().zip(g).zip(b)) {
                    *o = [x, y, z];
                }
            }
            Stored::Texels(texels) => out.copy_from_slice(&texels[first..first + w]),
        }
    }

    /// The whole map's components.
    pub(crate) fn into_map(self) -> NormalMap {
        let (width, height) = (self.width, self.height);
        let texels = match self.samples {
            Stored::Texels(t) => t,
            _ => {
                let mut texels = vec![[0.0f32; 3]; width as usize * height as usize];
                for (r, row) in texels.chunks_exact_mut(width.max(1) as usize).enumerate() {
                    self.row(r as u32, row);
                }
                texels
            }
        };
        NormalMap { width, height, texels }
    }
}

/// How many colour channels the image at `path` has: an EXR's R, G and B that it holds, or an
/// image's channel count (alpha included).
fn channel_count(path: &Path) -> Result<usize> {
    let decode = |message: String| Error::Decode { path: path.to_path_buf(), message };
    let mut magic = [0u8; 4];
    let n =
        std::io::Read::read(&mut std::fs::File::open(path).map_err(|e| Error::io(path, e))?, &mut magic).map_err(|e| Error::io(path, e))?;
    if n == 4 && magic == EXR_MAGIC {
        let meta = exr::meta::MetaData::read_from_file(path, false).map_err(|e| decode(format!("cannot read OpenEXR: {e}")))?;
        let header = meta.headers.first().ok_or_else(|| decode("has no OpenEXR layer".into()))?;
        let names: Vec<String> = header.channels.list.iter().map(|c| c.name.to_string()).collect();
        return Ok(["R", "G", "B"].iter().filter(|c| names.iter().any(|n| n == *c)).count());
    }
    let reader = image::ImageReader::open(path).map_err(|e| Error::io(path, e))?.with_guessed_format().map_err(|e| Error::io(path, e))?;
    let decoder = reader.into_decoder().map_err(|e| decode(e.to_string()))?;
    Ok(image::ImageDecoder::color_type(&decoder).channel_count() as usize)
}
