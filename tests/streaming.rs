//! Streamed I/O: the row decoders give the heights the whole-image decoders give, and a bake
//! streamed band by band from file to file writes the same bytes whatever its tiles and bands,
//! and the same bytes as the in-memory bake.

mod common;

use bumpbake::io::{self, Channel, DecodeOptions, EncodeOptions, ExrDepth, OutputFormat, PngBits};
use bumpbake::{BakeSettings, Kernel, Outputs, Wrap};
use common::{cli, write_png, Rng};
use png::{BitDepth, ColorType};
use std::path::Path;

fn streamed(path: &Path, options: &DecodeOptions) -> bumpbake::HeightField {
    let mut rows = io::rows::source::open_rows(path, options, None).unwrap();
    assert!(rows.streamed(), "{} should stream", path.display());
    // Odd chunk sizes: rows must come out the same however they are asked for.
    let (w, h) = (rows.width(), rows.height());
    let mut texels = Vec::new();
    let mut n = 1;
    while texels.len() < (w * h) as usize {
        rows.read_rows(n, &mut texels).unwrap();
        n = n % 5 + 2;
    }
    bumpbake::HeightField::new(w, h, texels, rows.depth()).unwrap()
}

#[test]
fn png_rows_give_the_heights_of_the_samples_for_every_layout() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (7u32, 5u32);
    let mut rng = Rng(7);
    let mut bytes = |n: usize| (0..n).map(|_| (rng.next_f64() * 256.0) as u8).collect::<Vec<u8>>();
    let texels = (w * h) as usize;
    // (name, colour, depth, bytes per sample, samples per pixel, channel, expected from raw)
    let cases: Vec<(&str, ColorType, BitDepth, usize, usize, Channel)> = vec![
        ("g8", ColorType::Grayscale, BitDepth::Eight, 1, 1, Channel::Luma),
        ("g16", ColorType::Grayscale, BitDepth::Sixteen, 2, 1, Channel::Luma),
        ("ga8", ColorType::GrayscaleAlpha, BitDepth::Eight, 1, 2, Channel::A),
        ("rgb8", ColorType::Rgb, BitDepth::Eight, 1, 3, Channel::G),
        ("rgb16", ColorType::Rgb, BitDepth::Sixteen, 2, 3, Channel::B),
        ("rgba16", ColorType::Rgba, BitDepth::Sixteen, 2, 4, Channel::A),
    ];
    for (name, colour, depth, bps, spp, channel) in cases {
        let data = bytes(texels * bps * spp);
        let p = dir.path().join(format!("{name}.png"));
        write_png(&p, w, h, colour, depth, &data);
        let pick = match channel {
            Channel::Luma | Channel::R => 0,
            Channel::G => 1,
            Channel::B => 2,
            Channel::A => spp - 1,
        };
        let expected: Vec<f32> = data
            .chunks_exact(bps * spp)
            .map(|px| {
                let s = &px[pick * bps..(pick + 1) * bps];
                if bps == 1 {
                    s[0] as f32 / 255.0
                } else {
                    u16::from_be_bytes([s[0], s[1]]) as f32 / 65535.0
                }
            })
            .collect();
        let options = DecodeOptions { channel, ..Default::default() };
        assert_eq!(streamed(&p, &options).texels(), &expected[..], "{name}");
        let inverted = streamed(&p, &DecodeOptions { invert: true, ..options });
        assert!(inverted.texels().iter().zip(&expected).all(|(a, b)| *a == 1.0 - b), "{name} inverted");
    }
    // Low bit depths and palettes expand as `image` expands them.
    let p = dir.path().join("g1.png");
    write_png(&p, 8, 1, ColorType::Grayscale, BitDepth::One, &[0b1010_0110]);
    assert_eq!(streamed(&p, &DecodeOptions::default()).texels(), &[1.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0]);
    let p = dir.path().join("pal.png");
    {
        let file = std::io::BufWriter::new(std::fs::File::create(&p).unwrap());
        let mut enc = png::Encoder::new(file, 2, 1);
        enc.set_color(ColorType::Indexed);
        enc.set_depth(BitDepth::Eight);
        enc.set_palette(vec![0, 0, 0, 255, 51, 0]);
        enc.write_header().unwrap().write_image_data(&[1, 0]).unwrap();
    }
    assert_eq!(streamed(&p, &DecodeOptions { channel: Channel::G, ..Default::default() }).texels(), &[0.2, 0.0]);
}

fn write_exr_y(path: &Path, w: usize, h: usize, f16: bool, compression: exr::compression::Compression, f: impl Fn(usize, usize) -> f32) {
    use exr::prelude::*;
    let samples = if f16 {
        FlatSamples::F16((0..w * h).map(|i| f16::from_f32(f(i % w, i / w))).collect())
    } else {
        FlatSamples::F32((0..w * h).map(|i| f(i % w, i / w)).collect())
    };
    let encoding = Encoding { compression, blocks: Blocks::ScanLines, line_order: LineOrder::Increasing };
    let layer =
        Layer::new((w, h), LayerAttributes::default(), encoding, AnyChannels::sort(smallvec::smallvec![AnyChannel::new("Y", samples)]));
    Image::from_layer(layer).write().to_file(path).unwrap();
}

#[test]
fn scan_line_exr_streams_the_heights_the_whole_decoder_reads() {
    use exr::compression::Compression as C;
    let dir = tempfile::tempdir().unwrap();
    for (i, (f16, c)) in
        [(true, C::ZIP16), (false, C::ZIP16), (false, C::Uncompressed), (true, C::PIZ), (false, C::RLE)].into_iter().enumerate()
    {
        let p = dir.path().join(format!("y{i}.exr"));
        write_exr_y(&p, 37, 41, f16, c, |x, y| (x as f32 * 0.37).sin() * 3.0 + y as f32 * 0.01);
        for invert in [false, true] {
            let options = DecodeOptions { invert, ..Default::default() };
            let whole = io::load_height(&p, &options).unwrap();
            assert_eq!(streamed(&p, &options).texels(), whole.texels(), "case {i}, invert {invert}");
        }
    }
}

#[test]
fn streamed_exr_refuses_or_replaces_non_finite_heights_before_baking() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("nan.exr");
    write_exr_y(&p, 9, 40, false, exr::compression::Compression::ZIP16, |x, y| if (x, y) == (3, 33) { f32::NAN } else { 0.5 });
    let mut rows = io::rows::source::open_rows(&p, &DecodeOptions::default(), None).unwrap();
    let err = rows.max_abs().unwrap_err().to_string();
    assert!(err.contains("row 33, column 3") && err.contains("nan.exr"), "{err}");
    let mut replacing = io::rows::source::open_rows(&p, &DecodeOptions::default(), Some(2.0)).unwrap();
    assert_eq!(replacing.max_abs().unwrap(), 2.0);
    assert_eq!(replacing.replaced(), 1);
}

fn gray16(path: &Path, w: u32, h: u32, seed: u64) {
    let mut rng = Rng(seed);
    // Smooth bumps plus noise, so every kernel and edge rule matters.
    let samples: Vec<u16> = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f64, (i / w) as f64);
            let v = 0.5 + 0.3 * (x * 0.21).sin() * (y * 0.17).cos() + 0.05 * rng.next_f64();
            (v.clamp(0.0, 1.0) * 65535.0) as u16
        })
        .collect();
    common::write_gray16(path, w, h, &samples);
}

fn bake_files(dir: &Path, args: &[&str], tile: Option<u32>) -> Option<Vec<Vec<u8>>> {
    let mut cmd = cli()?;
    cmd.current_dir(dir).args(["bake", "h.png", "-o", "n.exr", "-o", "n.png", "--derivatives", "d.exr"]).args(args);
    if let Some(t) = tile {
        cmd.args(["--tile", &t.to_string()]);
    }
    let out = cmd.output().unwrap();
    assert!(out.status.success(), "{args:?} tile {tile:?}: {}", String::from_utf8_lossy(&out.stderr));
    Some(["n.exr", "n.png", "d.exr"].iter().map(|f| std::fs::read(dir.join(f)).unwrap()).collect())
}

#[test]
fn streamed_bakes_write_the_same_bytes_whatever_the_tiles_and_bands() {
    let dir = tempfile::tempdir().unwrap();
    gray16(&dir.path().join("h.png"), 257, 129, 3);
    let combos: &[(&[&str], &[u32])] = &[
        (&["--kernel", "central4", "--wrap", "repeat"], &[1, 7, 64]),
        (&["--kernel", "sobel", "--wrap", "mirror"], &[7, 64]),
        (&["--kernel", "scharr", "--wrap-u", "repeat", "--wrap-v", "clamp"], &[7]),
        (&["--kernel", "smooth5", "--wrap-u", "clamp", "--wrap-v", "repeat"], &[7, 64]),
        (&["--surface", "sphere", "--kernel", "central4"], &[7, 64]),
    ];
    for (args, tiles) in combos {
        let Some(whole) = bake_files(dir.path(), args, None) else { return };
        for &t in *tiles {
            let tiled = bake_files(dir.path(), args, Some(t)).unwrap();
            for (i, name) in ["n.exr", "n.png", "d.exr"].iter().enumerate() {
                assert!(tiled[i] == whole[i], "{args:?}: {name} differs with --tile {t}");
            }
        }
    }
}

#[test]
fn a_streamed_bake_writes_what_the_in_memory_bake_encodes() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("h.png");
    gray16(&p, 300, 77, 9);
    let Some(files) = bake_files(dir.path(), &["--kernel", "central4", "--wrap", "repeat", "--strength", "8"], None) else { return };
    let Some(mut baker) = common::baker() else { return };
    let field = io::load_height(&p, &DecodeOptions::default()).unwrap();
    let s = BakeSettings {
        kernel: Kernel::Central4,
        wrap_u: Wrap::Repeat,
        wrap_v: Wrap::Repeat,
        scale: bumpbake::Scale::strength(8.0),
        ..Default::default()
    };
    let baked = baker.bake(&field, &s, Outputs::ALL).unwrap();
    let normals = baked.into_normals().unwrap();
    common::assert_matches_reference(&normals, &field, &s, "the in-memory bake");
    for (format, bytes) in [(OutputFormat::Exr, &files[0]), (OutputFormat::Png, &files[1])] {
        let mut mem = std::io::Cursor::new(Vec::new());
        let options = EncodeOptions { depth: ExrDepth::F16, bits: PngBits::Sixteen, ..Default::default() };
        io::encode::encode_normals(&mut mem, &normals, format, &options).unwrap();
        assert!(&mem.into_inner() == bytes, "{format:?} differs from the in-memory bake");
    }
    common::assert_no_validation_messages(&baker);
}

#[test]
fn a_65536_wide_strip_bakes_in_bands() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (65536u32, 24u32);
    gray16(&dir.path().join("h.png"), w, h, 5);
    let Some(mut cmd) = cli() else { return };
    let out = cmd.current_dir(dir.path()).args(["bake", "h.png", "-o", "n.png", "--timings", "--wrap", "repeat"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("streamed"), "{err}");
    let (cw, ch, codes) = common::read_png_codes(&dir.path().join("n.png"));
    assert_eq!((cw, ch, codes.len()), (w, h, (w * h * 3) as usize));
    // Tiled into narrower columns, the strip gives the same bytes.
    let first = std::fs::read(dir.path().join("n.png")).unwrap();
    let out = cli()
        .unwrap()
        .current_dir(dir.path())
        .args(["bake", "h.png", "-o", "n.png", "--wrap", "repeat", "--tile", "5000"])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(std::fs::read(dir.path().join("n.png")).unwrap() == first, "--tile 5000 changed the strip");
}

#[test]
fn the_pipeline_cache_is_reused_and_a_corrupt_or_foreign_file_is_ignored() {
    let dir = tempfile::tempdir().unwrap();
    gray16(&dir.path().join("h.png"), 40, 30, 1);
    let cache = dir.path().join("cache");
    let bake = || {
        let mut cmd = cli()?;
        let out =
            cmd.current_dir(dir.path()).env("XDG_CACHE_HOME", &cache).args(["bake", "h.png", "-o", "n.png", "--timings"]).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        assert!(out.status.success(), "{err}");
        Some((err, std::fs::read(dir.path().join("n.png")).unwrap()))
    };
    let Some((first, bytes)) = bake() else { return };
    assert!(first.contains("no pipeline cache yet"), "{first}");
    let files: Vec<_> = std::fs::read_dir(cache.join("bumpbake")).unwrap().map(|e| e.unwrap().path()).collect();
    assert_eq!(files.len(), 1, "one cache file per device: {files:?}");
    let inode = || std::os::unix::fs::MetadataExt::ino(&std::fs::metadata(&files[0]).unwrap());
    let written = inode();
    let (second, again) = bake().unwrap();
    assert!(second.contains("pipeline cache loaded"), "{second}");
    assert!(again == bytes, "a cached pipeline bakes the same bytes");
    // A run that added nothing to the cache leaves its file alone (a rewrite is a rename).
    assert_eq!(inode(), written, "a warm run rewrote an unchanged pipeline cache");
    // Garbage, and a valid-looking header of another driver build: both ignored, then replaced.
    let good = std::fs::read(&files[0]).unwrap();
    let mut foreign = good.clone();
    foreign[16] ^= 0xFF; // the cache UUID
    for (what, data) in [("garbage", b"not a pipeline cache at all, not even close".to_vec()), ("foreign", foreign)] {
        std::fs::write(&files[0], &data).unwrap();
        let (err, out) = bake().unwrap();
        assert!(err.contains("no pipeline cache yet"), "{what}: {err}");
        assert!(out == bytes, "{what}: same bytes");
        assert!(std::fs::read(&files[0]).unwrap()[16..32] == good[16..32], "{what}: rewritten for this device");
    }
}

#[test]
fn packed_readback_writes_the_bytes_the_float_path_writes() {
    // One normal-map output: the shader packs its codes or halves. Two outputs: floats come
    // back and the encoders convert. The files must not differ by a bit.
    let dir = tempfile::tempdir().unwrap();
    gray16(&dir.path().join("h.png"), 203, 67, 11);
    let bake = |args: &[&str]| -> Option<()> {
        let out = cli()?.current_dir(dir.path()).args(["bake", "h.png"]).args(args).output().unwrap();
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        Some(())
    };
    let read = |name: &str| std::fs::read(dir.path().join(name)).unwrap();
    // Tiny strengths put components near 0 (half subnormals), huge ones near ±1 and 0.
    for extra in
        [&["--strength", "1"][..], &["--strength", "1e-5"], &["--strength", "3e4", "--kernel", "forward"], &["--surface", "sphere"]]
    {
        for (single, bits) in [("p.png", "8"), ("p.png", "16"), ("p.exr", "16")] {
            let Some(()) = bake(&[&["-o", single, "--bits", bits], extra].concat()) else { return };
            let packed = read(single);
            let other = if single.ends_with(".png") { "other.exr" } else { "other.png" };
            bake(&[&["-o", single, "-o", other, "--bits", bits], extra].concat()).unwrap();
            assert!(read(single) == packed, "{single} ({bits}-bit) {extra:?}: packed and float paths differ");
        }
    }
}
