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
//! writes. `bake`, `batch` and `bench` all go this way; `key.rs` holds what the batch cache
//! keys on.

internal! {
    mod height;
    mod key;
    mod layers;
    mod maps;
    mod memory;
    mod mips;
    mod pack;
    mod plan;
    mod resolve;
    mod run;
    mod settings;
    mod transfer;
}
mod mesh_warnings;

// A job as a program runs one: its settings by scene key, resolved, planned and run, from a file
// or in memory.
pub use height::{resolve_height, run_height, HeightJob, HeightRun, HeightSpec};
pub use layers::LayerSpec;
pub use maps::{JobRun, Level, Maps};
pub use memory::{bake_memory, chain_levels, memory_height_job, memory_job, solve_memory, Chain, MapName, MEMORY_HEIGHT_KEYS, MEMORY_KEYS};
pub use plan::JobPlan;
pub use resolve::{resolve, Job};
pub use run::{open, run_job};
pub use settings::table::{bake_keys, height_keys, height_spec_from_table, layer_from_table, spec_from_table};
pub use settings::JobSpec;
pub use settings::Origin;

// What the command line, the batch and the bench share.
pub(crate) use height::{read_height_input, solve_height, HeightFormat};
pub(crate) use key::transfer_key;
pub(crate) use key::{height_key, job_key};
pub(crate) use pack::PackSource;
pub(crate) use plan::Pass;
pub(crate) use resolve::lighting;
pub(crate) use run::{bake_job, BakedJob, Opened};
pub(crate) use settings::table::is_setting;
pub(crate) use settings::table::{is_transfer_setting, transfer_spec_from_table};
pub(crate) use settings::{LightSpec, SpaceArg};
pub(crate) use transfer::run_transfer;
pub(crate) use transfer::TransferSpec;
pub(crate) use transfer::{resolve_transfer, TransferPlan};
pub use transfer::{transfer_file, transfer_memory};
