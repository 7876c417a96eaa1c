//! The ground floor: the words every other layer speaks. Kernels, edge rules, the green
//! convention, surfaces, texture transforms, a bake's and a layer's settings, blends, and the
//! field types (heights, normals, derivatives). It imports nothing of the crate, so anything may
//! import it; `math/` holds what these words compute.

mod field;
mod kernel;
mod layer;
mod mips;
mod number;
mod settings;
mod wrap;

pub use field::{Derivatives, GrayMap, HeightField, NonFinite, NormalMap, SampleDepth, MAX_STREAMED_TEXELS, MAX_TEXELS};
pub use kernel::Kernel;
pub use layer::{Blend, LayerKind, LayerSettings, MIN_NZ};
pub use mips::MipNormals;
pub use number::shortest;
pub use settings::{BakeSettings, Green, Outputs, Scale, ScaleKey, Surface, UvTransform};
pub use wrap::Wrap;
