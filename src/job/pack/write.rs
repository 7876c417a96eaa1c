//! Packed textures (`--pack`, [`crate::job::pack::spec`]): each channel's levels from its source, and
//! the file written.
//!
//! Level 0 of a channel is its source as the single-map output holds it. Deeper levels follow
//! the source: AO, curvature, height and file channels are box means of level 0 over each
//! texel's footprint (the mip chain's footprints, `math::mips::footprint`); roughness and
//! smoothness take the mip chain's vMF roughness of that level, not a mean of level 0's; a
//! constant stays constant. PNG and EXR hold level 0; DDS and KTX2 hold every level as
//! uncompressed RGBA8 (alpha 255 where the pack has three channels; DDS by the legacy bit masks,
//! KTX2 as `VK_FORMAT_R8G8B8A8_UNORM`).

use crate::job::mips;
use crate::job::pack::spec::PackSource;
use crate::job::resolve::Job;
use crate::bake::{MipPiece, MipPlan};
use crate::error::{Error, Result};
use crate::io::texture::level_size;
use crate::io::{self, AtomicFile, Compression, Container, PngBits, TextureFormat, TextureLayout, TextureWriter};
use crate::vocab::{GrayMap, HeightField};

/// What a job's packs read, held in memory after its bake or transfer.
pub struct PackInputs<'a> {
    /// The map's size.
    pub size: (u32, u32),
    /// The map's heights as decoded (a bake's; a transfer has none).
    pub heights: Option<&'a HeightField>,
    /// A transfer's thickness over [0, 1] (divided by its D), where a pack reads it.
    pub thickness: Option<&'a GrayMap>,
    /// The AO, where a pack reads it.
    pub ao: Option<&'a GrayMap>,
    /// The curvature, where a pack reads it.
    pub curvature: Option<&'a GrayMap>,
    /// The chain's roughness, level 0 first, where a pack reads it.
    pub roughness: Option<&'a [Vec<f32>]>,
}

/// One level of a packed texture: its size and its values, channel-interleaved.
pub type PackLevel = (u32, u32, Vec<f32>);

/// Box means of `values` (a `width` × `height` level 0) for levels 1…`levels` − 1, over the
/// chain's footprints; level 0 first, as given.
pub fn box_levels(values: &[f32], width: u32, height: u32, levels: u32) -> Vec<Vec<f32>> {
    let mut out = vec![values.to_vec()];
    let (mut sums, mut counts): (Vec<f64>, Vec<f64>) = (values.iter().map(|&v| v as f64).collect(), vec![1.0; values.len()]);
    let (mut w, mut h) = (width, height);
    for k in 1..levels {
        let (nw, nh) = level_size(width, height, k);
        // Children of texel i along an axis: 2i and 2i + 1, and the remainder for the last.
        let kids = |i: u32, n: u32, prev: u32| -> std::ops::Range<u32> {
            let start = 2 * i;
            let end = if i + 1 < n { start + 2 } else { prev };
            start..end.min(prev).max(start + 1)
        };
        let mut s = vec![0.0; (nw * nh) as usize];
        let mut c = vec![0.0; (nw * nh) as usize];
        for y in 0..nh {
            for x in 0..nw {
                let o = (y * nw + x) as usize;
                for yy in kids(y, nh, h) {
                    for xx in kids(x, nw, w) {
                        let i = (yy * w + xx) as usize;
                        s[o] += sums[i];
                        c[o] += counts[i];
                    }
                }
            }
        }
        out.push(s.iter().zip(&c).map(|(s, c)| (s / c) as f32).collect());
        (sums, counts, w, h) = (s, c, nw, nh);
    }
    out
}

/// The levels of a pack whose channels are `channels`, from `inputs` and the file channels
/// `files` (one per channel, `Some` where it reads a file).
pub fn pack_levels(channels: &[PackSource], files: &[Option<HeightField>], inputs: &PackInputs<'_>, levels: u32) -> Result<Vec<PackLevel>> {
    let (w, h) = inputs.size;
    let missing = |what: &str| Error::Internal(format!("a pack reads the {what}, which the job did not make"));
    let rough = |k: u32| -> Result<&[f32]> {
        let r = inputs.roughness.ok_or_else(|| missing("roughness"))?;
        r.get(k as usize).map(Vec::as_slice).ok_or_else(|| missing("roughness of every level"))
    };
    let mut per_channel: Vec<Vec<Vec<f32>>> = Vec::new();
    for (source, file) in channels.iter().zip(files) {
        let levels_of = |v: &[f32]| box_levels(v, w, h, levels);
        per_channel.push(match source {
            PackSource::Ao => levels_of(&inputs.ao.ok_or_else(|| missing("AO"))?.texels),
            PackSource::Curvature => levels_of(&inputs.curvature.ok_or_else(|| missing("curvature"))?.texels),
            PackSource::Height => levels_of(inputs.heights.ok_or_else(|| missing("height"))?.texels()),
            PackSource::Thickness => levels_of(&inputs.thickness.ok_or_else(|| missing("thickness"))?.texels),
            PackSource::File(..) => levels_of(file.as_ref().ok_or_else(|| missing("file channel"))?.texels()),
            PackSource::Roughness => (0..levels).map(|k| rough(k).map(<[f32]>::to_vec)).collect::<Result<_>>()?,
            PackSource::Smoothness => (0..levels).map(|k| rough(k).map(|r| r.iter().map(|v| 1.0 - v).collect())).collect::<Result<_>>()?,
            PackSource::Constant(v) => (0..levels)
                .map(|k| {
                    let (lw, lh) = level_size(w, h, k);
                    vec![*v; (lw * lh) as usize]
                })
                .collect(),
        });
    }
    Ok((0..levels)
        .map(|k| {
            let (lw, lh) = level_size(w, h, k);
            let n = (lw * lh) as usize;
            let mut values = Vec::with_capacity(n * channels.len());
            for i in 0..n {
                values.extend(per_channel.iter().map(|c| c[k as usize][i]));
            }
            (lw, lh, values)
        })
        .collect())
}

/// The file channels the packs read, each decoded as a height map's channel is, and of the
/// map's size.
pub(crate) fn load_pack_files(job: &Job, width: u32, height: u32) -> Result<Vec<Vec<Option<HeightField>>>> {
    let load = |source: &PackSource| -> Result<Option<HeightField>> {
        let PackSource::File(path, channel, _) = source else { return Ok(None) };
        let options = io::DecodeOptions { channel: *channel, ..Default::default() };
        let (field, _) = io::load_finite_height(path, &options, None)?;
        if (field.width(), field.height()) != (width, height) {
            return Err(Error::Usage(format!(
                "{}: a packed channel's file is {}x{} but the height map is {width}x{height}",
                path.display(),
                field.width(),
                field.height()
            )));
        }
        Ok(Some(field))
    };
    job.packs.iter().map(|p| p.channels.iter().map(load).collect()).collect()
}

/// The packs' levels from the maps the bake or transfer made (`maps`, its roughness unset)
/// and the chain's roughness as floats (the packs' own encode of it).
pub(crate) fn make_packs(
    job: &Job,
    maps: PackInputs<'_>,
    mips: Option<&(MipPlan, Vec<MipPiece>)>,
    files: &[Vec<Option<HeightField>>],
) -> Result<Vec<Vec<PackLevel>>> {
    if job.packs.is_empty() {
        return Ok(Vec::new());
    }
    let (w, h) = maps.size;
    let roughness: Option<Vec<Vec<f32>>> = match (mips, job.packs_read(PackSource::is_roughness)) {
        (Some((chain, pieces)), true) => {
            let e = mips::pack_encode(job);
            let encode = chain.encodes.get(e).ok_or_else(|| Error::Internal("the packs' roughness has no encode".into()))?;
            let mine = pieces.iter().filter(|p| p.encode == e).cloned();
            let levels = crate::bake::MipPiece::levels(mine, encode.format, (w, h), encode.levels)?;
            Some(levels.iter().map(|b| b.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()).collect())
        }
        _ => None,
    };
    let inputs = PackInputs { roughness: roughness.as_deref(), ..maps };
    let packs = job.outputs.iter().zip(mips::pack_of(job)).filter_map(|(o, p)| p.map(|p| (o, p)));
    packs.zip(files).map(|((o, p), files)| pack_levels(&p.channels, files, &inputs, job.pack_levels(o.content, w, h))).collect()
}

/// The 8-bit code of a value in [0, 1].
pub fn code8(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Writes a pack's level 0 as an RGB or RGBA PNG of `bits`.
pub fn write_pack_png(file: &mut AtomicFile, level: &PackLevel, channels: usize, bits: PngBits) -> Result<()> {
    let path = file.target().to_path_buf();
    let (w, h, values) = level;
    let bytes: Vec<u8> = match bits {
        PngBits::Eight => values.iter().map(|&v| code8(v)).collect(),
        PngBits::Sixteen => values.iter().flat_map(|&v| ((v.clamp(0.0, 1.0) * 65535.0).round() as u16).to_be_bytes()).collect(),
    };
    let encode = |out: &mut AtomicFile| -> std::result::Result<(), png::EncodingError> {
        let mut encoder = png::Encoder::new(out, *w, *h);
        encoder.set_color(if channels == 4 { png::ColorType::Rgba } else { png::ColorType::Rgb });
        encoder.set_depth(if bits == PngBits::Eight { png::BitDepth::Eight } else { png::BitDepth::Sixteen });
        let mut writer = encoder.write_header()?;
        writer.write_image_data(&bytes)?;
        writer.finish()
    };
    encode(file).map_err(|e| Error::Codec(e.to_string())).map_err(|e| e.writing(&path))
}

/// Writes a pack's level 0 as an f32 EXR with channels R, G, B and, for four, A.
pub fn write_pack_exr(file: &mut AtomicFile, level: &PackLevel, channels: usize, compression: Compression) -> Result<()> {
    use exr::meta::attribute::SampleType;
    let path = file.target().to_path_buf();
    let names = [("R", SampleType::F32), ("G", SampleType::F32), ("B", SampleType::F32), ("A", SampleType::F32)];
    let (w, h, values) = level;
    crate::io::encode::write_exr_rows(file, *w, *h, &names[..channels], compression, std::iter::once(values.as_slice()))
        .map_err(Error::Codec)
        .map_err(|e| e.writing(&path))
}

/// Writes every level as uncompressed RGBA8 in `container`.
pub fn write_pack_texture(
    file: &mut AtomicFile,
    levels: &[PackLevel],
    channels: usize,
    container: Container,
    zstd: Option<i32>,
) -> Result<()> {
    let (w, h, _) = levels.first().ok_or_else(|| Error::Internal("a pack without levels".into()))?;
    let layout = TextureLayout {
        container,
        format: TextureFormat::Rgba8,
        width: *w,
        height: *h,
        levels: levels.len() as u32,
        // DDS: the legacy RGBA8 bit masks, which every reader takes (Pillow, OpenImageIO, engines).
        legacy: true,
        zstd: if container == Container::Ktx2 { zstd } else { None },
    };
    let mut writer = TextureWriter::new(file, layout)?;
    for (k, (_, _, values)) in levels.iter().enumerate() {
        let bytes: Vec<u8> =
            values.chunks_exact(channels).flat_map(|t| [0, 1, 2, 3].map(|c| t.get(c).map_or(255, |&v| code8(v)))).collect();
        writer.write(k as u32, 0, &bytes)?;
    }
    writer.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::mips::footprint;

    #[test]
    fn box_levels_are_the_means_of_level_0_over_the_chains_footprints() {
        let (w, h) = (7u32, 5u32);
        let v: Vec<f32> = (0..w * h).map(|i| ((i * 37) % 11) as f32 / 10.0).collect();
        let levels = box_levels(&v, w, h, 3);
        for (k, level) in levels.iter().enumerate() {
            let (lw, lh) = level_size(w, h, k as u32);
            for y in 0..lh {
                for x in 0..lw {
                    let (mut s, mut n) = (0.0f64, 0.0);
                    for yy in footprint(y, k as u32, h) {
                        for xx in footprint(x, k as u32, w) {
                            s += v[(yy * w + xx) as usize] as f64;
                            n += 1.0;
                        }
                    }
                    assert!((level[(y * lw + x) as usize] as f64 - s / n).abs() < 1e-6, "level {k} ({x}, {y})");
                }
            }
        }
    }
}
