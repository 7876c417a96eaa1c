//! A height job's input: the normal map decoded once and checked a row at a time, and its mask.

use crate::error::{Error, Result};
use crate::io::{self, NormalImage};
use crate::vocab::{Green, NormalMap, SampleDepth, MIN_NZ};
use std::path::Path;
use std::time::{Duration, Instant};

/// A height job's input, read and checked: the normal map as decoded (served a row at a time,
/// green flipped to up and non-finite texels replaced where the job allows it), the mask, and
/// what reading them found.
#[derive(Debug, Clone)]
pub struct HeightInput {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// The normal map as stored.
    image: NormalImage,
    /// −1 to flip a green-down map's Y up.
    flip: f32,
    /// Inside the mask, per texel.
    pub mask: Option<Vec<bool>>,
    /// The normal map's sample depth.
    pub depth: SampleDepth,
    /// Texels whose n_z is below the layers' floor.
    pub clamped: usize,
    /// Non-finite texels replaced by the flat normal.
    pub replaced: usize,
    /// Reading the normal map and the mask.
    pub decode: Duration,
}

impl HeightInput {
    /// Row `r`'s normals, green up, a non-finite texel the flat normal (the check refused it
    /// unless the job replaces it).
    pub fn normal_row(&self, r: u32, out: &mut [[f32; 3]]) {
        self.image.row(r, out);
        for n in out.iter_mut() {
            n[1] *= self.flip;
            if !n.iter().all(|v| v.is_finite()) {
                *n = [0.0, 0.0, 1.0];
            }
        }
    }

    /// The whole map's normals (for the passes that take a map in memory).
    pub fn normals(&self) -> NormalMap {
        let (w, h) = (self.width as usize, self.height as usize);
        let mut texels = vec![[0.0f32; 3]; w * h];
        for (r, row) in texels.chunks_exact_mut(w.max(1)).enumerate() {
            self.normal_row(r as u32, row);
        }
        NormalMap { width: self.width, height: self.height, texels }
    }
}

/// What reading a height job's input follows: the job's file, green, non-finite rule and mask.
#[derive(Debug, Clone, Copy)]
pub struct InputRules<'a> {
    /// The normal map.
    pub input: &'a Path,
    /// Its green convention.
    pub green: Green,
    /// Replace non-finite texels with the flat normal (else refuse the map).
    pub replace_nonfinite: bool,
    /// The mask.
    pub mask: Option<&'a Path>,
}

/// Reads and checks the normal map and mask `rules` name, with no device: a map that is no
/// normal map fails here.
pub fn read(rules: &InputRules<'_>) -> Result<HeightInput> {
    let t = Instant::now();
    let image = NormalImage::load(rules.input)?;
    let input = checked(rules, image)?;
    Ok(HeightInput { decode: t.elapsed(), ..input })
}

/// Checks a normal map already in memory (`depth` as it was stored) as [`read`] checks a file's,
/// and reads the mask.
pub fn from_map(rules: &InputRules<'_>, map: NormalMap, depth: SampleDepth) -> Result<HeightInput> {
    checked(rules, NormalImage::from_map(map, depth))
}

/// Checks `image` a row at a time (finite, some texel facing out, how many n_z raised) and reads
/// the mask.
fn checked(rules: &InputRules<'_>, image: NormalImage) -> Result<HeightInput> {
    let t = Instant::now();
    let (w, h) = (image.width, image.height);
    let bad = |message: String| Error::Decode { path: rules.input.to_path_buf(), message };
    let flip = if rules.green == Green::Down { -1.0 } else { 1.0 };
    let (mut replaced, mut clamped, mut outward) = (0, 0, false);
    let mut row = vec![[0.0f32; 3]; w as usize];
    for r in 0..h {
        image.row(r, &mut row);
        for (c, &[x, y, z]) in row.iter().enumerate() {
            let mut n = [x, flip * y, z];
            if !n.iter().all(|v| v.is_finite()) {
                if !rules.replace_nonfinite {
                    return Err(bad(format!(
                        "the normal at row {r}, column {c} is not finite ({x}, {y}, {z}); --replace-nonfinite replaces such texels with the flat normal"
                    )));
                }
                n = [0.0, 0.0, 1.0];
                replaced += 1;
            }
            outward |= n[2] > 0.0;
            clamped += usize::from(n[2] < MIN_NZ);
        }
    }
    if !outward {
        return Err(bad("no texel has n_z > 0: it is not a tangent-space normal map".into()));
    }
    let mask = match rules.mask {
        None => None,
        Some(path) => Some(io::load_mask(path, w, h, "the normal map's")?.iter().map(|&v| v > 0.5).collect::<Vec<bool>>()),
    };
    let depth = image.depth;
    Ok(HeightInput { width: w, height: h, image, flip, mask, depth, clamped, replaced, decode: t.elapsed() })
}

