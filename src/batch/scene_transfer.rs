//! A scene's transfer job (`mesh` the low mesh, `high` its parts, no `input`): its settings read
//! as `transfer`'s flags and its templates checked ([`transfer_spec`]), then its files placed
//! under the output root and its meshes beside the scene ([`place_transfer`]). `scene.rs` makes
//! the job of them.

use super::templates::{templates, Table};
use crate::error::{Error, Result};
use crate::io::Content;
use crate::job::{is_transfer_setting, resolve_transfer, transfer_spec_from_table, Origin, PackSource, TransferPlan, TransferSpec};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Value;

/// A transfer's keys that name files it writes: templates under the output root, as `output`,
/// `preview` and `roughness` are (and each `high_texture`'s FILE).
/// (`ao` and `curvature` are templates of their own, as a bake's are.)
const TRANSFER_FILES: [&str; 10] = ["misses", "height", "position", "thickness", "bent_normals", "color", "albedo", "material_id", "object_id", "uv_islands"];

/// Each file key's slot in `spec`.
fn file_slot<'a>(spec: &'a mut TransferSpec, key: &str) -> &'a mut Option<PathBuf> {
    match key {
        "misses" => &mut spec.misses,
        "height" => &mut spec.height,
        "thickness" => &mut spec.thickness,
        "bent_normals" => &mut spec.bent_normals,
        "color" => &mut spec.color,
        "albedo" => &mut spec.albedo,
        "material_id" => &mut spec.material_id,
        "object_id" => &mut spec.object_id,
        "uv_islands" => &mut spec.uv_islands,
        _ => &mut spec.position,
    }
}

/// The templates a transfer writes through (normal maps, roughness, preview, AO, packs).
type Templates = Vec<(Content, String, String)>;

/// A transfer job's table (`job_table`, `merged` with the defaults; `settings` its settings):
/// its keys checked (each one of `scene_keys` or a transfer's), its settings as a transfer's
/// spec, the templates of `merged` (each one a transfer writes), and the low mesh as given.
pub(super) fn transfer_table(
    merged: &Table,
    job_table: &Table,
    mut settings: BTreeMap<String, Value>,
    origin: &Origin,
    scene_keys: &[&str],
    err: &dyn Fn(usize, &str, String) -> Error,
) -> Result<(TransferSpec, Templates, String)> {
    let Some(mesh) = job_table.get("mesh").or_else(|| merged.get("mesh")) else {
        return Err(err(job_table["high"].span().start, "mesh", "a transfer job (one with `high`) needs its low mesh as `mesh`".into()));
    };
    let Some(low) = mesh.get_ref().as_str() else { return Err(err(mesh.span().start, "mesh", "expected the low mesh's path".into())) };
    settings.remove("mesh");
    if let Some((key, v)) = job_table.iter().find(|(k, _)| !scene_keys.contains(&k.as_str()) && *k != "mesh" && !is_transfer_setting(k)) {
        return Err(err(v.span().start, key, format!("`{key}` is not a setting of a transfer job (one with `mesh` and `high`)")));
    }
    // `high` may be one path.
    if let Some(Value::String(one)) = settings.get("high") {
        settings.insert("high".into(), Value::Array(vec![Value::String(one.clone())]));
    }
    let spec = transfer_spec_from_table(&settings, origin)?;
    let templates = templates(merged, err)?;
    let writes = |c: &Content| {
        c.normal_format().is_some()
            || c.chained()
            || matches!(
                c,
                Content::Preview | Content::AoExr | Content::AoPng | Content::CurvatureExr | Content::CurvaturePng | Content::PackPng | Content::PackExr | Content::PackDds | Content::PackKtx2
            )
    };
    if let Some((content, _, key)) = templates.iter().find(|(c, _, _)| !writes(c)) {
        let at = merged.get(key.as_str()).map_or(0, |v| v.span().start);
        return Err(err(
            at,
            key,
            format!("a transfer writes normal maps, their roughness, the preview, AO, curvature, thickness, bent normals, misses, height and position, not {content:?}"),
        ));
    }
    Ok((spec, templates, low.to_string()))
}

/// The templates a transfer job writes through, for the scene's check that no two jobs write
/// one file.
pub(super) fn transfer_templates<'a>(spec: &'a TransferSpec, templates: &'a Templates) -> Vec<&'a str> {
    let carried = [&spec.color, &spec.albedo, &spec.material_id, &spec.object_id, &spec.uv_islands, &spec.curvature];
    let side = [&spec.misses, &spec.height, &spec.position, &spec.ao, &spec.thickness, &spec.bent_normals]
        .into_iter()
        .chain(carried)
        .flatten()
        .chain(spec.pack.iter().map(|p| &p.path))
        .filter_map(|p| p.to_str())
        .chain(spec.high_texture.iter().filter_map(|t| t.split_once('=').map(|(_, f)| f)));
    templates.iter().map(|(_, t, _)| t.as_str()).chain(side).collect()
}

/// The transfer of `input` (the low mesh): each template and file key placed by `place` (under
/// the output root), packs' file channels and the meshes it reads beside the scene (`dir`),
/// resolved. Returns the plan and the files it writes, each with its name under the root.
#[allow(clippy::type_complexity)]
pub(super) fn place_transfer(
    spec: &TransferSpec,
    templates: &Templates,
    dir: &Path,
    input: PathBuf,
    origin: &Origin,
    place: &mut dyn FnMut(&str, &str) -> Result<PathBuf>,
    name: &dyn Fn(&Path) -> String,
) -> Result<(TransferPlan, Vec<(PathBuf, String)>)> {
    let mut spec = spec.clone();
    for (content, template, key) in templates {
        let full = place(template, key)?;
        match content {
            Content::Preview => spec.preview = Some(full),
            Content::AoExr | Content::AoPng => spec.ao = Some(full),
            Content::CurvatureExr | Content::CurvaturePng => spec.curvature = Some(full),
            // Packs are named by the `pack` setting, placed below.
            Content::PackPng | Content::PackExr | Content::PackDds | Content::PackKtx2 => {}
            c if c.is_roughness() => spec.textures.roughness = Some(full),
            _ => spec.output.push(full),
        }
    }
    for key in TRANSFER_FILES {
        let slot = file_slot(&mut spec, key);
        if let Some(template) = slot.take() {
            *slot = Some(place(&template.to_string_lossy(), key)?);
        }
    }
    for t in &mut spec.high_texture {
        if let Some((name, file)) = t.split_once('=') {
            *t = format!("{name}={}", place(file, "high_texture")?.display());
        }
    }
    // Packs are named by the `pack` setting; their file channels are beside the scene.
    for pack in &mut spec.pack {
        pack.path = place(&pack.path.display().to_string(), "pack")?;
        for source in &mut pack.channels {
            if let PackSource::File(path, _, _) = source {
                *path = dir.join(&*path);
            }
        }
    }
    // The meshes a transfer reads are beside the scene.
    spec.high = spec.high.iter().map(|p| dir.join(p)).collect();
    spec.cage = spec.cage.map(|p| dir.join(p));
    let mut plan = resolve_transfer(&spec, input, None, origin)?;
    for o in &mut plan.files.outputs {
        o.name = name(&o.path);
    }
    let extras = [&plan.misses, &plan.height, &plan.position, &plan.ao, &plan.thickness, &plan.bent_normals].into_iter().flatten();
    let carried = plan.carried.files().into_iter().map(|(p, _)| p.to_path_buf());
    let files = plan.files.outputs.iter().map(|o| o.path.clone()).chain(extras.cloned()).chain(carried).map(|p| (p.clone(), name(&p))).collect();
    Ok((plan, files))
}
