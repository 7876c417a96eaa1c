//! Running a scene: check every job against the cache (skip what is up to date), then run the
//! rest through [`crate::job::bake_job`] on one device while a decoder thread opens the next input.

use super::cache::{self, Freshness};
use super::report::{BatchReport, JobReport, Status};
use super::scene::{Scene, SceneJob, Task};
use super::shards::Shard;
use crate::bake::{Baker, BakerOptions};
use crate::error::{Error, Result};
use crate::job::height::HeightInput;
use crate::job::{bake_job, open, read_height_input, run_transfer, solve_height, BakedJob, HeightJob, Job, JobPlan, Opened, TransferPlan};
use std::collections::BTreeSet;
use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// How to run a batch.
#[derive(Debug, Clone, Default)]
pub struct BatchOptions {
    /// Plan only: report what would run and why, bake nothing.
    pub dry_run: bool,
    /// Re-bake even what is up to date.
    pub force: bool,
    /// Only this shard's jobs.
    pub shard: Option<Shard>,
    /// The device.
    pub baker: BakerOptions,
    /// Set by the caller to stop the batch before its next bake ([`Error::Interrupted`]).
    pub stop: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

/// A job's report line, with its plan where one was made.
fn report(sj: &SceneJob, plan: Option<&JobPlan>, status: Status, reason: String) -> JobReport {
    JobReport {
        index: sj.index,
        input: sj.input_name.clone(),
        outputs: sj.names(),
        status,
        reason,
        error: None,
        decode_ms: 0.0,
        bake_ms: 0.0,
        gpu_ms: None,
        encode_ms: 0.0,
        streamed: false,
        warnings: Vec::new(),
        plan: plan.map(JobPlan::to_string),
    }
}

fn failed(sj: &SceneJob, plan: Option<&JobPlan>, reason: &str, e: impl ToString) -> JobReport {
    JobReport { error: Some(e.to_string()), ..report(sj, plan, Status::Failed, reason.to_string()) }
}

/// A bake that must run, with its plan and the fingerprints the cache records after it.
struct Pending<'a> {
    sj: &'a SceneJob,
    job: &'a Job,
    plan: JobPlan,
    input_fp: String,
    key: String,
    reason: String,
}

/// A job that is not a bake and must run, with the fingerprints the cache records after it.
struct PendingInOrder<'a> {
    sj: &'a SceneJob,
    task: InOrder<'a>,
    input_fp: String,
    key: String,
    reason: String,
}

/// The jobs that run one after another on the device, without the bakes' decoder and encoder
/// threads.
#[derive(Clone, Copy)]
enum InOrder<'a> {
    /// Height from normals.
    Height(&'a HeightJob),
    /// High to low.
    Transfer(&'a TransferPlan),
}

/// What a job run in order took and said: `read` is the part of its run spent reading inputs
/// (a height job reads its own before the device opens), `write` the part spent writing files.
struct Ran {
    read: Duration,
    write: Duration,
    gpu: Option<Duration>,
    warnings: Vec<String>,
}

/// Runs (or with `dry_run` plans) a scene. `progress` hears each job as it ends, with the
/// count done and the total.
pub fn run(scene: &Scene, options: &BatchOptions, progress: &mut dyn FnMut(&JobReport, usize, usize)) -> Result<BatchReport> {
    let start = Instant::now();
    let mine: Vec<&SceneJob> = match options.shard {
        None => scene.jobs.iter().collect(),
        Some(shard) => {
            let plan = super::shards::plan_shards(scene, shard.count);
            plan.shards[shard.index].jobs.iter().map(|&i| &scene.jobs[i]).collect()
        }
    };
    let total = mine.len();
    let mut done: Vec<JobReport> = Vec::new();
    let (mut pending, mut in_order) = (Vec::new(), Vec::new());
    let mut emit = |r: JobReport, done: &mut Vec<JobReport>| {
        progress(&r, done.len() + 1, total);
        done.push(r);
    };
    for sj in mine {
        if let Some(problem) = &sj.problem {
            emit(failed(sj, None, "its input cannot be read", problem), &mut done);
            continue;
        }
        let plan = match &sj.task {
            Task::Bake(job) => match JobPlan::new(job) {
                Ok(plan) => Some((job, plan)),
                Err(e) => {
                    emit(failed(sj, None, "it cannot be planned", e), &mut done);
                    continue;
                }
            },
            Task::Height(_) | Task::Transfer(_) => None,
        };
        let input_fp = match cache::input_fingerprint(sj) {
            Ok(fp) => fp,
            Err(e) => {
                emit(failed(sj, plan.as_ref().map(|(_, p)| p), "its input cannot be read", e), &mut done);
                continue;
            }
        };
        let key = cache::job_key(sj);
        let reason = match (cache::check(&scene.output_root, sj, &input_fp, &key), options.force) {
            (Freshness::UpToDate, false) => {
                emit(report(sj, plan.as_ref().map(|(_, p)| p), Status::Skipped, "up to date".into()), &mut done);
                continue;
            }
            (Freshness::UpToDate, true) => "--force".to_string(),
            (Freshness::Stale(reason), _) => reason,
        };
        match (plan, &sj.task) {
            (Some((job, plan)), _) => pending.push(Pending { sj, job, plan, input_fp, key, reason }),
            (None, Task::Height(job)) => in_order.push(PendingInOrder { sj, task: InOrder::Height(job), input_fp, key, reason }),
            (None, Task::Transfer(plan)) => in_order.push(PendingInOrder { sj, task: InOrder::Transfer(plan), input_fp, key, reason }),
            (None, Task::Bake(_)) => {}
        }
    }
    let mut variants: BTreeSet<String> = pending.iter().map(|p| p.plan.variant(p.job)).collect();
    for p in &in_order {
        variants.insert(p.task.variant().into());
    }
    let mut device = None;
    let mut validation = Vec::new();
    if options.dry_run {
        for p in pending {
            emit(report(p.sj, Some(&p.plan), Status::Baked, format!("would bake: {}", p.reason)), &mut done);
        }
        for p in in_order {
            emit(report(p.sj, None, Status::Baked, format!("would {}: {}", p.task.verb(), p.reason)), &mut done);
        }
    } else if !pending.is_empty() || !in_order.is_empty() {
        // The device opens when the first input has opened: a batch whose only pending jobs
        // fail to decode does no GPU work at all.
        let mut baker: Option<Baker> = None;
        let stopped = || options.stop.as_ref().is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed));
        bake_all(&mut baker, &options.baker, &scene.output_root, pending, &stopped, &mut |r| emit(r, &mut done))?;
        run_in_order(&mut baker, &options.baker, &scene.output_root, in_order, &stopped, &mut |r| emit(r, &mut done))?;
        if stopped() {
            return Err(Error::Interrupted(format!("{} job(s) were written, the others not started", done.len())));
        }
        if let Some(baker) = &baker {
            device = Some(baker.device().label());
            validation = baker.validation_messages();
        }
    }
    done.sort_by_key(|r| r.index);
    Ok(BatchReport {
        scene: scene.path.display().to_string(),
        shard: options.shard,
        dry_run: options.dry_run,
        variants: variants.into_iter().collect(),
        device,
        validation,
        jobs: done,
        wall_ms: start.elapsed().as_secs_f64() * 1e3,
        notes: scene.notes.clone(),
    })
}

/// Opens each input on a decoder thread (small maps decoded whole, ahead of their bake), bakes
/// the jobs in order on this one, and finishes each (encodes what it held in memory, renames its
/// files, records it in the cache) on an encoder thread while the device bakes the next.
fn bake_all<'a>(
    baker_slot: &mut Option<Baker>,
    options: &BakerOptions,
    root: &Path,
    pending: Vec<Pending<'a>>,
    stopped: &dyn Fn() -> bool,
    emit: &mut dyn FnMut(JobReport),
) -> Result<()> {
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    // At most two opened inputs wait for the device, and two baked jobs for the encoder.
    let (opened_tx, opened_rx) = mpsc::sync_channel::<(Pending<'a>, Result<Opened>, f64)>(2);
    let (baked_tx, baked_rx) = mpsc::sync_channel::<(Pending<'a>, BakedJob<'a>, JobReport)>(2);
    let (done_tx, done_rx) = mpsc::channel::<JobReport>();
    std::thread::scope(|scope| -> Result<()> {
        scope.spawn(move || {
            for p in pending {
                let t = Instant::now();
                let opened = open(p.job, &p.plan, true);
                if opened_tx.send((p, opened, ms(t.elapsed()))).is_err() {
                    return;
                }
            }
        });
        let finished = done_tx.clone();
        scope.spawn(move || {
            for (p, baked, report) in baked_rx {
                let t = Instant::now();
                let recorded = baked.finish().and_then(|run| cache::record(root, p.sj, &p.input_fp, &p.key).map(|()| run));
                // Encoding and writing what the job held in memory (a streamed job's bands were
                // encoded during its bake, in bake_ms).
                let encode_ms = ms(t.elapsed());
                let _ = finished.send(match recorded {
                    Ok(run) => JobReport { encode_ms, warnings: run.warnings, ..report },
                    Err(e) => JobReport { error: Some(e.to_string()), status: Status::Failed, encode_ms, ..report },
                });
            }
        });
        let result = (|| -> Result<()> {
            for (p, opened, decode_ms) in opened_rx {
                for r in done_rx.try_iter() {
                    emit(r);
                }
                if stopped() {
                    break;
                }
                let opened = match opened {
                    Ok(o) => o,
                    Err(e) => {
                        emit(JobReport { decode_ms, ..failed(p.sj, Some(&p.plan), &p.reason, e) });
                        continue;
                    }
                };
                if baker_slot.is_none() {
                    // Without a device nothing can bake: the batch's failure, not a job's.
                    *baker_slot = Some(Baker::new(options)?);
                }
                let Some(baker) = baker_slot.as_mut() else { break };
                let t = Instant::now();
                let baked = prepare_dirs(root, p.sj).and_then(|()| bake_job(baker, p.job, &p.plan, opened));
                let bake_ms = ms(t.elapsed());
                match baked {
                    Ok(baked) => {
                        let run = baked.run();
                        let r = JobReport {
                            decode_ms,
                            bake_ms,
                            gpu_ms: run.gpu().map(ms),
                            streamed: run.streamed,
                            ..report(p.sj, Some(&p.plan), Status::Baked, p.reason.clone())
                        };
                        if baked_tx.send((p, baked, r)).is_err() {
                            break;
                        }
                    }
                    Err(e) => emit(JobReport { decode_ms, bake_ms, ..failed(p.sj, Some(&p.plan), &p.reason, e) }),
                }
            }
            Ok(())
        })();
        drop(baked_tx);
        drop(done_tx);
        result
    })?;
    for r in done_rx.try_iter() {
        emit(r);
    }
    Ok(())
}

impl<'a> InOrder<'a> {
    /// What `--dry-run` lists it under.
    fn variant(self) -> &'static str {
        match self {
            InOrder::Height(_) => "height from normals",
            InOrder::Transfer(_) => "transfer by ray queries",
        }
    }

    /// What it would do, for `--dry-run`.
    fn verb(self) -> &'static str {
        match self {
            InOrder::Height(_) => "integrate",
            InOrder::Transfer(_) => "transfer",
        }
    }

    /// Reads what it reads before the device opens: a height job's normal map and mask.
    fn read(self) -> Result<Ready<'a>> {
        Ok(match self {
            InOrder::Height(job) => Ready::Height(job, Box::new(read_height_input(job)?)),
            InOrder::Transfer(plan) => Ready::Transfer(plan),
        })
    }
}

/// A job run in order, with what it read before the device opened.
enum Ready<'a> {
    Height(&'a HeightJob, Box<HeightInput>),
    Transfer(&'a TransferPlan),
}

impl Ready<'_> {
    /// How long reading took before the device opened.
    fn decode(&self) -> Duration {
        match self {
            Ready::Height(_, input) => input.decode,
            Ready::Transfer(_) => Duration::ZERO,
        }
    }

    /// Runs it on the device and writes its files.
    fn run(self, baker: &mut Baker) -> Result<Ran> {
        match self {
            Ready::Height(job, input) => {
                let run = solve_height(baker, job, *input)?;
                Ok(Ran { read: Duration::ZERO, write: run.encode, gpu: run.heights.gpu, warnings: run.warnings() })
            }
            Ready::Transfer(plan) => {
                let run = run_transfer(baker, plan)?;
                let b = &run.baked;
                let warnings = match b.missed + b.partly_missed {
                    0 => Vec::new(),
                    _ => vec![format!("{} texel(s) missed the high mesh entirely, {} partly: widen the ray distances or give a cage", b.missed, b.partly_missed)],
                };
                Ok(Ran { read: run.read, write: run.write, gpu: b.times.rays_gpu, warnings })
            }
        }
    }
}

/// Runs the height jobs and the transfers in order, each as its command does, recording each in
/// the cache. A height job's input is read and checked first, so a map that cannot be read opens
/// no device; the device opens for the first job that needs it where no bake opened it. A device
/// without ray queries fails the batch, as a missing device does.
fn run_in_order(
    baker_slot: &mut Option<Baker>,
    options: &BakerOptions,
    root: &Path,
    pending: Vec<PendingInOrder<'_>>,
    stopped: &dyn Fn() -> bool,
    emit: &mut dyn FnMut(JobReport),
) -> Result<()> {
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    for p in pending {
        if stopped() {
            break;
        }
        let t = Instant::now();
        let ready = match p.task.read() {
            Ok(ready) => ready,
            Err(e) => {
                emit(JobReport { decode_ms: ms(t.elapsed()), ..failed(p.sj, None, &p.reason, e) });
                continue;
            }
        };
        let decode = ready.decode();
        if baker_slot.is_none() {
            *baker_slot = Some(Baker::new(options)?);
        }
        let Some(baker) = baker_slot.as_mut() else { break };
        let t = Instant::now();
        let result = prepare_dirs(root, p.sj)
            .and_then(|()| ready.run(baker))
            .and_then(|ran| cache::record(root, p.sj, &p.input_fp, &p.key).map(|()| ran));
        let wall = t.elapsed();
        emit(match result {
            Ok(ran) => JobReport {
                decode_ms: ms(decode + ran.read),
                bake_ms: ms(wall.saturating_sub(ran.read + ran.write)),
                gpu_ms: ran.gpu.map(ms),
                encode_ms: ms(ran.write),
                warnings: ran.warnings,
                ..report(p.sj, None, Status::Baked, p.reason.clone())
            },
            Err(Error::NoDevice(m)) => return Err(Error::NoDevice(m)),
            Err(e) => JobReport { decode_ms: ms(decode), bake_ms: ms(wall), ..failed(p.sj, None, &p.reason, e) },
        });
    }
    Ok(())
}

/// Creates a job's output directories, refusing one that a symlink leads outside the output
/// root (templates cannot name such a path; a symlinked directory could lead there all the same).
fn prepare_dirs(root: &Path, sj: &SceneJob) -> Result<()> {
    for (path, name) in &sj.files {
        let Some(dir) = path.parent() else { continue };
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        if let (Ok(d), Ok(r)) = (dir.canonicalize(), root.canonicalize()) {
            if !d.starts_with(&r) {
                return Err(Error::Usage(format!("{name}: resolves outside the output root {} (through a symlink); refused", r.display())));
            }
        }
    }
    Ok(())
}
