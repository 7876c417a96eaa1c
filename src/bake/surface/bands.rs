//! Row bands for the surface passes (`surface/mod.rs`), so that AO and curvature run on
//! maps larger than one storage buffer or the device memory: each band keeps its rows and reads
//! `halo` rows either side of them from the map, by the map's edge rule, so that its kept rows
//! see everything they would see in the whole map. A map that fits is one band with no halo,
//! its own edge rule applied by the shaders.

use crate::error::{Error, Result};
use crate::vocab::Wrap;
use std::borrow::Cow;
use std::time::Duration;

/// One band: rows `keep` of the map, and the rows it reads, `first` (possibly negative) on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct Band {
    /// The map's rows this band writes.
    pub(super) keep: std::ops::Range<u32>,
    /// The map row of the band's row 0.
    pub(super) first: i64,
    /// The rows the band holds.
    pub(super) rows: u32,
}

impl Band {
    /// Whether the band is the whole map, read with the map's own vertical edge rule.
    fn is_whole(&self, h: u32) -> bool {
        self.first == 0 && self.rows == h
    }

    /// The band's rows of a row-major `w`-wide map of `T` (`per` values a texel), rows outside
    /// the map resolved by `wrap`.
    fn gather<T: Copy>(&self, map: &[T], w: u32, h: u32, per: usize, wrap: Wrap) -> Vec<T> {
        let row = w as usize * per;
        let mut out = Vec::with_capacity(self.rows as usize * row);
        for r in 0..self.rows as i64 {
            let y = wrap.resolve(self.first + r, h as usize);
            out.extend_from_slice(&map[y * row..(y + 1) * row]);
        }
        out
    }

    /// The kept rows of the band's row-major results.
    fn kept<'a, T>(&self, band: &'a [T], w: u32) -> &'a [T] {
        let skip = (self.keep.start as i64 - self.first) as usize * w as usize;
        &band[skip..skip + self.keep.len() * w as usize]
    }
}

/// Runs `pass` on each of `bands` of a `w`×`h` row-major `map` (`per` values a texel) and
/// returns the kept rows of its results, row-major, with the GPU time summed (none if any band
/// had none). The whole map goes in as it is with its own vertical edge rule `wrap_v`; a band
/// gets its rows read by `wrap_v` and clamp, its halo holding what its kept rows see.
pub(super) fn run_bands<T: Copy>(
    map: &[T],
    (w, h): (u32, u32),
    per: usize,
    wrap_v: Wrap,
    bands: Vec<Band>,
    mut pass: impl FnMut(&[T], &Band, Wrap) -> Result<(Vec<f32>, Option<Duration>)>,
) -> Result<(Vec<f32>, Option<Duration>)> {
    let mut out = Vec::with_capacity(w as usize * h as usize);
    let mut gpu = Some(Duration::ZERO);
    for band in &bands {
        let (input, rule) =
            if band.is_whole(h) { (Cow::Borrowed(map), wrap_v) } else { (Cow::Owned(band.gather(map, w, h, per, wrap_v)), Wrap::Clamp) };
        let (result, t) = pass(&input, band, rule)?;
        out.extend_from_slice(band.kept(&result, w));
        gpu = gpu.zip(t).map(|(a, b)| a + b);
    }
    Ok((out, gpu))
}

/// The bands of an `h`-row map whose passes need `halo` rows either side, when a band may hold
/// at most `fit` rows; `what` names the pass for the error when not even one kept row fits.
pub(super) fn bands(h: u32, halo: u32, fit: u32, what: &str) -> Result<Vec<Band>> {
    if fit >= h {
        return Ok(vec![Band { keep: 0..h, first: 0, rows: h }]);
    }
    let keep = fit.saturating_sub(2 * halo);
    if keep == 0 {
        return Err(Error::Usage(format!(
            "{what} needs bands of {halo} rows either side of the rows they keep, and the device holds {fit} rows of this map at once: a smaller radius fits"
        )));
    }
    Ok((0..h)
        .step_by(keep as usize)
        .map(|y0| {
            let y1 = (y0 + keep).min(h);
            Band { keep: y0..y1, first: y0 as i64 - halo as i64, rows: y1 - y0 + 2 * halo }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_map_that_fits_is_one_band_without_a_halo() {
        assert_eq!(bands(10, 3, 10, "x").unwrap(), vec![Band { keep: 0..10, first: 0, rows: 10 }]);
    }

    #[test]
    fn bands_cover_every_row_once_and_read_their_halo() {
        let b = bands(10, 2, 7, "x").unwrap();
        assert_eq!(b.iter().map(|b| b.keep.clone()).collect::<Vec<_>>(), vec![0..3, 3..6, 6..9, 9..10]);
        assert!(b.iter().all(|b| b.first == b.keep.start as i64 - 2 && b.rows == b.keep.len() as u32 + 4));
        let map: Vec<u32> = (0..10).collect();
        assert_eq!(b[0].gather(&map, 1, 10, 1, Wrap::Repeat), vec![8, 9, 0, 1, 2, 3, 4]);
        assert_eq!(b[3].gather(&map, 1, 10, 1, Wrap::Clamp), vec![7, 8, 9, 9, 9]);
        assert_eq!(b[3].kept(&b[3].gather(&map, 1, 10, 1, Wrap::Mirror), 1), &[9]);
    }

    #[test]
    fn a_halo_wider_than_a_band_is_an_error() {
        assert!(bands(100, 5, 10, "AO").is_err());
    }
}
