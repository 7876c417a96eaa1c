//! `bumpbake bake`: one job from flags.

use super::args::{DeviceArgs, TilingArgs};
use super::check_validation;
use crate::job::{open, resolve, run_job, JobPlan, JobRun, JobSpec, Origin};
use crate::{Baker, Error};
use clap::Args;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Options of `bumpbake bake`.
#[derive(Debug, Args)]
#[command(after_help = "Conventions: +X right, +Y up (OpenGL; --green down for DirectX), white is high. \
EXR: R,G,B = normal components in [-1,1]. PNG: round((n*0.5+0.5)*max). \
Derivatives EXR: channels B_u, B_v (f32). Every setting is also a scene key (its name with _ for -).\n\
Exit codes: 0 success, 1 runtime or I/O error, 2 usage error, 3 no Vulkan loader or device.")]
pub struct BakeArgs {
    /// Height map: PNG, TIFF, JPEG (8/16-bit, gray or colour) or OpenEXR (float).
    height: PathBuf,

    #[command(flatten)]
    spec: JobSpec,

    /// Print each stage's wall time (GPU time from timestamp queries) on stderr.
    #[arg(long)]
    timings: bool,

    #[command(flatten)]
    device: DeviceArgs,

    #[command(flatten)]
    tiling: TilingArgs,
}

/// Resolves the flags into a job, runs it, and says what deserves a look.
pub fn run(args: BakeArgs) -> Result<(), Error> {
    // Everything a user can get wrong is checked before any work.
    let job = resolve(&args.spec, args.height.clone(), args.height.display().to_string(), &Origin::Flags)?;
    let plan = JobPlan::new(&job)?;
    let t = Instant::now();
    let opened = open(&job, &plan, false)?;
    let t_open = t.elapsed();
    let t = Instant::now();
    let mut baker = Baker::new(&args.device.options(Some(&args.tiling)))?;
    let t_device = t.elapsed();
    let t = Instant::now();
    let result = run_job(&mut baker, &job, &plan, opened);
    let t_run = t.elapsed();
    check_validation(&baker)?;
    let run = result?;
    // As `batch` prints them: the input, then the warning (a mesh's name its own).
    for w in &run.warnings {
        eprintln!("bumpbake: warning: {}: {w}", job.input_name);
    }
    if args.timings {
        print_timings(&baker, &plan, &run, [t_open, t_device, t_run], job.outputs.len());
    }
    Ok(())
}

/// `--timings`: the plan's passes, then each stage's time.
fn print_timings(baker: &Baker, plan: &JobPlan, run: &JobRun, [open, device, total]: [Duration; 3], outputs: usize) {
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let (w, h) = (run.width, run.height);
    let mpx = w as f64 * h as f64 / 1e6;
    eprintln!("device:   {}", baker.device().label());
    eprintln!("plan:     {plan}");
    if let Some(m) = &run.mesh {
        let tangents = if m.generated_tangents { " (MikkTSpace tangents)" } else { "" };
        eprintln!("map:      {w}x{h}, {} triangle(s){tangents}, {} texel(s) covered, {} padded", m.triangles, m.covered, m.padded);
        eprintln!("open:     {:9.3} ms (mesh: read, check, tangents; the map, whole)", ms(open));
        eprintln!("vulkan:   {:9.3} ms", ms(device));
        eprintln!("core:     {:9.3} ms (the core bake's gradients)", ms(m.times.core));
        match (m.times.raster_gpu, m.times.padding_gpu) {
            (Some(r), Some(p)) => eprintln!(
                "passes:   {:9.3} ms ({:.3} ms GPU raster and shade, {:.3} ms finding the rings, {:.3} ms GPU padding)",
                ms(m.times.passes),
                ms(r),
                ms(m.times.rings),
                ms(p)
            ),
            _ => eprintln!("passes:   {:9.3} ms (raster, shade, padding; no timestamps)", ms(m.times.passes)),
        }
        eprintln!("encode:   {:9.3} ms", ms(run.encode));
        eprintln!("preview:  {:9.3} ms", ms(run.preview));
        return;
    }
    let s = &run.stats;
    let buffers: Vec<String> = run.buffers.iter().map(|b| format!("{} {} bytes", b.role.name(), b.bytes)).collect();
    eprintln!("buffers:  {} per submission slot", buffers.join(", "));
    let streamed = if run.streamed { "streamed" } else { "decoded whole" };
    eprintln!("map:      {w}x{h} ({mpx:.3} Mpx, {streamed}), {} tile(s), kernel {}", s.tiles, plan.core.kernel);
    eprintln!("open:     {:9.3} ms (input header{})", ms(open), if run.streamed { "" } else { " and whole decode" });
    eprintln!("vulkan:   {:9.3} ms (instance and device, once per process)", ms(device));
    eprintln!("scan:     {:9.3} ms (float input: largest |h|, finiteness)", ms(s.scan));
    let cache = if baker.pipeline_cache_loaded() { "pipeline cache loaded" } else { "no pipeline cache yet" };
    eprintln!("setup:    {:9.3} ms (pipeline, buffers; {cache})", ms(s.setup));
    eprintln!("upload:   {:9.3} ms (gather tiles with halos)", ms(s.upload));
    match s.dispatch_gpu {
        Some(gpu) => eprintln!(
            "dispatch: {:9.3} ms GPU (timestamps), {:.3} ms waited, {:.1} Mpx/s GPU{}",
            ms(gpu),
            ms(s.dispatch_wall),
            mpx / gpu.as_secs_f64().max(1e-9),
            if plan.passes.iter().any(|p| matches!(p, crate::job::Pass::Mips(_))) { " (the bands' mips and encodes included)" } else { "" }
        ),
        None => eprintln!("dispatch: {:9.3} ms waited (device has no timestamps)", ms(s.dispatch_wall)),
    }
    eprintln!("readback: {:9.3} ms", ms(s.readback));
    if !s.chain_top.is_zero() {
        eprintln!("mips:     {:9.3} ms (the levels made after every band, and their encodes)", ms(s.chain_top));
    }
    eprintln!(
        "waits:    {:9.3} ms for the decoder, {:.3} ms for the encoders, {:.3} ms encoding after the last band",
        ms(s.decode_wait),
        ms(s.encode_wait),
        ms(s.encode_tail)
    );
    eprintln!(
        "total:    {:9.3} ms decode + bake + encode ({outputs} output(s), overlapped), {:.1} Mpx/s",
        ms(total),
        mpx / total.as_secs_f64().max(1e-9)
    );
    if plan.whole {
        eprintln!("preview:  {:9.3} ms", ms(run.preview));
    }
    if plan.passes.iter().any(|p| matches!(p, crate::job::Pass::Ao(..) | crate::job::Pass::Curvature)) {
        let gpu = run.surface_maps_gpu.map(|g| format!(", {:.3} ms GPU (timestamps)", ms(g))).unwrap_or_default();
        eprintln!("ao/curv:  {:9.3} ms (upload, dispatch, readback{gpu})", ms(run.surface_maps));
    }
}
