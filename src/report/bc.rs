//! Block-compressed textures read back for measurement: BC5 and BC4 decoded by the `bcdec_rs`
//! crate (not bumpbake's encoder's own arithmetic), z rebuilt as a renderer does, and the plain
//! min/max BC4 encoder per channel that the device encoder is measured against.

/// A block-compressed DDS as the `ddsfile` crate reads it, split into its levels.
pub struct DdsLevels {
    /// Level 0's size.
    pub width: u32,
    /// Level 0's size.
    pub height: u32,
    /// Whether its blocks are signed (BC5_SNORM).
    pub snorm: bool,
    /// Each level's blocks, level 0 first.
    pub levels: Vec<Vec<u8>>,
}

/// Reads a BC4 or BC5 DDS (DX10 or FourCC header) and splits its data into levels by the sizes
/// its header gives.
pub fn read_dds(path: &std::path::Path) -> crate::error::Result<DdsLevels> {
    use ddsfile::{DxgiFormat, FourCC};
    let bad = |message: String| crate::error::Error::Decode { path: path.to_path_buf(), message };
    let file = std::fs::File::open(path).map_err(|e| crate::error::Error::io(path, e))?;
    let dds = ddsfile::Dds::read(file).map_err(|e| bad(e.to_string()))?;
    let fourcc = dds.header.spf.fourcc.as_ref().map(|f| f.0);
    let bc4 = dds.get_dxgi_format() == Some(DxgiFormat::BC4_UNorm) || fourcc == Some(FourCC::ATI1);
    let block = if bc4 { 8 } else { 16 };
    let (width, height) = (dds.get_width(), dds.get_height());
    let data = dds.get_data(0).map_err(|e| bad(e.to_string()))?;
    let mut at = 0;
    let mut levels = Vec::new();
    for k in 0..dds.get_num_mipmap_levels() {
        let (w, h) = crate::io::texture::level_size(width, height, k);
        let n = (w.div_ceil(4) * h.div_ceil(4) * block) as usize;
        let level = data.get(at..at + n).ok_or_else(|| bad(format!("level {k} runs past the file")))?;
        levels.push(level.to_vec());
        at += n;
    }
    let snorm = dds.get_dxgi_format() == Some(DxgiFormat::BC5_SNorm) || fourcc == Some(FourCC::BC5_SNORM);
    Ok(DdsLevels { width, height, snorm, levels })
}

/// Level `width` × `height` of BC5 blocks decoded to unit normals, z = √(1 − x² − y²).
pub fn decode_bc5(bytes: &[u8], width: u32, height: u32, snorm: bool) -> Vec<[f64; 3]> {
    let (w, h) = (width as usize, height as usize);
    let bw = w.div_ceil(4);
    let mut out = vec![[0.0; 3]; w * h];
    let mut block = [0f32; 32];
    for (b, chunk) in bytes.chunks_exact(16).enumerate() {
        let (bx, by) = (b % bw, b / bw);
        bcdec_rs::bc5_float(chunk, &mut block, 8, snorm);
        for t in 0..16 {
            let (x, y) = (4 * bx + t % 4, 4 * by + t / 4);
            if x < w && y < h {
                let unit = |v: f32| if snorm { v as f64 } else { v as f64 * 2.0 - 1.0 };
                out[y * w + x] = rebuilt(unit(block[2 * t]), unit(block[2 * t + 1]));
            }
        }
    }
    out
}

/// Level `width` × `height` of BC4 blocks decoded to values in [0, 1].
#[cfg_attr(not(feature = "internals"), allow(dead_code))] // the tests' reader
pub fn decode_bc4(bytes: &[u8], width: u32, height: u32) -> Vec<f64> {
    let (w, h) = (width as usize, height as usize);
    let bw = w.div_ceil(4);
    let mut out = vec![0.0; w * h];
    let mut block = [0f32; 16];
    for (b, chunk) in bytes.chunks_exact(8).enumerate() {
        let (bx, by) = (b % bw, b / bw);
        bcdec_rs::bc4_float(chunk, &mut block, 4, false);
        for (t, v) in block.iter().enumerate() {
            let (x, y) = (4 * bx + t % 4, 4 * by + t / 4);
            if x < w && y < h {
                out[y * w + x] = *v as f64;
            }
        }
    }
    out
}

/// The normal a renderer rebuilds from x and y.
pub fn rebuilt(x: f64, y: f64) -> [f64; 3] {
    let zz = 1.0 - x * x - y * y;
    if zz > 0.0 {
        [x, y, zz.sqrt()]
    } else {
        let l = (x * x + y * y).sqrt().max(1e-300);
        [x / l, y / l, 0.0]
    }
}

/// One BC4 unorm block of the codes `v` (0…255) by the plain encoder: endpoints are the rounded
/// minimum and maximum (8-value mode), each texel the nearest of the 8 values.
fn plain_bc4_block(v: &[f64; 16]) -> [u8; 8] {
    let hi = v.iter().cloned().fold(f64::MIN, f64::max).round().clamp(0.0, 255.0) as u8;
    let lo = v.iter().cloned().fold(f64::MAX, f64::min).round().clamp(0.0, 255.0) as u8;
    let (e0, e1) = if hi > lo { (hi, lo) } else { (lo, lo) };
    let palette: Vec<f64> = (0..8)
        .map(|i| match i {
            0 => e0 as f64,
            1 => e1 as f64,
            i if e0 > e1 => ((8 - i) as f64 * e0 as f64 + (i - 1) as f64 * e1 as f64) / 7.0,
            i if i <= 5 => ((6 - i) as f64 * e0 as f64 + (i - 1) as f64 * e1 as f64) / 5.0,
            6 => 0.0,
            _ => 255.0,
        })
        .collect();
    let mut bits = 0u64;
    for (t, &x) in v.iter().enumerate() {
        let best = (0..8).min_by(|&a, &b| (palette[a] - x).abs().total_cmp(&(palette[b] - x).abs())).unwrap_or(0);
        bits |= (best as u64) << (3 * t);
    }
    let mut out = [0u8; 8];
    out[0] = e0;
    out[1] = e1;
    out[2..].copy_from_slice(&bits.to_le_bytes()[..6]);
    out
}

/// The 16 values of the block at (bx, by) of a `w` × `h` level, edges repeated.
fn block_of(bx: usize, by: usize, w: usize, h: usize, f: impl Fn(usize) -> f64) -> [f64; 16] {
    std::array::from_fn(|t| f((4 * by + t / 4).min(h - 1) * w + (4 * bx + t % 4).min(w - 1)))
}

/// BC4 unorm blocks of `values` (0…1) by the plain encoder.
#[cfg_attr(not(feature = "internals"), allow(dead_code))] // the tests' reader
pub fn plain_bc4(values: &[f32], width: u32, height: u32) -> Vec<u8> {
    let (w, h) = (width as usize, height as usize);
    let mut out = Vec::new();
    for by in 0..h.div_ceil(4) {
        for bx in 0..w.div_ceil(4) {
            out.extend(plain_bc4_block(&block_of(bx, by, w, h, |i| values[i] as f64 * 255.0)));
        }
    }
    out
}

/// BC5 unorm blocks of `normals` by the plain encoder: a plain BC4 block per channel.
pub fn plain_bc5(normals: &[[f32; 3]], width: u32, height: u32) -> Vec<u8> {
    let (w, h) = (width as usize, height as usize);
    let mut out = Vec::new();
    for by in 0..h.div_ceil(4) {
        for bx in 0..w.div_ceil(4) {
            for c in [0, 1] {
                out.extend(plain_bc4_block(&block_of(bx, by, w, h, |i| (normals[i][c] as f64 + 1.0) * 127.5)));
            }
        }
    }
    out
}
