//! Planning and running bakes, a folder per kind of pass: `plan.rs` decides, from the [`Request`]
//! alone, which pipeline variant, buffers and tiles a bake needs ([`BakePlan`]); [`Baker`] owns
//! one Vulkan device (`device.rs`) and runs plans on it: the band loop of core bakes (`bands/`),
//! the layers added to its slopes (`layers/`), the mip chain with its encodes and roughness
//! (`mips/`), the mesh passes (`mesh/`) and the previews (`preview.rs`). The shaders'
//! pipelines are `pipelines.rs` (the core bake's variants) and `passes.rs` (every other pass).

internal! {
    mod baked;
    mod baker;
    mod bands;
    mod integrate;
    mod layers;
    mod mesh;
    mod mips;
    mod options;
    mod packing;
    mod passes;
    mod pipelines;
    mod plan;
    mod preview;
    #[cfg(feature = "bench")]
    mod probe;
    mod progress;
    mod push;
    mod request;
    mod surface_maps;
}
mod device;
mod surface_bands;

// The bake a program asks for: the baker, the request and its parts, the plan, the results.
pub use baked::{BakeStats, Baked};
pub use baker::Baker;
pub use integrate::{HeightRequest, Heights};
pub use layers::pass::{LayerField, LayerInput};
pub use mesh::{MeshBaked, MeshJob};
pub use mips::plan::{MipContent, MipEncode, MipPlan};
pub use options::BakerOptions;
pub use plan::{BakePlan, Packing};
pub use progress::{Progress, Step};
pub use request::Request;

// The parts the job layer and the passes share.
pub(crate) use bands::band::{file_sinks, packing_for, Band, BandSink};
pub(crate) use mesh::MeshTimes;
pub(crate) use mips::run::MipPiece;
pub(crate) use pipelines::{pipeline_label, slopes_label, Shape};
pub(crate) use plan::BufferPlan;
pub(crate) use preview::Preview;
