//! [`Packing`]: what a bake's normals buffer holds.

/// What the normals buffer holds (`PACK` in glsl/bake.glsl): floats, or exactly the bytes the
/// one encoder of a bake with a single normal-map output needs, so readback moves no more.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Packing {
    /// x, y, z as f32: whenever the map feeds more than one encoder (or the caller keeps it).
    #[default]
    F32,
    /// 8-bit PNG codes, one word a texel.
    Png8,
    /// 16-bit PNG codes, two words a texel.
    Png16,
    /// f16 x, y, z for a half-float EXR, two words a texel.
    Half,
}

impl Packing {
    /// 32-bit words a texel.
    pub fn words(self) -> u64 {
        match self {
            Packing::F32 => 3,
            Packing::Png8 => 1,
            Packing::Png16 | Packing::Half => 2,
        }
    }

    /// The packing of a bake whose normals go to this one output and nowhere else.
    pub fn for_output(format: crate::io::OutputFormat, options: &crate::io::EncodeOptions) -> Self {
        use crate::io::{ExrDepth, OutputFormat, PngBits};
        match (format, options.bits, options.depth) {
            (OutputFormat::Png, PngBits::Eight, _) => Packing::Png8,
            (OutputFormat::Png, PngBits::Sixteen, _) => Packing::Png16,
            (OutputFormat::Exr, _, ExrDepth::F16) => Packing::Half,
            (OutputFormat::Exr, _, ExrDepth::F32) => Packing::F32,
        }
    }

    /// The shader's `PACK` value.
    pub fn shader_id(self) -> u32 {
        match self {
            Packing::F32 => 0,
            Packing::Png8 => 1,
            Packing::Png16 => 2,
            Packing::Half => 3,
        }
    }
}
