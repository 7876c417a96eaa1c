//! What a high mesh carries beyond its shape, for the maps a transfer reads off its hits: its
//! materials ([`HighMaterial`]: a base colour and textures by slot, each a [`TextureRef`] to
//! decode when a bake asks for it), the colours IDs are drawn in ([`id_colors`]) and sRGB's
//! transfer functions.

use std::path::PathBuf;
use std::sync::Arc;

/// The texture slots `--albedo` and `--high-texture NAME=FILE` read, with what each is in glTF
/// and in an MTL file. `base_color` is `--albedo`'s.
pub const SLOTS: [(&str, &str); 8] = [
    ("base_color", "glTF baseColorTexture, MTL map_Kd"),
    ("roughness", "glTF metallicRoughnessTexture's G, MTL map_Pr"),
    ("metallic", "glTF metallicRoughnessTexture's B, MTL map_Pm"),
    ("metallic_roughness", "glTF metallicRoughnessTexture, RGB"),
    ("occlusion", "glTF occlusionTexture's R, MTL map_ao"),
    ("emissive", "glTF emissiveTexture, MTL map_Ke"),
    ("opacity", "glTF baseColorTexture's A, MTL map_d"),
    ("specular", "MTL map_Ks"),
];

/// How a texture coordinate outside [0, 1] reads (glTF's sampler modes; MTL repeats).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub enum TextureWrap {
    /// Tiles.
    #[default]
    Repeat,
    /// Holds the edge texel.
    Clamp,
    /// Tiles, every other tile mirrored.
    Mirror,
}

/// Where a texture's bytes are.
#[derive(Debug, Clone, PartialEq)]
pub enum TextureSource {
    /// An image file.
    File(PathBuf),
    /// Decoded texels a program holds (Python's arrays, Blender's images): RGBA8.
    Pixels {
        /// What messages call it.
        name: String,
        /// Columns.
        width: u32,
        /// Rows.
        height: u32,
        /// RGBA8, row-major, the top row first.
        rgba: Arc<Vec<u8>>,
    },
    /// An image inside the mesh file (a glTF buffer view or data URI), named for messages.
    Embedded {
        /// What messages call it (the file and the image's index).
        name: String,
        /// The encoded image (PNG or JPEG).
        bytes: Arc<Vec<u8>>,
    },
}

impl TextureSource {
    /// What a message calls it.
    pub fn describe(&self) -> String {
        match self {
            TextureSource::File(p) => p.display().to_string(),
            TextureSource::Embedded { name, .. } | TextureSource::Pixels { name, .. } => name.clone(),
        }
    }
}

/// A texture a material samples: its bytes, how it reads and which of its channels count.
#[derive(Debug, Clone, PartialEq)]
pub struct TextureRef {
    /// Its bytes.
    pub source: TextureSource,
    /// Whether its codes are sRGB (colour) or linear (data).
    pub srgb: bool,
    /// How u and v outside [0, 1] read.
    pub wrap: [TextureWrap; 2],
    /// The one channel read as gray (0 R … 3 A), or every channel.
    pub channel: Option<u8>,
}

/// One slot of a material: a texture times a factor, or the factor alone.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialSlot {
    /// The slot's name, one of [`SLOTS`].
    pub slot: &'static str,
    /// The texture, where the material has one.
    pub texture: Option<TextureRef>,
    /// Multiplies the texture (linear RGBA), or is the value without one.
    pub factor: [f32; 4],
}

/// A material of the high mesh: what `--material-id` colours by its name, and the slots
/// `--albedo` and `--high-texture` sample.
#[derive(Debug, Clone, PartialEq)]
pub struct HighMaterial {
    /// Its name (the file's; `default` for triangles without one).
    pub name: String,
    /// Its slots; a slot it lacks reads as black (data) or its base colour's default.
    pub slots: Vec<MaterialSlot>,
}

impl HighMaterial {
    /// The material triangles without one get: white, no textures.
    pub fn default_material() -> HighMaterial {
        HighMaterial { name: "default".into(), slots: vec![MaterialSlot { slot: "base_color", texture: None, factor: [1.0; 4] }] }
    }

    /// Its slot `name`, where it has one.
    pub fn slot(&self, name: &str) -> Option<&MaterialSlot> {
        self.slots.iter().find(|s| s.slot == name)
    }
}

/// The sRGB decoding of a code in [0, 1].
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// The sRGB encoding of a linear value, clamped to [0, 1] (`math::shading::srgb_encode`).
pub fn linear_to_srgb(v: f32) -> f32 {
    crate::math::shading::srgb_encode(v as f64) as f32
}

/// Linear values to 8- or 16-bit sRGB codes through a table of 4096 steps, interpolated (the
/// curve is linear below 0.0031308, so the steps near black are exact): a texture's mips and the
/// colour maps' PNGs encode millions of values.
pub struct SrgbEncoder {
    table: Vec<f32>,
}

impl Default for SrgbEncoder {
    fn default() -> Self {
        Self::new()
    }
}

impl SrgbEncoder {
    /// The table.
    pub fn new() -> SrgbEncoder {
        SrgbEncoder { table: (0..=4096).map(|i| linear_to_srgb(i as f32 / 4096.0)).collect() }
    }

    /// The encoding of `v` in [0, 1] (clamped).
    pub fn encode(&self, v: f32) -> f32 {
        let x = v.clamp(0.0, 1.0) * 4096.0;
        let i = (x as usize).min(4095);
        self.table[i] + (self.table[i + 1] - self.table[i]) * (x - i as f32)
    }

    /// The 8-bit code of `v`.
    pub fn code(&self, v: f32) -> u8 {
        (self.encode(v) * 255.0).round() as u8
    }
}

/// The colours a set of IDs is drawn in, as sRGB codes in [0, 1], one a name in `names`'
/// order: a hash of each name (FNV-1a, then a mix) gives its hue, and one of three saturations
/// and two values; names are placed in the order of their hashes, and one whose hue falls
/// within 1/(2n) of a turn (at most 30°) of one placed before moves on by the golden angle
/// until it is clear. So the colours are spread apart in hue, depend on the names alone (not
/// on their order or the file), and are the same in every bake of the same names.
pub fn id_colors(names: &[String]) -> Vec<[f32; 3]> {
    let hash = |name: &str| {
        let mut h: u32 = 0x811c_9dc5;
        for b in name.bytes() {
            h = (h ^ b as u32).wrapping_mul(0x0100_0193);
        }
        h ^= h >> 16;
        h = h.wrapping_mul(0x7feb_352d);
        h ^= h >> 15;
        h = h.wrapping_mul(0x846c_a68b);
        h ^ (h >> 16)
    };
    let mut order: Vec<(u32, &str, usize)> = names.iter().enumerate().map(|(k, n)| (hash(n), n.as_str(), k)).collect();
    order.sort_unstable();
    let gap = (0.5 / names.len().max(1) as f64).min(1.0 / 12.0);
    let mut placed: Vec<f64> = Vec::with_capacity(names.len());
    let mut out = vec![[0f32; 3]; names.len()];
    for (h, name, k) in order {
        // A name met twice keeps its first colour.
        if let Some(first) = names.iter().position(|n| n == name).filter(|&f| f != k) {
            if out[first] != [0.0; 3] {
                out[k] = out[first];
                continue;
            }
        }
        let mut hue = (h >> 8) as f64 / (1 << 24) as f64;
        for _ in 0..64 {
            if placed.iter().all(|p| ((hue - p).rem_euclid(1.0)).min((p - hue).rem_euclid(1.0)) >= gap) {
                break;
            }
            hue = (hue + 0.618_033_988_75).fract();
        }
        placed.push(hue);
        let s = [0.55, 0.75, 0.95][(h % 3) as usize];
        let v = [0.8, 1.0][((h >> 2) & 1) as usize];
        out[k] = hsv(hue as f32, s, v);
    }
    out
}

/// HSV (hue in turns) as RGB.
fn hsv(h: f32, s: f32, v: f32) -> [f32; 3] {
    let f = |n: f32| {
        let k = (n + h * 6.0) % 6.0;
        v - v * s * k.min(4.0 - k).clamp(0.0, 1.0)
    };
    [f(5.0), f(3.0), f(1.0)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn id_colors_are_stable_and_spread_apart() {
        let names: Vec<String> = ["stone", "wood", "metal", "Material.001", "Material.002", "default", "scan_left", "scan_right"].map(String::from).to_vec();
        let colours = id_colors(&names);
        // The same names in another order: the same colour each.
        let reversed: Vec<String> = names.iter().rev().cloned().collect();
        assert_eq!(id_colors(&reversed).into_iter().rev().collect::<Vec<_>>(), colours);
        let hue = |c: [f32; 3]| {
            let (mx, mn) = (c.iter().cloned().fold(0.0, f32::max), c.iter().cloned().fold(1.0, f32::min));
            let d = mx - mn;
            let h = if mx == c[0] { ((c[1] - c[2]) / d).rem_euclid(6.0) } else if mx == c[1] { (c[2] - c[0]) / d + 2.0 } else { (c[0] - c[1]) / d + 4.0 };
            h / 6.0
        };
        for i in 0..names.len() {
            for j in i + 1..names.len() {
                let d = (hue(colours[i]) - hue(colours[j])).rem_euclid(1.0);
                assert!(d.min(1.0 - d) >= 0.0625 - 1e-3, "{} and {}: {:?} {:?}", names[i], names[j], colours[i], colours[j]);
            }
        }
        assert_eq!(hsv(0.0, 1.0, 1.0), [1.0, 0.0, 0.0]);
    }

    #[test]
    fn the_table_encodes_as_the_curve() {
        let e = SrgbEncoder::new();
        for k in 0..=65535 {
            let v = k as f32 / 65535.0;
            assert!((e.encode(v) - linear_to_srgb(v)).abs() < 2e-5, "{v}");
        }
    }

    #[test]
    fn srgb_round_trips() {
        for k in 0..=255 {
            let c = k as f32 / 255.0;
            assert!((linear_to_srgb(srgb_to_linear(c)) - c).abs() < 1e-5);
        }
    }
}
