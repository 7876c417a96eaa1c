//! `bumpbake height`: the height whose bake is closest to a normal map.

use super::args::DeviceArgs;
use super::check_validation;
use crate::job::{resolve_height, run_height, HeightFormat, HeightSpec};
use crate::{Baker, Error};
use clap::Args;
use std::path::PathBuf;
use std::time::Instant;

/// Options of `bumpbake height`.
#[derive(Debug, Args)]
#[command(after_help = "The inverse of `bumpbake bake`: `bake HEIGHT.exr` with the same --kernel, --strength and --wrap gives \
back the input's normals as closely as least squares allows (for a PNG, --strength S times the range printed).\n\
Exit codes: 0 success, 1 runtime or I/O error (a bad input file), 2 usage error, 3 no Vulkan loader or device.")]
pub struct HeightArgs {
    /// Tangent-space normal map: PNG or TIFF (8/16-bit RGB) or OpenEXR (R, G, B).
    normals: PathBuf,

    #[command(flatten)]
    spec: HeightSpec,

    /// Print each stage's wall time, the solve's iterations and the peak resident memory on
    /// stderr.
    #[arg(long)]
    timings: bool,

    #[command(flatten)]
    device: DeviceArgs,
}

/// Resolves the flags, solves, writes, and says how to bake a PNG back.
pub fn run(args: HeightArgs) -> Result<(), Error> {
    let job = resolve_height(&args.spec, args.normals.clone(), &crate::job::Origin::Flags)?;
    let t = Instant::now();
    let mut baker = Baker::new(&args.device.options(None))?;
    let t_device = t.elapsed();
    let t = Instant::now();
    let result = run_height(&mut baker, &job);
    let total = t.elapsed();
    check_validation(&baker)?;
    let run = result?;
    let h = &run.heights;
    for (path, format) in &job.outputs {
        if *format == HeightFormat::Png {
            println!(
                "{}: heights over their range {}; bake it back with --strength {}",
                path.display(),
                crate::vocab::shortest(h.range as f32 as f64),
                crate::vocab::shortest((job.scale.x * h.range) as f32 as f64)
            );
        }
    }
    for warning in run.warnings() {
        eprintln!("bumpbake: warning: {}: {warning}", job.input.display());
    }
    if args.timings {
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        let mpx = h.width as f64 * h.height as f64 / 1e6;
        eprintln!("device:   {}", baker.device().label());
        eprintln!("map:      {}x{} ({mpx:.3} Mpx), kernel {}, wrap {},{}", h.width, h.height, job.kernel, job.wraps[0], job.wraps[1]);
        eprintln!("vulkan:   {:9.3} ms (instance and device)", ms(t_device));
        eprintln!("decode:   {:9.3} ms (normal map{})", ms(run.decode), if job.mask.is_some() { " and mask" } else { "" });
        eprintln!("setup:    {:9.3} ms (pipelines, {} bytes of buffers, uploads)", ms(h.setup), h.device_bytes);
        let gpu = h.gpu.map_or(String::from("no timestamps"), |g| format!("{:.3} ms GPU", ms(g)));
        let how = match h.relative_residual {
            Some(r) => format!("{} iterations to a relative residual of {r:.1e} (tolerance {:.0e})", h.iterations, job.tolerance),
            None => String::from("direct, no iterations"),
        };
        eprintln!("solve:    {:9.3} ms ({gpu}), {} solver, {how}, {:.1} ms/Mpx", ms(h.solve), h.solver, ms(h.solve) / mpx);
        eprintln!(
            "residual: {:9.3} ms (the heights baked back): mean {:.4}°, p99 {:.4}°, max {:.4}°",
            ms(run.rebake),
            run.residual.mean,
            run.residual.p99,
            run.residual.max
        );
        eprintln!("encode:   {:9.3} ms", ms(run.encode));
        eprintln!("total:    {:9.3} ms", ms(total));
        if let Some(kib) = peak_rss_kib() {
            eprintln!("memory:   {:9.1} MiB peak (resident set's high-water mark, VmHWM)", kib as f64 / 1024.0);
        }
    }
    Ok(())
}

/// The process's peak resident set, in KiB, where the kernel says (Linux's /proc).
pub(super) fn peak_rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}
