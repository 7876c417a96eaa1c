//! The islands of a mask in height from normals ([`crate::math::integrate`]): its 4-connected parts,
//! each integrated on its own and shifted to its own minimum 0.

use crate::vocab::Wrap;

/// The islands of a mask: each texel inside gets the index of its 4-connected component
/// (connected across a repeating axis's seam), each texel outside `None`. Without a mask the
/// whole map is island 0, and the list is empty (no texel-sized list for a map of one island).
pub fn islands(w: usize, h: usize, wraps: [Wrap; 2], mask: Option<&[bool]>) -> Vec<Option<u32>> {
    let Some(m) = mask else { return Vec::new() };
    let mut label = vec![None; w * h];
    let mut next = 0u32;
    let mut stack = Vec::new();
    for start in 0..w * h {
        if !m[start] || label[start].is_some() {
            continue;
        }
        label[start] = Some(next);
        stack.push(start);
        while let Some(i) = stack.pop() {
            let (c, r) = ((i % w) as i64, (i / w) as i64);
            for (dc, dr) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                let (nc, nr) = (c + dc, r + dr);
                let off = |v: i64, n: usize, wrap: Wrap| wrap != Wrap::Repeat && (v < 0 || v >= n as i64);
                if off(nc, w, wraps[0]) || off(nr, h, wraps[1]) {
                    continue;
                }
                let j = wraps[1].resolve(nr, h) * w + wraps[0].resolve(nc, w);
                if m[j] && label[j].is_none() {
                    label[j] = Some(next);
                    stack.push(j);
                }
            }
        }
        next += 1;
    }
    label
}

/// Shifts each island of `heights` so that its minimum is 0 and sets every texel outside the
/// islands to 0 (`islands` empty: the whole map is one). Returns the largest island's range
/// (max − min).
pub fn shift_islands(heights: &mut [f32], islands: &[Option<u32>]) -> f64 {
    if islands.is_empty() {
        let lo = heights.iter().copied().fold(f32::INFINITY, f32::min);
        let hi = heights.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        heights.iter_mut().for_each(|v| *v -= lo);
        return if heights.is_empty() { 0.0 } else { (hi - lo) as f64 };
    }
    let count = islands.iter().flatten().max().map_or(0, |&m| m as usize + 1);
    let mut lo = vec![f32::INFINITY; count];
    let mut hi = vec![f32::NEG_INFINITY; count];
    for (v, island) in heights.iter().zip(islands) {
        if let Some(k) = island {
            lo[*k as usize] = lo[*k as usize].min(*v);
            hi[*k as usize] = hi[*k as usize].max(*v);
        }
    }
    for (v, island) in heights.iter_mut().zip(islands) {
        *v = island.map_or(0.0, |k| *v - lo[k as usize]);
    }
    lo.iter().zip(&hi).map(|(l, h)| (h - l) as f64).fold(0.0, f64::max)
}
