//! Draws the README's mip-chain pictures from a BC5 DDS and a BC4 roughness DDS: every level
//! decoded by `bcdec_rs` (z rebuilt), laid out left to right at its own size on a gray ground,
//! normals as (n + 1)/2 in RGB, roughness as gray.
//!
//! `make bake && cargo run --example make_mip_pictures -- out/height_n.dds out/height_r.dds docs`

use bumpbake::io::texture::level_size;
use bumpbake::report::bc::{decode_bc4, decode_bc5, read_dds};

/// The levels side by side, 4 pixels apart, on gray: `pixel(k, i)` colours texel i of level k.
fn strip(w: u32, h: u32, count: usize, pixel: impl Fn(usize, usize) -> [u8; 3], out: &str) {
    let widths: Vec<u32> = (0..count as u32).map(|k| level_size(w, h, k).0).collect();
    let total = widths.iter().sum::<u32>() + 4 * (count as u32 - 1);
    let mut img = image::RgbImage::from_pixel(total, h, image::Rgb([96, 96, 96]));
    let mut x0 = 0;
    for (k, lw) in widths.iter().enumerate() {
        let (_, lh) = level_size(w, h, k as u32);
        for y in 0..lh {
            for x in 0..*lw {
                img.put_pixel(x0 + x, y, image::Rgb(pixel(k, (y * lw + x) as usize)));
            }
        }
        x0 += lw + 4;
    }
    img.save(out).expect("writable PNG");
    eprintln!("wrote {out}");
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [normal, rough, dir] = &args[..] else {
        eprintln!("usage: make_mip_pictures NORMAL.dds ROUGHNESS.dds OUT_DIR");
        std::process::exit(2);
    };
    let dds = read_dds(std::path::Path::new(normal)).expect("a BC5 DDS");
    let (w, h, n) = (dds.width, dds.height, dds.levels);
    let decoded: Vec<Vec<[f64; 3]>> = n
        .iter()
        .enumerate()
        .map(|(k, b)| {
            let (lw, lh) = level_size(w, h, k as u32);
            decode_bc5(b, lw, lh, false)
        })
        .collect();
    let code = |v: f64| ((v * 0.5 + 0.5).clamp(0.0, 1.0) * 255.0).round() as u8;
    strip(w, h, decoded.len(), |k, i| decoded[k][i].map(code), &format!("{dir}/mips_normal.png"));
    let dds = read_dds(std::path::Path::new(rough)).expect("a BC4 DDS");
    let (w, h, r) = (dds.width, dds.height, dds.levels);
    let decoded: Vec<Vec<f64>> = r
        .iter()
        .enumerate()
        .map(|(k, b)| {
            let (lw, lh) = level_size(w, h, k as u32);
            decode_bc4(b, lw, lh)
        })
        .collect();
    strip(w, h, decoded.len(), |k, i| [(decoded[k][i] * 255.0).round() as u8; 3], &format!("{dir}/mips_roughness.png"));
}
