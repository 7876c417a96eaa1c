//! High poly to low poly: the detailed mesh a transfer bake reads its normals from, and what
//! the bake does per texel (`glsl/transfer.comp`).
//!
//! # The texel's ray
//!
//! At each of N = s² stratified positions in a texel (the centre for N = 1), the low mesh's
//! triangle covering it in UV space gives by barycentric interpolation the low surface point p,
//! its normal n̂ (normalized) and the tangent frame of the mesh bake (`math::mesh`: t̂ the
//! tangent made orthogonal to n̂, b̂ = w·(n̂ × t̂)). The ray starts on the cage, at p + F·n̂,
//! and runs along −n̂ for F + B: to p and B past it. With a cage mesh (the low mesh's vertices
//! and triangles, moved outward) it starts at the cage's matching point c and aims at p, for
//! |p − c| + B. The first hit on the high mesh gives its normal n_h, interpolated from its
//! vertex normals; tangent space writes (n_h·t̂, n_h·b̂, n_h·n̂), object space n_h. A ray that
//! hits nothing keeps the low normal ((0, 0, 1) in tangent space, n̂ in object space). The
//! texel's normal is the normalized mean of its samples', its height the mean over its hits of
//! the hit's signed distance from p (positive towards the cage), its miss fraction the share
//! of its covered samples whose ray missed.

use super::carried::HighMaterial;
use glam::DVec3;

/// The sample counts a transfer takes (s² for s = 1, 2, 3, 4, 8).
pub const SAMPLE_COUNTS: [u32; 5] = [1, 4, 9, 16, 64];

/// The default front and rear distances as a fraction of the high mesh's bounding-box
/// diagonal (Substance's "relative to bounding box" defaults, 0.01 each).
pub const RELATIVE_DISTANCE: f64 = 0.01;

/// The default reach of AO's and thickness's rays, relative to the high mesh's bounding-box
/// diagonal.
pub const RELATIVE_MAP_DISTANCE: f64 = 0.1;

/// How far off a hit the map rays start, along its normal, relative to the diagonal.
pub const RELATIVE_OFFSET: f64 = 1e-5;

/// The most rays a texel for the maps.
pub const MAX_MAP_RAYS: u32 = 4096;

/// A detailed mesh as indexed triangles: what a transfer's rays hit.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HighMesh {
    /// Vertex positions, object space.
    pub positions: Vec<[f32; 3]>,
    /// Vertex normals, unit length: the file's, or area-weighted from the triangles.
    pub normals: Vec<[f32; 3]>,
    /// Three vertex indices a triangle.
    pub indices: Vec<u32>,
    /// Whether the normals were made from the triangles (the file had none).
    pub generated_normals: bool,
    /// Its parts by name, each a range of triangles (a part may have several ranges): what
    /// `--match name` pairs with the low mesh's parts.
    pub parts: Vec<(String, std::ops::Range<u32>)>,
    /// Per vertex, its texture coordinates (v up), NaN where its part has none; empty where no
    /// part has any.
    pub uvs: Vec<[f32; 2]>,
    /// Per vertex, its colour in linear RGBA, NaN where its part has none; empty where no part
    /// has any.
    pub colors: Vec<[f32; 4]>,
    /// The materials (none: every triangle is [`HighMaterial::default_material`]).
    pub materials: Vec<HighMaterial>,
    /// Per triangle, its material (an index into `materials`); empty: material 0.
    pub triangle_materials: Vec<u32>,
    /// What reading it warns of (an MTL file that cannot be read).
    pub warnings: Vec<String>,
}

impl HighMesh {
    /// Its materials, the default one where it names none.
    pub fn materials_or_default(&self) -> Vec<HighMaterial> {
        if self.materials.is_empty() {
            vec![HighMaterial::default_material()]
        } else {
            self.materials.clone()
        }
    }

    /// The first part (by name) one of whose triangles has a vertex without `what` (NaN, or
    /// `what` empty): the part a map that needs it cannot be made of.
    pub fn part_lacking<const N: usize>(&self, what: &[[f32; N]]) -> Option<&str> {
        self.parts.iter().find_map(|(name, r)| {
            let lacks = what.is_empty()
                || self.indices[3 * r.start as usize..3 * r.end as usize].iter().any(|&i| what[i as usize][0].is_nan());
            lacks.then_some(name.as_str())
        })
    }

    /// How many triangles.
    pub fn triangles(&self) -> usize {
        self.indices.len() / 3
    }

    /// Edges (vertices welded by position) that only one triangle has: 0 for a closed
    /// surface, from which no inward ray can escape.
    pub fn open_edges(&self) -> usize {
        let mut welded: std::collections::HashMap<[u32; 3], u32> = std::collections::HashMap::with_capacity(self.positions.len());
        let ids: Vec<u32> = self
            .positions
            .iter()
            .map(|p| {
                let next = welded.len() as u32;
                *welded.entry(p.map(|v| (v + 0.0).to_bits())).or_insert(next)
            })
            .collect();
        let mut edges: std::collections::HashMap<(u32, u32), u32> = std::collections::HashMap::with_capacity(self.indices.len());
        for t in self.indices.chunks_exact(3) {
            for k in 0..3 {
                let (a, b) = (ids[t[k] as usize], ids[t[(k + 1) % 3] as usize]);
                if a != b {
                    *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
                }
            }
        }
        edges.values().filter(|&&n| n == 1).count()
    }

    /// The positions' bounding box (min, max).
    pub fn bounds(&self) -> (DVec3, DVec3) {
        bounds(&self.positions)
    }

    /// Checks what a ray query relies on: finite positions and normals, indices within the
    /// vertices, at least one triangle. The message names the first defect.
    pub fn check(&self) -> Result<(), String> {
        if self.indices.len() < 3 {
            return Err("the mesh has no triangles".into());
        }
        if let Some(i) = self.positions.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(format!("vertex {i} has a NaN or infinite position"));
        }
        if let Some(i) = self.normals.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(format!("vertex {i} has a NaN or infinite normal"));
        }
        let n = self.positions.len();
        if let Some(k) = self.indices.iter().position(|&i| i as usize >= n) {
            return Err(format!("triangle {} has vertex index {}, past the {n} vertices", k / 3, self.indices[k]));
        }
        for (len, what) in [(self.uvs.len(), "texture coordinates"), (self.colors.len(), "colours")] {
            if len != 0 && len != n {
                return Err(format!("{len} vertex {what} for {n} vertices"));
            }
        }
        let m = self.materials.len().max(1) as u32;
        if !self.triangle_materials.is_empty() && (self.triangle_materials.len() != self.triangles() || self.triangle_materials.iter().any(|&t| t >= m)) {
            return Err("the triangles' materials do not match its triangles and materials".into());
        }
        Ok(())
    }

    /// Fills `normals` with area-weighted vertex normals (the sum of the cross products of the
    /// triangles sharing each vertex, normalized); vertices of no triangle get +Z.
    pub fn generate_normals(&mut self) {
        let mut sum = vec![DVec3::ZERO; self.positions.len()];
        let p = |i: u32| DVec3::from_array(self.positions[i as usize].map(f64::from));
        for t in self.indices.chunks_exact(3) {
            let n = (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0]));
            for &i in t {
                sum[i as usize] += n;
            }
        }
        self.normals = sum.into_iter().map(|n| n.try_normalize().unwrap_or(DVec3::Z).as_vec3().to_array()).collect();
        self.generated_normals = true;
    }
}

/// The high part a low part named `low` sees under `--match name`: `X_high` for a low part
/// `X_low` or `X` (Substance's rule; case-sensitive).
pub fn high_name(low: &str) -> String {
    format!("{}_high", low.strip_suffix("_low").unwrap_or(low))
}

/// The bounding box (min, max) of `points`.
pub fn bounds(points: &[[f32; 3]]) -> (DVec3, DVec3) {
    points.iter().fold((DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)), |(lo, hi), p| {
        let p = DVec3::from_array(p.map(f64::from));
        (lo.min(p), hi.max(p))
    })
}

/// Whether two boxes (min, max) overlap, each grown by `margin`.
pub fn boxes_overlap(a: (DVec3, DVec3), b: (DVec3, DVec3), margin: f64) -> bool {
    (a.0 - margin).cmple(b.1 + margin).all() && (b.0 - margin).cmple(a.1 + margin).all()
}

/// Sub-texel positions per side for `samples` (its square root), where it is one of
/// [`SAMPLE_COUNTS`].
pub fn samples_side(samples: u32) -> Option<u32> {
    SAMPLE_COUNTS.contains(&samples).then(|| (samples as f64).sqrt().round() as u32)
}

/// Walks the padding rings: round k visits each texel of `order[starts[k − 1]..starts[k]]`
/// (8-neighbour distance k from the covered texels, `bake::mesh::rings`) with its neighbours
/// nearer than k, row by row and then column by column, the map's edges clamped.
fn walk_rings(w: u32, h: u32, dist: &[u32], order: &[u32], starts: &[u32], mut visit: impl FnMut(usize, &mut dyn Iterator<Item = usize>)) {
    let (w, h) = (w as i64, h as i64);
    for k in 1..starts.len() {
        let (first, end) = (starts[k - 1] as usize, starts[k] as usize);
        if first == end {
            break;
        }
        for &i in &order[first..end] {
            let (c, r) = (i as i64 % w, i as i64 / w);
            let mut near = ((r - 1).max(0)..=(r + 1).min(h - 1))
                .flat_map(|rr| ((c - 1).max(0)..=(c + 1).min(w - 1)).map(move |cc| (rr * w + cc) as usize))
                .filter(|&j| (dist[j] as usize) < k);
            visit(i as usize, &mut near);
        }
    }
}

/// Fills the padding rings of a map of `N`-vectors in place, as `mesh_pad.comp` fills the
/// normals: each ring texel ([`walk_rings`]) becomes the mean of its neighbours nearer than its
/// ring. `unit` renormalizes each mean (normals).
fn pad_rings<const N: usize>(values: &mut [[f32; N]], w: u32, h: u32, dist: &[u32], order: &[u32], starts: &[u32], unit: bool) {
    walk_rings(w, h, dist, order, starts, |i, near| {
        let mut sum = [0f64; N];
        let mut count = 0;
        for j in near {
            for (s, v) in sum.iter_mut().zip(values[j]) {
                *s += v as f64;
            }
            count += 1;
        }
        if count > 0 {
            let scale = if unit { 1.0 / sum.iter().map(|s| s * s).sum::<f64>().sqrt().max(1e-30) } else { 1.0 / count as f64 };
            values[i] = sum.map(|s| (s * scale) as f32);
        }
    });
}

/// [`pad_rings`] for a gray map.
pub fn pad(values: &mut [f32], w: u32, h: u32, dist: &[u32], order: &[u32], starts: &[u32]) {
    let mut one: Vec<[f32; 1]> = values.iter().map(|&v| [v]).collect();
    pad_rings(&mut one, w, h, dist, order, starts, false);
    for (v, o) in values.iter_mut().zip(one) {
        *v = o[0];
    }
}

/// [`pad_rings`] for RGBA colours.
pub fn pad_rgba(values: &mut [[f32; 4]], w: u32, h: u32, dist: &[u32], order: &[u32], starts: &[u32]) {
    pad_rings(values, w, h, dist, order, starts, false);
}

/// The padding rings of a map of IDs: each ring texel ([`walk_rings`]) takes the ID of its first
/// neighbour nearer than its ring, so an ID map's padding holds only the IDs of its texels, never
/// a blend.
pub fn pad_ids(values: &mut [u32], w: u32, h: u32, dist: &[u32], order: &[u32], starts: &[u32]) {
    walk_rings(w, h, dist, order, starts, |i, near| {
        if let Some(j) = near.next() {
            values[i] = values[j];
        }
    });
}

/// [`pad_rings`] for unit vectors (bent normals).
pub fn pad_unit(values: &mut [[f32; 3]], w: u32, h: u32, dist: &[u32], order: &[u32], starts: &[u32]) {
    pad_rings(values, w, h, dist, order, starts, true);
}

/// `indices` (three a triangle) with the triangles in the order of the Morton code of their
/// centroids within the mesh's box (10 bits an axis), ties in their own order: neighbours in
/// space are neighbours in the list, each triangle's vertices as they were. A driver that builds
/// its acceleration structure from the triangles in the order given (lavapipe) builds a far
/// better one from this order, 17× faster to trace on a scan's triangles in the file's order; a
/// driver that sorts them itself loses nothing.
pub fn spatially_sorted(positions: &[[f32; 3]], indices: &[u32]) -> Vec<u32> {
    spatial_order(positions, indices).into_iter().flat_map(|t| indices[3 * t as usize..3 * t as usize + 3].iter().copied()).collect()
}

/// The triangles of `indices` in the order of [`spatially_sorted`]: entry k is the triangle
/// that goes k-th.
pub fn spatial_order(positions: &[[f32; 3]], indices: &[u32]) -> Vec<u32> {
    let (lo, hi) = bounds(positions);
    let scale = (hi - lo).max(DVec3::splat(f64::MIN_POSITIVE));
    let spread = |v: u32| {
        // The 10 bits of v, two zero bits between each.
        let mut x = v & 0x3ff;
        x = (x | (x << 16)) & 0x0300_00ff;
        x = (x | (x << 8)) & 0x0300_f00f;
        x = (x | (x << 4)) & 0x030c_30c3;
        (x | (x << 2)) & 0x0924_9249
    };
    let mut keyed: Vec<(u32, u32)> = indices
        .chunks_exact(3)
        .enumerate()
        .map(|(t, tri)| {
            let c = tri.iter().map(|&i| DVec3::from_array(positions[i as usize].map(f64::from))).sum::<DVec3>() / 3.0;
            let q = ((c - lo) / scale * 1023.0).round().clamp(DVec3::ZERO, DVec3::splat(1023.0)).as_uvec3();
            (spread(q.x) | spread(q.y) << 1 | spread(q.z) << 2, t as u32)
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, t)| t).collect()
}
