//! Planning and running bakes, a folder per kind of pass: `plan.rs` decides, from the [`Request`]
//! alone, which pipeline variant, buffers and tiles a bake needs ([`BakePlan`]); [`Baker`] owns
//! one Vulkan device (`device/`, with the pipelines of every pass beside the core bake and the
//! benchmark's probe) and runs plans on it: the band loop of core bakes (`bands/`) through the
//! core bake shader's interface (`shader/`: its variants, push constants and packing), the
//! layers added to its slopes (`layers/`), the mip chain with its encodes and roughness
//! (`mips/`), the mesh passes (`mesh/`), AO and curvature (`surface/`), the previews
//! (`preview/`), height from normals (`integrate/`) and high poly to low poly by ray queries
//! (`transfer/`).

internal! {
    mod baked;
    mod baker;
    mod bands;
    mod device;
    mod integrate;
    mod layers;
    mod mesh;
    mod mips;
    mod options;
    mod plan;
    mod preview;
    mod progress;
    mod request;
    mod shader;
    mod surface;
    mod transfer;
}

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
pub(crate) use plan::BufferPlan;
pub(crate) use preview::Preview;
pub(crate) use shader::pipelines::{pipeline_label, slopes_label, Shape};
pub(crate) use transfer::{part_names, Carried, RayMaps, SlotSample, TransferJob, Transferred, MAX_SLOTS};
