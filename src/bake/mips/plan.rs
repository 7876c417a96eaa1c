//! The mip chain's plan: which levels and encodes a job's texture outputs need, and how they
//! ride on the bake's bands, decided before any GPU object exists.
//!
//! A chained bake's bands are whole rows, `R` = 2^m of them (the last band takes the rest, so
//! it has R‥2R−1), so that every texel of levels 0‥m, and every 4-row block of levels 0‥m−2,
//! lies inside one band (math/mips.rs has the footprint rule). Each band makes and encodes
//! levels 0‥t (t = m − 2) in the same submission as its bake; its level-t sums, four rows a
//! band, are gathered on the host, and one last submission makes and encodes the levels
//! beyond t from them. A map that fits one band makes every level in it.

use crate::error::{Error, Result};
use crate::io::texture::{level_size, TextureFormat};
use crate::vocab::MipNormals;

/// What an encode reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MipContent {
    /// The normals.
    Normals,
    /// The roughness.
    Roughness,
}

/// One output's bytes, every level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MipEncode {
    /// Its texel format.
    pub format: TextureFormat,
    /// What it holds.
    pub content: MipContent,
    /// Levels it takes, from level 0.
    pub levels: u32,
}

/// The chain a job's texture outputs need.
#[derive(Debug, Clone, PartialEq)]
pub struct MipPlan {
    /// Levels made, level 0 included (the most any encode takes).
    pub levels: u32,
    /// One per texture output, in the job's output order.
    pub encodes: Vec<MipEncode>,
    /// How each level's normals are made (`--mip-normals`).
    pub normals: MipNormals,
    /// Perceptual roughness of level 0 without a roughness map.
    pub base_roughness: f32,
}

/// Level-t texels the host gathers for the last submission, at most (32 MiB of sums).
pub const TOP_TEXELS: u64 = 1 << 20;

/// Bytes of one texel of the sums (two vec4s, `glsl/chain.glsl`).
pub const SUM_BYTES: u64 = 32;

/// One level's rows within a band (or within the last submission).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Region {
    /// The level.
    pub k: u32,
    /// Its width.
    pub w: u32,
    /// Its rows here.
    pub h: u32,
    /// The level row of the first.
    pub row0: u32,
    /// Its texel offset in the sums (levels ≥ 1).
    pub sums_off: u64,
}

/// Where one encode's level goes: its word offset in the out buffer, its bytes and their offset
/// within the level.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Placed {
    /// Which encode.
    pub encode: usize,
    /// The level.
    pub region: Region,
    /// First word in the out buffer.
    pub word: u64,
    /// Bytes.
    pub bytes: u64,
    /// Byte offset within the level.
    pub offset: u64,
}

/// The chain over a bake's bands.
#[derive(Debug, Clone, PartialEq)]
pub struct MipBands {
    /// What to make.
    pub plan: MipPlan,
    /// Map size.
    pub width: u32,
    /// Map size.
    pub height: u32,
    /// R: rows of every band but the last.
    pub band_rows: u32,
    /// t: the last level the bands make; the last submission makes the rest.
    pub in_band: u32,
    /// Bytes of one slot's sums buffer (levels 1‥t of the largest band).
    pub sums_bytes: u64,
    /// Bytes of one slot's out buffer.
    pub out_bytes: u64,
}

impl MipBands {
    /// The chain of `plan` over bands of `band_rows` (a power of two ≥ 8, unless one band is
    /// the whole map).
    pub fn new(plan: MipPlan, width: u32, height: u32, band_rows: u32) -> Self {
        let single = height < 2 * band_rows;
        let in_band = if single { plan.levels - 1 } else { (band_rows.trailing_zeros() - 2).min(plan.levels - 1) };
        let mut this = MipBands { plan, width, height, band_rows, in_band, sums_bytes: 0, out_bytes: 0 };
        let last = if single { 0 } else { (height / band_rows - 1) * band_rows };
        let regions = this.regions(last, height - last);
        this.sums_bytes = (regions.iter().map(|r| if r.k == 0 { 0 } else { r.w as u64 * r.h as u64 }).sum::<u64>() * SUM_BYTES).max(16);
        this.out_bytes = this.placed(&regions, false).last().map_or(4, |p| (p.word * 4 + p.bytes).next_multiple_of(4));
        this
    }

    /// Whether the map's rows `y‥y + rows` end it.
    fn last(&self, y: u32, rows: u32) -> bool {
        y + rows == self.height
    }

    /// Levels 0‥t of the band of `rows` rows from row `y`.
    pub fn regions(&self, y: u32, rows: u32) -> Vec<Region> {
        let mut off = 0;
        (0..=self.in_band)
            .map(|k| {
                let (w, h) = level_size(self.width, self.height, k);
                let row0 = y >> k;
                let local = if self.last(y, rows) { h - row0 } else { rows >> k };
                let r = Region { k, w, h: local, row0, sums_off: off };
                if k > 0 {
                    off += w as u64 * local as u64;
                }
                r
            })
            .collect()
    }

    /// Levels t‥ of the last submission, level t first at offset 0 (none for a single band).
    pub fn top_regions(&self) -> Vec<Region> {
        if self.in_band + 1 >= self.plan.levels {
            return Vec::new();
        }
        let mut off = 0;
        (self.in_band..self.plan.levels)
            .map(|k| {
                let (w, h) = level_size(self.width, self.height, k);
                let r = Region { k, w, h, row0: 0, sums_off: off };
                off += w as u64 * h as u64;
                r
            })
            .collect()
    }

    /// Where each encode's levels among `regions` go in the out buffer, each piece at a word
    /// boundary, leaving out levels an encode does not take and, for the last submission
    /// (`top`), its first level: the bands encoded it.
    pub fn placed(&self, regions: &[Region], top: bool) -> Vec<Placed> {
        let mut word = 0;
        let mut out = Vec::new();
        for (e, encode) in self.plan.encodes.iter().enumerate() {
            for (i, r) in regions.iter().enumerate() {
                if (top && i == 0) || r.k >= encode.levels {
                    continue;
                }
                let bytes = encode.format.level_bytes(r.w, r.h);
                let offset = (r.row0 / encode.format.rows_per_unit()) as u64 * encode.format.unit_row_bytes(r.w);
                out.push(Placed { encode: e, region: *r, word, bytes, offset });
                word += bytes.div_ceil(4);
            }
        }
        out
    }
}

/// R for a chained bake of a `width` × `height` map whose band of `rows` rows fits when
/// `fits(rows)`: large enough that the level-t sums the host gathers stay within
/// [`TOP_TEXELS`], at least `preferred`, and a power of two ≥ 8; a map shorter than 2R is one
/// band. `forced` (`--tile`) sets R from below.
pub fn band_rows(width: u32, height: u32, preferred: u32, forced: Option<u32>, fits: impl Fn(u64) -> bool) -> Result<u32> {
    let pow2_floor = |n: u32| 1u32 << (31 - n.max(1).leading_zeros());
    let r = match forced {
        Some(n) => pow2_floor(n).max(8),
        None => {
            let mut r = 8u32;
            // level t = log2(R) − 2 of the map within TOP_TEXELS
            while r < (1 << 15)
                && ((width as u64 >> (r.trailing_zeros() - 2)).max(1) * (height as u64 >> (r.trailing_zeros() - 2)).max(1)) > TOP_TEXELS
            {
                r *= 2;
            }
            r.max(pow2_floor(preferred.max(8)))
        }
    };
    // One band where the map is shorter than two.
    if (height as u64) < 2 * r as u64 {
        return if fits(height as u64) { Ok(r) } else { Err(too_large(width, height, height)) };
    }
    if fits(2 * r as u64 - 1) {
        Ok(r)
    } else {
        Err(too_large(width, height, 2 * r - 1))
    }
}

fn too_large(width: u32, height: u32, rows: u32) -> Error {
    Error::TooLarge {
        width: width as u64,
        height: height as u64,
        limit: format!("what a mip chain can bake: bands of whole rows ({width}x{rows}) within one storage buffer"),
    }
}
