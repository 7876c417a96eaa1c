//! Scan-line OpenEXR heights streamed block by block (decoded ahead on the block reader's
//! threads), with the finiteness policy applied per row.

use super::file::ExrFile;
use super::parallel::BlockStream;
use crate::error::{Error, Result};
use crate::io::pixels::{exr_channel_index, DecodeOptions};
use crate::io::rows::{last_rows, HeightRows};
use crate::vocab::{NonFinite, SampleDepth};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A scan-line OpenEXR's height channel, a block at a time, in row order.
pub(crate) struct ExrRows {
    path: PathBuf,
    options: DecodeOptions,
    replace: Option<f32>,
    blocks: BlockStream,
    width: u32,
    height: u32,
    /// The current block's planes (the height channel's first), and how many of its rows
    /// were handed out.
    block: Vec<Vec<f32>>,
    taken: usize,
    /// The next row to hand out.
    next: u32,
    /// NaN/Inf heights replaced so far.
    replaced: usize,
}

impl ExrRows {
    /// `None` where the file's layout is not one the block reader takes (several parts,
    /// tiles, mip maps, subsampling, deep data): it is then decoded whole.
    pub(crate) fn open(path: &Path, options: &DecodeOptions, replace: Option<f32>) -> std::result::Result<Option<Self>, String> {
        if options.srgb {
            return Err("--srgb applies to 8- and 16-bit images; OpenEXR samples are linear already".into());
        }
        let Some(file) = ExrFile::open(path)? else { return Ok(None) };
        let names: Vec<String> = file.channels.iter().map(|c| c.name.clone()).collect();
        let channel = exr_channel_index(&names, options.channel)?;
        let (width, height) = (file.width as u32, file.height as u32);
        Ok(Some(Self {
            path: path.to_path_buf(),
            options: *options,
            replace,
            blocks: BlockStream::new(Arc::new(file), vec![channel]),
            width,
            height,
            block: Vec::new(),
            taken: 0,
            next: 0,
            replaced: 0,
        }))
    }

    fn err(&self, message: String) -> Error {
        Error::Decode { path: self.path.clone(), message }
    }

    /// Rows not yet handed out of the current block.
    fn left(&self) -> usize {
        self.block.first().map_or(0, |p| p.len() / self.width as usize) - self.taken
    }

    /// Moves to the next block, handing the finished one back.
    fn next_block(&mut self) -> Result<()> {
        let planes = match self.blocks.next_block() {
            Some(Ok(planes)) => planes,
            Some(Err(e)) => return Err(self.err(e)),
            None => return Err(self.err("cannot read OpenEXR: the file ends early (blocks missing)".into())),
        };
        self.blocks.recycle(std::mem::replace(&mut self.block, planes));
        self.taken = 0;
        Ok(())
    }

    /// Applies the inversion and the finiteness policy to `rows` heights, the first at row
    /// `first`.
    fn police(&mut self, rows: &mut [f32], first: u32) -> Result<()> {
        let w = self.width as usize;
        if self.options.invert {
            rows.iter_mut().for_each(|v| *v = -*v);
        }
        if rows.iter().all(|v| v.is_finite()) {
            return Ok(());
        }
        for (i, v) in rows.iter_mut().enumerate().filter(|(_, v)| !v.is_finite()) {
            match self.replace {
                Some(x) => {
                    *v = x;
                    self.replaced += 1;
                }
                None => {
                    let bad = NonFinite { row: first + (i / w) as u32, column: (i % w) as u32, value: *v };
                    return Err(Error::Decode { path: self.path.clone(), message: bad.to_string() });
                }
            }
        }
        Ok(())
    }

    /// A second reader of the same file, from its first row.
    fn again(&self) -> Result<ExrRows> {
        ExrRows::open(&self.path, &self.options, self.replace).map_err(|m| self.err(m))?.ok_or_else(|| self.err("changed while reading".into()))
    }
}

impl HeightRows for ExrRows {
    fn width(&self) -> u32 {
        self.width
    }
    fn height(&self) -> u32 {
        self.height
    }
    fn depth(&self) -> SampleDepth {
        SampleDepth::F32
    }
    fn read_rows(&mut self, rows: u32, dst: &mut Vec<f32>) -> Result<()> {
        let end = (self.next + rows).min(self.height);
        let w = self.width as usize;
        while self.next < end {
            if self.left() == 0 {
                self.next_block()?;
            }
            let n = self.left().min((end - self.next) as usize);
            let start = dst.len();
            dst.extend_from_slice(&self.block[0][self.taken * w..(self.taken + n) * w]);
            let first = self.next;
            self.police(&mut dst[start..], first)?;
            self.taken += n;
            self.next += n as u32;
        }
        Ok(())
    }
    fn tail(&self, rows: u32) -> Result<Vec<f32>> {
        last_rows(&mut self.again()?, rows)
    }
    fn max_abs(&mut self) -> Result<f32> {
        // One pass over a second reader: the first NaN/Inf is refused (or counted) before any
        // output is written, and the prescale of extreme heights is known before the first band.
        let mut again = self.again()?;
        let mut max = 0f32;
        let mut rows = Vec::new();
        while again.next < again.height {
            rows.clear();
            let band = again.height.min(again.next + 256) - again.next;
            again.read_rows(band, &mut rows)?;
            max = rows.iter().fold(max, |m, v| m.max(v.abs()));
        }
        self.replaced = again.replaced;
        Ok(max)
    }
    fn replaced(&self) -> usize {
        self.replaced
    }
    fn streamed(&self) -> bool {
        true
    }
}
