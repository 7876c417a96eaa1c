//! A high mesh's texture as the device samples it ([`TexturePyramid`]): RGBA, 8 bits a channel, its
//! whole mip chain after it, each level the box average in linear light of the one above (an
//! sRGB texture is decoded, averaged and encoded again, as a GPU's mip generation for an sRGB
//! format does). Levels below the first are made from one f32 copy of level 1, so rounding to
//! 8 bits happens once a level, not once a level for every level above it.

use super::carried::{srgb_to_linear, SrgbEncoder};

/// A texture and its mips, as the transfer shader reads them.
#[derive(Debug, Clone, PartialEq)]
pub struct TexturePyramid {
    /// Level 0's size.
    pub width: u32,
    /// Level 0's size.
    pub height: u32,
    /// Levels, down to 1×1.
    pub levels: u32,
    /// Whether the codes are sRGB.
    pub srgb: bool,
    /// Every level's texels, RGBA8 packed little-endian (R in the low byte), level 0 first.
    pub texels: Vec<u32>,
}

/// The size of level `k` of a `w`×`h` texture.
pub fn level_size(w: u32, h: u32, k: u32) -> (u32, u32) {
    ((w >> k).max(1), (h >> k).max(1))
}

/// The mip chain of RGBA8 `bytes` (`w`×`h`).
pub fn pyramid(w: u32, h: u32, bytes: Vec<u8>, srgb: bool) -> TexturePyramid {
    let levels = 32 - w.max(h).leading_zeros();
    let total: usize = (0..levels).map(|k| level_size(w, h, k)).map(|(a, b)| a as usize * b as usize).sum();
    let mut texels = Vec::with_capacity(total);
    texels.extend(bytes.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])));
    // Codes to linear light (alpha is linear in every texture).
    let decode: [[f32; 256]; 2] = [
        std::array::from_fn(|c| if srgb { srgb_to_linear(c as f32 / 255.0) } else { c as f32 / 255.0 }),
        std::array::from_fn(|c| c as f32 / 255.0),
    ];
    let encode = SrgbEncoder::new();
    let mut above: Vec<[f32; 4]> = Vec::new();
    for k in 1..levels {
        let (pw, ph) = level_size(w, h, k - 1);
        let (lw, lh) = level_size(w, h, k);
        let mut level = Vec::with_capacity(lw as usize * lh as usize);
        for r in 0..lh {
            for c in 0..lw {
                let mut sum = [0f32; 4];
                // The 2×2 (or 2×1, 1×2 at a side of 1) block above.
                let (rows, cols) = ((2 * r)..(2 * r + 2).min(ph), (2 * c)..(2 * c + 2).min(pw));
                let n = (rows.len() * cols.len()) as f32;
                for rr in rows {
                    for cc in cols.clone() {
                        let i = (rr * pw + cc) as usize;
                        let v = if k == 1 {
                            let b = texels[i].to_le_bytes();
                            [decode[0][b[0] as usize], decode[0][b[1] as usize], decode[0][b[2] as usize], decode[1][b[3] as usize]]
                        } else {
                            above[i]
                        };
                        for (s, x) in sum.iter_mut().zip(v) {
                            *s += x;
                        }
                    }
                }
                level.push(sum.map(|s| s / n));
            }
        }
        texels.extend(level.iter().map(|v| {
            let code = |x: f32, colour: bool| if colour && srgb { encode.code(x) } else { (x.clamp(0.0, 1.0) * 255.0).round() as u8 };
            u32::from_le_bytes([code(v[0], true), code(v[1], true), code(v[2], true), code(v[3], false)])
        }));
        above = level;
    }
    TexturePyramid { width: w, height: h, levels, srgb, texels }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mips_average_in_linear_light() {
        // Black and white columns: level 1 is linear 0.5, sRGB code 188.
        let bytes: Vec<u8> = (0..4 * 4).flat_map(|i| if i % 2 == 0 { [0, 0, 0, 255] } else { [255, 255, 255, 255] }).collect();
        let p = pyramid(4, 4, bytes.clone(), true);
        assert_eq!(p.levels, 3);
        assert_eq!(p.texels.len(), 16 + 4 + 1);
        assert_eq!(p.texels[16].to_le_bytes(), [188, 188, 188, 255]);
        assert_eq!(p.texels[20].to_le_bytes(), [188, 188, 188, 255]);
        let p = pyramid(4, 4, bytes, false);
        assert_eq!(p.texels[16].to_le_bytes(), [128, 128, 128, 255]);
        // A 1-texel-tall strip averages pairs.
        let p = pyramid(2, 1, vec![0, 0, 0, 0, 255, 255, 255, 255], false);
        assert_eq!(p.texels[2].to_le_bytes(), [128, 128, 128, 128]);
    }
}
