//! High poly to low poly (`bumpbake transfer`, `bake/transfer/`): ray queries on lavapipe with
//! validation on, against displaced surfaces whose exact normals and heights are closed forms;
//! the mirrored-UV frame, the cage, the misses, sub-texel samples; the command line's outputs
//! and its bad inputs.

mod common;

use bumpbake::bake::transfer::{RayNormals, TangentFrame, TransferJob, Transferred};
use bumpbake::Green;
use common::meshes::{displaced_grid, grid_plane, uv_sphere, write_obj, write_ply, Write};
use common::{angle_deg, high_mesh, low_mesh, widen};

const A: f64 = 0.04;
const K: f64 = 2.0 * std::f64::consts::PI;

/// z = A sin(Kx) sin(Ky) and its exact normal.
fn bumps(x: f64, y: f64) -> (f64, [f64; 3]) {
    let z = A * (K * x).sin() * (K * y).sin();
    let (fx, fy) = (A * K * (K * x).cos() * (K * y).sin(), A * K * (K * x).sin() * (K * y).cos());
    let l = (fx * fx + fy * fy + 1.0).sqrt();
    (z, [-fx / l, -fy / l, 1.0 / l])
}

fn job(object_space: bool, samples: u32) -> TransferJob {
    TransferJob {
        front: 0.1,
        back: 0.1,
        object_space,
        green: Green::Up,
        samples,
        padding: 4,
        hits: true,
        maps: None,
        frame: TangentFrame::Mikktspace,
        ray_normals: RayNormals::Averaged,
        ignore_backfaces: true,
    }
}

/// Mean and 99th percentile of `angles`.
fn stats(mut angles: Vec<f64>) -> (f64, f64) {
    assert!(!angles.is_empty());
    angles.sort_by(f64::total_cmp);
    let mean = angles.iter().sum::<f64>() / angles.len() as f64;
    (mean, angles[(angles.len() - 1) * 99 / 100])
}

fn check_stats(what: &str, angles: Vec<f64>) {
    let n = angles.len();
    let (mean, p99) = stats(angles);
    println!("{what}: {n} texels, mean {mean:.5}°, p99 {p99:.5}° from the exact normal");
    assert!(mean <= 0.01 && p99 <= 0.1, "{what}: mean {mean}°, p99 {p99}° (targets 0.01°, 0.1°)");
}

/// Each hit texel's angle from the exact normal of the bumps at its hit, the map's normal
/// carried to object space by `to_object`.
fn plane_angles(t: &Transferred, to_object: impl Fn([f64; 3]) -> [f64; 3]) -> Vec<f64> {
    let mut angles = Vec::new();
    for i in 0..t.normals.texels.len() {
        if t.hit[i] && t.misses[i] == 0.0 {
            let [x, y, _] = t.positions[i].map(f64::from);
            angles.push(angle_deg(to_object(widen(t.normals.texels[i])), bumps(x, y).1));
        }
    }
    angles
}

#[test]
fn a_displaced_plane_transfers_its_exact_normals_and_heights_in_both_spaces() {
    let Some(mut baker) = common::ray_baker() else { return };
    let dir = tempfile::tempdir().unwrap();
    let low = low_mesh(&grid_plane(4, [0.0, 0.0], [1.0, 1.0]), dir.path());
    let high = high_mesh(&displaced_grid(512, -1.1, 1.1, bumps));
    // MikkTSpace on this plane: t = +X, w = +1, so the tangent frame is the object frame.
    assert!((low.tangents[0][0] - 1.0).abs() < 1e-6 && low.tangents[0][3] == 1.0);
    for object_space in [false, true] {
        let t = baker.transfer(128, 128, &low, None, &high, None, &job(object_space, 1)).unwrap();
        common::assert_no_validation_messages(&baker);
        assert_eq!(t.covered, 128 * 128);
        assert_eq!(t.missed, 0);
        check_stats(if object_space { "plane, object space" } else { "plane, tangent space" }, plane_angles(&t, |n| n));
        // The height is the ray's length to the hit, from p towards the cage: the bumps' z.
        let worst = (0..t.heights.len())
            .map(|i| (t.heights[i] as f64 - bumps(t.positions[i][0] as f64, t.positions[i][1] as f64).0).abs())
            .fold(0.0, f64::max);
        println!("height: worst {worst:.2e} from the closed form");
        assert!(worst <= 1e-4, "height off by {worst}");
    }
}

#[test]
fn mirrored_uvs_give_the_map_an_engine_shades_as_the_high_mesh() {
    let Some(mut baker) = common::ray_baker() else { return };
    let dir = tempfile::tempdir().unwrap();
    // u runs against +X: MikkTSpace's tangent is −X and its bitangent sign w = −1.
    let low = low_mesh(&grid_plane(4, [1.0, 0.0], [0.0, 1.0]), dir.path());
    let [tx, ty, tz, w] = low.tangents[0];
    assert!((tx + 1.0).abs() < 1e-6 && ty.abs() < 1e-6 && tz.abs() < 1e-6 && w == -1.0, "tangent {:?}", low.tangents[0]);
    let high = high_mesh(&displaced_grid(512, -1.1, 1.1, bumps));
    let t = baker.transfer(128, 128, &low, None, &high, None, &job(false, 1)).unwrap();
    common::assert_no_validation_messages(&baker);
    // An engine's MikkTSpace shading: n = x t̂ + y (w n̂ × t̂) + z n̂ with the mesh's own frame.
    let (t_hat, n_hat) = ([tx as f64, ty as f64, tz as f64], [0.0, 0.0, 1.0]);
    let b_hat = [w as f64 * (n_hat[1] * t_hat[2] - n_hat[2] * t_hat[1]), w as f64 * (n_hat[2] * t_hat[0] - n_hat[0] * t_hat[2]), 0.0];
    let shade = |n: [f64; 3]| [0, 1, 2].map(|k| n[0] * t_hat[k] + n[1] * b_hat[k] + n[2] * n_hat[k]);
    check_stats("mirrored plane, tangent space shaded with its frame", plane_angles(&t, shade));
    // Read without the mirror the map would be wrong: its X is flipped.
    let (naive, _) = stats(plane_angles(&t, |n| n));
    assert!(naive > 1.0, "the mirrored map read as unmirrored is {naive}° off: the test would not see a wrong frame");
}

#[test]
fn a_sphere_transfers_radial_normals_in_object_space() {
    let Some(mut baker) = common::ray_baker() else { return };
    let dir = tempfile::tempdir().unwrap();
    let low = low_mesh(&uv_sphere(32, 16), dir.path());
    let mut sphere = uv_sphere(768, 384);
    for p in &mut sphere.positions {
        *p = p.map(|v| v * 1.02);
    }
    let high = high_mesh(&sphere);
    let t = baker.transfer(256, 128, &low, None, &high, None, &job(true, 1)).unwrap();
    common::assert_no_validation_messages(&baker);
    assert_eq!(t.missed, 0);
    let mut angles = Vec::new();
    let mut worst_height: f64 = 0.0;
    for i in 0..t.normals.texels.len() {
        if t.hit[i] {
            let p = t.positions[i].map(f64::from);
            let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            angles.push(angle_deg(widen(t.normals.texels[i]), p.map(|v| v / r)));
            worst_height = worst_height.max((r - 1.02).abs());
        }
    }
    check_stats("sphere, object space", angles);
    // The hits lie on the high sphere (its facets' sagitta at 768 segments is 9e-6).
    assert!(worst_height < 2e-5, "hits {worst_height} off the sphere");
}

#[test]
fn samples_average_the_exact_normals_of_their_positions() {
    let Some(mut baker) = common::ray_baker() else { return };
    let dir = tempfile::tempdir().unwrap();
    let low = low_mesh(&grid_plane(2, [0.0, 0.0], [1.0, 1.0]), dir.path());
    let high = high_mesh(&displaced_grid(512, -1.1, 1.1, bumps));
    let size = 64u32;
    for samples in [4u32, 9] {
        let side = (samples as f64).sqrt() as u32;
        let t = baker.transfer(size, size, &low, None, &high, None, &job(false, samples)).unwrap();
        common::assert_no_validation_messages(&baker);
        assert_eq!(t.rays, (size * size * samples) as u64);
        let mut angles = Vec::new();
        for r in 0..size {
            for c in 0..size {
                let mut sum = [0.0; 3];
                for s in 0..samples {
                    let u = (c as f64 + ((s % side) as f64 + 0.5) / side as f64) / size as f64;
                    let v = 1.0 - (r as f64 + ((s / side) as f64 + 0.5) / side as f64) / size as f64;
                    let n = bumps(2.0 * u - 1.0, 2.0 * v - 1.0).1;
                    sum = [0, 1, 2].map(|k| sum[k] + n[k]);
                }
                angles.push(angle_deg(widen(t.normals.texels[(r * size + c) as usize]), sum));
            }
        }
        check_stats(&format!("{samples} samples, tangent space"), angles);
    }
}

#[test]
fn a_cage_aims_its_rays_as_the_front_distance_does_and_misses_are_counted() {
    let Some(mut baker) = common::ray_baker() else { return };
    let dir = tempfile::tempdir().unwrap();
    let plane = grid_plane(4, [0.0, 0.0], [1.0, 1.0]);
    let low = low_mesh(&plane, dir.path());
    let mut lifted = plane.clone();
    for p in &mut lifted.positions {
        p[2] += 0.1;
    }
    let cage = low_mesh(&lifted, dir.path());
    let high = high_mesh(&displaced_grid(256, -1.1, 1.1, bumps));
    let plain = baker.transfer(64, 64, &low, None, &high, None, &job(false, 1)).unwrap();
    let caged = baker.transfer(64, 64, &low, Some(&cage), &high, None, &TransferJob { front: 0.0, ..job(false, 1) }).unwrap();
    common::assert_no_validation_messages(&baker);
    for i in 0..plain.normals.texels.len() {
        let a = angle_deg(widen(plain.normals.texels[i]), widen(caged.normals.texels[i]));
        assert!(a < 1e-3 && (plain.heights[i] - caged.heights[i]).abs() < 1e-5, "texel {i}: {a}°");
    }

    // A high mesh over the left half only: the right half's rays miss and keep (0, 0, 1).
    let mut half = displaced_grid(256, -1.1, 1.1, bumps);
    let left: Vec<u32> =
        half.indices.chunks_exact(3).filter(|t| t.iter().all(|&i| half.positions[i as usize][0] <= 0.0)).flatten().copied().collect();
    half.indices = left;
    let half = high_mesh(&half);
    let t = baker.transfer(64, 64, &low, None, &half, None, &job(false, 1)).unwrap();
    common::assert_no_validation_messages(&baker);
    assert_eq!(t.covered, 64 * 64);
    assert!((t.missed as i64 - 64 * 32).abs() <= 64, "{} missed", t.missed);
    for i in 0..t.normals.texels.len() {
        let c = i % 64;
        if c >= 33 {
            assert_eq!(t.misses[i], 1.0);
            assert_eq!(t.normals.texels[i], [0.0, 0.0, 1.0]);
        } else if c < 31 {
            assert_eq!(t.misses[i], 0.0);
        }
    }
    // Rays that reach nothing at all are an error naming the distances.
    let far = high_mesh(&displaced_grid(8, -1.1, 1.1, |_, _| (5.0, [0.0, 0.0, 1.0])));
    let e = baker.transfer(16, 16, &low, None, &far, None, &job(false, 1)).unwrap_err();
    assert!(e.to_string().contains("every ray missed") && e.to_string().contains("0.1"), "{e}");
}

/// The command line's files: the normal map as PNG, misses, height and positions; then each
/// bad input as one line, its exit code, and nothing written.
#[test]
fn the_command_writes_its_maps_and_refuses_bad_inputs_with_one_line() {
    let Some(cli) = common::cli() else { return };
    drop(cli);
    let Some(baker) = common::ray_baker() else { return };
    drop(baker);
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let plane = grid_plane(4, [0.0, 0.0], [1.0, 1.0]);
    write_obj(&plane, &d.join("low.obj"), Write { tangents: false, ..Write::default() });
    let high = displaced_grid(128, -1.1, 1.1, bumps);
    write_ply(&high, &d.join("high.ply"), true);
    write_ply(&high, &d.join("high_no_normals.ply"), false);
    let run = |args: &[&str]| {
        let out = common::cli().unwrap().current_dir(d).arg("transfer").args(args).output().unwrap();
        (out.status.code(), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let (code, stdout, stderr) = run(&[
        "low.obj",
        "high.ply",
        "-o",
        "n.png",
        "--size",
        "64",
        "--ray-front",
        "0.1",
        "--ray-back",
        "0.1",
        "--misses",
        "m.png",
        "--height",
        "h.exr",
        "--position",
        "p.exr",
        "--samples",
        "4",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stdout.contains("4096 texels covered, 0 missed entirely"), "{stdout}");
    for f in ["n.png", "m.png", "h.exr", "p.exr"] {
        assert!(d.join(f).is_file(), "{f} not written");
    }
    let (w, h, codes) = common::read_png_codes(&d.join("n.png"));
    assert_eq!((w, h, codes.len()), (64, 64, 64 * 64 * 3));
    // --json: the counts and settings as printed, with the rays cast and the structures' sizes.
    let (code, stdout, stderr) =
        run(&["low.obj", "high.ply", "-o", "j.png", "--size", "32", "--ray-front", "0.1", "--ray-back", "0.1", "--samples", "4", "--json"]);
    assert_eq!(code, Some(0), "{stderr}");
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(json["texels"]["covered"], 32 * 32);
    assert_eq!(json["texels"]["missed"], 0);
    assert_eq!(json["rays"], 32 * 32 * 4);
    assert_eq!(json["settings"]["samples"], 4);
    assert_eq!(json["triangles"]["high"], 2 * 128 * 128);
    assert!(json["acceleration_structure_bytes"]["high"].as_u64().unwrap() > 0, "{json}");
    // Area-weighted normals where the file has none: the same map within a degree.
    let (code, _, stderr) =
        run(&["low.obj", "high_no_normals.ply", "-o", "n2.png", "--size", "64", "--ray-front", "0.1", "--ray-back", "0.1"]);
    assert_eq!(code, Some(0), "{stderr}");
    let (_, _, codes2) = common::read_png_codes(&d.join("n2.png"));
    let worst = codes.iter().zip(&codes2).map(|(&a, &b)| (a as i64 - b as i64).abs()).max().unwrap();
    assert!(worst < 65535 / 100, "area-weighted normals differ by {worst} codes");

    // Bad inputs: one line, the exit code, no output.
    let mut no_uv = plane.clone();
    no_uv.uvs.clear();
    write_obj(&no_uv, &d.join("no_uv.obj"), Write { uvs: false, tangents: false, ..Write::default() });
    let mut small_cage = plane.clone();
    small_cage.indices.truncate(small_cage.indices.len() - 3);
    write_obj(&small_cage, &d.join("cage.obj"), Write { tangents: false, ..Write::default() });
    let mut nan = high.clone();
    nan.positions[7][1] = f32::NAN;
    write_ply(&nan, &d.join("nan.ply"), true);
    let bytes = std::fs::read(d.join("high.ply")).unwrap();
    std::fs::write(d.join("cut.ply"), &bytes[..bytes.len() - 100]).unwrap();
    let header_end = bytes.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    let header = String::from_utf8(bytes[..header_end].to_vec()).unwrap();
    std::fs::write(
        d.join("badtype.ply"),
        [header.replace("property float z", "property quux z").as_bytes(), &bytes[header_end..]].concat(),
    )
    .unwrap();
    let mut past = bytes.clone();
    past[header_end + high.positions.len() * 24 + 1..][..4].copy_from_slice(&1_000_000i32.to_le_bytes());
    std::fs::write(d.join("past.ply"), past).unwrap();
    let far = displaced_grid(8, 10.0, 12.0, |_, _| (0.0, [0.0, 0.0, 1.0]));
    write_ply(&far, &d.join("far.ply"), true);
    let base = ["-o", "out.png", "--size", "32"];
    let cases: Vec<(Vec<&str>, i32, &str, bool)> = vec![
        (vec!["no_uv.obj", "high.ply"], 1, "no texture coordinates", false),
        (vec!["low.obj", "high.ply", "--cage", "cage.obj"], 1, "the cage has", false),
        (vec!["low.obj", "nan.ply"], 1, "NaN or infinite position", false),
        (vec!["low.obj", "cut.ply"], 1, "truncated", false),
        (vec!["low.obj", "badtype.ply"], 1, "unknown type 'quux'", false),
        (vec!["low.obj", "past.ply"], 1, "past the", false),
        (vec!["low.obj", "high.ply", "--ray-front", "-1"], 2, "below 0", true),
        (vec!["low.obj", "high.ply", "--ray-back", "nan"], 2, "not finite", true),
        (vec!["low.obj", "high.ply", "--ray-front", "0", "--ray-back", "0"], 2, "both 0", true),
        (vec!["low.obj", "high.ply", "--samples", "5"], 2, "use 1, 4, 9, 16 or 64", true),
        (vec!["low.obj", "far.ply"], 2, "do not overlap", false),
    ];
    // A flag at fault may point at --help; an input at fault is the one line alone.
    for (args, want, says, flag) in cases {
        let all: Vec<&str> = args.iter().chain(base.iter()).copied().collect();
        let (code, _, stderr) = run(&all);
        let pointer = |l: &str| flag && l.starts_with("For more information");
        let lines: Vec<&str> = stderr.lines().filter(|l| !l.is_empty() && !pointer(l)).collect();
        assert_eq!(code, Some(want), "{args:?}: {stderr}");
        assert_eq!(lines.len(), 1, "{args:?}: not one line: {stderr}");
        assert!(stderr.contains(says), "{args:?} should say '{says}': {stderr}");
        assert!(!d.join("out.png").exists(), "{args:?} wrote a file");
    }
    let (code, _, stderr) = run(&["low.obj", "high.ply", "-o", "out.png", "--size", "0"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(!d.join("out.png").exists());
}

/// `--match name`: each low part sees only its own high part. Here a flat high part b_high lies
/// in front of the whole low mesh, so without matching every ray stops on it; with matching,
/// part a_low's rays pass through it to a_high's bumps.
#[test]
fn name_matching_gives_each_low_part_its_own_high_part() {
    let Some(_) = common::ray_baker() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Two quads: a_low over x in [-1, 0] (u in [0, 1/2]), b_low over x in [0, 1].
    let mut obj = String::new();
    for (k, (x0, x1)) in [(-1.0f32, 0.0f32), (0.0, 1.0)].into_iter().enumerate() {
        obj += &format!("o {}_low\n", ["a", "b"][k]);
        for (x, y) in [(x0, -1.0f32), (x1, -1.0), (x1, 1.0), (x0, 1.0)] {
            obj += &format!("v {x} {y} 0\nvt {} {}\nvn 0 0 1\n", (x + 1.0) / 2.0, (y + 1.0) / 2.0);
        }
        let b = 4 * k + 1;
        obj += &format!("f {0}/{0}/{0} {1}/{1}/{1} {2}/{2}/{2}\nf {0}/{0}/{0} {2}/{2}/{2} {3}/{3}/{3}\n", b, b + 1, b + 2, b + 3);
    }
    std::fs::write(d.join("low.obj"), obj).unwrap();
    write_ply(&displaced_grid(256, -1.1, 1.1, bumps), &d.join("a_high.ply"), true);
    write_ply(&displaced_grid(8, -1.1, 1.1, |_, _| (0.06, [0.0, 0.0, 1.0])), &d.join("b_high.ply"), true);
    let run = |extra: &[&str], out: &str| {
        let mut cmd = common::cli().unwrap();
        cmd.current_dir(d).args(["transfer", "low.obj", "--high", "a_high.ply", "--high", "b_high.ply", "-o", out, "--size", "64"]);
        cmd.args(["--ray-front", "0.1", "--ray-back", "0.1", "--space", "object", "--depth", "f32", "--position", "p.exr"]).args(extra);
        let o = cmd.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        bumpbake::io::load_normal_map(&d.join(out)).unwrap().0
    };
    let (plain, matched) = (run(&[], "plain.exr"), run(&["--match", "name"], "matched.exr"));
    let mut bumped = 0;
    for r in 0..64 {
        for c in 0..64 {
            let i = r * 64 + c;
            // Without matching every texel sees the flat part first.
            assert!(angle_deg(widen(plain.texels[i]), [0.0, 0.0, 1.0]) < 0.01, "texel {c},{r} of the unmatched bake");
            let (x, y) = ((c as f64 + 0.5) / 32.0 - 1.0, 1.0 - (r as f64 + 0.5) / 32.0);
            let want = if c < 32 { bumps(x, y).1 } else { [0.0, 0.0, 1.0] };
            let a = angle_deg(widen(matched.texels[i]), want);
            assert!(a < 0.05, "texel {c},{r}: {a}° from its own part's normal");
            bumped += (c < 32 && angle_deg(want, [0.0, 0.0, 1.0]) > 1.0) as usize;
        }
    }
    assert!(bumped > 500, "only {bumped} texels tell the parts apart");
    // A low part without a high one is the error, naming it and what there is.
    let o = common::cli()
        .unwrap()
        .current_dir(d)
        .args(["transfer", "low.obj", "--high", "a_high.ply", "--match", "name", "-o", "x.png"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("'b_low'") && stderr.contains("'a_high'") && !d.join("x.png").exists(), "{stderr}");
}

/// The transfer's textures are the mesh bake's: a BC5 DDS with its whole chain, whose level 0
/// (decoded by bcdec, which tests/textures.rs holds to nvdecompress) is the EXR's map within
/// BC5's error, and the roughness chain; the settings that need a texture are refused without one.
#[test]
fn the_transfer_writes_dds_and_ktx2_with_their_chains_and_roughness() {
    let Some(_) = common::cli() else { return };
    let Some(baker) = common::ray_baker() else { return };
    drop(baker);
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_obj(&grid_plane(4, [0.0, 0.0], [1.0, 1.0]), &d.join("low.obj"), Write { tangents: false, ..Write::default() });
    write_ply(&displaced_grid(128, -1.1, 1.1, bumps), &d.join("high.ply"), true);
    let run =
        |args: &[&str]| common::cli().unwrap().current_dir(d).arg("transfer").args(["low.obj", "high.ply"]).args(args).output().unwrap();
    let out = run(&[
        "--size",
        "64x32",
        "-o",
        "n.exr",
        "-o",
        "n.dds",
        "-o",
        "n.ktx2",
        "--roughness",
        "r.exr",
        "--ray-front",
        "0.1",
        "--ray-back",
        "0.1",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (exact, _) = bumpbake::io::load_normal_map(&d.join("n.exr")).unwrap();
    let dds = ddsfile::Dds::read(std::fs::File::open(d.join("n.dds")).unwrap()).unwrap();
    assert_eq!((dds.get_width(), dds.get_height(), dds.get_num_mipmap_levels()), (64, 32, 7));
    assert_eq!(dds.get_dxgi_format(), Some(ddsfile::DxgiFormat::BC5_UNorm));
    let level0 = &dds.get_data(0).unwrap()[..16 * 16 * 8];
    let decoded = bumpbake::report::bc::decode_bc5(level0, 64, 32, false);
    let mean = decoded.iter().zip(&exact.texels).map(|(a, b)| angle_deg(*a, widen(*b))).sum::<f64>() / decoded.len() as f64;
    assert!(mean < 0.5, "BC5 level 0 is {mean}° from the EXR");
    let ktx = std::fs::read(d.join("n.ktx2")).unwrap();
    let reader = ktx2::Reader::new(&ktx).unwrap();
    assert_eq!((reader.header().pixel_width, reader.header().level_count), (64, 7));
    let rough = exr::prelude::read_all_flat_layers_from_file(d.join("r.exr")).unwrap();
    assert_eq!(rough.layer_data[0].size.x(), 64);
    // Without a texture output the texture settings are refused, in the bake's words.
    let out = run(&["--size", "16", "-o", "x.png", "--mips", "3"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("--mips: goes with a .dds or .ktx2 output"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!d.join("x.png").exists());
}

/// A scene job with `mesh` and `high` (no `input`) is a transfer: it writes the bytes the
/// command writes with the same settings, is skipped while the meshes and settings are as
/// they were, and runs again when the high mesh's bytes change.
#[test]
fn a_scene_transfer_job_writes_what_the_command_writes_and_is_skipped_when_up_to_date() {
    let Some(_) = common::cli() else { return };
    let Some(baker) = common::ray_baker() else { return };
    drop(baker);
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_obj(&grid_plane(4, [0.0, 0.0], [1.0, 1.0]), &d.join("low.obj"), Write { tangents: false, ..Write::default() });
    write_ply(&displaced_grid(96, -1.1, 1.1, bumps), &d.join("high.ply"), true);
    let flags = ["--size", "48", "--samples", "4", "--ray-front", "0.1", "--ray-back", "0.1", "--bits", "8"];
    let mut args = vec!["transfer", "low.obj", "high.ply", "-o", "n.png", "-o", "n.dds", "--misses", "m.png", "--height", "h.exr"];
    args.extend(flags);
    args.extend([
        "--ao",
        "a.png",
        "--ao-rays",
        "8",
        "--thickness",
        "t.exr",
        "--bent-normals",
        "b.png",
        "--pack",
        "o.ktx2=r:ao,g:thickness,b:0",
    ]);
    let out = common::cli().unwrap().current_dir(d).args(&args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let scene = "[defaults]\noutput_dir = \"out\"\nsamples = 4\nkernel = \"sobel\"\n\n[[job]]\nmesh = \"low.obj\"\nhigh = \"high.ply\"\n\
                 size = 48\nray_front = 0.1\nray_back = 0.1\nbits = 8\noutputs = [\"normal_png\", \"normal_dds\"]\n\
                 misses = \"{stem}_m.png\"\nheight = \"{stem}_h.exr\"\n\
                 ao = \"{stem}_a.png\"\nao_rays = 8\nthickness = \"{stem}_t.exr\"\nbent_normals = \"{stem}_b.png\"\n\
                 pack = [\"{stem}_o.ktx2=r:ao,g:thickness,b:0\"]\n";
    std::fs::write(d.join("s.toml"), scene).unwrap();
    let batch = |extra: &[&str]| {
        let out = common::cli().unwrap().current_dir(d).args(["batch", "s.toml", "--json", "r.json"]).args(extra).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.join("r.json")).unwrap()).unwrap();
        report["jobs"][0]["status"].as_str().unwrap().to_string()
    };
    assert_eq!(batch(&[]), "baked");
    for (cli, scene) in [
        ("n.png", "low_n.png"),
        ("n.dds", "low_n.dds"),
        ("m.png", "low_m.png"),
        ("h.exr", "low_h.exr"),
        ("a.png", "low_a.png"),
        ("t.exr", "low_t.exr"),
        ("b.png", "low_b.png"),
        ("o.ktx2", "low_o.ktx2"),
    ] {
        assert_eq!(std::fs::read(d.join(cli)).unwrap(), std::fs::read(d.join("out").join(scene)).unwrap(), "{scene} differs from {cli}");
    }
    assert_eq!(batch(&[]), "skipped");
    let mut bytes = std::fs::read(d.join("high.ply")).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 1;
    std::fs::write(d.join("high.ply"), bytes).unwrap();
    assert_eq!(batch(&["--dry-run"]), "baked");
    // A bake's setting in the job's own table is refused, naming it.
    std::fs::write(d.join("bad.toml"), "[[job]]\nmesh = \"low.obj\"\nhigh = \"high.ply\"\nkernel = \"sobel\"\n").unwrap();
    let out = common::cli().unwrap().current_dir(d).args(["batch", "bad.toml"]).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("kernel") && stderr.contains("not a setting of a transfer job"), "{stderr}");
}
