//! The scene file: a TOML list of jobs with shared defaults, each table read into the one
//! [`JobSpec`] (its keys are the flags' names) and resolved like `bake`'s flags; a job whose
//! `outputs` list `height_exr` or `height_png` integrates a normal map instead, its table read
//! into the one [`HeightSpec`] (`height`'s flags) and resolved like them.
//!
//! Paths are relative to the scene file's directory. Unknown keys and bad values are errors
//! naming the file, the line and the key. Beyond the bake's settings a scene has its own keys:
//! `input` (a path or a glob), `layer` (the `[[job.layer]]` tables), `output_dir` (in `[defaults]`), `outputs` (which files) and the
//! templates naming them (`normal_exr`, `normal_png`, `normal_dds`, `normal_ktx2`,
//! `derivatives`, `preview`, `roughness_dds`, `roughness_ktx2`, `roughness_exr`,
//! `roughness_png`, `ao_exr`, `ao_png`, `curvature_exr`, `curvature_png`, `output`,
//! `roughness`, `ao`, `curvature`, and a height job's `height_exr`, `height_png`, with
//! its `residual` and `json`). Every one of them is a template: `{stem}` is the input's file
//! stem.

use super::scene_transfer::{place_transfer, transfer_table, transfer_templates};
use super::templates::{expand, expand_input, height_outputs, height_templates, stem, templates, written, Table};
use crate::error::{Error, Result};
use crate::io::Content;
use crate::job::{
    is_transfer_setting, transfer_spec_from_table, TransferPlan, TransferSpec,
    height_spec_from_table, is_setting, resolve, resolve_height, spec_from_table, HeightJob, HeightSpec, Job, JobSpec, LayerSpec, Origin,
};
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Path, PathBuf};
use toml::{Spanned, Value};

/// The folder under an output root where the up-to-date stamps live (never an input).
pub const CACHE_DIR: &str = ".bumpbake-cache";

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    #[serde(default)]
    defaults: Table,
    #[serde(default)]
    job: Vec<Spanned<Table>>,
}

/// The scene's own keys, which are not bake settings.
const SCENE_KEYS: [&str; 24] = [
    "input",
    "layer",
    "output_dir",
    "outputs",
    "normal_exr",
    "normal_png",
    "normal_dds",
    "normal_ktx2",
    "output",
    "derivatives",
    "preview",
    "roughness_dds",
    "roughness_ktx2",
    "roughness_exr",
    "roughness_png",
    "roughness",
    "ao_exr",
    "ao_png",
    "ao",
    "curvature_exr",
    "curvature_png",
    "curvature",
    "height_exr",
    "height_png",
];

/// What a scene job does.
#[derive(Debug, Clone)]
pub enum Task {
    /// Bake a height map into normals (and what else the job writes).
    Bake(Box<Job>),
    /// Integrate a normal map back into heights.
    Height(Box<HeightJob>),
    /// Bake a high mesh into a low mesh's layout by rays (`mesh` and `high`, no `input`).
    Transfer(Box<TransferPlan>),
}

/// One job of a scene.
#[derive(Debug, Clone)]
pub struct SceneJob {
    /// Position in the scene's job list (after glob expansion), from 0.
    pub index: usize,
    /// Line of the `[[job]]` table it came from.
    pub line: usize,
    /// The job, resolved; its outputs are named relative to the output root.
    pub task: Task,
    /// The input, relative to the scene.
    pub input_name: String,
    /// Every file the job writes, with its name relative to the output root.
    pub files: Vec<(PathBuf, String)>,
    /// A problem that fails this job before it runs (an input pattern matching nothing).
    pub problem: Option<String>,
    /// Each output's path with the key that named it, as the scene wrote it, and that key's
    /// line: what an error about the file points at.
    pub written_by: BTreeMap<PathBuf, (String, usize)>,
}

impl SceneJob {
    /// The input file.
    pub fn input(&self) -> &Path {
        match &self.task {
            Task::Bake(job) => &job.input,
            Task::Height(job) => &job.input,
            Task::Transfer(plan) => &plan.low,
        }
    }

    /// The bake, for a bake job.
    pub fn bake(&self) -> Option<&Job> {
        match &self.task {
            Task::Bake(job) => Some(job),
            Task::Height(_) | Task::Transfer(_) => None,
        }
    }

    /// The names of the files it writes (relative to the output root).
    pub fn names(&self) -> Vec<String> {
        self.files.iter().map(|(_, n)| n.clone()).collect()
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
    pub jobs: Vec<SceneJob>,
    /// What a dry run should mention: files an input glob matched but that are not inputs.
    pub notes: Vec<String>,
}

/// The `[[job.layer]]` tables of a job as layer specs, their paths relative to the scene's
/// directory `dir`. Each key's value is read as its text, as the job's keys are.
fn layer_specs(value: &Value, dir: &Path) -> std::result::Result<Vec<LayerSpec>, String> {
    let Value::Array(tables) = value else { return Err("expected [[job.layer]] tables".into()) };
    let spec = |(i, table): (usize, &Value)| {
        let Value::Table(table) = table else { return Err("expected [[job.layer]] tables".to_string()) };
        crate::job::layer_from_table(table, Some(dir)).map_err(|m| format!("layer {}: {m}", i + 1))
    };
    tables.iter().enumerate().map(spec).collect()
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].bytes().filter(|&b| b == b'\n').count() + 1
}

impl Scene {
    /// Reads and resolves a scene file.
    pub fn load(path: &Path) -> Result<Scene> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Scene::parse(&text, path)
    }

    /// Reads and resolves a scene's TOML `text` as if it were the file `path`: its paths are
    /// relative to `path`'s folder, and errors name `path` and the line (a program's scene,
    /// given as tables, is its TOML in a folder of its choosing).
    pub fn parse(text: &str, path: &Path) -> Result<Scene> {
        let text = text.to_string();
        let err = |offset: usize, key: &str, message: String| Error::Scene {
            path: path.to_path_buf(),
            line: line_of(&text, offset),
            key: key.to_string(),
            message,
        };
        let file: SceneFile = toml::from_str(&text).map_err(|e| {
            let message = e.message().trim().to_string();
            // serde names an unknown key inside backquotes: report it as the key.
            let key = message.strip_prefix("unknown field `").and_then(|m| m.split('`').next()).unwrap_or("-").to_string();
            err(e.span().map(|s| s.start).unwrap_or(0), &key, message)
        })?;
        let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf();
        if let Some(input) = file.defaults.get("input") {
            return Err(err(input.span().start, "input", "[defaults] cannot name an input; give each [[job]] one".into()));
        }
        if let Some(layer) = file.defaults.get("layer") {
            return Err(err(layer.span().start, "layer", "layers belong to a job: give them as [[job.layer]] tables".into()));
        }
        let output_root = match file.defaults.get("output_dir").map(|d| (d, d.get_ref().as_str())) {
            Some((_, Some(d))) => dir.join(d),
            Some((d, None)) => return Err(err(d.span().start, "output_dir", "expected a directory name".into())),
            None => dir.clone(),
        };
        // The defaults are checked on their own, so a bad key there fails even with no job.
        let lines = |t: &Table| -> BTreeMap<String, usize> { t.iter().map(|(k, v)| (k.clone(), line_of(&text, v.span().start))).collect() };
        // A job's settings: its own keys (all of them settings of its kind, or the scene's), and
        // those of `[defaults]` its kind has (`keep`).
        let settings_of = |defaults: &Table, job: &Table, keep: fn(&str) -> bool| -> BTreeMap<String, Value> {
            let own = job.iter().filter(|(k, _)| !SCENE_KEYS.contains(&k.as_str()));
            let shared = defaults.iter().filter(|(k, _)| !SCENE_KEYS.contains(&k.as_str()) && keep(k) && !job.contains_key(*k));
            own.chain(shared).map(|(k, v)| (k.clone(), v.get_ref().clone())).collect()
        };
        let bake_key = |k: &str| is_setting(k).0;
        let height_key = |k: &str| is_setting(k).1;
        let transfer_key = |k: &str| is_transfer_setting(k);
        // The defaults are checked on their own, so a bad key there fails even with no job: each
        // key must be a setting of a bake or of a height job, with a value one of them takes.
        let origin = Origin::Scene { path: path.to_path_buf(), lines: lines(&file.defaults), table: 1 };
        for (key, value) in &file.defaults {
            if SCENE_KEYS.contains(&key.as_str()) {
                continue;
            }
            let one = BTreeMap::from([(key.clone(), value.get_ref().clone())]);
            let as_bake = spec_from_table(&one, &origin).map(|_| ());
            if as_bake.is_err() && height_key(key) {
                height_spec_from_table(&one, &origin)?;
            } else if as_bake.is_err() && transfer_key(key) {
                transfer_spec_from_table(&one, &origin)?;
            } else {
                as_bake?;
            }
        }
        let mut scene = Scene { path: path.to_path_buf(), output_root, jobs: Vec::new(), notes: Vec::new() };
        let mut candidates = Vec::new();
        for table in &file.job {
            let line = line_of(&text, table.span().start);
            let job_table = table.get_ref();
            if let Some(d) = job_table.get("output_dir") {
                return Err(err(d.span().start, "output_dir", "output_dir belongs in [defaults]: one output root per scene".into()));
            }
            let mut merged = file.defaults.clone();
            merged.extend(job_table.iter().map(|(k, v)| (k.clone(), v.clone())));
            let origin = Origin::Scene { path: path.to_path_buf(), lines: lines(&merged), table: line };
            if job_table.contains_key("high") && !job_table.contains_key("input") {
                let settings = settings_of(&file.defaults, job_table, transfer_key);
                candidates.push(transfer_candidate(&dir, line, &merged, job_table, settings, origin, &err)?);
                continue;
            }
            let Some(input) = job_table.get("input") else {
                return Err(err(table.span().start, "input", "every [[job]] needs an input (a path or a glob), or a mesh and a high mesh".into()));
            };
            let Some(pattern) = input.get_ref().as_str() else {
                return Err(err(input.span().start, "input", "expected a path or a glob".into()));
            };
            let kind = if height_outputs(&merged, &err)? {
                if let Some((key, v)) = job_table.iter().find(|(k, _)| !SCENE_KEYS.contains(&k.as_str()) && !height_key(k)) {
                    return Err(err(v.span().start, key, format!("`{key}` is not a setting of a height job (its input is a normal map)")));
                }
                let mut spec = height_spec_from_table(&settings_of(&file.defaults, job_table, height_key), &origin)?;
                // The AO and curvature templates (scene keys) name a height job's maps too.
                for (key, slot) in [("ao", &mut spec.maps.ao), ("curvature", &mut spec.maps.curvature)] {
                    if let Some(v) = merged.get(key) {
                        let text = v.get_ref().as_str().ok_or_else(|| err(v.span().start, key, "expected a path template".into()))?;
                        *slot = Some(PathBuf::from(text));
                    }
                }
                Kind::Height { spec: Box::new(spec), templates: height_templates(&merged, &err)? }
            } else {
                if let Some((key, v)) = job_table.iter().find(|(k, _)| !SCENE_KEYS.contains(&k.as_str()) && !bake_key(k) && height_key(k)) {
                    return Err(err(
                        v.span().start,
                        key,
                        format!("`{key}` is a setting of a height job: list height_exr or height_png in its outputs"),
                    ));
                }
                let mut spec = spec_from_table(&settings_of(&file.defaults, job_table, bake_key), &origin)?;
                spec.mesh = spec.mesh.map(|m| dir.join(m));
                // A pack's file channels are beside the scene; its file goes under the output root.
                for source in spec.pack.iter_mut().flat_map(|p| p.channels.iter_mut()) {
                    if let crate::job::PackSource::File(path, _, _) = source {
                        *path = dir.join(&*path);
                    }
                }
                if let Some(layers) = job_table.get("layer") {
                    spec.layer = layer_specs(layers.get_ref(), &dir).map_err(|m| err(layers.span().start, "layer", m))?;
                }
                Kind::Bake { spec: Box::new(spec), templates: templates(&merged, &err)? }
            };
            let (inputs, problem) = expand_input(&dir, pattern, &err, input.span().start)?;
            let mesh_name = merged.get("mesh").and_then(|v| v.get_ref().as_str()).map(String::from);
            let glob = pattern.contains(['*', '?', '[']);
            candidates.push(Candidate { line, kind, origin, inputs, problem, glob, pattern: pattern.to_string(), mesh_name });
        }
        scene.resolve(&dir, candidates)?;
        Ok(scene)
    }

    /// Resolves each candidate input, leaving out what a glob matched among the scene's own
    /// outputs and cache; then no two jobs may write one file, and none may overwrite an input.
    fn resolve(&mut self, dir: &Path, candidates: Vec<Candidate>) -> Result<()> {
        let root = &self.output_root;
        let outputs_of = |c: &Candidate, input: &Path| -> Vec<PathBuf> {
            let stem = stem(input);
            c.output_templates().into_iter().filter_map(|t| expand(t, &stem).ok()).map(|r| root.join(r)).collect()
        };
        let produced: HashSet<PathBuf> =
            candidates.iter().flat_map(|c| c.inputs.iter().flat_map(|i| outputs_of(c, i))).filter_map(|p| p.canonicalize().ok()).collect();
        let real_root = root.canonicalize().ok();
        let separate_root = real_root.as_ref().filter(|r| dir.canonicalize().ok().is_none_or(|d| !d.starts_with(r)));
        for c in candidates {
            let mut left_out = 0;
            for input in &c.inputs {
                let real = input.canonicalize().ok();
                let ours = real.as_ref().is_some_and(|p| {
                    produced.contains(p)
                        || p.components().any(|c| c.as_os_str() == CACHE_DIR)
                        || separate_root.is_some_and(|r| p.starts_with(r))
                });
                if c.glob && ours {
                    left_out += 1;
                    continue;
                }
                self.push(dir, &c, input.clone())?;
            }
            if left_out > 0 {
                self.notes.push(format!(
                    "input '{}' (line {}): left out {left_out} match(es) under the output root, among the scene's outputs or in a {CACHE_DIR} folder",
                    c.pattern, c.line
                ));
            }
        }
        let mut seen: HashMap<&Path, usize> = HashMap::new();
        let inputs: HashSet<&Path> = self.jobs.iter().map(|j| j.input()).collect();
        for sj in &self.jobs {
            for (file, name) in &sj.files {
                let (key, line) = sj.written_by.get(file).cloned().unwrap_or_else(|| ("output".into(), sj.line));
                let err = |message| Error::Scene { path: self.path.clone(), line, key: key.clone(), message };
                if let Some(other) = seen.insert(file.as_path(), sj.index) {
                    let (a, b) = (&self.jobs[other].input_name, &sj.input_name);
                    return Err(err(format!("{name} would be written twice (by {a} and {b})")));
                }
                if inputs.contains(file.as_path()) {
                    return Err(err(format!("{name} would overwrite an input")));
                }
            }
        }
        Ok(())
    }

    /// Adds the job of one input of a candidate.
    fn push(&mut self, dir: &Path, c: &Candidate, input: PathBuf) -> Result<()> {
        let stem = stem(&input);
        let root = &self.output_root;
        let mut written_by = BTreeMap::new();
        let mut place = |template: &str, key: &str| -> Result<PathBuf> {
            let full = root.join(expand(template, &stem).map_err(|m| c.origin.err(key, m))?);
            written_by.insert(full.clone(), written(&c.origin, key));
            Ok(full)
        };
        let input_name = input.strip_prefix(dir).unwrap_or(&input).display().to_string();
        let name = |p: &Path| p.strip_prefix(root).unwrap_or(p).display().to_string();
        let (task, files) = match &c.kind {
            Kind::Bake { spec, templates } => {
                let mut spec: JobSpec = (**spec).clone();
                for (content, template, key) in templates {
                    let full = place(template, key)?;
                    match content {
                        Content::NormalExr | Content::NormalPng | Content::NormalDds | Content::NormalKtx2 => spec.output.push(full),
                        Content::RoughnessDds | Content::RoughnessKtx2 | Content::RoughnessExr | Content::RoughnessPng => {
                            spec.textures.roughness = Some(full)
                        }
                        Content::Derivatives => spec.derivatives = Some(full),
                        Content::Preview => spec.preview = Some(full),
                        Content::AoExr | Content::AoPng => spec.maps.ao = Some(full),
                        Content::CurvatureExr | Content::CurvaturePng => spec.maps.curvature = Some(full),
                        // Packs are named by the `pack` setting, placed below.
                        Content::PackPng | Content::PackExr | Content::PackDds | Content::PackKtx2 => {}
                    }
                }
                for pack in &mut spec.pack {
                    let template = pack.path.display().to_string();
                    pack.path = place(&template, "pack")?;
                }
                let mut job = resolve(&spec, input, input_name.clone(), &c.origin)?;
                // Reports and the cache name outputs under the root, and the mesh as the scene does.
                for o in &mut job.outputs {
                    o.name = name(&o.path);
                }
                if let (Some(m), Some(given)) = (&mut job.mesh, &c.mesh_name) {
                    m.name = given.clone();
                }
                let files = job.outputs.iter().map(|o| (o.path.clone(), o.name.clone())).collect();
                (Task::Bake(Box::new(job)), files)
            }
            Kind::Height { spec, templates } => {
                let mut spec: HeightSpec = (**spec).clone();
                for (template, key) in templates {
                    spec.output.push(place(template, key)?);
                }
                // The residual and the JSON are named under the output root, as every output is;
                // the mask is an input, beside the scene.
                for (key, file) in [
                    ("residual", &mut spec.residual),
                    ("json", &mut spec.json),
                    ("ao", &mut spec.maps.ao),
                    ("curvature", &mut spec.maps.curvature),
                ] {
                    if let Some(template) = file.take() {
                        *file = Some(place(&template.to_string_lossy(), key)?);
                    }
                }
                spec.mask = spec.mask.map(|m| dir.join(m.to_string_lossy().replace("{stem}", &stem)));
                let job = resolve_height(&spec, input, &c.origin)?;
                let maps = job.ao.iter().map(|(p, _, _)| p).chain(job.curvature.iter().map(|(p, _, _)| p));
                let written = job.outputs.iter().map(|(p, _)| p).chain(&job.residual).chain(&job.json).chain(maps);
                let files = written.map(|p| (p.clone(), name(p))).collect();
                (Task::Height(Box::new(job)), files)
            }
            Kind::Transfer { spec, templates } => {
                let (plan, files) = place_transfer(spec, templates, dir, input, &c.origin, &mut place, &name)?;
                (Task::Transfer(Box::new(plan)), files)
            }
        };
        self.jobs.push(SceneJob { index: self.jobs.len(), line: c.line, task, input_name, files, problem: c.problem.clone(), written_by });
        Ok(())
    }
}

/// A transfer job's table (`mesh` the low mesh, `high` one path or a list, no `input`) as a
/// candidate (`scene_transfer.rs` reads it).
fn transfer_candidate(
    dir: &Path,
    line: usize,
    merged: &Table,
    job_table: &Table,
    settings: BTreeMap<String, Value>,
    origin: Origin,
    err: &dyn Fn(usize, &str, String) -> Error,
) -> Result<Candidate> {
    let (spec, templates, low) = transfer_table(merged, job_table, settings, &origin, &SCENE_KEYS, err)?;
    let kind = Kind::Transfer { spec: Box::new(spec), templates };
    Ok(Candidate { line, kind, origin, inputs: vec![dir.join(&low)], problem: None, glob: false, pattern: low.clone(), mesh_name: Some(low) })
}

/// A `[[job]]` table before its inputs are resolved.
struct Candidate {
    line: usize,
    kind: Kind,
    origin: Origin,
    inputs: Vec<PathBuf>,
    problem: Option<String>,
    glob: bool,
    pattern: String,
    /// The mesh as the scene names it (what reports and the cache show).
    mesh_name: Option<String>,
}

/// A candidate's settings and the templates of the files it writes.
enum Kind {
    /// A bake: (content, template, key), normal maps first.
    Bake { spec: Box<JobSpec>, templates: Vec<(Content, String, String)> },
    /// A height job: the heights' (template, key); the residual's and the JSON's templates are
    /// the spec's.
    Height { spec: Box<HeightSpec>, templates: Vec<(String, String)> },
    /// A transfer: its normal maps', preview's and roughness's (content, template, key); the
    /// misses', height's and position's templates are the spec's.
    Transfer { spec: Box<TransferSpec>, templates: Vec<(Content, String, String)> },
}

impl Candidate {
    /// Every output template.
    fn output_templates(&self) -> Vec<&str> {
        match &self.kind {
            // A pack's file is a template of its own (the `pack` setting).
            Kind::Bake { templates, spec } => {
                templates.iter().map(|(_, t, _)| t.as_str()).chain(spec.pack.iter().filter_map(|p| p.path.to_str())).collect()
            }
            Kind::Transfer { spec, templates } => transfer_templates(spec, templates),
            Kind::Height { spec, templates } => {
                let side =
                    [&spec.residual, &spec.json, &spec.maps.ao, &spec.maps.curvature].into_iter().flatten().filter_map(|p| p.to_str());
                templates.iter().map(|(t, _)| t.as_str()).chain(side).collect()
            }
        }
    }
}
