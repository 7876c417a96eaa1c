//! A job's chained outputs: the mip chain its textures and roughness need ([`mip_plan`]),
//! and their files written from the pieces the device encoded ([`write_chained`]), band by
//! band as a bake streams ([`chained_sinks`]) or from memory.

use super::resolve::Job;
use crate::bake::{Band, BandSink, MipContent, MipEncode, MipPiece, MipPlan};
use crate::error::{Error, Result};
use crate::io::texture::roughness::{write_roughness_exr, write_roughness_png};
use crate::io::texture::{full_chain, level_size};
use crate::io::{AtomicFile, Container, Content, HeightRows, TextureFormat, TextureLayout, TextureWriter};
use std::sync::Arc;

/// The chain of a `width` × `height` map for `job`'s chained outputs, one encode each in
/// output order; `None` when it has none.
pub fn mip_plan(job: &Job, width: u32, height: u32) -> Option<MipPlan> {
    let t = job.texture.as_ref()?;
    let levels = t.levels(width, height);
    let encode = |format, content, levels| MipEncode { format, content, levels };
    let encodes: Vec<MipEncode> = job
        .outputs
        .iter()
        .filter_map(|o| match o.content {
            Content::NormalDds | Content::NormalKtx2 => Some(encode(t.format, MipContent::Normals, levels)),
            Content::RoughnessDds | Content::RoughnessKtx2 => Some(encode(TextureFormat::Bc4, MipContent::Roughness, levels)),
            // An EXR mip map is always the full chain.
            Content::RoughnessExr => Some(encode(TextureFormat::R32f, MipContent::Roughness, full_chain(width, height))),
            Content::RoughnessPng => Some(encode(TextureFormat::R32f, MipContent::Roughness, 1)),
            _ => None,
        })
        .collect();
    // The packs' roughness: one chain of floats, as deep as the deepest pack that reads it
    // (its encode follows the chained outputs', [`pack_encode`]).
    let mut encodes = encodes;
    let pack_levels = job
        .outputs
        .iter()
        .zip(pack_of(job))
        .filter(|(_, p)| p.is_some_and(|p| p.channels.iter().any(super::pack::spec::PackSource::is_roughness)))
        .map(|(o, _)| job.pack_levels(o.content, width, height))
        .max();
    if let Some(levels) = pack_levels {
        encodes.push(encode(TextureFormat::R32f, MipContent::Roughness, levels));
    }
    let most = encodes.iter().map(|e| e.levels).max()?;
    Some(MipPlan { levels: most, encodes, normals: t.mip_normals, base_roughness: t.base_roughness })
}

/// Each output's pack, where it is one (the packs in the order of their outputs).
pub fn pack_of(job: &Job) -> impl Iterator<Item = Option<&super::pack::spec::PackSpec>> {
    let mut packs = job.packs.iter();
    job.outputs.iter().map(move |o| if o.content.is_pack() { packs.next() } else { None })
}

/// The index of the packs' roughness encode in the chain of [`mip_plan`]: after the chained
/// outputs' own.
pub fn pack_encode(job: &Job) -> usize {
    job.outputs.iter().filter(|o| o.content.chained()).count()
}

/// The artist's roughness map as rows, checked against the map's size.
pub fn open_rough_in(job: &Job, width: u32, height: u32) -> Result<Option<Box<dyn HeightRows>>> {
    let Some(path) = &job.roughness_in else { return Ok(None) };
    let rows = crate::io::open_rows(path, &crate::io::DecodeOptions::default(), None)?;
    if (rows.width(), rows.height()) != (width, height) {
        return Err(Error::Usage(format!(
            "{}: the roughness map is {}x{} but the height map is {width}x{height}",
            path.display(),
            rows.width(),
            rows.height()
        )));
    }
    Ok(Some(rows))
}

/// Writes the chained output holding `content` (encode `encode` of the job's chain) from its
/// pieces.
pub fn write_chained(
    file: &mut AtomicFile,
    job: &Job,
    content: Content,
    encode: &MipEncode,
    (width, height): (u32, u32),
    pieces: impl Iterator<Item = MipPiece>,
) -> Result<()> {
    let t = job.texture.as_ref().ok_or_else(|| Error::Internal("a texture output without texture settings".into()))?;
    if let Some(container) = content.container() {
        let zstd = if container == Container::Ktx2 { t.zstd } else { None };
        let layout = TextureLayout { container, format: encode.format, width, height, levels: encode.levels, legacy: t.dds_legacy, zstd };
        let mut writer = TextureWriter::new(file, layout)?;
        for p in pieces {
            writer.write(p.level, p.offset, &p.bytes)?;
        }
        return writer.finish();
    }
    // The roughness as floats, level by level.
    let levels: Vec<(u32, u32, Vec<f32>)> = MipPiece::levels(pieces, encode.format, (width, height), encode.levels)?
        .into_iter()
        .enumerate()
        .map(|(k, bytes)| {
            let (w, h) = level_size(width, height, k as u32);
            (w, h, bytes.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect())
        })
        .collect();
    match content {
        Content::RoughnessExr => write_roughness_exr(file, levels),
        _ => {
            let (w, h, v) = &levels[0];
            write_roughness_png(file, *w, *h, v)
        }
    }
    .map_err(|e| e.writing(file.target()))
}

/// One sink per chained output of a streamed bake, each writing its file from the bands'
/// pieces as they arrive.
pub fn chained_sinks<'a>(
    files: Vec<(&'a mut AtomicFile, Content)>,
    job: &'a Job,
    chain: &'a MipPlan,
    size: (u32, u32),
) -> Vec<BandSink<'a>> {
    files
        .into_iter()
        .zip(&chain.encodes)
        .enumerate()
        .map(|(e, ((file, content), encode))| -> BandSink<'a> {
            Box::new(move |bands: &mut dyn Iterator<Item = Arc<Band>>| {
                let pieces = bands.flat_map(move |b| b.mips.iter().filter(|p| p.encode == e).cloned().collect::<Vec<_>>());
                write_chained(file, job, content, encode, size, pieces)
            })
        })
        .collect()
}
