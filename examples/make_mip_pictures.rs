//! Draws the README's mip-chain pictures from a BC5 DDS and a BC4 roughness DDS: every level
//! decoded by `bcdec_rs` (z rebuilt), laid out left to right at its own size on a gray ground,
//! normals as (n + 1)/2 in RGB, roughness as gray.
//!
//! `make bake && cargo run --example make_mip_pictures -- out/height_n.dds out/height_r.dds docs`

use bumpbake::io::texture::level_size;
use bumpbake::report::bc::{decode_bc4, decode_bc5};

/// Each level's bytes, by the sizes the header gives.
fn levels(path: &str, block: u32) -> (u32, u32, Vec<Vec<u8>>) {
    let dds = ddsfile::Dds::read(std::fs::File::open(path).expect("readable DDS")).expect("a DDS");
    let (w, h) = (dds.get_width(), dds.get_height());
    let data = dds.get_data(0).expect("level data");
    let mut at = 0;
    let levels = (0..dds.get_num_mipmap_levels())
        .map(|k| {
            let (lw, lh) = level_size(w, h, k);
            let n = (lw.div_ceil(4) * lh.div_ceil(4) * block) as usize;
            at += n;
            data[at - n..at].to_vec()
        })
        .collect();
    (w, h, levels)
}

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
    let (w, h, n) = levels(normal, 16);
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
    let (w, h, r) = levels(rough, 8);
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
