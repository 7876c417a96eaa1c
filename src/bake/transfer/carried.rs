//! What the transfer reads off the high mesh at its hits (`glsl/carried.glsl`): the device's
//! copies of its vertex colours, UVs and curvature, of each triangle's material, part and UV
//! scale, of the slot table and of the textures (one buffer read by address), and the maps
//! made from the pass's per-texel means ([`CarriedReader`]).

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
    /// The texture buffer's size in words: every texture's texels, one after another.
    pub(super) texel_words: u64,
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
        let mut texel_words = 0u64;
        for t in &carried.textures {
            offsets.push(4 * texel_words);
            texel_words += t.texels.len() as u64;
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
        Ok(CarriedWords { colors, uvs, triangles, slots, texel_words })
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

/// The carried maps, read back band by band from the pass's per-texel words (`channels`
/// uvec4s a texel) straight into each map, then padded ([`CarriedReader::finish`]).
pub(super) struct CarriedReader {
    maps: CarriedMaps,
    channels: usize,
    color: bool,
    curvature: bool,
    ids: bool,
}

impl CarriedReader {
    /// A reader of `n` texels.
    pub(super) fn new(carried: &Carried, channels: usize, n: usize) -> CarriedReader {
        let (color, curvature, ids) = (carried.color && channels > 0, !carried.curvature.is_empty() && channels > 0, carried.ids && channels > 0);
        let slots = if channels > 0 { carried.slots } else { 0 };
        let room = |yes: bool| if yes { n } else { 0 };
        let maps = CarriedMaps {
            color: Vec::with_capacity(room(color)),
            slots: (0..slots).map(|_| Vec::with_capacity(n)).collect(),
            curvature: Vec::with_capacity(room(curvature)),
            materials: Vec::with_capacity(room(ids)),
            parts: Vec::with_capacity(room(ids)),
            islands: Vec::new(),
        };
        CarriedReader { maps, channels, color, curvature, ids }
    }

    /// The next texels' words, in order.
    pub(super) fn band(&mut self, words: &[u32]) {
        if self.channels == 0 {
            return;
        }
        let m = &mut self.maps;
        for t in words.chunks_exact(4 * self.channels) {
            let f = |ch: usize| -> [f32; 4] { std::array::from_fn(|k| f32::from_bits(t[4 * ch + k])) };
            let mut ch = 0;
            if self.color {
                m.color.push(f(0));
                ch = 1;
            }
            for (j, slot) in m.slots.iter_mut().enumerate() {
                slot.push(f(ch + j));
            }
            let last = 4 * (self.channels - 1);
            if self.curvature {
                m.curvature.push(f32::from_bits(t[last]));
            }
            if self.ids {
                let v = t[last + 1];
                let (material, part) = if v == u32::MAX { (v, v) } else { (v & 0xffff, v >> 16) };
                m.materials.push(material);
                m.parts.push(part);
            }
        }
    }

    /// The maps, with the islands of each texel's first low triangle (`ids`, `u32::MAX` for
    /// none), each padded by the rings on its own thread: colours and slots averaged as the
    /// normals are, IDs copied from a nearer neighbour.
    pub(super) fn finish(self, carried: &Carried, ids: &[u32], (w, h): (u32, u32), rings: (&[u32], &[u32], &[u32])) -> CarriedMaps {
        let (dist, order, starts) = rings;
        let mut maps = self.maps;
        if !carried.islands.is_empty() {
            maps.islands = ids.iter().map(|&t| carried.islands.get(t as usize).copied().unwrap_or(u32::MAX)).collect();
        }
        std::thread::scope(|scope| {
            let CarriedMaps { color, slots, curvature, materials, parts, islands } = &mut maps;
            for m in std::iter::once(color).chain(slots.iter_mut()).filter(|m| !m.is_empty()) {
                scope.spawn(move || pad_rgba(m, w, h, dist, order, starts));
            }
            if !curvature.is_empty() {
                scope.spawn(move || crate::math::mesh::transfer::pad(curvature, w, h, dist, order, starts));
            }
            for m in [materials, parts, islands].into_iter().filter(|m| !m.is_empty()) {
                scope.spawn(move || pad_ids(m, w, h, dist, order, starts));
            }
        });
        maps
    }
}
