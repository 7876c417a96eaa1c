//! `bumpbake batch`: a scene's jobs, sharded for a farm, with reports and their merge.

use super::args::{DeviceArgs, TilingArgs};
use super::{fail_on_validation, write_file, write_json};
use crate::Error;
use clap::Args;
use std::path::{Path, PathBuf};

/// Options of `bumpbake batch`.
#[derive(Debug, Args)]
#[command(after_help = "Exit codes: 0 every job baked or up to date, 1 a job failed (the others still ran), \
2 a bad scene file or flag, 3 no Vulkan loader or device.")]
pub struct BatchArgs {
    /// The scene file (its keys: docs/scenes.md).
    scene: PathBuf,

    /// Print the plan (pipeline variants, which jobs run or are skipped and why); bake nothing.
    #[arg(long)]
    dry_run: bool,

    /// Re-bake every job, up to date or not.
    #[arg(long)]
    force: bool,

    /// Bake only shard I of N (0 ≤ I < N) of the scene split into N shards balanced by texels.
    #[arg(long, value_name = "I/N", conflicts_with = "shard_from_env")]
    shard: Option<crate::batch::Shard>,

    /// Take the shard from a farm's array-task environment (Slurm, OpenCue, or
    /// BUMPBAKE_SHARD_INDEX/COUNT; see docs/cluster.md).
    #[arg(long)]
    shard_from_env: bool,

    /// Print how the scene splits into N shards balanced by texels (with --json, as JSON); bake nothing.
    #[arg(long, value_name = "N", conflicts_with_all = ["shard", "shard_from_env", "merge_reports"])]
    plan_shards: Option<usize>,

    /// Merge the shard reports (*.json) in DIR into one report and exit status: 1 if a job
    /// failed, or a shard or a job is missing or reported twice.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["shard", "shard_from_env", "dry_run"])]
    merge_reports: Option<PathBuf>,

    /// Write a JSON report: per job its status, reason, stage times, outputs and error.
    /// `{shard}` in the path becomes the shard's index.
    #[arg(long, value_name = "REPORT.json")]
    json: Option<PathBuf>,

    /// No progress output (errors and the failure summary still go to stderr).
    #[arg(short, long)]
    quiet: bool,

    #[command(flatten)]
    device: DeviceArgs,

    #[command(flatten)]
    tiling: TilingArgs,
}

/// Runs, plans or merges a scene's batch.
pub fn run(args: BatchArgs) -> Result<(), Error> {
    use crate::batch::{self, BatchOptions, Scene, Status};
    use std::io::IsTerminal;
    let scene = Scene::load(&args.scene)?;
    if let Some(n) = args.plan_shards {
        return plan_shards(&scene, n, args.json.as_deref());
    }
    if let Some(dir) = &args.merge_reports {
        return merge_reports(&scene, dir, args.json.as_deref(), args.quiet);
    }
    let shard = if args.shard_from_env { Some(batch::Shard::from_env().map_err(Error::Usage)?) } else { args.shard };
    let json_path = args.json.as_ref().map(|p| {
        let index = shard.map(|s| s.index.to_string()).unwrap_or_else(|| "all".into());
        PathBuf::from(p.to_string_lossy().replace("{shard}", &index))
    });
    // The report's folder is made before any work, so a bake never ends in a report it cannot
    // write (shards running at once may all make it).
    if let Some(dir) = json_path.as_deref().and_then(Path::parent).filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io { path: dir.to_path_buf(), source: e })?;
    }
    let options = BatchOptions {
        dry_run: args.dry_run,
        force: args.force,
        shard,
        baker: args.device.options(Some(&args.tiling)),
        ..Default::default()
    };
    let bar = (!args.quiet && !args.dry_run && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(0);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {elapsed} {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    });
    let plain = !args.quiet && !args.dry_run && bar.is_none();
    let mut progress = |r: &batch::JobReport, done: usize, total: usize| {
        let what = match r.status {
            Status::Baked => "baked",
            Status::Skipped => "skipped",
            Status::Failed => "FAILED",
        };
        if let Some(bar) = &bar {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
            bar.set_message(format!("{what} {}", r.input));
        } else if plain {
            let detail = r.error.clone().unwrap_or_else(|| r.reason.clone());
            eprintln!("[{done}/{total}] {what} {} ({detail})", r.input);
        }
        if !args.quiet {
            for w in &r.warnings {
                eprintln!("bumpbake: warning: {}: {w}", r.input);
            }
        }
    };
    let report = batch::run(&scene, &options, &mut progress)?;
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    fail_on_validation(&report.validation)?;
    if args.dry_run {
        println!(
            "scene {}: {} job(s){}",
            report.scene,
            report.jobs.len(),
            match report.shard {
                Some(s) => format!(" in shard {}/{}", s.index, s.count),
                None => String::new(),
            }
        );
        println!("pipeline variants ({}):", report.variants.len());
        for v in &report.variants {
            println!("  {v}");
        }
        for note in &report.notes {
            println!("  note: {note}");
        }
        for j in &report.jobs {
            let action = match j.status {
                Status::Baked => "bake",
                Status::Skipped => "skip",
                Status::Failed => "fail",
            };
            let why = j.error.clone().unwrap_or_else(|| j.reason.trim_start_matches("would bake: ").to_string());
            println!("  {action:<4} {} -> {} ({why})", j.input, j.outputs.join(", "));
            if let Some(plan) = &j.plan {
                println!("       plan: {plan}");
            }
        }
    }
    if let Some(path) = &json_path {
        write_json(path, &report)?;
    }
    let failed: Vec<_> = report.jobs.iter().filter(|j| j.status == Status::Failed).collect();
    if !args.quiet {
        eprintln!(
            "bumpbake batch: {} {}, {} skipped, {} failed in {:.2} s",
            report.count(Status::Baked),
            if args.dry_run { "to bake" } else { "baked" },
            report.count(Status::Skipped),
            failed.len(),
            report.wall_ms / 1e3
        );
    }
    if failed.is_empty() {
        return Ok(());
    }
    for j in &failed {
        eprintln!("bumpbake: failed: {}: {}", j.input, j.error.as_deref().unwrap_or("unknown error"));
    }
    Err(Error::JobsFailed { count: failed.len() })
}

fn plan_shards(scene: &crate::batch::Scene, count: usize, json: Option<&Path>) -> Result<(), Error> {
    if count == 0 {
        return Err(Error::Usage("--plan-shards needs at least 1 shard".into()));
    }
    let plan = crate::batch::plan_shards(scene, count);
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&plan).map_err(|e| Error::Internal(e.to_string()))?;
        if path.as_os_str() == "-" {
            println!("{text}");
        } else {
            write_file(path, text.as_bytes())?;
        }
        return Ok(());
    }
    println!("{} job(s) in {} shard(s), balanced by texels:", scene.jobs.len(), plan.count);
    for s in &plan.shards {
        println!("  shard {}/{}: {} job(s), {} texels", s.index, plan.count, s.jobs.len(), s.texels);
    }
    Ok(())
}

fn merge_reports(scene: &crate::batch::Scene, dir: &Path, json: Option<&Path>, quiet: bool) -> Result<(), Error> {
    use crate::batch::Status;
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::Io { path: dir.to_path_buf(), source: e })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    if let Some(out) = json {
        // The merged report may be written into the same directory: never read it back.
        files.retain(|f| f.canonicalize().ok() != out.canonicalize().ok());
    }
    let merged = crate::batch::merge_reports(scene, &files)?;
    if let Some(path) = json {
        write_json(path, &merged)?;
    }
    let r = &merged.report;
    let failed: Vec<_> = r.jobs.iter().filter(|j| j.status == Status::Failed).collect();
    if !quiet {
        eprintln!(
            "bumpbake batch: merged {} report(s): {} baked, {} skipped, {} failed of {} job(s)",
            merged.files.len(),
            r.count(Status::Baked),
            r.count(Status::Skipped),
            failed.len(),
            scene.jobs.len()
        );
    }
    for p in &merged.problems {
        eprintln!("bumpbake: merge: {p}");
    }
    for j in &failed {
        eprintln!("bumpbake: failed: {}: {}", j.input, j.error.as_deref().unwrap_or("unknown error"));
    }
    if !merged.problems.is_empty() {
        return Err(Error::IncompleteReports { problems: merged.problems.len() });
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Error::JobsFailed { count: failed.len() })
    }
}
