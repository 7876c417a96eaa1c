//! The scene file: a TOML list of bake jobs with shared defaults, each table read into the one
//! [`JobSpec`] (its keys are the flags' names) and resolved like `bake`'s flags.
//!
//! Paths are relative to the scene file's directory. Unknown keys and bad values are errors
//! naming the file, the line and the key. Beyond the bake's settings a scene has its own keys:
//! `input` (a path or a glob), `layer` (the `[[job.layer]]` tables), `output_dir` (in `[defaults]`), `outputs` (which files) and the
//! templates naming them (`normal_exr`, `normal_png`, `normal_dds`, `normal_ktx2`,
//! `derivatives`, `preview`, `roughness_dds`, `roughness_ktx2`, `roughness_exr`,
//! `roughness_png`, `output`, `roughness`). Every one of them is a template: `{stem}` is the
//! input's file stem.

use crate::error::{Error, Result};
use crate::io::{Content, Output};
use crate::job::{resolve, spec_from_table, Job, JobSpec, LayerSpec, Origin};
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Component, Path, PathBuf};
use toml::{Spanned, Value};

type Table = BTreeMap<String, Spanned<Value>>;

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
const SCENE_KEYS: [&str; 16] = [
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
];

/// The files `outputs` can list, with their template keys and default templates.
const KINDS: [(&str, Content, &str); 10] = [
    ("normal_exr", Content::NormalExr, "{stem}_n.exr"),
    ("normal_png", Content::NormalPng, "{stem}_n.png"),
    ("normal_dds", Content::NormalDds, "{stem}_n.dds"),
    ("normal_ktx2", Content::NormalKtx2, "{stem}_n.ktx2"),
    ("derivatives", Content::Derivatives, "{stem}_d.exr"),
    ("preview", Content::Preview, "{stem}_preview.png"),
    ("roughness_dds", Content::RoughnessDds, "{stem}_r.dds"),
    ("roughness_ktx2", Content::RoughnessKtx2, "{stem}_r.ktx2"),
    ("roughness_exr", Content::RoughnessExr, "{stem}_r.exr"),
    ("roughness_png", Content::RoughnessPng, "{stem}_r.png"),
];

/// One job of a scene.
#[derive(Debug, Clone)]
pub struct SceneJob {
    /// Position in the scene's job list (after glob expansion), from 0.
    pub index: usize,
    /// Line of the `[[job]]` table it came from.
    pub line: usize,
    /// The bake, resolved; its outputs are named relative to the output root.
    pub job: Job,
    /// A problem that fails this job before it runs (an input pattern matching nothing).
    pub problem: Option<String>,
    /// Each output's path with the key that named it, as the scene wrote it, and that key's
    /// line: what an error about the file points at.
    pub written_by: BTreeMap<PathBuf, (String, usize)>,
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
    let mut specs = Vec::new();
    for (i, table) in tables.iter().enumerate() {
        let Value::Table(table) = table else { return Err("expected [[job.layer]] tables".into()) };
        let mut pairs = Vec::new();
        for (key, v) in table {
            let text = match v {
                Value::Boolean(b) => b.to_string(),
                v => crate::job::table::text(v)
                    .ok_or_else(|| format!("layer {}: {key}: expected a string, a number or a list of them", i + 1))?,
            };
            let text = match key.as_str() {
                "input" | "mask" => dir.join(text).display().to_string(),
                _ => text,
            };
            pairs.push((key.clone(), text));
        }
        let spec = LayerSpec::from_pairs(pairs.iter().map(|(k, v)| (k.as_str(), v.as_str())));
        specs.push(spec.map_err(|m| format!("layer {}: {m}", i + 1))?);
    }
    Ok(specs)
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
        let settings_of = |t: &Table| -> BTreeMap<String, Value> {
            t.iter().filter(|(k, _)| !SCENE_KEYS.contains(&k.as_str())).map(|(k, v)| (k.clone(), v.get_ref().clone())).collect()
        };
        spec_from_table(&settings_of(&file.defaults), &Origin::Scene { path: path.to_path_buf(), lines: lines(&file.defaults), table: 1 })?;
        let mut scene = Scene { path: path.to_path_buf(), output_root, jobs: Vec::new(), notes: Vec::new() };
        let mut candidates = Vec::new();
        for table in &file.job {
            let line = line_of(&text, table.span().start);
            let job_table = table.get_ref();
            if let Some(d) = job_table.get("output_dir") {
                return Err(err(d.span().start, "output_dir", "output_dir belongs in [defaults]: one output root per scene".into()));
            }
            let Some(input) = job_table.get("input") else {
                return Err(err(table.span().start, "input", "every [[job]] needs an input (a path or a glob)".into()));
            };
            let Some(pattern) = input.get_ref().as_str() else {
                return Err(err(input.span().start, "input", "expected a path or a glob".into()));
            };
            let mut merged = file.defaults.clone();
            merged.extend(job_table.iter().map(|(k, v)| (k.clone(), v.clone())));
            let origin = Origin::Scene { path: path.to_path_buf(), lines: lines(&merged), table: line };
            let mut spec = spec_from_table(&settings_of(&merged), &origin)?;
            spec.mesh = spec.mesh.map(|m| dir.join(m));
            if let Some(layers) = job_table.get("layer") {
                spec.layer = layer_specs(layers.get_ref(), &dir).map_err(|m| err(layers.span().start, "layer", m))?;
            }
            let templates = templates(&merged, &err)?;
            let (inputs, problem) = expand_input(&dir, pattern, &err, input.span().start)?;
            let mesh_name = merged.get("mesh").and_then(|v| v.get_ref().as_str()).map(String::from);
            let glob = pattern.contains(['*', '?', '[']);
            candidates.push(Candidate { line, spec, origin, templates, inputs, problem, glob, pattern: pattern.to_string(), mesh_name });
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
            c.templates.iter().filter_map(|(_, t, _)| expand(t, &stem).ok()).map(|r| root.join(r)).collect()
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
        let inputs: HashSet<&Path> = self.jobs.iter().map(|j| j.job.input.as_path()).collect();
        for sj in &self.jobs {
            for o in &sj.job.outputs {
                let (key, line) = sj.written_by.get(&o.path).cloned().unwrap_or_else(|| (key_of(o.content).into(), sj.line));
                let err = |message| Error::Scene { path: self.path.clone(), line, key: key.clone(), message };
                if let Some(other) = seen.insert(o.path.as_path(), sj.index) {
                    let (a, b) = (&self.jobs[other].job.input_name, &sj.job.input_name);
                    return Err(err(format!("{} would be written twice (by {a} and {b})", o.name)));
                }
                if inputs.contains(o.path.as_path()) {
                    return Err(err(format!("{} would overwrite an input", o.name)));
                }
            }
        }
        Ok(())
    }

    /// Adds the job of one input of a candidate.
    fn push(&mut self, dir: &Path, c: &Candidate, input: PathBuf) -> Result<()> {
        let stem = stem(&input);
        let mut spec: JobSpec = c.spec.clone();
        let mut written_by = BTreeMap::new();
        for (content, template, key) in &c.templates {
            let path = expand(template, &stem).map_err(|m| c.origin.err(key, m))?;
            let full = self.output_root.join(&path);
            written_by.insert(full.clone(), written(&c.origin, key));
            match content {
                Content::NormalExr | Content::NormalPng | Content::NormalDds | Content::NormalKtx2 => spec.output.push(full),
                Content::RoughnessDds | Content::RoughnessKtx2 | Content::RoughnessExr | Content::RoughnessPng => {
                    spec.roughness = Some(full)
                }
                Content::Derivatives => spec.derivatives = Some(full),
                Content::Preview => spec.preview = Some(full),
            }
        }
        let input_name = input.strip_prefix(dir).unwrap_or(&input).display().to_string();
        let mut job = resolve(&spec, input, input_name, &c.origin)?;
        // Reports and the cache name outputs under the root, and the mesh as the scene does.
        for o in &mut job.outputs {
            if let Ok(r) = o.path.strip_prefix(&self.output_root) {
                o.name = r.display().to_string();
            }
        }
        if let (Some(m), Some(given)) = (&mut job.mesh, &c.mesh_name) {
            m.name = given.clone();
        }
        self.jobs.push(SceneJob { index: self.jobs.len(), line: c.line, job, problem: c.problem.clone(), written_by });
        Ok(())
    }
}

/// A `[[job]]` table before its inputs are resolved.
struct Candidate {
    line: usize,
    spec: JobSpec,
    origin: Origin,
    /// (content, template, key), normal maps first.
    templates: Vec<(Content, String, String)>,
    inputs: Vec<PathBuf>,
    problem: Option<String>,
    glob: bool,
    pattern: String,
    /// The mesh as the scene names it (what reports and the cache show).
    mesh_name: Option<String>,
}

/// The key that named an output of template key `key` as the scene wrote it, and its line: the
/// key itself where given, else the `outputs` list that asked for its default, else the job's
/// table.
fn written(origin: &Origin, key: &str) -> (String, usize) {
    let Origin::Scene { lines, table, .. } = origin else { return (key.to_string(), 0) };
    match (lines.get(key), lines.get("outputs")) {
        (Some(&line), _) => (key.to_string(), line),
        (None, Some(&line)) => ("outputs".to_string(), line),
        (None, None) => (key.to_string(), *table),
    }
}

/// The output key naming a content in `outputs`.
fn key_of(content: Content) -> &'static str {
    KINDS.iter().find(|(_, c, _)| *c == content).map_or("output", |(k, _, _)| k)
}

fn stem(input: &Path) -> String {
    input.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
}

/// The templates of the files a job writes: those `outputs` lists (default: `normal_exr`),
/// then the `output` list.
fn templates(t: &Table, err: &dyn Fn(usize, &str, String) -> Error) -> Result<Vec<(Content, String, String)>> {
    let string = |key: &str| -> Result<Option<String>> {
        match t.get(key) {
            None => Ok(None),
            Some(v) => {
                v.get_ref().as_str().map(|s| Some(s.to_string())).ok_or_else(|| err(v.span().start, key, "expected a path template".into()))
            }
        }
    };
    let strings = |key: &str| -> Result<Option<(Vec<String>, usize)>> {
        match t.get(key) {
            None => Ok(None),
            Some(v) => {
                let list = v.get_ref().as_array().and_then(|a| a.iter().map(|s| s.as_str().map(String::from)).collect::<Option<Vec<_>>>());
                list.map(|l| Some((l, v.span().start))).ok_or_else(|| err(v.span().start, key, "expected a list of strings".into()))
            }
        }
    };
    let explicit = strings("output")?;
    let mut kinds: Vec<Content> = Vec::new();
    match strings("outputs")? {
        None if explicit.is_some() => {}
        None => kinds.push(Content::NormalExr),
        Some((list, at)) => {
            for name in list {
                let (_, kind, _) = KINDS
                    .iter()
                    .find(|(k, _, _)| *k == name)
                    .ok_or_else(|| err(at, "outputs", format!("unknown output '{name}' (normal_exr, normal_png, normal_dds, normal_ktx2, derivatives, preview, roughness_dds, roughness_ktx2, roughness_exr, roughness_png)")))?;
                if !kinds.contains(kind) {
                    kinds.push(*kind);
                }
            }
            if kinds.is_empty() && explicit.is_none() {
                return Err(err(at, "outputs", "a job must write at least one output".into()));
            }
            kinds.sort();
        }
    }
    let mut out = Vec::new();
    for (key, kind, default) in KINDS {
        if !kinds.contains(&kind) {
            continue;
        }
        let template = string(key)?.unwrap_or_else(|| default.to_string());
        if let Err(message) = Output::new(PathBuf::from(&template), kind).check_extension() {
            return Err(err(t.get(key).map_or(0, |v| v.span().start), key, message));
        }
        out.push((kind, template, key.to_string()));
    }
    if let Some(template) = string("roughness")? {
        let at = t.get("roughness").map_or(0, |v| v.span().start);
        if out.iter().any(|(k, _, _)| k.is_roughness()) {
            return Err(err(at, "roughness", "give a roughness template or a roughness_* output in outputs, not both".into()));
        }
        let content = Content::roughness_for(Path::new(&template)).map_err(|m| err(at, "roughness", m))?;
        out.push((content, template, "roughness".into()));
    }
    // Explicit normal-map templates come after the listed normal maps, before the rest.
    if let Some((list, at)) = explicit {
        let normals = out.iter().take_while(|(k, _, _)| k.normal_format().is_some()).count();
        for (i, template) in list.into_iter().enumerate() {
            let content = Content::normals_for(Path::new(&template)).map_err(|e| err(at, "output", e.to_string()))?;
            out.insert(normals + i, (content, template, "output".into()));
        }
    }
    Ok(out)
}

/// The files a job's input names: the path, or a glob's matches in order.
fn expand_input(
    dir: &Path,
    pattern: &str,
    err: &dyn Fn(usize, &str, String) -> Error,
    at: usize,
) -> Result<(Vec<PathBuf>, Option<String>)> {
    if !pattern.contains(['*', '?', '[']) {
        return Ok((vec![dir.join(pattern)], None));
    }
    let full = dir.join(pattern);
    let paths = glob::glob(&full.to_string_lossy()).map_err(|e| err(at, "input", format!("bad glob '{pattern}': {e}")))?;
    let mut inputs: Vec<PathBuf> = paths.filter_map(|p| p.ok()).filter(|p| p.is_file()).collect();
    inputs.sort();
    if inputs.is_empty() {
        return Ok((vec![full], Some(format!("no file matches the input pattern '{pattern}'"))));
    }
    Ok((inputs, None))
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
