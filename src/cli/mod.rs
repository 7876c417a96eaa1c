//! The command line: parsing, the `bake` and `devices` commands, and exit codes.
//!
//! Exit codes: 0 success, 1 runtime or I/O error, 2 usage error, 3 no Vulkan loader or device.

use bumpbake::io::{self, AtomicFile, Channel, Compression, DecodeOptions, EncodeOptions, ExrDepth, OutputFormat, PngBits, PngCompression};
use bumpbake::math::shading::{PreviewSettings, Space, View};
use bumpbake::settings::ScaleKey;
use bumpbake::{BakeSettings, Baker, BakerOptions, Error, Green, Kernel, Outputs, Scale, Surface, UvTransform, Wrap};
use bumpbake::bake::{file_sinks, packing_for, Band, BandNormals, FileOutput};
use bumpbake::field::NormalMap;
use bumpbake::bake::MeshJob;
use bumpbake::bake::preview_mesh::{MeshView, Projection};
use bumpbake::math::mesh::MeshScale;
use std::sync::Arc;
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Bakes bump (height) maps into normal maps with Vulkan compute shaders.
#[derive(Debug, Parser)]
#[command(name = "bumpbake", version, about, long_about = None,
    after_help = "Exit codes: 0 success, 1 runtime or I/O error (or a failed batch job), 2 usage error, \
3 no Vulkan loader or device, 130/143 interrupted by SIGINT/SIGTERM.")]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Bake a height map into a normal map (tangent space, or object space on a sphere or a mesh).
    Bake(Box<BakeArgs>),
    /// List the Vulkan devices (the index is what --device takes).
    Devices,
    /// Render a lit preview of a normal map (EXR or PNG) on a plane or a sphere.
    Preview(PreviewArgs),
    /// Bake a scene's jobs (a TOML file), skipping what is up to date.
    Batch(BatchArgs),
    /// Measure error against run time for every kernel and precision, or (--stress) check
    /// numerical stability on stiff and extreme inputs.
    Report(ReportArgs),
    /// Benchmark: per-stage times and throughput by size, a roofline probe, compression levels,
    /// start-up, and other bakers on the same input (writes DIR/results.json and results.md).
    Bench(BenchArgs),
}

/// Options of `bumpbake bench`.
#[derive(Debug, Args)]
struct BenchArgs {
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

    /// Measure only the roofline probe (shader tuning); writes nothing.
    #[arg(long, hide_short_help = true)]
    roofline_only: bool,

    /// Measure mesh bakes instead, by stage and triangle count, on a W×W/2 map (the first
    /// --sizes entry): writes DIR/mesh.json and mesh.md.
    #[arg(long)]
    mesh: bool,

    #[command(flatten)]
    device: DeviceArgs,
}

/// Device options shared by every command that opens one.
#[derive(Debug, Args)]
struct DeviceArgs {
    /// Vulkan device index from `bumpbake devices` (default: discrete, integrated, virtual, CPU).
    #[arg(long, value_name = "N", env = "BUMPBAKE_DEVICE")]
    device: Option<usize>,

    /// Enable the Khronos validation layer; any message fails the command (exit 1).
    #[arg(long, env = "BUMPBAKE_VALIDATION", value_parser = clap::builder::FalseyValueParser::new())]
    validation: bool,
}

/// How bakes may split into tiles, shared by `bake` and `batch`.
#[derive(Debug, Args)]
struct TilingArgs {
    /// Bake in square tiles of N texels (a debugging aid; the result is identical).
    #[arg(long, value_name = "N", hide_short_help = true)]
    tile: Option<u32>,

    /// Cap the device memory a bake may use (bytes, or with K, M, G): tiles shrink to fit.
    #[arg(long, value_name = "BYTES", env = "BUMPBAKE_MAX_DEVICE_MEMORY", value_parser = parse_bytes)]
    max_device_memory: Option<u64>,

    /// Texels each shader invocation bakes along a row, 1, 2, 4 or 8 [default: by device type,
    /// 4 (in 2 rows) on CPU devices, else 1] (the result is identical).
    #[arg(long, value_name = "N", env = "BUMPBAKE_TEXELS_PER_INVOCATION", hide_short_help = true,
          value_parser = clap::builder::TypedValueParser::map(clap::builder::PossibleValuesParser::new(["1", "2", "4", "8"]), |s| s.parse::<u32>().expect("listed")))]
    texels_per_invocation: Option<u32>,

    /// Read heights through a workgroup tile in shared memory (the result is identical).
    #[arg(long, env = "BUMPBAKE_SHARED_MEMORY", hide_short_help = true, value_parser = clap::builder::FalseyValueParser::new())]
    shared_memory: bool,

    /// Rows of texels each shader invocation bakes, 1 or 2 (the result is identical).
    #[arg(long, value_name = "N", env = "BUMPBAKE_TEXEL_ROWS", hide_short_help = true,
          value_parser = clap::builder::TypedValueParser::map(clap::builder::PossibleValuesParser::new(["1", "2"]), |s| s.parse::<u32>().expect("listed")))]
    texel_rows: Option<u32>,
}

impl DeviceArgs {
    /// The baker's options, with `tiling` where the command takes it.
    fn options(&self, tiling: Option<&TilingArgs>) -> BakerOptions {
        BakerOptions {
            validation: self.validation,
            device: self.device,
            tile: tiling.and_then(|t| t.tile),
            max_device_memory: tiling.and_then(|t| t.max_device_memory),
            texels_per_invocation: tiling.and_then(|t| t.texels_per_invocation),
            shared_memory: tiling.map(|t| t.shared_memory),
            texel_rows: tiling.and_then(|t| t.texel_rows),
        }
    }
}

/// Lighting and view options shared by `preview` and `bake --preview`.
#[derive(Debug, Args)]
struct LightArgs {
    /// Preview: plane (one pixel per texel) or sphere (the map wrapped lat/long around a sphere)
    /// [default: plane; sphere for --surface sphere bakes].
    #[arg(long, value_name = "V", value_parser = ["plane", "sphere"])]
    view: Option<String>,

    /// Preview: side of the sphere view in pixels.
    #[arg(long = "preview-size", default_value = "512", value_name = "N")]
    preview_size: u32,

    /// Preview: direction toward the light, X,Y,Z (+X right, +Y up, +Z toward the viewer).
    #[arg(long, default_value = "-0.4,0.6,0.7", value_name = "X,Y,Z", value_parser = parse_vec3, allow_negative_numbers = true)]
    light: [f64; 3],

    /// Preview: light colour, linear R,G,B.
    #[arg(long, default_value = "1,1,1", value_name = "R,G,B", value_parser = parse_vec3)]
    light_colour: [f64; 3],

    /// Preview: diffuse albedo, linear R,G,B.
    #[arg(long, default_value = "0.72,0.72,0.72", value_name = "R,G,B", value_parser = parse_vec3)]
    albedo: [f64; 3],

    /// Preview: ambient light.
    #[arg(long, default_value = "0.08", value_name = "A")]
    ambient: f64,

    /// Preview: Blinn–Phong specular strength.
    #[arg(long, default_value = "0.35", value_name = "K")]
    specular: f64,

    /// Preview: Blinn–Phong exponent.
    #[arg(long, default_value = "48", value_name = "P")]
    shininess: f64,

    /// Preview: sphere longitude facing the viewer, degrees.
    #[arg(long, default_value = "0", value_name = "DEG", allow_negative_numbers = true)]
    yaw: f64,
}

impl LightArgs {
    fn settings(&self, default_view: View, space: Space) -> Result<PreviewSettings, Error> {
        let view = match self.view.as_deref() {
            Some("sphere") => View::Sphere,
            Some(_) => View::Plane,
            None => default_view,
        };
        let finite = [self.ambient, self.specular, self.shininess, self.yaw].iter().all(|v| v.is_finite());
        if !finite || self.shininess < 0.0 || self.preview_size == 0 || self.preview_size > 16384 {
            return Err(Error::Usage("preview lighting values must be finite, --shininess ≥ 0, --preview-size 1…16384".into()));
        }
        Ok(PreviewSettings {
            view,
            space,
            size: self.preview_size,
            light: self.light,
            light_colour: self.light_colour,
            albedo: self.albedo,
            ambient: self.ambient,
            specular: self.specular,
            shininess: self.shininess,
            yaw_deg: self.yaw,
        })
    }
}

/// Options of `bumpbake preview`.
#[derive(Debug, Args)]
struct PreviewArgs {
    /// A normal map written by bumpbake (EXR R,G,B in [-1,1], or an RGB PNG).
    normals: PathBuf,

    /// The preview PNG to write.
    #[arg(short, long = "output", value_name = "PREVIEW.png")]
    output: PathBuf,

    /// What the normals are relative to: tangent or object (a --surface sphere bake).
    #[arg(long, default_value = "tangent", value_name = "S", value_parser = ["tangent", "object"])]
    space: String,

    #[command(flatten)]
    light: LightArgs,

    #[command(flatten)]
    device: DeviceArgs,
}

/// Options of `bumpbake batch`.
#[derive(Debug, Args)]
#[command(after_help = "Exit codes: 0 every job baked or up to date, 1 a job failed (the others still ran), \
2 a bad scene file or flag, 3 no Vulkan loader or device.")]
struct BatchArgs {
    /// The scene file (see the README for its format).
    scene: PathBuf,

    /// Print the plan (pipeline variants, which jobs run or are skipped and why); bake nothing.
    #[arg(long)]
    dry_run: bool,

    /// Re-bake every job, up to date or not.
    #[arg(long)]
    force: bool,

    /// Bake only shard I of N (0 ≤ I < N) of the scene split into N shards balanced by texels.
    #[arg(long, value_name = "I/N", conflicts_with = "shard_from_env")]
    shard: Option<bumpbake::batch::Shard>,

    /// Take the shard from a farm's array-task environment (Slurm, OpenCue, or
    /// BUMPBAKE_SHARD_INDEX/COUNT; see the README).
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

/// Options of `bumpbake report`.
#[derive(Debug, Args)]
struct ReportArgs {
    /// Directory for report.csv, report.json and report.svg (or stress.json).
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

/// Options of `bumpbake bake`.
#[derive(Debug, Args)]
#[command(after_help = "Conventions: +X right, +Y up (OpenGL; --green down for DirectX), white is high. \
EXR: R,G,B = normal components in [-1,1]. PNG: round((n*0.5+0.5)*max). \
Derivatives EXR: channels B_u, B_v (f32).\n\
Exit codes: 0 success, 1 runtime or I/O error, 2 usage error, 3 no Vulkan loader or device.")]
struct BakeArgs {
    /// Height map: PNG, TIFF, JPEG (8/16-bit, gray or colour) or OpenEXR (float).
    height: PathBuf,

    /// Output normal map; the extension picks the format (.exr or .png). Repeat for several.
    #[arg(short, long = "output", value_name = "OUT")]
    output: Vec<PathBuf>,

    /// Also write the scaled derivatives B_u, B_v to this EXR (channels B_u, B_v, f32).
    #[arg(long, value_name = "D.exr")]
    derivatives: Option<PathBuf>,

    /// Gradient kernel: forward, central, prewitt, sobel, scharr (3×3), central4 or smooth5 (5-tap, fourth order).
    #[arg(short, long, default_value = "sobel", value_name = "K")]
    kernel: Kernel,

    /// Slope scale: B = S·gradient, i.e. h = 1 is S texels tall [default: 1].
    #[arg(short, long, value_name = "S", conflicts_with_all = ["texel_size", "height_range"])]
    strength: Option<f64>,

    /// World units per texel, X[,Y] (non-square allowed); needs --height-range.
    #[arg(long, value_name = "X[,Y]", value_parser = parse_texel_size, requires = "height_range")]
    texel_size: Option<(f64, f64)>,

    /// World units spanned by h from 0 to 1; with --texel-size, or alone with --surface sphere
    /// [sphere default: 0.05].
    #[arg(long, value_name = "H", allow_negative_numbers = true)]
    height_range: Option<f64>,

    /// Surface: flat (tangent space, or the frame of --tangent-s/--tangent-t) or sphere
    /// (lat/long map, object-space normals).
    #[arg(long, default_value = "flat", value_name = "S", value_parser = ["flat", "sphere"])]
    surface: String,

    /// Sphere radius in world units.
    #[arg(long, default_value = "1", value_name = "R")]
    radius: f64,

    /// Flat frame: P_s, the surface tangent per texel along +X, as X,Y,Z [default: 1,0,0].
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_negative_numbers = true)]
    tangent_s: Option<[f64; 3]>,

    /// Flat frame: P_t, the surface tangent per texel along +Y (up), as X,Y,Z [default: 0,1,0].
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_negative_numbers = true)]
    tangent_t: Option<[f64; 3]>,

    /// Texture transform: repeats of the bump map along u and v, SU[,SV] (implies --wrap repeat).
    #[arg(long, value_name = "SU[,SV]", value_parser = parse_pair, allow_negative_numbers = true)]
    uv_scale: Option<[f64; 2]>,

    /// Texture transform: offset in bump-map units, OU,OV.
    #[arg(long, value_name = "OU,OV", value_parser = parse_pair, allow_negative_numbers = true)]
    uv_offset: Option<[f64; 2]>,

    /// Texture transform: counter-clockwise rotation of the bump map, degrees.
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    uv_rotate: Option<f64>,

    /// Edge rule for both axes: clamp, repeat or mirror [default: clamp; repeat with a texture
    /// transform; the sphere repeats in longitude and continues across the poles].
    #[arg(long, value_name = "MODE")]
    wrap: Option<Wrap>,

    /// Edge rule along X (columns), overriding --wrap.
    #[arg(long, value_name = "MODE")]
    wrap_u: Option<Wrap>,

    /// Edge rule along Y (rows), overriding --wrap.
    #[arg(long, value_name = "MODE")]
    wrap_v: Option<Wrap>,

    /// Green channel: up (OpenGL) or down (DirectX).
    #[arg(long, default_value = "up", value_name = "DIR")]
    green: Green,

    /// Use 1 − h (float input: −h): black is high.
    #[arg(long)]
    invert: bool,

    /// Decode the sRGB transfer function of 8/16-bit input first (default: linear).
    #[arg(long)]
    srgb: bool,

    /// Replace NaN and ±Inf heights with V and say how many (default: refuse such a map).
    #[arg(long, value_name = "V", allow_negative_numbers = true)]
    replace_nonfinite: Option<f32>,

    /// Channel holding the heights: r, g, b, a or luma (default; EXR: Y, else R).
    #[arg(long, default_value = "luma", value_name = "C")]
    channel: Channel,

    /// EXR normal-map sample type: f16 or f32.
    #[arg(long, default_value = "f16", value_name = "D")]
    depth: ExrDepth,

    /// EXR compression: none, rle, zip or piz (lossless; piz measured fastest at the same size).
    #[arg(long, default_value = "piz", value_name = "C")]
    compression: Compression,

    /// PNG bits per sample: 8 or 16.
    #[arg(long, default_value = "16", value_name = "N", value_parser = parse_bits)]
    bits: PngBits,

    /// PNG deflate effort: none, fastest, fast, balanced or high (see the README's benchmark).
    #[arg(long, default_value = "fast", value_name = "C")]
    png_compression: PngCompression,

    /// Print each stage's wall time (GPU time from timestamp queries) on stderr.
    #[arg(long)]
    timings: bool,

    #[command(flatten)]
    device: DeviceArgs,

    /// Also render a lit preview of the result (plane, or sphere for --surface sphere).
    #[arg(long, value_name = "PREVIEW.png")]
    preview: Option<PathBuf>,

    #[command(flatten)]
    light: LightArgs,

    #[command(flatten)]
    tiling: TilingArgs,

    #[command(flatten)]
    mesh: MeshArgs,
}

/// Baking through a mesh's UV layout and frames.
#[derive(Debug, Args)]
struct MeshArgs {
    /// Bake for this mesh (.gltf, .glb or .obj): normals in its UV layout, object space by
    /// default; texels outside its triangles are padded, then background.
    #[arg(long, value_name = "MODEL")]
    mesh: Option<PathBuf>,

    /// With --mesh: object (normals in the mesh's coordinates) or tangent (the core bake,
    /// masked and padded by the mesh) [default: object].
    #[arg(long, value_name = "SPACE", value_parser = ["object", "tangent"], requires = "mesh")]
    space: Option<String>,

    /// With --mesh: dilate the UV islands by N texels into the background (0…256).
    #[arg(long, value_name = "N", default_value = "16", requires = "mesh", value_parser = clap::value_parser!(u32).range(0..=256))]
    padding: u32,

    /// With --mesh --preview: perspective or orthographic.
    #[arg(long, value_name = "P", default_value = "perspective", requires = "mesh", value_parser = ["perspective", "orthographic"])]
    projection: String,

    /// With --mesh --preview: direction from the mesh toward the camera, X,Y,Z (object space).
    #[arg(long, value_name = "X,Y,Z", default_value = "0.6,0.5,1", requires = "mesh", value_parser = parse_vec3, allow_negative_numbers = true)]
    view_from: [f64; 3],

    /// With --mesh --preview and perspective: vertical field of view, degrees.
    #[arg(long, value_name = "DEG", default_value = "35", requires = "mesh")]
    fov: f64,
}

fn parse_texel_size(s: &str) -> Result<(f64, f64), String> {
    let parse = |v: &str| -> Result<f64, String> {
        let x: f64 = v.trim().parse().map_err(|_| format!("'{v}' is not a number"))?;
        if x.is_finite() && x > 0.0 { Ok(x) } else { Err(format!("texel size {v} must be a positive number")) }
    };
    match s.split_once(',') {
        Some((x, y)) => Ok((parse(x)?, parse(y)?)),
        None => parse(s).map(|x| (x, x)),
    }
}

fn parse_numbers<const N: usize>(s: &str) -> Result<[f64; N], String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != N {
        return Err(format!("expected {N} comma-separated numbers, got '{s}'"));
    }
    let mut out = [0.0f64; N];
    for (o, p) in out.iter_mut().zip(parts) {
        *o = p.trim().parse().map_err(|_| format!("'{p}' is not a number"))?;
        if !o.is_finite() {
            return Err(format!("'{p}' is not finite"));
        }
    }
    Ok(out)
}

fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    parse_numbers::<3>(s)
}

fn parse_pair(s: &str) -> Result<[f64; 2], String> {
    if !s.contains(',') {
        return parse_numbers::<1>(s).map(|[v]| [v, v]);
    }
    parse_numbers::<2>(s)
}

fn parse_bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let (digits, unit) = match t.char_indices().last() {
        Some((i, c)) if c.is_ascii_alphabetic() => (&t[..i], c.to_ascii_uppercase()),
        _ => (t, 'B'),
    };
    let shift = match unit {
        'B' => 0,
        'K' => 10,
        'M' => 20,
        'G' => 30,
        _ => return Err(format!("'{s}': the unit must be K, M or G")),
    };
    let n: u64 = digits.trim().parse().map_err(|_| format!("'{s}' is not a byte count"))?;
    n.checked_shl(shift).filter(|v| v >> shift == n).ok_or_else(|| format!("'{s}' is too large"))
}

fn parse_bits(s: &str) -> Result<PngBits, String> {
    match s {
        "8" => Ok(PngBits::Eight),
        "16" => Ok(PngBits::Sixteen),
        _ => Err(format!("PNG bits must be 8 or 16, not {s}")),
    }
}

/// On SIGINT or SIGTERM: remove this process's temporary files and exit at once with
/// 128 + the signal, leaving every finished output as it is.
fn handle_signals() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else { return };
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            io::remove_live_temporaries_and_exit(128 + signal, |removed| {
                eprintln!("bumpbake: interrupted by signal {signal}; removed {removed} temporary file(s); finished outputs are intact");
            });
        }
    });
}

/// Runs the command line, returning the process exit code.
pub fn main() -> ExitCode {
    handle_signals();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(e.exit_code() as u8);
        }
    };
    let command = match &cli.command {
        Command::Bake(_) => "bake",
        Command::Devices => "devices",
        Command::Preview(_) => "preview",
        Command::Batch(_) => "batch",
        Command::Report(_) => "report",
        Command::Bench(_) => "bench",
    };
    let result = match cli.command {
        Command::Bake(args) => bake(*args),
        Command::Devices => devices(),
        Command::Report(args) => report(args),
        Command::Preview(args) => preview(args),
        Command::Batch(args) => batch(args),
        Command::Bench(args) => bench(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bumpbake: error: {e}");
            if e.exit_code() == 2 {
                eprintln!("For more information, try 'bumpbake {command} --help'.");
            }
            ExitCode::from(e.exit_code())
        }
    }
}

fn devices() -> Result<(), Error> {
    let list = bumpbake::list_devices()?;
    if list.is_empty() {
        return Err(Error::NoDevice("the loader found no device".into()));
    }
    for d in list {
        println!(
            "{}: {} ({}, Vulkan {}){}{}",
            d.index,
            d.name,
            d.device_type,
            d.api_version,
            if d.has_compute { "" } else { ", no compute queue" },
            if d.timestamps { format!(", timestamps {} ns/tick", d.timestamp_period_ns) } else { ", no timestamps".into() },
        );
        println!(
            "   maxStorageBufferRange {} bytes, maxImageDimension2D {}, maxComputeWorkGroupCount {}x{}",
            d.limits.max_storage_buffer_range,
            d.max_image_dimension_2d,
            d.limits.max_workgroup_count[0],
            d.limits.max_workgroup_count[1]
        );
    }
    Ok(())
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.parent().map(|p| if p.as_os_str().is_empty() { Path::new(".") } else { p }).and_then(|p| p.canonicalize().ok())) {
        (Ok(a), Some(dir)) => b.file_name().is_some_and(|n| dir.join(n) == a),
        _ => false,
    }
}

impl BakeArgs {
    /// The bake's settings from the texture options, with `scale` and `surface`.
    fn settings(&self, scale: Scale, surface: Surface) -> BakeSettings {
        let uv = UvTransform {
            scale: self.uv_scale.unwrap_or(UvTransform::IDENTITY.scale),
            offset: self.uv_offset.unwrap_or(UvTransform::IDENTITY.offset),
            rotate_deg: self.uv_rotate.unwrap_or(0.0),
        };
        // A texture transform repeats the map; clamp is the default otherwise.
        let default_wrap = if uv.is_identity() { Wrap::Clamp } else { Wrap::Repeat };
        let wrap = self.wrap.unwrap_or(default_wrap);
        BakeSettings {
            kernel: self.kernel,
            wrap_u: self.wrap_u.unwrap_or(wrap),
            wrap_v: self.wrap_v.unwrap_or(wrap),
            scale,
            green: self.green,
            surface,
            uv,
        }
    }
}

/// `bake --mesh`: the core bake, then the mesh's passes, written whole.
fn bake_mesh(args: BakeArgs, targets: Vec<(PathBuf, Option<OutputFormat>)>) -> Result<(), Error> {
    let mesh_path = args.mesh.mesh.clone().expect("called with --mesh");
    let object = args.mesh.space.as_deref() != Some("tangent");
    if args.derivatives.is_some() {
        return Err(Error::Usage("--derivatives is not available with --mesh (bake without --mesh for them)".into()));
    }
    if args.surface != "flat" || args.tangent_s.is_some() || args.tangent_t.is_some() {
        return Err(Error::Usage("--mesh brings its own frames: --surface, --tangent-s and --tangent-t do not apply".into()));
    }
    if args.texel_size.is_some() {
        return Err(Error::Usage("--texel-size: a mesh's texel size is its own; give --strength or --height-range".into()));
    }
    let finite = |v: Option<f64>| v.is_none_or(f64::is_finite);
    if !finite(args.strength) || !finite(args.height_range) {
        return Err(Error::Usage("--strength and --height-range must be finite numbers".into()));
    }
    let scale = match (args.strength, args.height_range) {
        (_, Some(_)) if !object => {
            return Err(Error::Usage("--height-range is physical and needs --space object; tangent space takes --strength".into()));
        }
        (_, Some(h)) => MeshScale::HeightRange(h),
        (s, None) => MeshScale::Strength(s.unwrap_or(Scale::DEFAULT_STRENGTH)),
    };
    let core_strength = match scale {
        MeshScale::Strength(s) => s,
        MeshScale::HeightRange(_) => 1.0,
    };
    let m = &args.mesh;
    if !(m.fov.is_finite() && m.fov > 1.0 && m.fov < 170.0 && m.view_from.iter().all(|v| v.is_finite())) || m.view_from == [0.0; 3] {
        return Err(Error::Usage("--fov must lie in 1…170 degrees and --view-from be a non-zero direction".into()));
    }
    let preview_settings = match &args.preview {
        Some(_) => Some(args.light.settings(View::Plane, Space::Object)?),
        None => None,
    };
    if let Some(v) = args.replace_nonfinite.filter(|v| !v.is_finite()) {
        return Err(Error::Usage(format!("--replace-nonfinite {v} must itself be finite")));
    }
    let settings = args.settings(Scale::strength(core_strength), Surface::TANGENT);
    let encode = EncodeOptions { depth: args.depth, compression: args.compression, bits: args.bits, png_compression: args.png_compression };
    let decode = DecodeOptions { channel: args.channel, invert: args.invert, srgb: args.srgb };

    let t = Instant::now();
    let loaded = io::load_mesh(&mesh_path)?;
    let t_mesh = t.elapsed();
    let (field, replaced) = io::load_finite_height(&args.height, &decode, args.replace_nonfinite)?;
    if replaced > 0 {
        eprintln!("bumpbake: {}: replaced {replaced} NaN/Inf height(s) with {}", args.height.display(), args.replace_nonfinite.unwrap_or_default());
    }
    let mesh_name = mesh_path.display();
    if loaded.degenerate > 0 {
        eprintln!("bumpbake: warning: {mesh_name}: skipped {} degenerate triangle(s) (no area in space or in UV space)", loaded.degenerate);
    }
    if loaded.skipped_primitives > 0 {
        eprintln!("bumpbake: warning: {mesh_name}: skipped {} primitive(s) that are not triangles", loaded.skipped_primitives);
    }
    let mut files = Vec::new();
    for (path, _) in &targets {
        files.push(AtomicFile::create(path)?);
    }
    let t = Instant::now();
    let mut baker = Baker::new(&args.device.options(Some(&args.tiling)))?;
    let t_device = t.elapsed();
    let job = MeshJob { scale, padding: args.mesh.padding, object_space: object };
    let baked = baker.bake_mesh(&field, &settings, &loaded.mesh, &job)?;
    if baked.covered == 0 {
        eprintln!("bumpbake: warning: {mesh_name}: no triangle covers a texel of the map (UVs outside [0, 1] need --wrap repeat)");
    }
    if baked.overlap_texels > 0 {
        eprintln!(
            "bumpbake: warning: {mesh_name}: UV islands overlap: {} texel(s) are covered by more than one triangle ({} triangle(s) lose texels); each such texel takes the first triangle in the file",
            baked.overlap_texels, baked.overlapping_triangles
        );
    }
    let t = Instant::now();
    for (file, (_, format)) in files.iter_mut().zip(&targets) {
        io::write_normals(file, &baked.normals, format.expect("no derivatives with --mesh"), &encode)?;
    }
    let t_encode = t.elapsed();
    let t = Instant::now();
    if let (Some(path), Some(ps)) = (&args.preview, &preview_settings) {
        let view = MeshView {
            projection: if args.mesh.projection == "orthographic" { Projection::Orthographic } else { Projection::Perspective { fov_deg: args.mesh.fov } },
            from: args.mesh.view_from,
        };
        let image = baker.preview_mesh(&loaded.mesh, &baked.normals, object, &settings, ps, &view)?;
        let mut file = AtomicFile::create(path)?;
        io::write_rgba_png(&mut file, image.width, image.height, &image.pixels)?;
        files.push(file);
    }
    let t_preview = t.elapsed();
    check_validation(&baker)?;
    for file in files {
        file.commit()?;
    }
    if args.timings {
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        let times = baked.times;
        let (w, h) = (field.width(), field.height());
        eprintln!("device:   {} ({})", baker.device().name, baker.device().device_type);
        eprintln!("map:      {w}x{h}, {} triangle(s){}, {} texel(s) covered, {} padded", loaded.mesh.triangles(), if loaded.generated_tangents { " (MikkTSpace tangents)" } else { "" }, baked.covered, baked.padded);
        eprintln!("mesh:     {:9.3} ms (read, check, tangents)", ms(t_mesh));
        eprintln!("vulkan:   {:9.3} ms", ms(t_device));
        eprintln!("core:     {:9.3} ms (the core bake's gradients)", ms(times.core));
        match (times.raster_gpu, times.padding_gpu) {
            (Some(r), Some(p)) => eprintln!(
                "passes:   {:9.3} ms ({:.3} ms GPU raster and shade, {:.3} ms finding the rings, {:.3} ms GPU for {} padding rounds)",
                ms(times.passes), ms(r), ms(times.rings), ms(p), job.padding
            ),
            _ => eprintln!("passes:   {:9.3} ms (raster, shade, {} padding rounds; no timestamps)", ms(times.passes), job.padding),
        }
        eprintln!("encode:   {:9.3} ms", ms(t_encode));
        if args.preview.is_some() {
            eprintln!("preview:  {:9.3} ms", ms(t_preview));
        }
    }
    Ok(())
}

fn bake(args: BakeArgs) -> Result<(), Error> {
    // Everything a user can get wrong is checked before any work.
    if args.output.is_empty() && args.derivatives.is_none() && args.preview.is_none() {
        return Err(Error::Usage(
            "nothing to write: give -o OUT (.exr or .png), --derivatives D.exr and/or --preview P.png".into(),
        ));
    }
    let mut targets: Vec<(PathBuf, Option<OutputFormat>)> = Vec::new();
    for out in &args.output {
        targets.push((out.clone(), Some(OutputFormat::from_path(out)?)));
    }
    if let Some(p) = &args.preview {
        if OutputFormat::from_path(p)? != OutputFormat::Png {
            return Err(Error::Usage(format!("{}: previews are written as PNG; use a .png name", p.display())));
        }
    }
    if let Some(d) = &args.derivatives {
        if OutputFormat::from_path(d)? != OutputFormat::Exr {
            return Err(Error::Usage(format!("{}: derivatives are written as OpenEXR; use a .exr name", d.display())));
        }
        targets.push((d.clone(), None));
    }
    let mut all_outputs: Vec<&PathBuf> = targets.iter().map(|(p, _)| p).collect();
    all_outputs.extend(args.preview.as_ref());
    for (i, path) in all_outputs.iter().enumerate() {
        if same_file(&args.height, path) {
            return Err(Error::Usage(format!("{}: output would overwrite the input", path.display())));
        }
        if all_outputs[..i].contains(path) {
            return Err(Error::Usage(format!("{}: named as an output twice", path.display())));
        }
    }

    if args.mesh.mesh.is_some() {
        return bake_mesh(args, targets);
    }
    let sphere = args.surface == "sphere";
    let scale = Scale::resolve(args.strength, args.texel_size.map(|(x, y)| [x, y]), args.height_range, sphere)
        .map_err(|(key, message)| {
            let flag = match key {
                ScaleKey::Strength => "--strength",
                ScaleKey::TexelSize => "--texel-size",
                ScaleKey::HeightRange => "--height-range",
            };
            Error::Usage(format!("{flag}: {message}"))
        })?;
    let surface = if sphere {
        if args.tangent_s.is_some() || args.tangent_t.is_some() {
            return Err(Error::Usage("--tangent-s/--tangent-t describe a flat frame, not the sphere".into()));
        }
        Surface::Sphere { radius: args.radius }
    } else {
        let Surface::Flat { p_s, p_t } = Surface::TANGENT else { unreachable!("the tangent frame is flat") };
        Surface::Flat { p_s: args.tangent_s.unwrap_or(p_s), p_t: args.tangent_t.unwrap_or(p_t) }
    };
    let settings = args.settings(scale, surface);
    let outputs = Outputs {
        normals: !args.output.is_empty() || args.preview.is_some(),
        derivatives: args.derivatives.is_some(),
    };
    let preview_settings = match &args.preview {
        Some(_) if sphere => Some(args.light.settings(View::Sphere, Space::Object)?),
        Some(_) if !settings.surface.is_tangent() => {
            return Err(Error::Usage("--preview shows tangent-space or sphere bakes, not another flat frame".into()));
        }
        Some(_) => Some(args.light.settings(View::Plane, Space::Tangent)?),
        None => None,
    };
    let encode = EncodeOptions { depth: args.depth, compression: args.compression, bits: args.bits, png_compression: args.png_compression };
    let decode = DecodeOptions { channel: args.channel, invert: args.invert, srgb: args.srgb };

    if let Some(v) = args.replace_nonfinite.filter(|v| !v.is_finite()) {
        return Err(Error::Usage(format!("--replace-nonfinite {v} must itself be finite")));
    }
    let t = Instant::now();
    let mut source = io::open_rows(&args.height, &decode, args.replace_nonfinite)?;
    let t_open = t.elapsed();
    let (width, height) = (source.width(), source.height());

    let t = Instant::now();
    let mut baker = Baker::new(&args.device.options(Some(&args.tiling)))?;
    let t_device = t.elapsed();
    let mut plan = baker.plan(width, height, &settings, outputs)?;
    let kinds: Vec<FileOutput> =
        targets.iter().map(|(_, f)| f.map_or(FileOutput::Derivatives, FileOutput::Normals)).collect();
    // One normal-map encoder and nothing else reading the normals: the shader packs exactly
    // its bytes, so readback moves no more.
    if preview_settings.is_none() {
        plan = plan.with_packing(packing_for(&kinds, &encode));
    }

    // Every output is encoded, band by band as the bake goes, into its temporary file; the
    // files are renamed only when all succeeded, so a failure leaves no output changed.
    let mut files = Vec::new();
    for (path, _) in &targets {
        files.push(AtomicFile::create(path)?);
    }
    let mut collected: Option<Vec<[f32; 3]>> = None;
    if preview_settings.is_some() {
        if width as u64 * height as u64 > bumpbake::bake::MAX_TEXELS {
            return Err(Error::Usage(format!("--preview needs the whole map in memory, and {width}x{height} is beyond {} texels", bumpbake::bake::MAX_TEXELS)));
        }
        collected = Some(Vec::new());
    }
    let t = Instant::now();
    let stats = {
        let mut sinks = file_sinks(files.iter_mut().zip(kinds.iter().copied()), width, height, &encode);
        if let Some(out) = collected.as_mut() {
            sinks.push(Box::new(move |bands: &mut dyn Iterator<Item = Arc<Band>>| {
                bands.for_each(|b| out.extend(BandNormals(b).as_ref().chunks_exact(3).map(|c| [c[0], c[1], c[2]])));
                Ok(())
            }));
        }
        baker.stream(source.as_mut(), &plan, sinks)?
    };
    let t_stream = t.elapsed();
    let replaced = source.replaced();
    if replaced > 0 {
        eprintln!(
            "bumpbake: {}: replaced {replaced} NaN/Inf height(s) with {}",
            args.height.display(),
            args.replace_nonfinite.unwrap_or_default()
        );
    }
    let t = Instant::now();
    if let (Some(path), Some(ps), Some(texels)) = (&args.preview, &preview_settings, collected) {
        let normals = NormalMap { width, height, texels };
        let image = baker.preview(&normals, ps)?;
        let mut file = AtomicFile::create(path)?;
        io::write_rgba_png(&mut file, image.width, image.height, &image.pixels)?;
        files.push(file);
    }
    let t_preview = t.elapsed();

    check_validation(&baker)?;
    for file in files {
        file.commit()?;
    }

    if args.timings {
        let s = &stats;
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        let mpx = width as f64 * height as f64 / 1e6;
        let streamed = if source.streamed() { "streamed" } else { "decoded whole" };
        eprintln!("device:   {} ({})", baker.device().name, baker.device().device_type);
        eprintln!("map:      {width}x{height} ({mpx:.3} Mpx, {streamed}), {} tile(s), kernel {}", s.tiles, settings.kernel);
        eprintln!("open:     {:9.3} ms (input header{})", ms(t_open), if source.streamed() { "" } else { " and whole decode" });
        eprintln!("vulkan:   {:9.3} ms (instance and device, once per process)", ms(t_device));
        eprintln!("scan:     {:9.3} ms (float input: largest |h|, finiteness)", ms(s.scan));
        let cache = if baker.pipeline_cache_loaded() { "pipeline cache loaded" } else { "no pipeline cache yet" };
        eprintln!("setup:    {:9.3} ms (pipeline, buffers; {cache})", ms(s.setup));
        eprintln!("upload:   {:9.3} ms (gather tiles with halos)", ms(s.upload));
        match s.dispatch_gpu {
            Some(gpu) => eprintln!(
                "dispatch: {:9.3} ms GPU (timestamps), {:.3} ms waited, {:.1} Mpx/s GPU",
                ms(gpu),
                ms(s.dispatch_wall),
                mpx / gpu.as_secs_f64().max(1e-9)
            ),
            None => eprintln!("dispatch: {:9.3} ms waited (device has no timestamps)", ms(s.dispatch_wall)),
        }
        eprintln!("readback: {:9.3} ms", ms(s.readback));
        eprintln!("waits:    {:9.3} ms for the decoder, {:.3} ms for the encoders, {:.3} ms encoding after the last band", ms(s.decode_wait), ms(s.encode_wait), ms(s.encode_tail));
        eprintln!("total:    {:9.3} ms decode + bake + encode ({} output(s), overlapped), {:.1} Mpx/s", ms(t_stream), targets.len(), mpx / t_stream.as_secs_f64().max(1e-9));
        if args.preview.is_some() {
            eprintln!("preview:  {:9.3} ms", ms(t_preview));
        }
    }
    Ok(())
}

fn write_file(path: &Path, contents: &[u8]) -> Result<(), Error> {
    let mut file = AtomicFile::create(path)?;
    std::io::Write::write_all(&mut file, contents).map_err(|e| Error::Io { path: path.to_path_buf(), source: e })?;
    file.commit()
}

fn report(args: ReportArgs) -> Result<(), Error> {
    use bumpbake::report::{self, chart, stress, ReportOptions};
    if args.size < 8 || args.timing_size < 8 || args.repeats == 0 {
        return Err(Error::Usage("--size and --timing-size must be at least 8, --repeats at least 1".into()));
    }
    std::fs::create_dir_all(&args.out).map_err(|e| Error::Io { path: args.out.clone(), source: e })?;
    let mut baker = Baker::new(&args.device.options(None))?;
    let progress = |what: &str| eprintln!("bumpbake report: {what}");
    if args.stress {
        let rows = stress::run(&mut baker, progress)?;
        let refused = stress::nonfinite_is_refused(&mut baker);
        print!("{}", stress::table(&rows, refused));
        let json = serde_json::to_string_pretty(&rows).map_err(|e| Error::Usage(e.to_string()))?;
        write_file(&args.out.join("stress.json"), json.as_bytes())?;
        if !refused || rows.iter().any(|r| !r.passed()) {
            return Err(Error::StressFailed);
        }
        return check_validation(&baker);
    }
    let options = ReportOptions { size: args.size, timing_size: args.timing_size, repeats: args.repeats };
    let result = report::accuracy::run(&mut baker, &options, progress)?;
    let summary = result.summary();
    println!("device: {}; fields {}x{}, timings on {}x{} (median of {})", result.device, result.size, result.size, result.timing_size, result.timing_size, result.repeats);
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
    let title = format!("bumpbake: angle error against wall time, {} ({}x{} fields)", result.device, result.size, result.size);
    let svg = chart::svg(&summary, &title).map_err(Error::Usage)?;
    let json = serde_json::json!({ "report": result, "summary": summary });
    write_file(&args.out.join("report.csv"), result.to_csv().as_bytes())?;
    write_file(&args.out.join("report.json"), serde_json::to_string_pretty(&json).map_err(|e| Error::Usage(e.to_string()))?.as_bytes())?;
    write_file(&args.out.join("report.svg"), svg.as_bytes())?;
    eprintln!("bumpbake report: wrote {}/report.csv, report.json and report.svg", args.out.display());
    check_validation(&baker)
}

fn bench(args: BenchArgs) -> Result<(), Error> {
    use bumpbake::report::bench;
    if args.repeats == 0 || args.sizes.iter().any(|&n| n < 16) {
        return Err(Error::Usage("--repeats must be at least 1 and every size at least 16".into()));
    }
    if args.mesh {
        let width = args.sizes[0];
        let results = bumpbake::report::bench_mesh::run(args.device.device, width, args.repeats)?;
        let table = bumpbake::report::bench_mesh::table(&results);
        let json = serde_json::to_string_pretty(&results).map_err(|e| Error::Usage(e.to_string()))?;
        std::fs::create_dir_all(&args.out).map_err(|e| Error::Io { path: args.out.clone(), source: e })?;
        write_file(&args.out.join("mesh.json"), json.as_bytes())?;
        write_file(&args.out.join("mesh.md"), table.as_bytes())?;
        println!("{table}");
        return Ok(());
    }
    let options = bench::BenchOptions {
        dir: args.out.clone(),
        sizes: args.sizes,
        repeats: args.repeats,
        peer_sizes: args.peer_sizes.into_iter().filter(|&n| n > 0).collect(),
        device: args.device.device,
        roofline_only: args.roofline_only,
    };
    let results = bench::run(&options)?;
    let table = bench::table(&results);
    if args.roofline_only {
        println!("{table}");
        return Ok(());
    }
    let json = serde_json::to_string_pretty(&results).map_err(|e| Error::Usage(e.to_string()))?;
    write_file(&args.out.join("results.json"), json.as_bytes())?;
    write_file(&args.out.join("results.md"), table.as_bytes())?;
    println!("{table}");
    eprintln!("wrote {} and {}", args.out.join("results.json").display(), args.out.join("results.md").display());
    Ok(())
}

fn check_validation(baker: &Baker) -> Result<(), Error> {
    fail_on_validation(&baker.validation_messages())
}

fn fail_on_validation(messages: &[String]) -> Result<(), Error> {
    for m in messages {
        eprintln!("bumpbake: validation: {m}");
    }
    if messages.is_empty() { Ok(()) } else { Err(Error::Validation { count: messages.len() }) }
}

fn preview(args: PreviewArgs) -> Result<(), Error> {
    if OutputFormat::from_path(&args.output)? != OutputFormat::Png {
        return Err(Error::Usage(format!("{}: previews are written as PNG; use a .png name", args.output.display())));
    }
    if same_file(&args.normals, &args.output) {
        return Err(Error::Usage(format!("{}: output would overwrite the input", args.output.display())));
    }
    let space = if args.space == "object" { Space::Object } else { Space::Tangent };
    let settings = args.light.settings(View::Plane, space)?;
    let bytes = std::fs::read(&args.normals).map_err(|e| Error::Io { path: args.normals.clone(), source: e })?;
    let normals = io::decode_normals(&bytes).map_err(|message| Error::Decode { path: args.normals.clone(), message })?;
    let mut baker = Baker::new(&args.device.options(None))?;
    let image = baker.preview(&normals, &settings)?;
    check_validation(&baker)?;
    let mut file = AtomicFile::create(&args.output)?;
    io::write_rgba_png(&mut file, image.width, image.height, &image.pixels)?;
    file.commit()
}

fn batch(args: BatchArgs) -> Result<(), Error> {
    use bumpbake::batch::{self, BatchOptions, Scene, Status};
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
    let options = BatchOptions {
        dry_run: args.dry_run,
        force: args.force,
        shard,
        baker: args.device.options(Some(&args.tiling)),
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
        println!("scene {}: {} job(s){}", report.scene, report.jobs.len(), match report.shard {
            Some(s) => format!(" in shard {}/{}", s.index, s.count),
            None => String::new(),
        });
        println!("pipeline variants ({}):", report.variants.len());
        for v in &report.variants {
            println!("  {v}");
        }
        for j in &report.jobs {
            let action = match j.status {
                Status::Baked => "bake",
                Status::Skipped => "skip",
                Status::Failed => "fail",
            };
            let why = j.error.clone().unwrap_or_else(|| j.reason.trim_start_matches("would bake: ").to_string());
            println!("  {action:<4} {} -> {} ({why})", j.input, j.outputs.join(", "));
        }
    }
    if let Some(path) = &json_path {
        let json = serde_json::to_string_pretty(&report).map_err(|e| Error::Usage(e.to_string()))?;
        write_file(path, json.as_bytes())?;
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

fn plan_shards(scene: &bumpbake::batch::Scene, count: usize, json: Option<&Path>) -> Result<(), Error> {
    if count == 0 {
        return Err(Error::Usage("--plan-shards needs at least 1 shard".into()));
    }
    let plan = bumpbake::batch::plan_shards(scene, count);
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&plan).map_err(|e| Error::Usage(e.to_string()))?;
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

fn merge_reports(scene: &bumpbake::batch::Scene, dir: &Path, json: Option<&Path>, quiet: bool) -> Result<(), Error> {
    use bumpbake::batch::Status;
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
    let merged = bumpbake::batch::merge_reports(scene, &files)?;
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&merged).map_err(|e| Error::Usage(e.to_string()))?;
        write_file(path, text.as_bytes())?;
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
    if failed.is_empty() { Ok(()) } else { Err(Error::JobsFailed { count: failed.len() }) }
}
