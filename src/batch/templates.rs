//! A scene job's output templates: which files `outputs` lists, the keys naming them and their
//! defaults (a bake's normal maps, derivatives, preview and roughness; a height job's heights),
//! and `{stem}` expanded into a path that stays under the output root.

use crate::error::{Error, Result};
use crate::io::{Content, Output};
use crate::job::Origin;
use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};
use toml::{Spanned, Value};

/// A TOML table with each value's place in the file.
pub(super) type Table = BTreeMap<String, Spanned<Value>>;

/// The height files `outputs` can list (a height job's: its input is a normal map), with their
/// template keys and default templates.
const HEIGHT_KINDS: [(&str, &str); 2] = [("height_exr", "{stem}_h.exr"), ("height_png", "{stem}_h.png")];

/// The files `outputs` can list, with their template keys and default templates.
const KINDS: [(&str, Content, &str); 14] = [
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
    ("ao_exr", Content::AoExr, "{stem}_ao.exr"),
    ("ao_png", Content::AoPng, "{stem}_ao.png"),
    ("curvature_exr", Content::CurvatureExr, "{stem}_c.exr"),
    ("curvature_png", Content::CurvaturePng, "{stem}_c.png"),
];

/// The key that named an output of template key `key` as the scene wrote it, and its line: the
/// key itself where given, else the `outputs` list that asked for its default, else the job's
/// table.
pub(super) fn written(origin: &Origin, key: &str) -> (String, usize) {
    let Origin::Scene { lines, table, .. } = origin else { return (key.to_string(), 0) };
    match (lines.get(key), lines.get("outputs")) {
        (Some(&line), _) => (key.to_string(), line),
        (None, Some(&line)) => ("outputs".to_string(), line),
        (None, None) => (key.to_string(), *table),
    }
}

/// The templates of the files a job writes: those `outputs` lists (default: `normal_exr`),
/// then the `output` list.
pub(super) fn templates(t: &Table, err: &dyn Fn(usize, &str, String) -> Error) -> Result<Vec<(Content, String, String)>> {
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
                    .ok_or_else(|| err(at, "outputs", format!("unknown output '{name}' (normal_exr, normal_png, normal_dds, normal_ktx2, derivatives, preview, roughness_dds, roughness_ktx2, roughness_exr, roughness_png, ao_exr, ao_png, curvature_exr, curvature_png)")))?;
                if !kinds.contains(kind) {
                    kinds.push(*kind);
                }
            }
            // Files named by their own keys (packs, a roughness, AO or curvature template) count.
            let named = ["pack", "roughness", "ao", "curvature"].iter().any(|k| t.contains_key(*k));
            if kinds.is_empty() && explicit.is_none() && !named {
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
    for (key, curvature) in [("ao", false), ("curvature", true)] {
        let Some(template) = string(key)? else { continue };
        let at = t.get(key).map_or(0, |v| v.span().start);
        let content = Content::gray_for(Path::new(&template), curvature).map_err(|m| err(at, key, m))?;
        if out
            .iter()
            .any(|(k, _, _)| k.gray_format().is_some() && (matches!(k, Content::CurvatureExr | Content::CurvaturePng) == curvature))
        {
            return Err(err(at, key, format!("give a {key} template or a {key}_* output in outputs, not both")));
        }
        out.push((content, template, key.into()));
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

/// Whether a job writes heights: its `outputs` list height files (then only height files).
pub(super) fn height_outputs(t: &Table, err: &dyn Fn(usize, &str, String) -> Error) -> Result<bool> {
    let Some(v) = t.get("outputs") else { return Ok(false) };
    let names: Vec<&str> = v.get_ref().as_array().map(|a| a.iter().filter_map(|s| s.as_str()).collect()).unwrap_or_default();
    let is_height = |n: &&str| HEIGHT_KINDS.iter().any(|(k, _)| k == n);
    match (names.iter().any(is_height), names.iter().find(|n| !is_height(n))) {
        (true, Some(other)) => Err(err(
            v.span().start,
            "outputs",
            format!("a job's input is a height map or a normal map: {other} is baked from heights, height_exr and height_png are integrated from normals; give them separate jobs"),
        )),
        (heights, _) => Ok(heights),
    }
}

/// The templates of a height job's height files: those `outputs` lists, then the `output` list
/// (.exr or .png).
pub(super) fn height_templates(t: &Table, err: &dyn Fn(usize, &str, String) -> Error) -> Result<Vec<(String, String)>> {
    let listed: Vec<String> = t
        .get("outputs")
        .and_then(|v| v.get_ref().as_array())
        .map(|a| a.iter().filter_map(|s| s.as_str().map(String::from)).collect())
        .unwrap_or_default();
    let mut out = Vec::new();
    for (key, default) in HEIGHT_KINDS {
        if !listed.iter().any(|n| n == key) {
            continue;
        }
        let template = match t.get(key) {
            None => default.to_string(),
            Some(v) => v.get_ref().as_str().map(String::from).ok_or_else(|| err(v.span().start, key, "expected a path template".into()))?,
        };
        let ext = if key == "height_exr" { "exr" } else { "png" };
        if Path::new(&template).extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() != Some(ext) {
            return Err(err(t.get(key).map_or(0, |v| v.span().start), key, format!("'{template}': {key} is written as .{ext}")));
        }
        out.push((template, key.to_string()));
    }
    if let Some(v) = t.get("output") {
        let list = v.get_ref().as_array().and_then(|a| a.iter().map(|s| s.as_str().map(String::from)).collect::<Option<Vec<_>>>());
        let list = list.ok_or_else(|| err(v.span().start, "output", "expected a list of strings".into()))?;
        out.extend(list.into_iter().map(|t| (t, "output".to_string())));
    }
    Ok(out)
}

/// Expands `{stem}` in an output template into a path that stays under the output root.
pub(super) fn expand(template: &str, stem: &str) -> std::result::Result<PathBuf, String> {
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

/// A template's `{stem}`: the input's file name without its extension.
pub(super) fn stem(input: &Path) -> String {
    input.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
}

/// The files a job's input names: the path, or a glob's matches in order.
pub(super) fn expand_input(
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
