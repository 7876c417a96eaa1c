//! Writes a benchmark scene: N random smooth 16-bit height maps of S² texels and a scene file.
//!
//! `cargo run --release --example make_scene -- DIR N S`

use std::io::Write;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::PathBuf::from(args.get(1).ok_or("usage: make_scene DIR N S")?);
    let n: usize = args.get(2).ok_or("usage: make_scene DIR N S")?.parse()?;
    let size: u32 = args.get(3).ok_or("usage: make_scene DIR N S")?.parse()?;
    std::fs::create_dir_all(dir.join("maps"))?;
    let mut seed = 0x1234_5678_9abc_def0u64;
    let mut rand = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for i in 0..n {
        // A few random sinusoids: smooth, but not trivially compressible.
        let waves: Vec<(f64, f64, f64, f64)> =
            (0..6).map(|_| (rand() * 12.0 + 1.0, rand() * 12.0 + 1.0, rand() * std::f64::consts::TAU, rand() * 0.15)).collect();
        let mut data = Vec::with_capacity((size * size * 2) as usize);
        for r in 0..size {
            for c in 0..size {
                let (x, y) = (c as f64 / size as f64, r as f64 / size as f64);
                let h: f64 =
                    0.5 + waves.iter().map(|(fx, fy, p, a)| a * (std::f64::consts::TAU * (fx * x + fy * y) + p).sin()).sum::<f64>();
                data.extend_from_slice(&((h.clamp(0.0, 1.0) * 65535.0).round() as u16).to_be_bytes());
            }
        }
        let file = std::fs::File::create(dir.join(format!("maps/m{i:04}.png")))?;
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), size, size);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Sixteen);
        enc.write_header()?.write_image_data(&data)?;
    }
    let mut scene = std::fs::File::create(dir.join("scene.toml"))?;
    writeln!(scene, "[defaults]\noutput_dir = \"out\"\noutputs = [\"normal_exr\"]\nstrength = 8.0\n\n[[job]]\ninput = \"maps/*.png\"")?;
    println!("wrote {n} maps of {size}x{size} and {}", dir.join("scene.toml").display());
    Ok(())
}
