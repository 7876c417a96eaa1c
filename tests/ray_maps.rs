//! The maps a transfer casts from its hits on the high mesh (AO, bent normals, thickness:
//! `bake/transfer/`, `glsl/transfer.comp`), on lavapipe's ray queries with validation on, against
//! scenes whose answers are closed forms: a plane beside a wall of known height and distance, a
//! slab of known thickness, an open sheet; the parts AO sees, the samples sharing the rays, a
//! re-bake's bytes; the command's files and its bad inputs.

mod common;

use bumpbake::bake::transfer::{RayMaps, RayNormals, TangentFrame, TransferJob, Transferred};
use bumpbake::math::mesh::transfer::HighMesh;
use bumpbake::math::mesh::Mesh;
use bumpbake::Green;
use common::meshes::{grid_plane, push_quad, write_obj, write_ply, TestMesh, Write};
use std::path::Path;

/// The wall: at x = WALL, facing −x, WALL_H tall and ±WALL_L long (long enough that its ends
/// change no texel's AO by 1e-5).
const WALL: f64 = 1.25;
const WALL_H: f64 = 1.0;
const WALL_L: f64 = 20.0;

fn low_plane(dir: &Path) -> Mesh {
    let path = dir.join("low.obj");
    write_obj(&grid_plane(4, [0.0, 0.0], [1.0, 1.0]), &path, Write { tangents: false, ..Write::default() });
    bumpbake::io::load_mesh(&path).unwrap().mesh
}

fn quad(m: &mut TestMesh, p: [[f64; 3]; 4], n: [f32; 3]) {
    push_quad(m, p.map(|v| v.map(|c| c as f32)), [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], n, [1.0, 0.0, 0.0, 1.0]);
}

/// The ground under the low plane, z = 0 over [−1.1, 1.1]², its normal +z (triangles 0 and
/// 1), and the wall (triangles 2 and 3).
fn ground_and_wall() -> TestMesh {
    let mut m = TestMesh::default();
    quad(&mut m, [[-1.1, -1.1, 0.0], [1.1, -1.1, 0.0], [1.1, 1.1, 0.0], [-1.1, 1.1, 0.0]], [0.0, 0.0, 1.0]);
    let (x, h, l) = (WALL, WALL_H, WALL_L);
    quad(&mut m, [[x, -l, 0.0], [x, l, 0.0], [x, l, h], [x, -l, h]], [-1.0, 0.0, 0.0]);
    m
}

/// `m` as a high mesh of the given parts (name, triangles).
fn high(m: &TestMesh, parts: &[(&str, u32)]) -> HighMesh {
    let mut first = 0;
    let parts = parts
        .iter()
        .map(|&(name, n)| {
            first += n;
            (name.to_string(), first - n..first)
        })
        .collect();
    HighMesh {
        positions: m.positions.clone(),
        normals: m.normals.clone(),
        indices: m.indices.clone(),
        generated_normals: false,
        parts,
        ..HighMesh::default()
    }
}

fn maps(rays: u32, ao: bool, thickness: bool) -> RayMaps {
    RayMaps { rays, ao, thickness, ao_distance: 1000.0, all_parts: false, thickness_distance: 0.3, offset: 1e-4, reach: 100.0 }
}

fn job(samples: u32, m: RayMaps) -> TransferJob {
    TransferJob {
        front: 0.1,
        back: 0.1,
        object_space: false,
        green: Green::Up,
        samples,
        padding: 4,
        hits: true,
        maps: Some(m),
        frame: TangentFrame::Mikktspace,
        ray_normals: RayNormals::Averaged,
        ignore_backfaces: true,
    }
}

/// The cosine-weighted unoccluded fraction at distance `d` from an infinitely long wall of
/// height `h`: the sky runs from the horizon behind to the wall's top, (1 + sin β)/2 with
/// sin β = d/√(d² + h²).
fn wall_ao(d: f64, h: f64) -> f64 {
    (1.0 + d / (d * d + h * h).sqrt()) / 2.0
}

/// The bent normal at distance `d` from the wall as built (finite length), by a 400×400
/// midpoint rule over the cosine-weighted hemisphere: the mean unoccluded direction, unit.
fn wall_bent(d: f64) -> [f64; 3] {
    let m = 400;
    let mut sum = [0.0; 3];
    for i in 0..m {
        for j in 0..m {
            let (u1, u2) = ((i as f64 + 0.5) / m as f64, (j as f64 + 0.5) / m as f64);
            let (r, phi) = (u1.sqrt(), std::f64::consts::TAU * u2);
            let w = [r * phi.cos(), r * phi.sin(), (1.0 - u1).sqrt()];
            let blocked = w[0] > 0.0 && {
                let t = d / w[0];
                t * w[2] <= WALL_H && (t * w[1]).abs() <= WALL_L
            };
            if !blocked {
                for (s, v) in sum.iter_mut().zip(w) {
                    *s += v;
                }
            }
        }
    }
    let l = (sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2]).sqrt();
    sum.map(|v| v / l)
}

/// Per column of a 64² map: the mean AO and the exact AO at its texels' hits.
fn columns(t: &Transferred, exact: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    let w = t.normals.width as usize;
    let mut cols = vec![(0.0, 0.0, 0usize); w];
    for (i, &ao) in t.ao.iter().enumerate() {
        let c = &mut cols[i % w];
        c.0 += ao as f64;
        c.1 += exact(t.positions[i][0] as f64);
        c.2 += 1;
    }
    cols.into_iter().map(|(a, e, n)| (a / n as f64, e / n as f64)).collect()
}

#[test]
fn ao_beside_a_wall_is_the_closed_form_with_less_noise_than_independent_rays() {
    let Some(mut baker) = common::ray_baker() else { return };
    let dir = tempfile::tempdir().unwrap();
    let low = low_plane(dir.path());
    let high = high(&ground_and_wall(), &[("high", 4)]);
    let rays = 64;
    let t = baker.transfer(64, 64, &low, None, &high, None, &job(1, maps(rays, true, false))).unwrap();
    common::assert_no_validation_messages(&baker);
    assert_eq!((t.covered, t.missed, t.ao.len(), t.bent.len()), (4096, 0, 4096, 4096));
    assert!(t.thickness.is_empty());
    assert_eq!(t.map_rays, 4096 * rays as u64);

    // Column means within 0.01 of (1 + d/√(d² + H²))/2.
    let exact = |x: f64| wall_ao(WALL - x, WALL_H);
    let cols = columns(&t, exact);
    let worst = cols.iter().map(|(a, e)| (a - e).abs()).fold(0.0, f64::max);
    println!("AO beside the wall: column means within {worst:.5} of the closed form ({:.3} to {:.3})", cols[0].1, cols[63].1);
    assert!(worst <= 0.01, "a column mean is {worst} from the closed form");
    assert!(cols[63].1 < 0.65 && cols[0].1 > 0.95, "the wall should span AO 0.65 to 0.95: {:?}", (cols[0], cols[63]));

    // Per texel: the RMS error no worse than independent sampling's √(AO(1 − AO)/N).
    let (mut err, mut indep) = (0.0, 0.0);
    for (i, &ao) in t.ao.iter().enumerate() {
        let e = exact(t.positions[i][0] as f64);
        err += (ao as f64 - e).powi(2);
        indep += e * (1.0 - e) / rays as f64;
    }
    let (err, indep) = ((err / 4096.0).sqrt(), (indep / 4096.0).sqrt());
    println!("AO per-texel RMS error {err:.5}, independent sampling's {indep:.5} (ratio {:.3})", err / indep);
    assert!(err <= indep, "per-texel RMS {err} is worse than independent sampling's {indep}");

    // Bent normals: tangent space is the object frame on this plane; each column's mean
    // direction within 1° of the integral, tilted away from the wall.
    for c in (0..64).step_by(9) {
        let mut sum = [0.0; 3];
        let mut x = 0.0;
        for r in 0..64 {
            let i = r * 64 + c;
            for (s, v) in sum.iter_mut().zip(t.bent[i]) {
                *s += v as f64;
            }
            x += t.positions[i][0] as f64 / 64.0;
        }
        let want = wall_bent(WALL - x);
        let a = common::angle_deg(sum, want);
        println!("bent normal, column {c}: {a:.3}° from the integral {want:.4?}");
        assert!(a < 1.0, "column {c}: bent normal {a}° from {want:?}");
        assert!(want[0] < -0.01, "the integral should tilt away from the wall: {want:?}");
    }

    // A re-bake gives the same values, bit for bit.
    let again = baker.transfer(64, 64, &low, None, &high, None, &job(1, maps(rays, true, false))).unwrap();
    assert!(again.ao.iter().zip(&t.ao).all(|(a, b)| a.to_bits() == b.to_bits()), "a re-bake changed the AO");
    assert!(again.bent == t.bent, "a re-bake changed the bent normals");
}

#[test]
fn the_samples_share_the_rays_and_ao_sees_its_own_part_unless_told_all() {
    let Some(mut baker) = common::ray_baker() else { return };
    let dir = tempfile::tempdir().unwrap();
    let low = low_plane(dir.path());
    let high = high(&ground_and_wall(), &[("ground", 2), ("wall", 2)]);
    let sees = vec![0u32; low.triangles()];
    // Four samples a texel share 64 rays: 64 a texel, not 256.
    let own = baker.transfer(64, 64, &low, None, &high, Some(&sees), &job(4, maps(64, true, false))).unwrap();
    common::assert_no_validation_messages(&baker);
    assert_eq!(own.map_rays, 4096 * 64);
    // The texel's own part (the ground) occludes none of its rays.
    assert!(own.ao.iter().all(|&a| a == 1.0), "the ground alone occludes nothing");
    // In the open the bent normal is the high normal, up to the lattice's noise (independent
    // rays would leave a mean of 6.7°: a lateral error of √(1/4/64) an axis against z's 2/3).
    let mut up: Vec<f64> = own.bent.iter().map(|b| common::angle_deg(common::widen(*b), [0.0, 0.0, 1.0])).collect();
    up.sort_by(f64::total_cmp);
    let mean = up.iter().sum::<f64>() / up.len() as f64;
    println!("bent normals in the open: mean {mean:.4}°, worst {:.4}° from the high normal", up[up.len() - 1]);
    assert!(mean < 2.0 && up[up.len() - 1] < 4.0, "in the open the bent normal is the high normal: mean {mean}°");
    // --ao-scope all: the wall, another part, occludes as in the single mesh.
    let all =
        baker.transfer(64, 64, &low, None, &high, Some(&sees), &job(4, RayMaps { all_parts: true, ..maps(64, true, false) })).unwrap();
    common::assert_no_validation_messages(&baker);
    let worst = columns(&all, |x| wall_ao(WALL - x, WALL_H)).iter().map(|(a, e)| (a - e).abs()).fold(0.0, f64::max);
    println!("AO of every part, 4 samples: column means within {worst:.5}");
    assert!(worst <= 0.01, "{worst}");
}

/// A closed box [−20, 20]² × [−t, 0], its normals outward; `bottom` false leaves it open below.
fn slab(t: f64, bottom: bool) -> TestMesh {
    slab_of(20.0, t, bottom)
}

/// A box [−l, l]² × [−t, 0].
fn slab_of(l: f64, t: f64, bottom: bool) -> TestMesh {
    let mut m = TestMesh::default();
    quad(&mut m, [[-l, -l, 0.0], [l, -l, 0.0], [l, l, 0.0], [-l, l, 0.0]], [0.0, 0.0, 1.0]);
    if bottom {
        quad(&mut m, [[-l, -l, -t], [-l, l, -t], [l, l, -t], [l, -l, -t]], [0.0, 0.0, -1.0]);
        quad(&mut m, [[-l, -l, -t], [l, -l, -t], [l, -l, 0.0], [-l, -l, 0.0]], [0.0, -1.0, 0.0]);
        quad(&mut m, [[l, l, -t], [-l, l, -t], [-l, l, 0.0], [l, l, 0.0]], [0.0, 1.0, 0.0]);
        quad(&mut m, [[l, -l, -t], [l, l, -t], [l, l, 0.0], [l, -l, 0.0]], [1.0, 0.0, 0.0]);
        quad(&mut m, [[-l, l, -t], [-l, -l, -t], [-l, -l, 0.0], [-l, l, 0.0]], [-1.0, 0.0, 0.0]);
    }
    m
}

/// The rays start off the hit by 1e-5 of the scene's diagonal, along −n: on a thin slab in a
/// large scene that offset is a good part of the thickness, and it is not the ray's to add back.
#[test]
fn a_thin_slab_in_a_large_scene_keeps_its_thickness() {
    let Some(mut baker) = common::ray_baker() else { return };
    let dir = tempfile::tempdir().unwrap();
    let low = low_plane(dir.path());
    let (t, d, l) = (0.05, 1.0, 36.0);
    let slab = slab_of(l, t, true);
    let high = high(&slab, &[("slab", (slab.indices.len() / 3) as u32)]);
    let diagonal = high.bounds().1 - high.bounds().0;
    let diagonal = diagonal.length();
    assert!(diagonal >= 1000.0 * t, "the scene is {diagonal} across");
    // The offset the command gives a scene of this size (math::mesh::transfer::RELATIVE_OFFSET).
    let offset = (bumpbake::math::mesh::transfer::RELATIVE_OFFSET * diagonal) as f32;
    let m = RayMaps { thickness_distance: d as f32, offset, ..maps(64, false, true) };
    let got = baker.transfer(64, 64, &low, None, &high, None, &job(1, m)).unwrap();
    common::assert_no_validation_messages(&baker);
    let mean = got.thickness.iter().map(|&v| v as f64).sum::<f64>() / got.thickness.len() as f64;
    let want = 2.0 * t - t * t / d;
    println!(
        "slab {t} thick in a scene {diagonal:.1} across (offset {offset:.2e}): mean {mean:.6}, 2t - t²/D = {want:.6} ({:+.3}%)",
        100.0 * (mean / want - 1.0)
    );
    assert!((mean / want - 1.0).abs() < 0.002, "mean thickness {mean}, want {want}");
}

#[test]
fn the_thickness_of_a_slab_is_2t_minus_t_squared_over_d_and_an_open_sheet_counts_d() {
    let Some(mut baker) = common::ray_baker() else { return };
    let dir = tempfile::tempdir().unwrap();
    let low = low_plane(dir.path());
    let (t, d) = (0.1, 0.3);
    let box_ = slab(t, true);
    let high_box = high(&box_, &[("slab", (box_.indices.len() / 3) as u32)]);
    let got = baker.transfer(64, 64, &low, None, &high_box, None, &job(1, maps(64, false, true))).unwrap();
    common::assert_no_validation_messages(&baker);
    assert!(got.ao.is_empty() && got.bent.is_empty());
    assert_eq!((got.thickness.len(), got.escaped), (4096, 0));
    let mean = got.thickness.iter().map(|&v| v as f64).sum::<f64>() / 4096.0;
    let want = 2.0 * t - t * t / d;
    println!("slab of thickness {t}, D {d}: mean {mean:.6}, 2t - t²/D = {want:.6} ({:+.3}%)", 100.0 * (mean / want - 1.0));
    assert!((mean / want - 1.0).abs() < 0.01, "mean thickness {mean}, want {want}");
    assert!(got.thickness.iter().all(|&v| v > 0.0 && v as f64 <= d + 1e-6), "every texel in (0, D]");
    // An open sheet: every ray leaves; each counts D, and is counted.
    let sheet = slab(t, false);
    let high_sheet = high(&sheet, &[("sheet", 2)]);
    let open = baker.transfer(64, 64, &low, None, &high_sheet, None, &job(1, maps(16, false, true))).unwrap();
    common::assert_no_validation_messages(&baker);
    assert_eq!(open.escaped, 4096 * 16);
    assert!(open.thickness.iter().all(|&v| (v as f64 - d).abs() < 1e-6), "an open sheet's thickness is D");
}

#[test]
fn the_command_writes_ao_thickness_and_bent_normals_the_same_bytes_twice_and_refuses_bad_inputs() {
    let Some(_) = common::ray_baker() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_obj(&grid_plane(4, [0.0, 0.0], [1.0, 1.0]), &d.join("low.obj"), Write { tangents: false, ..Write::default() });
    write_ply(&ground_and_wall(), &d.join("wall.ply"), true);
    write_ply(&slab(0.1, false), &d.join("sheet.ply"), true);
    let run = |args: &[&str]| {
        let out = common::cli().unwrap().current_dir(d).arg("transfer").args(args).output().unwrap();
        (out.status.code(), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let base = ["low.obj", "wall.ply", "-o", "n.png", "--size", "32", "--ray-front", "0.1", "--ray-back", "0.1", "--samples", "4"];
    let maps = ["--ao", "ao.png", "--ao-rays", "32", "--ao-distance", "1000", "--bent-normals", "bent.png", "--thickness", "t.exr"];
    let all: Vec<&str> = base.iter().chain(&maps).copied().collect();
    let (code, stdout, stderr) = run(&all);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stdout.contains("ao.png (--ao-distance 1000)") && stdout.contains("32 ray(s) a texel"), "{stdout}");
    let bytes: Vec<Vec<u8>> = ["ao.png", "bent.png", "t.exr"].iter().map(|f| std::fs::read(d.join(f)).unwrap()).collect();
    // 16-bit gray AO: the closed form's column means within 0.01, read by the png crate.
    let (w, h, codes) = common::read_png_of(&d.join("ao.png"), png::ColorType::Grayscale);
    assert_eq!((w, h, codes.len()), (32, 32, 32 * 32));
    for c in 0..32 {
        let mean = (0..32).map(|r| codes[r * 32 + c] as f64 / 65535.0).sum::<f64>() / 32.0;
        let want = wall_ao(WALL - ((c as f64 + 0.5) / 16.0 - 1.0), WALL_H);
        assert!((mean - want).abs() < 0.01, "column {c}: {mean} against {want}");
    }
    // A re-bake writes the same bytes.
    let (code, _, stderr) = run(&all);
    assert_eq!(code, Some(0), "{stderr}");
    for (f, b) in ["ao.png", "bent.png", "t.exr"].iter().zip(&bytes) {
        assert!(std::fs::read(d.join(f)).unwrap() == *b, "{f} changed on a re-bake");
    }
    // --json counts the map rays: 32 a texel whatever the samples.
    let (code, stdout, stderr) = run(&[&all[..], &["--json"]].concat());
    assert_eq!(code, Some(0), "{stderr}");
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(json["map_rays"], 32 * 32 * 32);
    // A pack takes the AO and the thickness over [0, D] as their own files hold them.
    write_ply(&slab(0.1, true), &d.join("slab.ply"), true);
    let (code, _, stderr) = run(&[
        "low.obj",
        "slab.ply",
        "-o",
        "pn.png",
        "--size",
        "32",
        "--ray-front",
        "0.1",
        "--ray-back",
        "0.1",
        "--ao",
        "pa.png",
        "--ao-rays",
        "32",
        "--thickness",
        "pt.png",
        "--thickness-distance",
        "0.3",
        "--pack",
        "p.png=r:ao,g:thickness,b:0.5",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let (_, _, pack) = common::read_png_codes(&d.join("p.png"));
    let (_, _, ao) = common::read_png_of(&d.join("pa.png"), png::ColorType::Grayscale);
    let (_, _, thick) = common::read_png_of(&d.join("pt.png"), png::ColorType::Grayscale);
    for i in 0..32 * 32 {
        assert_eq!(pack[3 * i], ao[i], "texel {i}: the pack's R is the AO");
        assert!((pack[3 * i + 1] as i32 - thick[i] as i32).abs() <= 1, "texel {i}: the pack's G is the thickness");
        assert_eq!(pack[3 * i + 2], 32768, "texel {i}: B is 0.5");
    }
    let mean = thick.iter().map(|&t| t as f64 / 65535.0).sum::<f64>() / thick.len() as f64;
    assert!((mean - (0.2 - 0.01 / 0.3) / 0.3).abs() < 0.01, "the slab's thickness over [0, D]: {mean}");
    // A pack of what a transfer does not make is refused.
    let (code, _, stderr) = run(&["low.obj", "wall.ply", "-o", "out.png", "--pack", "out_p.png=r:height,g:0,b:0"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("not height") && !d.join("out.png").exists() && !d.join("out_p.png").exists(), "{stderr}");
    // An open mesh is no error: a warning says how many thickness rays left it.
    let (code, _, stderr) = run(&["low.obj", "sheet.ply", "-o", "s.png", "--size", "16", "--thickness", "s.png.exr", "--ao-rays", "8"]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stderr.contains("warning: 2048 of 2048 thickness ray(s) left the high mesh"), "{stderr}");

    // Bad inputs: one line, exit 2, nothing written.
    let out = ["-o", "out.png", "--ao", "out_ao.png"];
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--ao-rays", "0"], "0 rays: use 1…4096"),
        (vec!["--ao-rays", "4097"], "4097 rays: use 1…4096"),
        (vec!["--ao-distance", "0"], "a distance is more than 0"),
        (vec!["--ao-distance", "-1"], "a distance is more than 0"),
        (vec!["--ao-distance", "nan"], "not finite"),
        (vec!["--thickness-distance", "0", "--thickness", "out_t.exr"], "a distance is more than 0"),
        (vec!["--thickness", "out_t.tif"], "write .png or .exr"),
    ];
    for (args, says) in cases {
        let all: Vec<&str> = ["low.obj", "wall.ply", "--size", "16"].iter().chain(&out).chain(&args).copied().collect();
        let (code, _, stderr) = run(&all);
        let lines: Vec<&str> = stderr.lines().filter(|l| !l.is_empty() && !l.starts_with("For more information")).collect();
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert_eq!(lines.len(), 1, "{args:?}: not one line: {stderr}");
        assert!(stderr.contains(says), "{args:?} should say '{says}': {stderr}");
        for f in ["out.png", "out_ao.png", "out_t.exr"] {
            assert!(!d.join(f).exists(), "{args:?} wrote {f}");
        }
    }
    // The map settings without a map.
    let (code, _, stderr) = run(&["low.obj", "wall.ply", "-o", "out.png", "--ao-rays", "8"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("goes with --ao, --thickness, --bent-normals or a pack") && !d.join("out.png").exists(), "{stderr}");
}
