//! The ground floor: the words every other layer speaks. Kernels, edge rules, the green
//! convention, surfaces, texture transforms, a bake's and a layer's settings, blends, and the
//! field types (heights, normals, derivatives). It imports nothing of the crate, so anything may
//! import it; `math/` holds what these words compute.

internal! {
    mod field;
    mod kernel;
    mod layer;
    mod mips;
    mod number;
    mod settings;
    mod wrap;
}

pub use field::{Derivatives, GrayMap, HeightField, NonFinite, NormalMap, SampleDepth};
pub use kernel::Kernel;
pub use layer::{Blend, LayerKind, LayerSettings};
pub use mips::MipNormals;
pub use settings::{BakeSettings, Green, Outputs, Scale, Surface, UvTransform};
pub use wrap::Wrap;

pub(crate) use field::{MAX_STREAMED_TEXELS, MAX_TEXELS};
pub(crate) use layer::MIN_NZ;
pub(crate) use number::shortest;
