//! Height from normals (`math::integrate`, `bake/integrate/`): the device's solve against the
//! f64 direct solve, the round trip through the bake, and the targets of the issue, each printed.

mod common;

use bumpbake::bake::HeightRequest;
use bumpbake::math::integrate::{angle_deg, solve_reference, targets};
use bumpbake::math::layers::normal_slopes;
use bumpbake::{BakeSettings, Baker, HeightField, Kernel, NormalMap, Outputs, SampleDepth, Scale, Wrap};

/// The slopes of a normal map, as `height` reads them.
fn slopes_of(normals: &NormalMap) -> Vec<[f32; 2]> {
    normals.texels.iter().map(|&n| normal_slopes(n)).collect()
}

fn bake(baker: &mut Baker, field: &HeightField, kernel: Kernel, strength: f64, wraps: [Wrap; 2]) -> NormalMap {
    let settings = BakeSettings { kernel, scale: Scale::strength(strength), wrap_u: wraps[0], wrap_v: wraps[1], ..Default::default() };
    baker.bake(field, &settings, Outputs::NORMALS).expect("bake").normals().expect("normals").clone()
}

/// RMS of (a − b) after removing the mean difference, over `range`.
fn rms_error(a: &[f32], b: &[f64], range: f64) -> f64 {
    let n = a.len() as f64;
    let mean = a.iter().zip(b).map(|(x, y)| *x as f64 - y).sum::<f64>() / n;
    (a.iter().zip(b).map(|(x, y)| (*x as f64 - y - mean).powi(2)).sum::<f64>() / n).sqrt() / range
}

fn mean_angle(a: &NormalMap, b: &NormalMap) -> f64 {
    let w = |n: [f32; 3]| n.map(|v| v as f64);
    a.texels.iter().zip(&b.texels).map(|(x, y)| angle_deg(w(*x), w(*y))).sum::<f64>() / a.texels.len() as f64
}

/// A smooth closed-form surface: periodic on the map when `periodic`, else a bump and a
/// sinusoid with no period on it. Heights in [−1.25, 1.25] or so.
fn closed_form(w: u32, h: u32, periodic: bool) -> Vec<f64> {
    let (fw, fh) = (w as f64, h as f64);
    let tau = std::f64::consts::TAU;
    (0..h)
        .flat_map(|r| {
            (0..w).map(move |c| {
                let (x, y) = (c as f64, r as f64);
                if periodic {
                    0.5 * (tau * 2.0 * x / fw).sin() * (tau * 3.0 * y / fh).cos() + 0.25 * (tau * 5.0 * (x / fw + y / fh)).sin()
                } else {
                    (-((x - 0.3 * fw).powi(2) + (y - 0.6 * fh).powi(2)) / (0.2 * fw).powi(2)).exp()
                        + 0.5 * (tau * 3.3 * x / fw + 1.0).sin() * (tau * 2.1 * y / fh).cos()
                }
            })
        })
        .collect()
}

fn field_of(w: u32, h: u32, v: &[f64]) -> HeightField {
    HeightField::new(w, h, v.iter().map(|&x| x as f32).collect(), SampleDepth::F32).unwrap()
}

fn range_of(v: &[f64]) -> f64 {
    v.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - v.iter().cloned().fold(f64::INFINITY, f64::min)
}

#[test]
fn the_device_matches_the_f64_direct_solve() {
    let Some(mut baker) = common::baker() else { return };
    let mut worst = 0.0f64;
    for (w, h) in [(16, 16), (24, 20), (7, 5)] {
        for kernel in Kernel::ALL {
            for wraps in [[Wrap::Clamp; 2], [Wrap::Repeat; 2], [Wrap::Mirror, Wrap::Repeat], [Wrap::Repeat, Wrap::Clamp]] {
                // Slopes that no height explains exactly: a pseudo-random field.
                let mut rng = common::Rng(1 + w as u64 * 31 + h as u64 + kernel as u64 * 7 + wraps[0] as u64 * 3 + wraps[1] as u64);
                let slopes: Vec<[f32; 2]> = (0..w * h).map(|_| [rng.next_f64() as f32 - 0.5, rng.next_f64() as f32 - 0.5]).collect();
                let scale = Scale::strength(2.0);
                let reference = solve_reference(w as usize, h as usize, kernel, wraps, &targets(&slopes, [2.0, 2.0]), None);
                let mut request = HeightRequest::new(w, h, &slopes, kernel, scale, wraps);
                request.tolerance = 1e-6;
                let got = baker.integrate(&request).expect("solve");
                let range = range_of(&reference);
                let err = got
                    .texels
                    .iter()
                    .zip(&reference)
                    .map(|(g, r)| (*g as f64 - got.texels.iter().map(|&v| v as f64).sum::<f64>() / (w * h) as f64 - r).abs())
                    .fold(0.0, f64::max)
                    / range;
                worst = worst.max(err);
                assert!(err < 1e-5, "{w}x{h} {kernel} {wraps:?}: max error {err:.2e} of the range after {} iterations", got.iterations);
            }
        }
    }
    eprintln!("device against the f64 direct solve: worst max error {worst:.2e} of the range");
    common::assert_no_validation_messages(&baker);
}

#[test]
fn closed_form_maps_come_back_within_the_targets() {
    let Some(mut baker) = common::baker() else { return };
    let (w, h) = (256, 256);
    let strength = 20.0;
    for (periodic, wraps, limit) in [(true, [Wrap::Repeat; 2], 1e-4), (false, [Wrap::Clamp; 2], 1e-3), (false, [Wrap::Mirror; 2], 1e-3)] {
        let truth = closed_form(w, h, periodic);
        let range = range_of(&truth);
        let field = field_of(w, h, &truth);
        for kernel in [Kernel::Sobel, Kernel::Central4, Kernel::Central, Kernel::Scharr, Kernel::Forward] {
            let normals = bake(&mut baker, &field, kernel, strength, wraps);
            let slopes = slopes_of(&normals);
            let got = baker.integrate(&HeightRequest::new(w, h, &slopes, kernel, Scale::strength(strength), wraps)).expect("solve");
            let err = rms_error(&got.texels, &truth, range);
            let again = bake(&mut baker, &HeightField::new(w, h, got.texels.clone(), SampleDepth::F32).unwrap(), kernel, strength, wraps);
            let angle = mean_angle(&again, &normals);
            eprintln!(
                "{kernel:9} {:6}: RMS height error {err:.2e} of the range (target {limit:.0e}), re-bake {angle:.5}° (target 0.005°), {} iterations",
                wraps[0].name(),
                got.iterations
            );
            assert!(err <= limit, "{kernel} {wraps:?}: {err}");
            assert!(angle <= 0.005, "{kernel} {wraps:?}: {angle}°");
        }
    }
    common::assert_no_validation_messages(&baker);
}

/// Two discs: two islands.
fn discs(w: u32, h: u32) -> Vec<bool> {
    let (fw, fh) = (w as f64, h as f64);
    (0..h)
        .flat_map(|r| {
            (0..w).map(move |c| {
                let (x, y) = (c as f64 + 0.5, r as f64 + 0.5);
                let d1 = ((x - 0.33 * fw).powi(2) + (y - 0.4 * fh).powi(2)).sqrt();
                let d2 = ((x - 0.75 * fw).powi(2) + (y - 0.7 * fh).powi(2)).sqrt();
                d1 < 0.28 * fw || d2 < 0.2 * fw
            })
        })
        .collect()
}

#[test]
fn a_mask_integrates_each_island_on_its_own() {
    let Some(mut baker) = common::baker() else { return };
    // Against the direct solve, small.
    for (w, h, kernel, wraps) in [(20, 18, Kernel::Sobel, [Wrap::Clamp; 2]), (24, 22, Kernel::Central4, [Wrap::Repeat; 2])] {
        let mask = discs(w, h);
        let mut rng = common::Rng(7 + w as u64);
        let slopes: Vec<[f32; 2]> = (0..w * h).map(|_| [rng.next_f64() as f32 - 0.5, rng.next_f64() as f32 - 0.5]).collect();
        let reference = solve_reference(w as usize, h as usize, kernel, wraps, &targets(&slopes, [1.0, 1.0]), Some(&mask));
        let mut request = HeightRequest::new(w, h, &slopes, kernel, Scale::strength(1.0), wraps);
        request.mask = Some(&mask);
        request.tolerance = 1e-6;
        let got = baker.integrate(&request).expect("solve");
        let islands = bumpbake::math::integrate::islands(w as usize, h as usize, wraps, Some(&mask));
        // Only the texels the slopes determine: a rim texel no term reads has no right answer.
        let read = bumpbake::math::integrate::determined(w as usize, h as usize, kernel, wraps, Some(&mask));
        let islands: Vec<Option<u32>> = islands.iter().zip(&read).map(|(i, r)| i.filter(|_| *r)).collect();
        let worst = island_error(&got.texels, &reference, &islands, false);
        eprintln!("{w}x{h} {kernel} {wraps:?} masked: max error {worst:.2e} of the range against the direct solve");
        assert!(worst < 1e-5, "{worst}");
        assert!(got.texels.iter().zip(&mask).all(|(v, m)| *m || *v == 0.0), "heights outside the mask are 0");
    }
    // The closed-form map in two discs: each island's heights against the truth.
    let (w, h) = (256, 256);
    let truth = closed_form(w, h, false);
    let mask = discs(w, h);
    for kernel in [Kernel::Sobel, Kernel::Central4] {
        let normals = bake(&mut baker, &field_of(w, h, &truth), kernel, 20.0, [Wrap::Clamp; 2]);
        let slopes = slopes_of(&normals);
        let mut request = HeightRequest::new(w, h, &slopes, kernel, Scale::strength(20.0), [Wrap::Clamp; 2]);
        request.mask = Some(&mask);
        let got = baker.integrate(&request).expect("solve");
        let islands = bumpbake::math::integrate::islands(w as usize, h as usize, [Wrap::Clamp; 2], Some(&mask));
        let worst = island_error(&got.texels, &truth, &islands, true);
        eprintln!("{kernel} in two discs: worst island's RMS error {worst:.2e} of its range (target 1e-3), {} iterations", got.iterations);
        assert!(worst <= 1e-3, "{worst}");
        // Each island's minimum is 0.
        for k in 0..2 {
            let lo = got.texels.iter().zip(&islands).filter(|(_, i)| **i == Some(k)).map(|(v, _)| *v).fold(f32::INFINITY, f32::min);
            assert_eq!(lo, 0.0, "island {k}");
        }
    }
    common::assert_no_validation_messages(&baker);
}

/// Per island, the error of `got` against `want` after removing the mean difference, over the
/// island's range of `want`: RMS when `rms`, else the largest.
fn island_error(got: &[f32], want: &[f64], islands: &[Option<u32>], rms: bool) -> f64 {
    let count = islands.iter().flatten().max().map_or(0, |m| *m + 1);
    let mut worst = 0.0f64;
    for k in 0..count {
        let idx: Vec<usize> = (0..got.len()).filter(|&i| islands[i] == Some(k)).collect();
        let n = idx.len() as f64;
        let mean = idx.iter().map(|&i| got[i] as f64 - want[i]).sum::<f64>() / n;
        let vals: Vec<f64> = idx.iter().map(|&i| want[i]).collect();
        let range = range_of(&vals).max(1e-30);
        let errs = idx.iter().map(|&i| (got[i] as f64 - want[i] - mean).abs());
        let e = if rms { (errs.map(|e| e * e).sum::<f64>() / n).sqrt() } else { errs.fold(0.0, f64::max) };
        worst = worst.max(e / range);
    }
    worst
}
