//! Running a scene: plan every job (skip what is up to date), then bake the rest on one device
//! while a decoder thread reads the next input and an encoder thread writes the previous outputs.

use super::cache::{self, Freshness};
use super::scene::{Job, OutputKind, Scene};
use crate::bake::{file_sinks, packing_for, pipeline_label, Baker, BakerOptions, FileOutput};
use crate::error::{Error, Result};
use crate::field::HeightField;
use crate::io::{self, AtomicFile, OutputFormat};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::path::Path;
use std::sync::mpsc;
use std::time::Instant;

/// A fixed subset of a scene's jobs: shard `index` of the scene split into `count` shards
/// balanced by work (see [`super::shards`]).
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
}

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
    /// [`STREAM_ABOVE_TEXELS`]); its encode time is then inside `bake_ms`.
    #[serde(default)]
    pub streamed: bool,
    /// What went right but deserves a look (a mesh job's overlapping islands, say).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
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
}

impl BatchReport {
    /// How many jobs ended with `status`.
    pub fn count(&self, status: Status) -> usize {
        self.jobs.iter().filter(|j| j.status == status).count()
    }
}

fn report(job: &Job, status: Status, reason: String) -> JobReport {
    JobReport {
        index: job.index,
        input: job.input_display.clone(),
        outputs: job.outputs.iter().map(|o| o.relative.display().to_string()).collect(),
        status,
        reason,
        error: None,
        decode_ms: 0.0,
        bake_ms: 0.0,
        gpu_ms: None,
        encode_ms: 0.0,
        streamed: false,
        warnings: Vec::new(),
    }
}

fn failed(job: &Job, reason: &str, e: impl ToString) -> JobReport {
    JobReport { error: Some(e.to_string()), ..report(job, Status::Failed, reason.to_string()) }
}

struct Pending<'a> {
    job: &'a Job,
    input_fp: String,
    settings_fp: String,
    reason: String,
}

/// Runs (or with `dry_run` plans) a scene. `progress` hears each job as it ends, with the
/// count done and the total.
pub fn run(scene: &Scene, options: &BatchOptions, progress: &mut dyn FnMut(&JobReport, usize, usize)) -> Result<BatchReport> {
    let start = Instant::now();
    let mine: Vec<&Job> = match options.shard {
        None => scene.jobs.iter().collect(),
        Some(shard) => {
            let plan = super::shards::plan_shards(scene, shard.count);
            plan.shards[shard.index].jobs.iter().map(|&i| &scene.jobs[i]).collect()
        }
    };
    let total = mine.len();
    let mut done: Vec<JobReport> = Vec::new();
    let mut pending = Vec::new();
    let mut emit = |r: JobReport, done: &mut Vec<JobReport>| {
        progress(&r, done.len() + 1, total);
        done.push(r);
    };
    for job in mine {
        if let Some(problem) = &job.problem {
            emit(failed(job, "its input cannot be read", problem), &mut done);
            continue;
        }
        let input_fp = match cache::job_fingerprint(job) {
            Ok(fp) => fp,
            Err(e) => {
                emit(failed(job, "its input cannot be read", e), &mut done);
                continue;
            }
        };
        let settings_fp = cache::settings_fingerprint(job);
        let freshness = cache::check(&scene.output_root, job, &input_fp, &settings_fp);
        match (freshness, options.force) {
            (Freshness::UpToDate, false) => emit(report(job, Status::Skipped, "up to date".into()), &mut done),
            (Freshness::UpToDate, true) => pending.push(Pending { job, input_fp, settings_fp, reason: "--force".into() }),
            (Freshness::Stale(reason), _) => pending.push(Pending { job, input_fp, settings_fp, reason }),
        }
    }
    let variants: BTreeSet<String> = pending
        .iter()
        .filter_map(|p| match &p.job.mesh {
            None => pipeline_label(&p.job.settings, p.job.bake_outputs()),
            // A mesh job's core bake: gradients, and tangent-space normals for that space.
            Some(m) => {
                let object = m.job.object_space;
                let settings = if object { crate::BakeSettings { scale: crate::Scale::strength(1.0), ..p.job.settings } } else { p.job.settings };
                pipeline_label(&settings, crate::Outputs { normals: !object, derivatives: true })
                    .map(|l| format!("{l} + mesh {}", if object { "object" } else { "tangent" }))
            }
        })
        .collect();

    let mut device = None;
    let mut validation = Vec::new();
    if options.dry_run {
        for p in pending {
            emit(report(p.job, Status::Baked, format!("would bake: {}", p.reason)), &mut done);
        }
    } else if !pending.is_empty() {
        // The device opens when the first map has decoded: a batch whose only pending jobs
        // fail to decode does no GPU work at all.
        let mut baker: Option<Baker> = None;
        bake_all(&mut baker, &options.baker, scene, pending, &mut |r| emit(r, &mut done))?;
        if let Some(baker) = &baker {
            device = Some(format!("{} ({})", baker.device().name, baker.device().device_type));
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
    })
}

/// What the bake hands the encoder.
/// Maps beyond this many texels (4096²) bake streamed, one at a time, from file to file, so a
/// scene may hold maps of any size; smaller ones are held in memory and overlap each other.
pub const STREAM_ABOVE_TEXELS: u64 = 1 << 24;

/// A job's decoded input: whole, or a source to stream, or whole with its mesh.
enum Decoded {
    Field(HeightField),
    Stream(Box<dyn io::HeightRows>),
    Mesh(HeightField, Box<io::LoadedMesh>),
}

struct Encoded<'a> {
    pending: Pending<'a>,
    baked: crate::bake::Baked,
    preview: Option<crate::bake::Preview>,
    report: JobReport,
}

fn bake_all<'a>(
    baker_slot: &mut Option<Baker>,
    baker_options: &BakerOptions,
    scene: &Scene,
    pending: Vec<Pending<'a>>,
    emit: &mut dyn FnMut(JobReport),
) -> Result<()> {
    let mut device_error = None;
    // Bounded channels: at most two decoded maps wait for the GPU, two baked ones for the encoder.
    let (decoded_tx, decoded_rx) = mpsc::sync_channel::<(Pending<'a>, Result<Decoded>, f64)>(2);
    let (baked_tx, baked_rx) = mpsc::sync_channel::<Encoded<'a>>(2);
    let (done_tx, done_rx) = mpsc::channel::<JobReport>();
    let root = scene.output_root.clone();
    std::thread::scope(|scope| {
        scope.spawn(move || {
            for p in pending {
                let t = Instant::now();
                let field = decode(p.job);
                if decoded_tx.send((p, field, t.elapsed().as_secs_f64() * 1e3)).is_err() {
                    return;
                }
            }
        });
        let encoder_done = done_tx.clone();
        scope.spawn(move || {
            for e in baked_rx {
                let t = Instant::now();
                let mut report = e.report;
                match write_outputs(&root, &e.pending, &e.baked, e.preview.as_ref()).and_then(|()| {
                    cache::record(&root, e.pending.job, &e.pending.input_fp, &e.pending.settings_fp)
                }) {
                    Ok(()) => report.status = Status::Baked,
                    Err(err) => {
                        report.status = Status::Failed;
                        report.error = Some(err.to_string());
                    }
                }
                report.encode_ms = t.elapsed().as_secs_f64() * 1e3;
                let _ = encoder_done.send(report);
            }
        });
        for (p, field, decode_ms) in decoded_rx {
            let mut r = report(p.job, Status::Baked, p.reason.clone());
            r.decode_ms = decode_ms;
            let decoded = match field {
                Ok(d) => d,
                Err(e) => {
                    let _ = done_tx.send(JobReport { decode_ms, ..failed(p.job, &p.reason, e) });
                    continue;
                }
            };
            if baker_slot.is_none() {
                match Baker::new(baker_options) {
                    Ok(b) => *baker_slot = Some(b),
                    // Without a device nothing can bake: the batch's failure, not a job's.
                    Err(e) => {
                        device_error = Some(e);
                        break;
                    }
                }
            }
            let Some(baker) = baker_slot.as_mut() else { break };
            let t = Instant::now();
            let (field, mesh) = match decoded {
                Decoded::Field(f) => (f, None),
                Decoded::Mesh(f, m) => (f, Some(m)),
                Decoded::Stream(mut rows) => {
                    let streamed = stream_job(baker, &scene.output_root, &p, rows.as_mut());
                    r.bake_ms = t.elapsed().as_secs_f64() * 1e3;
                    let _ = done_tx.send(match streamed {
                        Ok(stats) => JobReport { gpu_ms: stats.dispatch_gpu.map(|d| d.as_secs_f64() * 1e3), streamed: true, ..r },
                        Err(e) => JobReport { decode_ms, bake_ms: r.bake_ms, streamed: true, ..failed(p.job, &p.reason, e) },
                    });
                    for finished in done_rx.try_iter() {
                        emit(finished);
                    }
                    continue;
                }
            };
            let outcome = bake_whole(baker, p.job, &field, mesh.as_deref());
            r.bake_ms = t.elapsed().as_secs_f64() * 1e3;
            match outcome {
                Ok(done) => {
                    r.gpu_ms = done.gpu_ms;
                    r.warnings = done.warnings;
                    if baked_tx.send(Encoded { pending: p, baked: done.baked, preview: done.preview, report: r }).is_err() {
                        break;
                    }
                }
                Err(e) => {
                    let _ = done_tx.send(JobReport { decode_ms, bake_ms: r.bake_ms, ..failed(p.job, &p.reason, e) });
                }
            }
            for finished in done_rx.try_iter() {
                emit(finished);
            }
        }
        drop(baked_tx);
        drop(done_tx);
    });
    for finished in done_rx.try_iter() {
        emit(finished);
    }
    device_error.map_or(Ok(()), Err)
}

/// A job baked in memory: what the encoder writes, and the report's GPU time and warnings.
struct Whole {
    baked: crate::bake::Baked,
    preview: Option<crate::bake::Preview>,
    gpu_ms: Option<f64>,
    warnings: Vec<String>,
}

/// Bakes a job held in memory, through its mesh where it has one, with its preview.
fn bake_whole(baker: &mut Baker, job: &Job, field: &HeightField, mesh: Option<&io::LoadedMesh>) -> Result<Whole> {
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    if let (Some(loaded), Some(m)) = (mesh, &job.mesh) {
        let baked = baker.bake_mesh(field, &job.settings, &loaded.mesh, &m.job)?;
        let preview = match &job.preview {
            Some(ps) => Some(baker.preview_mesh(&loaded.mesh, &baked.normals, m.job.object_space, &job.settings, ps, &crate::math::mesh::MeshView::default())?),
            None => None,
        };
        let gpu_ms = baked.times.raster_gpu.zip(baked.times.padding_gpu).map(|(a, b)| ms(a + b));
        let warnings = mesh_warnings(loaded, &baked);
        let baked = crate::bake::Baked { normals: Some(baked.normals), derivatives: None, stats: Default::default() };
        return Ok(Whole { baked, preview, gpu_ms, warnings });
    }
    let baked = baker.bake(field, &job.settings, job.bake_outputs())?;
    let preview = match (&job.preview, &baked.normals) {
        (Some(ps), Some(n)) => Some(baker.preview(n, ps)?),
        _ => None,
    };
    Ok(Whole { gpu_ms: baked.stats.dispatch_gpu.map(ms), baked, preview, warnings: Vec::new() })
}

/// What a mesh job's report warns about: dropped triangles and primitives, overlapping islands,
/// a map no triangle covers.
fn mesh_warnings(loaded: &io::LoadedMesh, m: &crate::bake::MeshBaked) -> Vec<String> {
    let mut w = Vec::new();
    if loaded.degenerate > 0 {
        w.push(format!("skipped {} degenerate triangle(s)", loaded.degenerate));
    }
    if loaded.skipped_primitives > 0 {
        w.push(format!("skipped {} primitive(s) that are not triangles", loaded.skipped_primitives));
    }
    if m.overlap_texels > 0 {
        w.push(format!("UV islands overlap: {} texel(s), {} triangle(s) lose texels", m.overlap_texels, m.overlapping_triangles));
    }
    if m.covered == 0 {
        w.push("no triangle covers a texel of the map".into());
    }
    w
}

/// Opens a job's input: a large streamable map (PNG, scan-line EXR) without a preview stays a
/// source for [`stream_job`]; everything else is decoded whole.
fn decode(job: &Job) -> Result<Decoded> {
    let mut rows = io::open_rows(&job.input, &job.decode, job.replace_nonfinite)?;
    let texels = rows.width() as u64 * rows.height() as u64;
    let preview = job.outputs.iter().any(|o| o.kind == OutputKind::Preview);
    if let Some(mesh) = &job.mesh {
        let loaded = io::load_mesh(&mesh.path)?;
        let field = match rows.take_field() {
            Some(field) => field,
            None if texels > crate::bake::MAX_TEXELS => {
                return Err(Error::TooLarge {
                    width: rows.width() as u64,
                    height: rows.height() as u64,
                    limit: format!("what a mesh job holds in memory ({} texels)", crate::bake::MAX_TEXELS),
                })
            }
            None => io::read_all(rows.as_mut())?,
        };
        return Ok(Decoded::Mesh(field, Box::new(loaded)));
    }
    if rows.streamed() && texels > STREAM_ABOVE_TEXELS && !preview {
        return Ok(Decoded::Stream(rows));
    }
    match rows.take_field() {
        Some(field) => Ok(Decoded::Field(field)),
        None if texels > crate::bake::MAX_TEXELS => Err(Error::TooLarge {
            width: rows.width() as u64,
            height: rows.height() as u64,
            limit: format!("what a job with a preview holds in memory ({} texels)", crate::bake::MAX_TEXELS),
        }),
        None => io::read_all(rows.as_mut()).map(Decoded::Field),
    }
}

/// Bakes a job streamed from its input to its output files (all renamed only when all
/// succeeded), then records it in the cache.
fn stream_job(baker: &mut Baker, root: &Path, p: &Pending<'_>, rows: &mut dyn io::HeightRows) -> Result<crate::BakeStats> {
    let (w, h) = (rows.width(), rows.height());
    let kinds: Vec<FileOutput> = p
        .job
        .outputs
        .iter()
        .map(|o| match o.kind {
            OutputKind::NormalExr => FileOutput::Normals(OutputFormat::Exr),
            OutputKind::NormalPng => FileOutput::Normals(OutputFormat::Png),
            OutputKind::Derivatives => FileOutput::Derivatives,
            OutputKind::Preview => unreachable!("jobs with a preview are decoded whole"),
        })
        .collect();
    let plan = baker.plan(w, h, &p.job.settings, p.job.bake_outputs())?.with_packing(packing_for(&kinds, &p.job.encode));
    let mut files = Vec::new();
    for o in &p.job.outputs {
        prepare_dir(root, o)?;
        files.push(AtomicFile::create(&o.path)?);
    }
    let sinks = file_sinks(files.iter_mut().zip(kinds.iter().copied()), w, h, &p.job.encode);
    let stats = baker.stream(rows, &plan, sinks)?;
    for f in files {
        f.commit()?;
    }
    cache::record(root, p.job, &p.input_fp, &p.settings_fp)?;
    Ok(stats)
}

/// Creates an output's directory, refusing one that a symlink leads outside the output root.
fn prepare_dir(root: &Path, o: &super::scene::JobOutput) -> Result<()> {
    if let Some(dir) = o.path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
            // Templates cannot name a path outside the root; a symlinked directory could lead
            // there all the same.
            let (real_dir, real_root) = (dir.canonicalize(), root.canonicalize());
            if let (Ok(d), Ok(r)) = (&real_dir, &real_root) {
                if !d.starts_with(r) {
                    return Err(Error::Usage(format!(
                        "{}: resolves outside the output root {} (through a symlink); refused",
                        o.relative.display(),
                        r.display()
                    )));
                }
            }
        }
    Ok(())
}

/// Writes every output of a job to temporary files, then renames them all: all or none.
fn write_outputs(root: &Path, p: &Pending<'_>, baked: &crate::bake::Baked, preview: Option<&crate::bake::Preview>) -> Result<()> {
    let mut files = Vec::new();
    for o in &p.job.outputs {
        prepare_dir(root, o)?;
        let mut file = AtomicFile::create(&o.path)?;
        let missing = || Error::Usage(format!("{}: the bake produced no data for it", o.relative.display()));
        match o.kind {
            OutputKind::NormalExr => io::write_normals(&mut file, baked.normals.as_ref().ok_or_else(missing)?, OutputFormat::Exr, &p.job.encode)?,
            OutputKind::NormalPng => io::write_normals(&mut file, baked.normals.as_ref().ok_or_else(missing)?, OutputFormat::Png, &p.job.encode)?,
            OutputKind::Derivatives => io::write_derivatives(&mut file, baked.derivatives.as_ref().ok_or_else(missing)?, p.job.encode.compression)?,
            OutputKind::Preview => {
                let image = preview.ok_or_else(missing)?;
                io::write_rgba_png(&mut file, image.width, image.height, &image.pixels)?;
            }
        }
        files.push(file);
    }
    for f in files {
        f.commit()?;
    }
    Ok(())
}

/// Shard reports merged: every job of the scene exactly once, and what is wrong with the set.
#[derive(Debug, Clone, Serialize)]
pub struct MergedReport {
    /// The merged batch (shard: none).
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
            problems.push(format!("job {i} ({}) is in no report", scene.jobs[i].input_display));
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
    };
    Ok(MergedReport { report, files: reports.into_iter().map(|(f, _)| f).collect(), problems })
}
