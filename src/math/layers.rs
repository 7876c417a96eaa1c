//! The math of layers (`vocab::LayerSettings`): where an output texel samples a layer, the chain rule
//! that carries the layer's slopes to the output's texels, the blends of detail normal maps,
//! and the f64 reference of a layered bake that the GPU path is tested against.
//!
//! Units. A layer's gradient g is taken per texel of its own grid. Output texel (c, r) samples
//! it at p = A·(c, r) + b (continuous texel coordinates whose integers are texel centres), and
//! the gradient of h ∘ T per output texel is J·g with
//!
//! ```text
//! J = [[M00·w_l/w_o, M10·h_l/w_o], [M01·w_l/h_o, M11·h_l/h_o]]
//! ```
//!
//! (M the transform's linear part, w × h the layer's and the output's sizes; Y up). Heights keep
//! their height and the transform and the size ratio change their width: a 64² layer tiled 4×
//! over a 256² output passes its slopes at factor 1, the same at 128² at factor 2; at the
//! output's size with the identity transform J is the identity and p the texel itself.

use super::reference::gradient;
use crate::vocab::HeightField;
use crate::vocab::{BakeSettings, Surface, UvTransform};
use crate::vocab::{Blend, LayerKind, LayerSettings, MIN_NZ};
use glam::DVec3;
use std::f64::consts::PI;

/// Where output texels sample a layer and how its slopes reach them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayerMap {
    /// Layer texel coordinates (column, row) of output texel (c, r): a · (c, r) + b.
    pub a: [[f64; 2]; 2],
    /// The offset of that map.
    pub b: [f64; 2],
    /// The chain rule: slopes per output texel = j · slopes per layer texel (Y up).
    pub j: [[f64; 2]; 2],
}

/// The map of a `layer`-sized layer under `uv` onto an `out`-sized output. Entries within 1e-9
/// of an integer are that integer, so that the identity at equal sizes samples texel centres
/// exactly, in f32 too.
pub fn layer_map(uv: &UvTransform, layer: (u32, u32), out: (u32, u32)) -> LayerMap {
    let (wl, hl) = (layer.0 as f64, layer.1 as f64);
    let (wo, ho) = (out.0 as f64, out.1 as f64);
    let m = uv.matrix();
    let snap = |v: f64| if (v - v.round()).abs() < 1e-9 { v.round() } else { v };
    // col = w_l·s − ½ and row = h_l·(1 − t) − ½, with u = (c + ½)/w_o, v = 1 − (r + ½)/h_o.
    let a = [[wl * m[0][0] / wo, -wl * m[0][1] / ho], [-hl * m[1][0] / wo, hl * m[1][1] / ho]];
    let b = [
        wl * (m[0][0] * 0.5 / wo + m[0][1] * (1.0 - 0.5 / ho) + uv.offset[0]) - 0.5,
        hl * (1.0 - m[1][0] * 0.5 / wo - m[1][1] * (1.0 - 0.5 / ho) - uv.offset[1]) - 0.5,
    ];
    let j = [[m[0][0] * wl / wo, m[1][0] * hl / wo], [m[0][1] * wl / ho, m[1][1] * hl / ho]];
    LayerMap { a: a.map(|r| r.map(snap)), b: b.map(snap), j: j.map(|r| r.map(snap)) }
}

/// A layer's slope scale per output axis on `surface`: its strength (or height range over texel
/// size) on flat frames; on the sphere its height range times the output's texels per radian,
/// as the base's (`reference::derivative_scale`).
pub fn output_scale(layer: &LayerSettings, surface: &Surface, out: (u32, u32)) -> [f64; 2] {
    match surface {
        Surface::Sphere { .. } => [layer.scale[0] * out.0 as f64 / (2.0 * PI), layer.scale[1] * out.1 as f64 / PI],
        Surface::Flat { .. } => layer.scale,
    }
}

/// The slopes (B_u, B_v) a tangent-space normal stands for, n_z clamped to [`MIN_NZ`]: finite
/// for every finite n.
pub fn normal_slopes(n: [f32; 3]) -> [f32; 2] {
    let z = n[2].max(MIN_NZ);
    [-n[0] / z, -n[1] / z]
}

/// normalize(−B_u, −B_v, 1), finite for every finite B.
pub fn slope_normal(b: [f64; 2]) -> DVec3 {
    DVec3::from_array(super::flat_normal(b[0], b[1]))
}

/// The slopes of a unit normal, n_z clamped to [`MIN_NZ`].
pub fn slopes_of(n: DVec3) -> [f64; 2] {
    let z = n.z.max(MIN_NZ as f64);
    [-n.x / z, -n.y / z]
}

/// Base normal `n1` with detail `n2` (both unit, tangent space) by `blend`'s formula
/// (Barré-Brisebois and Hill 2012, "Blending in Detail"). [`Blend::Slope`] is the sum of their
/// slopes, written as a normal.
pub fn blend(n1: DVec3, n2: DVec3, blend: Blend) -> DVec3 {
    let r = match blend {
        Blend::Slope => DVec3::new(n1.x * n2.z + n2.x * n1.z, n1.y * n2.z + n2.y * n1.z, n1.z * n2.z),
        Blend::Udn => DVec3::new(n1.x + n2.x, n1.y + n2.y, n1.z),
        Blend::Whiteout => DVec3::new(n1.x + n2.x, n1.y + n2.y, n1.z * n2.z),
        Blend::Rnm => {
            let t = n1 + DVec3::Z;
            let u = n2 * DVec3::new(-1.0, -1.0, 1.0);
            t * t.dot(u) / t.z - u
        }
    };
    r.normalize()
}

/// What a layer's input holds, for the reference.
#[derive(Debug, Clone, Copy)]
pub enum LayerData<'a> {
    /// A height map.
    Heights(&'a HeightField),
    /// A normal map's slopes ([`normal_slopes`]), `width` × `height`, row-major.
    Slopes {
        /// Columns.
        width: u32,
        /// Rows.
        height: u32,
        /// (B_u, B_v) per texel.
        slopes: &'a [[f32; 2]],
    },
}

impl LayerData<'_> {
    /// The map's width and height.
    pub fn size(&self) -> (u32, u32) {
        match self {
            LayerData::Heights(f) => (f.width(), f.height()),
            LayerData::Slopes { width, height, .. } => (*width, *height),
        }
    }
}

/// One layer for the reference: its settings, input, and mask (the output's size).
#[derive(Debug, Clone, Copy)]
pub struct ReferenceLayer<'a> {
    /// The math.
    pub settings: LayerSettings,
    /// The input.
    pub data: LayerData<'a>,
    /// The mask, one value per output texel.
    pub mask: Option<&'a [f32]>,
}

/// The slopes per layer texel at its texel (c, r) (in range): the kernel's gradient times the
/// scale is applied later; a normal map's slopes as read.
fn layer_texel(layer: &ReferenceLayer<'_>, c: u32, r: u32) -> [f64; 2] {
    let s = &layer.settings;
    match layer.data {
        LayerData::Heights(field) => {
            let grid = BakeSettings { kernel: s.kernel, wrap_u: s.wrap_u, wrap_v: s.wrap_v, ..Default::default() };
            let (gx, gy) = gradient(field, &grid, c, r);
            [gx, gy]
        }
        LayerData::Slopes { width, slopes, .. } => {
            let v = slopes[(r * width + c) as usize];
            [v[0] as f64, v[1] as f64]
        }
    }
}

/// The layer's slopes per output texel at output texel (c, r) of a `w_o` × `h_o` output, its
/// scale applied, before its mask: bilinear on the layer texels' slopes, then the chain rule.
pub fn layer_slopes(layer: &ReferenceLayer<'_>, surface: &Surface, out: (u32, u32), c: u32, r: u32) -> [f64; 2] {
    let s = &layer.settings;
    let (lw, lh) = layer.data.size();
    let map = layer_map(&s.uv, (lw, lh), out);
    let (x, y) = (c as f64, r as f64);
    let px = map.a[0][0] * x + map.a[0][1] * y + map.b[0];
    let py = map.a[1][0] * x + map.a[1][1] * y + map.b[1];
    let (x0, y0) = (px.floor(), py.floor());
    let (fx, fy) = (px - x0, py - y0);
    let mut g = [0.0; 2];
    for (dx, dy, weight) in [(0, 0, (1.0 - fx) * (1.0 - fy)), (1, 0, fx * (1.0 - fy)), (0, 1, (1.0 - fx) * fy), (1, 1, fx * fy)] {
        let cc = s.wrap_u.resolve(x0 as i64 + dx, lw as usize) as u32;
        let rr = s.wrap_v.resolve(y0 as i64 + dy, lh as usize) as u32;
        let t = layer_texel(layer, cc, rr);
        g = [g[0] + weight * t[0], g[1] + weight * t[1]];
    }
    let j = map.j;
    let chained = [j[0][0] * g[0] + j[0][1] * g[1], j[1][0] * g[0] + j[1][1] * g[1]];
    let scale = output_scale(s, surface, out);
    [scale[0] * chained[0], scale[1] * chained[1]]
}

/// The slopes of a layered bake: `base` (the base's B, row-major over `out`) with every layer
/// applied in order: height layers and slope-blended normal maps add m·S·J·g; the other blends
/// combine the normal of the slopes so far with the detail normal of m·S·J·g.
pub fn apply_layers(mut base: Vec<[f64; 2]>, surface: &Surface, out: (u32, u32), layers: &[ReferenceLayer<'_>]) -> Vec<[f64; 2]> {
    for layer in layers {
        for r in 0..out.1 {
            for c in 0..out.0 {
                let i = (r * out.0 + c) as usize;
                let m = layer.mask.map_or(1.0, |m| m[i] as f64);
                let d = layer_slopes(layer, surface, out, c, r);
                let d = [m * d[0], m * d[1]];
                let b = &mut base[i];
                match (layer.settings.kind, layer.settings.blend) {
                    (LayerKind::Height, _) | (LayerKind::Normal, Blend::Slope) => *b = [b[0] + d[0], b[1] + d[1]],
                    (LayerKind::Normal, mode) => *b = slopes_of(blend(slope_normal(*b), slope_normal(d), mode)),
                }
            }
        }
    }
    base
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_issue_factors_and_the_identity() {
        let tiled = UvTransform { scale: [4.0, 4.0], ..UvTransform::IDENTITY };
        assert_eq!(layer_map(&tiled, (64, 64), (256, 256)).j, [[1.0, 0.0], [0.0, 1.0]]);
        assert_eq!(layer_map(&tiled, (128, 128), (256, 256)).j, [[2.0, 0.0], [0.0, 2.0]]);
        let id = layer_map(&UvTransform::IDENTITY, (37, 21), (37, 21));
        assert_eq!((id.a, id.b, id.j), ([[1.0, 0.0], [0.0, 1.0]], [0.0, 0.0], [[1.0, 0.0], [0.0, 1.0]]));
    }

    #[test]
    fn the_sample_map_agrees_with_the_base_transform() {
        // At equal sizes the layer map is the base's texture transform (math::surface).
        let uv = UvTransform { scale: [3.0, 2.0], offset: [0.25, -0.5], rotate_deg: 30.0 };
        let map = layer_map(&uv, (40, 30), (40, 30));
        for (c, r) in [(0.0, 0.0), (13.0, 7.0), (39.0, 29.0)] {
            let (x, y) = super::super::surface::uv_sample_position(&uv, c, r, 40.0, 30.0);
            let px = map.a[0][0] * c + map.a[0][1] * r + map.b[0];
            let py = map.a[1][0] * c + map.a[1][1] * r + map.b[1];
            assert!((x - px).abs() < 1e-9 && (y - py).abs() < 1e-9);
        }
        let j = super::super::surface::uv_jacobian(&uv, 40.0, 30.0);
        assert!((0..4).all(|k| (map.j[k / 2][k % 2] - j[k / 2][k % 2]).abs() < 1e-12));
    }

    #[test]
    fn rnm_rotates_the_detail_by_the_rotation_taking_z_to_the_base() {
        // Rodrigues' rotation about z × n1 by the angle between z and n1, applied to n2: the
        // geometric definition of reoriented normal mapping, independent of its formula.
        let n1 = slope_normal([0.7, -0.4]);
        let n2 = slope_normal([-0.3, 0.5]);
        let axis = DVec3::Z.cross(n1).normalize();
        let (sin, cos) = (DVec3::Z.cross(n1).length(), n1.z);
        let rotated = n2 * cos + axis.cross(n2) * sin + axis * axis.dot(n2) * (1.0 - cos);
        assert!((blend(n1, n2, Blend::Rnm) - rotated).length() < 1e-12);
        // UDN and whiteout by hand: n1 = (−0.6, 0, 0.8), n2 = (0, 0.6, 0.8).
        let (a, b) = (DVec3::new(-0.6, 0.0, 0.8), DVec3::new(0.0, 0.6, 0.8));
        assert!((blend(a, b, Blend::Udn) - DVec3::new(-0.6, 0.6, 0.8) / 1.36f64.sqrt()).length() < 1e-12);
        assert!((blend(a, b, Blend::Whiteout) - DVec3::new(-0.6, 0.6, 0.64) / 1.1296f64.sqrt()).length() < 1e-12);
    }

    #[test]
    fn blends_leave_the_base_under_a_flat_detail_and_slope_adds() {
        let n1 = slope_normal([0.4, -0.2]);
        for mode in [Blend::Slope, Blend::Udn, Blend::Whiteout, Blend::Rnm] {
            assert!((blend(n1, DVec3::Z, mode) - n1).length() < 1e-12, "{mode:?}");
        }
        let summed = slopes_of(blend(n1, slope_normal([0.1, 0.3]), Blend::Slope));
        assert!((summed[0] - 0.5).abs() < 1e-12 && (summed[1] - 0.1).abs() < 1e-12);
        assert_eq!(normal_slopes([0.0, 0.0, 0.0]), [0.0, 0.0]);
        assert!(normal_slopes([1.0, 0.0, -1.0]).iter().all(|v| v.is_finite()));
    }
}
