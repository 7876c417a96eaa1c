//! `bumpbake report`: error against run time for every kernel and precision, or the stability
//! suite.

use super::args::DeviceArgs;
use super::provenance::{to_json, Provenance};
use super::{check_validation, write_file, write_json};
use crate::{Baker, Error};
use clap::Args;
use std::path::PathBuf;

/// Options of `bumpbake report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Directory for report.csv, report.json, report.md and report.svg (or stress.json and
    /// stress.md).
    #[arg(long, default_value = "report", value_name = "DIR")]
    out: PathBuf,

    /// Run the numerical stability suite instead; exit 1 if any check fails.
    #[arg(long)]
    stress: bool,

    /// Side of the analytic fields, texels (sinusoids whose wavelength divides it are used).
    #[arg(long, default_value = "256", value_name = "N")]
    size: u32,

    /// Side of the map the timings bake, texels.
    #[arg(long, default_value = "1024", value_name = "N")]
    timing_size: u32,

    /// Timing repeats per kernel and precision (the median is reported).
    #[arg(long, default_value = "5", value_name = "N")]
    repeats: usize,

    #[command(flatten)]
    device: DeviceArgs,
}

/// Runs the report or the stress suite and writes its files.
pub fn run(args: ReportArgs) -> Result<(), Error> {
    use super::chart;
    use crate::report::{self, stress, ReportOptions};
    if args.size < 8 || args.timing_size < 8 || args.repeats == 0 {
        return Err(Error::Usage("--size and --timing-size must be at least 8, --repeats at least 1".into()));
    }
    std::fs::create_dir_all(&args.out).map_err(|e| Error::Io { path: args.out.clone(), source: e })?;
    let mut baker = Baker::new(&args.device.options(None))?;
    let progress = |what: &str| eprintln!("bumpbake report: {what}");
    if args.stress {
        let rows = stress::run(&mut baker, progress)?;
        let refused = stress::nonfinite_is_refused(&mut baker);
        let table = stress::table(&rows, refused);
        print!("{table}");
        let provenance = Provenance::now(&baker.device().label());
        write_json(&args.out.join("stress.json"), &provenance.stamp(to_json("stress.json", &rows)?))?;
        write_file(&args.out.join("stress.md"), format!("{}```text\n{table}```\n", provenance.line()).as_bytes())?;
        if !refused || rows.iter().any(|r| !r.passed()) {
            return Err(Error::StressFailed);
        }
        return check_validation(&baker);
    }
    let options = ReportOptions { size: args.size, timing_size: args.timing_size, repeats: args.repeats };
    let result = report::accuracy::run(&mut baker, &options, progress)?;
    let textures = report::textures::run(&mut baker, args.size, args.timing_size, args.repeats, progress)?;
    let integration = report::integration::run(&mut baker, args.size, progress)?;
    let surface_maps = report::surface_maps::run(&mut baker, args.size, progress)?;
    let summary = result.summary();
    println!(
        "device: {}; fields {}x{}, timings on {}x{} (median of {})",
        result.device, result.size, result.size, result.timing_size, result.timing_size, result.repeats
    );
    println!(
        "{:<7} {:<9} {:<8} {:>12} {:>12} {:>12} {:>11} {:>11}  pareto (all, sin32)",
        "input", "kernel", "output", "rms° all", "rms° sin32", "max° sin32", "GPU ms/Mpx", "wall ms/Mpx"
    );
    for r in &summary {
        println!(
            "{:<7} {:<9} {:<8} {:>12.4} {:>12.4} {:>12.4} {:>11} {:>11.2}  {}",
            r.depth,
            r.kernel,
            r.precision,
            r.rms_all,
            r.rms_sin32,
            r.max_sin32,
            r.gpu_ms_per_mpx.map(|v| format!("{v:.2}")).unwrap_or_else(|| "-".into()),
            r.wall_ms_per_mpx,
            match (r.pareto_all, r.pareto_sin32) {
                (true, true) => "all sin32",
                (true, false) => "all",
                (false, true) => "    sin32",
                (false, false) => "",
            }
        );
    }
    println!("\ncompressed textures (16-bit input, Sobel; BC5 decoded by bcdec_rs, z rebuilt):");
    print!("{}", report::textures::table(&textures, &result));
    let title = format!("bumpbake: angle error against wall time, {} ({}x{} fields)", result.device, result.size, result.size);
    let svg = chart::svg(&summary, &title).map_err(Error::Internal)?;
    let provenance = Provenance::now(&result.device);
    println!("\nheight from normals ({0}x{0} closed-form surfaces, f32 normals baked by bumpbake):", args.size);
    print!("{}", report::integration::table(&integration));
    println!("\nAO and curvature ({0}x{0} closed-form surfaces):", args.size);
    print!("{}", report::surface_maps::table(&surface_maps));
    let json = serde_json::json!({ "report": result, "summary": summary, "textures": textures, "integration": integration, "surface_maps": surface_maps });
    let markdown = format!(
        "{}Fields of {}², timings on {}² (median of {}). RMS / max angle to the exact normals on the sinusoid `{}`, in degrees:\n\n{}\nCompressed textures, mean angle in degrees:\n\n{}\nHeight from normals, {}² closed-form surfaces (periodic for repeat), f32 normals baked by bumpbake, integrated back:\n\n{}\nAO and curvature, {}² closed-form periodic surfaces. {}",
        provenance.line(),
        result.size,
        result.timing_size,
        result.repeats,
        report::markdown::SINUSOID,
        report::markdown::sinusoid(&result),
        report::markdown::textures(&textures, &result),
        args.size,
        report::integration::table(&integration),
        args.size,
        report::surface_maps::table(&surface_maps)
    );
    write_file(&args.out.join("report.csv"), result.to_csv().as_bytes())?;
    write_json(&args.out.join("report.json"), &provenance.stamp(json))?;
    write_file(&args.out.join("report.svg"), svg.as_bytes())?;
    write_file(&args.out.join("report.md"), markdown.as_bytes())?;
    eprintln!("bumpbake report: wrote {}/report.csv, report.json, report.md and report.svg", args.out.display());
    check_validation(&baker)
}
