//! The CPU reference: the bake's math in plain f64, written for clarity, not speed.
//! The GPU path is tested against it; it is never used as a fallback.

use crate::field::HeightField;
use crate::math::{flat_normal, Kernel};
use crate::settings::{BakeSettings, Green};

/// The reference result for every texel, row-major.
#[derive(Debug, Clone)]
pub struct ReferenceBake {
    /// Unit normals, green convention applied.
    pub normals: Vec<[f64; 3]>,
    /// (B_u, B_v), Y up.
    pub derivatives: Vec<[f64; 2]>,
}

/// The gradient (gx, gy) at texel (c, r), Y up, in height units per texel.
pub fn gradient(field: &HeightField, settings: &BakeSettings, c: u32, r: u32) -> (f64, f64) {
    // h(dc, dr): the height dc columns right and dr rows down of (c, r), edge rules applied.
    let h = |dc: i64, dr: i64| -> f64 {
        let cc = settings.wrap_u.resolve(c as i64 + dc, field.width() as usize);
        let rr = settings.wrap_v.resolve(r as i64 + dr, field.height() as usize);
        field.at(cc as u32, rr as u32) as f64
    };
    let (Some((taps, divisor)), Some(weights)) = (settings.kernel.difference_taps(), settings.kernel.smoothing_weights())
    else {
        debug_assert_eq!(settings.kernel, Kernel::Forward);
        return (h(1, 0) - h(0, 0), h(0, -1) - h(0, 0));
    };
    // Numerators of D along X at row offset d, and along Y (up: rows −k) at column offset d.
    let along_x = |d: i64| taps.iter().zip(1..).map(|(t, k)| t * (h(k, d) - h(-k, d))).sum::<f64>();
    let along_y = |d: i64| taps.iter().zip(1..).map(|(t, k)| t * (h(d, -k) - h(d, k))).sum::<f64>();
    let r = (weights.len() / 2) as i64;
    let norm = divisor * weights.iter().sum::<f64>();
    let gx = weights.iter().zip(-r..=r).map(|(w, d)| w * along_x(d)).sum::<f64>() / norm;
    let gy = weights.iter().zip(-r..=r).map(|(w, d)| w * along_y(d)).sum::<f64>() / norm;
    (gx, gy)
}

/// Bakes `field` on the CPU in f64.
pub fn bake(field: &HeightField, settings: &BakeSettings) -> ReferenceBake {
    let n = field.texels().len();
    let mut normals = Vec::with_capacity(n);
    let mut derivatives = Vec::with_capacity(n);
    for r in 0..field.height() {
        for c in 0..field.width() {
            let (gx, gy) = gradient(field, settings, c, r);
            let (bu, bv) = (settings.scale.x * gx, settings.scale.y * gy);
            let mut nrm = flat_normal(bu, bv);
            if settings.green == Green::Down {
                nrm[1] = -nrm[1];
            }
            normals.push(nrm);
            derivatives.push([bu, bv]);
        }
    }
    ReferenceBake { normals, derivatives }
}
