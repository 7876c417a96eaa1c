//! The CPU reference: the bake's math in plain f64, written for clarity, not speed.
//! The GPU path is tested against it; it is never used as a fallback.

use crate::math::surface::{sphere_angles, sphere_frame, uv_jacobian, uv_sample_position};
use crate::math::wrap::resolve_texel;
use crate::math::{flat_normal, perturbed_normal};
use crate::vocab::HeightField;
use crate::vocab::Kernel;
use crate::vocab::{BakeSettings, Green, Surface};
use glam::DVec3;
use std::f64::consts::PI;

/// The reference result for every texel, row-major.
#[derive(Debug, Clone)]
pub struct ReferenceBake {
    /// Unit normals, green convention applied.
    pub normals: Vec<[f64; 3]>,
    /// (B_u, B_v), Y up.
    pub derivatives: Vec<[f64; 2]>,
}

/// The gradient (gx, gy) of the bump map at its texel (c, r), Y up, in height units per texel.
pub fn gradient(field: &HeightField, settings: &BakeSettings, c: u32, r: u32) -> (f64, f64) {
    // h(dc, dr): the height dc columns right and dr rows down of (c, r), edge rules applied.
    let h = |dc: i64, dr: i64| -> f64 {
        let (cc, rr) = resolve_texel(settings, field.width() as usize, field.height() as usize, c as i64 + dc, r as i64 + dr);
        field.at(cc as u32, rr as u32) as f64
    };
    let (Some((taps, divisor)), Some(weights)) = (settings.kernel.difference_taps(), settings.kernel.smoothing_weights()) else {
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

/// The gradient per output texel at output texel (c, r): the bump map's own gradient, or under
/// a texture transform the bilinear blend of the four nearest texels' gradients carried through
/// the chain rule.
pub fn output_gradient(field: &HeightField, settings: &BakeSettings, c: u32, r: u32) -> (f64, f64) {
    if settings.uv.is_identity() {
        return gradient(field, settings, c, r);
    }
    let (w, h) = (field.width() as f64, field.height() as f64);
    let (x, y) = uv_sample_position(&settings.uv, c as f64, r as f64, w, h);
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let mut g = (0.0, 0.0);
    for (dx, dy, weight) in [(0, 0, (1.0 - fx) * (1.0 - fy)), (1, 0, fx * (1.0 - fy)), (0, 1, (1.0 - fx) * fy), (1, 1, fx * fy)] {
        let (cc, rr) = resolve_texel(settings, field.width() as usize, field.height() as usize, x0 as i64 + dx, y0 as i64 + dy);
        let (gx, gy) = gradient(field, settings, cc as u32, rr as u32);
        g = (g.0 + weight * gx, g.1 + weight * gy);
    }
    let j = uv_jacobian(&settings.uv, w, h);
    (j[0][0] * g.0 + j[0][1] * g.1, j[1][0] * g.0 + j[1][1] * g.1)
}

/// The factors from output-texel gradients to B_u, B_v: the strength on flat frames; on the
/// sphere the height range times texels per radian (W/2π of longitude, H/π of latitude).
pub fn derivative_scale(settings: &BakeSettings, width: u32, height: u32) -> (f64, f64) {
    match settings.surface {
        Surface::Flat { .. } => (settings.scale.x, settings.scale.y),
        Surface::Sphere { .. } => (settings.scale.x * width as f64 / (2.0 * PI), settings.scale.y * height as f64 / PI),
    }
}

/// The normal of output texel (c, r) of a `w` × `h` map from its slopes (B_u, B_v), on the
/// settings' surface with their green convention.
pub fn normal_at(settings: &BakeSettings, c: u32, r: u32, w: u32, h: u32, bu: f64, bv: f64) -> [f64; 3] {
    match settings.surface {
        _ if settings.surface.is_tangent() => {
            let mut nrm = flat_normal(bu, bv);
            if settings.green == Green::Down {
                nrm[1] = -nrm[1];
            }
            nrm
        }
        Surface::Flat { p_s, p_t } => perturbed_normal(DVec3::from_array(p_s), DVec3::from_array(p_t), bu, bv).to_array(),
        Surface::Sphere { radius } => {
            let (long, lat) = sphere_angles(c as f64, r as f64, w as f64, h as f64);
            let (_, p_s, p_t) = sphere_frame(long, lat, radius);
            perturbed_normal(p_s, p_t, bu, bv).to_array()
        }
    }
}

/// Bakes `field` on the CPU in f64.
pub fn bake(field: &HeightField, settings: &BakeSettings) -> ReferenceBake {
    let n = field.texels().len();
    let (w, h) = (field.width(), field.height());
    let (sx, sy) = derivative_scale(settings, w, h);
    let mut normals = Vec::with_capacity(n);
    let mut derivatives = Vec::with_capacity(n);
    for r in 0..h {
        for c in 0..w {
            let (gx, gy) = output_gradient(field, settings, c, r);
            let (bu, bv) = (sx * gx, sy * gy);
            let nrm = normal_at(settings, c, r, w, h, bu, bv);
            normals.push(nrm);
            derivatives.push([bu, bv]);
        }
    }
    ReferenceBake { normals, derivatives }
}
