//! Scan-line OpenEXR heights block by block, through exr's block API, with the finiteness policy
//! applied per row.

use super::pixels::{exr_channel_index, DecodeOptions};
use super::rows::{check_size, last_rows, HeightRows};
use crate::error::{Error, Result};
use crate::vocab::{NonFinite, SampleDepth};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

/// A single-part, flat, scan-line, single-level OpenEXR in increasing line order, read block by
/// block (decompressed on exr's thread pool) and cut into rows.
pub(crate) struct ExrRows {
    path: PathBuf,
    options: DecodeOptions,
    replace: Option<f32>,
    blocks: Box<dyn Iterator<Item = exr::error::Result<exr::block::UncompressedBlock>> + Send>,
    channels: exr::meta::attribute::ChannelList,
    channel: usize,
    width: u32,
    height: u32,
    /// Blocks that arrived before their turn, by first row.
    early: BTreeMap<usize, exr::block::UncompressedBlock>,
    /// Decoded rows not yet handed out.
    ready: Vec<f32>,
    /// The next row to hand out.
    next: u32,
    /// Rows decoded so far (handed out or ready).
    decoded: u32,
    /// NaN/Inf heights replaced so far.
    replaced: usize,
}

impl ExrRows {
    /// `None` where the file's layout cannot be streamed (several parts, tiles, mip maps,
    /// subsampling, another line order): it is then decoded whole.
    pub(crate) fn open(path: &Path, options: &DecodeOptions, replace: Option<f32>) -> std::result::Result<Option<Self>, String> {
        use exr::block::reader::ChunksReader;
        use exr::meta::attribute::LineOrder;
        use exr::meta::BlockDescription;
        if options.srgb {
            return Err("--srgb applies to 8- and 16-bit images; OpenEXR samples are linear already".into());
        }
        let file = File::open(path).map_err(|e| e.to_string())?;
        let reader = exr::block::read(BufReader::with_capacity(1 << 20, file), false).map_err(|e| format!("cannot read OpenEXR: {e}"))?;
        let headers = reader.headers();
        let streamable = headers.len() == 1 && {
            let h = &headers[0];
            !h.deep
                && matches!(h.blocks, BlockDescription::ScanLines)
                && h.line_order == LineOrder::Increasing
                && h.channels.list.iter().all(|c| c.sampling == exr::math::Vec2(1, 1))
        };
        if !streamable {
            return Ok(None);
        }
        let header = &headers[0];
        let (w, h) = (header.layer_size.x(), header.layer_size.y());
        check_size(w as u64, h as u64)?;
        let names: Vec<String> = header.channels.list.iter().map(|c| c.name.to_string()).collect();
        let channel = exr_channel_index(&names, options.channel)?;
        let channels = header.channels.clone();
        let chunks = reader.all_chunks(false).map_err(|e| format!("cannot read OpenEXR: {e}"))?;
        let blocks: Box<dyn Iterator<Item = _> + Send> = match chunks.parallel_decompressor(false) {
            Ok(parallel) => Box::new(std::iter::from_fn({
                let mut p = parallel;
                move || p.decompress_next_block()
            })),
            Err(chunks) => Box::new(std::iter::from_fn({
                let mut s = chunks.sequential_decompressor(false);
                move || s.decompress_next_block()
            })),
        };
        Ok(Some(Self {
            path: path.to_path_buf(),
            options: *options,
            replace,
            blocks,
            channels,
            channel,
            width: w as u32,
            height: h as u32,
            early: BTreeMap::new(),
            ready: Vec::new(),
            next: 0,
            decoded: 0,
            replaced: 0,
        }))
    }

    fn err(&self, message: String) -> Error {
        Error::Decode { path: self.path.clone(), message }
    }

    /// Decodes the next block in row order into `ready`.
    fn decode_next(&mut self) -> Result<()> {
        let want = self.decoded as usize;
        let block = loop {
            if let Some(b) = self.early.remove(&want) {
                break b;
            }
            match self.blocks.next() {
                Some(Ok(b)) if b.index.pixel_position.y() == want => break b,
                Some(Ok(b)) => {
                    self.early.insert(b.index.pixel_position.y(), b);
                }
                Some(Err(e)) => return Err(self.err(format!("cannot read OpenEXR: {e}"))),
                None => return Err(self.err("cannot read OpenEXR: the file ends early (blocks missing)".into())),
            }
        };
        let w = self.width as usize;
        let invert = self.options.invert;
        for line in block.lines(&self.channels).filter(|l| l.location.channel == self.channel) {
            let start = self.ready.len();
            let bytes = line.value;
            match self.channels.list[self.channel].sample_type {
                exr::meta::attribute::SampleType::F16 => {
                    self.ready.extend(bytes.chunks_exact(2).map(|b| half::f16::from_ne_bytes([b[0], b[1]]).to_f32()))
                }
                exr::meta::attribute::SampleType::F32 => {
                    self.ready.extend(bytes.chunks_exact(4).map(|b| f32::from_ne_bytes([b[0], b[1], b[2], b[3]])))
                }
                exr::meta::attribute::SampleType::U32 => {
                    self.ready.extend(bytes.chunks_exact(4).map(|b| u32::from_ne_bytes([b[0], b[1], b[2], b[3]]) as f32))
                }
            }
            if self.ready.len() - start != w {
                return Err(self.err("cannot read OpenEXR: a line has the wrong number of samples".into()));
            }
            let row = self.decoded;
            for (column, v) in self.ready[start..].iter_mut().enumerate() {
                if invert {
                    *v = -*v;
                }
                if !v.is_finite() {
                    match self.replace {
                        Some(r) => {
                            *v = r;
                            self.replaced += 1;
                        }
                        None => {
                            let bad = NonFinite { row, column: column as u32, value: *v };
                            return Err(self.err(bad.to_string()));
                        }
                    }
                }
            }
            self.decoded += 1;
        }
        Ok(())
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
        while self.decoded < end {
            self.decode_next()?;
        }
        let n = (end - self.next) as usize * self.width as usize;
        dst.extend_from_slice(&self.ready[..n]);
        self.ready.drain(..n);
        self.next = end;
        Ok(())
    }
    fn tail(&self, rows: u32) -> Result<Vec<f32>> {
        let mut again = ExrRows::open(&self.path, &self.options, self.replace)
            .map_err(|m| self.err(m))?
            .ok_or_else(|| self.err("changed while reading".into()))?;
        last_rows(&mut again, rows)
    }
    fn max_abs(&mut self) -> Result<f32> {
        // One pass over a second reader: the first NaN/Inf is refused (or counted) before any
        // output is written, and the prescale of extreme heights is known before the first band.
        let mut again = ExrRows::open(&self.path, &self.options, self.replace)
            .map_err(|m| self.err(m))?
            .ok_or_else(|| self.err("changed while reading".into()))?;
        let mut max = 0f32;
        let mut row = Vec::new();
        for _ in 0..self.height {
            row.clear();
            again.read_rows(1, &mut row)?;
            max = row.iter().fold(max, |m, v| m.max(v.abs()));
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
