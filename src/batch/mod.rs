//! Scenes and batches: bake exactly what a scene needs, skip what is up to date, report it.
//!
//! [`scene`] reads the TOML scene into jobs, [`cache`] decides what is up to date, [`mod@run`]
//! runs the rest on one device with decoding overlapping the GPU work, [`report`] says what
//! became of each job, [`shards`] splits a scene for a farm.

pub mod cache;
pub mod report;
pub mod run;
pub mod scene;
pub mod shards;
mod templates;

pub use report::{merge_reports, BatchReport, JobReport, MergedReport, Status};
pub use run::{run, BatchOptions};
pub use scene::{Scene, SceneJob, Task};
pub use shards::{plan_shards, Shard, ShardPlan};
