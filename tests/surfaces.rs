//! Parametric surfaces and texture transforms on the GPU: the lat/long sphere, general flat
//! frames, and the chain rule of a texture transform.

mod common;

use bumpbake::math::reference;
use bumpbake::math::surface::{sphere_angles, sphere_frame};
use bumpbake::{BakeSettings, HeightField, Kernel, Outputs, SampleDepth, Scale, Surface, UvTransform, Wrap};
use common::{angle_deg, assert_matches_reference, assert_no_validation_messages, baker, widen};
use std::f64::consts::PI;

fn sphere(radius: f64, height_range: f64, kernel: Kernel) -> BakeSettings {
    BakeSettings { kernel, surface: Surface::Sphere { radius }, scale: Scale::strength(height_range), ..Default::default() }
}

/// Bumps on a lat/long map, flat over the three rows next to each pole.
fn globe(w: u32, h: u32) -> HeightField {
    HeightField::from_fn(w, h, SampleDepth::F32, |c, r| {
        let (long, lat) = sphere_angles(c as f64, r as f64, w as f64, h as f64);
        let polar = r < 3 || r >= h - 3;
        let bumps = if polar { 0.0 } else { 0.3 * (3.0 * long).sin() * (4.0 * lat).cos().powi(2) };
        // cos 2·lat is smooth across the poles (no cone there).
        (0.5 + 0.2 * (2.0 * lat).cos() + bumps) as f32
    })
}

#[test]
fn a_sphere_at_zero_strength_gives_its_own_normals() {
    let Some(mut baker) = baker() else { return };
    let (w, h) = (64, 32);
    let field = globe(w, h);
    for kernel in [Kernel::Sobel, Kernel::Central4] {
        let n = baker.bake(&field, &sphere(2.0, 0.0, kernel), Outputs::NORMALS).unwrap().into_normals().unwrap();
        for (i, got) in n.texels.iter().enumerate() {
            let (long, lat) = sphere_angles((i as u32 % w) as f64, (i as u32 / w) as f64, w as f64, h as f64);
            let (p, _, _) = sphere_frame(long, lat, 2.0);
            let want = p / 2.0;
            for k in 0..3 {
                assert!((got[k] as f64 - want[k]).abs() < 1e-6, "texel {i}: {got:?} vs {want}");
            }
        }
    }
    assert_no_validation_messages(&baker);
}

#[test]
fn a_bumpy_sphere_matches_the_reference_and_stays_continuous_across_the_poles() {
    let Some(mut baker) = baker() else { return };
    let (w, h) = (128, 64);
    let field = globe(w, h);
    for kernel in Kernel::ALL {
        let s = sphere(1.5, 0.2, kernel);
        let baked = baker.bake(&field, &s, Outputs::ALL).unwrap();
        let n = baked.into_normals().unwrap();
        let want = reference::bake(&field, &s);
        for (i, (g, r)) in n.texels.iter().zip(&want.normals).enumerate() {
            assert!(g.iter().all(|v| v.is_finite()), "{kernel}: texel {i}");
            let len = widen(*g).iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!((len - 1.0).abs() < 1e-6, "{kernel}: texel {i} length {len}");
            let a = angle_deg(widen(*g), *r);
            assert!(a < 0.01, "{kernel}: texel {i} (row {}) is {a}° from the reference", i as u32 / w);
        }
        // Across each pole: texel c of the pole row and the one 180° away are neighbours on the
        // globe; their normals differ no more than neighbours along a meridian do.
        for row in [0, h - 1] {
            let next = if row == 0 { 1 } else { h - 2 };
            let at = |c: u32, r: u32| widen(n.texels[(r * w + c) as usize]);
            let across = (0..w / 2).map(|c| angle_deg(at(c, row), at(c + w / 2, row))).fold(0.0, f64::max);
            let along = (0..w).map(|c| angle_deg(at(c, row), at(c, next))).fold(0.0, f64::max);
            let step = 180.0 / h as f64; // the latitude between those neighbours, in degrees
            assert!(across <= 2.0 * step + 1e-3 && along <= 2.0 * step, "{kernel} row {row}: across {across}°, along {along}°");
        }
    }
    assert_no_validation_messages(&baker);
}

#[test]
fn a_non_orthogonal_frame_matches_the_reference() {
    let Some(mut baker) = baker() else { return };
    let field = HeightField::from_fn(23, 17, SampleDepth::U16, |c, r| ((c * 7 + r * 13) % 29) as f32 / 29.0);
    let surface = Surface::Flat { p_s: [2.0, 0.3, -0.1], p_t: [0.5, 0.7, 0.2] };
    for kernel in [Kernel::Forward, Kernel::Scharr, Kernel::Smooth5] {
        let s = BakeSettings { kernel, surface, scale: Scale::strength(0.7), ..Default::default() };
        let n = baker.bake(&field, &s, Outputs::NORMALS).unwrap().into_normals().unwrap();
        assert_matches_reference(&n, &field, &s, &format!("{kernel}"));
    }
    assert_no_validation_messages(&baker);
}

#[test]
fn a_texture_transform_follows_the_chain_rule() {
    let Some(mut baker) = baker() else { return };
    let (w, h) = (40u32, 24u32);
    let field = HeightField::from_fn(w, h, SampleDepth::F32, |c, r| {
        ((2.0 * PI * c as f64 / w as f64).sin() * 0.4 + (2.0 * PI * r as f64 / h as f64).cos() * 0.2) as f32
    });
    let plain = BakeSettings { wrap_u: Wrap::Repeat, wrap_v: Wrap::Repeat, scale: Scale::strength(3.0), ..Default::default() };
    let base = baker.bake(&field, &plain, Outputs::ALL).unwrap().into_derivatives().unwrap();
    // Repeating the map 3 times along u: output texel c samples input texel 3c + 1 exactly, and
    // B_u grows threefold while B_v stays.
    let k = 3.0;
    let repeated = BakeSettings { uv: UvTransform { scale: [k, 1.0], ..UvTransform::IDENTITY }, ..plain };
    let d = baker.bake(&field, &repeated, Outputs::ALL).unwrap().into_derivatives().unwrap();
    for r in 0..h {
        for c in 0..w {
            let src = base.texels[(r * w + (3 * c + 1) % w) as usize];
            let got = d.texels[(r * w + c) as usize];
            assert!((got[0] as f64 - k * src[0] as f64).abs() < 1e-4, "B_u at ({c},{r}): {} vs {}·{}", got[0], k, src[0]);
            assert!((got[1] - src[1]).abs() < 1e-4, "B_v at ({c},{r})");
        }
    }
    // Rotation, offset and non-integer repeats against the reference.
    for uv in [
        UvTransform { scale: [8.0, 4.0], ..UvTransform::IDENTITY },
        UvTransform { scale: [1.5, 2.5], offset: [0.3, -0.2], rotate_deg: 30.0 },
        UvTransform { scale: [-1.0, 1.0], offset: [0.0, 0.0], rotate_deg: 90.0 },
    ] {
        for kernel in [Kernel::Sobel, Kernel::Central4] {
            let s = BakeSettings { uv, kernel, ..plain };
            let baked = baker.bake(&field, &s, Outputs::ALL).unwrap();
            assert_matches_reference(&baked.into_normals().unwrap(), &field, &s, &format!("{uv:?} {kernel}"));
        }
    }
    // The same transform on a sphere: the map repeated 8×4 times around the globe.
    let s = BakeSettings { uv: UvTransform { scale: [8.0, 4.0], ..UvTransform::IDENTITY }, ..sphere(1.0, 0.02, Kernel::Sobel) };
    let s = BakeSettings { wrap_u: Wrap::Repeat, wrap_v: Wrap::Repeat, ..s };
    let baked = baker.bake(&field, &s, Outputs::NORMALS).unwrap().into_normals().unwrap();
    assert_matches_reference(&baked, &field, &s, "sphere 8x4");
    assert_no_validation_messages(&baker);
}

#[test]
fn tiled_sphere_and_texture_transform_bakes_are_bit_identical_to_untiled_ones() {
    let (Some(mut whole), Some(mut tiled)) = (baker(), common::baker_with(Some(7))) else { return };
    let field = globe(64, 32);
    let uv = UvTransform { scale: [2.0, 3.0], offset: [0.1, 0.2], rotate_deg: 15.0 };
    for s in [
        sphere(1.0, 0.1, Kernel::Smooth5),
        BakeSettings { wrap_u: Wrap::Repeat, wrap_v: Wrap::Repeat, uv, ..sphere(1.0, 0.1, Kernel::Sobel) },
        BakeSettings { wrap_u: Wrap::Repeat, wrap_v: Wrap::Repeat, uv, kernel: Kernel::Central4, ..Default::default() },
        BakeSettings { surface: Surface::Flat { p_s: [1.0, 0.2, 0.0], p_t: [0.0, 2.0, 0.5] }, ..Default::default() },
    ] {
        let a = whole.bake(&field, &s, Outputs::ALL).unwrap();
        let b = tiled.bake(&field, &s, Outputs::ALL).unwrap();
        assert_eq!(a.stats.tiles, 1);
        assert!(b.stats.tiles > 1);
        assert_eq!(a.normals().ok(), b.normals().ok(), "{s:?}");
        assert_eq!(a.derivatives().ok(), b.derivatives().ok(), "{s:?}");
    }
    assert_no_validation_messages(&whole);
    assert_no_validation_messages(&tiled);
}
