//! `bench --transfer`'s carried maps: the scanned pair (`bench/make_scan.py`: Blender's Suzanne
//! sculpted to about 0.14 M triangles with its own UV atlas, two materials of 4096² textures
//! and vertex colours, over its decimated, Smart-UV game mesh) baked at the benchmark's size
//! with the normals alone, then with the colour, albedo and ID maps beside them, then with the
//! curvature and UV islands too, each timed as a whole process; and the albedo against Cycles'
//! Selected to Active diffuse colour bake of the same pair in 8-bit sRGB codes.

use super::peer_runs::{run_timed, scripts};
use crate::error::{Error, Result};
use crate::report::spread::{median, Spread};
use serde::Serialize;
use std::path::Path;
use std::process::Command;

/// The scan's textures' side.
const TEXTURE_SIDE: u32 = 4096;

/// The rays' front and back distances, relative to the high mesh's diagonal (as the realistic
/// pair's).
const RELATIVE_DISTANCE: f64 = 0.02;

/// The maps of each row, beyond the normals.
const ROWS: [(&str, &[&str]); 3] = [
    ("normals alone", &[]),
    ("+ colour, albedo, material and object IDs", &["--color", "c.png", "--albedo", "a.png", "--material-id", "m.png", "--object-id", "o.png"]),
    ("+ curvature and UV islands too", &["--color", "c.png", "--albedo", "a.png", "--material-id", "m.png", "--object-id", "o.png", "--curvature", "k.png", "--uv-islands", "u.png"]),
];

/// One row's times.
#[derive(Debug, Clone, Serialize)]
pub struct CarriedRow {
    /// What it makes.
    pub maps: String,
    /// bumpbake's whole process, s.
    pub wall: Spread,
    /// Its ray pass, GPU time, s (median).
    pub rays_gpu: f64,
}

/// The carried maps' rows and the albedo's agreement with Cycles.
#[derive(Debug, Clone, Serialize)]
pub struct CarriedBench {
    /// The map's side.
    pub size: u32,
    /// Low and high triangles.
    pub triangles: [u64; 2],
    /// Per row.
    pub rows: Vec<CarriedRow>,
    /// The albedo against Cycles' diffuse colour at 1024², unpadded, over the texels both
    /// cover: mean and 99th percentile 8-bit sRGB code difference, and Cycles' bake call, s.
    pub against_cycles: [f64; 3],
}

/// Makes the pair in `work` with Blender and times the rows `repeats` times at `size`². `None`
/// without Blender.
pub fn run(exe: &Path, work: &Path, size: u32, device: Option<usize>, repeats: usize, say: &mut dyn FnMut(&str)) -> Result<Option<CarriedBench>> {
    if !Command::new("blender").arg("--version").output().is_ok_and(|o| o.status.success()) {
        say("transfer: blender is not installed (make blender-deps): no scanned pair");
        return Ok(None);
    }
    let (low, high, cycles) = (work.join("scan_low.obj"), work.join("scan_high.glb"), work.join("scan_cycles_albedo.exr"));
    say("transfer: Blender makes the scanned pair (Suzanne sculpted and textured, and decimated) and bakes its diffuse colour");
    let mut cmd = Command::new("blender");
    cmd.args(["-b", "--factory-startup", "-noaudio", "--python-exit-code", "1", "-P"]).arg(scripts().join("make_scan.py")).arg("--");
    let relative = RELATIVE_DISTANCE.to_string();
    let (_, stdout, _) = run_timed(cmd.arg(&low).arg(&high).arg(TEXTURE_SIDE.to_string()).arg(&cycles).args(["1024", relative.as_str()]), "blender (the scanned pair)")?;
    let printed = |key: &str| stdout.lines().find_map(|l| l.strip_prefix(key)).and_then(|v| v.trim().parse::<f64>().ok());
    let cycles_s = printed("CYCLES_BAKE_S ").unwrap_or(f64::NAN);
    // The distance Blender baked with: RELATIVE_DISTANCE of the high mesh's diagonal.
    let d = printed("DISTANCE ").ok_or_else(|| Error::Internal("make_scan.py printed no DISTANCE".into()))?.to_string();
    let low_triangles = crate::io::load_mesh(&low)?.mesh.triangles() as u64;
    let high_triangles = crate::io::load_high_mesh(&high)?.triangles() as u64;
    let bake = |size: u32, extra: &[&str]| -> Result<(f64, f64)> {
        let mut cmd = Command::new(exe);
        cmd.arg("transfer").arg(&low).arg(&high).arg("-o").arg(work.join("scan_n.png")).args(["--size", &size.to_string(), "--json"]);
        cmd.args(["--ray-front", &d, "--ray-back", &d]);
        // The maps' files in `work`.
        for a in extra.iter() {
            if a.ends_with(".png") || a.ends_with(".exr") {
                cmd.arg(work.join(format!("scan_{a}")));
            } else {
                cmd.arg(a);
            }
        }
        if let Some(dev) = device {
            cmd.args(["--device", &dev.to_string()]);
        }
        let (wall, stdout, _) = run_timed(cmd.env_remove("BUMPBAKE_VALIDATION"), "bumpbake transfer (scanned)")?;
        let json: serde_json::Value = serde_json::from_str(&stdout).map_err(|e| Error::Internal(format!("bumpbake transfer --json: {e}")))?;
        Ok((wall, json["seconds"]["rays_gpu"].as_f64().or_else(|| json["seconds"]["rays"].as_f64()).unwrap_or(f64::NAN)))
    };
    // The rows interleaved, each repeat one of each, so drift on a busy machine reaches all.
    let mut times = vec![(Vec::new(), Vec::new()); ROWS.len()];
    for k in 0..repeats {
        for (r, (what, extra)) in ROWS.iter().enumerate() {
            say(&format!("transfer: the scanned pair at {size}², {what}, {}/{repeats}", k + 1));
            let (wall, gpu) = bake(size, extra)?;
            times[r].0.push(wall);
            times[r].1.push(gpu);
        }
    }
    let rows = ROWS.iter().zip(times).map(|((what, _), (walls, gpu))| CarriedRow { maps: what.to_string(), wall: Spread::of_runs(walls), rays_gpu: median(gpu) }).collect();
    say("transfer: the scanned pair's albedo against Cycles' diffuse colour, without padding");
    bake(1024, &["--padding", "0", "--albedo", "a0.exr", "--depth", "f32"])?;
    let [mean, p99] = agreement(&work.join("scan_a0.exr"), &cycles)?;
    Ok(Some(CarriedBench { size, triangles: [low_triangles, high_triangles], rows, against_cycles: [mean, p99, cycles_s] }))
}

/// Mean and 99th percentile difference in 8-bit sRGB codes between two linear RGB EXRs over the
/// texels both cover (not black).
fn agreement(ours: &Path, theirs: &Path) -> Result<[f64; 2]> {
    let open = |p: &Path| -> Result<crate::io::exr::Planes> {
        let pick = |names: &[String]| -> std::result::Result<Vec<usize>, String> {
            ["R", "G", "B"].iter().map(|c| names.iter().position(|n| n.rsplit('.').next() == Some(c)).ok_or(format!("no {c} channel"))).collect()
        };
        crate::io::exr::read_planes(p, pick).map_err(|message| Error::Decode { path: p.to_path_buf(), message })
    };
    let (a, b) = (open(ours)?, open(theirs)?);
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::Internal(format!("{} and {} differ in size", ours.display(), theirs.display())));
    }
    let code = |v: f32| (crate::math::mesh::carried::linear_to_srgb(v) * 255.0).round() as f64;
    let texel = |p: &crate::io::exr::Planes, i: usize| [p.planes[0][i], p.planes[1][i], p.planes[2][i]];
    let mut d: Vec<f64> = (0..a.width * a.height)
        .map(|i| (texel(&a, i), texel(&b, i)))
        .filter(|(p, q)| p.iter().sum::<f32>() > 0.0 && q.iter().sum::<f32>() > 1e-6)
        .flat_map(|(p, q)| (0..3).map(move |k| (code(p[k]) - code(q[k])).abs()))
        .collect();
    d.sort_by(f64::total_cmp);
    let mean = d.iter().sum::<f64>() / d.len().max(1) as f64;
    Ok([mean, d.get(d.len().saturating_sub(1) * 99 / 100).copied().unwrap_or(f64::NAN)])
}

/// The carried maps' table.
pub fn table(c: &CarriedBench) -> String {
    let mut s = format!(
        "\n\nWhat the high mesh carries: the scanned pair (`bench/make_scan.py`: Blender's Suzanne sculpted to {} triangles, its own UV atlas, two materials of {TEXTURE_SIDE}² textures and vertex colours, over its decimated, Smart-UV game mesh of {}) at {}², 1 sample; whole processes, medians, the rows interleaved.\n\n",
        c.triangles[1], c.triangles[0], c.size
    );
    s += "| maps | bumpbake whole process s (min–max) | ÷ normals alone | its ray pass s (GPU) |\n|---|---|---|---|\n";
    let base = c.rows.first().map_or(f64::NAN, |r| r.wall.median);
    for r in &c.rows {
        s += &format!("| {} | {:.2} ({:.2}–{:.2}) | {:.2} | {:.2} |\n", r.maps, r.wall.median, r.wall.min, r.wall.max, r.wall.median / base, r.rays_gpu);
    }
    s += &format!(
        "\nThe albedo against Cycles' Selected to Active diffuse colour bake (colour pass only) of the same pair at 1024², unpadded, over the texels both cover: {:.3} codes mean, {:.0} at the 99th percentile (8-bit sRGB); Cycles' bake call {:.2} s.\n",
        c.against_cycles[0], c.against_cycles[1], c.against_cycles[2]
    );
    s
}
