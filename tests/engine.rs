//! Bakes that shade right in an engine (`bumpbake transfer` on lavapipe, validation on): a
//! tangent map each engine's decode turns back into the high normal exactly, on a coarse curved
//! low mesh with skewed UVs and a mirrored island; a hard-edged cube whose rays do not part at
//! its edges; back faces skipped; and the one-line errors of the new flags.

mod common;

use bumpbake::bake::transfer::{RayNormals, TangentFrame, TransferJob, Transferred};
use bumpbake::math::mesh::frames::{decode, shading_frame};
use bumpbake::math::mesh::transfer::HighMesh;
use bumpbake::math::mesh::uv_raster::{barycentric, rasterize, Coverage};
use bumpbake::math::mesh::{texel_corners, Mesh};
use bumpbake::{Green, Wrap};
use common::meshes::{grid_patch as patch, rounded_box, write_obj, write_ply, TestMesh, Write};
use common::{high_mesh, low_mesh};
use glam::{DVec2, DVec3};
use std::path::Path;

fn job(object_space: bool, frame: TangentFrame) -> TransferJob {
    TransferJob {
        front: 0.1,
        back: 0.1,
        object_space,
        green: Green::Up,
        samples: 1,
        padding: 2,
        hits: true,
        maps: None,
        frame,
        ray_normals: RayNormals::Averaged,
        ignore_backfaces: true,
    }
}

/// The cylinder x = r sin θ, z = r cos θ around +Y: (position, outward normal).
fn cylinder(theta: f64, y: f64, r: f64) -> ([f64; 3], [f64; 3]) {
    ([r * theta.sin(), y, r * theta.cos()], [theta.sin(), 0.0, theta.cos()])
}

/// Two coarse islands of a unit cylinder: the front (4×3 quads over 1.6 rad) with UVs sheared
/// along u, and the back mapped mirrored (u runs against θ), sheared the other way.
fn curved_low() -> TestMesh {
    let mut m = TestMesh::default();
    patch(&mut m, 4, 3, |s, t| {
        let (p, n) = cylinder(-0.8 + 1.6 * s, -1.0 + 2.0 * t, 1.0);
        (p, n, [0.05 + 0.32 * s + 0.12 * t, 0.05 + 0.9 * t])
    });
    patch(&mut m, 4, 3, |s, t| {
        let (p, n) = cylinder(std::f64::consts::PI - 0.8 + 1.6 * s, -1.0 + 2.0 * t, 1.0);
        (p, n, [0.95 - 0.32 * s - 0.05 * (1.0 - t), 0.05 + 0.9 * t])
    });
    m
}

/// The bumpy cylinder r = 1 + 0.02 sin(5θ) sin(4y), dense, its normals from its triangles.
fn bumpy_cylinder() -> HighMesh {
    let mut m = TestMesh::default();
    let r = |theta: f64, y: f64| 1.0 + 0.02 * (5.0 * theta).sin() * (4.0 * y).sin();
    patch(&mut m, 360, 120, |s, t| {
        let (theta, y) = (2.0 * std::f64::consts::PI * s, -1.2 + 2.4 * t);
        (cylinder(theta, y, r(theta, y)).0, [0.0, 0.0, 1.0], [s, t])
    });
    let mut high = high_mesh(&m);
    high.generate_normals();
    high
}

/// Per texel of a `w`×`h` map, the low triangle covering its centre and its barycentrics there
/// (the transfer's own fill rule), where none of them is within `margin` of an edge.
fn texel_points(low: &Mesh, w: u32, h: u32, margin: f64) -> Vec<Option<(usize, [f64; 3])>> {
    let corners = texel_corners(low, w, h);
    let cov = rasterize(&corners, w, h, Wrap::Clamp, Wrap::Clamp);
    (0..(w * h) as usize)
        .map(|i| {
            let t = cov.ids[i];
            if t == Coverage::NONE || cov.counts[i] != 1 {
                return None;
            }
            let t = t as usize;
            let v = [0, 1, 2].map(|k| DVec2::new(corners[3 * t + k][0] as f64, corners[3 * t + k][1] as f64));
            let (c, r) = ((i as u32 % w) as f64 + 0.5, (i as u32 / w) as f64 + 0.5);
            let l = barycentric(v, DVec2::new(c, r));
            (l.iter().all(|&x| x > margin)).then_some((t, l))
        })
        .collect()
}

fn vec3(n: [f32; 3]) -> DVec3 {
    DVec3::from_array(n.map(f64::from))
}

/// The low mesh's frame at a texel, as `frame` builds it from the corners' normals and
/// tangents.
fn frame_at(low: &Mesh, frame: TangentFrame, (t, l): (usize, [f64; 3])) -> [DVec3; 3] {
    let n = [0, 1, 2].map(|k| low.normals[3 * t + k]);
    let tg = [0, 1, 2].map(|k| low.tangents[3 * t + k]);
    shading_frame(frame, n, tg, l)
}

/// Each texel's angle, in degrees, between the tangent map decoded with `decode_frame` and the
/// object-space map of the same rays, over texels hit in full.
fn decoded_angles(
    low: &Mesh,
    points: &[Option<(usize, [f64; 3])>],
    tangent: &Transferred,
    object: &Transferred,
    decode_frame: TangentFrame,
) -> Vec<f64> {
    let mut out = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let Some(p) = p else { continue };
        if !tangent.hit[i] || tangent.misses[i] != 0.0 {
            continue;
        }
        let n = decode(frame_at(low, decode_frame, *p), vec3(tangent.normals.texels[i]));
        out.push(n.angle_between(vec3(object.normals.texels[i]).normalize()).to_degrees());
    }
    out
}

fn mean_max(a: &[f64]) -> (f64, f64) {
    (a.iter().sum::<f64>() / a.len() as f64, a.iter().copied().fold(0.0, f64::max))
}

#[test]
fn each_tangent_frame_decodes_to_the_object_space_normal_on_a_curved_skewed_mirrored_mesh() {
    let Some(mut baker) = common::ray_baker() else { return };
    let dir = tempfile::tempdir().unwrap();
    let low = low_mesh(&curved_low(), dir.path());
    // The back island's UVs run against θ: MikkTSpace gives it the other bitangent sign.
    let (front_w, back_w) = (low.tangents[0][3], low.tangents[low.tangents.len() - 1][3]);
    assert_eq!((front_w, back_w), (1.0, -1.0), "the islands' bitangent signs");
    let high = bumpy_cylinder();
    let (w, h) = (128, 128);
    let object = baker.transfer(w, h, &low, None, &high, None, &job(true, TangentFrame::Mikktspace)).unwrap();
    common::assert_no_validation_messages(&baker);
    assert_eq!(object.missed + object.partly_missed, 0);
    let points = texel_points(&low, w, h, 1e-4);
    for (name, frame) in TangentFrame::NAMED {
        let tangent = baker.transfer(w, h, &low, None, &high, None, &job(false, frame)).unwrap();
        common::assert_no_validation_messages(&baker);
        let own = decoded_angles(&low, &points, &tangent, &object, frame);
        let (mean, max) = mean_max(&own);
        println!("{name}: {} texels decoded with its own frame, mean {mean:.5}°, max {max:.5}° from the object-space map", own.len());
        assert!(own.len() > 4000, "{} texels", own.len());
        assert!(max <= 0.01, "{name}: decoded with its own frame the map is {max}° off (target 0.01°)");
        // Read with another engine's frame it is off: the test sees a wrong frame.
        let other = if frame == TangentFrame::Orthonormal { TangentFrame::Mikktspace } else { TangentFrame::Orthonormal };
        let (mean, max) = mean_max(&decoded_angles(&low, &points, &tangent, &object, other));
        println!("  read as {other:?}: mean {mean:.4}°, max {max:.4}°");
        assert!(max > 0.05, "{name} read with the {other:?} frame is only {max}° off: the test cannot tell frames apart");
    }
}

/// A texel by one of the cube's edges: the edge (axis, signs), the position along it, the
/// texel and the face (two triangles a face).
type EdgeTexel = ((usize, i32, i32), f64, usize, usize);

/// Every texel whose low point lies within `near` of one of the cube's 12 edges.
fn edge_texels(low: &Mesh, points: &[Option<(usize, [f64; 3])>], a: f64, near: f64) -> Vec<EdgeTexel> {
    let mut out = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let Some((t, l)) = p else { continue };
        let q: DVec3 = (0..3).map(|k| l[k] * low.position(*t, k)).sum();
        let q = q.to_array();
        for axis in 0..3 {
            let (j, k) = ((axis + 1) % 3, (axis + 2) % 3);
            if (q[j].abs() - a).abs() < near && (q[k].abs() - a).abs() < near {
                out.push(((axis, q[j].signum() as i32, q[k].signum() as i32), q[axis], i, *t / 2));
            }
        }
    }
    out
}

/// Across each edge, the angle between the normals and the distance between the hits (in
/// texels) of texel pairs on its two faces at the same place along it.
fn across_edges(low: &Mesh, t: &Transferred, points: &[Option<(usize, [f64; 3])>], a: f64, texel: f64) -> (Vec<f64>, Vec<f64>) {
    let edges = edge_texels(low, points, a, 0.75 * texel);
    let (mut angles, mut gaps) = (Vec::new(), Vec::new());
    for (x, (edge, s, i, face)) in edges.iter().enumerate() {
        for (e2, s2, j, face2) in &edges[x + 1..] {
            if e2 == edge && face2 != face && (s - s2).abs() < 0.5 * texel {
                angles.push(vec3(t.normals.texels[*i]).angle_between(vec3(t.normals.texels[*j])).to_degrees());
                gaps.push((vec3(t.positions[*i]) - vec3(t.positions[*j])).length() / texel);
            }
        }
    }
    (angles, gaps)
}

#[test]
fn a_hard_edged_cube_casts_no_seam_on_a_rounded_box() {
    let Some(mut baker) = common::ray_baker() else { return };
    let low = bumpbake::io::load_mesh(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/cube.obj"))).unwrap().mesh;
    let (a, r) = (0.5, 0.1);
    let high = high_mesh(&rounded_box(a, r, 96));
    let (w, h) = (256, 256);
    // A face spans about 0.29 of the map: a texel is 1/75 of a unit.
    let texel = 1.0 / (0.2933 * w as f64);
    let points = texel_points(&low, w, h, 0.0);
    let mut bake = |ray_normals| {
        let j = TransferJob { back: 0.12, ray_normals, ..job(true, TangentFrame::Mikktspace) };
        let t = baker.transfer(w, h, &low, None, &high, None, &j).unwrap();
        common::assert_no_validation_messages(&baker);
        t
    };
    let averaged = bake(RayNormals::Averaged);
    assert_eq!((averaged.missed, averaged.partly_missed), (0, 0), "averaged ray normals: every ray hits");
    let (angles, gaps) = across_edges(&low, &averaged, &points, a, texel);
    let ((am, ax), (gm, gx)) = (mean_max(&angles), mean_max(&gaps));
    println!(
        "averaged: {} pairs across the edges: normals {am:.3}° mean, {ax:.3}° max apart; hits {gm:.3} texels mean, {gx:.3} max apart",
        angles.len()
    );
    assert!(angles.len() > 500, "{} pairs", angles.len());
    assert!(gx <= 2.0, "across the edges the hits are {gx} texels apart");
    // The rounded edge turns its normal by 1/r a unit of arc (7.6° a texel here): two hits
    // differ by no more than the surface turns between them, and by a few degrees on average.
    let turn = |gap: f64| (gap * texel / r).to_degrees() + 1.0;
    let worst = angles.iter().zip(&gaps).map(|(a, g)| a - turn(*g)).fold(f64::NEG_INFINITY, f64::max);
    assert!(am <= 5.0 && worst <= 0.0, "across the edges the normals are {am}° apart on average, {worst}° more than the surface turns");
    // The mesh's own normals part at every edge: the seam the averaged rays remove.
    let split = bake(RayNormals::Mesh);
    let (angles, gaps) = across_edges(&low, &split, &points, a, texel);
    let ((am, _), (gm, _)) = (mean_max(&angles), mean_max(&gaps));
    println!(
        "mesh normals: normals {am:.2}° mean apart, hits {gm:.2} texels; {} texels missed, {} partly",
        split.missed, split.partly_missed
    );
    assert!(am > 20.0, "the split rays' normals are only {am}° apart: the test would not see a seam");
}

#[test]
fn back_faces_are_skipped_for_the_normals_and_ao_unless_asked() {
    let Some(mut baker) = common::ray_baker() else { return };
    let dir = tempfile::tempdir().unwrap();
    let mut plane = TestMesh::default();
    patch(&mut plane, 4, 4, |s, t| ([2.0 * s - 1.0, 2.0 * t - 1.0, 0.0], [0.0, 0.0, 1.0], [s, t]));
    let low = low_mesh(&plane, dir.path());
    // The surface itself, a floater just in front of it facing away from the rays, and one
    // high above facing away from the surface (what AO's rays meet).
    let mut m = TestMesh::default();
    patch(&mut m, 2, 2, |s, t| ([2.4 * s - 1.2, 2.4 * t - 1.2, 0.0], [0.0, 0.0, 1.0], [s, t]));
    patch(&mut m, 1, 1, |s, t| ([s - 0.5, t - 0.5, 0.03], [0.0, 0.0, -1.0], [s, t]));
    patch(&mut m, 1, 1, |s, t| ([3.0 * s - 1.5, 3.0 * t - 1.5, 0.3], [0.0, 0.0, 1.0], [s, t]));
    let high = high_mesh(&m);
    let maps = bumpbake::bake::transfer::RayMaps {
        rays: 16,
        ao: true,
        thickness: false,
        ao_distance: 1.0,
        all_parts: false,
        thickness_distance: 1.0,
        offset: 1e-5,
        reach: 0.0,
    };
    let (w, h) = (64, 64);
    let mut bake = |ignore_backfaces| {
        let j = TransferJob { maps: Some(maps), ignore_backfaces, ..job(false, TangentFrame::Mikktspace) };
        let t = baker.transfer(w, h, &low, None, &high, None, &j).unwrap();
        common::assert_no_validation_messages(&baker);
        t
    };
    let under = |i: usize| {
        let (c, r) = ((i % w as usize) as f64 + 0.5, (i / w as usize) as f64 + 0.5);
        let (x, y) = (2.0 * c / w as f64 - 1.0, 1.0 - 2.0 * r / h as f64);
        x.abs() < 0.45 && y.abs() < 0.45
    };
    // AO is read away from the floater, which faces the surface and occludes it either way
    // (but for a grazing ray now and then).
    let clear = |i: usize| {
        let (c, r) = ((i % w as usize) as f64 + 0.5, (i / w as usize) as f64 + 0.5);
        let (x, y) = (2.0 * c / w as f64 - 1.0, 1.0 - 2.0 * r / h as f64);
        x.abs().max(y.abs()) > 0.7
    };
    let ignored = bake(true);
    assert_eq!(ignored.missed, 0);
    let flat = ignored.normals.texels.iter().all(|n| (n[2] - 1.0).abs() < 1e-5);
    let away: Vec<f32> = (0..ignored.ao.len()).filter(|&i| clear(i)).map(|i| ignored.ao[i]).collect();
    let open = away.iter().sum::<f32>() / away.len() as f32;
    println!("ignore: every texel the surface's normal: {flat}; mean AO away from the floater {open:.4}");
    assert!(flat && open >= 0.995, "with back faces ignored the map is the surface's and the roof does not occlude (AO {open})");
    let hit = bake(false);
    let (down, n_under) = (0..hit.normals.texels.len())
        .filter(|&i| under(i))
        .fold((0, 0), |(d, n), i| (d + (hit.normals.texels[i][2] < -0.99) as usize, n + 1));
    let clear: Vec<usize> = (0..hit.ao.len()).filter(|&i| clear(i)).collect();
    let ao = clear.iter().map(|&i| hit.ao[i]).sum::<f32>() / clear.len() as f32;
    println!("hit: {down} of the {n_under} texels under the floater take its normal; mean AO {ao:.3}");
    assert_eq!(down, n_under, "with back faces hit the floater's normal is the map's");
    assert!(ao < 0.5, "with back faces hit the roof occludes: mean AO {ao}");
}

#[test]
fn the_new_flags_refuse_a_bad_word_in_one_line_and_a_folded_low_mesh_warns() {
    let Some(cli) = common::cli() else { return };
    drop(cli);
    let Some(baker) = common::ray_baker() else { return };
    drop(baker);
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut plane = TestMesh::default();
    patch(&mut plane, 2, 2, |s, t| ([2.0 * s - 1.0, 2.0 * t - 1.0, 0.0], [0.0, 0.0, 1.0], [s, t]));
    write_obj(&plane, &d.join("low.obj"), Write { tangents: false, ..Write::default() });
    let mut high = TestMesh::default();
    patch(&mut high, 8, 8, |s, t| ([2.4 * s - 1.2, 2.4 * t - 1.2, 0.01], [0.0, 0.0, 1.0], [s, t]));
    write_ply(&high, &d.join("high.ply"), true);
    let run = |args: &[&str]| {
        let out = common::cli()
            .unwrap()
            .current_dir(d)
            .arg("transfer")
            .args(["low.obj", "high.ply", "-o", "out.png", "--size", "32"])
            .args(args)
            .output()
            .unwrap();
        (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
    };
    for (flag, says) in [
        ("--tangent-frame", "use mikktspace, vertex-bitangent or orthonormal"),
        ("--ray-normals", "use averaged or mesh"),
        ("--backfaces", "use ignore or hit"),
    ] {
        let (code, stderr) = run(&[flag, "sideways"]);
        let lines: Vec<&str> = stderr.lines().filter(|l| !l.is_empty() && !l.starts_with("For more information")).collect();
        assert_eq!(code, Some(2), "{flag}: {stderr}");
        assert_eq!(lines.len(), 1, "{flag}: not one line: {stderr}");
        assert!(lines[0].contains(flag) && lines[0].contains(says), "{flag}: {stderr}");
        assert!(!d.join("out.png").exists(), "{flag} wrote a file");
    }
    // Two faces back to back on the same points: their averaged normal vanishes.
    let mut folded = plane.clone();
    let n = folded.positions.len() as u32;
    folded.positions.extend(plane.positions.clone());
    folded.normals.extend(plane.normals.iter().map(|_| [0.0, 0.0, -1.0]));
    folded.uvs.extend(plane.uvs.iter().map(|uv| [uv[0], uv[1]]));
    folded.indices.extend(plane.indices.chunks_exact(3).flat_map(|t| [t[0] + n, t[2] + n, t[1] + n]));
    write_obj(&folded, &d.join("low.obj"), Write { tangents: false, ..Write::default() });
    let (code, stderr) = run(&[]);
    assert_eq!(code, Some(0), "{stderr}");
    let warned: Vec<&str> = stderr.lines().filter(|l| l.contains("averaged ray normal vanishes")).collect();
    println!("{}", warned.join("\n"));
    assert_eq!(warned.len(), 1, "{stderr}");
    assert!(warned[0].contains(&format!("{} low corner(s)", 2 * plane.indices.len())), "{stderr}");
}
