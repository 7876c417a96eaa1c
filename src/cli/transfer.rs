//! `bumpbake transfer`: a detailed mesh's normals baked into a low mesh's UV layout by ray
//! queries (docs/transfer.md).

use super::args::DeviceArgs;
use super::check_validation;
use crate::job::{resolve_transfer, run_transfer, TransferSpec};
use crate::{Baker, Error};
use clap::Args;
use std::path::PathBuf;
use std::time::Instant;

/// Options of `bumpbake transfer`.
#[derive(Debug, Args)]
#[command(after_help = "Each texel's ray starts --ray-front in front of the low surface (or on the --cage) and runs to it and \
--ray-back past it; the first hit on the high mesh gives the normal. Texels whose rays miss keep the low mesh's normal and \
are counted (--misses shows them). Needs a device with ray queries (VK_KHR_ray_query); see docs/transfer.md.\n\
Exit codes: 0 success, 1 runtime or I/O error (a bad mesh file), 2 usage error (every ray missed, meshes apart), \
3 no Vulkan loader or device, or no device with ray queries.")]
pub struct TransferArgs {
    /// The low mesh, with UVs (.obj, .gltf, .glb or .ply): its layout is the map's.
    low: PathBuf,

    /// The high mesh (.ply, .obj, .gltf or .glb; no UVs needed); or give its parts with --high.
    #[arg(id = "high_mesh", value_name = "HIGH")]
    high: Option<PathBuf>,

    #[command(flatten)]
    spec: TransferSpec,

    /// Print the summary as JSON on stdout.
    #[arg(long)]
    json: bool,

    /// Print each stage's wall time, the acceleration structures' sizes and the peak resident
    /// memory on stderr.
    #[arg(long)]
    timings: bool,

    #[command(flatten)]
    device: DeviceArgs,
}

/// Resolves the flags, bakes, writes, and says what it did.
pub fn run(args: TransferArgs) -> Result<(), Error> {
    let plan = resolve_transfer(&args.spec, args.low.clone(), args.high.clone(), &crate::job::Origin::Flags)?;
    let t = Instant::now();
    let mut baker = Baker::new(&args.device.options(None))?;
    let t_device = t.elapsed();
    let t = Instant::now();
    let result = run_transfer(&mut baker, &plan);
    let total = t.elapsed();
    check_validation(&baker)?;
    let run = result?;
    let b = &run.baked;
    // f32's own shortest form: 0.05, not 0.05000000074505806.
    let short = |v: f32| format!("{v}");
    if args.json {
        let mut json = run.json(&plan);
        json["device"] = baker.device().label().into();
        println!("{}", serde_json::to_string_pretty(&json).unwrap_or_default());
    } else {
        let distances = match &plan.cage {
            Some(c) => format!("rays from the cage {} and --ray-back {}", c.display(), short(run.job.back)),
            None => format!("--ray-front {} --ray-back {}", short(run.job.front), short(run.job.back)),
        };
        println!(
            "{}: {}x{}, {} space, {} sample(s), {distances}; {} texels covered, {} missed entirely, {} partly, {} padded",
            plan.files.outputs.iter().map(|o| o.name.as_str()).collect::<Vec<_>>().join(", "),
            plan.size[0],
            plan.size[1],
            if run.job.object_space { "object" } else { "tangent" },
            run.job.samples,
            b.covered,
            b.missed,
            b.partly_missed,
            b.padded
        );
        if let Some(h) = &plan.height {
            if crate::io::OutputFormat::from_path(h) == Some(crate::io::OutputFormat::Png) {
                println!("{}: hit distance over [-{}, {}] (0 to 1)", h.display(), short(run.job.back), short(run.job.front));
            }
        }
        if let (Some(p), Some(k)) = (&plan.carried.curvature, run.curvature_range) {
            if crate::io::OutputFormat::from_path(p) == Some(crate::io::OutputFormat::Png) {
                println!("{}: mean curvature over [-{}, {}] 1/units (0 to 1)", p.display(), short(k as f32), short(k as f32));
            }
        }
        if let Some(m) = run.job.maps {
            let mut made = Vec::new();
            if let Some(p) = &plan.ao {
                made.push(format!("{} (--ao-distance {})", p.display(), short(m.ao_distance)));
            }
            if let Some(p) = &plan.bent_normals {
                made.push(p.display().to_string());
            }
            if let Some(p) = &plan.thickness {
                let png = crate::io::OutputFormat::from_path(p) == Some(crate::io::OutputFormat::Png);
                let over = if png { format!(", over [0, {}]", short(m.thickness_distance)) } else { String::new() };
                made.push(format!("{} (--thickness-distance {}{over})", p.display(), short(m.thickness_distance)));
            }
            // Maps made only for the packs.
            if m.ao && plan.ao.is_none() && plan.bent_normals.is_none() {
                made.push(format!("the packs' AO (--ao-distance {})", short(m.ao_distance)));
            }
            if m.thickness && plan.thickness.is_none() {
                made.push(format!("the packs' thickness (--thickness-distance {}, over [0, {0}])", short(m.thickness_distance)));
            }
            println!("{}: {} ray(s) a texel, {} in all", made.join(", "), m.rays, b.map_rays);
        }
    }
    for w in run.warnings() {
        eprintln!("bumpbake: warning: {w}");
    }
    if b.missed > 0 && plan.misses.is_none() {
        eprintln!(
            "bumpbake: warning: {} texel(s) kept the low normal (no hit): widen --ray-front/--ray-back, or see them with --misses M.png",
            b.missed
        );
    }
    if args.timings {
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        let mib = |v: u64| v as f64 / (1 << 20) as f64;
        eprintln!("device:   {}", baker.device().label());
        eprintln!("meshes:   {} low, {} high triangles", run.triangles[0], run.triangles[1]);
        eprintln!("vulkan:   {:9.3} ms (instance and device)", ms(t_device));
        eprintln!("read:     {:9.3} ms (meshes)", ms(run.read));
        eprintln!(
            "build:    {:9.3} ms (acceleration structures: high {:.1} MiB as kept, {:.1} as built)",
            ms(b.times.build),
            mib(b.high_build.compacted_bytes),
            mib(b.high_build.built_bytes)
        );
        let gpu = b.times.rays_gpu.map_or(String::from("no timestamps"), |g| format!("{:.3} ms GPU", ms(g)));
        let rate = b.times.rays_gpu.unwrap_or(b.times.rays).as_secs_f64();
        let all = b.rays + b.map_rays * run.job.maps.map_or(0, |m| m.ao as u64 + m.thickness as u64);
        let maps = if b.map_rays > 0 { format!(" ({} for the normals, the rest for the maps)", b.rays) } else { String::new() };
        eprintln!("rays:     {:9.3} ms ({gpu}), {all} rays{maps}, {:.2} M rays/s", ms(b.times.rays), all as f64 / rate.max(1e-9) / 1e6);
        eprintln!("padding:  {:9.3} ms", ms(b.times.padding));
        eprintln!("write:    {:9.3} ms", ms(run.write));
        eprintln!("total:    {:9.3} ms", ms(total));
        if let Some(kib) = super::height::peak_rss_kib() {
            eprintln!("peak RSS: {:.1} MiB", kib as f64 / 1024.0);
        }
    }
    Ok(())
}
