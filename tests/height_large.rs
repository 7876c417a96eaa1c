//! The size row: `bumpbake height` at 8192² on lavapipe, whose storage buffers hold at
//! most 128 MiB (the complex field is 512 MiB: four parts), within 2 GiB of peak resident memory,
//! the validation layer on. The map is a 16-bit normal map (the larger decode: 6 bytes a texel) of
//! a smooth closed-form height that does not tile, baked by `bumpbake bake` (sobel, clamp), integrated back and compared.

mod common;

/// The closed-form height of texel (c, r) of an n × n map, in [0, 1].
fn height(c: u32, r: u32, n: u32) -> f64 {
    let (x, y) = (c as f64 / n as f64, r as f64 / n as f64);
    let tau = std::f64::consts::TAU;
    0.5 + 0.2 * (tau * 3.0 * x).sin() * (tau * 2.0 * y).cos() + 0.1 * (tau * 11.0 * (x + 0.3 * y)).sin()
}

#[test]
fn an_8192_map_is_integrated_within_2_gib() {
    let Some(_) = common::cli() else { return };
    let n = 8192u32;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let codes: Vec<u16> = (0..n * n).map(|i| (height(i % n, i / n, n) * 65535.0).round() as u16).collect();
    let field = image::ImageBuffer::<image::Luma<u16>, _>::from_raw(n, n, codes).unwrap();
    let file = std::fs::File::create(d.join("h.png")).unwrap();
    let encoder = image::codecs::png::PngEncoder::new_with_quality(
        file,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Sub,
    );
    field.write_with_encoder(encoder).unwrap();
    drop(field);
    let cmd = |args: &[&str]| {
        let mut c = common::cli().unwrap();
        let out = c.current_dir(d).args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(out.status.success(), "{args:?}: {stderr}");
        stderr
    };
    cmd(&["bake", "h.png", "-o", "n.png", "--bits", "16", "--strength", "40"]);
    let stderr = cmd(&["height", "n.png", "-o", "back.png", "--strength", "40", "--json", "back.json", "--timings"]);
    eprintln!("{stderr}");
    let peak = stderr
        .lines()
        .find_map(|l| l.strip_prefix("memory:")?.split_whitespace().next()?.parse::<f64>().ok())
        .expect("--timings reports the peak resident memory");
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.join("back.json")).unwrap()).unwrap();
    let mean = json["residual_deg"]["mean"].as_f64().unwrap();
    let range = json["range"].as_f64().unwrap();
    // The PNG holds (h − min)/range: compared with the truth on a grid of samples.
    let back = image::open(d.join("back.png")).unwrap().into_luma16();
    let samples: Vec<(f64, f64)> = (0..n)
        .step_by(61)
        .flat_map(|r| (0..n).step_by(67).map(move |c| (c, r)))
        .map(|(c, r)| (back.get_pixel(c, r).0[0] as f64 / 65535.0 * range, height(c, r, n)))
        .collect();
    let offset = samples.iter().map(|(g, t)| g - t).sum::<f64>() / samples.len() as f64;
    let rms = (samples.iter().map(|(g, t)| (g - t - offset).powi(2)).sum::<f64>() / samples.len() as f64).sqrt() / 0.6;
    eprintln!(
        "8192², {}: peak {peak:.0} MiB; re-bake mean {mean:.4}° against the 16-bit input; height RMS error {rms:.1e} of the range",
        json["solver"]
    );
    assert_eq!(json["solver"], "cosine");
    assert!(peak <= 2048.0, "peak resident memory {peak} MiB");
    assert!(mean < 0.005, "re-bake mean {mean}°");
    assert!(rms < 1e-3, "height RMS error {rms} of the range");
}
