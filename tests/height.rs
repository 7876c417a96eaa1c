//! Height from normals (`math::integrate`, `bake/integrate/`): the device's solve against the
//! f64 direct solve, the round trip through the bake, and the targets of the issue, each printed.

mod common;

use bumpbake::bake::HeightRequest;
use bumpbake::math::integrate::solve::{solve_reference, targets};
use bumpbake::math::layers::normal_slopes;
use bumpbake::math::normal::angle_deg;
use bumpbake::report::fields::integration_surface as closed_form;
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
    // Repeating or clamped (3 × 3 kernels) maps whose sides have no prime factor above 7 are the
    // transform solves' (16², 32×8 and 2×4 by radices 8, 4 and 2; 24×20, 7×5 and 45×3 by 3, 5
    // and 7 too), the rest multigrid's (22×13 and 11×17 always).
    for (w, h) in [(16, 16), (32, 8), (2, 4), (24, 20), (7, 5), (45, 3), (22, 13), (11, 17)] {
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
                assert!(err < 1e-5, "{w}x{h} {kernel} {wraps:?}: max error {err:.2e} of the range, {} solver", got.solver);
                let smooth = |n: u32| (2..=n).all(|p| n % p != 0 || p <= 7 || (2..p).any(|d| p % d == 0));
                let powers = smooth(w) && smooth(h);
                let solver = match wraps {
                    [Wrap::Repeat, Wrap::Repeat] if powers => "fourier",
                    [Wrap::Clamp, Wrap::Clamp] if powers && kernel.halo() == 1 => "cosine",
                    _ => "multigrid",
                };
                assert_eq!(got.solver, solver, "{w}x{h} {kernel} {wraps:?}");
            }
        }
    }
    eprintln!("device against the f64 direct solve: worst max error {worst:.2e} of the range");
    common::assert_no_validation_messages(&baker);
}

/// A transform solve's fields split into storage buffers of at most maxStorageBufferRange bytes
/// (up to four parts, `glsl/parts.glsl`), as 8192² needs on lavapipe. Here a cap of 4 KiB a
/// buffer splits small maps (512 texels a part, rows running on from one part into the next):
/// the heights are the unsplit solve's to the last bit, and the slopes handed a row at a time
/// give the same heights as the slopes in memory.
#[test]
fn fields_split_into_parts_solve_as_whole_ones() {
    let Some(mut whole) = common::baker() else { return };
    let options = bumpbake::BakerOptions { validation: true, max_storage_buffer: Some(4 << 10), ..Default::default() };
    let mut parted = Baker::new(&options).expect("a baker with small storage buffers");
    for (w, h, wraps) in [(40, 32, [Wrap::Clamp; 2]), (48, 40, [Wrap::Repeat; 2]), (45, 36, [Wrap::Clamp; 2]), (4, 400, [Wrap::Repeat; 2])]
    {
        let kernel = Kernel::Sobel;
        let mut rng = common::Rng(11 + w as u64 + h as u64);
        let slopes: Vec<[f32; 2]> = (0..w * h).map(|_| [rng.next_f64() as f32 - 0.5, rng.next_f64() as f32 - 0.5]).collect();
        let request = HeightRequest::new(w, h, &slopes, kernel, Scale::strength(2.0), wraps);
        let plan = parted.plan_height(&request).expect("plan");
        assert!(plan.parts.count > 1, "{w}x{h}: {:?}", plan.parts);
        let reference = whole.integrate(&request).expect("solve");
        let got = parted.integrate(&request).expect("solve");
        let row = |r: u32, out: &mut [[f32; 2]]| -> bumpbake::Result<()> {
            out.copy_from_slice(&slopes[(r * w) as usize..((r + 1) * w) as usize]);
            Ok(())
        };
        let by_rows = parted.integrate(&HeightRequest { slopes: &[], rows: Some(&row), ..request.clone() }).expect("solve");
        let exact = solve_reference(w as usize, h as usize, kernel, wraps, &targets(&slopes, [2.0, 2.0]), None);
        let err = rms_error(&got.texels, &exact, range_of(&exact));
        eprintln!("{w}x{h} {wraps:?}: {} in {} parts, RMS error {err:.1e} of the range", got.solver, plan.parts.count);
        assert!(got.texels == reference.texels && by_rows.texels == got.texels, "{w}x{h} {wraps:?}");
        assert!(err < 1e-6, "{w}x{h} {wraps:?}: {err}");
    }
    // 128² is 32 such parts: refused in one line.
    let text = parted
        .plan_height(&HeightRequest::new(128, 128, &[], Kernel::Sobel, Scale::strength(1.0), [Wrap::Clamp; 2]))
        .unwrap_err()
        .to_string();
    assert!(text.contains("128x128") && text.contains("maxStorageBufferRange"), "{text}");
    common::assert_no_validation_messages(&parted);
}

/// Without a mask the finest multigrid level takes its unit weights from the position
/// (integrate_mg.comp's UNIT); a mask of all ones reads the same weights from buffers. The two
/// preconditioners are one operator, so the solves match to the last bit. (Not on a clamped
/// axis: there the Nyquist terms of a map without a mask read past the edge and weigh less,
/// math::integrate's module doc, so an all-ones mask is another objective. A mirrored border
/// has no multigrid edge either, as a clamped one.)
#[test]
fn the_unit_weight_preconditioner_is_the_masked_one_with_nothing_masked() {
    let Some(mut baker) = common::baker() else { return };
    let (w, h) = (40, 33);
    let ones = vec![true; (w * h) as usize];
    for wraps in [[Wrap::Mirror; 2], [Wrap::Repeat; 2], [Wrap::Mirror, Wrap::Repeat], [Wrap::Repeat, Wrap::Mirror]] {
        let mut rng = common::Rng(5 + wraps[0] as u64 * 3 + wraps[1] as u64);
        let slopes: Vec<[f32; 2]> = (0..w * h).map(|_| [rng.next_f64() as f32 - 0.5, rng.next_f64() as f32 - 0.5]).collect();
        let mut request = HeightRequest::new(w, h, &slopes, Kernel::Sobel, Scale::strength(2.0), wraps);
        let plain = baker.integrate(&request).expect("solve");
        request.mask = Some(&ones);
        let masked = baker.integrate(&request).expect("solve");
        assert_eq!((plain.iterations, plain.relative_residual), (masked.iterations, masked.relative_residual), "{wraps:?}");
        assert!(plain.texels == masked.texels, "{wraps:?}");
    }
    common::assert_no_validation_messages(&baker);
}

/// A closed-form map of `w` × `h` baked with `kernel` (strength 20) and `wraps`, integrated back:
/// the heights, their RMS error over the true range, and the re-bake's mean angle to the input.
fn round_trip(baker: &mut Baker, w: u32, h: u32, periodic: bool, kernel: Kernel, wraps: [Wrap; 2]) -> (bumpbake::bake::Heights, f64, f64) {
    let strength = 20.0;
    let truth = closed_form(w, h, periodic);
    let normals = bake(baker, &field_of(w, h, &truth), kernel, strength, wraps);
    let slopes = slopes_of(&normals);
    let got = baker.integrate(&HeightRequest::new(w, h, &slopes, kernel, Scale::strength(strength), wraps)).expect("solve");
    let err = rms_error(&got.texels, &truth, range_of(&truth));
    let again = bake(baker, &HeightField::new(w, h, got.texels.clone(), SampleDepth::F32).unwrap(), kernel, strength, wraps);
    let angle = mean_angle(&again, &normals);
    (got, err, angle)
}

#[test]
fn closed_form_maps_come_back_within_the_targets() {
    let Some(mut baker) = common::baker() else { return };
    // 194 = 2 · 97 and 158 = 2 · 79: by conjugate gradients, whatever the edge rules.
    let (w, h) = (194, 158);
    for (periodic, wraps, limit) in [(true, [Wrap::Repeat; 2], 1e-4), (false, [Wrap::Clamp; 2], 1e-3), (false, [Wrap::Mirror; 2], 1e-3)] {
        for kernel in Kernel::ALL {
            let (got, err, angle) = round_trip(&mut baker, w, h, periodic, kernel, wraps);
            assert_eq!(got.solver, "multigrid");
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

/// A map whose sides have no prime factor above 7 takes a direct transform solve
/// (bake/integrate/fourier.rs):
/// the Fourier transform's where it repeats, the cosine transform's where it is clamped (3 × 3
/// kernels). Each minimises the same objective as the conjugate gradients, with no iteration:
/// the same targets hold.
#[test]
fn maps_with_smooth_sides_are_solved_by_the_transforms_within_the_targets() {
    let Some(mut baker) = common::baker() else { return };
    // 240 = 2⁴ · 3 · 5 and 126 = 2 · 3² · 7: every radix.
    let (w, h) = (240, 126);
    for (periodic, wrap, limit) in [(true, Wrap::Repeat, 1e-4), (false, Wrap::Clamp, 1e-3)] {
        for kernel in Kernel::ALL {
            let (got, err, angle) = round_trip(&mut baker, w, h, periodic, kernel, [wrap; 2]);
            let solver = match wrap {
                Wrap::Repeat => "fourier",
                _ if kernel.halo() == 1 => "cosine",
                _ => "multigrid",
            };
            assert_eq!(got.solver, solver, "{kernel} {wrap}");
            if solver != "multigrid" {
                assert_eq!((got.iterations, got.relative_residual), (0, None), "{kernel} {wrap}");
            }
            eprintln!(
                "{kernel:9} {wrap:6} {w}x{h}, {solver}: RMS height error {err:.2e} of the range (target {limit:.0e}), re-bake {angle:.5}° (target 0.005°)"
            );
            assert!(err <= limit, "{kernel} {wrap}: {err}");
            assert!(angle <= 0.005, "{kernel} {wrap}: {angle}°");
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
        let read = bumpbake::math::integrate::solve::determined(w as usize, h as usize, kernel, wraps, Some(&mask));
        let islands: Vec<Option<u32>> = islands.iter().zip(&read).map(|(i, r)| i.filter(|_| *r)).collect();
        let worst = island_error(&got.texels, &reference, &islands, false);
        eprintln!(
            "{w}x{h} {kernel} {wraps:?} masked: max error {worst:.2e} of the range against the direct solve, {} iterations",
            got.iterations
        );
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

#[test]
fn eight_bit_normals_come_back_near_the_exact_ones() {
    let Some(mut baker) = common::baker() else { return };
    let (w, h) = (256, 256);
    let truth = closed_form(w, h, false);
    for kernel in [Kernel::Sobel, Kernel::Central4] {
        let exact = bake(&mut baker, &field_of(w, h, &truth), kernel, 20.0, [Wrap::Clamp; 2]);
        // Through 8-bit codes, as a PNG holds them.
        let coded = NormalMap {
            texels: exact.texels.iter().map(|n| n.map(|v| ((v * 0.5 + 0.5) * 255.0).round() / 255.0 * 2.0 - 1.0)).collect(),
            ..exact.clone()
        };
        let floor = mean_angle(&coded, &exact);
        let got =
            baker.integrate(&HeightRequest::new(w, h, &slopes_of(&coded), kernel, Scale::strength(20.0), [Wrap::Clamp; 2])).expect("solve");
        let again = bake(&mut baker, &HeightField::new(w, h, got.texels, SampleDepth::F32).unwrap(), kernel, 20.0, [Wrap::Clamp; 2]);
        let angle = mean_angle(&again, &exact);
        eprintln!(
            "{kernel}: 8-bit normals re-baked {angle:.3}° from the exact ones (target 0.25°; the 8-bit codes themselves: {floor:.3}°)"
        );
        assert!(angle <= 0.25, "{angle}");
    }
    common::assert_no_validation_messages(&baker);
}

#[test]
fn a_repeating_map_gives_heights_that_tile() {
    let Some(mut baker) = common::baker() else { return };
    // 130×94 (130 = 2 · 5 · 13) by multigrid, 128×96 by the transform solve.
    for (w, h) in [(130u32, 94u32), (128, 96)] {
        seams_of(&mut baker, w, h);
    }
    common::assert_no_validation_messages(&baker);
}

fn seams_of(baker: &mut Baker, w: u32, h: u32) {
    let truth = closed_form(w, h, true);
    let normals = bake(baker, &field_of(w, h, &truth), Kernel::Sobel, 20.0, [Wrap::Repeat; 2]);
    let got =
        baker.integrate(&HeightRequest::new(w, h, &slopes_of(&normals), Kernel::Sobel, Scale::strength(20.0), [Wrap::Repeat; 2])).unwrap();
    let at = |c: u32, r: u32| got.texels[(r * w + c) as usize];
    let mut interior = 0.0f32;
    let mut seam = 0.0f32;
    for r in 0..h {
        for c in 0..w - 1 {
            interior = interior.max((at(c + 1, r) - at(c, r)).abs());
        }
        seam = seam.max((at(0, r) - at(w - 1, r)).abs());
    }
    for c in 0..w {
        for r in 0..h - 1 {
            interior = interior.max((at(c, r + 1) - at(c, r)).abs());
        }
        seam = seam.max((at(c, 0) - at(c, h - 1)).abs());
    }
    eprintln!("repeat {w}x{h} ({}): largest step across the seams {seam:.4}, between interior neighbours {interior:.4}", got.solver);
    assert!(seam <= interior, "{w}x{h}: the seam steps {seam}, interior neighbours at most {interior}");
}

#[test]
fn a_map_beyond_the_device_is_refused_before_any_work() {
    let Some(baker) = common::baker() else { return };
    let limits = baker.device().limits;
    let plan = |side: u32, wrap| baker.plan_height(&HeightRequest::new(side, side, &[], Kernel::Sobel, Scale::strength(1.0), [wrap; 2]));
    // Conjugate gradients (mirror) hold every whole-map field in one storage buffer: 6000² takes
    // 144 MB a field, beyond lavapipe's 128 MiB.
    let side = 6000u32;
    match plan(side, Wrap::Mirror) {
        Err(e @ bumpbake::Error::TooLarge { .. }) if side as u64 * side as u64 * 4 > limits.max_storage_buffer_range => {
            let text = e.to_string();
            assert!(text.contains("6000x6000") && text.contains("maxStorageBufferRange"), "{text}");
        }
        Ok(_) if side as u64 * side as u64 * 4 <= limits.max_storage_buffer_range => {
            eprintln!("this device holds a {side}² multigrid solve")
        }
        other => panic!("{other:?}"),
    }
    // The transform solves split their fields into up to four storage buffers: 8192² (512 MiB
    // complex) fits lavapipe in four parts, 16384² is refused in one line.
    for side in [8192u32, 16384] {
        let texels = side as u64 * side as u64;
        let part = 1u64 << (limits.max_storage_buffer_range / 8).ilog2();
        match plan(side, Wrap::Clamp) {
            Ok(p) => {
                eprintln!("{side}²: {} in {} part(s), {} MB of buffers", p.method.name(), p.parts.count, p.bytes() >> 20);
                assert_eq!(p.parts.count as u64, texels.div_ceil(part), "{side}²");
                assert!(p.buffers.iter().all(|b| b.bytes <= limits.max_storage_buffer_range), "{side}²: {:?}", p.buffers);
                assert!(p.bytes() <= limits.memory_budget);
            }
            Err(e @ bumpbake::Error::TooLarge { .. }) => {
                let text = e.to_string();
                eprintln!("{side}²: {text}");
                assert!(text.contains(&format!("{side}x{side}")) && !text.contains('\n'), "{text}");
                assert!(texels.div_ceil(part) > 4 || text.contains("bytes of buffers"), "{text}");
            }
            other => panic!("{side}²: {other:?}"),
        }
    }
    if limits.max_storage_buffer_range == 128 << 20 {
        assert!(plan(8192, Wrap::Clamp).is_ok() && plan(8192, Wrap::Repeat).is_ok() && plan(16384, Wrap::Clamp).is_err());
    }
}

// ---- The command line.

fn run(cmd: &mut std::process::Command) -> (i32, String, String) {
    let out = cmd.output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn the_png_range_rule_bakes_back_to_the_exr() {
    let Some(mut cli) = common::cli() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let example = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/height.png");
    let bin = env!("CARGO_BIN_EXE_bumpbake");
    let cmd = |args: &[&str]| {
        let mut c = std::process::Command::new(bin);
        c.env("BUMPBAKE_VALIDATION", "1").current_dir(d).args(args);
        c
    };
    assert_eq!(run(cli.current_dir(d).args(["bake", example, "--strength", "6", "-o", "n.png", "--bits", "8"])).0, 0);
    let (code, out, err) =
        run(&mut cmd(&["height", "n.png", "--strength", "6", "-o", "h.png", "-o", "h.exr", "--json", "h.json", "--residual", "r.exr"]));
    assert_eq!(code, 0, "{err}");
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(d.join("h.json")).unwrap()).unwrap();
    let s = report["png_strength"].as_f64().unwrap();
    assert!(out.contains(&format!("--strength {}", bumpbake::vocab::number::shortest(s as f32 as f64))), "{out}");
    let range = report["range"].as_f64().unwrap();
    assert!((s - 6.0 * range).abs() < 1e-6 * s);
    assert_eq!(run(&mut cmd(&["bake", "h.exr", "--strength", "6", "-o", "from_exr.exr", "--depth", "f32"])).0, 0);
    assert_eq!(run(&mut cmd(&["bake", "h.png", "--strength", &s.to_string(), "-o", "from_png.exr", "--depth", "f32"])).0, 0);
    let read = |name: &str| bumpbake::io::load_normal_map(&d.join(name)).unwrap().0;
    let (a, b) = (read("from_exr.exr"), read("from_png.exr"));
    let angle = mean_angle(&a, &b);
    eprintln!("the 16-bit PNG baked with --strength {s} is {angle:.4}° from the EXR's bake");
    assert!(angle < 0.05, "{angle}");
    // The residual's mean is the JSON's, and the input re-bakes to within it.
    let r = bumpbake::io::load_height(&d.join("r.exr"), &Default::default()).unwrap();
    let mean = r.texels().iter().map(|&v| v as f64).sum::<f64>() / r.texels().len() as f64;
    assert!((mean - report["residual_deg"]["mean"].as_f64().unwrap()).abs() < 1e-4);
    // examples/height.png is 256², clamped: the cosine transform's direct solve.
    assert_eq!(report["solver"], "cosine", "{report}");
    assert_eq!((report["iterations"].as_u64(), report["relative_residual"].is_null()), (Some(0), true), "{report}");
}

#[test]
fn bad_inputs_get_one_line_and_nothing_written() {
    let Some(_) = common::cli() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let bin = env!("CARGO_BIN_EXE_bumpbake");
    let cmd = |args: &[&str]| {
        let mut c = std::process::Command::new(bin);
        c.env("BUMPBAKE_VALIDATION", "1").current_dir(d).args(args);
        run(&mut c)
    };
    let gray = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/height.png");
    // A normal map: flat, 16 × 16, 8-bit.
    let flat: Vec<u8> = (0..16 * 16).flat_map(|_| [128u8, 128, 255]).collect();
    common::write_png(&d.join("flat.png"), 16, 16, png::ColorType::Rgb, png::BitDepth::Eight, &flat);
    // Every normal points into the surface.
    let inward: Vec<u8> = (0..16 * 16).flat_map(|_| [128u8, 128, 0]).collect();
    common::write_png(&d.join("inward.png"), 16, 16, png::ColorType::Rgb, png::BitDepth::Eight, &inward);
    // A float map with a NaN.
    let mut texels = vec![[0.0f32, 0.0, 1.0]; 64];
    texels[9] = [f32::NAN, 0.0, 1.0];
    let map = bumpbake::NormalMap { width: 8, height: 8, texels };
    let mut file = bumpbake::io::AtomicFile::create(&d.join("nan.exr")).unwrap();
    bumpbake::io::write_normals(&mut file, &map, bumpbake::io::OutputFormat::Exr, &Default::default()).unwrap();
    file.commit().unwrap();
    common::write_png(&d.join("mask.png"), 8, 8, png::ColorType::Grayscale, png::BitDepth::Eight, &[255; 64]);

    let cases: [(&[&str], i32, &str); 9] = [
        (&["height", gray, "-o", "out.exr"], 1, "is not a normal map"),
        (&["height", "inward.png", "-o", "out.exr"], 1, "no texel has n_z > 0"),
        (&["height", "nan.exr", "-o", "out.exr"], 1, "is not finite"),
        (&["height", "flat.png", "-o", "out.exr", "--mask", "mask.png"], 2, "a mask has the normal map's size"),
        (&["height", "flat.png", "-o", "out.exr", "--surface", "sphere"], 2, "tangent frame"),
        (&["height", "flat.png", "-o", "out.exr", "--mesh", "cube.obj"], 2, "tangent frame"),
        (&["height", "flat.png", "-o", "out.exr", "--space", "object"], 2, "tangent frame"),
        (&["height", "flat.png", "-o", "out.tif"], 2, "written as .exr or .png"),
        (&["height", "flat.png", "-o", "out.exr", "--strength", "0"], 2, "no inverse"),
    ];
    for (args, want, words) in cases {
        let (code, _, err) = cmd(args);
        assert_eq!(code, want, "{args:?}: {err}");
        let line = err.lines().next().unwrap_or("");
        assert!(line.starts_with("bumpbake: error: ") && line.contains(words), "{args:?}: {err}");
        assert!(!d.join("out.exr").exists() && !d.join("out.tif").exists(), "{args:?} wrote a file");
    }
    let (code, _, err) = cmd(&["height", "nan.exr", "-o", "out.exr", "--replace-nonfinite"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("replaced 1 non-finite texel"), "{err}");
    // A flat map integrates to a flat height.
    let h = bumpbake::io::load_height(&d.join("out.exr"), &Default::default()).unwrap();
    assert!(h.texels().iter().all(|&v| v.abs() < 1e-6), "{:?}", &h.texels()[..8]);
}
