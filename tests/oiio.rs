//! An independent reader: OpenImageIO's `oiiotool --dumpdata` reads bumpbake's EXR and PNG
//! outputs, and its values must be the ones the f64 reference predicts.

mod common;

use bumpbake::io::encode::png_code;
use bumpbake::io::PngBits;
use bumpbake::math::reference;
use bumpbake::{BakeSettings, HeightField, Kernel, SampleDepth, Scale, Wrap};
use common::{angle_deg, cli, write_gray16, Rng};
use std::path::Path;
use std::process::Command;

/// Every pixel's values as oiiotool prints them (`Pixel (x, y): v v v`), row-major; for integer
/// images the first numbers are the raw codes.
fn oiio_dump(path: &Path, channels: usize) -> Option<Vec<Vec<f64>>> {
    let out = match Command::new("oiiotool").arg("--dumpdata").arg(path).output() {
        Ok(o) => o,
        Err(_) if std::env::var_os("CI").is_none() => {
            eprintln!("\n*** SKIPPED: oiiotool is not installed (apt-get install openimageio-tools; make deps). Under CI this fails.\n");
            return None;
        }
        Err(e) => panic!("oiiotool is required under CI: {e}"),
    };
    assert!(out.status.success(), "oiiotool failed on {}: {}", path.display(), String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter_map(|l| l.trim().strip_prefix("Pixel ("))
        .map(|l| {
            let values = l.split_once(':').expect("Pixel (x, y): values").1;
            values.split_whitespace().take(channels).map(|v| v.parse().expect("a number")).collect()
        })
        .collect();
    Some(rows)
}

#[test]
fn openimageio_reads_the_values_the_reference_predicts() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (11u32, 6u32);
    let mut rng = Rng(5);
    let samples: Vec<u16> = (0..w * h).map(|_| (rng.next_f64() * 65535.0) as u16).collect();
    write_gray16(&dir.path().join("h.png"), w, h, &samples);
    let field = HeightField::new(w, h, samples.iter().map(|&v| v as f32 / 65535.0).collect(), SampleDepth::U16).unwrap();

    let Some(mut cmd) = cli() else { return };
    let out = cmd
        .args(["bake", "h.png", "-o", "n32.exr", "--depth", "f32", "-o", "n.png", "--derivatives", "d.exr"])
        .args(["--kernel", "prewitt", "--wrap", "repeat", "--strength", "3", "--compression", "piz"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = BakeSettings {
        kernel: Kernel::Prewitt,
        wrap_u: Wrap::Repeat,
        wrap_v: Wrap::Repeat,
        scale: Scale::strength(3.0),
        ..Default::default()
    };
    let want = reference::bake(&field, &s);

    let Some(exr) = oiio_dump(&dir.path().join("n32.exr"), 3) else { return };
    assert_eq!(exr.len(), (w * h) as usize);
    for (i, (got, r)) in exr.iter().zip(&want.normals).enumerate() {
        assert!(angle_deg([got[0], got[1], got[2]], *r) < 0.01, "texel {i}: oiiotool read {got:?}, reference {r:?}");
    }

    let png = oiio_dump(&dir.path().join("n.png"), 3).unwrap();
    for (i, (got, r)) in png.iter().zip(&want.normals).enumerate() {
        for k in 0..3 {
            let expect = png_code(r[k] as f32, PngBits::Sixteen) as f64;
            assert!((got[k] - expect).abs() <= 1.0, "texel {i}: code {} vs {expect}", got[k]);
        }
    }

    let d = oiio_dump(&dir.path().join("d.exr"), 2).unwrap();
    for (i, (got, r)) in d.iter().zip(&want.derivatives).enumerate() {
        for k in 0..2 {
            assert!((got[k] - r[k]).abs() < 1e-5, "texel {i}: B {} vs {}", got[k], r[k]);
        }
    }
}
