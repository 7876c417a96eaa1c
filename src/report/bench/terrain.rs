//! The benchmarks' inputs: a real-looking synthetic height map (fractal value noise plus texel
//! noise, written as a 16-bit PNG band by band), and the smooth closed-form map.

use crate::error::{Error, Result};
use crate::io;
use crate::io::DecodeOptions;
use crate::vocab::SampleDepth;
use crate::{BakeSettings, Baker, Outputs};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes a real-looking `size`² 16-bit terrain (fractal value noise plus texel noise) as a PNG,
/// generated and encoded row band by row band, so even 32768² needs little memory.
pub fn write_terrain_png(path: &Path, size: u32, seed: u64) -> Result<()> {
    let mut file = io::AtomicFile::create(path)?;
    let encode = |out: &mut io::AtomicFile| -> std::result::Result<(), png::EncodingError> {
        let mut enc = png::Encoder::new(out, size, size);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Sixteen);
        enc.set_compression(png::Compression::Fast);
        let mut writer = enc.write_header()?;
        let mut stream = writer.stream_writer()?;
        let band = 64u32;
        for y0 in (0..size).step_by(band as usize) {
            let rows = band.min(size - y0);
            let mut bytes = vec![0u8; rows as usize * size as usize * 2];
            let half = (rows as usize).div_ceil(2) * size as usize * 2;
            let (a, b) = bytes.split_at_mut(half.min(rows as usize * size as usize * 2));
            std::thread::scope(|s| {
                for (part, first) in [(a, y0), (b, y0 + rows.div_ceil(2))] {
                    s.spawn(move || {
                        for (i, px) in part.chunks_exact_mut(2).enumerate() {
                            let (x, y) = ((i % size as usize) as u32, first + (i / size as usize) as u32);
                            let v = (terrain(x, y, size, seed) * 65535.0).round() as u16;
                            px.copy_from_slice(&v.to_be_bytes());
                        }
                    });
                }
            });
            stream.write_all(&bytes)?;
        }
        stream.finish()
    };
    encode(&mut file).map_err(|e| Error::Encode { path: path.to_path_buf(), message: e.to_string() })?;
    file.commit()
}

fn hash(x: i64, y: i64, seed: u64) -> f64 {
    let mut z = (x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F) ^ seed;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

fn value_noise(x: f64, y: f64, seed: u64) -> f64 {
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let (sx, sy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
    let (ix, iy) = (x0 as i64, y0 as i64);
    let a = hash(ix, iy, seed) + sx * (hash(ix + 1, iy, seed) - hash(ix, iy, seed));
    let b = hash(ix, iy + 1, seed) + sx * (hash(ix + 1, iy + 1, seed) - hash(ix, iy + 1, seed));
    a + sy * (b - a)
}

/// Height in [0, 1]: five octaves from features a sixteenth of the map down to 16 texels,
/// plus a little texel noise (what scanned or sculpted height maps carry).
pub(crate) fn terrain(x: u32, y: u32, size: u32, seed: u64) -> f64 {
    let mut f = 16.0 / size as f64;
    let (mut amp, mut sum, mut norm) = (1.0, 0.0, 0.0);
    for o in 0..5 {
        sum += amp * value_noise(x as f64 * f, y as f64 * f, seed + o);
        norm += amp;
        amp *= 0.5;
        f = (f * 2.0).min(1.0 / 16.0);
    }
    (0.9 * sum / norm + 0.1 * hash(x as i64, y as i64, seed ^ 0xABCD)).clamp(0.0, 1.0)
}

/// The smooth map: one period of sin·cos per quarter of the map, steepest slope 30°.
pub(crate) fn smooth_field(size: u32) -> crate::report::fields::AnalyticField {
    crate::report::fields::sinusoid(size, size as f64 / 4.0, 30.0)
}

fn write_gray16(path: &Path, map: &crate::vocab::HeightField) -> Result<()> {
    let mut file = crate::io::AtomicFile::create(path)?;
    let bytes: Vec<u8> = map.texels().iter().flat_map(|&h| ((h * 65535.0).round() as u16).to_be_bytes()).collect();
    let encode = |out: &mut crate::io::AtomicFile| -> std::result::Result<(), png::EncodingError> {
        let mut enc = png::Encoder::new(out, map.width(), map.height());
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Sixteen);
        enc.set_compression(png::Compression::Fast);
        let mut writer = enc.write_header()?;
        writer.write_image_data(&bytes)?;
        writer.finish()
    };
    encode(&mut file).map_err(|e| Error::Encode { path: path.to_path_buf(), message: e.to_string() })?;
    file.commit()
}

/// The smooth map as a 16-bit PNG in `dir/inputs` (written each time: it is quick), and the
/// strength that gives its slopes.
pub(crate) fn smooth_input(dir: &Path, size: u32) -> Result<(PathBuf, f64)> {
    let (heights, range) = smooth_field(size).quantized(SampleDepth::U16);
    let input = dir.join("inputs").join(format!("smooth_{size}.png"));
    std::fs::create_dir_all(input.parent().unwrap_or(dir)).map_err(|e| Error::io(dir, e))?;
    write_gray16(&input, &heights)?;
    Ok((input, range))
}

/// The bench terrain of side `size` as a 16-bit PNG under `dir/inputs`, made once and kept.
pub(crate) fn input_for(dir: &Path, size: u32, progress: &mut dyn FnMut(&str)) -> Result<PathBuf> {
    let path = dir.join("inputs").join(format!("terrain_{size}.png"));
    if !path.exists() {
        std::fs::create_dir_all(path.parent().expect("has a parent")).map_err(|e| Error::io(dir, e))?;
        progress(&format!("generating {} ...", path.display()));
        write_terrain_png(&path, size, 1)?;
    }
    Ok(path)
}

/// The normal map of `input` at `strength`, baked in memory (for the encoders timed alone).
pub(crate) fn baked_normals(baker: &mut Baker, input: &Path, strength: f64) -> Result<crate::vocab::NormalMap> {
    let field = io::load_height(input, &DecodeOptions::default())?;
    let settings = BakeSettings { scale: crate::vocab::Scale::strength(strength), ..Default::default() };
    Ok(baker.bake(&field, &settings, Outputs::NORMALS)?.normals.expect("asked for"))
}
