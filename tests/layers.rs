//! Layers on lavapipe with validation on, against the f64 reference (`math::layers`): identity,
//! tiling by the chain rule, masks, detail normal maps (slope mode and the three blends), and
//! through the binary: scenes with layers cached, and bad layers refused writing nothing.

mod common;

use bumpbake::bake::{LayerField, LayerInput, Request};
use bumpbake::math::layers::{apply_layers, normal_slopes, ReferenceLayer};
use bumpbake::math::reference;
use bumpbake::{BakeSettings, Baked, Baker, HeightField, Outputs, SampleDepth, Scale, UvTransform, Wrap};
use bumpbake::{Blend, LayerKind, LayerSettings};
use common::{angle_deg, assert_no_validation_messages, cli, widen, write_gray16, Rng};
use std::path::Path;

fn random_field(w: u32, h: u32, seed: u64) -> HeightField {
    let mut rng = Rng(seed);
    HeightField::from_fn(w, h, SampleDepth::F32, |_, _| rng.next_f64() as f32)
}

/// A smooth field (sums of sinusoids that tile), so the bilinear blend of gradients is meaningful.
fn smooth_field(w: u32, h: u32, seed: f64) -> HeightField {
    use std::f64::consts::TAU;
    HeightField::from_fn(w, h, SampleDepth::F32, |c, r| {
        let (u, v) = (c as f64 / w as f64, r as f64 / h as f64);
        ((TAU * (2.0 * u + seed)).sin() * (TAU * 3.0 * v).cos() + 0.5 * (TAU * (5.0 * u + 2.0 * v + seed)).sin()) as f32
    })
}

fn bake_layered(
    baker: &mut Baker,
    base: &HeightField,
    s: &BakeSettings,
    layers: &[(LayerSettings, LayerInput)],
    outputs: Outputs,
) -> Baked {
    let inputs: Vec<LayerInput> = layers.iter().map(|(l, i)| LayerInput { settings: *l, ..i.clone() }).collect();
    let baked = baker.bake_request(base, Request { layers: &inputs, ..Request::new(base, *s, outputs) }).unwrap();
    assert_no_validation_messages(baker);
    baked
}

/// The reference slopes and normals of a layered bake.
fn reference(base: &HeightField, s: &BakeSettings, layers: &[(LayerSettings, LayerInput)]) -> (Vec<[f64; 2]>, Vec<[f64; 3]>) {
    let (w, h) = (base.width(), base.height());
    let refs: Vec<ReferenceLayer<'_>> =
        layers.iter().map(|(l, i)| ReferenceLayer { settings: *l, data: i.as_data(), mask: i.mask.as_deref() }).collect();
    let b = apply_layers(reference::bake(base, s).derivatives, &s.surface, (w, h), &refs);
    let n = b.iter().enumerate().map(|(i, d)| reference::normal_at(s, i as u32 % w, i as u32 / w, w, h, d[0], d[1])).collect();
    (b, n)
}

/// The largest derivative error (relative to 1 + |B|) and normal angle (degrees) against the
/// reference.
fn errors(baked: &Baked, want: &(Vec<[f64; 2]>, Vec<[f64; 3]>)) -> (f64, f64) {
    let d = baked.derivatives().expect("derivatives asked for");
    let n = baked.normals().expect("normals asked for");
    let mut de: f64 = 0.0;
    for (g, r) in d.texels.iter().zip(&want.0) {
        for k in 0..2 {
            de = de.max((g[k] as f64 - r[k]).abs() / (1.0 + r[k].abs()));
        }
    }
    let ae = n.texels.iter().zip(&want.1).map(|(g, r)| angle_deg(widen(*g), *r)).fold(0.0, f64::max);
    (de, ae)
}

fn heights(field: HeightField) -> LayerInput {
    LayerInput { settings: LayerSettings::default(), data: LayerField::Heights(field), mask: None }
}

fn height_layer(strength: f64) -> LayerSettings {
    LayerSettings { scale: [strength, strength], ..Default::default() }
}

#[test]
fn two_layers_at_the_base_size_equal_one_bake_of_the_summed_heights() {
    let Some(mut baker) = common::baker() else { return };
    let (h1, h2, h3) = (random_field(61, 47, 1), random_field(61, 47, 2), random_field(61, 47, 3));
    let (s1, s2, s3) = (2.0, -3.0, 0.5);
    let summed = HeightField::from_fn(61, 47, SampleDepth::F32, |c, r| {
        (s1 * h1.at(c, r) as f64 + s2 * h2.at(c, r) as f64 + s3 * h3.at(c, r) as f64) as f32
    });
    let base = BakeSettings { scale: Scale::strength(s1), ..Default::default() };
    let layers = [(height_layer(s2), heights(h2.clone())), (height_layer(s3), heights(h3.clone()))];
    let got = bake_layered(&mut baker, &h1, &base, &layers, Outputs::ALL);
    let one = baker.bake(&summed, &BakeSettings::default(), Outputs::ALL).unwrap();
    let (a, b) = (got.into_derivatives().unwrap(), one.into_derivatives().unwrap());
    let worst = a.texels.iter().zip(&b.texels).flat_map(|(x, y)| (0..2).map(move |k| (x[k] - y[k]).abs() as f64)).fold(0.0, f64::max);
    eprintln!("identity: largest |ΔB| {worst:.3e} against one bake of S1h1 + S2h2 + S3h3");
    assert!(worst <= 1e-6 * 8.0, "identity: {worst}");

    // One layer on a base of strength 0 is exactly the layer's own bake.
    let zero = BakeSettings { scale: Scale::strength(0.0), ..Default::default() };
    let only = bake_layered(&mut baker, &h1, &zero, &[(height_layer(2.5), heights(h2.clone()))], Outputs::ALL);
    let alone = baker.bake(&h2, &BakeSettings { scale: Scale::strength(2.5), ..Default::default() }, Outputs::ALL).unwrap();
    assert_eq!(only.derivatives().unwrap().texels, alone.derivatives().unwrap().texels, "bit-identical slopes");
    let worst = only
        .normals()
        .unwrap()
        .texels
        .iter()
        .zip(&alone.normals().unwrap().texels)
        .map(|(a, b)| angle_deg(widen(*a), widen(*b)))
        .fold(0.0, f64::max);
    assert!(worst < 1e-4, "a single layer's normals: {worst}°");
}

#[test]
fn tiled_details_follow_the_chain_rule_of_the_reference() {
    let Some(mut baker) = common::baker_with(Some(96)) else { return };
    let base = smooth_field(256, 256, 0.1);
    let s = BakeSettings { scale: Scale::strength(4.0), ..Default::default() };
    for (size, factor) in [(64, 1.0), (128, 2.0)] {
        let detail = smooth_field(size, size, 0.37);
        let tiled = LayerSettings {
            scale: [3.0, 3.0],
            uv: UvTransform { scale: [4.0, 4.0], ..UvTransform::IDENTITY },
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::Repeat,
            kernel: bumpbake::Kernel::Scharr,
            ..Default::default()
        };
        let map = bumpbake::math::layers::layer_map(&tiled.uv, (size, size), (256, 256));
        assert_eq!(map.j, [[factor, 0.0], [0.0, factor]]);
        let layers = [(tiled, heights(detail.clone()))];
        let got = bake_layered(&mut baker, &base, &s, &layers, Outputs::ALL);
        let (de, ae) = errors(&got, &reference(&base, &s, &layers));
        eprintln!("tiling {size}² × 4 over 256² (slopes at factor {factor}), 96² tiles: derivative error {de:.2e}, normal {ae:.2e}°");
        assert!(de < 1e-4 && ae < 1e-3, "{size}: {de} {ae}");
        // A rotated, offset, non-square transform too.
        let turned = LayerSettings { uv: UvTransform { scale: [3.0, 2.0], offset: [0.3, -0.1], rotate_deg: 25.0 }, ..tiled };
        let layers = [(turned, heights(detail))];
        let (de, ae) = errors(&bake_layered(&mut baker, &base, &s, &layers, Outputs::ALL), &reference(&base, &s, &layers));
        eprintln!("  rotated 25°, scale 3×2, offset: derivative error {de:.2e}, normal {ae:.2e}°");
        assert!(de < 1e-4 && ae < 1e-3, "{size} rotated: {de} {ae}");
    }
}

#[test]
fn a_masked_layer_matches_the_reference_and_scales_slopes_not_heights() {
    let Some(mut baker) = common::baker_with(Some(40)) else { return };
    let base = smooth_field(100, 70, 0.2);
    let s = BakeSettings { scale: Scale::strength(2.0), ..Default::default() };
    let detail = smooth_field(50, 35, 0.6);
    let mask: Vec<f32> = (0..100 * 70).map(|i| if (i % 100) < 60 { 1.0 } else { ((i / 100) as f32 / 69.0).powi(2) }).collect();
    let layer =
        LayerSettings { scale: [5.0, 5.0], masked: true, wrap_u: Wrap::Mirror, kernel: bumpbake::Kernel::Central4, ..Default::default() };
    let layers = [(layer, LayerInput { settings: LayerSettings::default(), data: LayerField::Heights(detail), mask: Some(mask.clone()) })];
    let got = bake_layered(&mut baker, &base, &s, &layers, Outputs::ALL);
    let (de, ae) = errors(&got, &reference(&base, &s, &layers));
    eprintln!("mask (40² tiles, central4, mirror): derivative error {de:.2e}, normal {ae:.2e}°");
    assert!(de < 1e-5 && ae < 1e-3, "{de} {ae}");
    // Where the mask is 0 the base alone remains, bit for bit.
    let zero_mask = vec![0.0; 100 * 70];
    let off = [(layer, LayerInput { settings: LayerSettings::default(), data: layers[0].1.data.clone(), mask: Some(zero_mask) })];
    let masked_out = bake_layered(&mut baker, &base, &s, &off, Outputs::ALL);
    let alone = baker.bake(&base, &s, Outputs::ALL).unwrap();
    assert_eq!(masked_out.into_derivatives().unwrap().texels, alone.into_derivatives().unwrap().texels);
}

/// A baked tangent-space normal map read as a layer: its slopes as the loader makes them.
fn normal_layer(normals: &bumpbake::NormalMap) -> LayerInput {
    let slopes = normals.texels.iter().map(|n| normal_slopes(*n)).collect();
    LayerInput {
        settings: LayerSettings::default(),
        data: LayerField::Slopes { width: normals.width, height: normals.height, slopes },
        mask: None,
    }
}

#[test]
fn detail_normal_maps_add_as_slopes_and_blend_by_the_published_formulas() {
    let Some(mut baker) = common::baker() else { return };
    let base = smooth_field(96, 80, 0.3);
    let s = BakeSettings { scale: Scale::strength(3.0), ..Default::default() };
    let detail = smooth_field(48, 40, 0.8);
    let ds = BakeSettings { scale: Scale::strength(2.0), wrap_u: Wrap::Repeat, wrap_v: Wrap::Repeat, ..Default::default() };
    let detail_normals = baker.bake(&detail, &ds, Outputs::NORMALS).unwrap().into_normals().unwrap();
    let uv = UvTransform { scale: [2.0, 2.0], ..UvTransform::IDENTITY };
    let as_heights = LayerSettings { scale: [2.0, 2.0], uv, wrap_u: Wrap::Repeat, wrap_v: Wrap::Repeat, ..Default::default() };
    let as_normals = LayerSettings { kind: LayerKind::Normal, scale: [1.0, 1.0], ..as_heights };
    let by_heights = bake_layered(&mut baker, &base, &s, &[(as_heights, heights(detail))], Outputs::NORMALS);
    let by_normals = bake_layered(&mut baker, &base, &s, &[(as_normals, normal_layer(&detail_normals))], Outputs::NORMALS);
    let (a, b) = (by_heights.into_normals().unwrap(), by_normals.into_normals().unwrap());
    let worst = a.texels.iter().zip(&b.texels).map(|(x, y)| angle_deg(widen(*x), widen(*y))).fold(0.0, f64::max);
    eprintln!("a detail normal map in slope mode against its heights as a height layer: {worst:.2e}° at most");
    assert!(worst < 0.01, "{worst}°");

    for blend in [Blend::Udn, Blend::Whiteout, Blend::Rnm] {
        let l = LayerSettings { blend, scale: [0.8, 0.8], ..as_normals };
        let layers = [(l, normal_layer(&detail_normals))];
        let got = bake_layered(&mut baker, &base, &s, &layers, Outputs::ALL);
        let (de, ae) = errors(&got, &reference(&base, &s, &layers));
        eprintln!("{blend:?}: derivative error {de:.2e}, normal {ae:.2e}° against the formula");
        assert!(de < 1e-4 && ae < 1e-3, "{blend:?}: {de} {ae}");
    }
}

#[test]
fn layers_on_the_sphere_and_a_sampled_base_go_through_the_same_frames() {
    let Some(mut baker) = common::baker_with(Some(48)) else { return };
    let base = smooth_field(128, 64, 0.4);
    let sphere = BakeSettings {
        scale: Scale::strength(0.03),
        surface: bumpbake::Surface::Sphere { radius: 2.0 },
        wrap_u: Wrap::Repeat,
        ..Default::default()
    };
    let layer = LayerSettings {
        scale: [0.01, 0.01],
        uv: UvTransform { scale: [3.0, 3.0], ..UvTransform::IDENTITY },
        wrap_u: Wrap::Repeat,
        wrap_v: Wrap::Repeat,
        ..Default::default()
    };
    let layers = [(layer, heights(smooth_field(32, 32, 0.9)))];
    let (de, ae) = errors(&bake_layered(&mut baker, &base, &sphere, &layers, Outputs::ALL), &reference(&base, &sphere, &layers));
    eprintln!("sphere: derivative error {de:.2e}, normal {ae:.2e}°");
    assert!(de < 1e-4 && ae < 1e-3, "sphere: {de} {ae}");
    let sampled = BakeSettings {
        scale: Scale::strength(2.0),
        uv: UvTransform { scale: [2.0, 1.0], ..UvTransform::IDENTITY },
        wrap_u: Wrap::Repeat,
        wrap_v: Wrap::Repeat,
        ..Default::default()
    };
    let layers = [(LayerSettings { scale: [4.0, 4.0], ..layer }, heights(smooth_field(32, 32, 0.9)))];
    let (de, ae) = errors(&bake_layered(&mut baker, &base, &sampled, &layers, Outputs::ALL), &reference(&base, &sampled, &layers));
    eprintln!("sampled base: derivative error {de:.2e}, normal {ae:.2e}°");
    assert!(de < 1e-4 && ae < 1e-3, "sampled base: {de} {ae}");
}

fn run(cmd: &mut std::process::Command) -> std::process::Output {
    cmd.output().unwrap()
}

fn maps(dir: &Path) {
    let mut rng = Rng(9);
    let base: Vec<u16> = (0..64 * 48).map(|_| (rng.next_f64() * 65535.0) as u16).collect();
    write_gray16(&dir.join("base.png"), 64, 48, &base);
    let detail: Vec<u16> = (0..16 * 16).map(|_| (rng.next_f64() * 65535.0) as u16).collect();
    write_gray16(&dir.join("rock.png"), 16, 16, &detail);
    let mask: Vec<u16> = (0..64 * 48).map(|i| if i % 64 < 32 { 65535 } else { 0 }).collect();
    write_gray16(&dir.join("mask.png"), 64, 48, &mask);
}

#[test]
fn bad_layers_fail_with_one_line_naming_the_layer_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    maps(dir);
    let small_mask: Vec<u16> = vec![65535; 32 * 24];
    write_gray16(&dir.join("small_mask.png"), 32, 24, &small_mask);
    // A "normal map" pointing into the surface everywhere: blue 0.
    common::write_png(&dir.join("inward.png"), 4, 4, png::ColorType::Rgb, png::BitDepth::Eight, &[128, 128, 0].repeat(16));
    let cases = [
        ("missing.png,strength=2", "layer 2 (missing.png): missing.png", 1),
        ("rock.png,mask=small_mask.png", "the output's size, 64x48", 2),
        ("inward.png,kind=normal", "n_z > 0", 2),
        ("rock.png,blend=rnm", "kind=normal", 2),
    ];
    for (layer, says, code) in cases {
        let Some(mut cmd) = cli() else { return };
        let out = run(cmd.current_dir(dir).args(["bake", "base.png", "-o", "n.png", "--layer", "rock.png", "--layer", layer]));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{layer}: {err}");
        // Usage errors add clap's usual pointer to --help on a line of its own.
        let lines = err.trim().lines().filter(|l| !l.starts_with("For more information")).count();
        assert_eq!(lines, 1, "{layer}: one line: {err}");
        assert!(err.contains(says) && err.contains("layer 2"), "{layer}: {err}");
        assert!(!dir.join("n.png").exists(), "{layer}: nothing written");
    }
    // A value the parser refuses is clap's usage error, naming the key.
    let Some(mut cmd) = cli() else { return };
    let out = run(cmd.current_dir(dir).args(["bake", "base.png", "-o", "n.png", "--layer", "rock.png,kernel=sobbel"]));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(err.contains("--layer") && err.contains("kernel: unknown kernel 'sobbel'"), "{err}");
}

#[test]
fn scenes_with_layers_are_cached_and_rebake_when_a_layer_or_its_mask_changes() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    maps(dir);
    std::fs::write(
        dir.join("scene.toml"),
        r#"[defaults]
output_dir = "out"
outputs = ["normal_png", "derivatives"]
strength = 2

[[job]]
input = "base.png"

[[job.layer]]
input = "rock.png"
strength = 3
uv_scale = [4, 4]
mask = "mask.png"
"#,
    )
    .unwrap();
    let batch = |args: &[&str]| -> Option<(serde_json::Value, String)> {
        let mut cmd = cli()?;
        let out = run(cmd.current_dir(dir).arg("batch").arg("scene.toml").args(["--json", "r.json"]).args(args));
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{stdout}");
        let report = std::fs::read_to_string(dir.join("r.json")).ok().map(|t| serde_json::from_str(&t).unwrap()).unwrap_or_default();
        Some((report, stdout))
    };
    let status = |r: &serde_json::Value| r["jobs"][0]["status"].as_str().unwrap_or_default().to_string();
    let Some((_, dry)) = batch(&["--dry-run"]) else { return };
    assert!(dry.contains("layer 1") && dry.contains("from slopes"), "the dry run lists the layer passes: {dry}");
    let Some((r, _)) = batch(&[]) else { return };
    assert_eq!(status(&r), "baked");
    let first = std::fs::read(dir.join("out/base_n.png")).unwrap();
    assert_eq!(status(&batch(&[]).unwrap().0), "skipped", "nothing changed");
    let mask: Vec<u16> = (0..64 * 48).map(|i| if i % 64 < 16 { 65535 } else { 0 }).collect();
    write_gray16(&dir.join("mask.png"), 64, 48, &mask);
    assert_eq!(status(&batch(&[]).unwrap().0), "baked", "the mask changed");
    assert_ne!(std::fs::read(dir.join("out/base_n.png")).unwrap(), first);
    assert_eq!(status(&batch(&[]).unwrap().0), "skipped");
    let detail: Vec<u16> = (0..16 * 16).map(|i| (i * 200) as u16).collect();
    write_gray16(&dir.join("rock.png"), 16, 16, &detail);
    assert_eq!(status(&batch(&[]).unwrap().0), "baked", "the layer's input changed");
}

/// BLAKE3 of a file, hex.
fn digest(path: &Path) -> String {
    blake3::hash(&std::fs::read(path).unwrap()).to_hex().to_string()
}

#[test]
fn a_job_without_layers_runs_one_pass_and_writes_todays_bytes() {
    // The plan: the bake alone, no layer buffer.
    let spec = bumpbake::job::JobSpec { output: vec!["n.png".into()], derivatives: Some("d.exr".into()), ..Default::default() };
    let job = bumpbake::job::resolve(&spec, "h.png".into(), "h.png".into(), &bumpbake::job::Origin::Flags).unwrap();
    let plan = bumpbake::job::JobPlan::new(&job).unwrap();
    assert_eq!(plan.passes.len(), 1, "{plan}");
    let Some(baker) = common::baker() else { return };
    let bake_plan = baker.plan(&plan.request(&job, (256, 256), &[], plan.packing, false).unwrap()).unwrap();
    assert!(bake_plan.layers.is_empty());
    assert!(bake_plan
        .buffers
        .iter()
        .all(|b| !matches!(b.role, bumpbake::bake::plan::BufferRole::Slopes | bumpbake::bake::plan::BufferRole::Mask(_))));
    // The bytes the release before layers wrote for the bundled example on lavapipe (BLAKE3,
    // pinned from that build; other devices round differently and are not pinned). Its EXR
    // default was PIZ, named here since ZIP became the default: the writer bumpbake has since
    // gives PIZ's bytes unchanged.
    if !baker.device().name.contains("llvmpipe") {
        eprintln!("\n*** not lavapipe: the pinned bytes of the release before layers are not compared here\n");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/height.png");
    let pinned = [
        (vec!["-o", "a.png", "--strength", "8"], vec![("a.png", "9029b39aa2924dca06897d1408bf1efcd60aa05341fc5465c6f5e5697dc18030")]),
        (
            vec![
                "-o",
                "e.exr",
                "--depth",
                "f32",
                "--derivatives",
                "d.exr",
                "--kernel",
                "scharr",
                "--wrap",
                "repeat",
                "--compression",
                "piz",
            ],
            vec![
                ("e.exr", "50c07b79e0399ee55e1fcbe994ea2fa6f5f73990d348718dfb215b7bb28d1b6d"),
                ("d.exr", "f23cdff68676de5b8a079c2ddf8a07f17a8c4be2e90ea3d554caee0cc917ff76"),
            ],
        ),
    ];
    for (args, files) in pinned {
        let Some(mut cmd) = cli() else { return };
        let out = run(cmd.current_dir(tmp.path()).arg("bake").arg(&example).args(&args));
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        for (file, want) in files {
            assert_eq!(digest(&tmp.path().join(file)), want, "{file} ({args:?}): not the bytes of the release before layers");
        }
    }
}

#[test]
fn a_mesh_bakes_the_summed_slopes_through_its_frames() {
    use bumpbake::bake::MeshJob;
    use bumpbake::math::mesh::{self as mm, MeshScale};
    let Some(mut baker) = common::baker() else { return };
    let loaded = bumpbake::io::load_mesh(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cube.obj")).unwrap();
    let (w, h) = (96, 64);
    let base = smooth_field(w, h, 0.5);
    let settings = BakeSettings::default();
    let detail = smooth_field(24, 24, 0.2);
    for job in [
        MeshJob { scale: MeshScale::Strength(2.0), padding: 4, object_space: true },
        MeshJob { scale: MeshScale::Strength(2.0), padding: 4, object_space: false },
    ] {
        // The layer's strength 3, in the core bake's units.
        let [sx, sy] = job.layer_scale([3.0, 3.0]).unwrap();
        let layer = LayerSettings {
            scale: [sx, sy],
            uv: UvTransform { scale: [2.0, 2.0], ..UvTransform::IDENTITY },
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::Repeat,
            ..Default::default()
        };
        let input = heights(detail.clone());
        let got = baker.bake_mesh(&base, &settings, &loaded.mesh, &job, &[LayerInput { settings: layer, ..input.clone() }]).unwrap();
        assert_no_validation_messages(&baker);
        let core = BakeSettings { scale: job.core_scale(), ..settings };
        let refs = [ReferenceLayer { settings: layer, data: input.as_data(), mask: None }];
        let g = apply_layers(reference::bake(&base, &core).derivatives, &core.surface, (w, h), &refs);
        let normals: Vec<[f64; 3]> = g.iter().map(|d| bumpbake::math::flat_normal(d[0], d[1])).collect();
        let tangent = (!job.object_space).then_some(normals.as_slice());
        let (want, _) = mm::bake::reference_bake(&loaded.mesh, &g, tangent, w, h, job.scale, (Wrap::Clamp, Wrap::Clamp), job.padding);
        let worst = got
            .normals
            .texels
            .iter()
            .zip(&want)
            .filter(|(_, r)| r.iter().any(|&v| v != 0.0))
            .map(|(g, r)| angle_deg(widen(*g), *r))
            .fold(0.0, f64::max);
        eprintln!("mesh ({}) with a layer: {worst:.2e}° from the reference", if job.object_space { "object" } else { "tangent" });
        assert!(worst < 0.05, "{worst}°");
    }
}

#[test]
fn layered_bakes_stream_in_bands_with_every_output_and_write_the_bytes_of_a_whole_bake() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let mut rng = Rng(21);
    let base: Vec<u16> = (0..300 * 200).map(|_| (rng.next_f64() * 65535.0) as u16).collect();
    write_gray16(&dir.join("base.png"), 300, 200, &base);
    let detail: Vec<u16> = (0..32 * 32).map(|_| (rng.next_f64() * 65535.0) as u16).collect();
    write_gray16(&dir.join("rock.png"), 32, 32, &detail);
    let mask: Vec<u16> = (0..300 * 200).map(|i| ((i % 300) * 218) as u16).collect();
    write_gray16(&dir.join("mask.png"), 300, 200, &mask);
    let outputs = ["n.png", "n.exr", "n.dds", "n.ktx2", "d.exr"];
    // A detail normal map too, which the staging path copies into device-local memory.
    let Some(mut cmd) = cli() else { return };
    let out = run(cmd.current_dir(dir).args(["bake", "rock.png", "--wrap", "repeat", "-o", "rock_n.png"]));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let bake = |extra: &[&str]| -> Option<Vec<Vec<u8>>> {
        let mut cmd = cli()?;
        let args = [
            "bake",
            "base.png",
            "--layer",
            "rock.png,strength=3,uv_scale=6,4,uv_rotate=10",
            "--layer",
            "rock.png,kernel=scharr,mask=mask.png,uv_scale=2",
            "--layer",
            "rock_n.png,kind=normal,blend=rnm,uv_scale=3,strength=0.5",
            "-o",
            "n.png",
            "-o",
            "n.exr",
            "-o",
            "n.dds",
            "-o",
            "n.ktx2",
            "--derivatives",
            "d.exr",
            "--timings",
        ];
        let out = run(cmd.current_dir(dir).args(args).args(extra));
        let text = String::from_utf8_lossy(&out.stderr).into_owned() + &String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{extra:?}: {text}");
        let streamed = !extra.contains(&"--preview");
        assert_eq!(text.contains("streamed"), streamed, "{extra:?}: {text}");
        Some(outputs.iter().map(|f| std::fs::read(dir.join(f)).unwrap()).collect())
    };
    let Some(streamed) = bake(&["--tile", "40"]) else { return };
    assert_eq!(bake(&["--preview", "p.png"]).unwrap(), streamed, "held whole");
    assert_eq!(bake(&["--tile", "64", "--memory", "staging"]).unwrap(), streamed, "staging path");
}

#[test]
fn detail_normal_map_files_read_as_the_slopes_of_the_heights_they_were_baked_from() {
    // bumpbake writes the weave's normal map (EXR f32, 16-bit PNG); added as normal-map layers,
    // they give the normals of the weave's heights added as a height layer.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let (base, weave) = (examples.join("height.png"), examples.join("weave.png"));
    let Some(mut cmd) = cli() else { return };
    let out = run(cmd.current_dir(dir).arg("bake").arg(&weave).args([
        "--strength",
        "6",
        "--wrap",
        "repeat",
        "-o",
        "w.exr",
        "--depth",
        "f32",
        "-o",
        "w.png",
    ]));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let bake = |layer: String, name: &str| -> Vec<u16> {
        let mut cmd = cli().unwrap();
        let out = run(cmd.current_dir(dir).arg("bake").arg(&base).args(["--strength", "16", "--layer", &layer, "-o", name]));
        assert!(out.status.success(), "{layer}: {}", String::from_utf8_lossy(&out.stderr));
        common::read_png_codes(&dir.join(name)).2
    };
    let want = bake(format!("{},strength=6,uv_scale=4", weave.display()), "h.png");
    for (file, most) in [("w.exr", 1), ("w.png", 1)] {
        let got = bake(format!("{file},kind=normal,uv_scale=4"), "n.png");
        let worst = got.iter().zip(&want).map(|(a, b)| a.abs_diff(*b)).max().unwrap();
        eprintln!("{file} as a normal-map layer: 16-bit codes within {worst} of the height layer's");
        assert!(worst <= most, "{file}: {worst}");
    }
}

/// The normals a `bake` of `base.png` with `args` writes, and what `--timings` printed (the plan).
fn bake_codes(dir: &Path, args: &[&str]) -> Option<(Vec<u16>, String)> {
    let mut cmd = cli()?;
    let out = run(cmd.current_dir(dir).args(["bake", "base.png", "-o", "n.png", "--strength", "4", "--timings"]).args(args));
    let said = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{args:?}: {said}");
    Some((common::read_png_codes(&dir.join("n.png")).2, said))
}

#[test]
fn a_layer_at_the_jobs_size_takes_the_jobs_edge_rule_unless_it_gives_its_own() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    maps(dir);
    let mut rng = Rng(23);
    let detail: Vec<u16> = (0..64 * 48).map(|_| (rng.next_f64() * 65535.0) as u16).collect();
    write_gray16(&dir.join("detail.png"), 64, 48, &detail);
    let Some((taken, plan)) = bake_codes(dir, &["--wrap", "repeat", "--layer", "detail.png,strength=3"]) else { return };
    assert!(plan.contains("wrap repeat/repeat"), "the plan shows the job's rule: {plan}");
    let (given, _) = bake_codes(dir, &["--wrap", "repeat", "--layer", "detail.png,strength=3,wrap=repeat"]).unwrap();
    assert!(taken == given, "a layer with no edge rule bakes as one given the job's");
    let (clamped, _) = bake_codes(dir, &["--wrap", "repeat", "--layer", "detail.png,strength=3,wrap=clamp"]).unwrap();
    assert!(taken != clamped, "the edge rule reaches the border texels");
    let (split, plan) = bake_codes(dir, &["--wrap-u", "mirror", "--wrap-v", "repeat", "--layer", "detail.png,strength=3"]).unwrap();
    assert!(plan.contains("wrap mirror/repeat"), "per axis: {plan}");
    let (split_given, _) =
        bake_codes(dir, &["--wrap-u", "mirror", "--wrap-v", "repeat", "--layer", "detail.png,strength=3,wrap_u=mirror,wrap_v=repeat"])
            .unwrap();
    assert!(split == split_given);
    // Under a transform the layer repeats, whatever the job's rule.
    let (_, plan) = bake_codes(dir, &["--wrap", "mirror", "--layer", "rock.png,uv_scale=4"]).unwrap();
    assert!(plan.contains("wrap repeat/repeat, transformed"), "{plan}");
}

#[test]
fn a_mask_that_is_not_finite_is_named_as_the_mask() {
    use exr::prelude::*;
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    maps(dir);
    let mut values = vec![0.5f32; 64 * 48];
    values[20 * 64 + 21] = f32::NAN;
    let channel = AnyChannel::new("Y", FlatSamples::F32(values));
    let layer = Layer::new((64, 48), LayerAttributes::default(), Encoding::UNCOMPRESSED, AnyChannels::sort(smallvec::smallvec![channel]));
    Image::from_layer(layer).write().to_file(dir.join("m.exr")).unwrap();
    let Some(mut cmd) = cli() else { return };
    let out = run(cmd.current_dir(dir).args(["bake", "base.png", "-o", "n.png", "--layer", "rock.png,mask=m.exr"]));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("layer 1 (rock.png): m.exr: mask value at row 20, column 21 is NaN"), "{err}");
    assert!(!err.contains("height at"), "not a height: {err}");
    assert!(!dir.join("n.png").exists());
}
