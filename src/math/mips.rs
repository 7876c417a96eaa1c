//! The mip chain's definitions in f64, the oracle `glsl/mip.comp` and `glsl/encode.comp` are
//! tested against.
//!
//! - Level k is max(1, ⌊W/2^k⌋) × max(1, ⌊H/2^k⌋). Along an axis, texel i of level k covers the
//!   level-0 texels [i·2^k, (i+1)·2^k), and the last texel also the remainder up to the edge:
//!   every level-0 texel counts once at every level, and no footprint reaches past the map, so
//!   the edge rule (`--wrap`) changes nothing here (it shapes level 0 through the kernels).
//! - `average`: a level's normal is the normalized mean of the level-0 unit normals over the
//!   footprint. `slope`: the normal of the mean slope (n.x/n.z, n.y/n.z), which is the normal of
//!   the box-filtered height field in tangent space.
//! - Roughness: r = |mean n|, κ = (3r − r³)/(1 − r²), α = √(α₀² + 2/κ), perceptual √α in
//!   [0, 1], α₀ the square of the base (or the roughness map's mean over the footprint); level
//!   0 keeps its own roughness exactly.

use crate::vocab::MipNormals;

/// The level-0 texels texel `i` of level `k` covers, along an axis of `len` texels.
pub fn footprint(i: u32, k: u32, len: u32) -> std::ops::Range<u32> {
    let size = (len >> k).max(1);
    let start = i << k;
    let end = if i + 1 < size { start + (1 << k) } else { len };
    start..end
}

/// One level of the reference chain.
#[derive(Debug, Clone)]
pub struct RefLevel {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// Unit normal per texel, row-major.
    pub normals: Vec<[f64; 3]>,
    /// Perceptual roughness per texel.
    pub roughness: Vec<f64>,
}

/// The perceptual roughness of a footprint whose unit normals' scatter over `count` texels is
/// `scatter` (Σ|n − mean|², so 1 − r² = scatter / count), on a base of perceptual `p0`.
pub fn roughness(p0: f64, scatter: f64, count: f64) -> f64 {
    let a0 = p0.clamp(0.0, 1.0).powi(2);
    let spread = (scatter / count).clamp(0.0, 1.0);
    let r = (1.0 - spread).sqrt();
    let widen = if r > 0.0 { 2.0 * spread / (r * (3.0 - r * r)) } else { f64::INFINITY };
    (a0 * a0 + widen).sqrt().sqrt().clamp(0.0, 1.0)
}

/// Levels 0‥`levels` of a `width` × `height` map of unit normals, straight from the
/// definitions (each level from level 0, not from the level before).
pub fn reference_chain(
    normals: &[[f32; 3]],
    width: u32,
    height: u32,
    levels: u32,
    rule: MipNormals,
    base: f64,
    rough_in: Option<&[f32]>,
) -> Vec<RefLevel> {
    let n0 = |x: u32, y: u32| {
        let n = normals[(y * width + x) as usize];
        [n[0] as f64, n[1] as f64, n[2] as f64]
    };
    (0..levels)
        .map(|k| {
            let (w, h) = ((width >> k).max(1), (height >> k).max(1));
            let mut level = RefLevel { width: w, height: h, normals: Vec::new(), roughness: Vec::new() };
            for j in 0..h {
                for i in 0..w {
                    let texels: Vec<(u32, u32)> =
                        footprint(j, k, height).flat_map(|y| footprint(i, k, width).map(move |x| (x, y))).collect();
                    let count = texels.len() as f64;
                    let mut sum = [0.0; 3];
                    let mut slope = [0.0; 2];
                    let mut rough = 0.0;
                    for &(x, y) in &texels {
                        let n = n0(x, y);
                        (0..3).for_each(|c| sum[c] += n[c]);
                        slope[0] += n[0] / n[2];
                        slope[1] += n[1] / n[2];
                        rough += rough_in.map_or(base, |r| r[(y * width + x) as usize] as f64);
                    }
                    let mean = sum.map(|s| s / count);
                    let scatter: f64 = texels.iter().map(|&(x, y)| (0..3).map(|c| (n0(x, y)[c] - mean[c]).powi(2)).sum::<f64>()).sum();
                    let n = match rule {
                        MipNormals::Average => mean,
                        MipNormals::Slope => [slope[0] / count, slope[1] / count, 1.0],
                    };
                    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                    level.normals.push(n.map(|c| c / len));
                    level.roughness.push(if k == 0 { (rough / count).clamp(0.0, 1.0) } else { roughness(rough / count, scatter, count) });
                }
            }
            level
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn footprints_cover_every_texel_once_at_every_level() {
        for len in [1u32, 2, 3, 5, 7, 8, 13, 64, 100] {
            for k in 0..8 {
                let size = (len >> k).max(1);
                let mut next = 0;
                for i in 0..size {
                    let f = footprint(i, k, len);
                    assert_eq!(f.start, next, "len {len} level {k} texel {i}");
                    next = f.end;
                }
                assert_eq!(next, len);
            }
        }
    }

    #[test]
    fn a_flat_footprint_keeps_its_base_roughness_and_spread_widens_it() {
        assert!((roughness(0.3, 0.0, 16.0) - 0.3).abs() < 1e-15);
        assert!(roughness(0.3, 1.0, 16.0) > 0.3);
        assert_eq!(roughness(0.0, 16.0, 16.0), 1.0);
    }
}
