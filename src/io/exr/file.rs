//! A scan-line OpenEXR file opened for reading block by block: the header (parsed by exr),
//! the checks that decide whether bumpbake's own block reader takes it, the offset table, and
//! each block's bytes read at its offset, so several threads read one open file at once.

use crate::io::rows::check_size;
use exr::meta::attribute::SampleType;
use exr::meta::MetaData;
use std::fs::File;
use std::io::{BufReader, Read};
use std::os::unix::fs::FileExt;
use std::path::Path;

/// The OpenEXR version field's flags bumpbake's block reader does not take.
const TILED: u32 = 0x200;
const DEEP: u32 = 0x800;
const MULTIPART: u32 = 0x1000;

/// One channel as stored: its name and sample type.
#[derive(Debug, Clone)]
pub(crate) struct Channel {
    pub(crate) name: String,
    pub(crate) sample: SampleType,
}

impl Channel {
    pub(crate) fn bytes(&self) -> usize {
        self.sample.bytes_per_sample()
    }
}

/// A single-part, flat, scan-line OpenEXR without subsampled channels, open for block reads.
#[derive(Debug)]
pub(crate) struct ExrFile {
    file: File,
    len: u64,
    pub(crate) width: usize,
    pub(crate) height: usize,
    /// The data window's first row (chunks name absolute rows).
    first_row: i64,
    pub(crate) channels: Vec<Channel>,
    pub(crate) compression: exr::compression::Compression,
    /// Scan lines a block (the last may have fewer).
    pub(crate) lines: usize,
    offsets: Vec<u64>,
    /// The parsed header, for the codecs bumpbake leaves to exr.
    pub(crate) meta: MetaData,
}

impl ExrFile {
    /// Opens `path`: `Ok(None)` where the layout is one bumpbake's block reader does not take
    /// (tiles, mip maps, several parts, deep data, subsampled channels), which the caller reads
    /// through exr's whole-image reader instead. The size is checked against the streaming limits
    /// and the offset table against the file's length before anything is allocated for them.
    pub(crate) fn open(path: &Path) -> Result<Option<ExrFile>, String> {
        let file = File::open(path).map_err(|e| e.to_string())?;
        let len = file.metadata().map_err(|e| e.to_string())?.len();
        let mut head = [0u8; 8];
        file.read_exact_at(&mut head, 0).map_err(|_| "cannot read OpenEXR: the file ends inside its header".to_string())?;
        let flags = u32::from_le_bytes([head[4], head[5], head[6], head[7]]);
        if flags & (TILED | DEEP | MULTIPART) != 0 {
            return Ok(None);
        }
        let meta = MetaData::read_from_buffered(BufReader::with_capacity(1 << 16, &file), false)
            .map_err(|e| format!("cannot read OpenEXR: {e}"))?;
        let [header] = meta.headers.as_slice() else { return Ok(None) };
        if header.deep
            || !matches!(header.blocks, exr::meta::BlockDescription::ScanLines)
            || header.channels.list.iter().any(|c| c.sampling != exr::math::Vec2(1, 1))
        {
            return Ok(None);
        }
        let (width, height) = (header.layer_size.x(), header.layer_size.y());
        check_size(width as u64, height as u64)?;
        let lines = header.compression.scan_lines_per_block();
        let blocks = height.div_ceil(lines);
        let table_at = header_end(&file, len)?;
        if table_at + blocks as u64 * 8 > len {
            return Err(format!("cannot read OpenEXR: the file ends inside its offset table of {blocks} blocks (truncated)"));
        }
        let mut table = vec![0u8; blocks * 8];
        file.read_exact_at(&mut table, table_at).map_err(|e| e.to_string())?;
        let offsets = table.chunks_exact(8).map(|b| u64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]])).collect();
        let channels =
            header.channels.list.iter().map(|c| Channel { name: c.name.to_string(), sample: c.sample_type }).collect();
        Ok(Some(ExrFile {
            file,
            len,
            width,
            height,
            first_row: header.own_attributes.layer_position.y() as i64,
            channels,
            compression: header.compression,
            lines,
            offsets,
            meta,
        }))
    }

    /// How many blocks the image has.
    pub(crate) fn blocks(&self) -> usize {
        self.offsets.len()
    }

    /// The rows block `b` covers.
    pub(crate) fn rows(&self, b: usize) -> std::ops::Range<usize> {
        b * self.lines..((b + 1) * self.lines).min(self.height)
    }

    /// Bytes of one uncompressed scan line, every channel.
    pub(crate) fn line_bytes(&self) -> usize {
        self.width * self.channels.iter().map(Channel::bytes).sum::<usize>()
    }

    /// Runs of consecutive blocks of at least [`BATCH_ROWS`] rows (a block where blocks are
    /// taller): what one thread reads and decodes at a time, so a file of one-line blocks
    /// (none, RLE, ZIPS) costs one read and one hand-over per 32 lines, not per line.
    pub(crate) fn batches(&self) -> Vec<std::ops::Range<usize>> {
        let per = BATCH_ROWS.div_ceil(self.lines).max(1);
        (0..self.blocks()).step_by(per).map(|b| b..(b + per).min(self.blocks())).collect()
    }

    /// The rows a run of blocks covers.
    pub(crate) fn batch_rows(&self, blocks: &std::ops::Range<usize>) -> std::ops::Range<usize> {
        self.rows(blocks.start).start..self.rows(blocks.end - 1).end
    }

    /// Reads the stored bytes of `blocks` into `buf`: where they lie one after another in the
    /// file (as every writer in increasing line order puts them), with one read. Returns where
    /// each block's bytes are in `buf`.
    pub(crate) fn read_batch(&self, blocks: std::ops::Range<usize>, buf: &mut Vec<u8>) -> Result<Vec<std::ops::Range<usize>>, String> {
        let first = self.offsets[blocks.start];
        let end = match self.offsets.get(blocks.end) {
            Some(&next) => next,
            None => self.len,
        };
        let raw: usize = blocks.clone().map(|b| self.max_stored(b) + 8).sum();
        let increasing = self.offsets[blocks.clone()].windows(2).all(|w| w[0] < w[1]) && first < end;
        if first != 0 && increasing && end <= self.len && end - first <= raw as u64 {
            // The buffer only grows: what it held is overwritten, never zeroed first.
            let n = (end - first) as usize;
            if buf.len() < n {
                buf.resize(n, 0);
            }
            self.file.read_exact_at(&mut buf[..n], first).map_err(|e| e.to_string())?;
            let mut spans = Vec::with_capacity(blocks.len());
            for b in blocks.clone() {
                let at = (self.offsets[b] - first) as usize;
                let bound = self.offsets.get(b + 1).filter(|_| b + 1 < blocks.end).map_or(n, |&o| (o - first) as usize);
                match self.chunk_at(b, buf.get(at..at + 8)) {
                    Ok(size) if at + 8 + size <= bound => spans.push(at + 8..at + 8 + size),
                    // Anything odd: block by block, for the exact message.
                    _ => return self.read_each(blocks, buf),
                }
            }
            return Ok(spans);
        }
        self.read_each(blocks, buf)
    }

    /// [`Self::read_batch`] a block at a time, at each block's own offset.
    fn read_each(&self, blocks: std::ops::Range<usize>, buf: &mut Vec<u8>) -> Result<Vec<std::ops::Range<usize>>, String> {
        buf.clear();
        let mut spans = Vec::with_capacity(blocks.len());
        for b in blocks {
            let at = self.offsets[b];
            let row = self.rows(b).start;
            let cut = || format!("cannot read OpenEXR: the block at row {row} lies past the end of the file (truncated)");
            if at == 0 {
                return Err(format!("cannot read OpenEXR: the block at row {row} was never written (an incomplete file)"));
            }
            if at + 8 > self.len {
                return Err(cut());
            }
            let mut head = [0u8; 8];
            self.file.read_exact_at(&mut head, at).map_err(|e| e.to_string())?;
            let size = self.chunk_at(b, Some(&head)).map_err(|e| format!("cannot read OpenEXR: {e}"))?;
            if at + 8 + size as u64 > self.len {
                return Err(cut());
            }
            let start = buf.len();
            buf.resize(start + size, 0);
            self.file.read_exact_at(&mut buf[start..], at + 8).map_err(|e| e.to_string())?;
            spans.push(start..start + size);
        }
        Ok(spans)
    }

    /// The most bytes block `b` may store: a codec's output is at most the raw bytes (a writer
    /// stores a block raw where it would grow), with room for a codec's own overhead.
    fn max_stored(&self, b: usize) -> usize {
        let raw = self.rows(b).len() * self.line_bytes();
        raw + raw / 2 + 4096
    }

    /// Checks block `b`'s chunk header (its row and byte count) and gives the count.
    fn chunk_at(&self, b: usize, head: Option<&[u8]>) -> Result<usize, String> {
        let row = self.rows(b).start;
        let head = head.ok_or_else(|| format!("the block at row {row} lies past the end of the file (truncated)"))?;
        let y = i32::from_le_bytes([head[0], head[1], head[2], head[3]]) as i64;
        let size = i32::from_le_bytes([head[4], head[5], head[6], head[7]]);
        if y != self.first_row + row as i64 {
            return Err(format!("the block for row {row} names row {}", y - self.first_row));
        }
        if size < 0 || size as usize > self.max_stored(b) {
            return Err(format!("the block at row {row} claims {size} bytes, beyond its {} raw bytes", self.rows(b).len() * self.line_bytes()));
        }
        Ok(size as usize)
    }
}

/// Rows a thread reads and decodes at a time, at least.
const BATCH_ROWS: usize = 32;

/// The byte after a single-part header: its attributes are a name, a type (each
/// NUL-terminated), a length and that many bytes, ended by an empty name.
fn header_end(file: &File, len: u64) -> Result<u64, String> {
    let mut r = BufReader::with_capacity(1 << 16, file);
    let mut at = 8u64;
    std::io::Seek::seek(&mut r, std::io::SeekFrom::Start(8)).map_err(|e| e.to_string())?;
    let cut = || "cannot read OpenEXR: the file ends inside its header".to_string();
    let text = |r: &mut BufReader<&File>, at: &mut u64| -> Result<usize, String> {
        let mut n = 0;
        loop {
            let mut b = [0u8];
            r.read_exact(&mut b).map_err(|_| cut())?;
            *at += 1;
            if b[0] == 0 {
                return Ok(n);
            }
            n += 1;
            if n > 255 {
                return Err("cannot read OpenEXR: an attribute's name is longer than 255 bytes".into());
            }
        }
    };
    loop {
        if text(&mut r, &mut at)? == 0 {
            return Ok(at);
        }
        text(&mut r, &mut at)?;
        let mut size = [0u8; 4];
        r.read_exact(&mut size).map_err(|_| cut())?;
        let size = i32::from_le_bytes(size);
        at += 4;
        if size < 0 || at + size as u64 > len {
            return Err(cut());
        }
        std::io::Seek::seek_relative(&mut r, size as i64).map_err(|e| e.to_string())?;
        at += size as u64;
    }
}
