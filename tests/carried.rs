//! What a transfer reads off the high mesh besides its normals, on lavapipe with validation on:
//! vertex colours against their closed form, textures through rotated high UVs against a
//! bilinear sample at the exact hit, an 8k checker against its box average (no aliasing), two
//! materials as exactly two colours, the curvature of a sphere and a cylinder, and the bad
//! inputs' one-line errors. The files are written here, byte by byte, and read back with the
//! `png` crate, apart from bumpbake's readers.

mod common;

use bumpbake::bake::transfer::Carried;
use bumpbake::math::mesh::carried::{id_colors, linear_to_srgb, srgb_to_linear};
use common::meshes::{grid_patch, uv_sphere, TestMesh, Write};
use std::path::Path;

/// A square [0, 1]² at height z, `n`×`n` quads, its UVs `uv(x, y)`.
fn square(n: u32, z: f64, uv: impl Fn(f64, f64) -> [f64; 2]) -> TestMesh {
    let mut m = TestMesh::default();
    grid_patch(&mut m, n, n, |s, t| ([s, t, z], [0.0, 0.0, 1.0], uv(s, t)));
    m
}

/// The low mesh: the unit square 0.001 above the high one, its UVs its positions.
fn write_low(dir: &Path) {
    common::meshes::write_obj(&square(1, 0.001, |x, y| [x, y]), &dir.join("low.obj"), Write::default());
}

/// Writes `m` as OBJ with its UVs, vertex colours (`v x y z r g b`, sRGB) where given, and the
/// triangles' materials: `groups` (first triangle, `o` name, `usemtl` name) in order.
fn write_obj_with(m: &TestMesh, path: &Path, mtl: Option<&str>, colours: Option<&[[f32; 3]]>, groups: &[(usize, &str, &str)]) {
    let mut s = String::new();
    if let Some(lib) = mtl {
        s += &format!("mtllib {lib}\n");
    }
    for (i, p) in m.positions.iter().enumerate() {
        match colours {
            Some(c) => s += &format!("v {} {} {} {} {} {}\n", p[0], p[1], p[2], c[i][0], c[i][1], c[i][2]),
            None => s += &format!("v {} {} {}\n", p[0], p[1], p[2]),
        }
    }
    for uv in &m.uvs {
        s += &format!("vt {} {}\n", uv[0], uv[1]);
    }
    s += "vn 0 0 1\n";
    for (t, tri) in m.indices.chunks_exact(3).enumerate() {
        for (first, o, mat) in groups {
            if *first == t {
                s += &format!("o {o}\nusemtl {mat}\n");
            }
        }
        let corner = |i: u32| if m.uvs.is_empty() { format!("{0}//1", i + 1) } else { format!("{0}/{0}/1", i + 1) };
        s += &format!("f {} {} {}\n", corner(tri[0]), corner(tri[1]), corner(tri[2]));
    }
    std::fs::write(path, s).unwrap();
}

/// An sRGB code of a linear value, 8 bits.
fn code(v: f64) -> f64 {
    (linear_to_srgb(v as f32) as f64 * 255.0).round()
}

fn run(dir: &Path, args: &[&str]) -> (Option<i32>, String, String) {
    let o = common::cli().unwrap().current_dir(dir).arg("transfer").args(args).output().unwrap();
    (o.status.code(), String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

/// The map's texel centre (column, row) in the unit square's coordinates.
fn centre(c: usize, r: usize, n: usize) -> (f64, f64) {
    ((c as f64 + 0.5) / n as f64, 1.0 - (r as f64 + 0.5) / n as f64)
}

#[test]
fn vertex_colours_match_their_closed_form() {
    if common::cli().is_none() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    write_low(d.path());
    // A 64×64 grid whose linear colour is (x, y, 0.25), stored as 16-bit sRGB in PLY.
    let m = square(64, 0.0, |x, y| [x, y]);
    let mut bytes = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nproperty ushort red\nproperty ushort green\nproperty ushort blue\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        m.positions.len(),
        m.indices.len() / 3
    )
    .into_bytes();
    let srgb16 = |v: f32| (linear_to_srgb(v) * 65535.0).round() as u16;
    for p in &m.positions {
        for v in p {
            bytes.extend(v.to_le_bytes());
        }
        for v in [p[0], p[1], 0.25] {
            bytes.extend(srgb16(v).to_le_bytes());
        }
    }
    for t in m.indices.chunks_exact(3) {
        bytes.push(3);
        t.iter().for_each(|&i| bytes.extend((i as i32).to_le_bytes()));
    }
    std::fs::write(d.path().join("high.ply"), bytes).unwrap();
    let (code_, _, stderr) = run(d.path(), &["low.obj", "high.ply", "-o", "n.png", "--size", "64", "--color", "c.png", "--color", "c.png"]);
    assert_eq!(code_, Some(2), "a flag given twice is clap's error: {stderr}");
    let (status, _, stderr) = run(d.path(), &["low.obj", "high.ply", "-o", "n.png", "--size", "64", "--samples", "4", "--color", "c.png"]);
    assert_eq!(status, Some(0), "{stderr}");
    let (w, _, c) = common::read_png_codes(&d.path().join("c.png"));
    let mut worst = 0f64;
    for r in 0..64 {
        for col in 0..64 {
            let (x, y) = centre(col, r, 64);
            let i = 3 * (r * w as usize + col);
            for (k, want) in [x, y, 0.25].into_iter().enumerate() {
                worst = worst.max((c[i + k] as f64 - code(want)).abs());
            }
        }
    }
    eprintln!("vertex colours: at most {worst} codes off the closed form");
    assert!(worst <= 1.0, "vertex colours off their closed form by {worst} codes");
}

#[test]
fn obj_and_gltf_colours_read_as_linear() {
    let d = tempfile::tempdir().unwrap();
    let m = square(1, 0.0, |x, y| [x, y]);
    let colours = [[0.5, 0.25, 1.0], [0.0, 1.0, 0.5], [0.2, 0.4, 0.6], [1.0, 1.0, 1.0]];
    write_obj_with(&m, &d.path().join("c.obj"), None, Some(&colours), &[]);
    // Through the transfer's own reader: each vertex's sRGB colour made linear.
    let read = bumpbake::io::mesh::load_high_mesh(&d.path().join("c.obj")).unwrap();
    for (p, c) in read.positions.iter().zip(&read.colors) {
        let k = m.positions.iter().position(|q| q == p).unwrap();
        assert_eq!(read.positions.len(), 4);
        for j in 0..3 {
            assert!((c[j] - srgb_to_linear(colours[k][j])).abs() < 1e-6);
        }
        assert_eq!(c[3], 1.0);
    }
    // glTF: COLOR_0 as normalized unsigned bytes, vec4, linear as stored.
    let positions: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let rgba: [[u8; 4]; 3] = [[255, 0, 0, 255], [0, 128, 0, 255], [0, 0, 51, 102]];
    let mut bin: Vec<u8> = positions.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
    bin.extend(rgba.iter().flatten());
    use base64::Engine as _;
    let uri = format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(&bin));
    let gltf = format!(
        r#"{{"asset":{{"version":"2.0"}},"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0,"name":"tri"}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"COLOR_0":1}}}}]}}],
        "buffers":[{{"byteLength":{},"uri":"{uri}"}}],
        "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":12}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
                     {{"bufferView":1,"componentType":5121,"normalized":true,"count":3,"type":"VEC4"}}]}}"#,
        bin.len()
    );
    std::fs::write(d.path().join("c.gltf"), gltf).unwrap();
    let read = bumpbake::io::mesh::load_high_mesh(&d.path().join("c.gltf")).unwrap();
    assert_eq!(read.colors.len(), 3);
    for (c, want) in read.colors.iter().zip(rgba) {
        for j in 0..4 {
            assert!((c[j] - want[j] as f32 / 255.0).abs() < 1e-6, "{c:?} {want:?}");
        }
    }
}

/// A smooth, periodic sRGB texture of `n`² texels: its linear value at texel (x, y).
fn smooth(x: f64, y: f64, n: f64) -> [f64; 3] {
    let t = std::f64::consts::TAU;
    [0.5 + 0.4 * (t * x / n).sin(), 0.5 + 0.4 * (t * 2.0 * y / n).cos(), 0.3 + 0.2 * (t * (x + y) / n).sin()]
}

#[test]
fn textures_read_through_rotated_high_uvs() {
    if common::cli().is_none() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    write_low(d.path());
    let n = 256usize;
    let texels: Vec<u8> = (0..n * n).flat_map(|i| smooth((i % n) as f64, (i / n) as f64, n as f64).map(|v| code(v) as u8)).collect();
    common::write_png(&d.path().join("tex.png"), n as u32, n as u32, png::ColorType::Rgb, png::BitDepth::Eight, &texels);
    std::fs::write(d.path().join("m.mtl"), "newmtl painted\nKd 1 1 1\nmap_Kd tex.png\n").unwrap();
    // The high UVs: the square turned 30° and scaled by 0.8 about its centre (past [0, 1] at
    // its corners, where the texture repeats).
    let (s, c) = (30f64.to_radians().sin(), 30f64.to_radians().cos());
    let uv = move |x: f64, y: f64| [0.5 + 0.8 * (c * (x - 0.5) - s * (y - 0.5)), 0.5 + 0.8 * (s * (x - 0.5) + c * (y - 0.5))];
    write_obj_with(&square(32, 0.0, uv), &d.path().join("high.obj"), Some("m.mtl"), None, &[(0, "high", "painted")]);
    let (status, _, stderr) = run(d.path(), &["low.obj", "high.obj", "-o", "n.png", "--size", "128", "--albedo", "a.png"]);
    assert_eq!(status, Some(0), "{stderr}");
    let (w, _, a) = common::read_png_codes(&d.path().join("a.png"));
    // The texture sampled bilinearly, in linear light, at the exact hit's UV.
    let decoded: Vec<[f64; 3]> = texels.chunks_exact(3).map(|p| [0, 1, 2].map(|k| srgb_to_linear(p[k] as f32 / 255.0) as f64)).collect();
    let at = |x: i64, y: i64| decoded[(y.rem_euclid(n as i64) * n as i64 + x.rem_euclid(n as i64)) as usize];
    let (mut worst, mut sum) = (0f64, 0f64);
    for r in 0..128 {
        for col in 0..128 {
            let (x, y) = centre(col, r, 128);
            let [u, v] = uv(x, y);
            let (px, py) = (u * n as f64 - 0.5, (1.0 - v) * n as f64 - 0.5);
            let (x0, y0) = (px.floor() as i64, py.floor() as i64);
            let (fx, fy) = (px - x0 as f64, py - y0 as f64);
            for k in 0..3 {
                let lerp = |a: f64, b: f64, f: f64| a + (b - a) * f;
                let want = lerp(lerp(at(x0, y0)[k], at(x0 + 1, y0)[k], fx), lerp(at(x0, y0 + 1)[k], at(x0 + 1, y0 + 1)[k], fx), fy);
                let e = (a[3 * (r * w as usize + col) + k] as f64 - code(want)).abs();
                worst = worst.max(e);
                sum += e;
            }
        }
    }
    eprintln!("rotated high UVs: at most {worst} codes, mean {:.3}, off the bilinear sample at the hit", sum / (3.0 * 128.0 * 128.0));
    assert!(worst <= 2.0, "the albedo is {worst} codes off the bilinear sample at the hit (mean {})", sum / (3.0 * 128.0 * 128.0));
}

#[test]
fn an_8k_checker_baked_to_512_does_not_alias() {
    if common::cli().is_none() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    write_low(d.path());
    // Checks of 3 texels, black and white: 16×16 texels a map texel, so each map texel's box
    // holds a different mix.
    let n = 8192usize;
    let check = |x: usize, y: usize| ((x / 3 + y / 3) % 2) as u8 * 255;
    let texels: Vec<u8> = (0..n * n).map(|i| check(i % n, i / n)).collect();
    common::write_png(&d.path().join("checker.png"), n as u32, n as u32, png::ColorType::Grayscale, png::BitDepth::Eight, &texels);
    std::fs::write(d.path().join("m.mtl"), "newmtl checker\nmap_Kd checker.png\n").unwrap();
    write_obj_with(&square(1, 0.0, |x, y| [x, y]), &d.path().join("high.obj"), Some("m.mtl"), None, &[(0, "high", "checker")]);
    let (status, _, stderr) = run(d.path(), &["low.obj", "high.obj", "-o", "n.png", "--size", "512", "--albedo", "a.png"]);
    assert_eq!(status, Some(0), "{stderr}");
    let (w, _, a) = common::read_png_codes(&d.path().join("a.png"));
    assert_eq!(w, 512);
    let (mut sum, mut point) = (0f64, 0f64);
    for r in 0..512 {
        for c in 0..512 {
            // The box average in linear light of the 16×16 texels under the map's texel.
            let white = (0..16).flat_map(|y| (0..16).map(move |x| (x, y))).filter(|&(x, y)| check(16 * c + x, 16 * r + y) == 255).count();
            let want = code(white as f64 / 256.0);
            sum += (a[3 * (r * 512 + c)] as f64 - want).abs();
            // What sampling the texel centre alone would give.
            point += (check(16 * c + 8, 16 * r + 8) as f64 - want).abs();
        }
    }
    let (mean, alias) = (sum / (512.0 * 512.0), point / (512.0 * 512.0));
    eprintln!("8k checker at 512²: {mean:.3} codes off its box average on average (a point sample: {alias:.1})");
    assert!(mean <= 1.0, "the albedo is {mean} codes off the checker's box average on average");
    assert!(alias > 20.0, "a point sample would be {alias} codes off: the test tells the two apart");
}

#[test]
fn two_materials_are_exactly_two_colours() {
    if common::cli().is_none() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    write_low(d.path());
    std::fs::write(d.path().join("m.mtl"), "newmtl stone\nKd 0.5 0.5 0.5\nnewmtl moss\nKd 0.1 0.6 0.2\n").unwrap();
    // The left half of a 16×16 grid (columns 0–7 of each row), then the right: grid_patch's
    // triangles run row by row, so the halves are reordered into two groups.
    let m = square(16, 0.0, |x, y| [x, y]);
    let (mut left, mut right) = (Vec::new(), Vec::new());
    for (q, quad) in m.indices.chunks_exact(6).enumerate() {
        if q % 16 < 8 { &mut left } else { &mut right }.extend_from_slice(quad);
    }
    let halves = TestMesh { indices: [left.clone(), right].concat(), ..m };
    let split = left.len() / 3;
    write_obj_with(&halves, &d.path().join("high.obj"), Some("m.mtl"), None, &[(0, "left", "stone"), (split, "right", "moss")]);
    let (status, stdout, stderr) = run(
        d.path(),
        &[
            "low.obj",
            "high.obj",
            "-o",
            "n.png",
            "--size",
            "64",
            "--samples",
            "4",
            "--material-id",
            "mid.png",
            "--object-id",
            "oid.png",
            "--albedo",
            "a.png",
            "--json",
        ],
    );
    assert_eq!(status, Some(0), "{stderr}");
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    // Each set's colours: the materials', the parts'.
    let colour = |set: [&str; 2], n: &str| {
        let names: Vec<String> = set.map(String::from).to_vec();
        id_colors(&names)[set.iter().position(|s| *s == n).unwrap()].map(|v| (v * 255.0).round() as u8)
    };
    let hex = |c: [u8; 3]| format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]);
    assert_eq!(json["carried"]["material_ids"]["stone"], hex(colour(["stone", "moss"], "stone")));
    assert_eq!(json["carried"]["object_ids"]["right"], hex(colour(["left", "right"], "right")));
    for (file, names) in [("mid.png", ["stone", "moss"]), ("oid.png", ["left", "right"])] {
        let (_, _, ids) = common::read_png_codes(&d.path().join(file));
        let mut seen: Vec<&[u16]> = ids.chunks_exact(3).collect();
        seen.sort();
        seen.dedup();
        assert_eq!(seen.len(), 2, "{file}: {} colours", seen.len());
        for r in 0..64 {
            for c in 0..64 {
                let want = colour(names, names[(c >= 32) as usize]).map(u16::from);
                assert_eq!(&ids[3 * (r * 64 + c)..3 * (r * 64 + c) + 3], &want, "{file}: texel ({c}, {r})");
            }
        }
    }
    // The albedo: each side's Kd, the boundary within a texel.
    let (_, _, a) = common::read_png_codes(&d.path().join("a.png"));
    for c in 0..64 {
        let want = if c < 32 { [0.5, 0.5, 0.5] } else { [0.1, 0.6, 0.2] };
        for k in 0..3 {
            assert!((a[3 * (10 * 64 + c) + k] as f64 - code(want[k])).abs() <= 1.0, "albedo at column {c}");
        }
    }
    // The preview takes the albedo's colours: moss green and stone grey both show; without an
    // albedo the surface is the settings' grey.
    let greens = |args: &[&str]| {
        let (status, _, stderr) = run(d.path(), args);
        assert_eq!(status, Some(0), "{stderr}");
        let (_, _, p) = common::read_png_of(&d.path().join("p.png"), png::ColorType::Rgba);
        let px: Vec<&[u16]> = p.chunks_exact(4).filter(|q| q[..3] != [30, 30, 30]).collect();
        let green = px.iter().filter(|q| q[1] as i32 > q[0] as i32 + 40).count();
        let grey = px.iter().filter(|q| (q[1] as i32 - q[0] as i32).abs() < 8 && q[0] > 60).count();
        (green as f64 / px.len() as f64, grey as f64 / px.len() as f64)
    };
    let (green, grey) = greens(&["low.obj", "high.obj", "-o", "n.png", "--size", "64", "--albedo", "a2.png", "--preview", "p.png"]);
    assert!(green > 0.2 && grey > 0.2, "the preview shows both materials: {green} green, {grey} grey");
    let (green, _) = greens(&["low.obj", "high.obj", "-o", "n.png", "--size", "64", "--preview", "p.png"]);
    assert_eq!(green, 0.0, "without an albedo the preview is the settings' colour");
    // The low mesh's UV islands: two quads whose UVs are apart make two colours.
    let mut low = square(1, 0.001, |x, y| [0.45 * x, y]);
    grid_patch(&mut low, 1, 1, |s, t| ([0.5 + 0.5 * s, t, 0.001], [0.0, 0.0, 1.0], [0.55 + 0.45 * s, t]));
    let mut left_half = square(1, 0.001, |x, y| [x, y]);
    left_half.positions.iter_mut().for_each(|p| p[0] *= 0.5);
    low.positions[..4].copy_from_slice(&left_half.positions);
    common::meshes::write_obj(&low, &d.path().join("two.obj"), Write::default());
    let (status, _, stderr) = run(d.path(), &["two.obj", "high.obj", "-o", "n2.png", "--size", "64", "--uv-islands", "uv.png"]);
    assert_eq!(status, Some(0), "{stderr}");
    let (_, _, uv) = common::read_png_codes(&d.path().join("uv.png"));
    let mut seen: Vec<&[u16]> = uv.chunks_exact(3).collect();
    seen.sort();
    seen.dedup();
    assert_eq!(seen.len(), 2, "two islands, padded over the whole map: {seen:?}");
}

/// Per texel: the curvature, the hit position, whether a ray hit.
type Curvatures = (Vec<f32>, Vec<[f32; 3]>, Vec<bool>);

/// The curvature the pass reads off `high` onto `low` at 128×64, with the texels' hit positions.
fn curvature_of(low: &TestMesh, high: &TestMesh) -> Option<Curvatures> {
    let mut baker = common::ray_baker()?;
    let d = tempfile::tempdir().unwrap();
    let low = common::low_mesh(low, d.path());
    let high = common::high_mesh(high);
    let carried =
        Carried { curvature: bumpbake::math::mesh::curvature::mean_curvature(&high.positions, &high.indices), ..Carried::default() };
    let job = bumpbake::bake::transfer::TransferJob {
        front: 0.05,
        back: 0.05,
        object_space: true,
        green: bumpbake::Green::Up,
        samples: 1,
        padding: 0,
        hits: true,
        maps: None,
        frame: Default::default(),
        ray_normals: Default::default(),
        ignore_backfaces: true,
    };
    let t = baker.transfer_carried(128, 64, &low, None, &high, None, &job, &carried).unwrap();
    common::assert_no_validation_messages(&baker);
    Some((t.carried.curvature, t.positions, t.hit))
}

#[test]
fn curvature_of_a_sphere_and_a_cylinder() {
    // A sphere of radius 2 (256×128 quads) over a coarse one: H = 1/R away from the poles.
    let r = 2.0f32;
    let scaled = |mut m: TestMesh, s: f32| {
        m.positions.iter_mut().for_each(|p| *p = p.map(|v| v * s));
        m
    };
    let Some((k, p, hit)) = curvature_of(&scaled(uv_sphere(32, 16), r), &scaled(uv_sphere(256, 128), r)) else { return };
    let (mut n, mut worst) = (0, 0f32);
    for ((k, p), hit) in k.iter().zip(&p).zip(&hit) {
        if *hit && p[1].abs() < 0.8 * r {
            worst = worst.max((k * r - 1.0).abs());
            assert!((k * r - 1.0).abs() < 0.02, "sphere: H = {k} at {p:?}, 1/R = {}", 1.0 / r);
            n += 1;
        }
    }
    eprintln!("sphere: H within {:.3} % of 1/R over {n} texels", 100.0 * worst);
    assert!(n > 4000, "{n} texels");
    // A tube of radius 1.5 and height 4, open at its ends: H = 1/(2R) away from them.
    let tube = |around: u32, along: u32, rr: f64| {
        let mut m = TestMesh::default();
        grid_patch(&mut m, around, along, |s, t| {
            let a = std::f64::consts::TAU * s;
            ([rr * a.sin(), 4.0 * t - 2.0, rr * a.cos()], [a.sin(), 0.0, a.cos()], [s, t])
        });
        m
    };
    let Some((k, p, hit)) = curvature_of(&tube(16, 4, 1.5), &tube(256, 64, 1.5)) else { return };
    let (mut n, mut worst) = (0, 0f32);
    for ((k, p), hit) in k.iter().zip(&p).zip(&hit) {
        if *hit && p[1].abs() < 1.8 {
            worst = worst.max((k * 3.0 - 1.0).abs());
            assert!((k * 3.0 - 1.0).abs() < 0.02, "cylinder: H = {k} at {p:?}, 1/(2R) = {}", 1.0 / 3.0);
            n += 1;
        }
    }
    eprintln!("cylinder: H within {:.3} % of 1/(2R) over {n} texels", 100.0 * worst);
    assert!(n > 6000, "{n} texels");
}

#[test]
fn bad_carried_inputs_are_one_line_and_write_nothing() {
    if common::cli().is_none() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    write_low(d.path());
    let plain = square(4, 0.0, |x, y| [x, y]);
    std::fs::write(d.path().join("m.mtl"), "newmtl painted\nmap_Kd missing.png\n").unwrap();
    write_obj_with(&plain, &d.path().join("high.obj"), Some("m.mtl"), None, &[(0, "rock", "painted")]);
    let expect = |args: &[&str], code: i32, says: &[&str]| {
        let (status, _, stderr) = run(d.path(), args);
        assert_eq!(status, Some(code), "{args:?}: {stderr}");
        // (A flag's error carries clap's pointer to --help, as every flag error does.)
        let lines = stderr.trim().lines().filter(|l| !l.starts_with("For more information")).count();
        assert_eq!(lines, 1, "{args:?}: one line: {stderr}");
        for s in says {
            assert!(stderr.contains(s), "{args:?}: says {s}: {stderr}");
        }
        assert!(!d.path().join("n.png").exists() && !d.path().join("out.png").exists(), "{args:?}: nothing written");
    };
    // A texture that is not there: the material and the file.
    expect(&["low.obj", "high.obj", "-o", "n.png", "--size", "16", "--albedo", "out.png"], 1, &["'painted'", "missing.png"]);
    // Colours asked of a part with none; a texture of a part with no UVs.
    expect(&["low.obj", "high.obj", "-o", "n.png", "--size", "16", "--color", "out.png"], 2, &["'rock'", "no vertex colours"]);
    std::fs::write(d.path().join("m.mtl"), "newmtl painted\nmap_Kd t.png\n").unwrap();
    common::write_png(&d.path().join("t.png"), 1, 1, png::ColorType::Rgb, png::BitDepth::Eight, &[1, 2, 3]);
    write_obj_with(
        &TestMesh { uvs: Vec::new(), ..plain.clone() },
        &d.path().join("bare.obj"),
        Some("m.mtl"),
        None,
        &[(0, "bare", "painted")],
    );
    expect(&["low.obj", "bare.obj", "-o", "n.png", "--size", "16", "--albedo", "out.png"], 2, &["'bare'", "no texture coordinates"]);
    // A slot no material has, a slot that is not one, and a colour of an unknown type.
    expect(
        &["low.obj", "high.obj", "-o", "n.png", "--size", "16", "--high-texture", "roughness=out.png"],
        2,
        &["no material", "texture for roughness"],
    );
    expect(&["low.obj", "high.obj", "-o", "n.png", "--size", "16", "--high-texture", "shine=out.png"], 2, &["'shine' is not a slot"]);
    let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty int red\nproperty int green\nproperty int blue\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 1 2 3\n1 0 0 1 2 3\n0 1 0 1 2 3\n3 0 1 2\n";
    std::fs::write(d.path().join("int.ply"), ply).unwrap();
    expect(
        &["low.obj", "int.ply", "-o", "n.png", "--size", "16", "--color", "out.png"],
        1,
        &["colour property 'red'", "uchar, ushort or float"],
    );
    // A missing MTL file is a warning, and the albedo is white.
    write_obj_with(&plain, &d.path().join("nomtl.obj"), Some("gone.mtl"), None, &[(0, "rock", "painted")]);
    let (status, _, stderr) = run(d.path(), &["low.obj", "nomtl.obj", "-o", "n.png", "--size", "16", "--albedo", "out.png"]);
    assert_eq!(status, Some(0), "{stderr}");
    assert!(stderr.contains("warning") && stderr.contains("gone.mtl") || stderr.contains("MTL"), "{stderr}");
    let (_, _, a) = common::read_png_codes(&d.path().join("out.png"));
    assert!(a.iter().all(|&v| v == 255), "white without its MTL");
}

#[test]
fn a_scene_writes_the_carried_maps_and_rebakes_when_a_texture_changes() {
    if common::cli().is_none() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    write_low(d.path());
    common::write_png(
        &d.path().join("t.png"),
        2,
        2,
        png::ColorType::Rgb,
        png::BitDepth::Eight,
        &[200, 10, 10, 10, 200, 10, 10, 10, 200, 90, 90, 90],
    );
    std::fs::write(d.path().join("m.mtl"), "newmtl painted\nmap_Kd t.png\nmap_d t.png\n").unwrap();
    write_obj_with(&square(4, 0.0, |x, y| [x, y]), &d.path().join("high.obj"), Some("m.mtl"), None, &[(0, "rock", "painted")]);
    let scene = "[[job]]\nmesh = \"low.obj\"\nhigh = \"high.obj\"\nsize = 16\noutputs = [\"normal_png\"]\nalbedo = \"{stem}_albedo.png\"\nmaterial_id = \"{stem}_id.png\"\ncurvature = \"{stem}_k.exr\"\nhigh_texture = [\"opacity={stem}_opacity.png\"]\n";
    std::fs::write(d.path().join("s.toml"), scene).unwrap();
    let batch = || {
        let o = common::cli().unwrap().current_dir(d.path()).args(["batch", "s.toml"]).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(o.status.success(), "{stderr}");
        stderr
    };
    let first = batch();
    assert!(first.contains("1 baked"), "{first}");
    for f in ["low_n.png", "low_albedo.png", "low_id.png", "low_k.exr", "low_opacity.png"] {
        assert!(d.path().join(f).exists(), "{f}: {first}");
    }
    assert!(batch().contains("1 skipped"));
    // The texture is an input: changed, the job bakes again.
    common::write_png(&d.path().join("t.png"), 1, 1, png::ColorType::Rgb, png::BitDepth::Eight, &[1, 2, 3]);
    let again = batch();
    assert!(again.contains("1 baked"), "{again}");
    let (_, _, a) = common::read_png_codes(&d.path().join("low_albedo.png"));
    assert_eq!(&a[..3], &[1, 2, 3]);
}

#[test]
fn colour_maps_as_dds_and_ktx2_carry_their_mips() {
    if common::cli().is_none() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    write_low(d.path());
    let m = square(16, 0.0, |x, y| [x, y]);
    let colours: Vec<[f32; 3]> = m.positions.iter().map(|p| [p[0], p[1], 0.3]).collect();
    write_obj_with(&m, &d.path().join("high.obj"), None, Some(&colours), &[]);
    for out in ["c.png", "c.dds", "c.ktx2"] {
        let (status, _, stderr) = run(d.path(), &["low.obj", "high.obj", "-o", "n.png", "--size", "64", "--color", out]);
        assert_eq!(status, Some(0), "{out}: {stderr}");
    }
    let (_, _, png) = common::read_png_codes(&d.path().join("c.png"));
    // KTX2: R8G8B8A8_SRGB (43), 7 levels; level 0 is the PNG's codes, alpha 255.
    let k = std::fs::read(d.path().join("c.ktx2")).unwrap();
    let word = |at: usize| u32::from_le_bytes(k[at..at + 4].try_into().unwrap());
    assert_eq!(&k[..12], b"\xABKTX 20\xBB\r\n\x1A\n");
    assert_eq!((word(12), word(20), word(24), word(40)), (43, 64, 64, 7));
    let (offset, length) =
        (u64::from_le_bytes(k[80..88].try_into().unwrap()) as usize, u64::from_le_bytes(k[88..96].try_into().unwrap()) as usize);
    assert_eq!(length, 64 * 64 * 4);
    let level0: Vec<u16> = k[offset..offset + length].chunks_exact(4).flat_map(|t| [t[0] as u16, t[1] as u16, t[2] as u16]).collect();
    assert_eq!(level0, png);
    assert!(k[offset..offset + length].chunks_exact(4).all(|t| t[3] == 255));
    // DDS, read by OpenImageIO: level 0 the PNG's codes, level 1 the box average in linear light.
    let Some(o) = common::tool(
        "oiiotool",
        &[d.path().join("c.dds").to_str().unwrap(), "-o", d.path().join("d0.png").to_str().unwrap()],
        "openimageio-tools",
    ) else {
        return;
    };
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let args = [
        d.path().join("c.dds").to_str().unwrap().to_string(),
        "--selectmip".into(),
        "1".into(),
        "-o".into(),
        d.path().join("d1.png").to_str().unwrap().to_string(),
    ];
    let o = common::tool("oiiotool", &args.iter().map(String::as_str).collect::<Vec<_>>(), "openimageio-tools").unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (_, _, d0) = common::read_png_of(&d.path().join("d0.png"), png::ColorType::Rgba);
    let d0: Vec<u16> = d0.chunks_exact(4).flat_map(|t| [t[0], t[1], t[2]]).collect();
    assert_eq!(d0, png, "the DDS's level 0 is the PNG");
    let (w1, _, d1) = common::read_png_of(&d.path().join("d1.png"), png::ColorType::Rgba);
    assert_eq!(w1, 32);
    let lin = |c: u16| srgb_to_linear(c as f32 / 255.0) as f64;
    for r in 0..32 {
        for c in 0..32 {
            for k in 0..3 {
                let mean = (0..4).map(|q| lin(png[3 * ((2 * r + q / 2) * 64 + 2 * c + q % 2) + k])).sum::<f64>() / 4.0;
                assert!((d1[4 * (r * 32 + c) + k] as f64 - code(mean)).abs() <= 1.0, "level 1 at ({c}, {r})");
            }
        }
    }
}
