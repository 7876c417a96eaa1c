//! [`TextureWriter`]: a DDS or KTX2 file written from level pieces as the device makes them.
//! Every level's size is known before the first byte, so each piece goes straight to its
//! offset and nothing larger than a band is held; only a zstd-supercompressed KTX2, whose
//! level sizes are known at the end, keeps its compressed levels in memory until then.

use crate::error::{Error, Result};
use crate::io::texture::{
    dds::dds_header,
    ktx2::{ktx2_alignment, ktx2_head},
};
use crate::io::texture::{level_size, Container, TextureFormat};
use crate::io::AtomicFile;
use std::io::{Seek, SeekFrom, Write};

/// What a texture file holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextureLayout {
    /// DDS or KTX2.
    pub container: Container,
    /// The texel format.
    pub format: TextureFormat,
    /// Level 0's size.
    pub width: u32,
    /// Level 0's size.
    pub height: u32,
    /// Levels, level 0 included.
    pub levels: u32,
    /// DDS: the legacy header.
    pub legacy: bool,
    /// KTX2: zstd supercompression at this level.
    pub zstd: Option<i32>,
}

impl TextureLayout {
    /// Bytes of level `k`.
    pub fn level_bytes(&self, k: u32) -> u64 {
        let (w, h) = level_size(self.width, self.height, k);
        self.format.level_bytes(w, h)
    }
}

/// Writes one texture file from its level pieces.
pub struct TextureWriter<'f> {
    file: &'f mut AtomicFile,
    layout: TextureLayout,
    /// Where each level starts in the file (uncompressed files).
    offsets: Vec<u64>,
    /// Bytes of each level written so far.
    written: Vec<u64>,
    /// Each level's zstd stream (supercompressed KTX2).
    zstd: Vec<zstd::stream::Encoder<'static, Vec<u8>>>,
}

impl<'f> TextureWriter<'f> {
    /// Starts `file` as `layout` says: an uncompressed file gets its header now.
    pub fn new(file: &'f mut AtomicFile, layout: TextureLayout) -> Result<Self> {
        let levels = layout.levels;
        let mut this = TextureWriter { file, layout, offsets: Vec::new(), written: vec![0; levels as usize], zstd: Vec::new() };
        if let Some(level) = layout.zstd {
            for _ in 0..levels {
                this.zstd.push(zstd::stream::Encoder::new(Vec::new(), level).map_err(|e| Error::Codec(format!("zstd: {e}")))?);
            }
            return Ok(this);
        }
        let sizes: Vec<u64> = (0..levels).map(|k| layout.level_bytes(k)).collect();
        let head = match layout.container {
            Container::Dds => {
                let head = dds_header(layout.format, layout.width, layout.height, levels, layout.legacy)?;
                let mut at = head.len() as u64;
                for size in &sizes {
                    this.offsets.push(at);
                    at += size;
                }
                head
            }
            Container::Ktx2 => {
                // The head's length is known from a draft with any offsets; levels follow it,
                // smallest first, each aligned.
                let draft = ktx2_head(layout.format, layout.width, layout.height, &vec![(0, 0, 0); levels as usize], false)?;
                let align = ktx2_alignment(layout.format, false);
                let mut at = draft.len() as u64;
                this.offsets = vec![0; levels as usize];
                for k in (0..levels as usize).rev() {
                    at = at.next_multiple_of(align);
                    this.offsets[k] = at;
                    at += sizes[k];
                }
                let index: Vec<(u64, u64, u64)> = (0..levels as usize).map(|k| (this.offsets[k], sizes[k], sizes[k])).collect();
                ktx2_head(layout.format, layout.width, layout.height, &index, false)?
            }
        };
        let target = this.file.target().to_path_buf();
        this.file.write_all(&head).map_err(|e| Error::io(target, e))?;
        Ok(this)
    }

    /// Writes `bytes` of level `k` at byte `offset` of that level. A supercompressed file takes
    /// each level's pieces in order.
    pub fn write(&mut self, k: u32, offset: u64, bytes: &[u8]) -> Result<()> {
        let k = k as usize;
        let size = self.layout.level_bytes(k as u32);
        if k >= self.written.len() || offset + bytes.len() as u64 > size {
            return Err(Error::Internal(format!("a piece of level {k} past its {size} bytes")));
        }
        if let Some(z) = self.zstd.get_mut(k) {
            if offset != self.written[k] {
                return Err(Error::Internal(format!("level {k}'s pieces out of order")));
            }
            z.write_all(bytes).map_err(|e| Error::Codec(format!("zstd: {e}")))?;
        } else {
            let at = self.offsets[k] + offset;
            let file = &mut *self.file;
            let written = file.seek(SeekFrom::Start(at)).and_then(|_| file.write_all(bytes));
            written.map_err(|e| Error::io(file.target(), e))?;
        }
        self.written[k] += bytes.len() as u64;
        Ok(())
    }

    /// Checks that every level was written whole, and writes a supercompressed file.
    pub fn finish(self) -> Result<()> {
        let layout = self.layout;
        for (k, &w) in self.written.iter().enumerate() {
            let size = layout.level_bytes(k as u32);
            if w != size {
                return Err(Error::Internal(format!("level {k} got {w} of its {size} bytes")));
            }
        }
        if self.zstd.is_empty() {
            return Ok(());
        }
        let mut levels = Vec::new();
        for z in self.zstd {
            levels.push(z.finish().map_err(|e| Error::Codec(format!("zstd: {e}")))?);
        }
        let draft = ktx2_head(layout.format, layout.width, layout.height, &vec![(0, 0, 0); levels.len()], true)?;
        let mut at = draft.len() as u64;
        let mut index = vec![(0, 0, 0); levels.len()];
        for k in (0..levels.len()).rev() {
            index[k] = (at, levels[k].len() as u64, layout.level_bytes(k as u32));
            at += levels[k].len() as u64;
        }
        let head = ktx2_head(layout.format, layout.width, layout.height, &index, true)?;
        let file = self.file;
        let written = file.write_all(&head).and_then(|()| levels.iter().rev().try_for_each(|level| file.write_all(level)));
        written.map_err(|e| Error::io(file.target(), e))
    }
}
