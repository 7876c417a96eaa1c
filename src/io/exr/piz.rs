//! PIZ decompression (OpenEXR's `ImfPizCompressor`): a bitmap of the 16-bit values the block
//! uses, the Huffman-coded wavelet coefficients of each channel, the inverse wavelet transform,
//! and the lookup from dense indices back to the values.
//!
//! What it gives is the block's 16-bit words channel by channel (each channel's lines one
//! after another, a 32-bit sample as its low then high word), the layout the caller converts
//! to floats without the interleaving pass into scan lines that OpenEXR's own reader makes.

use super::huffman;

/// Bytes of the bitmap of used values.
const BITMAP_BYTES: usize = (1 << 16) >> 3;

/// One channel of a block: samples a line, lines, and 16-bit words a sample.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Plane {
    pub(crate) width: usize,
    pub(crate) lines: usize,
    pub(crate) words: usize,
}

/// Decompresses the PIZ block `data` of `planes` into `out` (resized to their words).
pub(crate) fn decompress(data: &[u8], planes: &[Plane], out: &mut Vec<u16>) -> Result<(), String> {
    let total: usize = planes.iter().map(|p| p.width * p.lines * p.words).sum();
    out.clear();
    out.resize(total, 0);
    let short = || "its PIZ data is cut short".to_string();
    let u16_at = |i: usize| data.get(i..i + 2).map(|b| u16::from_le_bytes([b[0], b[1]]) as usize).ok_or_else(short);
    let (lo, hi) = (u16_at(0)?, u16_at(2)?);
    if hi >= BITMAP_BYTES {
        return Err(format!("its PIZ bitmap ends at byte {hi}, beyond {BITMAP_BYTES}"));
    }
    let mut bitmap = [0u8; BITMAP_BYTES];
    let mut at = 4;
    if lo <= hi {
        let bytes = data.get(at..at + hi - lo + 1).ok_or_else(short)?;
        bitmap[lo..=hi].copy_from_slice(bytes);
        at += hi - lo + 1;
    }
    let (lut, max_value) = reverse_lut(&bitmap);
    let length = data.get(at..at + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize).ok_or_else(short)?;
    at += 4;
    let coded = data.get(at..at.saturating_add(length)).ok_or_else(short)?;
    huffman::decompress(coded, out)?;

    let mut start = 0;
    for p in planes {
        let n = p.width * p.lines * p.words;
        let plane = &mut out[start..start + n];
        for word in 0..p.words {
            inverse_wavelet(plane, word, p.width, p.words, p.lines, p.width * p.words, max_value);
        }
        start += n;
    }
    for v in out.iter_mut() {
        *v = lut[*v as usize];
    }
    Ok(())
}

/// The values the bitmap marks (0 always among them), in order, and the last one's index.
fn reverse_lut(bitmap: &[u8; BITMAP_BYTES]) -> (Box<[u16; 1 << 16]>, u16) {
    let mut lut = Box::new([0u16; 1 << 16]);
    // 0 first (never in the bitmap), then each set bit, a byte at a time.
    let mut k = 1usize;
    for (byte, &b) in bitmap.iter().enumerate().filter(|(_, &b)| b != 0) {
        let mut bits = if byte == 0 { b & !1 } else { b };
        while bits != 0 {
            lut[k] = (byte * 8 + bits.trailing_zeros() as usize) as u16;
            k += 1;
            bits &= bits - 1;
        }
    }
    (lut, (k - 1) as u16)
}

/// OpenEXR's `wav2Decode` in place: `nx` × `ny` samples starting at `first`, `ox` apart in a
/// line and `oy` between lines. Values below 2^14 use the plain Haar pair, others the modulo
/// one, as the encoder chose by the block's largest value.
fn inverse_wavelet(buf: &mut [u16], first: usize, nx: usize, ox: usize, ny: usize, oy: usize, max_value: u16) {
    if max_value < 1 << 14 {
        inverse_levels::<true>(buf, first, nx, ox, ny, oy);
    } else {
        inverse_levels::<false>(buf, first, nx, ox, ny, oy);
    }
}

fn inverse_levels<const W14: bool>(buf: &mut [u16], first: usize, nx: usize, ox: usize, ny: usize, oy: usize) {
    let n = nx.min(ny);
    let mut p = 1usize;
    while p <= n {
        p <<= 1;
    }
    p >>= 1;
    let mut p2 = p;
    p >>= 1;
    while p >= 1 {
        let (ox1, oy1, ox2, oy2) = (ox * p, oy * p, ox * p2, oy * p2);
        let mut py = first;
        let ey = first + oy * (ny - p2);
        while py <= ey {
            let mut px = py;
            let ex = py + ox * (nx - p2);
            while px <= ex {
                let (p01, p10) = (px + ox1, px + oy1);
                let p11 = p10 + ox1;
                let (a, b, c, d) = (buf[px], buf[p10], buf[p01], buf[p11]);
                let (i00, i10) = pair::<W14>(a, b);
                let (i01, i11) = pair::<W14>(c, d);
                let (v00, v01) = pair::<W14>(i00, i01);
                let (v10, v11) = pair::<W14>(i10, i11);
                buf[px] = v00;
                buf[p01] = v01;
                buf[p10] = v10;
                buf[p11] = v11;
                px += ox2;
            }
            if nx & p != 0 {
                let p10 = px + oy1;
                let (a, b) = pair::<W14>(buf[px], buf[p10]);
                buf[px] = a;
                buf[p10] = b;
            }
            py += oy2;
        }
        if ny & p != 0 {
            let mut px = py;
            let ex = py + ox * (nx - p2);
            while px <= ex {
                let p01 = px + ox1;
                let (a, b) = pair::<W14>(buf[px], buf[p01]);
                buf[px] = a;
                buf[p01] = b;
                px += ox2;
            }
        }
        p2 = p;
        p >>= 1;
    }
}

/// One inverse pair: the low (mean) and high (difference) coefficients back to two values.
#[inline(always)]
fn pair<const W14: bool>(l: u16, h: u16) -> (u16, u16) {
    if W14 {
        let (l, h) = (l as i16 as i32, h as i16 as i32);
        let a = l + (h & 1) + (h >> 1);
        (a as i16 as u16, (a - h) as i16 as u16)
    } else {
        const A_OFFSET: i32 = 1 << 15;
        const MASK: i32 = (1 << 16) - 1;
        let (m, d) = (l as i32, h as i32);
        let b = (m - (d >> 1)) & MASK;
        let a = (d + b - A_OFFSET) & MASK;
        (a as u16, b as u16)
    }
}
