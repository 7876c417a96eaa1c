//! What an encoder takes: chunks of whole rows, as floats or as the words the bake shader
//! packed for one output.

/// One chunk of whole rows for an encoder: floats (x, y, z per texel for normals, B_u, B_v for
/// derivatives), or the words the bake shader packed for exactly this output (see `PACK` in
/// glsl/bake.glsl), which the encoder copies without converting.
#[derive(Debug, Clone, Copy)]
pub enum Samples<'a> {
    /// Float components.
    F32(&'a [f32]),
    /// 8-bit PNG codes, r | g << 8 | b << 16 per texel.
    Png8(&'a [u32]),
    /// 16-bit PNG codes, r | g << 16 then b per texel.
    Png16(&'a [u32]),
    /// Half floats, x | y << 16 then z per texel.
    Half(&'a [u32]),
}

/// What an encoder's row chunks can be.
pub trait SampleRows {
    /// The chunk's samples.
    fn samples(&self) -> Samples<'_>;
}

impl SampleRows for &[f32] {
    fn samples(&self) -> Samples<'_> {
        Samples::F32(self)
    }
}

impl SampleRows for Vec<f32> {
    fn samples(&self) -> Samples<'_> {
        Samples::F32(self)
    }
}
