//! `bumpbake bench --transfer`: the high-to-low pass against Blender's own bake of the same pair
//! (`report::transfer_pair`), in one run: both as whole processes, Blender's bake call apart
//! (its Python PLY import is most of its wall), the rays per second, the PLY reader's speed,
//! and how far the two maps are from each other.

use super::peer_runs::{blender_bake, examples, run_timed};
use crate::report::spread::{median, secs, Spread};
use crate::error::{Error, Result};
use crate::math::mesh::transfer::RELATIVE_DISTANCE;
use serde::Serialize;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

/// The high mesh's quads around and from pole to pole: 2·1024·255 = 522 240 triangles.
const SEGMENTS: u32 = 1024;
const RINGS: u32 = 256;
/// Blender's margin and bumpbake's padding.
const MARGIN: u32 = 16;
/// AO's pair: the displaced sphere at 512 × 192 quads (195 584 triangles), baked at 1024×512
/// with 64 rays a texel (Blender: 64 samples, one AO ray each).
const AO_SEGMENTS: u32 = 512;
const AO_RINGS: u32 = 192;
const AO_SIZE: [u32; 2] = [1024, 512];
const AO_RAYS: u32 = 64;

/// AO against Cycles' AO bake of the same pair, size and rays.
#[derive(Debug, Clone, Serialize)]
pub struct AoBench {
    /// High triangles.
    pub triangles: u64,
    /// The map's size.
    pub size: [u32; 2],
    /// Rays a texel.
    pub rays_per_texel: u32,
    /// --ao-distance (Blender: the world's AO distance): 10% of the high mesh's diagonal.
    pub distance: f32,
    /// bumpbake's whole process, s.
    pub bumpbake: Spread,
    /// Its ray pass on the device (timestamps; the normals' rays too), median s.
    pub rays_gpu: f64,
    /// AO rays cast.
    pub map_rays: u64,
    /// AO and normal rays per second of the ray pass, millions.
    pub mrays_per_s: f64,
    /// Blender's AO bake call, median s.
    pub blender_bake_call: Option<f64>,
    /// The ray pass ÷ Blender's bake call.
    pub ratio_to_bake_call: Option<f64>,
    /// Mean |bumpbake − Blender| of the two AO maps, the rows near the poles left out.
    pub mean_abs_diff: Option<f64>,
}

/// Blender's side.
#[derive(Debug, Clone, Serialize)]
pub struct BlenderRun {
    /// `bpy.app.version_string`.
    pub version: String,
    /// The whole process, s.
    pub whole: Spread,
    /// `bpy.ops.object.bake` alone, median s.
    pub bake_call: f64,
    /// Its PLY import of the high mesh, median s.
    pub import_high: f64,
}

/// What `bench --transfer` measured.
#[derive(Debug, Clone, Serialize)]
pub struct TransferBench {
    /// The device.
    pub device: String,
    /// Map side.
    pub size: u32,
    /// Samples a texel.
    pub samples: u32,
    /// --ray-front and --ray-back (Blender: cage_extrusion and max_ray_distance − it).
    pub front: f32,
    /// As `front`.
    pub back: f32,
    /// Low and high triangles.
    pub triangles: [u64; 2],
    /// The high PLY's bytes.
    pub ply_bytes: u64,
    /// bumpbake's PLY reader, median MB/s.
    pub ply_mb_per_s: f64,
    /// bumpbake's whole process, s.
    pub bumpbake: Spread,
    /// Its ray pass on the device (timestamps), median s.
    pub rays_gpu: f64,
    /// Rays cast at the high mesh.
    pub rays: u64,
    /// Rays per second of the ray pass, millions.
    pub mrays_per_s: f64,
    /// The high mesh's acceleration structure, bytes (compacted).
    pub accel_bytes: u64,
    /// Peak resident memory of one bumpbake process, MiB.
    pub peak_rss_mib: f64,
    /// Blender, where it is installed.
    pub blender: Option<BlenderRun>,
    /// bumpbake's whole process ÷ Blender's bake call alone.
    pub ratio_to_bake_call: Option<f64>,
    /// Mean and 99th percentile of the angle between the two tangent-space maps' normals,
    /// degrees, the rows near the poles left out (8-bit PNGs: one code is up to 0.45°).
    pub agreement: Option<[f64; 2]>,
    /// The same for object-space bakes of the same pair: where the rays hit and the high
    /// normals found, apart from each baker's tangent frame.
    pub agreement_object: Option<[f64; 2]>,
    /// AO against Cycles' AO bake.
    pub ao: AoBench,
    /// The realistic pair, where Blender made it.
    pub realistic: Option<super::realistic::RealisticBench>,
    /// The scanned pair's carried maps, where Blender made it.
    pub carried: Option<super::carried::CarriedBench>,
}

/// Tangent-space normals of an 8-bit RGB(A) PNG.
fn normals_png(path: &Path) -> Result<(u32, u32, Vec<[f64; 3]>)> {
    let img = image::open(path).map_err(|e| Error::Decode { path: path.to_path_buf(), message: e.to_string() })?.to_rgb8();
    let (w, h) = img.dimensions();
    let n = img.pixels().map(|p| p.0.map(|c| c as f64 / 255.0 * 2.0 - 1.0)).collect();
    Ok((w, h, n))
}

/// Runs the comparison at `size`² with `samples` samples, `repeats` times each (Blender at most
/// three), in `dir`/transfer.
pub fn run(dir: &Path, device: Option<usize>, size: u32, samples: u32, repeats: usize, say: &mut dyn FnMut(&str)) -> Result<TransferBench> {
    let work = dir.join("transfer");
    std::fs::create_dir_all(&work).map_err(|e| Error::io(&work, e))?;
    let examples = examples();
    let low = examples.join("sphere.obj");
    let high = work.join("sphere_high.ply");
    say(&format!("transfer: writing the high mesh ({} triangles) to {}", 2 * SEGMENTS as u64 * (RINGS as u64 - 1), high.display()));
    let height = crate::io::load_height(&examples.join("height.png"), &Default::default())?;
    let mesh = crate::report::transfer_pair::displaced_sphere(&height, SEGMENTS, RINGS);
    crate::io::ply_write(&high, &mesh.positions, Some(&mesh.normals), &mesh.indices)?;
    let ply_bytes = std::fs::metadata(&high).map_err(|e| Error::io(&high, e))?.len();
    let reads: Vec<f64> = (0..repeats.max(3))
        .map(|_| {
            let t = Instant::now();
            crate::io::ply_read(&high).map(|_| secs(t.elapsed()))
        })
        .collect::<Result<_>>()?;
    let ply_mb_per_s = ply_bytes as f64 / 1e6 / median(reads);
    let (lo, hi) = mesh.bounds();
    let distance = (RELATIVE_DISTANCE * (hi - lo).length()) as f32;
    let low_triangles = crate::io::load_mesh(&low)?.mesh.triangles() as u64;

    let exe = std::env::current_exe().map_err(|e| Error::Internal(format!("cannot find bumpbake itself: {e}")))?;
    let ours = work.join("bumpbake_n.png");
    let (mut walls, mut gpu, mut json, mut rss) = (Vec::new(), Vec::new(), serde_json::Value::Null, 0.0f64);
    for k in 0..repeats {
        say(&format!("transfer: bumpbake {}/{repeats}", k + 1));
        let mut cmd = Command::new(&exe);
        cmd.arg("transfer").arg(&low).arg(&high).arg("-o").arg(&ours);
        cmd.args(["--size", &size.to_string(), "--samples", &samples.to_string(), "--padding", &MARGIN.to_string(), "--bits", "8"]);
        cmd.args(["--ray-front", &distance.to_string(), "--ray-back", &distance.to_string(), "--json", "--timings"]);
        if let Some(d) = device {
            cmd.args(["--device", &d.to_string()]);
        }
        cmd.env_remove("BUMPBAKE_VALIDATION");
        let (wall, stdout, stderr) = run_timed(&mut cmd, "bumpbake transfer")?;
        walls.push(wall);
        json = serde_json::from_str(&stdout).map_err(|e| Error::Internal(format!("bumpbake transfer --json: {e}")))?;
        gpu.push(json["seconds"]["rays_gpu"].as_f64().or_else(|| json["seconds"]["rays"].as_f64()).unwrap_or(f64::NAN));
        if let Some(mib) = stderr.lines().find_map(|l| l.strip_prefix("peak RSS:")).and_then(|l| l.trim().trim_end_matches("MiB").trim().parse::<f64>().ok()) {
            rss = rss.max(mib);
        }
    }
    let rays = json["rays"].as_u64().unwrap_or(0);
    let rays_gpu = median(gpu);
    let bumpbake = Spread::of_runs(walls);

    let theirs = work.join("blender_n.png");
    let script = examples.parent().unwrap_or(Path::new(".")).join("bench/blender_transfer.py");
    let blender = if Command::new("blender").arg("--version").output().is_ok_and(|o| o.status.success()) {
        let (mut walls, mut bakes, mut imports, mut version) = (Vec::new(), Vec::new(), Vec::new(), String::new());
        for k in 0..repeats.min(3) {
            say(&format!("transfer: Blender {}/{}", k + 1, repeats.min(3)));
            let mut cmd = Command::new("blender");
            cmd.args(["-b", "--factory-startup", "-noaudio", "--python-exit-code", "1", "-P"]).arg(&script).arg("--");
            cmd.arg(&low).arg(&high).arg(&theirs);
            cmd.args([size.to_string(), samples.to_string(), distance.to_string(), distance.to_string(), MARGIN.to_string()]);
            let (wall, stdout, _) = run_timed(&mut cmd, "blender")?;
            let line = stdout.lines().find_map(|l| l.strip_prefix("BENCH ")).ok_or_else(|| Error::Internal("blender printed no BENCH line".into()))?;
            let v: serde_json::Value = serde_json::from_str(line).map_err(|e| Error::Internal(format!("blender's BENCH line: {e}")))?;
            walls.push(wall);
            bakes.push(v["bake_s"].as_f64().unwrap_or(f64::NAN));
            imports.push(v["import_high_s"].as_f64().unwrap_or(f64::NAN));
            version = v["blender"].as_str().unwrap_or("").to_string();
        }
        Some(BlenderRun { version, whole: Spread::of_runs(walls), bake_call: median(bakes), import_high: median(imports) })
    } else {
        say("transfer: blender is not installed (make blender-deps): bumpbake alone");
        None
    };
    let (agreement, agreement_object) = match &blender {
        Some(_) => {
            say("transfer: both in object space, once, for the agreement");
            let (ours_object, theirs_object) = (work.join("bumpbake_object.png"), work.join("blender_object.png"));
            let mut cmd = Command::new(&exe);
            cmd.arg("transfer").arg(&low).arg(&high).arg("-o").arg(&ours_object).args(["--space", "object", "--bits", "8"]);
            cmd.args(["--size", &size.to_string(), "--samples", &samples.to_string(), "--padding", &MARGIN.to_string()]);
            cmd.args(["--ray-front", &distance.to_string(), "--ray-back", &distance.to_string()]);
            run_timed(cmd.env_remove("BUMPBAKE_VALIDATION"), "bumpbake transfer --space object")?;
            let mut cmd = Command::new("blender");
            cmd.args(["-b", "--factory-startup", "-noaudio", "--python-exit-code", "1", "-P"]).arg(&script).arg("--");
            cmd.arg(&low).arg(&high).arg(&theirs_object);
            cmd.args([size.to_string(), samples.to_string(), distance.to_string(), distance.to_string(), MARGIN.to_string(), "OBJECT".into()]);
            run_timed(&mut cmd, "blender (object space)")?;
            (Some(agree(&ours, &theirs)?), Some(agree(&ours_object, &theirs_object)?))
        }
        None => (None, None),
    };
    let ao = ao_bench(&exe, &work, &low, &height, device, repeats, blender.is_some(), say)?;
    let realistic = super::realistic::run(&exe, &work, device, repeats, say)?;
    let carried = super::carried::run(&exe, &work, size, device, repeats, say)?;
    Ok(TransferBench {
        ao,
        realistic,
        carried,
        device: json["device"].as_str().unwrap_or("").to_string(),
        size,
        samples,
        front: distance,
        back: distance,
        triangles: [low_triangles, mesh.triangles() as u64],
        ply_bytes,
        ply_mb_per_s,
        ratio_to_bake_call: blender.as_ref().map(|b| bumpbake.median / b.bake_call),
        bumpbake,
        rays_gpu,
        rays,
        mrays_per_s: rays as f64 / rays_gpu / 1e6,
        accel_bytes: json["acceleration_structure_bytes"]["high"].as_u64().unwrap_or(0),
        peak_rss_mib: rss,
        blender,
        agreement,
        agreement_object,
    })
}

/// AO at [`AO_SIZE`] with [`AO_RAYS`] rays from the [`AO_SEGMENTS`] sphere, bumpbake `repeats`
/// times and Blender's AO bake at most three, and the two maps' mean difference.
#[allow(clippy::too_many_arguments)]
fn ao_bench(
    exe: &Path,
    work: &Path,
    low: &Path,
    height: &crate::vocab::HeightField,
    device: Option<usize>,
    repeats: usize,
    blender: bool,
    say: &mut dyn FnMut(&str),
) -> Result<AoBench> {
    let high = work.join("sphere_high_ao.ply");
    let mesh = crate::report::transfer_pair::displaced_sphere(height, AO_SEGMENTS, AO_RINGS);
    crate::io::ply_write(&high, &mesh.positions, Some(&mesh.normals), &mesh.indices)?;
    let (lo, hi) = mesh.bounds();
    let diagonal = (hi - lo).length();
    let front = (RELATIVE_DISTANCE * diagonal) as f32;
    let distance = (crate::math::mesh::transfer::RELATIVE_MAP_DISTANCE * diagonal) as f32;
    let size = format!("{}x{}", AO_SIZE[0], AO_SIZE[1]);
    let (ours, theirs) = (work.join("bumpbake_ao.png"), work.join("blender_ao.png"));
    let (mut walls, mut gpu, mut json) = (Vec::new(), Vec::new(), serde_json::Value::Null);
    for k in 0..repeats {
        say(&format!("transfer: bumpbake AO {}/{repeats}", k + 1));
        let mut cmd = Command::new(exe);
        cmd.arg("transfer").arg(low).arg(&high).arg("-o").arg(work.join("bumpbake_ao_n.png")).arg("--ao").arg(&ours);
        cmd.args(["--size", &size, "--ao-rays", &AO_RAYS.to_string(), "--ao-distance", &distance.to_string(), "--padding", &MARGIN.to_string()]);
        cmd.args(["--ray-front", &front.to_string(), "--ray-back", &front.to_string(), "--bits", "8", "--json"]);
        if let Some(d) = device {
            cmd.args(["--device", &d.to_string()]);
        }
        let (wall, stdout, _) = run_timed(cmd.env_remove("BUMPBAKE_VALIDATION"), "bumpbake transfer --ao")?;
        walls.push(wall);
        json = serde_json::from_str(&stdout).map_err(|e| Error::Internal(format!("bumpbake transfer --json: {e}")))?;
        gpu.push(json["seconds"]["rays_gpu"].as_f64().or_else(|| json["seconds"]["rays"].as_f64()).unwrap_or(f64::NAN));
    }
    let rays_gpu = median(gpu);
    let map_rays = json["map_rays"].as_u64().unwrap_or(0);
    let all_rays = map_rays + json["rays"].as_u64().unwrap_or(0);
    let blender_bake_call = if blender {
        let mut bakes = Vec::new();
        for k in 0..repeats.min(3) {
            say(&format!("transfer: Blender AO {}/{}", k + 1, repeats.min(3)));
            let args = [size.clone(), AO_RAYS.to_string(), front.to_string(), front.to_string(), MARGIN.to_string(), "AO".into(), distance.to_string()];
            bakes.push(blender_bake(low, &high, &theirs, &args)?);
        }
        Some(median(bakes))
    } else {
        None
    };
    let mean_abs_diff = match blender_bake_call {
        Some(_) => Some(gray_difference(&ours, &theirs)?),
        None => None,
    };
    Ok(AoBench {
        triangles: mesh.triangles() as u64,
        size: AO_SIZE,
        rays_per_texel: AO_RAYS,
        distance,
        bumpbake: Spread::of_runs(walls),
        rays_gpu,
        map_rays,
        mrays_per_s: all_rays as f64 / rays_gpu / 1e6,
        ratio_to_bake_call: blender_bake_call.map(|b| rays_gpu / b),
        blender_bake_call,
        mean_abs_diff,
    })
}

/// Mean |a − b| of two gray (or gray-in-RGB) PNGs over [0, 1], the poles' rows left out.
fn gray_difference(a: &Path, b: &Path) -> Result<f64> {
    let open = |p: &Path| -> Result<image::ImageBuffer<image::Luma<u16>, Vec<u16>>> {
        Ok(image::open(p).map_err(|e| Error::Decode { path: p.to_path_buf(), message: e.to_string() })?.to_luma16())
    };
    let (a, b) = (open(a)?, open(b)?);
    let (w, h) = a.dimensions();
    let (mut sum, mut n) = (0.0, 0usize);
    for r in h / 24..h - h / 24 {
        for c in 0..w {
            sum += (a.get_pixel(c, r).0[0] as f64 - b.get_pixel(c, r).0[0] as f64).abs() / 65535.0;
            n += 1;
        }
    }
    Ok(sum / n.max(1) as f64)
}

/// Mean and 99th percentile of the angle between two normal-map PNGs, the rows of the poles'
/// triangles (the first and last 24th) left out: each baker fills those its own way.
fn agree(a: &Path, b: &Path) -> Result<[f64; 2]> {
    let ((w, h, a), (_, _, b)) = (normals_png(a)?, normals_png(b)?);
    let mut angles: Vec<f64> = a
        .iter()
        .zip(&b)
        .enumerate()
        .filter(|(i, _)| {
            let r = (*i as u32) / w;
            r >= h / 24 && r < h - h / 24
        })
        .map(|(_, (x, y))| crate::math::normal::angle_deg(*x, *y))
        .collect();
    angles.sort_by(f64::total_cmp);
    let mean = angles.iter().sum::<f64>() / angles.len().max(1) as f64;
    Ok([mean, angles.get(angles.len().saturating_sub(1) * 99 / 100).copied().unwrap_or(f64::NAN)])
}

/// The table of `docs/transfer.md` and bench/transfer.md.
pub fn table(b: &TransferBench) -> String {
    let mut s = format!(
        "High poly to low poly on {}: `examples/sphere.obj` ({} triangles) and the displaced sphere ({} triangles, a {:.1} MB binary PLY), {}², {} sample(s), --ray-front = --ray-back = {} (1% of the high mesh's diagonal; Blender: cage_extrusion {}, max_ray_distance {}), padding/margin {MARGIN}; medians.\n\n",
        b.device,
        b.triangles[0],
        b.triangles[1],
        b.ply_bytes as f64 / 1e6,
        b.size,
        b.samples,
        b.front,
        b.front,
        b.front + b.back
    );
    s += "| baker | whole process s (min–max) | bake call s | high mesh import s | rays | M rays/s | ÷ Blender's bake call |\n|---|---|---|---|---|---|---|\n";
    s += &format!(
        "| bumpbake transfer | {:.2} ({:.2}–{:.2}) | {:.2} (ray pass, GPU) | {:.2} ({:.0} MB/s) | {} | {:.2} | {} |\n",
        b.bumpbake.median,
        b.bumpbake.min,
        b.bumpbake.max,
        b.rays_gpu,
        b.ply_bytes as f64 / 1e6 / b.ply_mb_per_s,
        b.ply_mb_per_s,
        b.rays,
        b.mrays_per_s,
        b.ratio_to_bake_call.map_or("–".into(), |r| format!("{r:.2}"))
    );
    if let Some(bl) = &b.blender {
        s += &format!(
            "| Blender {} (Cycles CPU, Selected to Active) | {:.2} ({:.2}–{:.2}) | {:.2} | {:.2} | {} | {:.2} | 1 |\n",
            bl.version,
            bl.whole.median,
            bl.whole.min,
            bl.whole.max,
            bl.bake_call,
            bl.import_high,
            b.rays,
            b.rays as f64 / bl.bake_call / 1e6
        );
    }
    s += &format!(
        "\nbumpbake's high-mesh acceleration structure: {:.1} MiB; peak resident memory {:.0} MiB.",
        b.accel_bytes as f64 / (1 << 20) as f64,
        b.peak_rss_mib
    );
    if let (Some([mean, p99]), Some([mean_o, p99_o])) = (b.agreement, b.agreement_object) {
        s += &format!(
            " The two bakers' maps (8-bit PNGs, one code up to 0.45°; the rows near the poles left out) differ by {mean_o:.3}° on average and {p99_o:.3}° at the 99th percentile in object space, {mean:.3}° and {p99:.3}° in tangent space."
        );
    }
    let a = &b.ao;
    s += &format!(
        "\n\nAmbient occlusion, the same sphere displaced at {} triangles, {}x{}, {} rays a texel (Blender: {} samples, one AO ray each), --ao-distance {} (10% of the diagonal; Blender: the world's AO distance); medians.\n\n",
        a.triangles, a.size[0], a.size[1], a.rays_per_texel, a.rays_per_texel, a.distance
    );
    s += "| baker | whole process s | bake call s | AO rays | M rays/s | ÷ Blender's bake call |\n|---|---|---|---|---|---|\n";
    s += &format!(
        "| bumpbake transfer --ao | {:.2} ({:.2}–{:.2}) | {:.2} (ray pass, GPU) | {} | {:.2} | {} |\n",
        a.bumpbake.median,
        a.bumpbake.min,
        a.bumpbake.max,
        a.rays_gpu,
        a.map_rays,
        a.mrays_per_s,
        a.ratio_to_bake_call.map_or("–".into(), |r| format!("{r:.2}"))
    );
    if let Some(bake) = a.blender_bake_call {
        s += &format!("| Blender (Cycles CPU, AO, Selected to Active) | – | {bake:.2} | {} | {:.2} | 1 |\n", a.map_rays, a.map_rays as f64 / bake / 1e6);
    }
    if let Some(d) = a.mean_abs_diff {
        s += &format!("\nThe two AO maps (8-bit) differ by {d:.4} on average (the rows near the poles left out).\n");
    }
    if let Some(r) = &b.realistic {
        s += &super::realistic::table(r);
    }
    if let Some(c) = &b.carried {
        s += &super::carried::table(c);
    }
    s
}
