//! Height maps read top to bottom, a band of rows at a time, so a map larger than memory can be
//! baked: PNG row by row (the png crate, with the same expansion `image` applies), scan-line
//! OpenEXR block by block (exr's block API). Everything else (JPEG, TIFF, interlaced PNG, tiled
//! or multi-level EXR) is decoded whole and then served as rows, within [`MAX_TEXELS`].

use super::pixels::{exr_channel_index, DecodeOptions, PixelRule};
use crate::error::{Error, Result};
use crate::field::{HeightField, NonFinite, SampleDepth};
use crate::field::{MAX_STREAMED_TEXELS, MAX_TEXELS};
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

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

/// Opens `path` for reading by rows: streamed where the format allows, else decoded whole.
/// `replace` is the finiteness policy of [`super::load_finite_height`]: NaN and ±Inf heights
/// become that value (counted by [`Replacing::replaced`]) or are refused naming the first.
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
    let (field, replaced) = super::load_finite_height(path, options, replace)?;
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

/// The last `rows` rows of a freshly opened source, reading past the others a row at a time.
fn last_rows(source: &mut dyn HeightRows, rows: u32) -> Result<Vec<f32>> {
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

fn check_size(w: u64, h: u64) -> std::result::Result<(), String> {
    if w > 1 << 20 || h > 1 << 20 || w * h > MAX_STREAMED_TEXELS {
        return Err(format!(
            "the header claims {w}x{h} texels, beyond bumpbake's limits (2^20 a side, {MAX_STREAMED_TEXELS} texels streamed)"
        ));
    }
    Ok(())
}

/// A PNG decoded row by row.
pub(crate) struct PngRows {
    path: PathBuf,
    options: DecodeOptions,
    reader: png::Reader<BufReader<File>>,
    width: u32,
    height: u32,
    depth: SampleDepth,
    rule: PixelRule,
    next: u32,
}

impl PngRows {
    /// `None` where the PNG is interlaced: Adam7 passes do not arrive as rows.
    pub(crate) fn open(path: &Path, options: &DecodeOptions) -> std::result::Result<Option<Self>, String> {
        let reader = Self::reader(path)?;
        let info = reader.info();
        if info.interlaced {
            return Ok(None);
        }
        let (width, height) = (info.width, info.height);
        check_size(width as u64, height as u64)?;
        let (color, bits) = reader.output_color_type();
        let channels = color.samples();
        let depth = match bits {
            png::BitDepth::Sixteen => SampleDepth::U16,
            _ => SampleDepth::U8,
        };
        let rule = PixelRule::new(channels, depth, options)?;
        Ok(Some(Self { path: path.to_path_buf(), options: *options, reader, width, height, depth, rule, next: 0 }))
    }

    fn reader(path: &Path) -> std::result::Result<png::Reader<BufReader<File>>, String> {
        let file = File::open(path).map_err(|e| e.to_string())?;
        let mut decoder = png::Decoder::new_with_limits(BufReader::with_capacity(1 << 20, file), png::Limits { bytes: 1 << 30 });
        // What `image` sets: palette and low bit depths expand to 8 bits, tRNS to alpha.
        decoder.set_transformations(png::Transformations::EXPAND);
        decoder.read_info().map_err(describe_png)
    }
}

fn describe_png(e: png::DecodingError) -> String {
    match e {
        png::DecodingError::IoError(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
            "cannot decode Png: the file ends early (truncated)".into()
        }
        other => format!("cannot decode Png: {other}"),
    }
}

impl HeightRows for PngRows {
    fn width(&self) -> u32 {
        self.width
    }
    fn height(&self) -> u32 {
        self.height
    }
    fn depth(&self) -> SampleDepth {
        self.depth
    }
    fn read_rows(&mut self, rows: u32, dst: &mut Vec<f32>) -> Result<()> {
        let end = (self.next + rows).min(self.height);
        let n = self.rule.channels();
        let mut pixel = [0f32; 4];
        while self.next < end {
            let row = self
                .reader
                .next_row()
                .map_err(|e| Error::Decode { path: self.path.clone(), message: describe_png(e) })?
                .ok_or_else(|| Error::Decode { path: self.path.clone(), message: "cannot decode Png: rows missing".into() })?;
            let data = row.data();
            match self.depth {
                SampleDepth::U16 => {
                    for px in data.chunks_exact(2 * n) {
                        for (p, s) in pixel.iter_mut().zip(px.chunks_exact(2)) {
                            *p = u16::from_be_bytes([s[0], s[1]]) as f32 / 65535.0;
                        }
                        dst.push(self.rule.height(&pixel[..n]));
                    }
                }
                _ => {
                    for px in data.chunks_exact(n) {
                        for (p, &s) in pixel.iter_mut().zip(px) {
                            *p = s as f32 / 255.0;
                        }
                        dst.push(self.rule.height(&pixel[..n]));
                    }
                }
            }
            self.next += 1;
            if self.next == self.height {
                // The rest of the image data must be whole too (a cut or a bad CRC after the
                // last row's bytes is still a broken file).
                self.reader.finish().map_err(|e| Error::Decode { path: self.path.clone(), message: describe_png(e) })?;
            }
        }
        Ok(())
    }
    fn tail(&self, rows: u32) -> Result<Vec<f32>> {
        let err = |message: String| Error::Decode { path: self.path.clone(), message };
        let mut again = PngRows::open(&self.path, &self.options).map_err(err)?.ok_or_else(|| err("changed while reading".into()))?;
        last_rows(&mut again, rows)
    }
    fn max_abs(&mut self) -> Result<f32> {
        Ok(1.0)
    }
    fn streamed(&self) -> bool {
        true
    }
}

/// A single-part, flat, scan-line, single-level OpenEXR in increasing line order, read block by
/// block (decompressed on exr's thread pool) and cut into rows.
struct ExrRows {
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
    fn open(path: &Path, options: &DecodeOptions, replace: Option<f32>) -> std::result::Result<Option<Self>, String> {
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
