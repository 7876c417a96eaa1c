//! Writes `examples/height.png`, the bundled example height map (256×256, 16-bit gray):
//! a dome, a crater, raised letters-like bars, and a ripple, so every slope direction shows.
//!
//! `cargo run --example make_example` regenerates it.

use std::f64::consts::PI;

fn height(c: f64, r: f64) -> f64 {
    let (x, y) = (c + 0.5, r + 0.5);
    let mut h = 0.0f64;
    // A smooth dome (upper left).
    let d = ((x - 72.0).powi(2) + (y - 72.0).powi(2)).sqrt();
    h += 0.6 * (-(d / 30.0).powi(2)).exp();
    // A crater: a ring with a pit (upper right).
    let d = ((x - 184.0).powi(2) + (y - 72.0).powi(2)).sqrt();
    h += 0.6 * (-((d - 30.0) / 8.0).powi(2)).exp() - 0.3 * (-(d / 14.0).powi(2)).exp();
    // Raised bars with bevelled edges (lower left): an "H".
    let bar = |x0: f64, x1: f64, y0: f64, y1: f64| {
        let e = 3.0;
        let fx = ((x - x0) / e).clamp(0.0, 1.0).min(((x1 - x) / e).clamp(0.0, 1.0));
        let fy = ((y - y0) / e).clamp(0.0, 1.0).min(((y1 - y) / e).clamp(0.0, 1.0));
        fx.min(fy)
    };
    h += 0.5 * bar(40.0, 56.0, 150.0, 230.0).max(bar(88.0, 104.0, 150.0, 230.0)).max(bar(40.0, 104.0, 182.0, 198.0));
    // A circular ripple (lower right).
    let d = ((x - 184.0).powi(2) + (y - 190.0).powi(2)).sqrt();
    if d < 50.0 {
        h += 0.15 * (2.0 * PI * d / 12.0).cos() * (1.0 - d / 50.0);
    }
    (h + 0.3).clamp(0.0, 1.0)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (w, hgt) = (256u32, 256u32);
    let mut data = Vec::with_capacity((w * hgt * 2) as usize);
    for r in 0..hgt {
        for c in 0..w {
            let v = (height(c as f64, r as f64) * 65535.0).round() as u16;
            data.extend_from_slice(&v.to_be_bytes());
        }
    }
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/height.png");
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(std::fs::File::create(path)?), w, hgt);
    encoder.set_color(png::ColorType::Grayscale);
    encoder.set_depth(png::BitDepth::Sixteen);
    encoder.write_header()?.write_image_data(&data)?;
    println!("wrote {path}");
    Ok(())
}
