//! Property tests and a mutation test: random bakes against the reference, and thousands of
//! corrupted PNG and EXR files through the decoder and the bake, which must give a clean error
//! or a valid result, never a panic.

mod common;

use bumpbake::io::{load_height, DecodeOptions};
use bumpbake::math::reference;
use bumpbake::{BakeSettings, HeightField, Kernel, Outputs, SampleDepth, Scale, Wrap};
use common::{angle_deg, assert_no_validation_messages, baker, widen, write_gray16, Rng};
use proptest::prelude::*;
use std::cell::RefCell;

#[test]
fn random_bakes_match_the_reference() {
    let Some(baker) = baker() else { return };
    let baker = RefCell::new(baker);
    let config = ProptestConfig { cases: 40, failure_persistence: None, ..ProptestConfig::default() };
    proptest!(config, |(
        w in 1u32..=300,
        h in 1u32..=300,
        kernel in 0usize..Kernel::ALL.len(),
        wrap_u in 0usize..3,
        wrap_v in 0usize..3,
        log_strength in -3.0f64..3.0,
        depth in 0usize..3,
        seed in any::<u64>(),
    )| {
        let depth = [SampleDepth::U8, SampleDepth::U16, SampleDepth::F32][depth];
        let mut rng = Rng(seed | 1);
        let field = HeightField::from_fn(w, h, depth, |_, _| {
            let v = rng.next_f64();
            match depth {
                SampleDepth::U8 => ((v * 255.0).round() / 255.0) as f32,
                SampleDepth::U16 => ((v * 65535.0).round() / 65535.0) as f32,
                SampleDepth::F32 => (v * 2.0 - 1.0) as f32,
            }
        });
        let s = BakeSettings {
            kernel: Kernel::ALL[kernel],
            wrap_u: Wrap::ALL[wrap_u],
            wrap_v: Wrap::ALL[wrap_v],
            scale: Scale::strength(10f64.powf(log_strength)),
            ..Default::default()
        };
        let n = baker.borrow_mut().bake(&field, &s, Outputs::NORMALS).unwrap().into_normals().unwrap();
        let want = reference::bake(&field, &s);
        for (i, (g, r)) in n.texels.iter().zip(&want.normals).enumerate() {
            prop_assert!(g.iter().all(|v| v.is_finite()));
            let len = widen(*g).iter().map(|v| v * v).sum::<f64>().sqrt();
            prop_assert!((len - 1.0).abs() < 1e-6, "texel {} length {}", i, len);
            let a = angle_deg(widen(*g), *r);
            prop_assert!(a < 0.01, "{}x{} {:?}: texel {} is {}° off", w, h, s, i, a);
        }
    });
    assert_no_validation_messages(&baker.borrow());
}

fn corrupt(rng: &mut Rng, good: &[u8]) -> Vec<u8> {
    let mut b = good.to_vec();
    match (rng.next_f64() * 4.0) as u32 {
        0 => b.truncate((rng.next_f64() * b.len() as f64) as usize),
        1 => {
            for _ in 0..1 + (rng.next_f64() * 8.0) as usize {
                let i = (rng.next_f64() * b.len() as f64) as usize % b.len();
                b[i] ^= 1 << ((rng.next_f64() * 8.0) as u32);
            }
        }
        2 => {
            let i = (rng.next_f64() * b.len() as f64) as usize % b.len();
            b[i] = [0x00, 0xFF, 0x7F, 0x80][(rng.next_f64() * 4.0) as usize % 4];
            // Lengths and sizes live in big runs of bytes: smash four at once too.
            let j = (rng.next_f64() * b.len() as f64) as usize % b.len();
            for k in j..(j + 4).min(b.len()) {
                b[k] = 0xFF;
            }
        }
        _ => {
            let i = (rng.next_f64() * b.len() as f64) as usize % b.len();
            let junk: Vec<u8> = (0..1 + (rng.next_f64() * 16.0) as usize).map(|_| (rng.next_f64() * 256.0) as u8).collect();
            b.splice(i..i, junk);
        }
    }
    b
}

#[test]
fn thousands_of_corrupted_files_give_clean_errors_or_valid_bakes() {
    let Some(mut baker) = baker() else { return };
    let dir = tempfile::tempdir().unwrap();
    let mut rng = Rng(99);
    let samples: Vec<u16> = (0..24 * 16).map(|_| (rng.next_f64() * 65535.0) as u16).collect();
    write_gray16(&dir.path().join("good.png"), 24, 16, &samples);
    let png = std::fs::read(dir.path().join("good.png")).unwrap();
    let exr_path = dir.path().join("good.exr");
    {
        use exr::prelude::*;
        let ch = SpecificChannels::build().with_channel("Y").with_pixel_fn(|p: Vec2<usize>| ((p.x() * p.y()) as f32 / 100.0,));
        // Uncompressed: a flipped sample decodes, so mutants reach the bake as well.
        Image::from_encoded_channels((24, 16), Encoding::UNCOMPRESSED, ch).write().to_file(&exr_path).unwrap();
    }
    let exr = std::fs::read(&exr_path).unwrap();
    let path = dir.path().join("mutant");
    let (mut errors, mut baked) = (0, 0);
    for i in 0..3000 {
        let bytes = corrupt(&mut rng, if i % 2 == 0 { &png } else { &exr });
        std::fs::write(&path, &bytes).unwrap();
        let decoded = std::panic::catch_unwind(|| load_height(&path, &DecodeOptions::default()));
        let field = match decoded {
            Err(_) => panic!("mutant {i} made the decoder panic; bytes kept at {}", {
                let keep = std::env::temp_dir().join(format!("bumpbake-mutant-{i}"));
                std::fs::write(&keep, &bytes).unwrap();
                keep.display().to_string()
            }),
            Ok(Err(e)) => {
                assert!(!e.to_string().is_empty());
                errors += 1;
                continue;
            }
            Ok(Ok(f)) => f,
        };
        match baker.bake(&field, &BakeSettings::default(), Outputs::NORMALS) {
            Ok(b) => {
                let n = b.into_normals().unwrap();
                assert!(n.texels.iter().flatten().all(|v| v.is_finite()), "mutant {i}");
                baked += 1;
            }
            // Corrupt float data may decode to NaN or Inf heights: a clean refusal.
            Err(e) => {
                assert!(matches!(e, bumpbake::Error::NonFinite(_) | bumpbake::Error::TooLarge { .. }), "mutant {i}: {e}");
                errors += 1;
            }
        }
    }
    eprintln!("3000 mutants: {errors} clean errors, {baked} valid bakes");
    assert!(errors > 500 && baked > 100, "the mutants exercised both paths: {errors} errors, {baked} bakes");
    assert_no_validation_messages(&baker);
}
