//! What a batch reports: per job its status, reason and stage times, for the whole scene or a
//! shard, and shard reports merged into one.

use super::scene::Scene;
use super::shards::Shard;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// What became of a job.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Baked and written (or, in a dry run, would be).
    Baked,
    /// Up to date: nothing done.
    Skipped,
    /// Failed; the others went on.
    Failed,
}

/// One job in the report.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct JobReport {
    /// Index in the scene.
    pub index: usize,
    /// The input, relative to the scene.
    pub input: String,
    /// The outputs, relative to the output root.
    pub outputs: Vec<String>,
    /// What became of it.
    pub status: Status,
    /// Why it ran or was skipped.
    pub reason: String,
    /// The error, when it failed.
    pub error: Option<String>,
    /// Decode time, ms.
    pub decode_ms: f64,
    /// Bake time (upload, dispatch, readback, preview), ms.
    pub bake_ms: f64,
    /// GPU time of the dispatches, ms.
    pub gpu_ms: Option<f64>,
    /// Encode and write time, ms.
    pub encode_ms: f64,
    /// Whether the job was baked streamed from file to file (maps beyond
    /// the job layer's `READ_AHEAD_TEXELS`); its encode time is then inside `bake_ms`.
    #[serde(default)]
    pub streamed: bool,
    /// What went right but deserves a look (a mesh job's overlapping islands, say).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// The job's plan (passes, held whole or streamed, files and encodings), where it was made.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan: Option<String>,
}

/// The whole batch.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BatchReport {
    /// The scene file.
    pub scene: String,
    /// The shard, if any.
    pub shard: Option<Shard>,
    /// Whether this was a dry run.
    pub dry_run: bool,
    /// The pipeline variants the jobs that run need (each built once).
    pub variants: Vec<String>,
    /// The device, if one was opened (none when nothing needed baking).
    pub device: Option<String>,
    /// What the validation layer said, when it was on (the CLI fails the batch on any).
    #[serde(default)]
    pub validation: Vec<String>,
    /// Every job of the shard, in scene order.
    pub jobs: Vec<JobReport>,
    /// Wall time, ms.
    pub wall_ms: f64,
    /// What the scene left out and a user may want to know (glob matches among its outputs).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

impl BatchReport {
    /// How many jobs ended with `status`.
    pub fn count(&self, status: Status) -> usize {
        self.jobs.iter().filter(|j| j.status == status).count()
    }
}

/// Shard reports merged: a report of the whole scene (shard: none), every job exactly once,
/// with what was read and what is wrong with the set beside its fields (one schema: a merged
/// report reads as a report).
#[derive(Debug, Clone, Serialize)]
pub struct MergedReport {
    /// The merged batch.
    #[serde(flatten)]
    pub report: BatchReport,
    /// The reports read.
    pub files: Vec<String>,
    /// Problems: shards missing or duplicated, jobs missing or reported twice, reports of
    /// another scene. Empty when the set is whole.
    pub problems: Vec<String>,
}

/// Merges the shard reports `files` (JSON written by `batch --json`) of `scene`.
pub fn merge_reports(scene: &Scene, files: &[std::path::PathBuf]) -> Result<MergedReport> {
    let mut reports = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(f).map_err(|e| Error::io(f, e))?;
        let r: BatchReport = serde_json::from_str(&text)
            .map_err(|e| Error::Decode { path: f.clone(), message: format!("not a bumpbake batch report: {e}") })?;
        reports.push((f.display().to_string(), r));
    }
    let mut problems = Vec::new();
    let counts: BTreeSet<usize> = reports.iter().filter_map(|(_, r)| r.shard.map(|s| s.count)).collect();
    if counts.len() > 1 {
        problems.push(format!("the reports disagree on the shard count: {counts:?}"));
    }
    if let Some(&count) = counts.iter().next() {
        for i in 0..count {
            let n = reports.iter().filter(|(_, r)| r.shard.is_some_and(|s| s.index == i)).count();
            match n {
                0 => problems.push(format!("shard {i}/{count} has no report")),
                1 => {}
                _ => problems.push(format!("shard {i}/{count} has {n} reports")),
            }
        }
    }
    let mut by_index: Vec<Option<JobReport>> = vec![None; scene.jobs.len()];
    for (file, r) in &reports {
        for j in &r.jobs {
            match by_index.get_mut(j.index) {
                None => problems.push(format!("{file}: job {} is not in the scene", j.index)),
                Some(slot @ None) => *slot = Some(j.clone()),
                Some(Some(_)) => problems.push(format!("job {} ({}) is reported twice", j.index, j.input)),
            }
        }
    }
    for (i, slot) in by_index.iter().enumerate() {
        if slot.is_none() {
            problems.push(format!("job {i} ({}) is in no report", scene.jobs[i].input_name));
        }
    }
    let variants: BTreeSet<String> = reports.iter().flat_map(|(_, r)| r.variants.iter().cloned()).collect();
    let devices: BTreeSet<String> = reports.iter().filter_map(|(_, r)| r.device.clone()).collect();
    let report = BatchReport {
        scene: scene.path.display().to_string(),
        shard: None,
        dry_run: reports.iter().any(|(_, r)| r.dry_run),
        variants: variants.into_iter().collect(),
        device: (!devices.is_empty()).then(|| devices.into_iter().collect::<Vec<_>>().join("; ")),
        validation: reports.iter().flat_map(|(_, r)| r.validation.iter().cloned()).collect(),
        jobs: by_index.into_iter().flatten().collect(),
        wall_ms: reports.iter().map(|(_, r)| r.wall_ms).fold(0.0, f64::max),
        notes: scene.notes.clone(),
    };
    Ok(MergedReport { report, files: reports.into_iter().map(|(f, _)| f).collect(), problems })
}
