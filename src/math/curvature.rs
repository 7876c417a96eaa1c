//! Mean curvature of a height field, signed and in fixed units: the definition, and the f64
//! reference the GPU pass (`glsl/curvature.comp`) is tested against.
//!
//! κ = −½ ∇·(∇z / √(1 + |∇z|²)), positive on hills: the mean curvature of the surface z the
//! normals are the normals of. With n ∝ (−∇z, 1) this is κ = ½ ∇·(n_x, n_y) in the tangent
//! frame (Y up), so a normal map gives it without integration. The divergence is the central
//! difference of the bake's normals, edge rules applied, in the units of `math::ao`: one
//! column texel, rows `aspect` apart.
//!
//! It is written as clamp(0.5 + 0.5·κ·r₀, 0, 1): 0.5 is flat, a sphere of radius r₀ reads
//! white, and nothing depends on the image's own range, so tiles agree at their seams.

use crate::vocab::{BakeSettings, Wrap};

/// The default radius of the sphere that reads white, column texels.
pub const DEFAULT_RADIUS: f64 = 8.0;

/// How curvature is written.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CurvatureSettings {
    /// r₀: the radius (column texels) whose sphere reads 1.
    pub radius: f64,
}

impl Default for CurvatureSettings {
    fn default() -> Self {
        Self { radius: DEFAULT_RADIUS }
    }
}

/// The written value of curvature κ (per column texel) for sphere radius `r0`.
pub fn encode(kappa: f64, r0: f64) -> f64 {
    (0.5 + 0.5 * kappa * r0).clamp(0.0, 1.0)
}

/// κ at every texel of a `w` × `h` map of tangent-space normals (row-major, Y up, unit), rows
/// `aspect` column texels apart, the neighbours past the edges read by `wrap`.
pub fn from_normals(normals: &[[f64; 3]], w: usize, h: usize, aspect: f64, wrap: [Wrap; 2]) -> Vec<f64> {
    let at = |c: i64, r: i64| normals[wrap[1].resolve(r, h) * w + wrap[0].resolve(c, w)];
    let mut out = Vec::with_capacity(w * h);
    for r in 0..h as i64 {
        for c in 0..w as i64 {
            let dx = (at(c + 1, r)[0] - at(c - 1, r)[0]) / 2.0;
            // Y up: the row above is r − 1.
            let dy = (at(c, r - 1)[1] - at(c, r + 1)[1]) / (2.0 * aspect);
            out.push(0.5 * (dx + dy));
        }
    }
    out
}

/// The edge rules of a bake's settings, per axis.
pub fn wraps(settings: &BakeSettings) -> [Wrap; 2] {
    [settings.wrap_u, settings.wrap_v]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flat_map_is_half_grey_and_a_sphere_of_r0_is_white() {
        assert_eq!(encode(0.0, 8.0), 0.5);
        assert_eq!(encode(1.0 / 8.0, 8.0), 1.0);
        assert_eq!(encode(-1.0 / 8.0, 8.0), 0.0);
    }

    #[test]
    fn the_divergence_of_a_sphere_caps_normals_is_two_over_its_radius() {
        // n = (x, y, z)/R on a cap of radius R = 20 texels, Y up: κ = 1/R at its top.
        let (w, h, radius) = (9usize, 9usize, 20.0f64);
        let normals: Vec<[f64; 3]> = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f64 - 4.0, 4.0 - (i / w) as f64);
                [x / radius, y / radius, (1.0 - (x * x + y * y) / (radius * radius)).sqrt()]
            })
            .collect();
        let k = from_normals(&normals, w, h, 1.0, [Wrap::Clamp; 2]);
        assert!((k[4 * w + 4] - 1.0 / radius).abs() < 1e-12, "{}", k[4 * w + 4]);
    }
}
