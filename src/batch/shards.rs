//! Splitting a scene into shards balanced by work: each job weighs the texels its input's
//! header declares, and jobs go, heaviest first, to the lightest shard (ties to the lower
//! index). The assignment depends only on the scene and its inputs' sizes, so every machine of
//! a render farm computes the same one.

use super::scene::{Job, Scene};
use serde::Serialize;

/// The texels a job's input declares in its header (0 where it cannot be read: such a job
/// fails quickly wherever it lands).
pub fn job_texels(job: &Job) -> u64 {
    if job.problem.is_some() {
        return 0;
    }
    if let Ok(meta) = exr::meta::MetaData::read_from_file(&job.input, false) {
        return meta.headers.first().map(|h| h.layer_size.x() as u64 * h.layer_size.y() as u64).unwrap_or(0);
    }
    image::ImageReader::open(&job.input)
        .and_then(|r| r.with_guessed_format())
        .ok()
        .and_then(|r| r.into_dimensions().ok())
        .map(|(w, h)| w as u64 * h as u64)
        .unwrap_or(0)
}

/// One shard of a plan.
#[derive(Debug, Clone, Serialize)]
pub struct ShardLoad {
    /// The shard's index.
    pub index: usize,
    /// Its jobs' indices, ascending.
    pub jobs: Vec<usize>,
    /// The texels they declare in all.
    pub texels: u64,
}

/// A scene split into `count` shards.
#[derive(Debug, Clone, Serialize)]
pub struct ShardPlan {
    /// How many shards.
    pub count: usize,
    /// Every shard, in index order.
    pub shards: Vec<ShardLoad>,
}

/// Splits `scene` into `count` shards (count ≥ 1) balanced by declared texels.
pub fn plan_shards(scene: &Scene, count: usize) -> ShardPlan {
    let count = count.max(1);
    let mut weights: Vec<(u64, usize)> = scene.jobs.iter().map(|j| (job_texels(j), j.index)).collect();
    // Heaviest first; equal weights in scene order, so the plan is the same everywhere.
    weights.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut shards: Vec<ShardLoad> = (0..count).map(|index| ShardLoad { index, jobs: Vec::new(), texels: 0 }).collect();
    for (texels, job) in weights {
        let lightest = shards.iter_mut().min_by_key(|s| (s.texels, s.jobs.len(), s.index)).expect("count ≥ 1");
        lightest.texels += texels;
        lightest.jobs.push(job);
    }
    for s in &mut shards {
        s.jobs.sort_unstable();
    }
    ShardPlan { count, shards }
}
