//! What the transfer reads off the high mesh at its hits (`glsl/carried.glsl`): the device's
//! copies of its vertex colours, UVs and curvature, of each triangle's material, part and UV
//! scale, of the slot table and of the textures (one buffer read by address), and the maps
//! made from the pass's per-texel means ([`carried_maps`]).

use super::{Carried, CarriedMaps, TextureWrap};
use crate::error::{Error, Result};
use crate::math::mesh::transfer::{pad_ids, pad_rgba, HighMesh};
use glam::{DVec2, DVec3};

/// The device's copies, as words.
pub(super) struct CarriedWords {
    /// Per vertex, four unorm16 (two words).
    pub(super) colors: Vec<u32>,
    /// Per vertex, u and v.
    pub(super) uvs: Vec<f32>,
    /// Per triangle in the built order: material | part << 16, and the UV scale's bits.
    pub(super) triangles: Vec<u32>,
    /// Per material, per slot, twelve words (`glsl/carried.glsl`); the addresses are offsets
    /// into the texture buffer until [`CarriedWords::address`] adds its base.
    pub(super) slots: Vec<u32>,
    /// Every texture's texels, one after another.
    pub(super) texels: Vec<u32>,
}

impl CarriedWords {
    /// The copies of `carried` for `high`, its triangles in `order` (entry k the triangle built
    /// k-th).
    pub(super) fn new(high: &HighMesh, carried: &Carried, order: &[u32]) -> Result<CarriedWords> {
        let unorm = |v: f32| (v.clamp(0.0, 1.0) * 65535.0).round() as u32;
        let colors = if carried.color { high.colors.iter().flat_map(|c| [unorm(c[0]) | unorm(c[1]) << 16, unorm(c[2]) | unorm(c[3]) << 16]).collect() } else { Vec::new() };
        let uvs = if carried.slots > 0 { high.uvs.as_flattened().iter().map(|v| if v.is_nan() { 0.0 } else { *v }).collect() } else { Vec::new() };
        // Each triangle's part: the index of its part's name among the names.
        let names = part_names(high);
        let mut part_of = vec![0u32; high.triangles()];
        for (name, r) in &high.parts {
            let k = names.iter().position(|n| n == name).unwrap_or(0) as u32;
            part_of[r.start as usize..r.end as usize].fill(k);
        }
        if names.len() > 1 << 16 || carried.table.len() > 1 << 16 {
            return Err(Error::Usage(format!("the high mesh has {} parts and {} materials; a transfer reads at most 65536 of each", names.len(), carried.table.len())));
        }
        let p = |i: u32| DVec3::from_array(high.positions[i as usize].map(f64::from));
        let uv = |i: u32| high.uvs.get(i as usize).map_or(DVec2::ZERO, |v| DVec2::new(v[0] as f64, v[1] as f64));
        let triangles = order
            .iter()
            .flat_map(|&t| {
                let tri = &high.indices[3 * t as usize..3 * t as usize + 3];
                let area = (p(tri[1]) - p(tri[0])).cross(p(tri[2]) - p(tri[0])).length();
                let (e1, e2) = (uv(tri[1]) - uv(tri[0]), uv(tri[2]) - uv(tri[0]));
                let uv_area = (e1.x * e2.y - e1.y * e2.x).abs();
                let scale = if area > 0.0 && uv_area.is_finite() { (uv_area / area).sqrt() as f32 } else { 0.0 };
                let material = high.triangle_materials.get(t as usize).copied().unwrap_or(0);
                [material | part_of[t as usize] << 16, scale.to_bits()]
            })
            .collect();
        let mut offsets = Vec::with_capacity(carried.textures.len());
        let mut texels = Vec::new();
        for t in &carried.textures {
            offsets.push(4 * texels.len() as u64);
            texels.extend_from_slice(&t.texels);
        }
        let wrap = |w: TextureWrap| match w {
            TextureWrap::Repeat => 0,
            TextureWrap::Clamp => 1,
            TextureWrap::Mirror => 2,
        };
        let mut slots = Vec::with_capacity(carried.table.len() * carried.slots * 12);
        for row in &carried.table {
            for s in &row[..carried.slots] {
                let (head, flags) = match s.texture {
                    Some(k) => {
                        let t = &carried.textures[k as usize];
                        let o = offsets[k as usize];
                        let flags = 1 | (t.srgb as u32) << 1 | wrap(s.wrap[0]) << 2 | wrap(s.wrap[1]) << 4;
                        ([o as u32, (o >> 32) as u32, t.width, t.height, t.levels], flags)
                    }
                    None => ([0, 0, 1, 1, 1], 0),
                };
                slots.extend_from_slice(&head);
                slots.extend_from_slice(&[flags, s.channel.map_or(4, u32::from), 0]);
                slots.extend(s.factor.map(f32::to_bits));
            }
        }
        Ok(CarriedWords { colors, uvs, triangles, slots, texels })
    }

    /// Adds the texture buffer's device address to each slot record's offset.
    pub(super) fn address(&mut self, base: u64) {
        for r in self.slots.chunks_exact_mut(12) {
            if r[5] & 1 != 0 {
                let a = base + (r[0] as u64 | (r[1] as u64) << 32);
                (r[0], r[1]) = (a as u32, (a >> 32) as u32);
            }
        }
    }
}

/// The high mesh's part names, each once, in order: what `--object-id` colours and `--json`
/// lists.
pub fn part_names(high: &HighMesh) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for (n, _) in &high.parts {
        if !names.contains(n) {
            names.push(n.clone());
        }
    }
    if names.is_empty() {
        names.push(String::new());
    }
    names
}

/// The maps from the pass's per-texel words (`channels` uvec4s a texel), padded by the rings:
/// colours and slots averaged as the normals are, IDs copied from a nearer neighbour. `ids`
/// is each texel's first low triangle (`u32::MAX` for none).
pub(super) fn carried_maps(carried: &Carried, words: &[u32], channels: usize, ids: &[u32], (w, h): (u32, u32), rings: (&[u32], &[u32], &[u32])) -> CarriedMaps {
    let (dist, order, starts) = rings;
    let n = ids.len();
    let f = |i: usize, ch: usize| -> [f32; 4] { std::array::from_fn(|k| f32::from_bits(words[4 * (channels * i + ch) + k])) };
    let mut maps = CarriedMaps::default();
    let mut ch = 0;
    if carried.color {
        maps.color = (0..n).map(|i| f(i, 0)).collect();
        pad_rgba(&mut maps.color, w, h, dist, order, starts);
        ch = 1;
    }
    for j in 0..carried.slots {
        let mut slot: Vec<[f32; 4]> = (0..n).map(|i| f(i, ch + j)).collect();
        pad_rgba(&mut slot, w, h, dist, order, starts);
        maps.slots.push(slot);
    }
    if !carried.curvature.is_empty() || carried.ids {
        let last = channels - 1;
        let id = |i: usize| words[4 * (channels * i + last) + 1];
        if !carried.curvature.is_empty() {
            maps.curvature = (0..n).map(|i| f(i, last)[0]).collect();
            crate::math::mesh::transfer::pad(&mut maps.curvature, w, h, dist, order, starts);
        }
        if carried.ids {
            let (mut m, mut p): (Vec<u32>, Vec<u32>) = (0..n).map(id).map(|v| if v == u32::MAX { (v, v) } else { (v & 0xffff, v >> 16) }).unzip();
            pad_ids(&mut m, w, h, dist, order, starts);
            pad_ids(&mut p, w, h, dist, order, starts);
            (maps.materials, maps.parts) = (m, p);
        }
    }
    if !carried.islands.is_empty() {
        let mut islands: Vec<u32> = ids.iter().map(|&t| carried.islands.get(t as usize).copied().unwrap_or(u32::MAX)).collect();
        pad_ids(&mut islands, w, h, dist, order, starts);
        maps.islands = islands;
    }
    maps
}
