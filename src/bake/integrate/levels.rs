//! The multigrid hierarchy that preconditions the solve: weighted graph Laplacians on ever
//! coarser grids (`glsl/integrate_mg.comp` applies them). Level 0 is the map's 5-point
//! Laplacian with its edge rules (an edge across a repeating axis's seam, none past a clamped
//! or mirrored edge); each coarser level aggregates 2×2 cells (one where an axis is odd) and
//! takes the Galerkin weights: the sum of the fine edges between two aggregates.

use crate::vocab::Wrap;

/// Levels stop coarsening once neither side exceeds this many cells.
pub const COARSEST: u32 = 4;

/// One level: the weight of each cell's edge to its right neighbour and to the one below
/// (indices wrap; 0 where there is no edge).
#[derive(Debug, Clone, PartialEq)]
pub struct Level {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Right-edge weights, row-major.
    pub wr: Vec<f32>,
    /// Down-edge weights, row-major.
    pub wd: Vec<f32>,
}

/// The sizes of every level of a `width` × `height` map, finest first.
pub fn sizes(width: u32, height: u32) -> Vec<(u32, u32)> {
    let mut out = vec![(width, height)];
    while let Some(&(w, h)) = out.last().filter(|(w, h)| w.max(h) > &COARSEST) {
        out.push((w.div_ceil(2), h.div_ceil(2)));
    }
    out
}

/// Level 0 of a `width` × `height` map under `wraps`; with a `mask`, only edges between two
/// texels inside it.
pub fn finest(width: u32, height: u32, wraps: [Wrap; 2], mask: Option<&[bool]>) -> Level {
    let (w, h) = (width as usize, height as usize);
    let mut wr = vec![1.0f32; w * h];
    let mut wd = vec![1.0f32; w * h];
    for r in 0..h {
        // No edge past a clamped or mirrored edge, nor from a one-texel axis to itself.
        if wraps[0] != Wrap::Repeat || w == 1 {
            wr[r * w + w - 1] = 0.0;
        }
    }
    if wraps[1] != Wrap::Repeat || h == 1 {
        wd[(h - 1) * w..].iter_mut().for_each(|v| *v = 0.0);
    }
    if let Some(m) = mask {
        for r in 0..h {
            for c in 0..w {
                let i = r * w + c;
                if !(m[i] && m[r * w + (c + 1) % w]) {
                    wr[i] = 0.0;
                }
                if !(m[i] && m[((r + 1) % h) * w + c]) {
                    wd[i] = 0.0;
                }
            }
        }
    }
    Level { width, height, wr, wd }
}

/// The next coarser level.
pub fn coarsen(fine: &Level) -> Level {
    let (w, h) = (fine.width as usize, fine.height as usize);
    let (cw, ch) = (w.div_ceil(2), h.div_ceil(2));
    let mut wr = vec![0.0f32; cw * ch];
    let mut wd = vec![0.0f32; cw * ch];
    for r in 0..h {
        for c in 0..w {
            let i = r * w + c;
            let parent = (r / 2) * cw + c / 2;
            // An edge between two cells of one aggregate vanishes; any other joins the parent to
            // its right (or lower) neighbour, across the seam where the axis repeats.
            if c / 2 != ((c + 1) % w) / 2 {
                wr[parent] += fine.wr[i];
            }
            if r / 2 != ((r + 1) % h) / 2 {
                wd[parent] += fine.wd[i];
            }
        }
    }
    Level { width: cw as u32, height: ch as u32, wr, wd }
}

/// Every level of a `width` × `height` map, finest first ([`sizes`]).
pub fn hierarchy(width: u32, height: u32, wraps: [Wrap; 2], mask: Option<&[bool]>) -> Vec<Level> {
    let count = sizes(width, height).len();
    let mut levels = vec![finest(width, height, wraps, mask)];
    while let Some(last) = levels.last().filter(|_| levels.len() < count) {
        let next = coarsen(last);
        levels.push(next);
    }
    levels
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coarse_weights_count_the_fine_edges_between_aggregates() {
        let levels = hierarchy(5, 4, [Wrap::Clamp, Wrap::Repeat], None);
        assert_eq!(levels.iter().map(|l| (l.width, l.height)).collect::<Vec<_>>(), vec![(5, 4), (3, 2)]);
        let l1 = &levels[1];
        // Two fine rows cross between columns 0|1 and 1|2 of the coarse grid; none leave
        // column 2 (clamped). Down edges: 3 (or 1 in the odd column) fine edges each way round
        // the repeating axis of two coarse rows.
        assert_eq!(l1.wr, vec![2.0, 2.0, 0.0, 2.0, 2.0, 0.0]);
        assert_eq!(l1.wd, vec![2.0, 2.0, 1.0, 2.0, 2.0, 1.0]);
    }
}
