//! `bumpbake bench --mesh`: mesh bakes by stage, a lat/long terrain map on UV spheres of
//! growing triangle counts, against the plain bake of the same map in the same run.

use crate::report::spread::{median, secs, Spread};
use crate::bake::MeshJob;
use crate::error::Result;
use crate::math::mesh::{Mesh, MeshScale};
use crate::vocab::{HeightField, SampleDepth};
use crate::{BakeSettings, Baker, BakerOptions, Outputs, Scale, Wrap};
use serde::Serialize;
use std::f64::consts::PI;
use std::time::{Duration, Instant};

/// One tessellation.
#[derive(Debug, Clone, Serialize)]
pub struct MeshRow {
    /// Triangles of the UV sphere.
    pub triangles: usize,
    /// MikkTSpace tangent generation, median s.
    pub mikktspace: f64,
    /// The whole mesh bake (core bake and mesh passes), s.
    pub total: Spread,
    /// The core bake, median s.
    pub core: f64,
    /// GPU rasterization and shading, median s.
    pub raster_gpu: f64,
    /// Finding the padding rings on the host, median s.
    pub rings: f64,
    /// GPU padding, median s.
    pub padding_gpu: f64,
    /// The mesh passes' wall time, median s.
    pub passes: f64,
    /// Texels per second of the whole mesh bake, millions.
    pub mtexels_per_s: f64,
    /// Total ÷ the plain bake of the same map in the same run.
    pub ratio_to_plain: f64,
}

/// What `bench --mesh` measured.
#[derive(Debug, Clone, Serialize)]
pub struct MeshBench {
    /// The device.
    pub device: String,
    /// Map width.
    pub width: u32,
    /// Map height.
    pub height: u32,
    /// Padding rounds.
    pub padding: u32,
    /// The plain (flat, in-memory) bake of the same map, s.
    pub plain: Spread,
    /// Per tessellation.
    pub rows: Vec<MeshRow>,
}

/// A UV sphere of radius 1 with the lat/long map's UVs (v up), normals along P, as corners.
pub fn uv_sphere(segments: u32, rings: u32) -> Mesh {
    let vertex = |i: u32, j: u32| {
        let lat = PI / 2.0 - PI * i as f64 / rings as f64;
        let long = -PI + 2.0 * PI * j as f64 / segments as f64;
        let p = [lat.cos() * long.sin(), lat.sin(), lat.cos() * long.cos()].map(|v| v as f32);
        (p, [((long + PI) / (2.0 * PI)) as f32, ((lat + PI / 2.0) / PI) as f32])
    };
    let mut m = Mesh::default();
    let mut push = |c: [(u32, u32); 3]| {
        for (i, j) in c {
            let (p, uv) = vertex(i, j);
            m.positions.push(p);
            m.normals.push(p);
            m.uvs.push(uv);
        }
    };
    for i in 0..rings {
        for j in 0..segments {
            if i != 0 {
                push([(i, j), (i + 1, j), (i, j + 1)]);
            }
            if i != rings - 1 {
                push([(i, j + 1), (i + 1, j), (i + 1, j + 1)]);
            }
        }
    }
    m
}

/// Measures mesh bakes of a `width` × `width/2` map, `repeats` runs each.
pub fn run(device: Option<usize>, width: u32, repeats: usize, progress: &mut dyn FnMut(&str)) -> Result<MeshBench> {
    let repeats = repeats.max(1);
    let height = width / 2;
    let mut baker = Baker::new(&BakerOptions { device, ..Default::default() })?;
    let field = HeightField::from_fn(width, height, SampleDepth::F32, |c, r| crate::report::bench::terrain::terrain(c, r, width, 7) as f32);
    let settings = BakeSettings { wrap_u: Wrap::Repeat, scale: Scale::strength(1.0), ..Default::default() };
    let plain: Vec<f64> = (0..repeats + 1)
        .map(|_| {
            let t = Instant::now();
            baker.bake(&field, &settings, Outputs::NORMALS).map(|_| secs(t.elapsed()))
        })
        .collect::<Result<_>>()?;
    let plain = Spread::of_runs(plain[1..].to_vec());
    let padding = 16;
    let job = MeshJob { scale: MeshScale::HeightRange(0.01), padding, object_space: true };
    let mut rows = Vec::new();
    for (segments, rings) in [(64, 32), (256, 128), (512, 256), (768, 384)] {
        progress(&format!("mesh {segments}x{rings} on {width}x{height} ..."));
        let mut mesh = uv_sphere(segments, rings);
        let mut mikk = Vec::new();
        for _ in 0..repeats {
            let t = Instant::now();
            crate::io::mesh::generate_tangents(&mut mesh)?;
            mikk.push(secs(t.elapsed()));
        }
        let mut totals = Vec::new();
        let mut times = Vec::new();
        // One run first so that pipeline creation is not measured.
        baker.bake_mesh(&field, &settings, &mesh, &job, &[])?;
        for _ in 0..repeats {
            let t = Instant::now();
            let baked = baker.bake_mesh(&field, &settings, &mesh, &job, &[])?;
            totals.push(secs(t.elapsed()));
            times.push(baked.times);
        }
        let pick = |f: &dyn Fn(&crate::bake::MeshTimes) -> Duration| median(times.iter().map(|t| secs(f(t))).collect());
        let total = Spread::of_runs(totals);
        rows.push(MeshRow {
            triangles: mesh.triangles(),
            mikktspace: median(mikk),
            mtexels_per_s: width as f64 * height as f64 / 1e6 / total.median,
            ratio_to_plain: total.median / plain.median,
            total,
            core: pick(&|t| t.core),
            raster_gpu: pick(&|t| t.raster_gpu.unwrap_or_default()),
            rings: pick(&|t| t.rings),
            padding_gpu: pick(&|t| t.padding_gpu.unwrap_or_default()),
            passes: pick(&|t| t.passes),
        });
    }
    let device = baker.device().label();
    Ok(MeshBench { device, width, height, padding, plain, rows })
}

/// The results as Markdown.
pub fn table(b: &MeshBench) -> String {
    let mut s = format!(
        "Mesh bakes on {}: a {}×{} terrain map on UV spheres, object space, height range 0.01, {} padding rounds; medians. The plain bake of the same map, in the same run: {:.3} s ({:.3}–{:.3}).\n\n",
        b.device, b.width, b.height, b.padding, b.plain.median, b.plain.min, b.plain.max
    );
    s += "| triangles | MikkTSpace s | mesh bake s (min–max) | Mtexel/s | ÷ plain bake | core s | raster + shade GPU ms | rings ms | padding GPU ms | passes s |\n";
    s += "|---|---|---|---|---|---|---|---|---|---|\n";
    for r in &b.rows {
        s += &format!(
            "| {} | {:.3} | {:.3} ({:.3}–{:.3}) | {:.1} | {:.2} | {:.3} | {:.0} | {:.0} | {:.0} | {:.3} |\n",
            r.triangles,
            r.mikktspace,
            r.total.median,
            r.total.min,
            r.total.max,
            r.mtexels_per_s,
            r.ratio_to_plain,
            r.core,
            r.raster_gpu * 1e3,
            r.rings * 1e3,
            r.padding_gpu * 1e3,
            r.passes
        );
    }
    s
}
