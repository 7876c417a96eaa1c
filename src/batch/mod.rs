//! Scenes and batches: bake exactly what a scene needs, skip what is up to date, report it.
//!
//! [`scene`] reads the TOML scene into jobs, [`cache`] decides what is up to date, [`mod@run`]
//! bakes the rest on one device with decoding and encoding overlapping the GPU work.

pub mod cache;
pub mod run;
pub mod scene;
pub mod shards;

pub use run::{merge_reports, run, BatchOptions, BatchReport, JobReport, MergedReport, Shard, Status};
pub use scene::{Job, OutputKind, Scene};
pub use shards::{plan_shards, ShardPlan};
