//! Planning and running bakes, a folder per kind of pass: [`plan`] decides, from the request
//! alone, which pipeline variant, buffers and tiles a bake needs; [`Baker`] owns one Vulkan
//! device (`device.rs`) and runs plans on it: the band loop of core bakes ([`bands`]), the
//! layers added to its slopes ([`layers`]), the mip chain with its encodes and roughness
//! ([`mips`]), the mesh passes ([`mesh`]) and the previews ([`preview`]). The shaders'
//! pipelines are `pipelines.rs` (the core bake's variants) and `passes.rs` (every other pass).

pub mod baked;
pub mod baker;
pub mod bands;
mod device;
pub mod integrate;
pub mod layers;
pub mod mesh;
pub mod mips;
pub mod options;
pub mod packing;
pub mod passes;
pub mod pipelines;
pub mod plan;
pub mod preview;
#[cfg(feature = "bench")]
pub mod probe;
pub mod progress;
pub mod push;
pub mod request;
mod surface_bands;
pub mod surface_maps;

pub use baked::{BakeStats, Baked};
pub use baker::Baker;
pub use bands::band::{file_sinks, packing_for, Band, BandDerivatives, BandNormals, BandSink};
pub use integrate::{HeightRequest, Heights, SolvePlan};
pub use layers::pass::{LayerField, LayerInput, LayerPass};
pub use mesh::{MeshBaked, MeshJob, MeshTimes};
pub use mips::plan::{MipBands, MipContent, MipEncode, MipPlan};
pub use mips::run::MipPiece;
pub use options::BakerOptions;
pub use pipelines::{pipeline_label, slopes_label, Shape};
pub use plan::{BakePlan, BufferPlan, BufferRole, Packing, Rect, Tile, Variant, MAX_STREAMED_TEXELS, MAX_TEXELS};
pub use preview::Preview;
pub use progress::{Progress, Step};
pub use request::Request;
