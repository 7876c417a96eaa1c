//! One job, from either door to the files it writes:
//!
//! ```text
//! flags (clap) ─┐
//!               ├─▶ JobSpec ─▶ resolve ─▶ Job ─▶ JobPlan ─▶ open ─▶ run_job ─▶ atomic renames
//! scene table ──┘   (spec)    (resolve)        (plan)     (run)    (run)
//! ```
//!
//! [`JobSpec`] names every setting once; [`resolve()`] holds every default and rule; [`JobPlan`]
//! decides the passes, packing and streaming before any GPU object exists; [`run_job`] bakes and
//! writes. `bake`, `batch` and `bench` all go this way; [`job_key`] is what the batch cache
//! keys on.

pub mod height;
pub mod key;
pub mod layer_spec;
pub mod layers;
pub mod memory;
mod mesh_warnings;
pub mod mips;
pub mod numbers;
pub mod origin;
pub mod pack;
pub mod pack_spec;
pub mod plan;
pub mod resolve;
pub mod run;
pub mod spec;
pub mod table;

#[cfg(feature = "cli")]
pub use height::height_command;
pub use height::{
    height_input, read_height_input, resolve_height, run_height, solve_height, HeightFormat, HeightInput, HeightJob, HeightRun, HeightSpec,
};
pub use key::{canonical, height_canonical, height_key, job_key};
pub use layer_spec::{parse_layer, LayerSpec};
pub use layers::{load_layers, JobLayer};
pub use memory::{bake_memory, chain_levels, memory_height_job, memory_job, solve_memory, Chain, Level, MapName};
pub use origin::Origin;
pub use pack_spec::{parse_pack, PackSource, PackSpec};
pub use plan::{JobPlan, Pass};
pub use resolve::{lighting, resolve, Job, JobMesh};
pub use run::{bake_job, open, open_field, run_job, BakedJob, JobRun, Maps, MeshRun, Opened, READ_AHEAD_TEXELS};
#[cfg(feature = "cli")]
pub use spec::spec_command;
pub use spec::{JobSpec, LightSpec, ProjectionArg, SpaceArg, SurfaceArg, SurfaceMapSpec, ViewArg};
pub use table::{height_spec_from_table, is_setting, key_of, layer_from_table, spec_from_table};
