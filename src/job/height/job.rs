//! One height-from-normals job, from its flags to the files it writes:
//! [`HeightSpec`] (every setting, one name each, `None` when not given) → [`resolve_height`]
//! (every default and rule) → [`HeightJob`] → [`run_height`] (read, solve on the device,
//! re-bake for the residual, write each file atomically).

pub use crate::job::height::input::HeightInput;
use crate::job::height::input::InputRules;
use crate::job::settings::origin::Origin;
pub use crate::job::height::residual::ResidualStats;
use crate::job::height::residual::{rebake_angles, residual_stats};
use crate::bake::{HeightRequest, Heights};
use crate::error::{Error, Result};
use crate::io::{self, AtomicFile, Content, ExrDepth, PngBits};
use crate::math::ao::AoSettings;
use crate::math::curvature::CurvatureSettings;
use crate::math::layers::normal_slopes;
use crate::vocab::{BakeSettings, Green, Kernel, SampleDepth, Scale, Wrap};
use crate::Baker;
use std::path::PathBuf;
use std::time::{Duration, Instant};

#[cfg(feature = "cli")]
use crate::job::settings::numbers::{parse_f32_range, parse_texel_size};

/// Every setting of one height-from-normals job: the flags of `bumpbake height`. The bake's
/// settings (kernel, strength or texel size, edge rules, green) mean what they mean to `bake`.
#[allow(rustdoc::broken_intra_doc_links)]
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct HeightSpec {
    /// Output height map: .exr (the heights as they are, minimum 0) or .png (heights over their
    /// range, which is printed). Repeat for several.
    #[cfg_attr(feature = "cli", arg(short, long = "output", value_name = "OUT"))]
    pub output: Vec<PathBuf>,

    /// The kernel of the bake to invert [default: sobel].
    #[cfg_attr(feature = "cli", arg(short, long, value_name = "K"))]
    pub kernel: Option<Kernel>,

    /// The bake's slope scale: B = S·gradient [default: 1].
    #[cfg_attr(feature = "cli", arg(short, long, value_name = "S", value_parser = parse_f32_range, allow_negative_numbers = true))]
    pub strength: Option<f64>,

    /// World units per texel, X[,Y]: the heights come out in world units (bake them back with
    /// --texel-size X --height-range 1).
    #[cfg_attr(feature = "cli", arg(long, value_name = "X[,Y]", value_parser = parse_texel_size))]
    pub texel_size: Option<[f64; 2]>,

    /// The bake's edge rule for both axes: clamp, repeat or mirror [default: clamp].
    #[cfg_attr(feature = "cli", arg(long, value_name = "MODE"))]
    pub wrap: Option<Wrap>,

    /// Edge rule along X (columns), overriding --wrap.
    #[cfg_attr(feature = "cli", arg(long, value_name = "MODE"))]
    pub wrap_u: Option<Wrap>,

    /// Edge rule along Y (rows), overriding --wrap.
    #[cfg_attr(feature = "cli", arg(long, value_name = "MODE"))]
    pub wrap_v: Option<Wrap>,

    /// The normal map's green channel: up (OpenGL) or down (DirectX) [default: up].
    #[cfg_attr(feature = "cli", arg(long, value_name = "DIR"))]
    pub green: Option<Green>,

    /// Integrate only where this image (the map's size) is above 0.5: each island on its own,
    /// with minimum 0; heights outside are 0.
    #[cfg_attr(feature = "cli", arg(long, value_name = "M"))]
    pub mask: Option<PathBuf>,

    /// Also write, per texel, the angle in degrees between the input normal and the bake of the
    /// heights (EXR, channel Y): where the map is no surface's normal map.
    #[cfg_attr(feature = "cli", arg(long, value_name = "R.exr"))]
    pub residual: Option<PathBuf>,

    /// Also write what the solve found as JSON: the range, the iterations, the residual's mean,
    /// p99 and max.
    #[cfg_attr(feature = "cli", arg(long, value_name = "J"))]
    pub json: Option<PathBuf>,

    /// AO and curvature, as for `bake`.
    #[cfg_attr(feature = "cli", command(flatten))]
    pub maps: crate::job::settings::SurfaceMapSpec,

    /// EXR sample type of the heights: f16 or f32 [default: f32].
    #[cfg_attr(feature = "cli", arg(long, value_name = "D"))]
    pub depth: Option<ExrDepth>,

    /// PNG bits per sample: 8 or 16 [default: 16].
    #[cfg_attr(feature = "cli", arg(long, value_name = "N", value_parser = crate::job::settings::parse_bits))]
    pub bits: Option<PngBits>,

    /// Replace NaN and ±Inf texels with the flat normal (0, 0, 1) and say how many (default:
    /// refuse such a map).
    #[cfg_attr(feature = "cli", arg(long))]
    pub replace_nonfinite: bool,

    /// The relative residual of the normal equations conjugate gradients stop at (the transform
    /// solves are direct) [default: 1e-5].
    #[cfg_attr(feature = "cli", arg(long, value_name = "T", value_parser = parse_f32_range))]
    pub tolerance: Option<f64>,

    /// Refused: the inverse is defined on the tangent frame.
    #[cfg_attr(feature = "cli", arg(long, value_name = "S", hide = true))]
    pub surface: Option<String>,

    /// Refused: the inverse is defined on the tangent frame.
    #[cfg_attr(feature = "cli", arg(long, value_name = "MESH", hide = true))]
    pub mesh: Option<PathBuf>,

    /// Refused: the inverse is defined on the tangent frame.
    #[cfg_attr(feature = "cli", arg(long, value_name = "SPACE", hide = true))]
    pub space: Option<String>,
}

/// `bumpbake height`'s flags as a command of their own (what the scene keys are tested against).
#[cfg(all(feature = "cli", feature = "internals"))]
pub fn height_command() -> clap::Command {
    <HeightSpec as clap::Args>::augment_args(clap::Command::new("height").no_binary_name(true).disable_help_flag(true))
}

/// What a height map is written as.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum HeightFormat {
    /// The heights as they are.
    Exr,
    /// Heights over their range.
    Png,
}

/// A resolved height job: every default applied, every rule checked.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightJob {
    /// The normal map.
    pub input: PathBuf,
    /// Each output with its format.
    pub outputs: Vec<(PathBuf, HeightFormat)>,
    /// The bake to invert.
    pub kernel: Kernel,
    /// Its scale.
    pub scale: Scale,
    /// Its edge rules.
    pub wraps: [Wrap; 2],
    /// The normal map's green convention.
    pub green: Green,
    /// The mask.
    pub mask: Option<PathBuf>,
    /// The residual's file.
    pub residual: Option<PathBuf>,
    /// The JSON report's file.
    pub json: Option<PathBuf>,
    /// EXR sample type.
    pub depth: ExrDepth,
    /// PNG bits.
    pub bits: PngBits,
    /// Replace non-finite texels.
    pub replace_nonfinite: bool,
    /// The solve's tolerance.
    pub tolerance: f64,
    /// The AO file (of the integrated heights), its content and settings.
    pub ao: Option<(PathBuf, Content, AoSettings)>,
    /// The curvature file (from the normals), its content and settings.
    pub curvature: Option<(PathBuf, Content, CurvatureSettings)>,
}

/// Applies every default and rule to `spec` for the normal map `input`; errors are usage
/// errors (exit 2) naming the setting as `origin` names it (`--flag`, or a scene's key).
pub fn resolve_height(spec: &HeightSpec, input: PathBuf, origin: &Origin) -> Result<HeightJob> {
    let frame = "the inverse is defined on the tangent frame: a height comes from a tangent-space normal map";
    if let Some(s) = &spec.surface {
        return Err(origin.err("surface", format!("{s}: {frame}")));
    }
    if let Some(m) = &spec.mesh {
        return Err(origin.err("mesh", format!("{}: {frame}", m.display())));
    }
    if let Some(s) = &spec.space {
        return Err(origin.err("space", format!("{s}: {frame}")));
    }
    if spec.output.is_empty() {
        return Err(origin.err("output", "give at least one output height map (-o HEIGHT.exr or -o HEIGHT.png)"));
    }
    let mut outputs = Vec::new();
    for path in &spec.output {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let format = match ext.as_deref() {
            Some("exr") => HeightFormat::Exr,
            Some("png") => HeightFormat::Png,
            _ => return Err(origin.err("output", format!("{}: a height map is written as .exr or .png", path.display()))),
        };
        if io::same_file(path, &input) {
            return Err(origin.err("output", format!("{}: the output would overwrite the input", path.display())));
        }
        outputs.push((path.clone(), format));
    }
    if let Some(r) = &spec.residual {
        if r.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() != Some("exr") {
            return Err(origin.err("residual", format!("{}: the residual is written as .exr", r.display())));
        }
    }
    let height_range = spec.texel_size.map(|_| 1.0);
    let scale = Scale::resolve(spec.strength, spec.texel_size, height_range, false).map_err(|(key, m)| origin.err(key.name(), m))?;
    if scale.x == 0.0 || scale.y == 0.0 {
        return Err(origin.err("strength", "0: a bake of strength 0 is flat whatever the heights, so it has no inverse"));
    }
    let tolerance = spec.tolerance.unwrap_or(crate::bake::integrate::DEFAULT_TOLERANCE);
    if !(tolerance > 0.0 && tolerance < 1.0) {
        return Err(origin.err("tolerance", format!("{tolerance}: give a relative residual between 0 and 1")));
    }
    if spec.maps.ao.is_none() {
        let given = [("ao_radius", spec.maps.ao_radius.is_some()), ("ao_directions", spec.maps.ao_directions.is_some())];
        if let Some((key, _)) = given.iter().find(|(_, g)| *g) {
            return Err(origin.err(key, "goes with --ao"));
        }
    }
    if spec.maps.curvature.is_none() && spec.maps.curvature_radius.is_some() {
        return Err(origin.err("curvature_radius", "goes with --curvature"));
    }
    let gray = |key: &str, path: &Option<PathBuf>, curvature: bool| -> Result<Option<(PathBuf, Content)>> {
        let Some(path) = path else { return Ok(None) };
        let content = Content::gray_for(path, curvature).map_err(|m| origin.err(key, m))?;
        Ok(Some((path.clone(), content)))
    };
    let ao = match gray("ao", &spec.maps.ao, false)? {
        Some((p, c)) => Some((p, c, crate::job::resolve::ao_settings(spec.maps.ao_radius, spec.maps.ao_directions, spec.texel_size, origin)?)),
        None => None,
    };
    let curvature = match gray("curvature", &spec.maps.curvature, true)? {
        Some((p, c)) => Some((p, c, crate::job::resolve::curvature_settings(spec.maps.curvature_radius, spec.texel_size, origin)?)),
        None => None,
    };
    let wrap = spec.wrap.unwrap_or_default();
    Ok(HeightJob {
        input,
        outputs,
        kernel: spec.kernel.unwrap_or_default(),
        scale,
        wraps: [spec.wrap_u.unwrap_or(wrap), spec.wrap_v.unwrap_or(wrap)],
        green: spec.green.unwrap_or_default(),
        mask: spec.mask.clone(),
        residual: spec.residual.clone(),
        json: spec.json.clone(),
        depth: spec.depth.unwrap_or(ExrDepth::F32),
        bits: spec.bits.unwrap_or_default(),
        replace_nonfinite: spec.replace_nonfinite,
        tolerance,
        ao,
        curvature,
    })
}

/// What a height job did.
#[derive(Debug, Clone)]
pub struct HeightRun {
    /// The solve's heights and numbers.
    pub heights: Heights,
    /// The input's sample depth.
    pub depth: SampleDepth,
    /// Texels whose n_z was below the layers' floor and was raised to it.
    pub clamped: usize,
    /// Non-finite texels replaced by the flat normal.
    pub replaced: usize,
    /// The residual's statistics.
    pub residual: ResidualStats,
    /// Reading the normal map (and the mask).
    pub decode: Duration,
    /// Baking the heights back for the residual.
    pub rebake: Duration,
    /// Writing every file.
    pub encode: Duration,
}

impl HeightRun {
    /// What the run warns of, one line each (without the file): texels replaced and n_z raised.
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.replaced > 0 {
            out.push(format!("replaced {} non-finite texel(s) with the flat normal", self.replaced));
        }
        if self.clamped > 0 {
            out.push(format!(
                "{} texel(s) point along the surface or into it (n_z < 1/1024); their n_z was raised to 1/1024",
                self.clamped
            ));
        }
        out
    }

    /// The JSON report of `job`'s run.
    pub fn json(&self, job: &HeightJob) -> serde_json::Value {
        let h = &self.heights;
        serde_json::json!({
            "input": job.input.display().to_string(),
            "width": h.width,
            "height": h.height,
            "kernel": job.kernel.name(),
            "scale": [job.scale.x, job.scale.y],
            "wrap": [job.wraps[0].name(), job.wraps[1].name()],
            "green": format!("{:?}", job.green).to_lowercase(),
            "mask": job.mask.as_ref().map(|m| m.display().to_string()),
            "outputs": job.outputs.iter().map(|(p, _)| p.display().to_string()).collect::<Vec<_>>(),
            "range": h.range,
            "png_strength": job.scale.x * h.range,
            "solver": h.solver,
            "iterations": h.iterations,
            "relative_residual": h.relative_residual,
            "tolerance": job.tolerance,
            "clamped_nz": self.clamped,
            "replaced_nonfinite": self.replaced,
            "residual_deg": self.residual,
            "solve_ms": h.solve.as_secs_f64() * 1e3,
            "gpu_ms": h.gpu.map(|d| d.as_secs_f64() * 1e3),
        })
    }
}

impl HeightJob {
    /// What reading its input follows.
    fn input_rules(&self) -> InputRules<'_> {
        InputRules { input: &self.input, green: self.green, replace_nonfinite: self.replace_nonfinite, mask: self.mask.as_deref() }
    }
}

/// Reads and checks `job`'s normal map and mask, with no device: a map that is no normal map
/// fails here.
pub fn read_height_input(job: &HeightJob) -> Result<HeightInput> {
    crate::job::height::input::read(&job.input_rules())
}

/// Checks a normal map already in memory (`depth` as it was stored) as [`read_height_input`]
/// checks a file's, and reads `job`'s mask.
pub fn height_input(job: &HeightJob, map: crate::vocab::NormalMap, depth: SampleDepth) -> Result<HeightInput> {
    crate::job::height::input::from_map(&job.input_rules(), map, depth)
}

/// Reads `job`'s normal map (and mask), solves for the heights on `baker`'s device, bakes them
/// back for the residual, and writes every file, each atomically and only after everything was
/// computed.
pub fn run_height(baker: &mut Baker, job: &HeightJob) -> Result<HeightRun> {
    let input = read_height_input(job)?;
    solve_height(baker, job, input)
}

/// [`run_height`] on an input [`read_height_input`] read. The map is held once, as decoded: the
/// slopes go a row at a time to the device, and the heights are baked back band by band for
/// the residual, so a map of 8192² stays within 2 GiB.
pub fn solve_height(baker: &mut Baker, job: &HeightJob, input: HeightInput) -> Result<HeightRun> {
    let (w, h) = (input.width, input.height);
    let (depth, clamped, replaced, decode) = (input.depth, input.clamped, input.replaced, input.decode);
    let slope_row = |r: u32, out: &mut [[f32; 2]]| -> Result<()> {
        let mut normals = vec![[0.0f32; 3]; w as usize];
        input.normal_row(r, &mut normals);
        for (o, &n) in out.iter_mut().zip(&normals) {
            *o = normal_slopes(n);
        }
        Ok(())
    };
    let mut request = HeightRequest::new(w, h, &[], job.kernel, job.scale, job.wraps);
    request.rows = Some(&slope_row);
    request.mask = input.mask.as_deref();
    request.tolerance = job.tolerance;
    let mut heights = baker.integrate(&request)?;

    // The residual: the bake of the heights, the same way, band by band against the input.
    let t = Instant::now();
    let field = crate::HeightField::new(w, h, std::mem::take(&mut heights.texels), SampleDepth::F32)
        .ok_or_else(|| Error::Internal("the solve's heights have another size than the map".into()))?;
    let settings = BakeSettings { kernel: job.kernel, scale: job.scale, wrap_u: job.wraps[0], wrap_v: job.wraps[1], ..Default::default() };
    let mut angles = vec![0.0f32; w as usize * h as usize];
    rebake_angles(baker, &field, &settings, &input, &heights.islands, &mut angles)?;
    // The statistics sort the angles: a copy of them where the residual file is written.
    let residual = match job.residual {
        Some(_) => residual_stats(angles.clone(), &heights.islands),
        None => residual_stats(std::mem::take(&mut angles), &heights.islands),
    };
    let rebake = t.elapsed();

    let t = Instant::now();
    let mut files = Vec::new();
    for (path, format) in &job.outputs {
        let mut file = AtomicFile::create(path)?;
        match format {
            HeightFormat::Exr => io::write_height_exr(&mut file, w, h, field.texels(), job.depth)?,
            HeightFormat::Png => io::write_height_png(&mut file, w, h, field.texels(), heights.range, job.bits)?,
        }
        files.push(file);
    }
    if let Some(path) = &job.residual {
        let mut file = AtomicFile::create(path)?;
        io::write_height_exr(&mut file, w, h, &angles, ExrDepth::F32)?;
        files.push(file);
    }
    // AO of the heights, as the bake of them sees them; curvature straight from the normals.
    let write_gray = |path: &PathBuf, content: Content, map: &crate::GrayMap| -> Result<AtomicFile> {
        let mut file = AtomicFile::create(path)?;
        io::write_gray(&mut file, map, content, io::Compression::default(), job.bits)?;
        Ok(file)
    };
    if let Some((path, content, s)) = &job.ao {
        let map = baker.ao(&field, &settings, s)?.map;
        files.push(write_gray(path, *content, &map)?);
    }
    if let Some((path, content, s)) = &job.curvature {
        let map = baker.curvature(&input.normals(), &BakeSettings { green: job.green, ..settings }, s)?.map;
        files.push(write_gray(path, *content, &map)?);
    }
    drop(angles);
    heights.texels = field.into_texels();
    let run = HeightRun { heights, depth, clamped, replaced, residual, decode, rebake, encode: Duration::ZERO };
    if let Some(path) = &job.json {
        let mut file = AtomicFile::create(path)?;
        let text =
            serde_json::to_string_pretty(&run.json(job)).map_err(|e| Error::Internal(format!("cannot serialize the report: {e}")))?;
        std::io::Write::write_all(&mut file, text.as_bytes()).map_err(|e| Error::io(path, e))?;
        files.push(file);
    }
    // Every file is complete before any takes its name.
    for file in files {
        file.commit()?;
    }
    Ok(HeightRun { encode: t.elapsed(), ..run })
}
