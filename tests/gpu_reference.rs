//! The GPU bake against the CPU f64 reference, on the real Vulkan path with validation on.

mod common;

use bumpbake::math::reference;
use bumpbake::{BakeSettings, Green, HeightField, Kernel, Outputs, SampleDepth, Scale, Wrap};
use common::{angle_deg, assert_no_validation_messages, baker, baker_with, widen, Rng};

const SIZES: [(u32, u32); 6] = [(1, 1), (1, 7), (7, 1), (2, 2), (13, 5), (257, 129)];

/// Random heights quantized as the depth would store them.
fn random_field(w: u32, h: u32, depth: SampleDepth, seed: u64) -> HeightField {
    let mut rng = Rng(seed);
    HeightField::from_fn(w, h, depth, |_, _| {
        let v = rng.next_f64();
        match depth {
            SampleDepth::U8 => (v * 255.0).round() as f32 / 255.0,
            SampleDepth::U16 => (v * 65535.0).round() as f32 / 65535.0,
            SampleDepth::F32 => (v * 4.0 - 2.0) as f32,
        }
    })
}

/// Largest angle (degrees) between GPU and reference normals, and largest derivative error.
fn compare(baker: &mut bumpbake::Baker, field: &HeightField, s: &BakeSettings) -> (f64, f64) {
    let baked = baker.bake(field, s, Outputs::ALL).expect("bake");
    let want = reference::bake(field, s);
    let normals = baked.normals().expect("normals asked for");
    let derivs = baked.derivatives().expect("derivatives asked for");
    let mut worst = 0f64;
    for (i, (g, r)) in normals.texels.iter().zip(&want.normals).enumerate() {
        let len = widen(*g).iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!((len - 1.0).abs() < 1e-6, "texel {i}: |n| = {len}");
        worst = worst.max(angle_deg(widen(*g), *r));
    }
    let mut dworst = 0f64;
    for (g, r) in derivs.texels.iter().zip(&want.derivatives) {
        for k in 0..2 {
            dworst = dworst.max((g[k] as f64 - r[k]).abs() / r[k].abs().max(1.0));
        }
    }
    (worst, dworst)
}

#[test]
fn gpu_matches_the_f64_reference_for_every_kernel_wrap_depth_and_size() {
    let Some(mut baker) = baker() else { return };
    let mut cases = 0;
    for (w, h) in SIZES {
        for depth in [SampleDepth::U8, SampleDepth::U16, SampleDepth::F32] {
            let field = random_field(w, h, depth, 0x9E37_79B9 ^ (w as u64) << 20 ^ (h as u64) << 8 ^ depth as u64);
            for kernel in Kernel::ALL {
                for wrap in Wrap::ALL {
                    let s = BakeSettings {
                        kernel,
                        wrap_u: wrap,
                        wrap_v: wrap,
                        scale: Scale::strength(3.0),
                        green: Green::Up,
                        ..Default::default()
                    };
                    let (angle, deriv) = compare(&mut baker, &field, &s);
                    assert!(angle < 0.01, "{w}x{h} {depth:?} {kernel} {wrap}: {angle}° from the reference");
                    assert!(deriv < 1e-5, "{w}x{h} {depth:?} {kernel} {wrap}: derivative error {deriv}");
                    cases += 1;
                }
            }
        }
    }
    assert_eq!(cases, SIZES.len() * 3 * Kernel::ALL.len() * Wrap::ALL.len());
    assert_no_validation_messages(&baker);
}

#[test]
fn mixed_wraps_green_down_and_physical_units_match_the_reference() {
    let Some(mut baker) = baker() else { return };
    let field = random_field(13, 5, SampleDepth::U16, 7);
    for kernel in Kernel::ALL {
        for (wrap_u, wrap_v) in [(Wrap::Repeat, Wrap::Mirror), (Wrap::Clamp, Wrap::Repeat), (Wrap::Mirror, Wrap::Clamp)] {
            for green in [Green::Up, Green::Down] {
                let scale = Scale::physical(0.01, 0.025, 0.05);
                let s = BakeSettings { kernel, wrap_u, wrap_v, scale, green, ..Default::default() };
                let (angle, deriv) = compare(&mut baker, &field, &s);
                assert!(angle < 0.01, "{kernel} {wrap_u}/{wrap_v} {green:?}: {angle}°");
                assert!(deriv < 1e-5, "{kernel} {wrap_u}/{wrap_v} {green:?}: derivative error {deriv}");
            }
        }
    }
    assert_no_validation_messages(&baker);
}

#[test]
fn tiled_bakes_are_bit_identical_to_untiled_ones() {
    let (Some(mut whole), Some(mut t1), Some(mut t7), Some(mut t64)) =
        (baker(), baker_with(Some(1)), baker_with(Some(7)), baker_with(Some(64)))
    else {
        return;
    };
    // One-texel tiles mean a submission per texel: a smaller map keeps that quick.
    let small = random_field(23, 11, SampleDepth::U16, 13);
    let large = random_field(257, 129, SampleDepth::U16, 11);
    for kernel in Kernel::ALL {
        for wrap in Wrap::ALL {
            let s = BakeSettings { kernel, wrap_u: wrap, wrap_v: wrap, ..BakeSettings::default() };
            for (field, tiled) in [(&small, &mut t1), (&large, &mut t7), (&large, &mut t64)] {
                let want = whole.bake(field, &s, Outputs::ALL).unwrap();
                assert_eq!(want.stats.tiles, 1);
                let got = tiled.bake(field, &s, Outputs::ALL).unwrap();
                assert!(got.stats.tiles > 1);
                assert_eq!(got.normals().ok(), want.normals().ok(), "{kernel} {wrap}: {} tiles", got.stats.tiles);
                assert_eq!(got.derivatives().ok(), want.derivatives().ok(), "{kernel} {wrap}");
            }
        }
    }
    for b in [&whole, &t1, &t7, &t64] {
        assert_no_validation_messages(b);
    }
}

#[test]
fn only_the_requested_results_come_back() {
    let Some(mut baker) = baker() else { return };
    let field = random_field(9, 4, SampleDepth::F32, 3);
    let s = BakeSettings::default();
    let n = baker.bake(&field, &s, Outputs::NORMALS).unwrap();
    assert!(n.normals().is_ok() && n.derivatives().is_err());
    let d = baker.bake(&field, &s, Outputs { normals: false, derivatives: true }).unwrap();
    assert!(d.normals().is_err());
    let all = baker.bake(&field, &s, Outputs::ALL).unwrap();
    assert_eq!(all.normals().ok(), n.normals().ok());
    assert_eq!(all.derivatives().ok(), d.derivatives().ok());
    assert_no_validation_messages(&baker);
}

#[test]
fn every_shader_shape_bakes_the_same_bits_within_the_reference_tolerance() {
    // 4×2 texels is lavapipe's default; 1 the GPU default; shared-memory tiles an option: each
    // is its own shader path.
    let surfaces = [
        bumpbake::Surface::TANGENT,
        bumpbake::Surface::Sphere { radius: 2.0 },
        bumpbake::Surface::Flat { p_s: [1.0, 0.2, 0.0], p_t: [0.1, 1.0, 0.3] },
    ];
    let mut first: Vec<bumpbake::Baked> = Vec::new();
    let shapes = [(1u32, 1u32, false), (2, 1, false), (4, 1, false), (8, 1, false), (4, 2, false), (8, 2, false), (1, 1, true)];
    for (n, (texels, rows, shared)) in shapes.into_iter().enumerate() {
        let Some(mut b) = common::baker_shape(None, texels, rows, shared) else { return };
        assert_eq!(b.texels_per_invocation(), texels);
        assert_eq!(b.shape() == bumpbake::bake::shader::pipelines::Shape::Shared, shared);
        let mut i = 0;
        for (w, h) in [(1, 1), (7, 3), (13, 5), (257, 129)] {
            for kernel in [Kernel::Forward, Kernel::Sobel, Kernel::Central4, Kernel::Smooth5] {
                for surface in surfaces {
                    let field = random_field(w, h, SampleDepth::U16, w as u64 * 31 + h as u64);
                    let s = BakeSettings {
                        kernel,
                        wrap_u: Wrap::Repeat,
                        wrap_v: Wrap::Mirror,
                        surface,
                        scale: Scale::strength(3.0),
                        ..Default::default()
                    };
                    let baked = b.bake(&field, &s, Outputs::ALL).unwrap();
                    if n == 0 {
                        let (angle, _) = compare(&mut b, &field, &s);
                        assert!(angle < 0.01, "{texels} texels, {kernel} {w}x{h}: {angle}°");
                        first.push(baked);
                    } else {
                        let base = &first[i];
                        assert!(
                            baked.normals().ok() == base.normals().ok() && baked.derivatives().ok() == base.derivatives().ok(),
                            "{texels}x{rows} texels (shared: {shared}), {kernel} {w}x{h} {surface:?} differs from 1"
                        );
                    }
                    i += 1;
                }
            }
        }
        assert_no_validation_messages(&b);
    }
}
