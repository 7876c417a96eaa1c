//! The mip chain on the device: each band's levels made (`glsl/mip.comp`) and encoded
//! (`glsl/encode.comp`) in the same submission as its bake, reading the bake's float normals
//! where they lie; the level-t sums gathered on the host; and the last submission that makes
//! and encodes the levels beyond (see `mips/plan.rs`). What comes back is bytes of files.

use crate::bake::device::Gpu;
use crate::bake::mips::plan::{MipBands, MipContent, Placed, Region, SUM_BYTES};
use crate::bake::device::passes::{PassKey, PassPipelines, Shader};
use crate::error::{Error, Result};
use crate::io::{HeightRows, TextureFormat};
use crate::shaders::{encode, mip, Encode};
use crate::vk::{Buffer, BufferSpec, MemoryUse, Recording, SLOTS};
use crate::vocab::MipNormals;

/// Bytes of one output's level, from byte `offset` of that level.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MipPiece {
    /// Which encode (the job's texture outputs, in order).
    pub encode: usize,
    /// The level.
    pub level: u32,
    /// Byte offset within the level.
    pub offset: u64,
    /// The bytes.
    pub bytes: Vec<u8>,
}

impl MipPiece {
    /// The whole levels of one encode (of `format`, on a `width` × `height` map, `levels` of
    /// them) from its pieces; an error where a level did not get all its bytes.
    pub fn levels(
        pieces: impl IntoIterator<Item = MipPiece>,
        format: TextureFormat,
        (width, height): (u32, u32),
        levels: u32,
    ) -> Result<Vec<Vec<u8>>> {
        let mut out: Vec<Vec<u8>> = (0..levels)
            .map(|k| {
                let (w, h) = crate::io::texture::level_size(width, height, k);
                vec![0; format.level_bytes(w, h) as usize]
            })
            .collect();
        let mut got = vec![0usize; levels as usize];
        for p in pieces {
            let level =
                out.get_mut(p.level as usize).ok_or_else(|| Error::Internal(format!("a piece of level {} past the chain", p.level)))?;
            let dst = level
                .get_mut(p.offset as usize..p.offset as usize + p.bytes.len())
                .ok_or_else(|| Error::Internal(format!("a piece past level {}'s bytes", p.level)))?;
            dst.copy_from_slice(&p.bytes);
            got[p.level as usize] += p.bytes.len();
        }
        if let Some(k) = got.iter().zip(&out).position(|(g, l)| *g != l.len()) {
            return Err(Error::Internal(format!("level {k} of the chain came back incomplete")));
        }
        Ok(out)
    }
}

/// One slot's buffers.
struct MipSlot {
    sums: Buffer,
    out: Buffer,
    rough: Buffer,
}

/// A chain in progress over a bake's bands.
pub(in crate::bake) struct MipRun<'c> {
    bands: &'c MipBands,
    mip: PassKey,
    encodes: Vec<PassKey>,
    slots: Vec<MipSlot>,
    /// Level t's sums over the whole map, gathered band by band (8 floats a texel).
    top: Vec<f32>,
    /// The artist's roughness map, read band by band.
    rough_in: Option<Box<dyn HeightRows + 'c>>,
}

/// The push constants of `glsl/encode.comp`.
fn encode_push(bands: &MipBands, r: &Region, word: u64) -> encode::Push {
    encode::Push {
        map_w: bands.width,
        map_h: bands.height,
        level: r.k,
        src_off: r.sums_off as u32,
        w: r.w,
        h: r.h,
        row0: r.row0,
        out_off: word as u32,
        base_rough: bands.plan.base_roughness,
    }
}

/// The module of `glsl/encode.comp` that holds `format`'s encoder.
fn encoder(format: TextureFormat) -> Encode {
    match format {
        TextureFormat::Bc5 | TextureFormat::Bc5Snorm => Encode::Bc5,
        TextureFormat::Bc4 => Encode::Bc4,
        TextureFormat::Rg8
        | TextureFormat::Rgba8
        | TextureFormat::Rgba8Srgb
        | TextureFormat::Rg16
        | TextureFormat::Rgba16f
        | TextureFormat::R32f
        | TextureFormat::Rgb32f => Encode::Raw,
    }
}

/// Workgroups for `items` invocations of 64, folded onto y past the grid's row limit.
fn groups(items: u64) -> [u32; 3] {
    let g = items.div_ceil(64).max(1);
    let x = g.min(65535);
    [x as u32, g.div_ceil(x) as u32, 1]
}

/// Invocations `glsl/encode.comp` needs for a region in `format`: a block, a word or a texel
/// each.
fn encode_items(p: &Placed, bands: &MipBands) -> u64 {
    let format = bands.plan.encodes[p.encode].format;
    let texels = p.region.w as u64 * p.region.h as u64;
    match format.block_bytes() {
        Some(_) => p.region.w.div_ceil(4) as u64 * p.region.h.div_ceil(4) as u64,
        None if format.texel_bytes() == 2 => texels.div_ceil(2),
        None => texels,
    }
}

impl<'c> MipRun<'c> {
    /// Makes the chain's pipelines and each slot's buffers; `rough_in`, the artist's roughness
    /// map, feeds α₀ where given.
    pub(in crate::bake) fn new(gpu: &mut Gpu, bands: &'c MipBands, rough_in: Option<Box<dyn HeightRows + 'c>>) -> Result<Self> {
        let plan = &bands.plan;
        let has_rough = u32::from(rough_in.is_some());
        let mip = gpu.passes.ensure(&gpu.ctx, Shader::Mip, &[(mip::HAS_ROUGH_IN, has_rough)])?;
        let mut encodes = Vec::new();
        for e in &plan.encodes {
            let (format, snorm) = e.format.shader_ids();
            let content = u32::from(e.content == MipContent::Roughness);
            let spec = [
                (encode::HAS_ROUGH_IN, has_rough),
                (encode::FORMAT, format),
                (encode::SNORM, snorm),
                (encode::CONTENT, content),
                (encode::SLOPE, u32::from(plan.normals == MipNormals::Slope)),
            ];
            encodes.push(gpu.passes.ensure(&gpu.ctx, Shader::Encode(encoder(e.format)), &spec)?);
        }
        let rough_bytes =
            if rough_in.is_some() { bands.width as u64 * (2 * bands.band_rows as u64).min(bands.height as u64) * 4 } else { 4 };
        let mut slots = Vec::new();
        for _ in 0..SLOTS {
            let specs = [
                BufferSpec { size: bands.sums_bytes, usage: MemoryUse::Readback, name: "mip sums" },
                BufferSpec { size: bands.out_bytes, usage: MemoryUse::Readback, name: "encoded levels" },
                BufferSpec { size: rough_bytes, usage: MemoryUse::Upload, name: "roughness in" },
            ];
            let [sums, out, rough] = gpu.checked_group(&specs, "the mip chain's bands need it")?;
            slots.push(MipSlot { sums, out, rough });
        }
        let top_texels = bands.top_regions().first().map_or(0, |r| r.w as usize * r.h as usize);
        Ok(MipRun { bands, mip, encodes, slots, top: vec![0.0; top_texels * 8], rough_in })
    }

    /// Points slot `slot`'s sets of the chain's pipelines at its buffers and the bake's
    /// `normals`.
    pub(in crate::bake) fn bind(&self, passes: &PassPipelines, slot: usize, normals: &Buffer) -> Result<()> {
        let s = &self.slots[slot];
        for key in std::iter::once(&self.mip).chain(&self.encodes) {
            passes.get(key)?.bind_set(slot, &[normals, &s.sums, &s.out, &s.rough]);
        }
        Ok(())
    }

    /// Fills slot `slot`'s roughness rows for the band of `rows` rows from `y`.
    pub(in crate::bake) fn upload(&mut self, slot: usize, rows: u32) -> Result<()> {
        let Some(source) = self.rough_in.as_mut() else { return Ok(()) };
        let mut chunk = Vec::with_capacity(self.bands.width as usize * rows as usize);
        source.read_rows(rows, &mut chunk)?;
        let dst = self.slots[slot].rough.as_f32_mut();
        dst[..chunk.len()].copy_from_slice(&chunk);
        self.slots[slot].rough.flush()
    }

    /// Records the band's levels and encodes, after its bake (a barrier between each).
    pub(in crate::bake) fn record(&self, passes: &PassPipelines, rec: &Recording<'_>, y: u32, rows: u32) -> Result<()> {
        let regions = self.bands.regions(y, rows);
        record_levels(self.bands, passes, &self.mip, &self.encodes, rec, &regions, false)
    }

    /// Reads slot `slot`'s encoded band back as pieces, and keeps its level-t sums for the last
    /// submission.
    pub(in crate::bake) fn collect(&mut self, slot: usize, y: u32, rows: u32) -> Result<Vec<MipPiece>> {
        let regions = self.bands.regions(y, rows);
        let pieces = pieces(&self.bands.placed(&regions, false), &mut self.slots[slot].out)?;
        if !self.top.is_empty() {
            let t = regions.last().ok_or_else(|| Error::Internal("a band without levels".into()))?;
            let sums = self.slots[slot].sums.read_f32()?;
            let at = t.sums_off as usize * 8;
            let n = t.w as usize * t.h as usize * 8;
            let dst = t.row0 as usize * t.w as usize * 8;
            self.top[dst..dst + n].copy_from_slice(&sums[at..at + n]);
        }
        Ok(pieces)
    }

    /// The last submission: the levels beyond t from the gathered sums, encoded. Call after
    /// every band was collected and nothing is in flight.
    pub(in crate::bake) fn finish(&mut self, gpu: &mut Gpu) -> Result<Vec<MipPiece>> {
        let regions = self.bands.top_regions();
        if regions.is_empty() {
            return Ok(Vec::new());
        }
        let placed = self.bands.placed(&regions, true);
        let texels: u64 = regions.iter().map(|r| r.w as u64 * r.h as u64).sum();
        let out_bytes = placed.last().map_or(4, |p| (p.word * 4 + p.bytes).next_multiple_of(4));
        let specs = [
            BufferSpec { size: texels * SUM_BYTES, usage: MemoryUse::Upload, name: "top mip sums" },
            BufferSpec { size: out_bytes, usage: MemoryUse::Readback, name: "top encoded levels" },
            BufferSpec { size: 4, usage: MemoryUse::Upload, name: "no roughness in" },
        ];
        let [mut sums, mut out, unused] = gpu.checked_group(&specs, "the mip chain's last levels need it")?;
        sums.as_f32_mut()[..self.top.len()].copy_from_slice(&self.top);
        sums.flush()?;
        let Gpu { passes, submitter, .. } = gpu;
        for key in std::iter::once(&self.mip).chain(&self.encodes) {
            // Binding 0 (level 0's normals) is never read from level t on.
            passes.get(key)?.bind_set(0, &[&sums, &sums, &out, &unused]);
        }
        let mut recorded = Ok(());
        submitter.submit(|rec| recorded = record_levels(self.bands, passes, &self.mip, &self.encodes, rec, &regions, true))?;
        recorded?;
        pieces(&placed, &mut out)
    }
}

/// Records levels `regions[1..]` made from the level before each, then every placed encode.
/// In the last submission (`top`) the first region is the gathered input, not encoded again.
fn record_levels(
    bands: &MipBands,
    passes: &PassPipelines,
    mip: &PassKey,
    encodes: &[PassKey],
    rec: &Recording<'_>,
    regions: &[Region],
    top: bool,
) -> Result<()> {
    let mip = passes.get(mip)?;
    rec.barrier();
    for pair in regions.windows(2) {
        let (src, dst) = (pair[0], pair[1]);
        let push = mip::Push {
            map_w: bands.width,
            map_h: bands.height,
            level: dst.k,
            src_off: src.sums_off as u32,
            src_w: src.w,
            src_h: src.h,
            src_row0: src.row0,
            dst_off: dst.sums_off as u32,
            dst_w: dst.w,
            dst_h: dst.h,
        };
        rec.dispatch(mip, &push.words(), [dst.w.div_ceil(8), dst.h.div_ceil(8), 1]);
        rec.barrier();
    }
    for p in bands.placed(regions, top) {
        let pipeline = passes.get(&encodes[p.encode])?;
        rec.dispatch(pipeline, &encode_push(bands, &p.region, p.word).words(), groups(encode_items(&p, bands)));
    }
    Ok(())
}

/// The placed pieces' bytes out of `out`.
fn pieces(placed: &[Placed], out: &mut Buffer) -> Result<Vec<MipPiece>> {
    let words = out.read_words()?;
    Ok(placed
        .iter()
        .map(|p| {
            let start = p.word as usize;
            let n = p.bytes.div_ceil(4) as usize;
            let mut bytes: Vec<u8> = words[start..start + n].iter().flat_map(|w| w.to_le_bytes()).collect();
            bytes.truncate(p.bytes as usize);
            MipPiece { encode: p.encode, level: p.region.k, offset: p.offset, bytes }
        })
        .collect())
}

/// The chain of a normal map already on the host (a mesh bake's): its rows uploaded band by
/// band, each band made and encoded as a bake's would be.
pub(in crate::bake) fn mips_of_map(
    gpu: &mut Gpu,
    normals: &crate::vocab::NormalMap,
    plan: crate::bake::mips::plan::MipPlan,
    rough_in: Option<Box<dyn HeightRows + '_>>,
) -> Result<Vec<MipPiece>> {
    let (w, h) = (normals.width, normals.height);
    let range = gpu.info().limits.max_storage_buffer_range;
    let r = crate::bake::mips::plan::band_rows(w, h, 8, gpu.tile, |rows| w as u64 * rows * 12 <= range)?;
    let bands = MipBands::new(plan, w, h, r);
    let mut run = MipRun::new(gpu, &bands, rough_in)?;
    let max_rows = if h < 2 * r { h } else { 2 * r - 1 };
    let spec = [BufferSpec { size: w as u64 * max_rows as u64 * 12, usage: MemoryUse::Upload, name: "normals band" }];
    let [mut band] = gpu.checked_group(&spec, "the mip chain of a mesh bake needs it")?;
    let mut pieces = Vec::new();
    let count = if h < 2 * r { 1 } else { h / r };
    for b in 0..count {
        let y = b * r;
        let rows = if b + 1 == count { h - y } else { r };
        let texels = &normals.texels[(y * w) as usize..((y + rows) * w) as usize];
        band.as_f32_mut()[..texels.len() * 3].copy_from_slice(texels.as_flattened());
        band.flush()?;
        run.bind(&gpu.passes, 0, &band)?;
        run.upload(0, rows)?;
        let mut recorded = Ok(());
        let Gpu { passes, submitter, .. } = &mut *gpu;
        submitter.submit(|rec| recorded = run.record(passes, rec, y, rows))?;
        recorded?;
        pieces.extend(run.collect(0, y, rows)?);
    }
    pieces.extend(run.finish(gpu)?);
    Ok(pieces)
}
