//! The bake shader's push constants (`Push` in glsl/bake.glsl) and how the host keeps its f32
//! arithmetic finite.

use crate::math::{reference, surface};
use crate::shaders::bake_normals_derivatives::Push as Block;
use crate::vocab::{BakeSettings, Surface};

/// How the host keeps every strength and height range finite in the shader's f32 arithmetic.
///
/// Heights far from 1 in magnitude (beyond 2^±32, e.g. ±1e30 or subnormals) are multiplied by a
/// power of two P on upload, which is exact, so their gradients neither overflow nor flush to
/// zero. The gradient scale is then σ = S / P, and the normal is the direction of (−σ·g, 1).
/// Dividing that by K = max(|σ_x|, |σ_y|, 1) gives (−c·g, τ) with |c| ≤ 1 and τ = 1/K in (0, 1],
/// so no product can overflow; at the largest strengths τ underflows to 0 and the normal is the
/// horizontal direction of the gradient, as the limit says. The derivatives B = σ·g saturate at
/// ±f32::MAX.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(in crate::bake) struct ShaderScales {
    pub(in crate::bake) prescale: f64,
    pub(in crate::bake) c: [f32; 2],
    pub(in crate::bake) tau: f32,
    pub(in crate::bake) d: [f32; 2],
}

impl ShaderScales {
    pub(in crate::bake) fn new(settings: &BakeSettings, width: u32, height: u32, max_abs: f32) -> Self {
        let prescale = prescale(max_abs);
        let (sx, sy) = reference::derivative_scale(settings, width, height);
        let sigma = [sx / prescale, sy / prescale];
        let k = sigma[0].abs().max(sigma[1].abs()).max(1.0);
        let sat = |v: f64| v.clamp(-(f32::MAX as f64), f32::MAX as f64) as f32;
        Self { prescale, c: [(sigma[0] / k) as f32, (sigma[1] / k) as f32], tau: (1.0 / k) as f32, d: [sat(sigma[0]), sat(sigma[1])] }
    }
}

/// The power of two P that heights of largest magnitude `max_abs` are multiplied by on upload:
/// 1 for ordinary maps, else such that max_abs · P lies in [0.5, 1).
pub(in crate::bake) fn prescale(max_abs: f32) -> f64 {
    let max_abs = max_abs as f64;
    if max_abs == 0.0 || (2f64.powi(-32)..=2f64.powi(32)).contains(&max_abs) {
        1.0
    } else {
        2f64.powi(-(max_abs.log2().floor() as i32 + 1))
    }
}

/// What the shader needs of the surface and texture transform, the same for every tile.
#[derive(Debug, Clone, Copy)]
pub(in crate::bake) struct FramePush {
    map: [u32; 2],
    /// The chain rule J (row-major).
    j: [f32; 4],
    /// The transform's linear part M (row-major) and offset.
    m: [f32; 4],
    o: [f32; 2],
    p_s: [f32; 3],
    p_t: [f32; 3],
    radius: f32,
}

impl FramePush {
    pub(in crate::bake) fn new(s: &BakeSettings, width: u32, height: u32) -> Self {
        let (w, h) = (width as f64, height as f64);
        let j = surface::uv_jacobian(&s.uv, w, h);
        let m = s.uv.matrix();
        let (p_s, p_t, radius) = match s.surface {
            Surface::Flat { p_s, p_t } => (p_s, p_t, 1.0),
            Surface::Sphere { radius } => ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], radius),
        };
        let f = |v: [f64; 3]| v.map(|x| x as f32);
        Self {
            map: [width, height],
            j: [j[0][0], j[0][1], j[1][0], j[1][1]].map(|x| x as f32),
            m: [m[0][0], m[0][1], m[1][0], m[1][1]].map(|x| x as f32),
            o: s.uv.offset.map(|x| x as f32),
            p_s: f(p_s),
            p_t: f(p_t),
            radius: radius as f32,
        }
    }
}

/// The shader's push constants (`Push` in glsl/bake.glsl) by what they mean; [`Push::words`]
/// lays them out as the shader's own block (`shaders::bake_normals_derivatives::Push`).
pub(in crate::bake) struct Push {
    pub(in crate::bake) width: u32,
    pub(in crate::bake) height: u32,
    pub(in crate::bake) in_stride: u32,
    pub(in crate::bake) c: [f32; 2],
    pub(in crate::bake) tau: f32,
    pub(in crate::bake) d: [f32; 2],
    pub(in crate::bake) origin: [u32; 2],
    pub(in crate::bake) frame: FramePush,
}

impl Push {
    pub(in crate::bake) const BYTES: u32 = Block::BYTES;

    pub(in crate::bake) fn words(&self) -> [u32; Block::BYTES as usize / 4] {
        let f = &self.frame;
        Block {
            width: self.width,
            height: self.height,
            in_stride: self.in_stride,
            c_x: self.c[0],
            c_y: self.c[1],
            tau: self.tau,
            d_x: self.d[0],
            d_y: self.d[1],
            origin_x: self.origin[0],
            origin_y: self.origin[1],
            map_w: f.map[0],
            map_h: f.map[1],
            j00: f.j[0],
            j01: f.j[1],
            j10: f.j[2],
            j11: f.j[3],
            m00: f.m[0],
            m01: f.m[1],
            m10: f.m[2],
            m11: f.m[3],
            o_s: f.o[0],
            o_t: f.o[1],
            ps_x: f.p_s[0],
            ps_y: f.p_s[1],
            ps_z: f.p_s[2],
            pt_x: f.p_t[0],
            pt_y: f.p_t[1],
            pt_z: f.p_t[2],
            radius: f.radius,
        }
        .words()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vocab::Scale;

    fn scales(strength: f64, max_abs: f32) -> ShaderScales {
        ShaderScales::new(&BakeSettings { scale: Scale::strength(strength), ..Default::default() }, 8, 8, max_abs)
    }

    #[test]
    fn ordinary_maps_are_not_prescaled_and_keep_their_strength() {
        let s = scales(3.0, 1.0);
        assert_eq!(s.prescale, 1.0);
        assert_eq!(s.c, [1.0, 1.0]);
        assert_eq!(s.tau, 1.0 / 3.0);
        assert_eq!(s.d, [3.0, 3.0]);
        let weak = scales(0.25, 1.0);
        assert_eq!((weak.c, weak.tau), ([0.25, 0.25], 1.0));
    }

    #[test]
    fn extreme_heights_and_strengths_stay_finite() {
        let huge = scales(1.0, 1e30);
        assert!(huge.prescale < 1.0 && (1e30 * huge.prescale) < 1.0 && (1e30 * huge.prescale) >= 0.5);
        let tiny = scales(1.0, 1e-40);
        assert!((1e-40 * tiny.prescale) >= 0.5 && (1e-40 * tiny.prescale) < 1.0);
        let max = scales(f32::MAX as f64, 1.0);
        assert_eq!(max.c, [1.0, 1.0]);
        assert!(max.tau > 0.0 && max.tau < 1e-38, "1/K is subnormal: all but horizontal");
        assert_eq!(max.d, [f32::MAX, f32::MAX]);
        let beyond = scales(f32::MAX as f64, 1e30);
        assert_eq!(beyond.tau, 0.0, "1/K underflows: the normal is horizontal");
        assert_eq!(beyond.d, [f32::MAX, f32::MAX]);
        let zero = scales(0.0, 1.0);
        assert_eq!((zero.c, zero.tau, zero.d), ([0.0, 0.0], 1.0, [0.0, 0.0]));
    }
}
