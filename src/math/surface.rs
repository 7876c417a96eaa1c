//! Surfaces and texture transforms: the lat/long sphere's frame, its edge rule across the
//! poles, and the chain rule from bump-map texels to surface texels.

use crate::vocab::UvTransform;
use glam::DVec3;
use std::f64::consts::PI;

/// Longitude and latitude (radians) of the centre of texel (c, r) of a `w` × `h` lat/long map:
/// columns span −π…π, rows π/2…−π/2 (top row north).
pub fn sphere_angles(c: f64, r: f64, w: f64, h: f64) -> (f64, f64) {
    (-PI + (c + 0.5) * 2.0 * PI / w, PI / 2.0 - (r + 0.5) * PI / h)
}

/// The sphere's point P, P_s = ∂P/∂long and P_t = ∂P/∂lat at (long, lat), radius `radius`.
/// P = r (cos lat sin long, sin lat, cos lat cos long), and N = P_s × P_t points along P.
pub fn sphere_frame(long: f64, lat: f64, radius: f64) -> (DVec3, DVec3, DVec3) {
    let (sl, cl) = long.sin_cos();
    let (sp, cp) = lat.sin_cos();
    let p = radius * DVec3::new(cp * sl, sp, cp * cl);
    let p_s = radius * DVec3::new(cp * cl, 0.0, -cp * sl);
    let p_t = radius * DVec3::new(-sp * sl, cp, -sp * cl);
    (p, p_s, p_t)
}

/// The texel that (c, r) reads on a lat/long map, rows and columns possibly outside the map:
/// longitude repeats, and a row past a pole continues down the other side of the globe, 180° of
/// longitude away (row −1 is row 0 shifted by w/2, row −2 is row 1, and so on). Exact for even
/// widths; odd widths shift by ⌊w/2⌋.
pub fn pole_resolve(c: i64, r: i64, w: usize, h: usize) -> (usize, usize) {
    let (wi, hi) = (w as i64, h as i64);
    let (c, r) = if r < 0 {
        (c + wi / 2, -1 - r)
    } else if r >= hi {
        (c + wi / 2, 2 * hi - 1 - r)
    } else {
        (c, r)
    };
    (c.rem_euclid(wi) as usize, r.clamp(0, hi - 1) as usize)
}

/// The chain rule from input-texel gradients (Y up) to output-texel gradients under `uv`, for
/// equal input and output sizes w × h: g_out = J · g_in with
/// J = [[M00, M10·h/w], [M01·w/h, M11]], M the transform's linear part.
pub fn uv_jacobian(uv: &UvTransform, w: f64, h: f64) -> [[f64; 2]; 2] {
    let m = uv.matrix();
    [[m[0][0], m[1][0] * h / w], [m[0][1] * w / h, m[1][1]]]
}

/// Where the centre of output texel (c, r) samples the bump map, in continuous input texel
/// coordinates (column, row) whose integers are texel centres.
pub fn uv_sample_position(uv: &UvTransform, c: f64, r: f64, w: f64, h: f64) -> (f64, f64) {
    let (u, v) = ((c + 0.5) / w, 1.0 - (r + 0.5) / h);
    let m = uv.matrix();
    let s = m[0][0] * u + m[0][1] * v + uv.offset[0];
    let t = m[1][0] * u + m[1][1] * v + uv.offset[1];
    (s * w - 0.5, (1.0 - t) * h - 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sphere_normal_points_along_p() {
        for (long, lat) in [(0.3, 0.2), (-2.0, -1.2), (3.0, 1.5)] {
            let (p, ps, pt) = sphere_frame(long, lat, 2.0);
            let n = ps.cross(pt);
            assert!((n.normalize() - p.normalize()).length() < 1e-12);
            assert!((n.length() - 4.0 * lat.cos()).abs() < 1e-12, "|N| = r² cos lat");
        }
    }

    #[test]
    fn rows_past_a_pole_continue_on_the_far_side() {
        assert_eq!(pole_resolve(1, -1, 8, 4), (5, 0));
        assert_eq!(pole_resolve(6, -2, 8, 4), (2, 1));
        assert_eq!(pole_resolve(3, 4, 8, 4), (7, 3));
        assert_eq!(pole_resolve(-1, 2, 8, 4), (7, 2));
    }

    #[test]
    fn repeating_k_times_multiplies_the_derivative_by_k() {
        let uv = UvTransform { scale: [8.0, 4.0], ..UvTransform::IDENTITY };
        let j = uv_jacobian(&uv, 64.0, 32.0);
        assert_eq!(j, [[8.0, 0.0], [0.0, 4.0]]);
        let id = uv_jacobian(&UvTransform::IDENTITY, 64.0, 32.0);
        assert_eq!(id, [[1.0, 0.0], [0.0, 1.0]]);
        assert_eq!(uv_sample_position(&UvTransform::IDENTITY, 5.0, 7.0, 64.0, 32.0), (5.0, 7.0));
    }
}
