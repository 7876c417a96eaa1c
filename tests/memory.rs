//! The two memory paths: mapped buffers, and device-local buffers fed by staging copies in
//! their own submissions chained by semaphores. Both run on lavapipe (`--memory` forces
//! either), with the validation layer's synchronization checks on, and write the same bytes
//! for every kind of output: plain and packed normals, derivatives, tiles of several bands,
//! the sphere, a texture transform, every shader shape, and the mip chain's BC5 and roughness.

mod common;

use bumpbake::{BakeSettings, Baker, BakerOptions, MemoryPath, Outputs, Surface};
use common::{cli, write_gray16, Rng};
use std::path::Path;

fn terrain(path: &Path, w: u32, h: u32) {
    let mut rng = Rng(11);
    let mut v = 0.5f64;
    let samples: Vec<u16> = (0..w * h)
        .map(|i| {
            v = (v + (rng.next_f64() - 0.5) * 0.05).clamp(0.0, 1.0);
            let x = (i % w) as f64 / w as f64;
            (((x * 9.0).sin() * 0.3 + v * 0.7) * 65535.0) as u16
        })
        .collect();
    write_gray16(path, w, h, &samples);
}

fn bake(dir: &Path, input: &Path, memory: &str, name: &str, extra: &[&str]) -> Vec<Vec<u8>> {
    let Some(mut cmd) = cli() else { return Vec::new() };
    let outs = [format!("{name}.png"), format!("{name}.exr"), format!("{name}_d.exr")];
    let out = cmd
        .arg("bake")
        .arg(input)
        .args(["-o", &dir.join(&outs[0]).to_string_lossy(), "-o", &dir.join(&outs[1]).to_string_lossy()])
        .args(["--derivatives", &dir.join(&outs[2]).to_string_lossy()])
        .args(["--memory", memory])
        .args(extra)
        .output()
        .unwrap();
    assert!(out.status.success(), "{memory} {extra:?}: {}", String::from_utf8_lossy(&out.stderr));
    outs.iter().map(|o| std::fs::read(dir.join(o)).unwrap()).collect()
}

#[test]
fn staging_and_mapped_write_the_same_bytes_clean_under_synchronization_validation() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("h.png");
    terrain(&input, 300, 170);
    let cases: &[&[&str]] = &[
        &[],
        &["--tile", "64"],
        &["--tile", "48", "--bits", "8"],
        &["--surface", "sphere"],
        &["--uv-scale", "2", "--uv-rotate", "30"],
        &["--texels-per-invocation", "1", "--texel-rows", "1"],
        &["--shared-memory", "--kernel", "scharr"],
        &["--kernel", "central4", "--tile", "40"],
    ];
    for (i, extra) in cases.iter().enumerate() {
        let mapped = bake(dir.path(), &input, "mapped", &format!("m{i}"), extra);
        let staged = bake(dir.path(), &input, "staging", &format!("s{i}"), extra);
        if mapped.is_empty() {
            return; // no device here (said loudly)
        }
        for (k, (a, b)) in mapped.iter().zip(&staged).enumerate() {
            assert!(a == b, "case {extra:?}: output {k} differs between the memory paths");
        }
    }
}

#[test]
fn the_mip_chain_reads_the_device_local_normals_on_the_staging_path() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("h.png");
    terrain(&input, 260, 130);
    let mut files = Vec::new();
    for memory in ["mapped", "staging"] {
        let Some(mut cmd) = cli() else { return };
        let n = dir.path().join(format!("{memory}.dds"));
        let r = dir.path().join(format!("{memory}_r.ktx2"));
        // Tiles of 64 rows: several bands, then the top levels in a submission of their own.
        let out = cmd
            .arg("bake")
            .arg(&input)
            .args(["-o", &n.to_string_lossy(), "--roughness", &r.to_string_lossy(), "--tile", "64", "--memory", memory])
            .output()
            .unwrap();
        assert!(out.status.success(), "{memory}: {}", String::from_utf8_lossy(&out.stderr));
        files.push((std::fs::read(&n).unwrap(), std::fs::read(&r).unwrap()));
    }
    assert!(files[0].0 == files[1].0, "the BC5 DDS differs between the memory paths");
    assert!(files[0].1 == files[1].1, "the roughness KTX2 differs between the memory paths");
}

#[test]
fn the_library_takes_the_path_from_its_options_and_bakes_the_same_floats() {
    let mut results = Vec::new();
    for memory in [MemoryPath::Mapped, MemoryPath::Staging] {
        let options = BakerOptions { validation: true, memory: Some(memory), tile: Some(32), ..Default::default() };
        let mut baker = match Baker::new(&options) {
            Ok(b) => b,
            Err(e) if std::env::var_os("CI").is_none() => {
                eprintln!("\n*** SKIPPED: no Vulkan device here ({e}).\n");
                return;
            }
            Err(e) => panic!("{e}"),
        };
        assert_eq!(baker.memory_path(), memory);
        let field = bumpbake::HeightField::from_fn(70, 45, bumpbake::SampleDepth::F32, |x, y| ((x * 7 + y * 3) % 11) as f32 / 11.0);
        let s = BakeSettings { surface: Surface::Sphere { radius: 2.0 }, ..Default::default() };
        let baked = baker.bake(&field, &s, Outputs::ALL).unwrap();
        common::assert_no_validation_messages(&baker);
        results.push((baked.normals().unwrap().texels.clone(), baked.derivatives().unwrap().texels.clone()));
    }
    assert!(results[0] == results[1], "the two memory paths baked different floats");
}

/// Height from normals' transform solves on both paths: on the staging path the complex and real
/// fields are device-local and the targets and heights cross in copies (fields split into parts
/// by a 4 KiB buffer cap, so each part has its copy); the heights are the same floats.
#[test]
fn the_transform_solves_give_the_same_heights_on_both_paths() {
    let mut results = Vec::new();
    for memory in [MemoryPath::Mapped, MemoryPath::Staging] {
        let options = BakerOptions { validation: true, memory: Some(memory), max_storage_buffer: Some(4 << 10), ..Default::default() };
        let Ok(mut baker) = Baker::new(&options) else {
            assert!(std::env::var_os("CI").is_none(), "no Vulkan device under CI");
            eprintln!("\n*** SKIPPED: no Vulkan device here.\n");
            return;
        };
        let mut rng = Rng(3);
        let (w, h) = (40u32, 36u32);
        let slopes: Vec<[f32; 2]> = (0..w * h).map(|_| [rng.next_f64() as f32 - 0.5, rng.next_f64() as f32 - 0.5]).collect();
        let mut got = Vec::new();
        for wrap in [bumpbake::Wrap::Clamp, bumpbake::Wrap::Repeat] {
            let request =
                bumpbake::bake::HeightRequest::new(w, h, &slopes, bumpbake::Kernel::Sobel, bumpbake::Scale::strength(2.0), [wrap; 2]);
            let plan = baker.plan_height(&request).unwrap();
            assert!(plan.parts.count > 1, "{:?}", plan.parts);
            let heights = baker.integrate(&request).unwrap();
            assert_ne!(heights.solver, "multigrid");
            got.push(heights.texels);
        }
        common::assert_no_validation_messages(&baker);
        results.push(got);
    }
    assert!(results[0] == results[1], "the two memory paths solved different heights");
}
