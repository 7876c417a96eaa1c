//! Blinn's (1978) perturbed normal.
//!
//! With surface tangents P_s, P_t along the texture axes, N = P_s × P_t, N̂ = N / |N| and the
//! height derivatives B_u, B_v:
//!
//! ```text
//! N' = N + B_u (N̂ × P_t) − B_v (N̂ × P_s),   then normalized.
//! ```
//!
//! (The displaced point P + B N̂ has exactly this normal to first order in B.)
//!
//! On the flat tangent frame N = (0,0,1), P_s = (1,0,0), P_t = (0,1,0) this is
//! (−B_u, −B_v, 1) up to scale.

use glam::DVec3;

/// Blinn's perturbed normal on the frame (P_s, P_t), N = P_s × P_t, normalized.
pub fn perturbed_normal(p_s: DVec3, p_t: DVec3, b_u: f64, b_v: f64) -> DVec3 {
    let n = p_s.cross(p_t);
    let n_hat = n.normalize();
    let v = n + b_u * n_hat.cross(p_t) - b_v * n_hat.cross(p_s);
    // Divide by the largest component first: B may be huge.
    let m = v.abs().max_element();
    if m == 0.0 || !m.is_finite() {
        return n_hat;
    }
    (v / m).normalize()
}

/// The flat-frame normal normalize(−B_u, −B_v, 1).
///
/// The vector is divided by its largest component before normalizing, so that steep slopes
/// (|B| up to the float's maximum) do not overflow the squared length.
pub fn flat_normal(b_u: f64, b_v: f64) -> [f64; 3] {
    let m = b_u.abs().max(b_v.abs()).max(1.0);
    let v = DVec3::new(-b_u / m, -b_v / m, 1.0 / m);
    let n = v / v.length();
    [n.x, n.y, n.z]
}

/// The angle between two vectors of any length, in degrees: atan2 of |a×b| and a·b, exact near
/// 0°, where acos of a rounded dot product is not.
pub fn angle_deg(a: [f64; 3], b: [f64; 3]) -> f64 {
    let cross = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    let sin = (cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]).sqrt();
    let cos = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    sin.atan2(cos).to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_frame_formula_is_blinns_formula() {
        let (ps, pt) = (DVec3::X, DVec3::Y);
        for (bu, bv) in [(0.0, 0.0), (0.3, -0.7), (-5.0, 2.0), (1e3, 1e-3)] {
            let blinn = perturbed_normal(ps, pt, bu, bv);
            let flat = flat_normal(bu, bv);
            for i in 0..3 {
                assert!((blinn[i] - flat[i]).abs() < 1e-12, "({bu},{bv}): {blinn} vs {flat:?}");
            }
        }
    }

    #[test]
    fn white_is_outward() {
        // Height rising to the right (B_u > 0) is the left flank of a bump: the normal leans left.
        assert!(flat_normal(0.5, 0.0)[0] < 0.0);
        // Height rising upward (B_v > 0): the normal leans down.
        assert!(flat_normal(0.0, 0.5)[1] < 0.0);
    }
}
