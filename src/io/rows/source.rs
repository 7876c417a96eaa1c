//! Opening a height map as rows: streamed where the format allows (PNG, scan-line EXR), else
//! decoded whole and served as rows.

use crate::io::exr::ExrRows;
use crate::io::pixels::DecodeOptions;
use crate::io::rows::png::PngRows;
use crate::io::rows::{FieldRows, HeightRows};
use crate::error::{Error, Result};
use crate::vocab::{HeightField, SampleDepth};
use std::borrow::Cow;
use std::fs::File;
use std::path::Path;

/// Opens `path` for reading by rows: streamed where the format allows, else decoded whole.
/// `replace` is the finiteness policy of [`crate::io::load_finite_height`]: NaN and ±Inf heights
/// become that value (counted by [`crate::io::HeightRows::replaced`]) or are refused naming the first.
pub fn open_rows(path: &Path, options: &DecodeOptions, replace: Option<f32>) -> Result<Box<dyn HeightRows>> {
    let decode_err = |message: String| Error::Decode { path: path.to_path_buf(), message };
    let mut magic = [0u8; 8];
    {
        use std::io::Read;
        let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
        if !meta.is_dir() {
            let n = File::open(path).and_then(|f| f.take(8).read(&mut magic)).map_err(|e| Error::io(path, e))?;
            if n < 8 {
                magic = [0; 8];
            }
        }
    }
    if magic.starts_with(&[0x89, b'P', b'N', b'G']) {
        if let Some(rows) = PngRows::open(path, options).map_err(decode_err)? {
            return Ok(Box::new(rows));
        }
    } else if magic.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        if let Some(rows) = ExrRows::open(path, options, replace).map_err(decode_err)? {
            return Ok(Box::new(rows));
        }
    }
    // Whole-image decode (it checks the header's size against MAX_TEXELS first).
    let (field, replaced) = crate::io::load_finite_height(path, options, replace)?;
    Ok(Box::new(Replacing { inner: FieldRows::new(Cow::Owned(field)), replaced }))
}

/// A decoded map with the count of non-finite heights replaced while decoding.
struct Replacing<R> {
    inner: R,
    replaced: usize,
}

impl<R: HeightRows> HeightRows for Replacing<R> {
    fn width(&self) -> u32 {
        self.inner.width()
    }
    fn height(&self) -> u32 {
        self.inner.height()
    }
    fn depth(&self) -> SampleDepth {
        self.inner.depth()
    }
    fn read_rows(&mut self, rows: u32, dst: &mut Vec<f32>) -> Result<()> {
        self.inner.read_rows(rows, dst)
    }
    fn tail(&self, rows: u32) -> Result<Vec<f32>> {
        self.inner.tail(rows)
    }
    fn max_abs(&mut self) -> Result<f32> {
        self.inner.max_abs()
    }
    fn streamed(&self) -> bool {
        self.inner.streamed()
    }
    fn replaced(&self) -> usize {
        self.replaced
    }
    fn take_field(&mut self) -> Option<HeightField> {
        self.inner.take_field()
    }
}
