//! Numerical stability on stiff and extreme inputs (the fields of `report::stress`), checked here
//! directly on the baked texels: finite, unit length, exact at strength 0, monotone in strength,
//! horizontal in the limit, and in agreement with the f64 reference.

mod common;

use bumpbake::io::encode::{decode_normals, encode_normals};
use bumpbake::io::{EncodeOptions, ExrDepth, OutputFormat, PngBits};
use bumpbake::math::reference;
use bumpbake::report::stress::{fields, STRENGTHS};
use bumpbake::{BakeSettings, Error, Green, HeightField, Kernel, Outputs, SampleDepth, Scale, Wrap};
use common::{angle_deg, assert_no_validation_messages, baker, widen};

fn length(n: [f32; 3]) -> f64 {
    widen(n).iter().map(|v| v * v).sum::<f64>().sqrt()
}

fn reread(map: &bumpbake::NormalMap, format: OutputFormat, bits: PngBits) -> Vec<[f32; 3]> {
    let mut bytes = std::io::Cursor::new(Vec::new());
    encode_normals(&mut bytes, map, format, &EncodeOptions { depth: ExrDepth::F16, bits, ..Default::default() }).unwrap();
    decode_normals(bytes.get_ref()).unwrap().texels
}

#[test]
fn stiff_and_extreme_inputs_give_finite_unit_normals_that_match_the_reference() {
    let Some(mut baker) = baker() else { return };
    let mut worst_angle = 0f64;
    for sf in fields() {
        for kernel in Kernel::ALL {
            for wrap in Wrap::ALL {
                let mut previous_tilt: Option<Vec<f64>> = None;
                for strength in STRENGTHS {
                    let what = format!("{} {kernel} {wrap} S={strength:e}", sf.name);
                    let s = BakeSettings {
                        kernel,
                        wrap_u: wrap,
                        wrap_v: wrap,
                        scale: Scale::strength(strength),
                        green: Green::Up,
                        ..Default::default()
                    };
                    let baked = baker.bake(&sf.field, &s, Outputs::ALL).unwrap();
                    let normals = baked.normals().unwrap();
                    let derivs = baked.derivatives().unwrap();
                    let want = reference::bake(&sf.field, &s);
                    assert!(derivs.texels.iter().flatten().all(|v| v.is_finite()), "{what}: non-finite derivative");
                    for (i, n) in normals.texels.iter().enumerate() {
                        assert!(n.iter().all(|v| v.is_finite()), "{what}: texel {i} is {n:?}");
                        assert!((length(*n) - 1.0).abs() <= 1e-6, "{what}: texel {i} has length {}", length(*n));
                        let a = angle_deg(widen(*n), want.normals[i]);
                        assert!(a < 0.01, "{what}: texel {i} is {a}° from the reference");
                        worst_angle = worst_angle.max(a);
                    }
                    for (format, bits, tol) in [
                        (OutputFormat::Exr, PngBits::Sixteen, 1e-3),
                        (OutputFormat::Png, PngBits::Sixteen, 1e-3),
                        // Half an 8-bit code per component: at most √3·0.5/127.5 ≈ 6.8e-3.
                        (OutputFormat::Png, PngBits::Eight, 7e-3),
                    ] {
                        for n in reread(normals, format, bits) {
                            assert!((length(n) - 1.0).abs() <= tol, "{what}: {format:?} {bits:?} read back with length {}", length(n));
                        }
                    }
                    if strength == 0.0 {
                        assert!(normals.texels.iter().all(|n| *n == [0.0, 0.0, 1.0]), "{what}: strength 0 must be exactly flat");
                    }
                    // Tilt from vertical never decreases as the strength grows.
                    let tilt: Vec<f64> = normals.texels.iter().map(|n| (n[0] as f64).hypot(n[1] as f64).atan2(n[2] as f64)).collect();
                    if let Some(prev) = &previous_tilt {
                        for (i, (t, p)) in tilt.iter().zip(prev).enumerate() {
                            assert!(*t >= p - 1e-7, "{what}: texel {i} tilted back from {p} to {t}");
                        }
                    }
                    previous_tilt = Some(tilt);
                    if strength == f32::MAX as f64 {
                        for (i, n) in normals.texels.iter().enumerate() {
                            let w = sf.field.width();
                            let (gx, gy) = reference::gradient(&sf.field, &s, i as u32 % w, i as u32 / w);
                            if gx == 0.0 && gy == 0.0 {
                                assert_eq!(*n, [0.0, 0.0, 1.0], "{what}: texel {i} has no gradient");
                            } else if strength * gx.hypot(gy) > 1e7 {
                                assert!(n[2].abs() < 1e-6, "{what}: texel {i} is not horizontal: {n:?}");
                                assert!(angle_deg(widen(*n), [-gx, -gy, 0.0]) < 0.01, "{what}: texel {i} leans off −∇h");
                            }
                        }
                    }
                }
            }
        }
    }
    eprintln!("largest GPU-reference angle over the stress set: {worst_angle:.3e}°");
    assert_no_validation_messages(&baker);
}

#[test]
fn nan_and_infinite_heights_are_refused_naming_the_texel() {
    let Some(mut baker) = baker() else { return };
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let field = HeightField::from_fn(6, 5, SampleDepth::F32, |c, r| if (c, r) == (4, 3) { bad } else { 0.1 });
        match baker.bake(&field, &BakeSettings::default(), Outputs::NORMALS) {
            Err(e @ Error::NonFinite(_)) => {
                let msg = e.to_string();
                assert!(msg.contains("row 3, column 4"), "{msg}");
                assert_eq!(e.exit_code(), 1);
            }
            other => panic!("{bad}: expected a refusal, got {other:?}"),
        }
        let mut fixed = field.clone();
        assert_eq!(fixed.replace_nonfinite(0.1), 1);
        assert!(baker.bake(&fixed, &BakeSettings::default(), Outputs::NORMALS).is_ok());
    }
    assert_no_validation_messages(&baker);
}
