//! What a high mesh carries beyond its shape, for the maps a transfer reads off its hits: its
//! materials ([`HighMaterial`]: a base colour and textures by slot, each a [`TextureRef`] to
//! decode when a bake asks for it), the colours IDs are drawn in ([`id_color`]) and sRGB's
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

/// The sRGB encoding of a linear value, clamped to [0, 1].
pub fn linear_to_srgb(v: f32) -> f32 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// The colour an ID named `name` is drawn in, as sRGB codes in [0, 1]: a hash of the name
/// (FNV-1a, then a mix) picks the hue over the whole circle and one of three saturations and
/// two values, so names with near hues still differ; the same name gives the same colour in
/// every bake, whatever else the mesh holds.
pub fn id_color(name: &str) -> [f32; 3] {
    let mut h: u32 = 0x811c_9dc5;
    for b in name.bytes() {
        h = (h ^ b as u32).wrapping_mul(0x0100_0193);
    }
    h ^= h >> 16;
    h = h.wrapping_mul(0x7feb_352d);
    h ^= h >> 15;
    h = h.wrapping_mul(0x846c_a68b);
    h ^= h >> 16;
    let hue = (h >> 8) as f32 / (1 << 24) as f32;
    let s = [0.55, 0.75, 0.95][(h % 3) as usize];
    let v = [0.8, 1.0][((h >> 2) & 1) as usize];
    hsv(hue, s, v)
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
    fn id_colors_are_stable_and_differ() {
        assert_eq!(id_color("stone"), id_color("stone"));
        let names = ["stone", "wood", "metal", "Material.001", "Material.002", "default"];
        for (i, a) in names.iter().enumerate() {
            for b in &names[i + 1..] {
                let (x, y) = (id_color(a), id_color(b));
                let d: f32 = x.iter().zip(y).map(|(p, q)| (p - q).abs()).sum();
                assert!(d > 0.05, "{a} and {b}: {x:?} {y:?}");
            }
        }
        assert_eq!(hsv(0.0, 1.0, 1.0), [1.0, 0.0, 0.0]);
    }

    #[test]
    fn srgb_round_trips() {
        for k in 0..=255 {
            let c = k as f32 / 255.0;
            assert!((linear_to_srgb(srgb_to_linear(c)) - c).abs() < 1e-5);
        }
    }
}
