//! Scenes and batches: bake exactly what a scene needs, skip what is up to date, report it.
//!
//! `scene.rs` reads the TOML scene into jobs ([`Scene`]), `cache.rs` decides what is up to date,
//! [`run()`] runs the rest on one device with decoding overlapping the GPU work, `report.rs` says
//! what became of each job ([`BatchReport`]), `shards.rs` splits a scene for a farm ([`Shard`]).

internal! {
    mod cache;
    mod report;
    mod run;
    mod scene;
    mod scene_transfer;
    mod shards;
}
mod templates;

pub use report::{BatchReport, JobReport, Status};
pub use run::{run, BatchOptions};
pub use scene::Scene;
pub use shards::Shard;

pub(crate) use report::merge_reports;
pub(crate) use shards::plan_shards;
