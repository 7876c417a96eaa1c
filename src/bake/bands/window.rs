//! The rows a band's tiles read ([`Window`]), gathered into a tile's heights with their halo,
//! and a tile's results scattered into their band: the host's side of the band loop
//! (`bands/mod.rs`).

use crate::bake::plan::Tile;
use crate::error::{Error, Result};
use crate::math::wrap::resolve_texel;
use crate::vocab::Wrap;
use crate::vocab::{BakeSettings, Surface};

/// The rows of the height field the current band needs, and the few the wrap rules reach from
/// the far edge.
pub(in crate::bake) struct Window {
    pub(in crate::bake) width: usize,
    /// First row held in `rows`.
    pub(in crate::bake) first: usize,
    pub(in crate::bake) rows: Vec<f32>,
    /// The first rows of the map (kept for a repeat wrap at the bottom edge).
    pub(in crate::bake) head: Vec<f32>,
    /// The last rows of the map (read up front for a repeat wrap at the top edge).
    pub(in crate::bake) tail: Vec<f32>,
    pub(in crate::bake) height: usize,
}

impl Window {
    fn held(&self) -> usize {
        self.rows.len() / self.width
    }

    fn row(&self, r: usize) -> Option<&[f32]> {
        let w = self.width;
        if r >= self.first && r < self.first + self.held() {
            let i = r - self.first;
            return Some(&self.rows[i * w..(i + 1) * w]);
        }
        let head_rows = self.head.len() / w;
        if r < head_rows {
            return Some(&self.head[r * w..(r + 1) * w]);
        }
        let tail_first = self.height - self.tail.len() / w;
        (r >= tail_first).then(|| &self.tail[(r - tail_first) * w..(r - tail_first + 1) * w])
    }
}

/// Rows a band's tiles read, halo included, clipped to the map.
pub(in crate::bake) fn rows_needed(tiles: &[Tile], height: u32) -> (usize, usize) {
    let first = tiles.iter().map(|t| t.input.y as i64 - t.halo as i64).min().unwrap_or(0).max(0) as usize;
    let end = tiles.iter().map(|t| (t.input.y + t.input.height + t.halo) as i64).max().unwrap_or(0).min(height as i64) as usize;
    (first, end)
}

/// Rows a wrap rule may reach at the edges beyond a band's own window: a repeat along v reads
/// the far edge (the sphere's pole rule and mirror/clamp stay near their own edge; a texture
/// transform's window is the whole map already).
pub(in crate::bake) fn edge_rows(s: &BakeSettings, halo: u32, height: u32) -> (usize, bool) {
    let keep = (2 * halo as usize + 2).min(height as usize);
    let far = s.uv.is_identity() && !matches!(s.surface, Surface::Sphere { .. }) && s.wrap_v == Wrap::Repeat;
    (keep, far)
}

/// Copies the tile's input rectangle plus halo into `dst` (row stride `tile.input_width()`),
/// resolving texels outside the image by the edge rules (`math::wrap::resolve_texel`). Inside
/// the image the halo is the real neighbours, so tiles stitch seamlessly. Heights are
/// multiplied by `prescale`, a power of two (exact; 1 for ordinary maps).
pub(in crate::bake) fn gather(window: &Window, s: &BakeSettings, tile: &Tile, prescale: f64, dst: &mut [f32]) -> Result<()> {
    gather_rows(|r| window.row(r), (window.width, window.height), s, tile, prescale, dst)
}

/// [`gather`] from a `w` × `h` map whose rows `row` gives (`None` for a row not held): the band
/// loop's window, or a layer's whole map.
pub(in crate::bake) fn gather_rows<'a>(
    row: impl Fn(usize) -> Option<&'a [f32]>,
    (w, h): (usize, usize),
    s: &BakeSettings,
    tile: &Tile,
    prescale: f64,
    dst: &mut [f32],
) -> Result<()> {
    let halo = tile.halo as i64;
    let (x0, y0) = (tile.input.x as i64 - halo, tile.input.y as i64 - halo);
    let missing = |r: usize| Error::Internal(format!("row {r} is not in the bake's window"));
    // Columns of a row inside the image; rows past an edge resolve texel by texel (the
    // sphere's pole rule shifts their columns).
    let cols: Vec<usize> = (0..tile.input_width() as i64).map(|i| resolve_texel(s, w, h, x0 + i, 0).0).collect();
    let scale = |v: f32| if prescale == 1.0 { v } else { (v as f64 * prescale) as f32 };
    for (iy, out) in dst.chunks_exact_mut(cols.len()).take(tile.input_height() as usize).enumerate() {
        let r = y0 + iy as i64;
        if (0..h as i64).contains(&r) {
            let src = row(r as usize).ok_or_else(|| missing(r as usize))?;
            for (d, &c) in out.iter_mut().zip(&cols) {
                *d = scale(src[c]);
            }
        } else {
            for (i, d) in out.iter_mut().enumerate() {
                let (c, rr) = resolve_texel(s, w, h, x0 + i as i64, r);
                *d = scale(row(rr).ok_or_else(|| missing(rr))?[c]);
            }
        }
    }
    Ok(())
}

/// Copies a tile's results (`n` values a texel) into their place in the band from row `band_y`.
pub(in crate::bake) fn scatter<T: Copy>(n: usize, map_width: u32, band_y: u32, tile: &Tile, src: &[T], out: &mut [T]) {
    let (tw, mw) = (tile.width as usize, map_width as usize);
    for row in 0..tile.height as usize {
        let src_row = &src[row * tw * n..(row + 1) * tw * n];
        let start = ((tile.y - band_y) as usize + row) * mw + tile.x as usize;
        out[start * n..(start + tw) * n].copy_from_slice(src_row);
    }
}
