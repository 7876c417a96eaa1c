//! The scene file: a TOML list of bake jobs with shared defaults, resolved into [`Job`]s.
//!
//! Paths are relative to the scene file's directory. Unknown keys and bad values are errors
//! naming the file, the line and the key.

use crate::error::{Error, Result};
use crate::io::{Channel, Compression, DecodeOptions, EncodeOptions, ExrDepth, PngBits, PngCompression};
use crate::math::shading::{PreviewSettings, Space, View};
use crate::math::{Kernel, Wrap};
use crate::settings::{BakeSettings, Green, Outputs, Scale, ScaleKey, Surface, UvTransform};
use serde::Deserialize;
use std::path::{Component, Path, PathBuf};
use toml::Spanned;

type S<T> = Option<Spanned<T>>;

/// One `[defaults]` or `[[job]]` table, every key optional.
#[derive(Debug, Default, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct Spec {
    input: S<String>,
    output_dir: S<String>,
    outputs: S<Vec<String>>,
    normal_exr: S<String>,
    normal_png: S<String>,
    derivatives: S<String>,
    preview: S<String>,
    kernel: S<String>,
    strength: S<f64>,
    texel_size: S<Vec<f64>>,
    height_range: S<f64>,
    wrap: S<String>,
    wrap_u: S<String>,
    wrap_v: S<String>,
    green: S<String>,
    channel: S<String>,
    invert: S<bool>,
    srgb: S<bool>,
    replace_nonfinite: S<f64>,
    surface: S<String>,
    radius: S<f64>,
    uv_scale: S<Vec<f64>>,
    uv_offset: S<Vec<f64>>,
    uv_rotate: S<f64>,
    depth: S<String>,
    compression: S<String>,
    bits: S<i64>,
    png_compression: S<String>,
    mesh: S<String>,
    space: S<String>,
    padding: S<i64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    #[serde(default)]
    defaults: Spec,
    #[serde(default)]
    job: Vec<Spanned<Spec>>,
}

/// What a job writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OutputKind {
    /// The normal map as EXR.
    NormalExr,
    /// The normal map as PNG.
    NormalPng,
    /// B_u, B_v as EXR.
    Derivatives,
    /// A lit preview PNG.
    Preview,
}

impl OutputKind {
    const ALL: [OutputKind; 4] = [OutputKind::NormalExr, OutputKind::NormalPng, OutputKind::Derivatives, OutputKind::Preview];

    /// The key naming it in `outputs` and its template.
    pub fn key(self) -> &'static str {
        match self {
            OutputKind::NormalExr => "normal_exr",
            OutputKind::NormalPng => "normal_png",
            OutputKind::Derivatives => "derivatives",
            OutputKind::Preview => "preview",
        }
    }

    fn default_template(self) -> &'static str {
        match self {
            OutputKind::NormalExr => "{stem}_n.exr",
            OutputKind::NormalPng => "{stem}_n.png",
            OutputKind::Derivatives => "{stem}_d.exr",
            OutputKind::Preview => "{stem}_preview.png",
        }
    }
}

/// One output of a job.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JobOutput {
    /// Its kind.
    pub kind: OutputKind,
    /// Where it goes, under the output root.
    pub path: PathBuf,
    /// The same path relative to the output root (for reports and the cache).
    pub relative: PathBuf,
}

/// One resolved bake: an input file, its settings, and its outputs.
#[derive(Debug, Clone)]
pub struct Job {
    /// Position in the scene's job list (after glob expansion), from 0.
    pub index: usize,
    /// The height map.
    pub input: PathBuf,
    /// The input relative to the scene's directory, as the report shows it.
    pub input_display: String,
    /// Line of the `[[job]]` table it came from.
    pub line: usize,
    /// The math.
    pub settings: BakeSettings,
    /// Decoding.
    pub decode: DecodeOptions,
    /// Replace NaN/±Inf heights with this value instead of refusing the map.
    pub replace_nonfinite: Option<f32>,
    /// Encoding.
    pub encode: EncodeOptions,
    /// The preview, when one is asked for.
    pub preview: Option<PreviewSettings>,
    /// Outputs, in [`OutputKind`] order.
    pub outputs: Vec<JobOutput>,
    /// A problem that fails this job before it runs (an input pattern matching nothing).
    pub problem: Option<String>,
    /// The mesh whose UV layout and frames the job bakes through, if any.
    pub mesh: Option<JobMesh>,
}

/// A job's mesh (`mesh`, `space` and `padding` in the scene).
#[derive(Debug, Clone, PartialEq)]
pub struct JobMesh {
    /// The mesh file.
    pub path: PathBuf,
    /// The path as the scene gives it (what the cache fingerprints).
    pub display: String,
    /// Scale, padding, space.
    pub job: crate::bake::MeshJob,
}

impl Job {
    /// Which results the bake must produce.
    pub fn bake_outputs(&self) -> Outputs {
        let has = |k: OutputKind| self.outputs.iter().any(|o| o.kind == k);
        Outputs {
            normals: has(OutputKind::NormalExr) || has(OutputKind::NormalPng) || has(OutputKind::Preview),
            derivatives: has(OutputKind::Derivatives),
        }
    }
}

/// A parsed scene.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The scene file.
    pub path: PathBuf,
    /// Where outputs go (`output_dir` of `[defaults]`, relative to the scene's directory).
    pub output_root: PathBuf,
    /// Every job, in order.
    pub jobs: Vec<Job>,
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].bytes().filter(|&b| b == b'\n').count() + 1
}

impl Scene {
    /// Reads and resolves a scene file.
    pub fn load(path: &Path) -> Result<Scene> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let err = |offset: usize, key: &str, message: String| Error::Scene {
            path: path.to_path_buf(),
            line: line_of(&text, offset),
            key: key.to_string(),
            message,
        };
        let file: SceneFile = toml::from_str(&text).map_err(|e| {
            let offset = e.span().map(|s| s.start).unwrap_or(0);
            let message = e.message().trim().to_string();
            // serde names an unknown key inside backquotes: report it as the key.
            let key = message
                .strip_prefix("unknown field `")
                .and_then(|m| m.split('`').next())
                .unwrap_or("-")
                .to_string();
            err(offset, &key, message)
        })?;
        let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf();
        if let Some(input) = &file.defaults.input {
            return Err(err(input.span().start, "input", "[defaults] cannot name an input; give each [[job]] one".into()));
        }
        let output_root = match &file.defaults.output_dir {
            Some(d) => dir.join(d.get_ref()),
            None => dir.clone(),
        };
        let mut jobs = Vec::new();
        for table in &file.job {
            let spec = table.get_ref();
            if let Some(d) = &spec.output_dir {
                return Err(err(d.span().start, "output_dir", "output_dir belongs in [defaults]: one output root per scene".into()));
            }
            let line = line_of(&text, table.span().start);
            let Some(input) = &spec.input else {
                return Err(err(table.span().start, "input", "every [[job]] needs an input (a path or a glob)".into()));
            };
            let resolved = resolve(&file.defaults, spec, &err)?;
            crate::bake::plan::validate_settings(&resolved.settings)
                .map_err(|e| err(table.span().start, "-", e.to_string()))?;
            let pattern = input.get_ref();
            let is_glob = pattern.contains(['*', '?', '[']);
            let mut inputs: Vec<PathBuf> = Vec::new();
            let mut problem = None;
            if is_glob {
                let full = dir.join(pattern);
                let paths = glob::glob(&full.to_string_lossy())
                    .map_err(|e| err(input.span().start, "input", format!("bad glob '{pattern}': {e}")))?;
                inputs.extend(paths.filter_map(|p| p.ok()).filter(|p| p.is_file()));
                inputs.sort();
                if inputs.is_empty() {
                    problem = Some(format!("no file matches the input pattern '{pattern}'"));
                    inputs.push(full);
                }
            } else {
                inputs.push(dir.join(pattern));
            }
            for input_path in inputs {
                let stem = input_path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
                let mut outputs = Vec::new();
                for (kind, template) in &resolved.outputs {
                    let relative = expand(template.get_ref(), &stem)
                        .map_err(|m| err(template.span().start, kind.key(), m))?;
                    outputs.push(JobOutput { kind: *kind, path: output_root.join(&relative), relative });
                }
                let input_display = input_path.strip_prefix(&dir).unwrap_or(&input_path).display().to_string();
                jobs.push(Job {
                    index: jobs.len(),
                    input: input_path,
                    input_display,
                    line,
                    settings: resolved.settings,
                    decode: resolved.decode,
                    replace_nonfinite: resolved.replace_nonfinite,
                    encode: resolved.encode,
                    preview: resolved.preview,
                    outputs,
                    problem: problem.clone(),
                    mesh: resolved.mesh.as_ref().map(|(display, job)| JobMesh { path: dir.join(display), display: display.clone(), job: *job }),
                });
            }
        }
        // No two jobs may write one file, and no job may overwrite an input.
        let mut seen: std::collections::HashMap<&Path, usize> = std::collections::HashMap::new();
        let inputs: std::collections::HashSet<&Path> = jobs.iter().map(|j| j.input.as_path()).collect();
        for job in &jobs {
            for o in &job.outputs {
                if let Some(other) = seen.insert(&o.relative, job.index) {
                    return Err(Error::Scene {
                        path: path.to_path_buf(),
                        line: job.line,
                        key: o.kind.key().into(),
                        message: format!(
                            "{} would be written twice (by {} and {})",
                            o.relative.display(),
                            jobs[other].input_display,
                            job.input_display
                        ),
                    });
                }
                if inputs.contains(o.path.as_path()) {
                    return Err(Error::Scene {
                        path: path.to_path_buf(),
                        line: job.line,
                        key: o.kind.key().into(),
                        message: format!("{} would overwrite an input", o.relative.display()),
                    });
                }
            }
        }
        Ok(Scene { path: path.to_path_buf(), output_root, jobs })
    }
}

/// Expands `{stem}` in an output template into a path that stays under the output root.
fn expand(template: &str, stem: &str) -> std::result::Result<PathBuf, String> {
    let mut out = String::new();
    let mut rest = template;
    while let Some(open) = rest.find('{') {
        out.push_str(&rest[..open]);
        let close = rest[open..].find('}').ok_or_else(|| format!("unclosed '{{' in template '{template}'"))? + open;
        match &rest[open + 1..close] {
            "stem" => out.push_str(stem),
            other => return Err(format!("unknown placeholder {{{other}}} in '{template}' (only {{stem}})")),
        }
        rest = &rest[close + 1..];
    }
    out.push_str(rest);
    let path = PathBuf::from(&out);
    let escapes = path.components().any(|c| !matches!(c, Component::Normal(_) | Component::CurDir));
    if out.is_empty() || escapes {
        return Err(format!("output '{out}' must be a relative path inside the output root (no '..', no absolute path)"));
    }
    Ok(path)
}

struct Resolved {
    settings: BakeSettings,
    decode: DecodeOptions,
    replace_nonfinite: Option<f32>,
    encode: EncodeOptions,
    preview: Option<PreviewSettings>,
    outputs: Vec<(OutputKind, Spanned<String>)>,
    mesh: Option<(String, crate::bake::MeshJob)>,
}

/// Job values override defaults; each value is checked where it stands.
fn resolve(d: &Spec, j: &Spec, err: &dyn Fn(usize, &str, String) -> Error) -> Result<Resolved> {
    macro_rules! pick {
        ($field:ident) => {
            j.$field.as_ref().or(d.$field.as_ref())
        };
    }
    fn parsed<T: std::str::FromStr<Err = String>>(
        v: Option<&Spanned<String>>,
        key: &str,
        err: &dyn Fn(usize, &str, String) -> Error,
    ) -> Result<Option<T>> {
        v.map(|s| s.get_ref().parse::<T>().map_err(|m| err(s.span().start, key, m))).transpose()
    }
    let number = |v: Option<&Spanned<f64>>, key: &str, positive: bool| -> Result<Option<f64>> {
        match v {
            Some(s) if !s.get_ref().is_finite() || (positive && *s.get_ref() <= 0.0) => Err(err(
                s.span().start,
                key,
                format!("{} must be a {}finite number", s.get_ref(), if positive { "positive " } else { "" }),
            )),
            Some(s) => Ok(Some(*s.get_ref())),
            None => Ok(None),
        }
    };
    let pair = |v: Option<&Spanned<Vec<f64>>>, key: &str| -> Result<Option<[f64; 2]>> {
        match v {
            None => Ok(None),
            Some(s) => match s.get_ref().as_slice() {
                [a] if a.is_finite() => Ok(Some([*a, *a])),
                [a, b] if a.is_finite() && b.is_finite() => Ok(Some([*a, *b])),
                _ => Err(err(s.span().start, key, "expected one or two finite numbers, e.g. [0.01, 0.02]".into())),
            },
        }
    };

    let kernel: Kernel = parsed(pick!(kernel), "kernel", err)?.unwrap_or_default();
    let green: Green = parsed(pick!(green), "green", err)?.unwrap_or_default();
    let channel: Channel = parsed(pick!(channel), "channel", err)?.unwrap_or_default();
    let depth: ExrDepth = parsed(pick!(depth), "depth", err)?.unwrap_or_default();
    let compression: Compression = parsed(pick!(compression), "compression", err)?.unwrap_or_default();
    let png_compression: PngCompression = parsed(pick!(png_compression), "png_compression", err)?.unwrap_or_default();
    let bits = match pick!(bits) {
        None => PngBits::Sixteen,
        Some(b) if *b.get_ref() == 8 => PngBits::Eight,
        Some(b) if *b.get_ref() == 16 => PngBits::Sixteen,
        Some(b) => return Err(err(b.span().start, "bits", format!("PNG bits must be 8 or 16, not {}", b.get_ref()))),
    };
    let uv = UvTransform {
        scale: pair(pick!(uv_scale), "uv_scale")?.unwrap_or([1.0, 1.0]),
        offset: pair(pick!(uv_offset), "uv_offset")?.unwrap_or([0.0, 0.0]),
        rotate_deg: number(pick!(uv_rotate), "uv_rotate", false)?.unwrap_or(0.0),
    };
    let default_wrap = if uv.is_identity() { Wrap::Clamp } else { Wrap::Repeat };
    let wrap: Wrap = parsed(pick!(wrap), "wrap", err)?.unwrap_or(default_wrap);
    let wrap_u: Wrap = parsed(pick!(wrap_u), "wrap_u", err)?.unwrap_or(wrap);
    let wrap_v: Wrap = parsed(pick!(wrap_v), "wrap_v", err)?.unwrap_or(wrap);

    let sphere = match pick!(surface) {
        None => false,
        Some(s) if s.get_ref() == "flat" => false,
        Some(s) if s.get_ref() == "sphere" => true,
        Some(s) => return Err(err(s.span().start, "surface", format!("unknown surface '{}' (flat or sphere)", s.get_ref()))),
    };
    let radius = number(pick!(radius), "radius", true)?.unwrap_or(1.0);
    let strength = number(pick!(strength), "strength", false)?;
    let texel = pair(pick!(texel_size), "texel_size")?;
    let height_range = number(pick!(height_range), "height_range", false)?;
    let mesh = match pick!(mesh) {
        None => {
            for (key, at) in [("space", pick!(space).map(|v| v.span().start)), ("padding", pick!(padding).map(|v| v.span().start))] {
                if let Some(at) = at {
                    return Err(err(at, key, format!("{key} goes with a mesh")));
                }
            }
            None
        }
        Some(m) => {
            let at = m.span().start;
            if sphere {
                return Err(err(pick!(surface).map_or(at, |v| v.span().start), "surface", "a mesh brings its own frames".into()));
            }
            if let Some(t) = pick!(texel_size) {
                return Err(err(t.span().start, "texel_size", "a mesh's texel size is its own; give strength or height_range".into()));
            }
            let object_space = match pick!(space) {
                None => true,
                Some(v) if v.get_ref() == "object" => true,
                Some(v) if v.get_ref() == "tangent" => false,
                Some(v) => return Err(err(v.span().start, "space", format!("unknown space '{}' (object or tangent)", v.get_ref()))),
            };
            let padding = match pick!(padding) {
                None => 16,
                Some(v) if (0..=256).contains(v.get_ref()) => *v.get_ref() as u32,
                Some(v) => return Err(err(v.span().start, "padding", format!("padding must be 0…256 texels, not {}", v.get_ref()))),
            };
            let scale = match (strength, height_range) {
                (_, Some(_)) if !object_space => {
                    return Err(err(pick!(height_range).map_or(at, |v| v.span().start), "height_range", "height_range is physical and needs space = \"object\"".into()))
                }
                (_, Some(h)) => crate::math::mesh::MeshScale::HeightRange(h),
                (s, None) => crate::math::mesh::MeshScale::Strength(s.unwrap_or(Scale::DEFAULT_STRENGTH)),
            };
            Some((m.get_ref().clone(), crate::bake::MeshJob { scale, padding, object_space }))
        }
    };
    let scale = match &mesh {
        Some((_, m)) => match m.scale {
            crate::math::mesh::MeshScale::Strength(s) => Ok(Scale::strength(s)),
            crate::math::mesh::MeshScale::HeightRange(_) => Ok(Scale::strength(1.0)),
        },
        None => Scale::resolve(strength, texel, height_range, sphere),
    };
    let scale = scale.map_err(|(key, message)| {
        let (name, at) = match key {
            ScaleKey::Strength => ("strength", pick!(strength).map(|s| s.span().start)),
            ScaleKey::TexelSize => ("texel_size", pick!(texel_size).map(|s| s.span().start)),
            ScaleKey::HeightRange => ("height_range", pick!(height_range).map(|s| s.span().start)),
        };
        err(at.unwrap_or(0), name, message)
    })?;
    let surface = if sphere { Surface::Sphere { radius } } else { Surface::TANGENT };
    let settings = BakeSettings { kernel, wrap_u, wrap_v, scale, green, surface, uv };
    let replace_nonfinite = number(pick!(replace_nonfinite), "replace_nonfinite", false)?.map(|v| v as f32);

    let outputs_spec = pick!(outputs);
    let wanted: Vec<OutputKind> = match outputs_spec {
        None => vec![OutputKind::NormalExr],
        Some(list) => {
            let mut kinds = Vec::new();
            for name in list.get_ref() {
                let kind = OutputKind::ALL.into_iter().find(|k| k.key() == name).ok_or_else(|| {
                    err(list.span().start, "outputs", format!("unknown output '{name}' (normal_exr, normal_png, derivatives, preview)"))
                })?;
                if !kinds.contains(&kind) {
                    kinds.push(kind);
                }
            }
            if kinds.is_empty() {
                return Err(err(list.span().start, "outputs", "a job must write at least one output".into()));
            }
            kinds.sort();
            kinds
        }
    };
    let mut outputs = Vec::new();
    for kind in wanted {
        let template = match kind {
            OutputKind::NormalExr => pick!(normal_exr),
            OutputKind::NormalPng => pick!(normal_png),
            OutputKind::Derivatives => pick!(derivatives),
            OutputKind::Preview => pick!(preview),
        };
        let template = template.cloned().unwrap_or_else(|| Spanned::new(0..0, kind.default_template().to_string()));
        let ext_ok = match kind {
            OutputKind::NormalExr | OutputKind::Derivatives => template.get_ref().to_ascii_lowercase().ends_with(".exr"),
            OutputKind::NormalPng | OutputKind::Preview => template.get_ref().to_ascii_lowercase().ends_with(".png"),
        };
        if !ext_ok {
            return Err(err(template.span().start, kind.key(), format!("'{}' has the wrong extension for {}", template.get_ref(), kind.key())));
        }
        outputs.push((kind, template));
    }
    if mesh.is_some() && outputs.iter().any(|(k, _)| *k == OutputKind::Derivatives) {
        return Err(err(pick!(outputs).map_or(0, |v| v.span().start), "outputs", "derivatives are not written for a mesh job".into()));
    }
    let preview = outputs.iter().any(|(k, _)| *k == OutputKind::Preview).then(|| PreviewSettings {
        view: if sphere { View::Sphere } else { View::Plane },
        space: if sphere || mesh.as_ref().is_some_and(|(_, m)| m.object_space) { Space::Object } else { Space::Tangent },
        ..PreviewSettings::default()
    });
    Ok(Resolved {
        settings,
        decode: DecodeOptions {
            channel,
            invert: pick!(invert).map(|b| *b.get_ref()).unwrap_or(false),
            srgb: pick!(srgb).map(|b| *b.get_ref()).unwrap_or(false),
        },
        replace_nonfinite,
        encode: EncodeOptions { depth, compression, bits, png_compression },
        preview,
        outputs,
        mesh,
    })
}
