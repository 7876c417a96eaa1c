//! Height maps read top to bottom, a band of rows at a time, so a map larger than memory can be
//! baked: [`HeightRows`], served by PNG row by row (`png.rs`), scan-line OpenEXR block by
//! block (`exr/rows.rs`), or a map decoded whole (JPEG, TIFF, interlaced PNG, tiled or
//! multi-level EXR, within [`MAX_TEXELS`]) as [`FieldRows`]; `source.rs` picks which.

internal! {
    mod png;
    mod source;
}

use crate::error::{Error, Result};
use crate::vocab::{HeightField, SampleDepth};
use crate::vocab::{MAX_STREAMED_TEXELS, MAX_TEXELS};
use std::borrow::Cow;

/// A height map read top to bottom.
pub trait HeightRows: Send {
    /// Width in texels.
    fn width(&self) -> u32;
    /// Height in texels.
    fn height(&self) -> u32;
    /// The depth of the stored samples.
    fn depth(&self) -> SampleDepth;
    /// Appends the heights of the next `rows` rows (fewer at the end of the map) to `dst`.
    fn read_rows(&mut self, rows: u32, dst: &mut Vec<f32>) -> Result<()>;
    /// The last `rows` rows of the map, read without disturbing the stream (a repeat wrap
    /// along v needs them before the first band).
    fn tail(&self, rows: u32) -> Result<Vec<f32>>;
    /// The largest |h| of the whole map, or an error naming its first NaN/Inf. Integer images
    /// answer 1 (their heights lie in [0, 1], which needs no prescaling either); float images
    /// read the file once more.
    fn max_abs(&mut self) -> Result<f32>;
    /// Whether the map is streamed (else it was decoded whole).
    fn streamed(&self) -> bool;
    /// How many NaN/Inf heights were replaced by the `--replace-nonfinite` value (known once
    /// [`HeightRows::max_abs`] has run).
    fn replaced(&self) -> usize {
        0
    }
    /// The whole field, where the map was decoded whole (moved out; the source is spent).
    fn take_field(&mut self) -> Option<HeightField> {
        None
    }
}

/// A height field already in memory, served as rows.
pub struct FieldRows<'a> {
    field: Cow<'a, HeightField>,
    next: u32,
}

impl<'a> FieldRows<'a> {
    /// Rows of `field`, from the top.
    pub fn new(field: Cow<'a, HeightField>) -> Self {
        Self { field, next: 0 }
    }
}

impl HeightRows for FieldRows<'_> {
    fn width(&self) -> u32 {
        self.field.width()
    }
    fn height(&self) -> u32 {
        self.field.height()
    }
    fn depth(&self) -> SampleDepth {
        self.field.depth()
    }
    fn read_rows(&mut self, rows: u32, dst: &mut Vec<f32>) -> Result<()> {
        let w = self.field.width() as usize;
        let end = (self.next + rows).min(self.field.height());
        dst.extend_from_slice(&self.field.texels()[self.next as usize * w..end as usize * w]);
        self.next = end;
        Ok(())
    }
    fn tail(&self, rows: u32) -> Result<Vec<f32>> {
        let (w, h) = (self.field.width() as usize, self.field.height() as usize);
        let first = h - (rows as usize).min(h);
        Ok(self.field.texels()[first * w..].to_vec())
    }
    fn max_abs(&mut self) -> Result<f32> {
        self.field.max_abs().map_err(Error::NonFinite)
    }
    fn streamed(&self) -> bool {
        false
    }
    fn take_field(&mut self) -> Option<HeightField> {
        let empty = Cow::Owned(HeightField::from_fn(1, 1, SampleDepth::F32, |_, _| 0.0));
        Some(std::mem::replace(&mut self.field, empty).into_owned())
    }
}

/// The last `rows` rows of a freshly opened source, reading past the others a row at a time.
pub(crate) fn last_rows(source: &mut dyn HeightRows, rows: u32) -> Result<Vec<f32>> {
    let skip = source.height() - rows.min(source.height());
    let mut scratch = Vec::new();
    for _ in 0..skip {
        scratch.clear();
        source.read_rows(1, &mut scratch)?;
    }
    let mut out = Vec::new();
    source.read_rows(rows, &mut out)?;
    Ok(out)
}

pub(crate) fn check_size(w: u64, h: u64) -> std::result::Result<(), String> {
    if w > 1 << 20 || h > 1 << 20 || w * h > MAX_STREAMED_TEXELS {
        return Err(format!(
            "the header claims {w}x{h} texels, beyond bumpbake's limits (2^20 a side, {MAX_STREAMED_TEXELS} texels streamed)"
        ));
    }
    Ok(())
}

/// Reads every row of `rows` into a height field (tests and the in-memory paths).
pub fn read_all(rows: &mut dyn HeightRows) -> Result<HeightField> {
    let (w, h) = (rows.width(), rows.height());
    if w as u64 * h as u64 > MAX_TEXELS {
        return Err(Error::TooLarge {
            width: w as u64,
            height: h as u64,
            limit: format!("bumpbake's limit of {MAX_TEXELS} texels held in memory"),
        });
    }
    let mut texels = Vec::with_capacity(w as usize * h as usize);
    rows.read_rows(h, &mut texels)?;
    HeightField::new(w, h, texels, rows.depth()).ok_or_else(|| Error::Internal("the map's rows do not match its size".into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn field_rows_hand_out_rows_in_order_and_the_tail() {
        let field = HeightField::from_fn(3, 4, SampleDepth::F32, |c, r| (r * 10 + c) as f32);
        let mut rows = FieldRows::new(Cow::Borrowed(&field));
        let mut got = Vec::new();
        rows.read_rows(3, &mut got).unwrap();
        assert_eq!(got.len(), 9);
        rows.read_rows(5, &mut got).unwrap();
        assert_eq!(got, field.texels());
        assert_eq!(rows.tail(1).unwrap(), vec![30.0, 31.0, 32.0]);
    }
}
