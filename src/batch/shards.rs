//! Splitting a scene into shards balanced by work: each job weighs the texels its input's
//! header declares, and jobs go, heaviest first, to the lightest shard (ties to the lower
//! index). The assignment depends only on the scene and its inputs' sizes, so every machine of
//! a render farm computes the same one.

use super::scene::{Scene, SceneJob};
use serde::{Deserialize, Serialize};

/// The texels a job's input declares in its header (0 where it cannot be read: such a job
/// fails quickly wherever it lands).
pub fn job_texels(sj: &SceneJob) -> u64 {
    if sj.problem.is_some() {
        return 0;
    }
    // A transfer's work is its map's texels times its rays a texel.
    if let super::scene::Task::Transfer(plan) = &sj.task {
        return plan.size[0] as u64 * plan.size[1] as u64 * plan.job.samples as u64;
    }
    let input = sj.input();
    if let Ok(meta) = exr::meta::MetaData::read_from_file(input, false) {
        return meta.headers.first().map(|h| h.layer_size.x() as u64 * h.layer_size.y() as u64).unwrap_or(0);
    }
    image::ImageReader::open(input)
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

/// A fixed subset of a scene's jobs: shard `index` of the scene split into `count` shards
/// balanced by work (see `batch/shards.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, 0 ≤ index < count.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("--shard takes I/N with 0 ≤ I < N, not '{s}'");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// The shard from the environment of a farm's array task: `BUMPBAKE_SHARD_INDEX` and
    /// `BUMPBAKE_SHARD_COUNT`; else Slurm's `SLURM_ARRAY_TASK_ID` (less `SLURM_ARRAY_TASK_MIN`)
    /// and `SLURM_ARRAY_TASK_COUNT`; else OpenCue's frame number `CUE_IFRAME` with
    /// `BUMPBAKE_SHARD_COUNT`.
    pub fn from_env() -> Result<Shard, String> {
        let var = |name: &str| std::env::var(name).ok().map(|v| v.trim().to_string());
        let num = |name: &str, v: String| v.parse::<usize>().map_err(|_| format!("{name}={v} is not a number"));
        let (index, count) = if let (Some(i), Some(n)) = (var("BUMPBAKE_SHARD_INDEX"), var("BUMPBAKE_SHARD_COUNT")) {
            (num("BUMPBAKE_SHARD_INDEX", i)?, num("BUMPBAKE_SHARD_COUNT", n)?)
        } else if let (Some(i), Some(n)) = (var("SLURM_ARRAY_TASK_ID"), var("SLURM_ARRAY_TASK_COUNT")) {
            let min = var("SLURM_ARRAY_TASK_MIN").map(|m| num("SLURM_ARRAY_TASK_MIN", m)).transpose()?.unwrap_or(0);
            let id = num("SLURM_ARRAY_TASK_ID", i)?;
            (id.checked_sub(min).ok_or("SLURM_ARRAY_TASK_ID is below SLURM_ARRAY_TASK_MIN")?, num("SLURM_ARRAY_TASK_COUNT", n)?)
        } else if let (Some(i), Some(n)) = (var("CUE_IFRAME"), var("BUMPBAKE_SHARD_COUNT")) {
            (num("CUE_IFRAME", i)?, num("BUMPBAKE_SHARD_COUNT", n)?)
        } else {
            return Err("--shard-from-env: no shard in the environment (BUMPBAKE_SHARD_INDEX/COUNT, SLURM_ARRAY_TASK_ID/COUNT, or CUE_IFRAME with BUMPBAKE_SHARD_COUNT)".into());
        };
        format!("{index}/{count}").parse()
    }
}
