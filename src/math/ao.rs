//! Ambient occlusion of a height field: the definition, and the f64 horizon march the GPU's
//! sweeps (`glsl/ao_sweep.comp`, `glsl/ao_gather.comp`) are tested against.
//!
//! AO at a texel is the cosine-weighted visibility of the hemisphere about its normal (the
//! bake's normal), over occluders within `radius`: AO = (1/π) ∫ V(ω) (n·ω) dω. The surface is
//! the bilinear interpolation of the heights, scaled as the normals are. Because a height field
//! is single-valued, the directions visible in a vertical slice through the texel are exactly
//! those above the slice's two horizons, so the slice's integral has a closed form (the slice
//! formula of GTAO, Jimenez et al. 2016, with the zenith as the slice axis). The quadrature
//! over the slices' azimuths is the approximation: `directions` slices at φ_k = (k + ½)·π/D,
//! each with its two opposite horizons.
//!
//! A horizon is the steepest rise over the samples within the radius where the slice's ray
//! crosses the grid lines of its major axis ([`Slice`]): there the bilinear surface is a mix of
//! two heights. The reference marches each texel's own ray; the GPU sweeps lines one texel
//! apart and each texel looks from its own height at the horizon points of the two lines either
//! side of it, which is the march's answer wherever its own steepest sample is one of those two.
//!
//! Units: one column texel is the unit of length. Rows are `aspect` units apart (the texel's
//! height over its width in world units, 1 for a strength), and a height h stands `z_scale`·h
//! units tall (the bake's S_x), so the normal n ∝ (−S_x·g_x, −S_y·g_y, 1) is the normal of this
//! surface.

use crate::math::reference;
use crate::math::wrap::resolve_texel;
use crate::vocab::{BakeSettings, Green, HeightField};
use std::f64::consts::PI;

/// The default radius, column texels.
pub const DEFAULT_RADIUS: f64 = 32.0;
/// The default number of slices (each two opposite directions).
pub const DEFAULT_DIRECTIONS: u32 = 16;
/// The largest radius, texels.
pub const MAX_RADIUS: f64 = 4096.0;
/// The most slices.
pub const MAX_DIRECTIONS: u32 = 1024;

/// How AO is sampled.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct AoSettings {
    /// Occluders count within this distance, column texels (≥ 1).
    pub radius: f64,
    /// Slices through the texel, each searched for its two horizons.
    pub directions: u32,
}

impl Default for AoSettings {
    fn default() -> Self {
        Self { radius: DEFAULT_RADIUS, directions: DEFAULT_DIRECTIONS }
    }
}

impl AoSettings {
    /// The azimuth of slice `k`, radians (Y up, counter-clockwise from +X).
    pub fn azimuth(&self, k: u32) -> f64 {
        (k as f64 + 0.5) * PI / self.directions as f64
    }

    /// How slice `k` walks the grid when rows are `aspect` column texels apart.
    pub fn slice(&self, k: u32, aspect: f64) -> Slice {
        let (sin, cos) = self.azimuth(k).sin_cos();
        // One unit along d: +cos columns, sin up (rows decrease), rows `aspect` apart.
        let (dc, dr) = (cos, -sin / aspect);
        let rows_major = dr.abs() > dc.abs();
        let (major, minor) = if rows_major { (dr, dc) } else { (dc, dr) };
        let step = 1.0 / major.abs();
        Slice {
            rows_major,
            slope: minor / major,
            step,
            reach: (self.radius / step + 1e-9).floor() as u32,
            major_sign: if major < 0.0 { -1 } else { 1 },
            sin,
            cos,
        }
    }
}

/// How one slice walks the grid: a step of one texel along its major axis (columns, or rows
/// where the slice is steeper than a diagonal) and `slope` texels along the other, so every
/// sample lies on a grid line of the major axis, where the bilinear surface is a linear
/// interpolation of two heights. The march and the sweeps sample the same points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slice {
    /// Whether the major axis is the rows.
    pub rows_major: bool,
    /// Minor-axis texels per major-axis texel, signed.
    pub slope: f64,
    /// Length of one step, column texels (1 to √2 when rows are square).
    pub step: f64,
    /// Steps within the radius.
    pub reach: u32,
    /// The sign of the slice direction d along the major axis (+1 or −1).
    pub major_sign: i32,
    /// sin and cos of the azimuth.
    pub sin: f64,
    /// See `sin`.
    pub cos: f64,
}

impl Slice {
    /// The (column, row) of the point `k` steps along the major axis (signed) from `(c, r)`.
    pub fn walk(&self, c: f64, r: f64, k: f64) -> (f64, f64) {
        if self.rows_major {
            (c + k * self.slope, r + k)
        } else {
            (c + k, r + k * self.slope)
        }
    }
}

/// The geometry the AO of a bake with `settings` sees: (z_scale, aspect) as the module says.
pub fn geometry(settings: &BakeSettings) -> (f64, f64) {
    (settings.scale.x, settings.scale.x / settings.scale.y)
}

/// One slice's cosine-weighted visible fraction: the projected normal's component `n_d` along
/// the slice's direction d and `n_z`, and the elevations (radians above the horizontal) of
/// the horizons toward +d (`e_plus`) and −d (`e_minus`). Horizons below the hemisphere about n
/// are clamped to it. A flat, unoccluded slice gives exactly 1; AO is the mean over slices.
pub fn slice_visibility(n_d: f64, n_z: f64, e_plus: f64, e_minus: f64) -> f64 {
    let len = (n_d * n_d + n_z * n_z).sqrt();
    let gamma = n_d.atan2(n_z);
    let e_plus = e_plus.max(-gamma);
    let e_minus = e_minus.max(gamma);
    let (s, c) = gamma.sin_cos();
    let a_plus = 0.25 * ((2.0 * e_plus + gamma).cos() + c + (PI - 2.0 * e_plus) * s);
    let a_minus = 0.25 * ((2.0 * e_minus - gamma).cos() + c - (PI - 2.0 * e_minus) * s);
    len * (a_plus + a_minus)
}

/// The f64 reference: AO of every texel of `field` baked with `settings` (a tangent-space
/// bake, no texture transform), by marching each direction to every grid line of the slice's
/// major axis within the radius ([`Slice`]) and keeping the steepest elevation. Row-major, in
/// [0, 1].
pub fn reference(field: &HeightField, settings: &BakeSettings, ao: &AoSettings) -> Vec<f64> {
    let up = BakeSettings { green: Green::Up, ..*settings };
    let normals = reference::bake(field, &up).normals;
    let (w, h) = (field.width() as usize, field.height() as usize);
    let (z_scale, aspect) = geometry(settings);
    let z = |c: f64, r: f64| -> f64 {
        let (c0, r0) = (c.floor(), r.floor());
        let (fx, fy) = (c - c0, r - r0);
        let at = |dc: i64, dr: i64| {
            let (cc, rr) = resolve_texel(settings, w, h, c0 as i64 + dc, r0 as i64 + dr);
            field.at(cc as u32, rr as u32) as f64
        };
        let top = at(0, 0) * (1.0 - fx) + at(1, 0) * fx;
        let bottom = at(0, 1) * (1.0 - fx) + at(1, 1) * fx;
        z_scale * (top * (1.0 - fy) + bottom * fy)
    };
    let slices: Vec<Slice> = (0..ao.directions).map(|k| ao.slice(k, aspect)).collect();
    let mut out = Vec::with_capacity(w * h);
    for r in 0..h {
        for c in 0..w {
            let n = normals[r * w + c];
            let (c, r) = (c as f64, r as f64);
            let z0 = z(c, r);
            let mut sum = 0.0;
            for s in &slices {
                // The horizon toward `sign`·d: the steepest rise over the samples within reach.
                let horizon = |sign: f64| {
                    let mut steepest = f64::NEG_INFINITY;
                    for k in 1..=s.reach {
                        let (cc, rr) = s.walk(c, r, sign * s.major_sign as f64 * k as f64);
                        steepest = steepest.max((z(cc, rr) - z0) / (k as f64 * s.step));
                    }
                    steepest.atan()
                };
                let n_d = n[0] * s.cos + n[1] * s.sin;
                sum += slice_visibility(n_d, n[2], horizon(1.0), horizon(-1.0));
            }
            out.push((sum / ao.directions as f64).clamp(0.0, 1.0));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unoccluded_flat_slice_is_exactly_one() {
        assert_eq!(slice_visibility(0.0, 1.0, 0.0, 0.0), 1.0);
    }

    #[test]
    fn a_tilted_unoccluded_hemisphere_integrates_to_one() {
        // n tilted 30° toward +X, horizons on the tangent plane: the slices' mean is the whole
        // cosine-weighted hemisphere, π / π.
        let (s, c) = 30f64.to_radians().sin_cos();
        let d = 4096;
        let mean: f64 = (0..d)
            .map(|k| {
                let phi = (k as f64 + 0.5) * PI / d as f64;
                let n_d = s * phi.cos();
                // The tangent plane's elevation toward ±d is ∓atan(n_d / n_z) at the texel.
                let e = (n_d / c).atan();
                slice_visibility(n_d, c, -e, e)
            })
            .sum::<f64>()
            / d as f64;
        assert!((mean - 1.0).abs() < 1e-9, "{mean}");
    }

    #[test]
    fn a_slice_walled_in_at_45_degrees_sees_half() {
        // Flat normal, both horizons at 45°: ∫ cos θ |sin θ| over |θ| < 45° is sin²(45°) = ½.
        let v = slice_visibility(0.0, 1.0, PI / 4.0, PI / 4.0);
        assert!((v - 0.5).abs() < 1e-12, "{v}");
    }
}
