//! Mesh bakes (issue 7): the GPU passes against the analytic sphere and the f64 reference, the
//! fill rule, padding, the object→tangent round trip, and bad meshes.

mod common;

use bumpbake::bake::MeshJob;
use bumpbake::io::load_mesh;
use bumpbake::math::mesh::uv_raster::{barycentric, unwrapped_centre, Coverage};
use bumpbake::math::mesh::{self as mm, MeshScale};
use bumpbake::math::reference;
use bumpbake::{BakeSettings, HeightField, Kernel, Outputs, SampleDepth, Scale, Surface, UvTransform, Wrap};
use common::meshes::{atlas_cube, grid_plane, push_quad, uv_sphere, write_gltf, write_gltf_parts, write_obj, Part, TestMesh, Write};
use common::{angle_deg, assert_no_validation_messages, baker, cli, widen};
use std::f64::consts::PI;

fn flat(kernel: Kernel, wrap_u: Wrap, wrap_v: Wrap, strength: f64) -> BakeSettings {
    BakeSettings {
        kernel,
        wrap_u,
        wrap_v,
        scale: Scale::strength(strength),
        green: Default::default(),
        surface: Surface::TANGENT,
        uv: UvTransform::IDENTITY,
    }
}

/// Smooth bumps on a lat/long map: periodic in longitude.
fn globe(w: u32, h: u32) -> HeightField {
    HeightField::from_fn(w, h, SampleDepth::F32, |c, r| {
        let (long, lat) = bumpbake::math::surface::sphere_angles(c as f64, r as f64, w as f64, h as f64);
        (0.5 + 0.3 * (3.0 * long).sin() * (2.0 * lat).cos() + 0.2 * (5.0 * long + 1.0).cos() * lat.sin()) as f32
    })
}

/// Smooth heights for the reference comparisons.
fn waves(w: u32, h: u32) -> HeightField {
    HeightField::from_fn(w, h, SampleDepth::F32, |c, r| {
        let (x, y) = (c as f64 / w as f64, r as f64 / h as f64);
        (0.5 + 0.25 * (7.0 * x + 2.0 * y).sin() + 0.2 * (11.0 * y - 3.0 * x).cos() * (5.0 * x).sin()) as f32 * 6.0
    })
}

fn save(dir: &std::path::Path, name: &str, m: &TestMesh, w: Write) -> std::path::PathBuf {
    let path = dir.join(name);
    if name.ends_with(".obj") {
        write_obj(m, &path, w);
    } else {
        write_gltf(m, &path, w);
    }
    path
}

/// Worst angle between the mesh bake of a UV sphere and the analytic sphere bake, over texels
/// within ±60° of latitude and more than 2 texels from the seam.
fn sphere_error(segments: u32, rings: u32, tangents: bool, dir: &std::path::Path) -> Option<(f64, f64)> {
    let (w, h) = (256, 128);
    let field = globe(w, h);
    let range = 0.05;
    let mut baker = baker()?;
    let analytic = BakeSettings {
        surface: Surface::Sphere { radius: 1.0 },
        scale: Scale::strength(range),
        wrap_u: Wrap::Repeat,
        ..flat(Kernel::Sobel, Wrap::Repeat, Wrap::Clamp, 1.0)
    };
    let want = baker.bake(&field, &analytic, Outputs::NORMALS).unwrap().into_normals().unwrap();
    let path = save(
        dir,
        &format!("sphere{segments}{}.gltf", if tangents { "t" } else { "" }),
        &uv_sphere(segments, rings),
        Write { tangents, ..Write::default() },
    );
    let loaded = load_mesh(&path).unwrap();
    assert_eq!(loaded.generated_tangents, !tangents);
    let job = MeshJob { scale: MeshScale::HeightRange(range), padding: 4, object_space: true };
    let got = baker.bake_mesh(&field, &flat(Kernel::Sobel, Wrap::Repeat, Wrap::Clamp, 1.0), &loaded.mesh, &job, &[]).unwrap();
    assert_no_validation_messages(&baker);
    let (mut worst, mut sum, mut n) = (0f64, 0f64, 0);
    for r in 0..h {
        let lat = PI / 2.0 - (r as f64 + 0.5) * PI / h as f64;
        if lat.abs() > 60f64.to_radians() {
            continue;
        }
        for c in 2..w - 2 {
            let i = (r * w + c) as usize;
            let a = angle_deg(widen(got.normals.texels[i]), widen(want.texels[i]));
            worst = worst.max(a);
            sum += a * a;
            n += 1;
        }
    }
    Some((worst, (sum / n as f64).sqrt()))
}

#[test]
fn a_uv_sphere_mesh_agrees_with_the_analytic_sphere_and_converges() {
    let tmp = tempfile::tempdir().unwrap();
    let mut errors = Vec::new();
    for (segments, rings) in [(32, 16), (64, 32), (128, 64), (256, 128)] {
        let Some((worst, rms)) = sphere_error(segments, rings, false, tmp.path()) else { return };
        eprintln!("UV sphere {segments}x{rings} (MikkTSpace tangents): worst {worst:.4}°, rms {rms:.4}°");
        errors.push((segments, worst, rms));
    }
    let (worst_t, _) = sphere_error(128, 64, true, tmp.path()).unwrap();
    eprintln!("UV sphere 128x64 (tangents in the file): worst {worst_t:.4}°");
    assert!(worst_t < 0.5, "with file tangents: {worst_t}°");
    for &(segments, worst, _) in &errors[1..] {
        assert!(worst < 0.5, "{segments} segments: {worst}° from the analytic bake");
    }
    // Halving the facet size: the measured order of convergence of the rms error over the band.
    // Until the facets near the texel size it is second order (measured 1.9 and 1.8); the last
    // step (256 segments on a 256-texel map) reaches the f32 and 16-bit octahedral floor.
    for (k, pair) in errors.windows(2).enumerate() {
        let rate = (pair[0].2 / pair[1].2).log2();
        eprintln!("{} → {} segments: rms error order {rate:.2}", pair[0].0, pair[1].0);
        assert!(rate > if k < 2 { 1.5 } else { 0.9 }, "order {rate:.2} from {} to {} segments", pair[0].0, pair[1].0);
    }
}

/// The GPU mesh bake of `m` against the f64 reference: the same coverage and every normal
/// (padding included) within 0.05°.
fn against_reference(path: &std::path::Path, w: u32, h: u32, settings: &BakeSettings, job: MeshJob) {
    let Some(mut baker) = baker() else { return };
    let loaded = load_mesh(path).unwrap();
    let field = waves(w, h);
    let got = baker.bake_mesh(&field, settings, &loaded.mesh, &job, &[]).unwrap();
    assert_no_validation_messages(&baker);
    let core_settings = if job.object_space { BakeSettings { scale: Scale::strength(1.0), ..*settings } } else { *settings };
    let core = reference::bake(&field, &core_settings);
    let g: Vec<[f64; 2]> = core.derivatives.clone();
    let tangent = (!job.object_space).then_some(core.normals.as_slice());
    let (want, cov) = mm::bake::reference_bake(&loaded.mesh, &g, tangent, w, h, job.scale, (settings.wrap_u, settings.wrap_v), job.padding);
    assert_eq!(got.ids, cov.ids, "{}: coverage differs from the reference", path.display());
    assert!(got.covered > 0 && got.padded > 0, "{}: {} covered, {} padded", path.display(), got.covered, got.padded);
    for (i, (g, r)) in got.normals.texels.iter().zip(&want).enumerate() {
        let a = if r.iter().all(|&v| v == 0.0) {
            if g.iter().all(|&v| v == 0.0) {
                0.0
            } else {
                180.0
            }
        } else {
            angle_deg(widen(*g), *r)
        };
        assert!(a < 0.05, "{}: texel {i} ({}, {}) is {a}° from the reference: {g:?} vs {r:?}", path.display(), i as u32 % w, i as u32 / w);
    }
}

#[test]
fn a_cube_with_mirrored_uvs_matches_the_reference() {
    let tmp = tempfile::tempdir().unwrap();
    let path = save(tmp.path(), "cube.obj", &atlas_cube(), Write::default());
    let loaded = load_mesh(&path).unwrap();
    assert!(loaded.generated_tangents);
    // The +X face (triangles 0 and 1) has mirrored UVs: MikkTSpace says w = −1 there only.
    assert!(loaded.mesh.tangents[..6].iter().all(|t| t[3] == -1.0), "{:?}", &loaded.mesh.tangents[..6]);
    assert!(loaded.mesh.tangents[6..].iter().all(|t| t[3] == 1.0));
    let settings = flat(Kernel::Sobel, Wrap::Clamp, Wrap::Clamp, 1.5);
    for job in [
        MeshJob { scale: MeshScale::Strength(1.5), padding: 5, object_space: true },
        MeshJob { scale: MeshScale::HeightRange(0.02), padding: 3, object_space: true },
        MeshJob { scale: MeshScale::Strength(1.5), padding: 4, object_space: false },
    ] {
        against_reference(&path, 96, 64, &settings, job);
    }
}

#[test]
fn a_non_uniformly_scaled_plane_with_a_mirrored_half_matches_the_reference() {
    let tmp = tempfile::tempdir().unwrap();
    // Two quads: the right one maps its UVs mirrored along u (tangent w = −1 in the file).
    let mut m = TestMesh::default();
    let (n, t) = ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0]);
    push_quad(
        &mut m,
        [[-1.0, -1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 1.0, 0.0]],
        [[0.031, 0.042], [0.473, 0.042], [0.473, 0.951], [0.031, 0.951]],
        n,
        t,
    );
    push_quad(
        &mut m,
        [[0.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
        [[0.962, 0.042], [0.527, 0.042], [0.527, 0.951], [0.962, 0.951]],
        n,
        [-1.0, 0.0, 0.0, -1.0],
    );
    // Scale (3, 0.5, 1) after a 30° turn about Z, and a translation.
    let (s, c) = (30f32.to_radians().sin(), 30f32.to_radians().cos());
    let matrix = [3.0 * c, 0.5 * s, 0.0, 0.0, -3.0 * s, 0.5 * c, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.2, -0.1, 0.3, 1.0];
    let path = save(tmp.path(), "plane.glb", &m, Write { tangents: true, matrix: Some(matrix), ..Write::default() });
    let loaded = load_mesh(&path).unwrap();
    assert!(!loaded.generated_tangents);
    assert!(loaded.mesh.tangents[6..].iter().all(|t| t[3] == -1.0));
    let settings = flat(Kernel::Scharr, Wrap::Repeat, Wrap::Repeat, 2.0);
    for job in [
        MeshJob { scale: MeshScale::Strength(2.0), padding: 6, object_space: true },
        MeshJob { scale: MeshScale::HeightRange(0.01), padding: 2, object_space: true },
    ] {
        against_reference(&path, 80, 72, &settings, job);
    }
}

#[test]
fn object_space_converted_back_with_the_frames_is_the_tangent_bake() {
    let tmp = tempfile::tempdir().unwrap();
    let path = save(tmp.path(), "sphere.glb", &uv_sphere(48, 24), Write::default());
    let Some(mut baker) = baker() else { return };
    let loaded = load_mesh(&path).unwrap();
    let (w, h) = (192, 96);
    let field = globe(w, h);
    let settings = flat(Kernel::Sobel, Wrap::Repeat, Wrap::Clamp, 3.0);
    let object = baker
        .bake_mesh(&field, &settings, &loaded.mesh, &MeshJob { scale: MeshScale::Strength(3.0), padding: 0, object_space: true }, &[])
        .unwrap();
    let tangent = baker
        .bake_mesh(&field, &settings, &loaded.mesh, &MeshJob { scale: MeshScale::Strength(3.0), padding: 0, object_space: false }, &[])
        .unwrap();
    let core = baker.bake(&field, &settings, Outputs::NORMALS).unwrap().into_normals().unwrap();
    assert_no_validation_messages(&baker);
    let corners = mm::texel_corners(&loaded.mesh, w, h);
    let (mut worst, mut n) = (0f64, 0);
    for r in 0..h {
        for c in 0..w {
            let i = (r * w + c) as usize;
            let t = object.ids[i];
            if t == Coverage::NONE {
                assert_eq!(tangent.normals.texels[i], [0.0, 0.0, 1.0]);
                continue;
            }
            let t = t as usize;
            let v = [0, 1, 2].map(|k| glam::DVec2::new(corners[3 * t + k][0] as f64, corners[3 * t + k][1] as f64));
            let bary = barycentric(v, unwrapped_centre(v, c, r, w, h, (Wrap::Repeat, Wrap::Clamp)));
            let (tt, bb, nn) = mm::texel_frame(&loaded.mesh, t, bary);
            let o = glam::DVec3::from_array(widen(object.normals.texels[i]));
            let back = [o.dot(tt), o.dot(bb), o.dot(nn)];
            let a = angle_deg(back, widen(core.texels[i]));
            worst = worst.max(a);
            n += 1;
            assert_eq!(tangent.normals.texels[i], core.texels[i], "tangent space keeps the core bake where covered");
        }
    }
    eprintln!("round trip over {n} texels: worst {worst:.5}°");
    assert!(n > (w * h) as usize / 2 && worst < 0.05, "worst {worst}° over {n} texels");
}

#[test]
fn shared_edges_through_texel_centres_leave_no_cracks_or_double_coverage() {
    let Some(mut baker) = baker() else { return };
    let (w, h) = (64, 64);
    // Vertices exactly on texel centres: u = (k + ½)/64 with k = 4·j, so every edge, diagonals
    // included, passes through texel centres.
    let mesh = {
        let m = grid_plane(14, [4.5 / 64.0, 4.5 / 64.0], [60.5 / 64.0, 60.5 / 64.0]);
        let tmp = tempfile::tempdir().unwrap();
        let path = save(tmp.path(), "grid.obj", &m, Write::default());
        load_mesh(&path).unwrap().mesh
    };
    let field = waves(w, h);
    let got = baker
        .bake_mesh(
            &field,
            &flat(Kernel::Sobel, Wrap::Clamp, Wrap::Clamp, 1.0),
            &mesh,
            &MeshJob { scale: MeshScale::Strength(1.0), padding: 0, object_space: true },
            &[],
        )
        .unwrap();
    assert_no_validation_messages(&baker);
    assert_eq!(got.overlap_texels, 0, "no texel is covered twice");
    // The outline runs through texel centres: x from 4.5 to 60.5, y (rows down, v up) from 3.5
    // to 59.5. By the top-left rule its left and top edges are in, its right and bottom out.
    for r in 0..h {
        for c in 0..w {
            let inside = (4..60).contains(&c) && (3..59).contains(&r);
            let id = got.ids[(r * w + c) as usize];
            assert_eq!(id != Coverage::NONE, inside, "texel ({c},{r})");
        }
    }
    assert_eq!(got.covered, 56 * 56);

    // Two triangles over the whole map: each covers far more centres than one invocation's loop
    // may run on lavapipe (65535 iterations), so this fails unless the work is split in spans.
    let mut quad = TestMesh::default();
    push_quad(
        &mut quad,
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
        [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0, 1.0],
    );
    let tmp = tempfile::tempdir().unwrap();
    let quad = load_mesh(&save(tmp.path(), "quad.glb", &quad, Write::default())).unwrap().mesh;
    let (w, h) = (640, 480);
    let got = baker
        .bake_mesh(
            &waves(w, h),
            &flat(Kernel::Sobel, Wrap::Clamp, Wrap::Clamp, 1.0),
            &quad,
            &MeshJob { scale: MeshScale::Strength(1.0), padding: 0, object_space: false },
            &[],
        )
        .unwrap();
    assert_eq!((got.covered, got.overlap_texels), ((w * h) as u64, 0));
    assert_no_validation_messages(&baker);
}

#[test]
fn overlapping_islands_are_counted_and_the_first_triangle_wins() {
    let Some(mut baker) = baker() else { return };
    let mut m = TestMesh::default();
    let (n, t) = ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0]);
    let uv = [[0.1, 0.1], [0.6, 0.1], [0.6, 0.6], [0.1, 0.6]];
    push_quad(&mut m, [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]], uv, n, t);
    push_quad(&mut m, [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 1.0], [0.0, 1.0, 1.0]], uv.map(|[u, v]| [u + 0.25, v]), n, t);
    let tmp = tempfile::tempdir().unwrap();
    let mesh = load_mesh(&save(tmp.path(), "overlap.gltf", &m, Write::default())).unwrap().mesh;
    let (w, h) = (40, 40);
    let got = baker
        .bake_mesh(
            &waves(w, h),
            &flat(Kernel::Sobel, Wrap::Clamp, Wrap::Clamp, 1.0),
            &mesh,
            &MeshJob { scale: MeshScale::Strength(1.0), padding: 2, object_space: true },
            &[],
        )
        .unwrap();
    // The overlap is u ∈ [0.35, 0.6]: 10 columns × 20 rows.
    assert_eq!(got.overlap_texels, 200);
    assert_eq!(got.overlapping_triangles, 2, "the second quad's two triangles lose texels");
    // The first quad keeps all of its 20×20 texels; the second only its 10×20 of its own.
    assert_eq!(got.ids.iter().filter(|&&i| i < 2).count(), 400);
    assert_eq!(got.ids.iter().filter(|&&i| i == 2 || i == 3).count(), 200);
    assert_eq!(got.ids[(25 * w + 18) as usize] / 2, 0, "the first quad wins where both cover");
}

#[test]
fn every_mesh_node_and_triangle_primitive_of_a_gltf_is_baked() {
    let (n, t) = ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0]);
    let square = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
    let mut list = TestMesh::default();
    push_quad(&mut list, square, [[0.1, 0.1], [0.4, 0.1], [0.4, 0.4], [0.1, 0.4]], n, t);
    // The same quad as a strip (0, 1, 3, 2) and as a fan (0, 1, 2, 3), in their own UV squares.
    let mut strip = TestMesh::default();
    push_quad(&mut strip, square, [[0.6, 0.1], [0.9, 0.1], [0.9, 0.4], [0.6, 0.4]], n, t);
    strip.indices = vec![0, 1, 3, 2];
    let mut fan = TestMesh::default();
    push_quad(&mut fan, square, [[0.1, 0.6], [0.4, 0.6], [0.4, 0.9], [0.1, 0.9]], n, t);
    fan.indices = vec![0, 1, 2, 3];
    let mut lines = list.clone();
    lines.indices = vec![0, 1, 1, 2];
    let moved =
        Write { matrix: Some([1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 5.0, 0.0, 0.0, 1.0]), ..Write::default() };
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("parts.glb");
    write_gltf_parts(
        &[
            Part { mesh: &list, write: Write::default(), mode: 4 },
            Part { mesh: &strip, write: moved, mode: 5 },
            Part { mesh: &fan, write: Write::default(), mode: 6 },
            Part { mesh: &lines, write: Write::default(), mode: 1 },
        ],
        &path,
    );
    let loaded = load_mesh(&path).unwrap();
    assert_eq!((loaded.mesh.triangles(), loaded.skipped_primitives, loaded.degenerate), (6, 1, 0));
    assert!(loaded.mesh.positions[6..12].iter().all(|p| p[0] >= 5.0), "the strip's node moves it by 5 along x");
    let Some(mut baker) = baker() else { return };
    let (w, h) = (50, 50);
    let got = baker
        .bake_mesh(
            &waves(w, h),
            &flat(Kernel::Sobel, Wrap::Clamp, Wrap::Clamp, 1.0),
            &loaded.mesh,
            &MeshJob { scale: MeshScale::Strength(1.0), padding: 0, object_space: true },
            &[],
        )
        .unwrap();
    // Three 15×15-texel squares, none overlapping.
    assert_eq!((got.covered, got.overlap_texels), (3 * 15 * 15, 0));
    assert_no_validation_messages(&baker);
}

#[test]
fn uvs_outside_the_unit_square_wrap_under_repeat_and_clip_under_clamp() {
    let Some(mut baker) = baker() else { return };
    let mut m = TestMesh::default();
    let (n, t) = ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0]);
    push_quad(
        &mut m,
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
        [[1.1, -0.9], [1.4, -0.9], [1.4, -0.6], [1.1, -0.6]],
        n,
        t,
    );
    let tmp = tempfile::tempdir().unwrap();
    let mesh = load_mesh(&save(tmp.path(), "outside.gltf", &m, Write::default())).unwrap().mesh;
    let (w, h) = (20, 20);
    let job = MeshJob { scale: MeshScale::Strength(1.0), padding: 0, object_space: true };
    let repeat = baker.bake_mesh(&waves(w, h), &flat(Kernel::Sobel, Wrap::Repeat, Wrap::Repeat, 1.0), &mesh, &job, &[]).unwrap();
    // u 0.1…0.4 → columns 2…7; v 0.1…0.4 → rows 12…17 (v up).
    assert_eq!(repeat.covered, 36);
    assert!(repeat.ids[(14 * w + 4) as usize] != Coverage::NONE);
    let clamp = baker.bake_mesh(&waves(w, h), &flat(Kernel::Sobel, Wrap::Clamp, Wrap::Clamp, 1.0), &mesh, &job, &[]).unwrap();
    assert_eq!(clamp.covered, 0);
    assert_no_validation_messages(&baker);
}

#[test]
fn the_cli_bakes_a_mesh_with_padding_and_a_preview() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    save(dir, "sphere.glb", &uv_sphere(64, 32), Write::default());
    let field = globe(256, 128);
    common::write_gray16(
        &dir.join("h.png"),
        256,
        128,
        &field.texels().iter().map(|&v| (v.clamp(0.0, 1.0) * 65535.0).round() as u16).collect::<Vec<_>>(),
    );
    let Some(mut cmd) = cli() else { return };
    let out = cmd
        .args([
            "bake",
            "h.png",
            "--mesh",
            "sphere.glb",
            "--wrap-u",
            "repeat",
            "--height-range",
            "0.05",
            "-o",
            "n.png",
            "-o",
            "n.exr",
            "--preview",
            "p.png",
            "--padding",
            "8",
            "--timings",
        ])
        .current_dir(dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("padded") && stderr.contains("MikkTSpace"), "{stderr}");
    let (w, h, codes) = common::read_png_codes(&dir.join("n.png"));
    assert_eq!((w, h), (256, 128));
    // At longitude 0, latitude 0 (the map's centre) the object-space normal is near +Z.
    let i = 3 * (64 * 256 + 128) as usize;
    let z = codes[i + 2] as f64 / 65535.0 * 2.0 - 1.0;
    assert!(z > 0.9, "normal z at the centre: {z}");
    let preview = image::open(dir.join("p.png")).unwrap().to_rgba8();
    assert_eq!(preview.dimensions(), (512, 512));
    // The sphere fills the middle and not the corners.
    let centre = preview.get_pixel(256, 256);
    let corner = preview.get_pixel(2, 2);
    assert!(centre[0] > 60 && corner[0] == 30, "centre {centre:?}, corner {corner:?}");
    // Orthographic view from +Z, light from the upper left: the upper left is brighter.
    let Some(mut cmd) = cli() else { return };
    let out = cmd
        .args([
            "bake",
            "h.png",
            "--mesh",
            "sphere.glb",
            "--space",
            "tangent",
            "-o",
            "t.png",
            "--preview",
            "q.png",
            "--projection",
            "orthographic",
            "--view-from",
            "0,0,1",
            "--light=-1,1,1",
        ])
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let q = image::open(dir.join("q.png")).unwrap().to_rgba8();
    let (ul, lr) = (q.get_pixel(180, 180)[0], q.get_pixel(332, 332)[0]);
    assert!(ul > lr + 40, "upper left {ul} vs lower right {lr}");
}

#[test]
fn bad_meshes_fail_cleanly_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    common::write_gray16(&dir.join("h.png"), 16, 16, &vec![1000; 256]);
    let quad = grid_plane(2, [0.1, 0.1], [0.9, 0.9]);
    save(dir, "no_uv.gltf", &quad, Write { uvs: false, ..Write::default() });
    save(dir, "no_normals.glb", &quad, Write { normals: false, ..Write::default() });
    save(dir, "no_uv.obj", &quad, Write { uvs: false, ..Write::default() });
    save(dir, "no_normals.obj", &quad, Write { normals: false, ..Write::default() });
    let mut flat_tris = quad.clone();
    flat_tris.positions.iter_mut().for_each(|p| p[1] = 0.0);
    flat_tris.positions.iter_mut().for_each(|p| p[0] = 0.0);
    save(dir, "degenerate.gltf", &flat_tris, Write::default());
    let mut nan = quad.clone();
    nan.positions[4][2] = f32::NAN;
    save(dir, "nan.glb", &nan, Write::default());
    let mut empty = quad.clone();
    empty.indices.clear();
    save(dir, "empty.obj", &empty, Write::default());
    save(dir, "whole.glb", &quad, Write::default());
    let whole = std::fs::read(dir.join("whole.glb")).unwrap();
    std::fs::write(dir.join("truncated.glb"), &whole[..whole.len() - 40]).unwrap();
    std::fs::write(dir.join("garbage.gltf"), b"{ not json").unwrap();
    for (file, expect) in [
        ("no_uv.gltf", "TEXCOORD_0"),
        ("no_normals.glb", "NORMAL"),
        ("no_uv.obj", "texture coordinates"),
        ("no_normals.obj", "normals"),
        ("degenerate.gltf", "degenerate"),
        ("nan.glb", "NaN"),
        ("empty.obj", "no triangles"),
        ("truncated.glb", "glTF"),
        ("garbage.gltf", "glTF"),
        ("missing.obj", "missing.obj"),
    ] {
        let Some(mut cmd) = cli() else { return };
        let out = cmd.args(["bake", "h.png", "--mesh", file, "-o", "out.png"]).current_dir(dir).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{file}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{file}: one line: {stderr}");
        assert!(stderr.contains(file) && stderr.contains(expect), "{file}: {stderr}");
        assert!(!stderr.contains("panicked"), "{file}: {stderr}");
        assert!(!dir.join("out.png").exists(), "{file}: an output was written");
        assert!(std::fs::read_dir(dir).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().contains("bumpbake-tmp")));
    }
    // Some degenerate triangles among good ones: skipped with a warning, the rest baked.
    let mut some = quad.clone();
    some.positions.push(some.positions[0]);
    some.normals.push([0.0, 0.0, 1.0]);
    some.uvs.push(some.uvs[0]);
    some.tangents.push([1.0, 0.0, 0.0, 1.0]);
    let last = some.positions.len() as u32 - 1;
    some.indices.extend([0, last, 1]);
    save(dir, "some_degenerate.obj", &some, Write::default());
    let Some(mut cmd) = cli() else { return };
    let out = cmd.args(["bake", "h.png", "--mesh", "some_degenerate.obj", "-o", "out.png"]).current_dir(dir).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && stderr.contains("skipped 1 degenerate triangle"), "{stderr}");
    std::fs::remove_file(dir.join("out.png")).unwrap();

    // Usage errors exit 2.
    for args in [
        vec!["--mesh", "whole.glb", "--space", "tangent", "--height-range", "0.1"],
        vec!["--mesh", "whole.glb", "--surface", "sphere"],
        vec!["--padding", "4"],
        vec!["--mesh", "whole.glb", "--derivatives", "d.exr"],
        vec!["--mesh", "whole.glb", "--padding", "999"],
    ] {
        let Some(mut cmd) = cli() else { return };
        let out = cmd.args(["bake", "h.png", "-o", "out.png"]).args(&args).current_dir(dir).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(!dir.join("out.png").exists());
    }
}

#[test]
fn the_mesh_preview_matches_its_cpu_reference() {
    use bumpbake::bake::preview::mesh::{Camera, MeshView};
    use bumpbake::math::mesh::view::Projection;
    use bumpbake::math::shading::PreviewSettings;
    let Some(mut baker) = baker() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        ("sphere.glb", uv_sphere(40, 20), Wrap::Repeat, true, Projection::Perspective { fov_deg: 35.0 }, [0.6, 0.5, 1.0]),
        ("sphere_t.glb", uv_sphere(40, 20), Wrap::Repeat, false, Projection::Orthographic, [-1.0, 0.2, 0.3]),
        ("cube.obj", atlas_cube(), Wrap::Clamp, true, Projection::Perspective { fov_deg: 50.0 }, [1.0, 0.8, 0.6]),
        ("cube_t.obj", atlas_cube(), Wrap::Clamp, false, Projection::Orthographic, [0.3, -1.0, 0.5]),
    ];
    for (name, mesh, wrap_u, object_space, projection, from) in cases {
        let loaded = load_mesh(&save(tmp.path(), name, &mesh, Write::default())).unwrap();
        let (w, h) = (128, 64);
        let settings = BakeSettings { green: bumpbake::Green::Down, ..flat(Kernel::Sobel, wrap_u, Wrap::Clamp, 4.0) };
        let baked = baker
            .bake_mesh(&globe(w, h), &settings, &loaded.mesh, &MeshJob { scale: MeshScale::Strength(4.0), padding: 4, object_space }, &[])
            .unwrap();
        let s = PreviewSettings { size: 160, ..PreviewSettings::default() };
        let view = MeshView { projection, from };
        let got = baker.preview_mesh(&loaded.mesh, &baked.normals, object_space, &settings, &s, &view).unwrap();
        assert_no_validation_messages(&baker);
        let cam = Camera::new(&loaded.mesh, &view);
        let (want, ids) = bumpbake::math::mesh::view::render_view(
            &loaded.mesh,
            &baked.normals.texels,
            (w, h),
            object_space,
            (wrap_u, Wrap::Clamp),
            true,
            &s,
            &cam,
        );
        let size = s.size as usize;
        let (mut interior, mut worst, mut silhouette_diff) = (0, 0u8, 0);
        for (i, (g, r)) in got.pixels.iter().zip(&want).enumerate() {
            let (x, y) = (i % size, i / size);
            let same_around = (x > 0 && y > 0 && x + 1 < size && y + 1 < size)
                && (-1..=1).all(|dy: isize| {
                    (-1..=1).all(|dx: isize| ids[(y as isize + dy) as usize * size + (x as isize + dx) as usize] == ids[i])
                });
            let d = g.iter().zip(r).map(|(a, b)| a.abs_diff(*b)).max().unwrap();
            if same_around {
                interior += (ids[i] != Coverage::NONE) as usize;
                worst = worst.max(d);
            } else if d > 2 {
                silhouette_diff += 1;
            }
        }
        eprintln!("{name}: {interior} interior pixels, worst difference {worst} codes, {silhouette_diff} edge pixels differ");
        assert!(interior > size * size / 8, "{name}: the mesh fills the view ({interior} interior pixels)");
        assert!(worst <= 2, "{name}: GPU and CPU previews differ by {worst} codes inside triangles");
        assert!(silhouette_diff < size * size / 100, "{name}: {silhouette_diff} edge pixels differ");
    }
}

#[test]
fn a_scene_bakes_mesh_jobs_as_bake_does_and_skips_them_when_up_to_date() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let field = waves(96, 64);
    common::write_gray16(
        &dir.join("h.png"),
        96,
        64,
        &field.texels().iter().map(|&v| ((v / 6.0).clamp(0.0, 1.0) * 65535.0).round() as u16).collect::<Vec<_>>(),
    );
    save(dir, "cube.gltf", &atlas_cube(), Write::default());
    std::fs::write(
        dir.join("scene.toml"),
        "[defaults]\noutput_dir = \"out\"\noutputs = [\"normal_png\", \"preview\"]\n\n\
         [[job]]\ninput = \"h.png\"\nmesh = \"cube.gltf\"\nstrength = 3.0\npadding = 5\nnormal_png = \"{stem}_object.png\"\npreview = \"{stem}_object_preview.png\"\n\n\
         [[job]]\ninput = \"h.png\"\nmesh = \"cube.gltf\"\nspace = \"tangent\"\nstrength = 3.0\nnormal_png = \"{stem}_tangent.png\"\npreview = \"{stem}_tangent_preview.png\"\n",
    )
    .unwrap();
    let Some(mut cmd) = cli() else { return };
    let out = cmd.args(["batch", "scene.toml", "--dry-run"]).current_dir(dir).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && stdout.contains("+ mesh object") && stdout.contains("+ mesh tangent"), "{stdout}");
    let out = cli().unwrap().args(["batch", "scene.toml", "--json", "r.json"]).current_dir(dir).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for (space, extra) in [("object", vec!["--padding", "5"]), ("tangent", vec!["--space", "tangent"])] {
        let file = format!("bake_{space}.png");
        let out = cli()
            .unwrap()
            .args(["bake", "h.png", "--mesh", "cube.gltf", "--strength", "3", "-o", &file])
            .args(&extra)
            .current_dir(dir)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let (a, b) = (std::fs::read(dir.join(&file)).unwrap(), std::fs::read(dir.join(format!("out/h_{space}.png"))).unwrap());
        assert!(a == b, "{space}: batch and bake outputs differ");
        assert!(dir.join(format!("out/h_{space}_preview.png")).exists());
    }
    // Up to date: skipped. Changing the mesh's buffer file (not the .gltf) re-bakes both.
    let out = cli().unwrap().args(["batch", "scene.toml", "--json", "r2.json"]).current_dir(dir).output().unwrap();
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("r2.json")).unwrap()).unwrap();
    assert!(out.status.success() && report["jobs"].as_array().unwrap().iter().all(|j| j["status"] == "skipped"), "{report}");
    let mut cube = atlas_cube();
    cube.positions.iter_mut().for_each(|p| p[0] *= 2.0);
    save(dir, "cube_wide.gltf", &cube, Write::default());
    std::fs::copy(dir.join("cube_wide.bin"), dir.join("cube.bin")).unwrap();
    let out = cli().unwrap().args(["batch", "scene.toml", "--json", "r3.json"]).current_dir(dir).output().unwrap();
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("r3.json")).unwrap()).unwrap();
    assert!(out.status.success() && report["jobs"].as_array().unwrap().iter().all(|j| j["status"] == "baked"), "{report}");
    // Mesh keys are checked where they stand.
    for (body, key) in [
        ("[[job]]\ninput = \"h.png\"\nspace = \"object\"\n", "space"),
        ("[[job]]\ninput = \"h.png\"\nmesh = \"cube.gltf\"\nspace = \"tangent\"\nheight_range = 0.1\n", "height_range"),
        ("[[job]]\ninput = \"h.png\"\nmesh = \"cube.gltf\"\npadding = 300\n", "padding"),
        ("[[job]]\ninput = \"h.png\"\nmesh = \"cube.gltf\"\noutputs = [\"derivatives\"]\n", "outputs"),
    ] {
        std::fs::write(dir.join("bad.toml"), body).unwrap();
        let out = cli().unwrap().args(["batch", "bad.toml"]).current_dir(dir).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{body}: {stderr}");
        assert!(stderr.contains(&format!(": {key}:")), "{body}: {stderr}");
    }
}
