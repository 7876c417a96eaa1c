//! PNG heights row by row, through the png crate with the same expansion `image` applies.

use crate::io::pixels::{DecodeOptions, PixelRule};
use crate::io::rows::{check_size, last_rows, HeightRows};
use crate::error::{Error, Result};
use crate::vocab::SampleDepth;
use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

/// A PNG decoded row by row.
pub(crate) struct PngRows {
    path: PathBuf,
    options: DecodeOptions,
    reader: png::Reader<BufReader<File>>,
    width: u32,
    height: u32,
    depth: SampleDepth,
    rule: PixelRule,
    /// Where the rule reads one sample a pixel: that sample's index and every code's height.
    table: Option<(usize, Vec<f32>)>,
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
        // A lookup per texel instead of the rule's arithmetic (0.15 s of an 8192² map's 0.58 s
        // decode); the 65536 entries of a 16-bit table cost what a 256² map's texels would.
        let table = rule.table(if depth == SampleDepth::U16 { 16 } else { 8 });
        Ok(Some(Self { path: path.to_path_buf(), options: *options, reader, width, height, depth, rule, table, next: 0 }))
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
            match (self.depth, &self.table) {
                (SampleDepth::U16, Some((i, table))) => {
                    dst.extend(data.chunks_exact(2 * n).map(|px| table[u16::from_be_bytes([px[2 * i], px[2 * i + 1]]) as usize]))
                }
                (_, Some((i, table))) => dst.extend(data.chunks_exact(n).map(|px| table[px[*i] as usize])),
                (SampleDepth::U16, None) => {
                    for px in data.chunks_exact(2 * n) {
                        for (p, s) in pixel.iter_mut().zip(px.chunks_exact(2)) {
                            *p = SampleDepth::of_u16(u16::from_be_bytes([s[0], s[1]]));
                        }
                        dst.push(self.rule.height(&pixel[..n]));
                    }
                }
                (_, None) => {
                    for px in data.chunks_exact(n) {
                        for (p, &s) in pixel.iter_mut().zip(px) {
                            *p = SampleDepth::of_u8(s);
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
