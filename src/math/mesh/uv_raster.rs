//! Rasterization in UV (texel) space and edge padding, in f64: the fill rule the GPU passes
//! (`glsl/mesh.glsl`, `mesh_raster.comp`, `mesh_pad.comp`) follow; see [`crate::math::mesh`] for the
//! rules in words.

use crate::vocab::Wrap;
use glam::{DVec2, DVec3};

/// `b`'s place before `a` in the fixed order of edge end points: smaller y, then smaller x.
fn before(a: DVec2, b: DVec2) -> bool {
    a.y < b.y || (a.y == b.y && a.x < b.x)
}

/// The edge function of the edge (a, b) at p, with the end points put in the fixed order, so
/// both triangles sharing the edge compute the same number; then +1 where the order was kept
/// (−1 where swapped), and the fixed direction (for the tie rule).
fn edge(a: DVec2, b: DVec2, p: DVec2) -> (f64, f64, DVec2) {
    let (s, a, b) = if before(a, b) { (1.0, a, b) } else { (-1.0, b, a) };
    let e = (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
    (e, s, b - a)
}

/// Whether texel-space point `p` lies in triangle `v` under the fill rule (module docs), and
/// its barycentric coordinates.
pub fn covers(v: [DVec2; 3], p: DVec2) -> Option<[f64; 3]> {
    let (area, s0, _) = edge(v[0], v[1], v[2]);
    let sigma = (area * s0).signum();
    if area == 0.0 || !area.is_finite() {
        return None;
    }
    let mut lambdas = [0.0; 3];
    for i in 0..3 {
        let (e, s, d) = edge(v[(i + 1) % 3], v[(i + 2) % 3], p);
        let side = sigma * s;
        if e == 0.0 {
            let wins = if d.y == 0.0 { side > 0.0 } else { side < 0.0 };
            if !wins {
                return None;
            }
        } else if side * e < 0.0 {
            return None;
        }
        lambdas[i] = side * e;
    }
    let sum: f64 = lambdas.iter().sum();
    Some(lambdas.map(|l| l / sum))
}

/// Where a texel-space bounding interval [lo, hi] puts texel centres: the first and last index.
pub(crate) fn centre_range(lo: f64, hi: f64) -> (i64, i64) {
    ((lo - 0.5).ceil() as i64, (hi - 0.5).floor() as i64)
}

/// The texel index an unwrapped index `i` lands on along an axis of `n` texels, `None` when it
/// falls off a non-repeating map.
pub fn wrap_index(i: i64, n: u32, wrap: Wrap) -> Option<u32> {
    match wrap {
        Wrap::Repeat => Some(i.rem_euclid(n as i64) as u32),
        _ => (0..n as i64).contains(&i).then_some(i as u32),
    }
}

/// How many texels a triangle may span along one axis before the rasterizer stops (a triangle
/// wider than the map covers it whole under `repeat`).
pub const MAX_SPAN: i64 = 1 << 15;

/// Coverage of a map by a mesh's triangles in UV space.
#[derive(Debug, Clone, PartialEq)]
pub struct Coverage {
    /// Per texel, the first triangle covering it, or [`Coverage::NONE`].
    pub ids: Vec<u32>,
    /// Per texel, how many triangles cover it.
    pub counts: Vec<u32>,
}

impl Coverage {
    /// No triangle.
    pub const NONE: u32 = u32::MAX;
}

/// Rasterizes `corners` (from [`crate::math::mesh::texel_corners`]) into a `w` × `h` map.
pub fn rasterize(corners: &[[f32; 2]], w: u32, h: u32, wrap_u: Wrap, wrap_v: Wrap) -> Coverage {
    let n = w as usize * h as usize;
    let mut cov = Coverage { ids: vec![Coverage::NONE; n], counts: vec![0; n] };
    for (t, tri) in corners.chunks_exact(3).enumerate() {
        let v = [0, 1, 2].map(|k| DVec2::new(tri[k][0] as f64, tri[k][1] as f64));
        let (c0, c1) = centre_range(v[0].x.min(v[1].x).min(v[2].x), v[0].x.max(v[1].x).max(v[2].x));
        let (r0, r1) = centre_range(v[0].y.min(v[1].y).min(v[2].y), v[0].y.max(v[1].y).max(v[2].y));
        for r in r0..=r1.min(r0 + MAX_SPAN) {
            let Some(rr) = wrap_index(r, h, wrap_v) else { continue };
            for c in c0..=c1.min(c0 + MAX_SPAN) {
                let Some(cc) = wrap_index(c, w, wrap_u) else { continue };
                if covers(v, DVec2::new(c as f64 + 0.5, r as f64 + 0.5)).is_some() {
                    let i = rr as usize * w as usize + cc as usize;
                    cov.ids[i] = cov.ids[i].min(t as u32);
                    cov.counts[i] += 1;
                }
            }
        }
    }
    cov
}

/// The unwrapped texel-space centre of texel (c, r) that triangle `v` covered: under `repeat`
/// the first copy of the texel in the triangle's bounding box, else the texel itself.
pub fn unwrapped_centre(v: [DVec2; 3], c: u32, r: u32, w: u32, h: u32, wraps: (Wrap, Wrap)) -> DVec2 {
    let (c0, _) = centre_range(v[0].x.min(v[1].x).min(v[2].x), v[0].x.max(v[1].x).max(v[2].x));
    let (r0, _) = centre_range(v[0].y.min(v[1].y).min(v[2].y), v[0].y.max(v[1].y).max(v[2].y));
    let shift = |i: i64, lo: i64, n: i64, wrap: Wrap| match wrap {
        Wrap::Repeat => i + n * (lo - i).div_euclid(n) + if (lo - i).rem_euclid(n) != 0 { n } else { 0 },
        _ => i,
    };
    DVec2::new(shift(c as i64, c0, w as i64, wraps.0) as f64 + 0.5, shift(r as i64, r0, h as i64, wraps.1) as f64 + 0.5)
}

/// Barycentric coordinates of `p` in triangle `v` (no fill rule; clamped to the triangle).
pub fn barycentric(v: [DVec2; 3], p: DVec2) -> [f64; 3] {
    let area = (v[1] - v[0]).perp_dot(v[2] - v[0]);
    let l = [(v[2] - v[1]).perp_dot(p - v[1]) / area, (v[0] - v[2]).perp_dot(p - v[2]) / area, (v[1] - v[0]).perp_dot(p - v[0]) / area]
        .map(|x| x.clamp(0.0, 1.0));
    let s: f64 = l.iter().sum();
    l.map(|x| x / s)
}

/// Fills texels outside every island by `passes` rounds of dilation: each round, an empty
/// texel with filled neighbours (of its 8, the wrap rule applied) takes their normalized mean.
pub fn dilate(normals: &mut [Option<DVec3>], w: u32, h: u32, wrap_u: Wrap, wrap_v: Wrap, passes: u32) {
    for _ in 0..passes {
        let before = normals.to_vec();
        for r in 0..h {
            for c in 0..w {
                let i = (r * w + c) as usize;
                if before[i].is_some() {
                    continue;
                }
                let mut sum = DVec3::ZERO;
                let mut first = None;
                for dr in -1..=1i64 {
                    for dc in -1..=1i64 {
                        let (Some(cc), Some(rr)) = (wrap_index(c as i64 + dc, w, wrap_u), wrap_index(r as i64 + dr, h, wrap_v)) else {
                            continue;
                        };
                        if let Some(n) = before[(rr * w + cc) as usize] {
                            sum += n;
                            first = first.or(Some(n));
                        }
                    }
                }
                if let Some(first) = first {
                    normals[i] = Some(sum.normalize_or(first));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad_corners(x0: f64, y0: f64, x1: f64, y1: f64) -> [[DVec2; 3]; 2] {
        let (a, b, c, d) = (DVec2::new(x0, y0), DVec2::new(x1, y0), DVec2::new(x1, y1), DVec2::new(x0, y1));
        [[a, b, c], [a, c, d]]
    }

    #[test]
    fn shared_edges_through_texel_centres_are_covered_once() {
        // A fan of triangles whose edges pass exactly through texel centres, both windings.
        let centre = DVec2::new(4.5, 4.5);
        let ring: Vec<DVec2> = [(0.5, 0.5), (4.5, 0.5), (8.5, 0.5), (8.5, 4.5), (8.5, 8.5), (4.5, 8.5), (0.5, 8.5), (0.5, 4.5)]
            .iter()
            .map(|&(x, y)| DVec2::new(x, y))
            .collect();
        for r in 0..10 {
            for c in 0..10 {
                let p = DVec2::new(c as f64 + 0.5, r as f64 + 0.5);
                let hits = (0..8)
                    .filter(|&i| {
                        let tri = if i % 2 == 0 { [centre, ring[i], ring[(i + 1) % 8]] } else { [ring[(i + 1) % 8], ring[i], centre] };
                        covers(tri, p).is_some()
                    })
                    .count();
                let inside = (0.5..8.5).contains(&p.x) && (0.5..8.5).contains(&p.y);
                assert_eq!(hits, inside as usize, "texel ({c},{r})");
            }
        }
        let [t0, t1] = quad_corners(1.0, 1.0, 3.0, 3.0);
        assert!(covers(t0, DVec2::new(2.5, 1.5)).is_some() ^ covers(t1, DVec2::new(2.5, 1.5)).is_some());
    }

    #[test]
    fn repeat_wraps_and_clamp_clips() {
        assert_eq!(wrap_index(-1, 8, Wrap::Repeat), Some(7));
        assert_eq!(wrap_index(-1, 8, Wrap::Clamp), None);
        let v = [DVec2::new(7.2, 0.2), DVec2::new(9.8, 0.2), DVec2::new(7.2, 2.8)];
        let repeat = (Wrap::Repeat, Wrap::Repeat);
        assert_eq!(unwrapped_centre(v, 0, 1, 8, 8, repeat), DVec2::new(8.5, 1.5));
        assert_eq!(unwrapped_centre(v, 7, 0, 8, 8, repeat), DVec2::new(7.5, 0.5));
        let wide = [DVec2::new(-7.0, 0.2), DVec2::new(5.0, 0.2), DVec2::new(-7.0, 2.8)];
        assert_eq!(unwrapped_centre(wide, 2, 0, 8, 8, (Wrap::Clamp, Wrap::Clamp)), DVec2::new(2.5, 0.5));
    }
}
