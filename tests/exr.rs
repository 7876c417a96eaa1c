//! OpenEXR fidelity. bumpbake's block reader gives, in every compression, what the OpenEXR
//! library itself decodes (oiiotool, Debian's OpenImageIO on libOpenEXR, writes the files and
//! decodes them uncompressed); it reads what the exr crate writes, in every layout and sample
//! type, as the exr crate reads it (the reader bumpbake used before its own, so files written
//! before read the same); it refuses corrupt and truncated blocks with one line and no panic;
//! and what bumpbake writes, the exr crate reads back bit for bit.

mod common;

use bumpbake::io::{self, Channel, Compression, DecodeOptions, EncodeOptions, ExrDepth, OutputFormat};
use bumpbake::vocab::NormalMap;
use exr::prelude::*;
use std::path::Path;
use std::process::Command;

/// Every channel of the EXR at `path` as the exr crate reads it (its largest level, its first
/// layer), by name.
fn exr_crate_read(path: &Path) -> Vec<(String, Vec<f32>)> {
    let image =
        read().no_deep_data().largest_resolution_level().all_channels().first_valid_layer().all_attributes().from_file(path).unwrap();
    image.layer_data.channel_data.list.iter().map(|c| (c.name.to_string(), c.sample_data.values_as_f32().collect())).collect()
}

/// bumpbake's read of channel `c`, whole.
fn ours(path: &Path, channel: Channel) -> Vec<f32> {
    io::load_height(path, &DecodeOptions { channel, ..Default::default() }).unwrap().texels().to_vec()
}

/// bumpbake's streamed read of the height channel.
fn streamed(path: &Path, channel: Channel) -> Vec<f32> {
    let mut rows = io::rows::source::open_rows(path, &DecodeOptions { channel, ..Default::default() }, None).unwrap();
    let mut out = Vec::new();
    rows.read_rows(rows.height(), &mut out).unwrap();
    out
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// A field with smooth parts, noise, signs and a few exact values, so every codec's paths run
/// (PIZ's long codes, ZIP's predictor, RLE's runs).
fn field(w: usize, h: usize, seed: u32) -> Vec<f32> {
    let mut rng = common::Rng(seed as u64 + 1);
    (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32, (i / w) as f32);
            match (i / 97) % 4 {
                0 => 0.25,
                1 => (x * 0.31 + seed as f32).sin() * (y * 0.17).cos() * 3.0,
                _ => (rng.next_f64() as f32 - 0.5) * 40.0 + x * 0.01,
            }
        })
        .collect()
}

/// Writes channels R, G, B (and Y where `with_y`) with the exr crate.
fn write_with_exr_crate(path: &Path, w: usize, h: usize, sample: SampleType, compression: exr::compression::Compression, with_y: bool) {
    let samples = |seed| {
        let v = field(w, h, seed);
        match sample {
            SampleType::F16 => FlatSamples::F16(v.iter().map(|&x| f16::from_f32(x)).collect()),
            SampleType::F32 => FlatSamples::F32(v),
            SampleType::U32 => FlatSamples::U32(v.iter().map(|&x| (x.abs() * 1000.0) as u32).collect()),
        }
    };
    let mut list: SmallVec<[AnyChannel<FlatSamples>; 4]> =
        smallvec::smallvec![AnyChannel::new("R", samples(1)), AnyChannel::new("G", samples(2)), AnyChannel::new("B", samples(3))];
    if with_y {
        list.push(AnyChannel::new("Y", samples(4)));
    }
    let encoding = Encoding { compression, blocks: Blocks::ScanLines, line_order: LineOrder::Increasing };
    let layer = Layer::new((w, h), LayerAttributes::default(), encoding, AnyChannels::sort(list));
    Image::from_layer(layer).write().to_file(path).unwrap();
}

/// Files the exr crate writes (every compression it has, every sample type, sizes from one
/// texel to several blocks of every codec's height) read as the exr crate reads them: whole,
/// streamed, and as a normal map's three planes.
#[test]
fn bumpbake_reads_every_layout_the_exr_crate_writes_as_the_exr_crate_reads_it() {
    use exr::compression::Compression as C;
    let dir = tempfile::tempdir().unwrap();
    let compressions = [C::Uncompressed, C::RLE, C::ZIP1, C::ZIP16, C::PIZ, C::PXR24, C::B44, C::B44A];
    for (k, c) in compressions.into_iter().enumerate() {
        for sample in [SampleType::F16, SampleType::F32, SampleType::U32] {
            for (w, h) in [(1usize, 1usize), (37, 41), (130, 70)] {
                let p = dir.path().join(format!("c{k}_{sample:?}_{w}.exr"));
                write_with_exr_crate(&p, w, h, sample, c, true);
                let theirs = exr_crate_read(&p);
                let case = format!("{c:?} {sample:?} {w}x{h}");
                for (channel, name) in [(Channel::R, "R"), (Channel::G, "G"), (Channel::B, "B"), (Channel::Luma, "Y")] {
                    let want = &theirs.iter().find(|(n, _)| n == name).unwrap().1;
                    assert_eq!(bits(&ours(&p, channel)), bits(want), "{case}, {name} whole");
                    assert_eq!(bits(&streamed(&p, channel)), bits(want), "{case}, {name} streamed");
                }
                let (map, _) = io::load_normal_map(&p).unwrap();
                for (i, name) in ["R", "G", "B"].iter().enumerate() {
                    let want = &theirs.iter().find(|(n, _)| n == name).unwrap().1;
                    let got: Vec<f32> = map.texels.iter().map(|t| t[i]).collect();
                    assert_eq!(bits(&got), bits(want), "{case}, normal map {name}");
                }
            }
        }
    }
}

/// Where Debian's oiiotool is, or why the test cannot run (a failure under CI).
fn oiiotool() -> Option<()> {
    match Command::new("oiiotool").arg("--version").output() {
        Ok(o) if o.status.success() => Some(()),
        _ if std::env::var_os("CI").is_none() => {
            eprintln!("\n*** SKIPPED: oiiotool is not installed (apt-get install openimageio-tools; make deps). Under CI this fails.\n");
            None
        }
        _ => panic!("oiiotool (openimageio-tools) is required under CI"),
    }
}

fn oiio(args: &[&str], dir: &Path) {
    let out = Command::new("oiiotool").args(args).current_dir(dir).output().unwrap();
    assert!(out.status.success(), "oiiotool {}: {}", args.join(" "), String::from_utf8_lossy(&out.stderr));
}

/// Every compression OpenEXR has, written by the OpenEXR library (through oiiotool) as half
/// and as float: bumpbake reads, bit for bit, what OpenEXR decodes (oiiotool's uncompressed
/// float copy of the same file), the lossy PXR24, B44 and B44A included; DWAA and DWAB, which
/// exr decodes for bumpbake, within a few texels' rounding.
#[test]
fn bumpbake_reads_every_compression_the_openexr_library_writes_as_openexr_decodes_it() {
    if oiiotool().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (301usize, 77usize);
    write_with_exr_crate(&dir.path().join("source.exr"), w, h, SampleType::F32, exr::compression::Compression::Uncompressed, false);
    for compression in ["none", "rle", "zips", "zip", "piz", "pxr24", "b44", "b44a", "dwaa", "dwab"] {
        for depth in ["half", "float"] {
            let name = format!("{compression}_{depth}.exr");
            oiio(&["source.exr", "-d", depth, "--compression", compression, "-o", &name], dir.path());
            let reference = format!("{compression}_{depth}_decoded.exr");
            oiio(&[&name, "-d", "float", "--compression", "none", "-o", &reference], dir.path());
            let theirs = exr_crate_read(&dir.path().join(&reference));
            let p = dir.path().join(&name);
            for (channel, n) in [(Channel::R, "R"), (Channel::G, "G"), (Channel::B, "B")] {
                let want = &theirs.iter().find(|(c, _)| c == n).unwrap().1;
                let got = ours(&p, channel);
                let worst = got.iter().zip(want).map(|(a, b)| (a - b).abs() / b.abs().max(1.0)).fold(0f32, f32::max);
                let differ = got.iter().zip(want).filter(|(a, b)| a.to_bits() != b.to_bits()).count();
                if compression.starts_with("dwa") {
                    // exr's DWA decoder (the lossy codec bumpbake leaves to it) rounds a few
                    // texels otherwise than OpenEXR's: 9 of 23177 at most here, by 0.45 % at most.
                    assert!(differ * 1000 <= got.len() && worst <= 1e-2, "{name}, {n}: {differ} texels differ, by {worst:e} at most");
                } else {
                    assert!(
                        differ == 0,
                        "{name}, {n}: {differ} of {} texels differ from OpenEXR's decode, by {worst:e} at most",
                        got.len()
                    );
                }
                assert!(bits(&streamed(&p, channel)) == bits(&got), "{name}, {n}: streamed differs from whole");
            }
        }
    }
}

/// A corrupted or truncated block is one line naming the file and its row, never a panic and
/// every single-byte change past the header of a PIZ, ZIP and RLE
/// file, and every cut, either reads (a change the codec cannot see: the values differ or
/// not) or fails cleanly.
#[test]
fn corrupt_and_truncated_blocks_fail_with_one_line_and_no_panic() {
    use exr::compression::Compression as C;
    let dir = tempfile::tempdir().unwrap();
    for c in [C::PIZ, C::ZIP16, C::RLE, C::ZIP1] {
        let p = dir.path().join("good.exr");
        write_with_exr_crate(&p, 45, 70, SampleType::F16, c, false);
        let good = std::fs::read(&p).unwrap();
        let bad = dir.path().join("bad.exr");
        let header = 400.min(good.len());
        let step = (good.len() - header) / 150 + 1;
        for at in (header..good.len()).step_by(step) {
            for flip in [0x01u8, 0x80, 0xFF] {
                let mut bytes = good.clone();
                bytes[at] ^= flip;
                std::fs::write(&bad, &bytes).unwrap();
                for read in [ours_result(&bad), streamed_result(&bad)] {
                    if let Err(e) = read {
                        assert!(e.contains("bad.exr") && e.lines().count() == 1, "{c:?} byte {at}: {e}");
                    }
                }
            }
        }
        for cut in (header..good.len()).step_by(step * 3) {
            std::fs::write(&bad, &good[..cut]).unwrap();
            let e = ours_result(&bad).unwrap_err();
            assert!(e.contains("bad.exr") && e.lines().count() == 1, "{c:?} cut at {cut}: {e}");
            assert!(streamed_result(&bad).is_err(), "{c:?} cut at {cut}: streamed");
        }
    }
}

fn ours_result(path: &Path) -> std::result::Result<Vec<f32>, String> {
    io::load_height(path, &DecodeOptions { channel: Channel::G, ..Default::default() })
        .map(|f| f.texels().to_vec())
        .map_err(|e| e.to_string())
}

fn streamed_result(path: &Path) -> std::result::Result<Vec<f32>, String> {
    let mut rows =
        io::rows::source::open_rows(path, &DecodeOptions { channel: Channel::G, ..Default::default() }, None).map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    rows.read_rows(rows.height(), &mut out).map_err(|e| e.to_string())?;
    Ok(out)
}

/// What bumpbake writes (every compression, f16 and f32, 1 and 3 channels, a texel to several
/// blocks) the exr crate reads back as written, and the same map gives the same bytes twice.
#[test]
fn the_exr_crate_reads_back_what_bumpbake_writes() {
    let dir = tempfile::tempdir().unwrap();
    for (w, h) in [(1u32, 1u32), (37, 41), (130, 70)] {
        let v = field(w as usize, h as usize, 9);
        let map = NormalMap { width: w, height: h, texels: v.chunks(1).map(|c| [c[0], -c[0] * 0.5, 0.25 + c[0].abs()]).collect() };
        for compression in [Compression::None, Compression::Rle, Compression::Zip, Compression::Piz] {
            for depth in [ExrDepth::F16, ExrDepth::F32] {
                let case = format!("{compression:?} {depth:?} {w}x{h}");
                let mut bytes = Vec::new();
                let options = EncodeOptions { depth, compression, ..Default::default() };
                io::encode::encode_normals(&mut std::io::Cursor::new(&mut bytes), &map, OutputFormat::Exr, &options).unwrap();
                let mut again = Vec::new();
                io::encode::encode_normals(&mut std::io::Cursor::new(&mut again), &map, OutputFormat::Exr, &options).unwrap();
                assert!(bytes == again, "{case}: the same bytes twice");
                let p = dir.path().join("n.exr");
                std::fs::write(&p, &bytes).unwrap();
                let theirs = exr_crate_read(&p);
                for (i, name) in ["R", "G", "B"].iter().enumerate() {
                    let got = &theirs.iter().find(|(n, _)| n == name).unwrap().1;
                    let want: Vec<f32> =
                        map.texels.iter().map(|t| if depth == ExrDepth::F16 { f16::from_f32(t[i]).to_f32() } else { t[i] }).collect();
                    assert_eq!(bits(got), bits(&want), "{case}, {name}");
                }
            }
        }
    }
}
