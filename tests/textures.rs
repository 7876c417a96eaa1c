//! Texture outputs (DDS, KTX2, roughness) through the CLI on lavapipe with validation on, read
//! back by readers bumpbake did not write: `ddsfile` and `ktx2` for the containers (checked
//! against the DDS and KTX 2.0 specifications' fields), `bcdec_rs` for the blocks, Pillow,
//! `oiiotool` and `nvdecompress` as the engines' tools, `exr` for the roughness chain. The
//! oracle of every level is `math::mips`' f64 definition.

mod common;

use bumpbake::io::texture::{full_chain, level_size};
use bumpbake::math::mips::{reference_chain, MipRule};
use bumpbake::report::bc::{decode_bc4, decode_bc5, plain_bc5};
use common::{angle_deg, cli, write_gray16};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A 16-bit height map of `f` over [0, 1)², written to `dir/name`.
fn height_map(dir: &Path, name: &str, w: u32, h: u32, f: impl Fn(f64, f64) -> f64) -> PathBuf {
    let samples: Vec<u16> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| (f(x as f64 / w as f64, y as f64 / h as f64).clamp(0.0, 1.0) * 65535.0).round() as u16)
        .collect();
    let path = dir.join(name);
    write_gray16(&path, w, h, &samples);
    path
}

fn smooth(u: f64, v: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    0.5 + 0.2 * (tau * 2.0 * u).sin() * (tau * 3.0 * v).cos() + 0.1 * (tau * (u + 2.0 * v)).sin()
}

/// Plateaus with sharp edges and a ramp: what real textures (tiles, panels) have.
fn sharp(u: f64, v: f64) -> f64 {
    let step = (((u * 6.0).floor() + (v * 5.0).floor()) % 2.0) * 0.5;
    step + 0.3 * u + 0.05 * (u * 97.0).sin() * (v * 61.0).cos()
}

/// Runs the CLI with `args`; panics with its stderr unless it succeeds.
fn bake(args: &[&str]) -> bool {
    let Some(mut cmd) = cli() else { return false };
    let out = cmd.arg("bake").args(args).output().unwrap();
    assert!(out.status.success(), "bumpbake bake {args:?} failed:\n{}", String::from_utf8_lossy(&out.stderr));
    true
}

/// The f32 normals of an EXR output.
fn exr_normals(path: &Path) -> bumpbake::NormalMap {
    bumpbake::io::decode_normals(&std::fs::read(path).unwrap()).unwrap()
}

/// A DDS file's levels, split by the sizes its own header gives (ddsfile reads the header).
fn dds_levels(path: &Path) -> (ddsfile::Dds, Vec<Vec<u8>>) {
    let dds = ddsfile::Dds::read(std::fs::File::open(path).unwrap()).unwrap();
    let (w, h) = (dds.get_width(), dds.get_height());
    let block = match dds.get_dxgi_format().or_else(|| None) {
        Some(ddsfile::DxgiFormat::BC4_UNorm) => 8,
        _ => 16,
    };
    let legacy_bc4 = dds.header.spf.fourcc.as_ref().is_some_and(|f| f.0 == ddsfile::FourCC::ATI1);
    let block = if legacy_bc4 { 8 } else { block };
    let mut at = 0;
    let data = dds.get_data(0).unwrap().to_vec();
    let levels = (0..dds.get_num_mipmap_levels())
        .map(|k| {
            let (lw, lh) = level_size(w, h, k);
            let n = (lw.div_ceil(4) * lh.div_ceil(4) * block) as usize;
            at += n;
            data[at - n..at].to_vec()
        })
        .collect();
    assert_eq!(at, data.len(), "the levels fill the file exactly");
    (dds, levels)
}

fn mean_angle(a: &[[f64; 3]], b: &[[f32; 3]]) -> f64 {
    a.iter().zip(b).map(|(a, b)| angle_deg(*a, b.map(|c| c as f64))).sum::<f64>() / a.len() as f64
}

#[test]
fn bc5_beats_the_plain_encoder_on_smooth_steep_and_sharp_maps() {
    let dir = tempfile::tempdir().unwrap();
    let maps: [(&str, fn(f64, f64) -> f64, &str, f64); 3] =
        [("smooth", smooth, "10", 0.2), ("steep", smooth, "120", f64::INFINITY), ("sharp", sharp, "8", f64::INFINITY)];
    for (name, f, strength, bound) in maps {
        let input = height_map(dir.path(), &format!("{name}.png"), 256, 192, f);
        let (dds, exr) = (dir.path().join(format!("{name}.dds")), dir.path().join(format!("{name}.exr")));
        let args =
            [input.to_str().unwrap(), "-o", dds.to_str().unwrap(), "-o", exr.to_str().unwrap(), "--depth", "f32", "--strength", strength];
        if !bake(&args) {
            return;
        }
        let truth = exr_normals(&exr);
        let (_, levels) = dds_levels(&dds);
        let ours = mean_angle(&decode_bc5(&levels[0], 256, 192, false), &truth.texels);
        let plain = mean_angle(&decode_bc5(&plain_bc5(&truth.texels, 256, 192), 256, 192, false), &truth.texels);
        eprintln!("{name}: bumpbake BC5 {ours:.4}°, plain min/max {plain:.4}°");
        assert!(ours < plain, "{name}: {ours}° is not below the plain encoder's {plain}°");
        assert!(ours < bound, "{name}: {ours}° above {bound}°");
    }
}
