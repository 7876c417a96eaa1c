//! Texture outputs (DDS, KTX2, roughness) through the CLI on lavapipe with validation on, read
//! back by readers bumpbake did not write: `ddsfile` and `ktx2` for the containers (checked
//! against the DDS and KTX 2.0 specifications' fields), `bcdec_rs` for the blocks, Pillow,
//! `oiiotool` and `nvdecompress` as the engines' tools, `exr` for the roughness chain. The
//! oracle of every level is `math::mips`' f64 definition.

mod common;

use bumpbake::io::texture::{full_chain, level_size};
use bumpbake::math::mips::reference_chain;
use bumpbake::report::bc::{decode_bc4, decode_bc5, plain_bc4, plain_bc5};
use bumpbake::MipNormals;
use common::{angle_deg, cli, tool, write_gray16};
use std::path::{Path, PathBuf};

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
    bumpbake::io::encode::decode_normals(&std::fs::read(path).unwrap()).unwrap()
}

/// A DDS file's levels, split by the sizes its own header gives (ddsfile reads the header).
fn dds_levels(path: &Path) -> (ddsfile::Dds, Vec<Vec<u8>>) {
    let dds = ddsfile::Dds::read(std::fs::File::open(path).unwrap()).unwrap();
    let (w, h) = (dds.get_width(), dds.get_height());
    let block = match dds.get_dxgi_format() {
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
    type Map = (&'static str, fn(f64, f64) -> f64, &'static str, f64);
    let maps: [Map; 3] = [("smooth", smooth, "10", 0.2), ("steep", smooth, "120", f64::INFINITY), ("sharp", sharp, "8", f64::INFINITY)];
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

/// A KTX2 file's levels (level 0 first) as the `ktx2` crate reads them, after checking the
/// header, level index and Data Format Descriptor against the KTX 2.0 specification.
fn ktx2_levels(path: &Path, format: ktx2::Format, levels: u32, zstd: bool) -> Vec<Vec<u8>> {
    let bytes = std::fs::read(path).unwrap();
    // §3.1: the identifier.
    assert_eq!(&bytes[..12], &[0xAB, 0x4B, 0x54, 0x58, 0x20, 0x32, 0x30, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A]);
    let r = ktx2::Reader::new(&bytes[..]).expect("a valid KTX2 file");
    let h = r.header();
    assert_eq!(h.format, Some(format));
    // §3.3: typeSize is 1 for block-compressed and 8-bit formats, the component size otherwise.
    let type_size = match format {
        ktx2::Format::R16G16_UNORM | ktx2::Format::R16G16B16A16_SFLOAT => 2,
        _ => 1,
    };
    assert_eq!((h.type_size, h.pixel_depth, h.layer_count, h.face_count, h.level_count), (type_size, 0, 0, 1, levels));
    assert_eq!(h.supercompression_scheme, zstd.then_some(ktx2::SupercompressionScheme::Zstandard));
    // §3.9: the level index follows the header; levels are stored smallest first, each aligned
    // to lcm(texel block size, 4) unless supercompressed, and the last ends the file.
    let index: Vec<(u64, u64, u64)> = (0..levels as usize)
        .map(|k| {
            let at = 80 + 24 * k;
            let word = |i: usize| u64::from_le_bytes(bytes[at + 8 * i..at + 8 * i + 8].try_into().unwrap());
            (word(0), word(1), word(2))
        })
        .collect();
    for k in 1..levels as usize {
        assert!(index[k].0 + index[k].1 <= index[k - 1].0, "level {k} lies before level {}", k - 1);
    }
    assert_eq!(index[0].0 + index[0].1, bytes.len() as u64, "level 0 ends the file");
    let align = match format {
        ktx2::Format::BC5_UNORM_BLOCK | ktx2::Format::BC5_SNORM_BLOCK => 16,
        ktx2::Format::R16G16B16A16_SFLOAT => 8,
        _ => 4,
    };
    if !zstd {
        assert!(index.iter().all(|l| l.0 % align == 0 && l.1 == l.2), "aligned, uncompressed levels");
    }
    // §3.10: one basic DFD block describing the format.
    let dfd = r.basic_dfd().expect("a basic data format descriptor");
    let expected = ktx2::dfd::Basic::from_format(format).unwrap().0;
    assert_eq!(dfd.color_model, expected.color_model);
    assert_eq!(dfd.texel_block_dimensions, expected.texel_block_dimensions);
    // §3.11: the orientation key: rows go down, columns right.
    let kv: Vec<(String, Vec<u8>)> = r.key_value_data().map(|(k, v)| (k.to_string(), v.to_vec())).collect();
    assert!(kv.iter().any(|(k, v)| k == "KTXorientation" && v.as_slice() == b"rd\0"), "{kv:?}");
    r.levels()
        .map(|l| {
            let data = if zstd { zstd::decode_all(l.data).unwrap() } else { l.data.to_vec() };
            assert_eq!(data.len() as u64, l.uncompressed_byte_length);
            data
        })
        .collect()
}

/// Half floats x, y, z of an RGBA16F level, normalized.
fn rgba16f(bytes: &[u8]) -> Vec<[f64; 3]> {
    bytes
        .chunks_exact(8)
        .map(|t| {
            let c = |i: usize| half::f16::from_le_bytes([t[2 * i], t[2 * i + 1]]).to_f64();
            let n = [c(0), c(1), c(2)];
            let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            assert_eq!(c(3), 1.0);
            n.map(|v| v / l)
        })
        .collect()
}

#[test]
fn every_level_matches_the_f64_definition_for_odd_sizes_in_bands_and_whole() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (37u32, 23u32);
    let input = height_map(dir.path(), "odd.png", w, h, sharp);
    let exr = dir.path().join("n.exr");
    for (rule, name) in [(MipNormals::Average, "average"), (MipNormals::Slope, "slope")] {
        for tile in [None, Some("8")] {
            let ktx = dir.path().join(format!("{name}.ktx2"));
            let mut args = vec![input.to_str().unwrap(), "-o", ktx.to_str().unwrap(), "-o", exr.to_str().unwrap()];
            args.extend(["--depth", "f32", "--format", "rgba16f", "--mip-normals", name, "--strength", "6", "--wrap", "repeat"]);
            if let Some(t) = tile {
                args.extend(["--tile", t]);
            }
            if !bake(&args) {
                return;
            }
            let truth = exr_normals(&exr);
            let levels = full_chain(w, h);
            let got = ktx2_levels(&ktx, ktx2::Format::R16G16B16A16_SFLOAT, levels, false);
            let reference = reference_chain(&truth.texels, w, h, levels, rule, 0.0, None);
            for (k, (bytes, r)) in got.iter().zip(&reference).enumerate() {
                let n = rgba16f(bytes);
                assert_eq!(n.len(), (r.width * r.height) as usize, "level {k} size");
                let worst = n.iter().zip(&r.normals).map(|(a, b)| angle_deg(*a, *b)).fold(0.0, f64::max);
                // Half floats hold about 0.03° of angle.
                assert!(worst < 0.06, "{name} tile {tile:?} level {k}: {worst}° from the definition");
            }
        }
    }
}

#[test]
fn bytes_do_not_depend_on_bands_or_runs() {
    let dir = tempfile::tempdir().unwrap();
    let input = height_map(dir.path(), "m.png", 100, 70, sharp);
    let mut outputs = Vec::new();
    for (i, tile) in [None, Some("8"), None, Some("16")].into_iter().enumerate() {
        let dds = dir.path().join(format!("{i}.dds"));
        let rough = dir.path().join(format!("{i}_r.ktx2"));
        let mut args =
            vec![input.to_str().unwrap(), "-o", dds.to_str().unwrap(), "--roughness", rough.to_str().unwrap(), "--strength", "5"];
        if let Some(t) = tile {
            args.extend(["--tile", t]);
        }
        if !bake(&args) {
            return;
        }
        outputs.push((std::fs::read(&dds).unwrap(), std::fs::read(&rough).unwrap()));
    }
    for o in &outputs[1..] {
        assert!(o == &outputs[0], "the bytes changed with the bands or between runs");
    }
}

/// Every level of a mip-mapped, one-channel EXR, as the `exr` crate reads it.
fn exr_levels(path: &Path) -> Vec<Vec<f32>> {
    use exr::prelude::*;
    let image = read().no_deep_data().all_resolution_levels().all_channels().first_valid_layer().all_attributes().from_file(path).unwrap();
    let channel = &image.layer_data.channel_data.list[0];
    assert_eq!(channel.name, Text::from("Y"));
    match &channel.sample_data {
        Levels::Mip { level_data, .. } => level_data.iter().map(|s| s.values_as_f32().collect()).collect(),
        _ => panic!("a mip-mapped EXR"),
    }
}

#[test]
fn roughness_levels_match_the_f64_reference_with_a_base_and_with_a_map() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (45u32, 32u32);
    let input = height_map(dir.path(), "h.png", w, h, sharp);
    let rough_map = height_map(dir.path(), "rough.png", w, h, |u, v| 0.2 + 0.6 * u * v);
    let rough_codes: Vec<f32> = bumpbake::io::load_height(&rough_map, &Default::default()).unwrap().texels().to_vec();
    let [exr, r_exr, r_dds, r_png] = ["n.exr", "r.exr", "r.dds", "r.png"].map(|n| dir.path().join(n));
    type Case<'a> = (&'a [&'a str], Option<&'a [f32]>, f64);
    let cases: [Case; 2] =
        [(&["--base-roughness", "0.3"], None, 0.3), (&["--roughness-in", rough_map.to_str().unwrap()], Some(&rough_codes), 0.0)];
    for (extra, map, base) in cases {
        for (out, tile) in [(&r_exr, None), (&r_dds, Some("8")), (&r_png, None)] {
            let mut args = vec![
                input.to_str().unwrap(),
                "-o",
                exr.to_str().unwrap(),
                "--depth",
                "f32",
                "--roughness",
                out.to_str().unwrap(),
                "--strength",
                "6",
            ];
            args.extend_from_slice(extra);
            if let Some(t) = tile {
                args.extend(["--tile", t]);
            }
            if !bake(&args) {
                return;
            }
        }
        let truth = exr_normals(&exr);
        let levels = full_chain(w, h);
        let reference = reference_chain(&truth.texels, w, h, levels, MipNormals::Average, base, map);
        let got = exr_levels(&r_exr);
        assert_eq!(got.len(), levels as usize);
        for (k, (g, r)) in got.iter().zip(&reference).enumerate() {
            assert_eq!(g.len(), r.roughness.len());
            let worst = g.iter().zip(&r.roughness).map(|(a, b)| (*a as f64 - b).abs()).fold(0.0, f64::max);
            assert!(worst < 2e-4, "level {k}: roughness {worst} from the f64 reference");
            if k == 0 {
                // Level 0 keeps α₀ exactly.
                let exact: Vec<f32> = r.roughness.iter().map(|&v| v as f32).collect();
                assert_eq!(g, &exact, "level 0 is the base roughness itself");
            }
        }
        // The normals' spread widens the coarse levels.
        let mean0 = reference[0].roughness.iter().sum::<f64>() / reference[0].roughness.len() as f64;
        assert!(got.last().unwrap()[0] as f64 > mean0 + 0.01, "the coarsest level is no rougher than level 0");
        // BC4 in DDS: every level close to the EXR's (a block's 8 values span its range).
        let (dds, blocks) = dds_levels(&r_dds);
        assert_eq!(dds.get_dxgi_format(), Some(ddsfile::DxgiFormat::BC4_UNorm));
        for (k, b) in blocks.iter().enumerate() {
            let (lw, lh) = level_size(w, h, k as u32);
            let decoded = decode_bc4(b, lw, lh);
            let mean = |d: &[f64]| d.iter().zip(&got[k]).map(|(a, b)| (a - *b as f64).abs()).sum::<f64>() / d.len() as f64;
            let (ours, plain) = (mean(&decoded), mean(&decode_bc4(&plain_bc4(&got[k], lw, lh), lw, lh)));
            assert!(ours <= plain + 1e-9, "BC4 level {k}: mean error {ours}, the plain encoder's {plain}");
        }
        // 16-bit PNG: level 0.
        let png = image::open(&r_png).unwrap().into_luma16();
        for (p, v) in png.pixels().zip(&got[0]) {
            assert_eq!(p.0[0], (v.clamp(0.0, 1.0) * 65535.0).round() as u16);
        }
    }
}

#[test]
fn engines_tools_read_the_dds_and_the_containers_follow_their_specifications() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (96u32, 64u32);
    let input = height_map(dir.path(), "h.png", w, h, smooth);
    let [dds, legacy, ktx, ktxz, snorm, exr] = ["n.dds", "l.dds", "n.ktx2", "z.ktx2", "s.dds", "n.exr"].map(|n| dir.path().join(n));
    let p = |p: &PathBuf| p.to_str().unwrap().to_string();
    let runs: [Vec<String>; 4] = [
        vec![p(&input), "-o".into(), p(&dds), "-o".into(), p(&ktx), "-o".into(), p(&exr), "--depth".into(), "f32".into()],
        vec![p(&input), "-o".into(), p(&legacy), "--dds-legacy".into()],
        vec![p(&input), "-o".into(), p(&ktxz), "--zstd".into(), "--mips".into(), "4".into()],
        vec![p(&input), "-o".into(), p(&snorm), "--format".into(), "bc5-snorm".into()],
    ];
    for args in &runs {
        if !bake(&args.iter().map(String::as_str).collect::<Vec<_>>()) {
            return;
        }
    }
    let levels = full_chain(w, h);
    // DDS: the DX10 header names BC5_UNORM, a full chain, a 2D texture.
    let (d, dds_levels_bytes) = dds_levels(&dds);
    assert_eq!((d.get_width(), d.get_height(), d.get_num_mipmap_levels()), (w, h, levels));
    assert_eq!(d.get_dxgi_format(), Some(ddsfile::DxgiFormat::BC5_UNorm));
    let h10 = d.header10.as_ref().expect("a DX10 header");
    assert_eq!((h10.resource_dimension, h10.array_size), (ddsfile::D3D10ResourceDimension::Texture2D, 1));
    assert!(d.header.caps.contains(ddsfile::Caps::MIPMAP | ddsfile::Caps::TEXTURE));
    assert_eq!(d.header.linear_size, Some(w / 4 * h / 4 * 16), "the linear size of level 0");
    // The legacy header: FourCC ATI2, no DX10 header, the same blocks.
    let (l, legacy_levels) = dds_levels(&legacy);
    assert!(l.header10.is_none());
    assert_eq!(l.header.spf.fourcc.as_ref().map(|f| f.0), Some(ddsfile::FourCC::ATI2));
    assert_eq!(legacy_levels, dds_levels_bytes);
    let (s, snorm_levels) = dds_levels(&snorm);
    assert_eq!(s.get_dxgi_format(), Some(ddsfile::DxgiFormat::BC5_SNorm));
    // KTX2: the same blocks, smallest level first; supercompressed, the same again.
    let ktx_levels = ktx2_levels(&ktx, ktx2::Format::BC5_UNORM_BLOCK, levels, false);
    assert_eq!(ktx_levels, dds_levels_bytes);
    assert_eq!(ktx2_levels(&ktxz, ktx2::Format::BC5_UNORM_BLOCK, 4, true), dds_levels_bytes[..4]);
    // Every level decodes close to the f64 definition of its level, unorm and snorm alike.
    let truth = exr_normals(&exr);
    let reference = reference_chain(&truth.texels, w, h, levels, MipNormals::Average, 0.0, None);
    for (snorm, blocks) in [(false, &dds_levels_bytes), (true, &snorm_levels)] {
        for (k, (b, r)) in blocks.iter().zip(&reference).enumerate() {
            let got = decode_bc5(b, r.width, r.height, snorm);
            let mean = got.iter().zip(&r.normals).map(|(a, b)| angle_deg(*a, *b)).sum::<f64>() / got.len() as f64;
            assert!(mean < 0.35, "level {k} (snorm {snorm}): {mean}°");
        }
    }
    // Pillow decodes level 0 as bcdec does.
    let script = format!(
        "from PIL import Image\nim = Image.open({:?})\nprint(im.size[0], im.size[1])\nprint(' '.join(str(v) for p in im.getdata() for v in p[:2]))",
        p(&dds)
    );
    if let Some(out) = tool("/usr/bin/python3", &["-c", &script], "python3-pil") {
        assert!(out.status.success(), "Pillow: {}", String::from_utf8_lossy(&out.stderr));
        let text = String::from_utf8_lossy(&out.stdout);
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some(format!("{w} {h}").as_str()));
        let codes: Vec<u8> = lines.next().unwrap().split_whitespace().map(|v| v.parse().unwrap()).collect();
        let mut ours = vec![0u8; (w * h * 2) as usize];
        for (b, chunk) in dds_levels_bytes[0].chunks_exact(16).enumerate() {
            let (bx, by) = (b % (w as usize / 4), b / (w as usize / 4));
            let mut block = [0u8; 32];
            bcdec_rs::bc5(chunk, &mut block, 8, false);
            for t in 0..16 {
                let (x, y) = (4 * bx + t % 4, 4 * by + t / 4);
                ours[2 * (y * w as usize + x)..][..2].copy_from_slice(&block[2 * t..2 * t + 2]);
            }
        }
        let differ = codes.iter().zip(&ours).filter(|(a, b)| (**a as i32 - **b as i32).abs() > 1).count();
        assert_eq!(differ, 0, "Pillow and bcdec disagree by more than a code");
    }
    // oiiotool lists every level, BC5.
    if let Some(out) = tool("oiiotool", &["--info", "-v", &p(&dds)], "openimageio-tools") {
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains("compression: \"BC5\""), "{text}");
        let sizes: Vec<String> = (0..levels).map(|k| level_size(w, h, k)).map(|(a, b)| format!("{a}x{b}")).collect();
        assert!(text.contains(&format!("MIP-map levels: {}", sizes.join(" "))), "{text}");
    }
    // nvdecompress (Debian's nvtt 2.0 reads the FourCC header, not DX10) decodes level 0.
    if let Some(out) = tool("nvdecompress", &[&p(&legacy)], "libnvtt-bin") {
        assert!(out.status.success(), "nvdecompress: {}", String::from_utf8_lossy(&out.stderr));
        let tga = std::fs::read(legacy.with_extension("tga")).unwrap();
        // An uncompressed TGA: 18-byte header, BGR(A) bottom-up unless bit 5 of byte 17.
        assert_eq!((u16::from_le_bytes([tga[12], tga[13]]), u16::from_le_bytes([tga[14], tga[15]])), (w as u16, h as u16));
        let bpp = tga[16] as usize / 8;
        let top_down = tga[17] & 0x20 != 0;
        let mut differ = 0;
        let level0 = decode_bc5(&dds_levels_bytes[0], w, h, false);
        for y in 0..h as usize {
            for x in 0..w as usize {
                let row = if top_down { y } else { h as usize - 1 - y };
                let px = &tga[18 + (row * w as usize + x) * bpp..];
                let (r, g) = (px[2] as f64 / 255.0 * 2.0 - 1.0, px[1] as f64 / 255.0 * 2.0 - 1.0);
                let n = level0[y * w as usize + x];
                differ += usize::from((r - n[0]).abs() > 2.5 / 255.0 || (g - n[1]).abs() > 2.5 / 255.0);
            }
        }
        assert_eq!(differ, 0, "nvdecompress and bcdec disagree");
    }
}

#[test]
fn texture_settings_that_cannot_hold_are_refused_with_one_line_and_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let input = height_map(dir.path(), "h.png", 32, 32, smooth);
    let small = height_map(dir.path(), "small.png", 16, 16, smooth);
    let out = dir.path().join("n.dds");
    let i = input.to_str().unwrap();
    let o = out.to_str().unwrap();
    let cases: [(&[&str], &str); 8] = [
        (&[i, "-o", o, "--surface", "sphere"], "--format: bc5 stores x and y"),
        (&[i, "-o", o, "--zstd"], "--zstd: supercompresses KTX2"),
        (&[i, "-o", o, "--mips", "0"], "--mips: at least 1"),
        (&[i, "-o", o, "--format", "rg8", "--dds-legacy"], "--dds-legacy: the legacy DDS header has no rg8"),
        (&[i, "-o", o, "--roughness-in", small.to_str().unwrap()], "--roughness-in: goes with --roughness OUT"),
        (&[i, "-o", "n.exr", "--mips", "3"], "--mips: goes with a .dds or .ktx2 output"),
        (&[i, "-o", o, "--roughness", "r.tga"], "--roughness: r.tga: the roughness is written as"),
        (&[i, "-o", o, "--surface", "sphere", "--format", "rgba8", "--mip-normals", "slope"], "--mip-normals: slope"),
    ];
    for (args, message) in cases {
        let Some(mut cmd) = cli() else { return };
        let run = cmd.arg("bake").args(args).output().unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.lines().next().is_some_and(|l| l.contains(message)), "{args:?}: {err}");
        assert!(!out.exists());
    }
    // A roughness map of another size: refused before any file is renamed in.
    let rough = dir.path().join("r.dds");
    let Some(mut cmd) = cli() else { return };
    let run = cmd
        .arg("bake")
        .args([i, "-o", o, "--roughness", rough.to_str().unwrap(), "--roughness-in", small.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{err}");
    assert!(err.contains("the roughness map is 16x16 but the height map is 32x32"), "{err}");
    assert!(!out.exists() && !rough.exists());
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left.len(), 2, "no temporary left behind: {left:?}");
}

#[test]
fn a_scene_writes_the_same_texture_bytes_as_bake_and_a_mesh_bakes_to_dds() {
    let dir = tempfile::tempdir().unwrap();
    let input = height_map(dir.path(), "h.png", 64, 48, sharp);
    let dds = dir.path().join("bake.dds");
    let rough = dir.path().join("bake_r.ktx2");
    if !bake(&[
        input.to_str().unwrap(),
        "-o",
        dds.to_str().unwrap(),
        "--roughness",
        rough.to_str().unwrap(),
        "--mips",
        "5",
        "--zstd",
        "9",
        "--base-roughness",
        "0.25",
    ]) {
        return;
    }
    let scene = dir.path().join("scene.toml");
    std::fs::write(
        &scene,
        "[defaults]\noutput_dir = \"out\"\nmips = 5\nzstd = 9\nbase_roughness = 0.25\n\n[[job]]\ninput = \"h.png\"\noutputs = [\"normal_dds\", \"roughness_ktx2\"]\n",
    )
    .unwrap();
    let Some(mut cmd) = cli() else { return };
    let run = cmd.arg("batch").arg(&scene).arg("-q").output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert_eq!(std::fs::read(dir.path().join("out/h_n.dds")).unwrap(), std::fs::read(&dds).unwrap());
    assert_eq!(std::fs::read(dir.path().join("out/h_r.ktx2")).unwrap(), std::fs::read(&rough).unwrap());
    // A second run is up to date; a changed texture setting is not.
    let Some(mut cmd) = cli() else { return };
    let again = cmd.arg("batch").arg(&scene).output().unwrap();
    assert!(String::from_utf8_lossy(&again.stderr).contains("up to date") || String::from_utf8_lossy(&again.stdout).contains("up to date"));
    std::fs::write(&scene, std::fs::read_to_string(&scene).unwrap().replace("mips = 5", "mips = 4")).unwrap();
    let Some(mut cmd) = cli() else { return };
    let changed = cmd.arg("batch").arg(&scene).arg("-q").output().unwrap();
    assert!(changed.status.success());
    let (d, _) = dds_levels(&dir.path().join("out/h_n.dds"));
    assert_eq!(d.get_num_mipmap_levels(), 4);

    // A mesh's tangent-space bake, chained from its normals on the host.
    let mesh = dir.path().join("quad.obj");
    std::fs::write(
        &mesh,
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n",
    )
    .unwrap();
    let mesh_dds = dir.path().join("mesh.dds");
    let mesh_exr = dir.path().join("mesh.exr");
    assert!(bake(&[
        input.to_str().unwrap(),
        "--mesh",
        mesh.to_str().unwrap(),
        "--space",
        "tangent",
        "-o",
        mesh_dds.to_str().unwrap(),
        "-o",
        mesh_exr.to_str().unwrap(),
        "--depth",
        "f32"
    ]));
    let truth = exr_normals(&mesh_exr);
    let (_, levels) = dds_levels(&mesh_dds);
    assert!(mean_angle(&decode_bc5(&levels[0], 64, 48, false), &truth.texels) < 0.5);
}

#[test]
fn a_16384_map_chains_in_bands_whose_buffers_and_gathered_levels_stay_small() {
    use bumpbake::bake::mips::plan::MipEncode;
    use bumpbake::bake::{BakePlan, MipContent, MipPlan, Packing};
    use bumpbake::DeviceLimits;
    // lavapipe's limits; the plan is made before any GPU object exists.
    let limits = DeviceLimits { max_storage_buffer_range: 128 << 20, max_workgroup_count: [65535, 65535], memory_budget: 2 << 30 };
    let n = 16384;
    let plan = BakePlan::new(n, n, &bumpbake::BakeSettings::default(), bumpbake::Outputs::NORMALS, Packing::F32, &limits, None).unwrap();
    let levels = full_chain(n, n);
    let encodes = vec![
        MipEncode { format: bumpbake::io::TextureFormat::Bc5, content: MipContent::Normals, levels },
        MipEncode { format: bumpbake::io::TextureFormat::Bc4, content: MipContent::Roughness, levels },
    ];
    let chain = MipPlan { levels, encodes, normals: MipNormals::Average, base_roughness: 0.0 };
    let plan = plan.with_mips(chain, false, &limits, None).unwrap();
    let bands = plan.mips.as_ref().unwrap();
    // Bands of R = 2^m whole rows, the last taking the rest; level t = m − 2 is the last made in
    // a band, four rows of it per band.
    assert!(bands.band_rows.is_power_of_two() && bands.band_rows >= 8);
    assert_eq!(bands.in_band, bands.band_rows.trailing_zeros() - 2);
    assert!(plan.tiles.iter().all(|t| t.x == 0 && t.width == n && t.y % bands.band_rows == 0));
    assert_eq!(plan.tiles.iter().map(|t| t.height as u64).sum::<u64>(), n as u64);
    // What one submission slot holds (heights, normals, sums, encoded bytes), twice, and the
    // level-t sums gathered for the last submission: far below the 16384² map's own 3 GiB of
    // float normals, and within 1 GiB.
    let slot: u64 = plan.buffers.iter().map(|b| b.bytes).sum::<u64>() + bands.sums_bytes + bands.out_bytes;
    let top = bands.top_regions().first().map_or(0, |r| r.w as u64 * r.h as u64 * 32);
    assert!(2 * slot + top < 256 << 20, "slots {slot} bytes, gathered {top} bytes");
    assert!(!plan.read_normals && plan.buffers.iter().all(|b| b.bytes <= limits.max_storage_buffer_range));
    // Every level's size is known now: the file's size before its first byte.
    let bytes: u64 = (0..levels).map(|k| level_size(n, n, k)).map(|(w, h)| bumpbake::io::TextureFormat::Bc5.level_bytes(w, h)).sum();
    assert_eq!(bytes, 357_913_968, "the 15 levels of a 16384² BC5");
}
