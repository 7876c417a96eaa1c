//! The high-to-low pair the docs and `bench --transfer` bake: the low mesh is
//! `examples/sphere.obj` (a UV sphere of radius 1, 48×24, whose UVs are the lat/long map's);
//! the high mesh is a dense UV sphere displaced along its normal by the example height read
//! through those UVs, r = 1 + A·(h − ½), so the detail lies both in front of and behind the low
//! surface. Its seam and poles are welded (one vertex each), so it is closed: where the height
//! does not wrap, the seam is a step, not a crack.

use crate::math::mesh::transfer::HighMesh;
use crate::vocab::HeightField;
use std::f64::consts::PI;

/// The displacement's amplitude A, in the sphere's units (radius 1).
pub const AMPLITUDE: f64 = 0.04;

/// The height at (u, v), v up, bilinear between texel centres, clamped at the edges.
fn sample(height: &HeightField, u: f64, v: f64) -> f64 {
    let (w, h) = (height.width() as i64, height.height() as i64);
    let (x, y) = (u * w as f64 - 0.5, (1.0 - v) * h as f64 - 0.5);
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let at = |c: i64, r: i64| height.at(c.clamp(0, w - 1) as u32, r.clamp(0, h - 1) as u32) as f64;
    let (c, r) = (x0 as i64, y0 as i64);
    let top = at(c, r) * (1.0 - fx) + at(c + 1, r) * fx;
    let bottom = at(c, r + 1) * (1.0 - fx) + at(c + 1, r + 1) * fx;
    top * (1.0 - fy) + bottom * fy
}

/// The displaced sphere of `segments` × `rings` quads (2·segments·(rings − 1) triangles),
/// with area-weighted vertex normals.
pub fn displaced_sphere(height: &HeightField, segments: u32, rings: u32) -> HighMesh {
    let point = |long: f64, lat: f64, r: f64| [(r * lat.cos() * long.sin()) as f32, (r * lat.sin()) as f32, (r * lat.cos() * long.cos()) as f32];
    let radius = |u: f64, v: f64| 1.0 + AMPLITUDE * (sample(height, u, v) - 0.5);
    let mut m = HighMesh::default();
    // The poles: the mean of the height's top and bottom rows.
    let pole = |v: f64| (0..segments).map(|j| radius(j as f64 / segments as f64, v)).sum::<f64>() / segments as f64;
    m.positions.push(point(0.0, PI / 2.0, pole(1.0)));
    for i in 1..rings {
        let lat = PI / 2.0 - PI * i as f64 / rings as f64;
        let v = (lat + PI / 2.0) / PI;
        for j in 0..segments {
            let u = j as f64 / segments as f64;
            m.positions.push(point(-PI + 2.0 * PI * u, lat, radius(u, v)));
        }
    }
    m.positions.push(point(0.0, -PI / 2.0, pole(0.0)));
    let south = m.positions.len() as u32 - 1;
    let at = |i: u32, j: u32| 1 + (i - 1) * segments + j % segments;
    for j in 0..segments {
        m.indices.extend([0, at(1, j), at(1, j + 1)]);
        m.indices.extend([south, at(rings - 1, j + 1), at(rings - 1, j)]);
    }
    for i in 1..rings - 1 {
        for j in 0..segments {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            m.indices.extend([a, b, d, d, b, c]);
        }
    }
    m.generate_normals();
    m.generated_normals = false;
    m
}
