//! The command line through the built binary: outputs, help, exit codes, and no partial files.

mod common;

use bumpbake::io::encode::png_code;
use bumpbake::io::PngBits;
use bumpbake::math::reference;
use bumpbake::{BakeSettings, Green, HeightField, Kernel, SampleDepth, Scale, Wrap};
use common::{angle_deg, cli, read_png_codes, write_gray16, Rng};
use std::path::Path;
use std::process::Output;

fn run(args: &[&str], dir: &Path) -> Option<Output> {
    let mut cmd = cli()?;
    Some(cmd.args(args).current_dir(dir).output().unwrap())
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A random 16-bit height map on disk, and the field bumpbake should decode from it.
fn height_png(dir: &Path, w: u32, h: u32) -> HeightField {
    let mut rng = Rng(42);
    let samples: Vec<u16> = (0..w * h).map(|_| (rng.next_f64() * 65535.0) as u16).collect();
    write_gray16(&dir.join("h.png"), w, h, &samples);
    HeightField::new(w, h, samples.iter().map(|&v| v as f32 / 65535.0).collect(), SampleDepth::U16).unwrap()
}

fn read_exr_channels(path: &Path) -> Vec<(String, Vec<f32>)> {
    let image = exr::prelude::read_all_flat_layers_from_file(path).unwrap();
    let layer = &image.layer_data[0];
    layer.channel_data.list.iter().map(|c| (c.name.to_string(), c.sample_data.values_as_f32().collect())).collect()
}

#[test]
fn bake_writes_exr_png_and_derivatives_that_match_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let field = height_png(dir.path(), 13, 9);
    let Some(out) = run(
        &[
            "bake",
            "h.png",
            "-o",
            "n.exr",
            "-o",
            "n.png",
            "--derivatives",
            "d.exr",
            "--depth",
            "f32",
            "--kernel",
            "scharr",
            "--wrap-u",
            "repeat",
            "--wrap-v",
            "mirror",
            "--strength",
            "5",
            "--green",
            "down",
        ],
        dir.path(),
    ) else {
        return;
    };
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(!stderr(&out).contains("validation"), "{}", stderr(&out));
    let s = BakeSettings {
        kernel: Kernel::Scharr,
        wrap_u: Wrap::Repeat,
        wrap_v: Wrap::Mirror,
        scale: Scale::strength(5.0),
        green: Green::Down,
        ..Default::default()
    };
    let want = reference::bake(&field, &s);

    let exr = read_exr_channels(&dir.path().join("n.exr"));
    let names: Vec<_> = exr.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["B", "G", "R"]);
    for (i, r) in want.normals.iter().enumerate() {
        let got = [exr[2].1[i] as f64, exr[1].1[i] as f64, exr[0].1[i] as f64];
        assert!(angle_deg(got, *r) < 0.01, "texel {i}: {got:?} vs {r:?}");
    }

    let (w, h, codes) = read_png_codes(&dir.path().join("n.png"));
    assert_eq!((w, h), (13, 9));
    for (i, r) in want.normals.iter().enumerate() {
        for k in 0..3 {
            let expect = png_code(r[k] as f32, PngBits::Sixteen) as i32;
            let got = codes[3 * i + k] as i32;
            // f32 vs f64 can straddle a rounding boundary by one code, never more.
            assert!((got - expect).abs() <= 1, "texel {i} component {k}: {got} vs {expect}");
        }
    }

    let d = read_exr_channels(&dir.path().join("d.exr"));
    assert_eq!(d.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>(), ["B_u", "B_v"]);
    for (i, r) in want.derivatives.iter().enumerate() {
        for k in 0..2 {
            assert!((d[k].1[i] as f64 - r[k]).abs() < 1e-4 * r[k].abs().max(1.0), "texel {i}: {} vs {}", d[k].1[i], r[k]);
        }
    }
}

#[test]
fn eight_bit_png_and_f16_exr_round_as_documented() {
    let dir = tempfile::tempdir().unwrap();
    let field = height_png(dir.path(), 7, 5);
    let Some(out) = run(&["bake", "h.png", "-o", "n.png", "--bits", "8", "-o", "h16.exr", "--strength", "2"], dir.path()) else {
        return;
    };
    assert!(out.status.success(), "{}", stderr(&out));
    let want = reference::bake(&field, &BakeSettings { scale: Scale::strength(2.0), ..BakeSettings::default() });
    let (_, _, codes) = read_png_codes(&dir.path().join("n.png"));
    for (i, r) in want.normals.iter().enumerate() {
        for k in 0..3 {
            let expect = png_code(r[k] as f32, PngBits::Eight) as i32;
            assert!((codes[3 * i + k] as i32 - expect).abs() <= 1, "texel {i}");
        }
    }
    let exr = read_exr_channels(&dir.path().join("h16.exr"));
    for (i, r) in want.normals.iter().enumerate() {
        let got = [exr[2].1[i] as f64, exr[1].1[i] as f64, exr[0].1[i] as f64];
        // Half floats keep 11 bits: about 0.03° of angle.
        assert!(angle_deg(got, *r) < 0.06, "texel {i}");
    }
}

#[test]
fn help_documents_every_flag_and_the_exit_codes() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_bumpbake")).args(["bake", "--help"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let help = String::from_utf8_lossy(&out.stdout);
    for flag in [
        "--output",
        "--derivatives",
        "--kernel",
        "--strength",
        "--texel-size",
        "--height-range",
        "--wrap",
        "--wrap-u",
        "--wrap-v",
        "--green",
        "--invert",
        "--srgb",
        "--channel",
        "--depth",
        "--compression",
        "--bits",
        "--timings",
        "--device",
        "--validation",
        "Exit codes",
    ] {
        assert!(help.contains(flag), "--help lacks {flag}");
    }
}

#[test]
fn a_bad_flag_exits_2_with_a_usage_hint() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        &["bake", "h.png", "-o", "n.png", "--frobnicate"][..],
        &["bake", "h.png", "-o", "n.png", "--kernel", "laplace"],
        &["bake", "h.png", "-o", "n.png", "--strength", "3", "--texel-size", "1", "--height-range", "1"],
        &["bake", "h.png", "-o", "n.png", "--texel-size", "-1", "--height-range", "1"],
        &["bake", "h.png", "-o", "n.tga"],
        &["bake", "h.png"],
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_bumpbake")).args(args).current_dir(dir.path()).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains("--help"), "{args:?}: no usage hint in {}", stderr(&out));
        assert!(!stderr(&out).contains("panicked"));
    }
}

#[test]
fn a_missing_file_exits_1_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let Some(out) = run(&["bake", "nope.png", "-o", "n.png"], dir.path()) else { return };
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("nope.png") && err.contains("No such file"), "{err}");
    assert!(!dir.path().join("n.png").exists());
}

#[test]
fn a_failed_bake_leaves_no_partial_output_and_keeps_the_old_one() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.png"), "this is not a PNG\n").unwrap();
    std::fs::write(dir.path().join("n.png"), "old").unwrap();
    let Some(out) = run(&["bake", "bad.png", "-o", "n.png", "-o", "n.exr"], dir.path()) else { return };
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert_eq!(stderr(&out).lines().count(), 1);
    assert_eq!(std::fs::read(dir.path().join("n.png")).unwrap(), b"old");
    let mut names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    names.sort();
    assert_eq!(names, ["bad.png", "n.png"], "no output or temporary file may remain");

    // An output whose directory is missing fails the whole bake: the other output is not written.
    height_png(dir.path(), 4, 4);
    let out = run(&["bake", "h.png", "-o", "fresh.png", "-o", "missing/dir/n.exr"], dir.path()).unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("missing/dir/n.exr"));
    assert!(!dir.path().join("fresh.png").exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3);
}

#[test]
fn devices_lists_at_least_one_device_with_its_limits() {
    let Some(mut cmd) = cli() else { return };
    let out = cmd.arg("devices").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.starts_with("0: "), "{text}");
    assert!(text.contains("maxStorageBufferRange"), "{text}");
}

#[test]
fn timings_report_every_stage() {
    let dir = tempfile::tempdir().unwrap();
    height_png(dir.path(), 32, 32);
    let Some(out) = run(&["bake", "h.png", "-o", "n.exr", "--timings"], dir.path()) else { return };
    assert!(out.status.success());
    let err = stderr(&out);
    for stage in ["open:", "scan:", "setup:", "upload:", "dispatch:", "readback:", "waits:", "total:"] {
        assert!(err.contains(stage), "--timings lacks {stage}: {err}");
    }
    assert!(err.contains("GPU (timestamps)"), "lavapipe has timestamps: {err}");
}

#[test]
fn nonfinite_heights_are_refused_by_texel_or_replaced_on_request() {
    use exr::prelude::*;
    let dir = tempfile::tempdir().unwrap();
    let ch = SpecificChannels::build()
        .with_channel("Y")
        .with_pixel_fn(|p: Vec2<usize>| (if (p.x(), p.y()) == (2, 1) { f32::NAN } else { 0.25f32 },));
    Image::from_channels((4, 3), ch).write().to_file(dir.path().join("nan.exr")).unwrap();
    let Some(out) = run(&["bake", "nan.exr", "-o", "n.exr"], dir.path()) else { return };
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("nan.exr") && err.contains("row 1, column 2") && err.contains("NaN"), "{err}");
    assert!(!dir.path().join("n.exr").exists());

    let out = run(&["bake", "nan.exr", "-o", "n.exr", "--replace-nonfinite", "0.25"], dir.path()).unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("replaced 1 NaN/Inf height(s) with 0.25"), "{}", stderr(&out));
    // The replaced map is constant: every normal is flat.
    let exr = read_exr_channels(&dir.path().join("n.exr"));
    assert!(exr[2].1.iter().all(|&r| r == 0.0) && exr[0].1.iter().all(|&b| b == 1.0));
}

#[test]
fn report_writes_a_table_csv_json_and_chart_whose_numbers_rank_the_kernels() {
    let dir = tempfile::tempdir().unwrap();
    let Some(out) = run(&["report", "--out", "r", "--size", "64", "--timing-size", "64", "--repeats", "1"], dir.path()) else {
        return;
    };
    assert!(out.status.success(), "{}", stderr(&out));
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("GPU ms/Mpx") && table.contains("central4"), "{table}");
    let csv = std::fs::read_to_string(dir.path().join("r/report.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.split(',').collect()).collect();
    // 64 texels hold λ = 4…64 twice (45°, 75°) plus gaussian, cone, step; ×3 depths ×7 kernels ×4 precisions.
    assert_eq!(rows.len(), (5 * 2 + 3) * 3 * 7 * 4);
    let rms = |field: &str, depth: &str, kernel: &str| -> f64 {
        rows.iter().find(|r| r[0] == field && r[1] == depth && r[2] == kernel && r[3] == "exr-f32").unwrap()[5].parse().unwrap()
    };
    // On smooth float input the fourth-order kernel beats the second-order one, which beats forward.
    let s32 = "sin λ=32 45°";
    assert!(rms(s32, "float", "central4") < rms(s32, "float", "central") / 10.0);
    assert!(rms(s32, "float", "central") < rms(s32, "float", "forward") / 5.0);
    // The GPU time comes from timestamps on lavapipe.
    assert!(rows.iter().all(|r| r[8].parse::<f64>().is_ok_and(|v| v > 0.0)), "{csv}");
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("r/report.json")).unwrap()).unwrap();
    assert_eq!(json["summary"].as_array().unwrap().len(), 3 * 7 * 4);
    let svg = std::fs::read_to_string(dir.path().join("r/report.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("Pareto") && svg.contains("central4"));
}

#[test]
fn a_sphere_bake_and_its_previews_through_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    height_png(dir.path(), 32, 16);
    let Some(out) = run(
        &[
            "bake",
            "h.png",
            "--surface",
            "sphere",
            "--height-range",
            "0",
            "--radius",
            "3",
            "-o",
            "s.exr",
            "--depth",
            "f32",
            "--preview",
            "p.png",
        ],
        dir.path(),
    ) else {
        return;
    };
    assert!(out.status.success(), "{}", stderr(&out));
    // Zero height: the object-space normal is the sphere's own, (x, y, z)/r.
    let exr = read_exr_channels(&dir.path().join("s.exr"));
    for (i, ((r, g), b)) in exr[2].1.iter().zip(&exr[1].1).zip(&exr[0].1).enumerate() {
        let (long, lat) = bumpbake::math::surface::sphere_angles((i % 32) as f64, (i / 32) as f64, 32.0, 16.0);
        let want = [lat.cos() * long.sin(), lat.sin(), lat.cos() * long.cos()];
        assert!(
            (*r as f64 - want[0]).abs() < 1e-6 && (*g as f64 - want[1]).abs() < 1e-6 && (*b as f64 - want[2]).abs() < 1e-6,
            "texel {i}"
        );
    }
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(dir.path().join("p.png")).unwrap()));
    let info = decoder.read_info().unwrap();
    assert_eq!((info.info().width, info.info().height, info.info().color_type), (512, 512, png::ColorType::Rgba));

    let out = run(&["bake", "h.png", "-o", "n.png"], dir.path()).unwrap();
    assert!(out.status.success());
    let out = run(&["preview", "n.png", "--view", "sphere", "--preview-size", "64", "-o", "pv.png"], dir.path()).unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(dir.path().join("pv.png").exists());
    for bad in [
        &["preview", "n.png", "-o", "pv.exr"][..],
        &["bake", "h.png", "--surface", "sphere", "--green", "down", "-o", "x.exr"],
        &["bake", "h.png", "--uv-scale", "2", "--wrap", "clamp", "-o", "x.exr"],
        &["bake", "h.png", "--tangent-s", "1,0", "-o", "x.exr"],
    ] {
        let out = run(bad, dir.path()).unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad:?}: {}", stderr(&out));
    }
}

#[test]
fn the_shortest_form_of_f32_max_is_a_strength_and_numbers_beyond_it_print_short() {
    let dir = tempfile::tempdir().unwrap();
    height_png(dir.path(), 8, 8);
    let Some(out) = run(&["bake", "h.png", "-o", "n.png", "--strength", "3.4028235e38"], dir.path()) else { return };
    assert!(out.status.success(), "{}", stderr(&out));
    let out = run(&["bake", "h.png", "-o", "m.png", "--strength", "3.5e38"], dir.path()).unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(err.contains("3.5e38") && err.contains("3.4028235e38") && !err.contains("350000000000"), "{err}");
    assert!(!dir.path().join("m.png").exists());
}

#[test]
fn a_loader_without_a_driver_exits_3_naming_the_package() {
    let dir = tempfile::tempdir().unwrap();
    height_png(dir.path(), 8, 8);
    let empty = dir.path().join("no-icds");
    std::fs::create_dir(&empty).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_bumpbake"))
        .args(["bake", "h.png", "-o", "n.png"])
        .env("VK_DRIVER_FILES", &empty)
        .env("VK_ICD_FILENAMES", &empty)
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert!(stderr(&out).contains("mesa-vulkan-drivers") && stderr(&out).lines().count() == 1, "{}", stderr(&out));
    assert!(!dir.path().join("n.png").exists());
}
