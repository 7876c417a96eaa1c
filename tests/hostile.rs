//! Hostile and broken inputs, each through `bake` and as one job of a batch: a one-line message
//! naming the file and the cause, the documented exit code, no panic, no output, an existing
//! output untouched, and no temporary file left. Valid but unusual inputs bake with the right
//! heights. The corpus is generated here; nothing large is committed.

mod common;

use bumpbake::io::{load_height, DecodeOptions};
use common::{cli, write_png};
use png::{BitDepth, ColorType};
use std::path::Path;

// ---- tiny PNG writer for what the png crate will not write (interlaced, lying headers) ----

fn crc32(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_be_bytes());
    let mut body = kind.to_vec();
    body.extend_from_slice(data);
    out.extend_from_slice(&body);
    out.extend_from_slice(&crc32(&body).to_be_bytes());
}

/// zlib with stored (uncompressed) deflate blocks.
fn zlib_stored(data: &[u8]) -> Vec<u8> {
    let mut out = vec![0x78, 0x01];
    let blocks: Vec<&[u8]> = if data.is_empty() { vec![&[][..]] } else { data.chunks(65535).collect() };
    for (i, block) in blocks.iter().enumerate() {
        out.push((i + 1 == blocks.len()) as u8);
        out.extend_from_slice(&(block.len() as u16).to_le_bytes());
        out.extend_from_slice(&(!(block.len() as u16)).to_le_bytes());
        out.extend_from_slice(block);
    }
    let (mut a, mut b) = (1u32, 0u32);
    for &x in data {
        a = (a + x as u32) % 65521;
        b = (b + a) % 65521;
    }
    out.extend_from_slice(&((b << 16) | a).to_be_bytes());
    out
}

/// An 8-bit gray PNG with the given IHDR size and interlace flag, and raw (filtered) scanlines.
fn raw_png(w: u32, h: u32, interlace: u8, scanlines: &[u8]) -> Vec<u8> {
    let mut out = vec![0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&w.to_be_bytes());
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 0, 0, 0, interlace]);
    chunk(&mut out, b"IHDR", &ihdr);
    chunk(&mut out, b"IDAT", &zlib_stored(scanlines));
    chunk(&mut out, b"IEND", &[]);
    out
}

/// An 8×8 gray image Adam7-interlaced: pixel (x, y) = 4·(8y + x).
fn interlaced_png() -> Vec<u8> {
    let passes = [(0, 0, 8, 8), (4, 0, 8, 8), (0, 4, 4, 8), (2, 0, 4, 4), (0, 2, 2, 4), (1, 0, 2, 2), (0, 1, 1, 2)];
    let mut data = Vec::new();
    for (x0, y0, dx, dy) in passes {
        for y in (y0..8).step_by(dy) {
            let row: Vec<u8> = (x0..8).step_by(dx).map(|x| (4 * (8 * y + x)) as u8).collect();
            if !row.is_empty() {
                data.push(0);
                data.extend(row);
            }
        }
    }
    raw_png(8, 8, 1, &data)
}

fn gray_png_bytes(w: u32, h: u32) -> Vec<u8> {
    let mut data = Vec::new();
    for y in 0..h {
        data.push(0);
        data.extend((0..w).map(|x| ((x * 7 + y * 13) % 256) as u8));
    }
    raw_png(w, h, 0, &data)
}

// ---- EXR helpers ----

fn exr_minimal_header(flags: u32, extra: &[(&str, &str, Vec<u8>)]) -> Vec<u8> {
    let mut out = vec![0x76, 0x2f, 0x31, 0x01];
    out.extend_from_slice(&(2u32 | flags).to_le_bytes());
    let mut attr = |name: &str, kind: &str, value: &[u8]| {
        out.extend_from_slice(name.as_bytes());
        out.push(0);
        out.extend_from_slice(kind.as_bytes());
        out.push(0);
        out.extend_from_slice(&(value.len() as i32).to_le_bytes());
        out.extend_from_slice(value);
    };
    attr("channels", "chlist", &[0]);
    attr("compression", "compression", &[0]);
    let window: Vec<u8> = [0i32, 0, 0, 0].iter().flat_map(|v| v.to_le_bytes()).collect();
    attr("dataWindow", "box2i", &window);
    attr("displayWindow", "box2i", &window);
    attr("lineOrder", "lineOrder", &[0]);
    attr("pixelAspectRatio", "float", &1f32.to_le_bytes());
    attr("screenWindowCenter", "v2f", &[0; 8]);
    attr("screenWindowWidth", "float", &1f32.to_le_bytes());
    for (n, k, v) in extra {
        attr(n, k, v);
    }
    out.push(0);
    let table_end = out.len() as u64 + 8;
    out.extend_from_slice(&table_end.to_le_bytes());
    out.extend_from_slice(&0i32.to_le_bytes());
    out.extend_from_slice(&0i32.to_le_bytes());
    out
}

fn write_exr_channels(path: &Path, names: &[&str], w: usize, h: usize) {
    use exr::prelude::*;
    let list: SmallVec<[AnyChannel<FlatSamples>; 4]> =
        names.iter().map(|n| AnyChannel::new(*n, FlatSamples::F32(vec![0.5; w * h]))).collect();
    let layer = Layer::new((w, h), LayerAttributes::default(), Encoding::UNCOMPRESSED, AnyChannels::sort(list));
    Image::from_layer(layer).write().to_file(path).unwrap();
}

fn y_exr_bytes(dir: &Path) -> Vec<u8> {
    let p = dir.join("_y.exr");
    write_exr_channels(&p, &["Y"], 16, 16);
    std::fs::read(&p).unwrap()
}

// ---- the harness ----

struct Case {
    name: &'static str,
    file: &'static str,
    make: Box<dyn Fn(&Path)>,
    cause: &'static str,
}

fn case(name: &'static str, file: &'static str, cause: &'static str, make: impl Fn(&Path) + 'static) -> Case {
    Case { name, file, make: Box::new(make), cause }
}

fn bad_inputs() -> Vec<Case> {
    let w = |bytes: Vec<u8>| move |p: &Path| std::fs::write(p, &bytes).unwrap();
    let good = gray_png_bytes(32, 16);
    let idat_at = good.windows(4).position(|x| x == b"IDAT").unwrap();
    let iend_at = good.windows(4).position(|x| x == b"IEND").unwrap();
    let mut bad_crc = good.clone();
    bad_crc[29] ^= 0xFF; // inside IHDR's CRC
    let lying = raw_png(100_000, 100_000, 0, &[0, 0]);
    let tall = raw_png(1, 1 << 31, 0, &[0, 0]);
    vec![
        case("zero-byte file", "empty.png", "empty", w(Vec::new())),
        case("text named .png", "text.png", "not an image", w(b"hello, world\n".to_vec())),
        case("a directory", "dir.png", "directory", |p: &Path| std::fs::create_dir(p).unwrap()),
        case("missing file", "missing.png", "No such file", |_: &Path| {}),
        case("PNG cut inside the header", "cut_header.png", "", w(good[..20].to_vec())),
        case("PNG cut inside the first IDAT", "cut_idat.png", "", w(good[..idat_at + 30].to_vec())),
        case("PNG cut inside the last IDAT", "cut_last_idat.png", "", w(good[..iend_at - 10].to_vec())),
        case("PNG with a bad CRC", "bad_crc.png", "CRC", w(bad_crc)),
        case("IHDR claiming 100000x100000", "huge.png", "100000x100000", w(lying)),
        case("IHDR claiming 1x2^31", "tall.png", "", w(tall)),
        case("EXR cut in half", "cut.exr", "OpenEXR", {
            move |p: &Path| {
                let dir = p.parent().unwrap();
                let b = y_exr_bytes(dir);
                std::fs::write(p, &b[..b.len() / 2]).unwrap()
            }
        }),
        case("EXR with no channels", "nochan.exr", "", w(exr_minimal_header(0, &[]))),
        case("EXR with only unusable channels", "zonly.exr", "the file has Z, foo", |p: &Path| write_exr_channels(p, &["Z", "foo"], 4, 4)),
        case("deep EXR", "deep.exr", "", w(exr_minimal_header(0x800, &[("type", "string", b"deepscanline".to_vec())]))),
        case("EXR with a NaN height", "nan.exr", "row 1, column 2", |p: &Path| {
            use exr::prelude::*;
            let ch = SpecificChannels::build()
                .with_channel("Y")
                .with_pixel_fn(|q: Vec2<usize>| (if (q.x(), q.y()) == (2, 1) { f32::NAN } else { 0.5f32 },));
            Image::from_channels((4, 3), ch).write().to_file(p).unwrap();
        }),
        case("EXR with an infinite height", "inf.exr", "inf", |p: &Path| {
            use exr::prelude::*;
            let ch = SpecificChannels::build()
                .with_channel("Y")
                .with_pixel_fn(|q: Vec2<usize>| (if q.x() == 0 { f32::NEG_INFINITY } else { 0.5f32 },));
            Image::from_channels((4, 3), ch).write().to_file(p).unwrap();
        }),
        case("a GIF", "anim.png", "does not read", w(b"GIF89a\x01\x00\x01\x00\x00\x00\x00;".to_vec())),
    ]
}

fn no_temporaries(dir: &Path) -> bool {
    std::fs::read_dir(dir).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().ends_with(".bumpbake-tmp"))
}

#[test]
fn broken_inputs_fail_cleanly_in_bake_and_in_batch() {
    if cli().is_none() {
        return;
    }
    let cases = bad_inputs();
    assert!(cases.len() >= 17);
    for c in &cases {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        (c.make)(&dir.join(c.file));
        std::fs::write(dir.join("old.png"), "old").unwrap();
        let out = cli().unwrap().args(["bake", c.file, "-o", "old.png", "-o", "new.exr"]).current_dir(dir).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{}: {err}", c.name);
        assert_eq!(err.lines().count(), 1, "{}: not one line: {err}", c.name);
        assert!(err.contains(c.file) && err.contains(c.cause), "{}: {err}", c.name);
        assert!(!err.contains("panicked"), "{}: {err}", c.name);
        assert_eq!(std::fs::read(dir.join("old.png")).unwrap(), b"old", "{}: the old output changed", c.name);
        assert!(!dir.join("new.exr").exists(), "{}", c.name);
        assert!(no_temporaries(dir), "{}", c.name);
        eprintln!("{:<34} -> {}", c.name, err.trim());

        // The same file as one job of a batch: that job fails, naming it; nothing is written.
        std::fs::write(dir.join("scene.toml"), format!("[[job]]\ninput = \"{}\"\n", c.file)).unwrap();
        let out = cli().unwrap().args(["batch", "scene.toml", "-q", "--json", "r.json"]).current_dir(dir).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{} (batch): {err}", c.name);
        assert!(err.contains(c.file) && !err.contains("panicked"), "{} (batch): {err}", c.name);
        let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("r.json")).unwrap()).unwrap();
        assert_eq!(report["jobs"][0]["status"], "failed", "{}", c.name);
        assert!(no_temporaries(dir), "{}", c.name);
    }
}

#[test]
fn unreadable_files_and_unwritable_places_fail_cleanly() {
    if cli().is_none() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::write(dir.join("h.png"), gray_png_bytes(8, 8)).unwrap();
    let root = std::fs::metadata("/proc/self").map(|_| unsafe_is_root()).unwrap_or(false);
    if root {
        eprintln!("*** SKIPPED (running as root, who may read and write anything): no-read-permission and read-only-directory cases");
    } else {
        use std::os::unix::fs::PermissionsExt;
        std::fs::write(dir.join("secret.png"), gray_png_bytes(4, 4)).unwrap();
        std::fs::set_permissions(dir.join("secret.png"), std::fs::Permissions::from_mode(0o000)).unwrap();
        let out = cli().unwrap().args(["bake", "secret.png", "-o", "x.exr"]).current_dir(dir).output().unwrap();
        assert_eq!(out.status.code(), Some(1));
        assert!(String::from_utf8_lossy(&out.stderr).contains("Permission denied"));
        std::fs::create_dir(dir.join("ro")).unwrap();
        std::fs::set_permissions(dir.join("ro"), std::fs::Permissions::from_mode(0o555)).unwrap();
        let out = cli().unwrap().args(["bake", "h.png", "-o", "ro/x.exr"]).current_dir(dir).output().unwrap();
        assert_eq!(out.status.code(), Some(1));
        assert!(String::from_utf8_lossy(&out.stderr).contains("ro/x.exr"));
    }
    // A full disk: a 64 KiB tmpfs, where this test may mount one.
    let full = dir.join("full");
    std::fs::create_dir(&full).unwrap();
    let mounted = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs"])
        .arg(&full)
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if !mounted {
        eprintln!("*** SKIPPED: cannot mount a small tmpfs here (needs root and mount rights): the full-disk case");
        return;
    }
    let big = dir.join("big.png");
    let mut rng = common::Rng(3);
    // 3 MiB of output: more than the output file's 1 MiB write buffer, so the disk fills while
    // the bake still has bands to hand over.
    let samples: Vec<u16> = (0..512 * 512).map(|_| (rng.next_f64() * 65535.0) as u16).collect();
    common::write_gray16(&big, 512, 512, &samples);
    std::fs::write(full.join("n.exr"), "old").unwrap();
    // Small tiles: the encoder fails with bands still to come, so the bake must stop and report
    // the encoder's error, not its own.
    let out = cli()
        .unwrap()
        .args(["bake", "big.png", "-o", "full/n.exr", "--depth", "f32", "--compression", "none", "--tile", "16"])
        .current_dir(dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    let old = std::fs::read(full.join("n.exr")).unwrap();
    let clean = no_temporaries(&full);
    let _ = std::process::Command::new("umount").arg(&full).status();
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("full/n.exr") && err.lines().count() == 1, "{err}");
    assert!(err.contains("space"), "the disk's own error: {err}");
    assert_eq!(old, b"old", "a failed write must not replace the old file");
    assert!(clean, "no temporary left on the full disk");
}

fn unsafe_is_root() -> bool {
    std::fs::read_to_string("/proc/self/status")
        .map(|s| s.lines().any(|l| l.starts_with("Uid:") && l.split_whitespace().nth(1) == Some("0")))
        .unwrap_or(false)
}

#[test]
fn bad_options_exit_2_with_the_usage_hint() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::write(dir.join("h.png"), gray_png_bytes(8, 8)).unwrap();
    for args in [
        &["bake", "h.png", "-o", "n.exr", "--strength", "NaN"][..],
        &["bake", "h.png", "-o", "n.exr", "--strength", "inf"],
        &["bake", "h.png", "-o", "n.exr", "--texel-size", "-0.5", "--height-range", "1"],
        &["bake", "h.png", "-o", "n.exr", "--texel-size", "0", "--height-range", "1"],
        &["bake", "h.png", "-o", "n.exr", "--kernel", "roberts"],
        &["bake", "h.png", "-o", "n.exr", "--strength", "2", "--texel-size", "1", "--height-range", "1"],
        &["bake", "h.png", "-o", "h.png"],
        &["bake", "h.png", "-o", "n.bmp"],
        &["bake", "h.png", "-o", "n.exr", "-o", "n.exr"],
        &["bake", "h.png", "-o", "n.exr", "--max-device-memory", "12Q"],
        &["bake", "h.png", "-o", "n.exr", "--bits", "12"],
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_bumpbake")).args(args).current_dir(dir).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("--help") && !err.contains("panicked"), "{args:?}: {err}");
    }
    assert_eq!(std::fs::read(dir.join("h.png")).unwrap(), gray_png_bytes(8, 8), "the input is untouched");
}

#[test]
fn unusual_but_valid_inputs_decode_to_the_right_heights() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let opts = DecodeOptions::default();
    // 1-, 2- and 4-bit gray: h = v / (2^bits − 1).
    for (depth, bits, packed, want) in [
        (BitDepth::One, 1u32, vec![0b1010_0000u8], vec![1.0, 0.0, 1.0, 0.0]),
        (BitDepth::Two, 2, vec![0b0001_1011], vec![0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0]),
        (BitDepth::Four, 4, vec![0x0F, 0x5A], vec![0.0, 1.0, 5.0 / 15.0, 10.0 / 15.0]),
    ] {
        let p = dir.join(format!("g{bits}.png"));
        write_png(&p, 4, 1, ColorType::Grayscale, depth, &packed);
        let f = load_height(&p, &opts).unwrap();
        for (got, want) in f.texels().iter().zip(&want) {
            assert!((*got as f64 - want).abs() < 1e-6, "{bits}-bit: {got} vs {want}");
        }
    }
    // A palette image: the palette's colours, then luma.
    let p = dir.join("pal.png");
    {
        let file = std::io::BufWriter::new(std::fs::File::create(&p).unwrap());
        let mut enc = png::Encoder::new(file, 2, 1);
        enc.set_color(ColorType::Indexed);
        enc.set_depth(BitDepth::Eight);
        enc.set_palette(vec![0, 0, 0, 255, 255, 255]);
        enc.write_header().unwrap().write_image_data(&[1, 0]).unwrap();
    }
    assert_eq!(load_height(&p, &opts).unwrap().texels(), &[1.0, 0.0]);
    // Adam7 interlacing.
    let p = dir.join("adam7.png");
    std::fs::write(&p, interlaced_png()).unwrap();
    let f = load_height(&p, &opts).unwrap();
    for (i, h) in f.texels().iter().enumerate() {
        assert_eq!(*h, (4 * i) as f32 / 255.0, "texel {i}");
    }
    // 16-bit and float TIFF.
    let p = dir.join("g16.tif");
    image::ImageBuffer::<image::Luma<u16>, _>::from_raw(2, 1, vec![0u16, 65535])
        .unwrap()
        .save_with_format(&p, image::ImageFormat::Tiff)
        .unwrap();
    assert_eq!(load_height(&p, &opts).unwrap().texels(), &[0.0, 1.0]);
    let p = dir.join("f32.tif");
    image::Rgb32FImage::from_raw(2, 1, vec![0.25, 0.25, 0.25, -3.0, -3.0, -3.0])
        .unwrap()
        .save_with_format(&p, image::ImageFormat::Tiff)
        .unwrap();
    let f = load_height(&p, &opts).unwrap();
    assert!((f.texels()[0] - 0.25).abs() < 1e-6 && (f.texels()[1] + 3.0).abs() < 1e-5, "{:?}", f.texels());
    // A CMYK JPEG decodes (to RGB, then luma): white paper is high.
    let p = dir.join("cmyk.jpg");
    let pixels: Vec<u8> = (0..64).flat_map(|i| if i < 32 { [0u8, 0, 0, 0] } else { [0, 0, 0, 255] }).collect();
    jpeg_encoder::Encoder::new_file(&p, 100).unwrap().encode(&pixels, 8, 8, jpeg_encoder::ColorType::Cmyk).unwrap();
    let f = load_height(&p, &opts).unwrap();
    assert_eq!((f.width(), f.height()), (8, 8));
    assert!(f.texels()[0] > 0.9 && f.texels()[63] < 0.1, "{:?}", f.texels());
    // EXR: tiled, mip-mapped (level 0), multi-part (the first layer), a data window off the
    // origin, and subnormal heights.
    use exr::prelude::*;
    let p = dir.join("tiled.exr");
    let ch = SpecificChannels::build().with_channel("Y").with_pixel_fn(|q: Vec2<usize>| (q.x() as f32,));
    let enc = Encoding {
        compression: exr::compression::Compression::ZIP16,
        blocks: Blocks::Tiles(Vec2(4, 4)),
        line_order: LineOrder::Increasing,
    };
    Image::from_encoded_channels((10, 6), enc, ch).write().to_file(&p).unwrap();
    assert_eq!(load_height(&p, &opts).unwrap().texels()[..3], [0.0, 1.0, 2.0]);
    let p = dir.join("mip.exr");
    let sizes: Vec<_> = exr::meta::mip_map_levels(exr::math::RoundingMode::Down, Vec2(8, 4)).collect();
    let levels = Levels::Mip {
        level_data: sizes.iter().map(|(i, s)| FlatSamples::F32(vec![*i as f32 + 0.5; s.area()])).collect(),
        rounding_mode: exr::math::RoundingMode::Down,
    };
    let list: SmallVec<[AnyChannel<Levels<FlatSamples>>; 4]> = SmallVec::from_vec(vec![AnyChannel::new("Y", levels)]);
    let enc = Encoding {
        compression: exr::compression::Compression::Uncompressed,
        blocks: Blocks::Tiles(Vec2(4, 4)),
        line_order: LineOrder::Increasing,
    };
    Image::from_layer(Layer::new((8, 4), LayerAttributes::default(), enc, AnyChannels::sort(list))).write().to_file(&p).unwrap();
    let f = load_height(&p, &opts).unwrap();
    assert_eq!((f.width(), f.height(), f.texels()[0]), (8, 4, 0.5), "level 0");
    let p = dir.join("parts.exr");
    let a = Layer::new(
        (3, 2),
        LayerAttributes::named("first"),
        Encoding::UNCOMPRESSED,
        SpecificChannels::build().with_channel("Y").with_pixel_fn(|_| (7.0f32,)),
    );
    let b = Layer::new(
        (5, 5),
        LayerAttributes::named("second"),
        Encoding::UNCOMPRESSED,
        SpecificChannels::build().with_channel("Y").with_pixel_fn(|_| (9.0f32,)),
    );
    Image::empty(ImageAttributes::new(IntegerBounds::from_dimensions((5, 5)))).with_layer(a).with_layer(b).write().to_file(&p).unwrap();
    let f = load_height(&p, &opts).unwrap();
    assert_eq!((f.width(), f.height(), f.texels()[0]), (3, 2, 7.0), "the first part");
    let p = dir.join("offset.exr");
    let attrs = LayerAttributes { layer_position: Vec2(10, 20), ..LayerAttributes::default() };
    let layer = Layer::new(
        (4, 2),
        attrs,
        Encoding::UNCOMPRESSED,
        SpecificChannels::build().with_channel("Y").with_pixel_fn(|q: Vec2<usize>| (q.y() as f32,)),
    );
    Image::from_layer(layer).write().to_file(&p).unwrap();
    let f = load_height(&p, &opts).unwrap();
    assert_eq!((f.width(), f.height()), (4, 2));
    assert_eq!(f.texels()[4], 1.0, "rows of the data window, whatever its origin");
    let p = dir.join("sub.exr");
    let ch = SpecificChannels::build().with_channel("Y").with_pixel_fn(|q: Vec2<usize>| (q.x() as f32 * 1e-40,));
    Image::from_channels((4, 1), ch).write().to_file(&p).unwrap();
    assert_eq!(load_height(&p, &opts).unwrap().texels()[3], 3.0f32 * 1e-40);
}
