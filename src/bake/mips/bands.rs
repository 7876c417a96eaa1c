//! A plan retiled for the mip chain ([`BakePlan::with_mips`]): bands of whole rows, R = 2^m
//! of them, as `plan.rs` needs.

use crate::bake::mips::plan::{band_rows, MipBands, MipPlan, SUM_BYTES};
use crate::bake::plan::{BakePlan, BufferRole, Rect, Tile, WORKGROUP};
use crate::error::Result;

impl BakePlan {
    /// This plan retiled for `chain`: bands of whole rows, R = 2^m of them (the last band takes
    /// the rest), each within one storage buffer (`--tile` forces R from below; the preferred
    /// R keeps a band near the plan's own). `read_normals`: whether anything on the host reads
    /// the float normals, which otherwise stay on the device.
    pub fn with_mips(mut self, chain: MipPlan, read_normals: bool, limits: &crate::vk::DeviceLimits, tile: Option<u32>) -> Result<Self> {
        let (w, h) = (self.width, self.height);
        let halo = self.tiles.first().map_or(0, |t| t.halo);
        let sampled = !self.settings.uv.is_identity();
        let range = limits.max_storage_buffer_range;
        let out_per_texel: u64 = self.buffers.iter().filter(|b| b.role != BufferRole::Heights).map(|b| b.bytes).sum::<u64>()
            / self.tiles.first().map_or(1, |t| t.width as u64 * t.height as u64).max(1);
        let input = |rows: u64| {
            if sampled {
                (w as u64 + 2 * halo as u64) * (h as u64 + 2 * halo as u64) * 4
            } else {
                (w as u64 + 2 * halo as u64) * (rows + 2 * halo as u64) * 4
            }
        };
        let whole = crate::bake::layers::pass::check_whole(&self.layers, range, w, h)?;
        let fits = |rows: u64| {
            let texels = w as u64 * rows;
            input(rows) <= range
                && texels * 12 <= range
                && texels / 4 * SUM_BYTES <= range
                && (crate::vk::SLOTS as u64) * (input(rows) + texels * (out_per_texel + 12)) + whole <= limits.memory_budget
                && w as u64 <= limits.max_workgroup_count[0] as u64 * WORKGROUP[0] as u64
        };
        let preferred = match self.tiles.first() {
            Some(t) if t.width == w => t.height,
            _ => 8,
        };
        let r = band_rows(w, h, preferred, tile, fits)?;
        let bands = if h < 2 * r { 1 } else { h / r };
        let mut tiles = Vec::new();
        for b in 0..bands {
            let y = b * r;
            let rows = if b + 1 == bands { h - y } else { r };
            let input = if sampled { Rect { x: 0, y: 0, width: w, height: h } } else { Rect { x: 0, y, width: w, height: rows } };
            tiles.push(Tile { x: 0, y, width: w, height: rows, input, halo });
        }
        let max_rows = tiles.iter().map(|t| t.height).max().unwrap_or(1) as u64;
        for b in &mut self.buffers {
            b.bytes = match b.role {
                BufferRole::Heights => input(max_rows),
                BufferRole::Normals => w as u64 * max_rows * 4 * self.packing.words(),
                BufferRole::Derivatives | BufferRole::Slopes => w as u64 * max_rows * 8,
                BufferRole::Mask(_) => w as u64 * max_rows * 4,
            };
        }
        self.tiles = tiles;
        self.read_normals = read_normals;
        self.mips = Some(MipBands::new(chain, w, h, r));
        Ok(self)
    }
}
