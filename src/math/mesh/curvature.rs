//! The mean curvature of a high mesh at its vertices ([`mean_curvature`]), which a transfer
//! interpolates at each hit (`--curvature`).
//!
//! At vertex i, with its one-ring welded by position, the cotangent Laplacian
//! Δx_i = 1/(2 A_i) Σ_j (cot α_ij + cot β_ij)(x_j − x_i) is −2H n̂ (Meyer, Desbrun, Schröder
//! and Barr 2003), A_i the mixed Voronoi area of its triangles. H = −Δx_i·n̂_i / 2, n̂_i the
//! area-weighted normal: (κ₁ + κ₂)/2, positive where the surface is convex (a sphere of radius
//! R: 1/R; a cylinder: 1/(2R)), in 1/units. A vertex on an open edge has no full ring: it takes
//! the mean of its neighbours that have one (0 where none has).

use glam::DVec3;
use std::collections::HashMap;

/// Per vertex of `positions` (triangles `indices`, three a triangle), the mean curvature H.
pub fn mean_curvature(positions: &[[f32; 3]], indices: &[u32]) -> Vec<f32> {
    // Vertices welded by position: seams of normals or UVs split a file's vertices.
    let mut welded: HashMap<[u32; 3], u32> = HashMap::with_capacity(positions.len());
    let mut points: Vec<DVec3> = Vec::new();
    let ids: Vec<u32> = positions
        .iter()
        .map(|p| {
            *welded.entry(p.map(|v| (v + 0.0).to_bits())).or_insert_with(|| {
                points.push(DVec3::from_array(p.map(f64::from)));
                points.len() as u32 - 1
            })
        })
        .collect();
    let n = points.len();
    let (mut lap, mut area, mut normal) = (vec![DVec3::ZERO; n], vec![0f64; n], vec![DVec3::ZERO; n]);
    let mut edges: HashMap<(u32, u32), i32> = HashMap::with_capacity(indices.len());
    for t in indices.chunks_exact(3) {
        let v = [ids[t[0] as usize], ids[t[1] as usize], ids[t[2] as usize]];
        if v[0] == v[1] || v[1] == v[2] || v[0] == v[2] {
            continue;
        }
        let x = v.map(|i| points[i as usize]);
        let cross = (x[1] - x[0]).cross(x[2] - x[0]);
        let a2 = cross.length();
        if a2 == 0.0 {
            continue;
        }
        let obtuse = (0..3).find(|&k| (x[(k + 1) % 3] - x[k]).dot(x[(k + 2) % 3] - x[k]) < 0.0);
        for k in 0..3 {
            let (i, j, o) = (k, (k + 1) % 3, (k + 2) % 3);
            // The edge i–j, opposite corner o.
            let (ei, ej) = (x[i] - x[o], x[j] - x[o]);
            let cot = ei.dot(ej) / a2;
            let d = x[j] - x[i];
            lap[v[i] as usize] += cot * d;
            lap[v[j] as usize] -= cot * d;
            let key = (v[i].min(v[j]), v[i].max(v[j]));
            *edges.entry(key).or_insert(0) += 1;
            normal[v[k] as usize] += cross;
            // Mixed area: Voronoi for a non-obtuse triangle, else half or a quarter of it.
            area[v[k] as usize] += match obtuse {
                None => {
                    let (a, b) = (x[(k + 1) % 3] - x[k], x[(k + 2) % 3] - x[k]);
                    let (cb, cc) = (cot_at(x, (k + 2) % 3, a2), cot_at(x, (k + 1) % 3, a2));
                    (a.length_squared() * cb + b.length_squared() * cc) / 8.0
                }
                Some(o) if o == k => a2 / 4.0,
                Some(_) => a2 / 8.0,
            };
        }
    }
    let mut open = vec![false; n];
    for (&(a, b), &count) in &edges {
        if count != 2 {
            open[a as usize] = true;
            open[b as usize] = true;
        }
    }
    let mut h: Vec<f64> = (0..n)
        .map(|i| {
            let nn = normal[i].try_normalize().unwrap_or(DVec3::ZERO);
            if area[i] > 0.0 {
                -lap[i].dot(nn) / (4.0 * area[i])
            } else {
                0.0
            }
        })
        .collect();
    // A boundary vertex takes its closed neighbours' mean.
    let mut sum = vec![(0f64, 0u32); n];
    for &(a, b) in edges.keys() {
        let (a, b) = (a as usize, b as usize);
        if open[a] && !open[b] {
            sum[a].0 += h[b];
            sum[a].1 += 1;
        }
        if open[b] && !open[a] {
            sum[b].0 += h[a];
            sum[b].1 += 1;
        }
    }
    for i in 0..n {
        if open[i] {
            h[i] = if sum[i].1 > 0 { sum[i].0 / sum[i].1 as f64 } else { 0.0 };
        }
    }
    ids.iter().map(|&i| h[i as usize] as f32).collect()
}

/// The cotangent of triangle `x`'s angle at corner `k` (`a2` twice its area).
fn cot_at(x: [DVec3; 3], k: usize, a2: f64) -> f64 {
    (x[(k + 1) % 3] - x[k]).dot(x[(k + 2) % 3] - x[k]) / a2
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A UV sphere of radius r, its poles included.
    fn sphere(r: f32, seg: u32, rings: u32) -> (Vec<[f32; 3]>, Vec<u32>) {
        let mut p = vec![[0.0, 0.0, r]];
        for k in 1..rings {
            let th = std::f32::consts::PI * k as f32 / rings as f32;
            for s in 0..seg {
                let ph = std::f32::consts::TAU * s as f32 / seg as f32;
                p.push([r * th.sin() * ph.cos(), r * th.sin() * ph.sin(), r * th.cos()]);
            }
        }
        p.push([0.0, 0.0, -r]);
        let at = |k: u32, s: u32| 1 + (k - 1) * seg + s % seg;
        let mut idx = Vec::new();
        for s in 0..seg {
            idx.extend([0, at(1, s), at(1, s + 1)]);
            idx.extend([at(rings - 1, s), p.len() as u32 - 1, at(rings - 1, s + 1)]);
        }
        for k in 1..rings - 1 {
            for s in 0..seg {
                idx.extend([at(k, s), at(k + 1, s), at(k + 1, s + 1), at(k, s), at(k + 1, s + 1), at(k, s + 1)]);
            }
        }
        (p, idx)
    }

    #[test]
    fn a_sphere_has_one_over_r_outward() {
        let (p, i) = sphere(2.0, 96, 48);
        let h = mean_curvature(&p, &i);
        let mean = h.iter().map(|&v| v as f64).sum::<f64>() / h.len() as f64;
        assert!((mean - 0.5).abs() < 0.005, "{mean}");
        // Inside out: concave, negative.
        let flipped: Vec<u32> = i.chunks_exact(3).flat_map(|t| [t[0], t[2], t[1]]).collect();
        let h = mean_curvature(&p, &flipped);
        assert!(h.iter().all(|&v| v < 0.0));
    }
}
