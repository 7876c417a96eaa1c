//! `bumpbake bench`: the benchmark (see `crate::report::bench`).

use super::args::DeviceArgs;
use super::provenance::{to_json, Provenance};
use super::{write_file, write_json};
use crate::Error;
use clap::Args;
use std::path::{Path, PathBuf};

/// Options of `bumpbake bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Directory for generated inputs (kept between runs), outputs and the results.
    #[arg(long, default_value = "bench", value_name = "DIR")]
    out: PathBuf,

    /// Square map sizes for the stage table, comma-separated.
    #[arg(long, default_value = "1024,4096,8192", value_name = "N,N,..", value_delimiter = ',')]
    sizes: Vec<u32>,

    /// Runs per measurement (medians are reported, with min and max).
    #[arg(long, default_value = "5", value_name = "N")]
    repeats: usize,

    /// Sizes the other bakers run on, comma-separated; 0 skips them.
    #[arg(long, default_value = "4096,8192", value_name = "N,N,..", value_delimiter = ',')]
    peer_sizes: Vec<u32>,

    /// Sizes of the BC5 texture pipelines (bumpbake's DDS against bumpbake's PNG then
    /// nvcompress, and nvcompress -tonormal); 0 skips them.
    #[arg(long, default_value = "4096,8192", value_name = "N,N,..", value_delimiter = ',')]
    bc5_sizes: Vec<u32>,

    /// Sizes of the codec table (PNG decoders and encoders on the terrain and the smooth map);
    /// 0 skips it.
    #[arg(long, default_value = "4096,8192", value_name = "N,N,..", value_delimiter = ',')]
    codec_sizes: Vec<u32>,

    /// Measure only the roofline probe (shader tuning); writes nothing.
    #[arg(long, hide_short_help = true)]
    roofline_only: bool,

    /// Measure mesh bakes instead, by stage and triangle count, on a W×W/2 map (the first
    /// --sizes entry): writes DIR/mesh.json and mesh.md.
    #[arg(long)]
    mesh: bool,

    /// Measure what each added layer costs instead (height and normal-map layers on a W² map,
    /// the first --sizes entry): writes DIR/layers.json and layers.md.
    #[arg(long, conflicts_with = "mesh")]
    layers: bool,

    /// Measure decode-bound bakes instead (the smooth map and the terrain as 16-bit PNGs, a
    /// whole bake to an 8-bit PNG against Pillow decoding the same file, at each --sizes
    /// entry): writes DIR/decode.json and decode.md.
    #[arg(long, conflicts_with_all = ["mesh", "layers"])]
    decode: bool,

    /// Measure height from normals instead: `bumpbake height` against numpy Frankot–Chellappa
    /// on the same 8-bit normal maps at each --sizes entry: writes DIR/height.json and height.md.
    #[arg(long, conflicts_with_all = ["mesh", "layers", "decode"])]
    height: bool,

    /// Measure AO and curvature instead: GPU time per radius and slice count against the plain
    /// bake of a W² terrain (the first --sizes entry): writes DIR/ao.json and ao.md.
    #[arg(long, conflicts_with_all = ["mesh", "layers", "decode", "height"])]
    ao: bool,

    /// Measure the codecs instead: OpenEXR writes, whole reads and streamed reads against the
    /// OpenEXR library's own (PyPI's bindings, from target/venv: `make venv`) in every
    /// compression, 1 and 3 channels, f16 and f32, then the PNG codec table, at each --sizes
    /// entry: writes DIR/codecs.json and codecs.md.
    #[arg(long, conflicts_with_all = ["mesh", "layers", "decode", "height", "ao"])]
    codecs: bool,

    /// Measure high poly to low poly instead: `bumpbake transfer` of examples/sphere.obj and a
    /// displaced 0.5 M-triangle sphere against Blender's Cycles bake of the same pair, at the
    /// first --sizes entry with --samples: writes DIR/transfer.json and transfer.md.
    #[arg(long, conflicts_with_all = ["mesh", "layers", "decode", "height", "ao", "codecs"])]
    transfer: bool,

    /// Samples a texel for --transfer (1, 4, 9, 16 or 64).
    #[arg(long, default_value = "4", value_name = "N")]
    samples: u32,

    #[command(flatten)]
    device: DeviceArgs,
}

/// Writes one table's results as DIR/NAME.json and DIR/NAME.md, each stamped with the
/// command, commit, machine and device that made them, and prints the table.
fn write_table(dir: &Path, name: &str, results: &impl serde::Serialize, table: &str) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Io { path: dir.to_path_buf(), source: e })?;
    let results = to_json(name, results)?;
    let provenance = Provenance::now(results.get("device").and_then(|d| d.as_str()).unwrap_or(""));
    write_json(&dir.join(format!("{name}.json")), &provenance.stamp(results))?;
    write_file(&dir.join(format!("{name}.md")), format!("{}{table}", provenance.line()).as_bytes())?;
    println!("{table}");
    eprintln!("wrote {} and {}", dir.join(format!("{name}.json")).display(), dir.join(format!("{name}.md")).display());
    Ok(())
}

/// Runs the benchmark and writes its results.
pub fn run(args: BenchArgs) -> Result<(), Error> {
    use crate::report::bench;
    // The library reports each stage; the command line says it on stderr.
    let mut say = |stage: &str| eprintln!("bench: {stage}");
    if args.repeats == 0 || args.sizes.iter().any(|&n| n < 16) {
        return Err(Error::Usage("--repeats must be at least 1 and every size at least 16".into()));
    }
    if args.transfer {
        let results =
            crate::report::bench::transfer::run(&args.out, args.device.device, args.sizes[0], args.samples, args.repeats, &mut say)?;
        return write_table(&args.out, "transfer", &results, &crate::report::bench::transfer::table(&results));
    }
    if args.layers {
        let results = crate::report::bench::layers::run(args.device.device, args.sizes[0], args.repeats)?;
        return write_table(&args.out, "layers", &results, &crate::report::bench::layers::table(&results));
    }
    if args.ao {
        let results = crate::report::bench::ao::run(args.device.device, args.sizes[0], args.repeats, &mut say)?;
        return write_table(&args.out, "ao", &results, &crate::report::bench::ao::table(&results));
    }
    if args.codecs {
        let results = crate::report::bench::codecs::run_codecs(&args.out, args.device.device, &args.sizes, args.repeats, &mut say)?;
        return write_table(&args.out, "codecs", &results, &crate::report::bench::codecs::codecs_table(&results));
    }
    if args.height {
        let results = crate::report::bench::height::run(&args.out, args.device.device, &args.sizes, &mut say)?;
        return write_table(&args.out, "height", &results, &crate::report::bench::height::table(&results));
    }
    if args.decode {
        let results = crate::report::bench::codecs::decode::run(&args.out, &args.sizes, args.repeats, &mut say)?;
        return write_table(&args.out, "decode", &results, &crate::report::bench::codecs::decode::table(&results));
    }
    if args.mesh {
        let results = crate::report::bench::mesh::run(args.device.device, args.sizes[0], args.repeats, &mut say)?;
        return write_table(&args.out, "mesh", &results, &crate::report::bench::mesh::table(&results));
    }
    let options = bench::BenchOptions {
        dir: args.out.clone(),
        sizes: args.sizes,
        repeats: args.repeats,
        peer_sizes: args.peer_sizes.into_iter().filter(|&n| n > 0).collect(),
        bc5_sizes: args.bc5_sizes.into_iter().filter(|&n| n > 0).collect(),
        codec_sizes: args.codec_sizes.into_iter().filter(|&n| n > 0).collect(),
        device: args.device.device,
        roofline_only: args.roofline_only,
    };
    let results = bench::run(&options, &mut say)?;
    let table = bench::table(&results);
    if args.roofline_only {
        println!("{table}");
        return Ok(());
    }
    write_table(&args.out, "results", &results, &table)
}
