//! `bench --transfer`'s realistic pair: the meshes artists bring, made by Blender from its own
//! Suzanne (`bench/make_realistic.py`: a sculpt of about 0.57 M triangles over its decimated,
//! Smart-UV game mesh of about 1.6 k), baked by bumpbake and by Cycles' "Selected to Active" at
//! 1024² with 1 sample and 2048² with 4, in one run, and the two maps compared in tangent
//! space with bumpbake's MikkTSpace frame and with the orthonormal one.

use super::peer_runs::{blender_bake, run_timed, scripts};
use crate::error::{Error, Result};
use crate::report::spread::{median, Spread};
use serde::Serialize;
use std::path::Path;
use std::process::Command;

/// The sizes and samples of the rows.
const ROWS: [(u32, u32); 2] = [(1024, 1), (2048, 4)];

/// The rays' front and back distances, relative to the high mesh's diagonal: the sculpt's
/// displacement and the decimation reach past the usual 1%.
const RELATIVE_DISTANCE: f64 = 0.02;

/// One size's times.
#[derive(Debug, Clone, Serialize)]
pub struct RealisticRow {
    /// The map's side.
    pub size: u32,
    /// Rays a texel.
    pub samples: u32,
    /// bumpbake's whole process, s.
    pub bumpbake: Spread,
    /// Its ray pass, GPU time, s.
    pub rays_gpu: f64,
    /// Rays cast.
    pub rays: u64,
    /// Blender's bake call, s (median).
    pub blender_bake_call: f64,
}

/// The realistic pair's rows and the two bakers' agreement.
#[derive(Debug, Clone, Serialize)]
pub struct RealisticBench {
    /// Low and high triangles.
    pub triangles: [u64; 2],
    /// The rays' front and back distance.
    pub distance: f32,
    /// Per size.
    pub rows: Vec<RealisticRow>,
    /// Mean and 99th percentile angle (°) between Cycles' tangent map and bumpbake's, 1024²,
    /// covered texels, with `--tangent-frame mikktspace` and `orthonormal`.
    pub agreement: [[f64; 2]; 2],
    /// The floor: the first row's rays alone (`glsl/ray_probe.comp`), GPU seconds (median) and
    /// how many.
    pub floor: Option<(f64, u64)>,
}

/// Makes the pair in `work` with Blender and times both bakers `repeats` times a row (Blender
/// at most three). `None` without Blender: the pair is Blender's to make.
pub fn run(exe: &Path, work: &Path, device: Option<usize>, repeats: usize, say: &mut dyn FnMut(&str)) -> Result<Option<RealisticBench>> {
    if !Command::new("blender").arg("--version").output().is_ok_and(|o| o.status.success()) {
        say("transfer: blender is not installed (make blender-deps): no realistic pair");
        return Ok(None);
    }
    let scripts = scripts();
    let (low, high) = (work.join("suzanne_low.obj"), work.join("suzanne_high.ply"));
    say("transfer: Blender makes the realistic pair (Suzanne sculpted, and decimated with Smart UV Project)");
    let mut cmd = Command::new("blender");
    cmd.args(["-b", "--factory-startup", "-noaudio", "--python-exit-code", "1", "-P"]).arg(scripts.join("make_realistic.py")).arg("--");
    run_timed(cmd.arg(&low).arg(&high), "blender (the realistic pair)")?;
    let low_triangles = crate::io::load_mesh(&low)?.mesh.triangles() as u64;
    let high_mesh = crate::io::load_high_mesh(&high)?;
    let (lo, hi) = high_mesh.bounds();
    let distance = (RELATIVE_DISTANCE * (hi - lo).length()) as f32;
    let d = distance.to_string();
    let mut rows = Vec::new();
    for (size, samples) in ROWS {
        let ours = work.join(format!("suzanne_{size}_n.png"));
        let (mut walls, mut gpu, mut rays) = (Vec::new(), Vec::new(), 0);
        for k in 0..repeats {
            say(&format!("transfer: the realistic pair at {size}², {samples} sample(s), bumpbake {}/{repeats}", k + 1));
            let mut cmd = Command::new(exe);
            cmd.arg("transfer").arg(&low).arg(&high).arg("-o").arg(&ours);
            cmd.args(["--size", &size.to_string(), "--samples", &samples.to_string(), "--bits", "8", "--json"]);
            cmd.args(["--ray-front", &d, "--ray-back", &d]);
            if let Some(dev) = device {
                cmd.args(["--device", &dev.to_string()]);
            }
            let (wall, stdout, _) = run_timed(cmd.env_remove("BUMPBAKE_VALIDATION"), "bumpbake transfer (realistic)")?;
            let json: serde_json::Value = serde_json::from_str(&stdout).map_err(|e| Error::Internal(format!("bumpbake transfer --json: {e}")))?;
            walls.push(wall);
            gpu.push(json["seconds"]["rays_gpu"].as_f64().or_else(|| json["seconds"]["rays"].as_f64()).unwrap_or(f64::NAN));
            rays = json["rays"].as_u64().unwrap_or(0);
        }
        let mut bakes = Vec::new();
        for k in 0..repeats.min(3) {
            say(&format!("transfer: the realistic pair at {size}², Blender {}/{}", k + 1, repeats.min(3)));
            let args = [size.to_string(), samples.to_string(), d.clone(), d.clone(), "16".into()];
            bakes.push(blender_bake(&low, &high, &work.join(format!("suzanne_{size}_blender.png")), &args)?);
        }
        rows.push(RealisticRow { size, samples, bumpbake: Spread::of_runs(walls), rays_gpu: median(gpu), rays, blender_bake_call: median(bakes) });
    }
    say("transfer: the realistic pair's rays alone, at 1024² (the floor)");
    let floor = ray_floor(&low, &high_mesh, ROWS[0].0, distance, device, repeats)?;
    say("transfer: the realistic pair's maps against Cycles', without padding");
    let theirs = work.join("suzanne_blender_m0.png");
    blender_bake(&low, &high, &theirs, &["1024".into(), "1".into(), d.clone(), d.clone(), "0".into()])?;
    let mut agreement = [[0.0; 2]; 2];
    for (k, frame) in ["mikktspace", "orthonormal"].iter().enumerate() {
        let ours = work.join(format!("suzanne_{frame}_m0.png"));
        let mut cmd = Command::new(exe);
        cmd.arg("transfer").arg(&low).arg(&high).arg("-o").arg(&ours).args(["--size", "1024", "--padding", "0", "--bits", "8"]);
        cmd.args(["--ray-front", &d, "--ray-back", &d, "--tangent-frame", frame]);
        run_timed(cmd.env_remove("BUMPBAKE_VALIDATION"), "bumpbake transfer (realistic, unpadded)")?;
        agreement[k] = covered_agreement(&ours, &theirs)?;
    }
    Ok(Some(RealisticBench { triangles: [low_triangles, high_mesh.triangles() as u64], distance, rows, agreement, floor }))
}

/// The rays a transfer of `low` at `size`², 1 sample, casts by default (from p + F·r̂ along −r̂
/// for F + B, r̂ the averaged ray normal, F = B = `distance`), made on the host in the pass's
/// order (8×8 texel tiles), cast alone at `high`: the median GPU seconds and the rays. `None`
/// without timestamps.
fn ray_floor(
    low: &Path,
    high: &crate::math::mesh::transfer::HighMesh,
    size: u32,
    distance: f32,
    device: Option<usize>,
    repeats: usize,
) -> Result<Option<(f64, u64)>> {
    use crate::math::mesh::uv_raster::{barycentric, rasterize, Coverage};
    use glam::{DVec2, DVec3};
    let mesh = crate::io::load_mesh(low)?.mesh;
    let corners = crate::math::mesh::texel_corners(&mesh, size, size);
    let cov = rasterize(&corners, size, size, crate::vocab::Wrap::Clamp, crate::vocab::Wrap::Clamp);
    let normals = crate::math::mesh::frames::averaged_normals(&mesh).map_or_else(|| mesh.normals.clone(), |(n, _)| n);
    let v3 = |a: [f32; 3]| DVec3::from_array(a.map(f64::from));
    let mut rays = Vec::new();
    for (tr, tc) in (0..size.div_ceil(8)).flat_map(|tr| (0..size.div_ceil(8)).map(move |tc| (tr, tc))) {
        for (r, c) in (tr * 8..(tr * 8 + 8).min(size)).flat_map(|r| (tc * 8..(tc * 8 + 8).min(size)).map(move |c| (r, c))) {
            let t = cov.ids[(r * size + c) as usize];
            if t == Coverage::NONE {
                continue;
            }
            let t = t as usize;
            let v = [0, 1, 2].map(|k| DVec2::new(corners[3 * t + k][0] as f64, corners[3 * t + k][1] as f64));
            let l = barycentric(v, DVec2::new(c as f64 + 0.5, r as f64 + 0.5));
            let p: DVec3 = (0..3).map(|k| l[k] * v3(mesh.positions[3 * t + k])).sum();
            let n: DVec3 = (0..3).map(|k| l[k] * v3(normals[3 * t + k])).sum::<DVec3>().normalize_or(DVec3::Z);
            let o = p + distance as f64 * n;
            rays.push([o.x as f32, o.y as f32, o.z as f32, 2.0 * distance, -n.x as f32, -n.y as f32, -n.z as f32, 0.0]);
        }
    }
    let mut baker = crate::Baker::new(&crate::BakerOptions { device, ..Default::default() })?;
    let (times, _) = baker.probe_rays(high, &rays, repeats.max(3))?;
    let times: Option<Vec<f64>> = times.into_iter().map(|t| t.map(|d| d.as_secs_f64())).collect();
    Ok(times.map(|t| (median(t), rays.len() as u64)))
}

/// Mean and 99th percentile angle between two 8-bit normal maps over the texels `ours` covers
/// (unpadded: where it is not the flat background's codes).
fn covered_agreement(ours: &Path, theirs: &Path) -> Result<[f64; 2]> {
    let open = |p: &Path| -> Result<image::RgbImage> { Ok(image::open(p).map_err(|e| Error::Decode { path: p.to_path_buf(), message: e.to_string() })?.to_rgb8()) };
    let (a, b) = (open(ours)?, open(theirs)?);
    let n = |p: &image::Rgb<u8>| p.0.map(|c| c as f64 / 255.0 * 2.0 - 1.0);
    let mut angles: Vec<f64> =
        a.pixels().zip(b.pixels()).filter(|(p, _)| p.0 != [128, 128, 255]).map(|(p, q)| crate::math::normal::angle_deg(n(p), n(q))).collect();
    angles.sort_by(f64::total_cmp);
    let mean = angles.iter().sum::<f64>() / angles.len().max(1) as f64;
    Ok([mean, angles.get(angles.len().saturating_sub(1) * 99 / 100).copied().unwrap_or(f64::NAN)])
}

/// The realistic pair's table.
pub fn table(r: &RealisticBench) -> String {
    let mut s = format!(
        "\n\nThe realistic pair (`bench/make_realistic.py`: Blender's Suzanne sculpted to {} triangles over its decimated, Smart-UV game mesh of {}), --ray-front = --ray-back = {} (2% of the diagonal; Blender: cage_extrusion and max_ray_distance to match), margin 16; medians.\n\n",
        r.triangles[1], r.triangles[0], r.distance
    );
    s += "| size, samples | bumpbake whole process s (min–max) | its ray pass s (GPU) | M rays/s | Blender's bake call s | ÷ Blender's bake call |\n|---|---|---|---|---|---|\n";
    for row in &r.rows {
        s += &format!(
            "| {}², {} | {:.2} ({:.2}–{:.2}) | {:.2} | {:.2} | {:.2} | {:.2} |\n",
            row.size,
            row.samples,
            row.bumpbake.median,
            row.bumpbake.min,
            row.bumpbake.max,
            row.rays_gpu,
            row.rays as f64 / row.rays_gpu / 1e6,
            row.blender_bake_call,
            row.bumpbake.median / row.blender_bake_call
        );
    }
    if let (Some((secs, n)), Some(row)) = (r.floor, r.rows.first()) {
        s += &format!(
            "\nThe floor: the same {n} rays of the {}² row alone (made on the host, cast by `glsl/ray_probe.comp` at the same acceleration structure, opaque, doing nothing else) take {secs:.2} s on the device, {:.2} M rays/s, against the pass's {:.2}: {:.0} % of the pass's ray time is the traversal itself.\n",
            row.size,
            n as f64 / secs / 1e6,
            row.rays as f64 / row.rays_gpu / 1e6,
            100.0 * secs / row.rays_gpu * row.rays as f64 / n as f64
        );
    }
    let [[m, p], [mo, po]] = r.agreement;
    s += &format!(
        "\nAgainst Cycles' tangent map (1024², unpadded, 8-bit: one code up to 0.45°), over the texels bumpbake covers: {m:.3}° on average and {p:.3}° at the 99th percentile with `--tangent-frame mikktspace`, {mo:.3}° and {po:.3}° with `orthonormal`.\n"
    );
    s
}
