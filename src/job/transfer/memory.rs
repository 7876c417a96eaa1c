//! A transfer for a program ([`transfer_memory`], Python's `Baker.transfer`: meshes it holds in,
//! maps out as arrays) and of files into files ([`transfer_file`], `Baker.transfer_file`), both
//! through `crate::job::transfer`'s plan and pass.

use crate::job::settings::origin::Origin;
use crate::job::transfer::{append, resolve_transfer, transfer_loaded, TransferPlan};
use crate::job::transfer::run::run_transfer;
use crate::error::{Error, Result};
use crate::io;
use crate::math::mesh::transfer::HighMesh;
use crate::Baker;
use std::path::PathBuf;

/// The keys a transfer held in memory refuses: they name files.
const FILE_KEYS: [&str; 18] = [
    "output", "misses", "height", "position", "preview", "roughness", "high", "ao", "thickness", "bent_normals", "pack", "color", "albedo", "high_texture", "material_id",
    "object_id", "uv_islands", "curvature",
];

/// A transfer of meshes a program holds (Python's `Baker.transfer`): `table` holds
/// `transfer`'s settings as scene keys (no file keys: nothing is written; a `cage` is a path),
/// `low` the low mesh and `high` the high mesh's parts. Returns the normals and the misses
/// (1 where a texel's rays missed), with `hits` the hit distances and positions too; `run`'s
/// warnings count the misses.
pub fn transfer_memory(
    baker: &mut Baker,
    table: &std::collections::BTreeMap<String, toml::Value>,
    low: &io::MeshArrays,
    high: &[io::MeshArrays],
    maps: &[&str],
) -> Result<crate::job::Maps> {
    let wants = |m: &str| maps.contains(&m);
    let hits = wants("height") || wants("position");
    let origin = Origin::Keywords;
    if let Some(key) = table.keys().find(|k| FILE_KEYS.contains(&k.as_str())) {
        return Err(origin.err(key, "names a file: a transfer held in memory writes none (Baker.transfer_file writes files)"));
    }
    if high.is_empty() {
        return Err(origin.err("high", "a transfer needs a high mesh"));
    }
    let mut spec = crate::job::settings::table::transfer_spec_from_table(table, &origin)?;
    // A name for the normals the resolver checks; nothing is written.
    spec.output = vec![PathBuf::from("memory.exr")];
    spec.height = hits.then(|| PathBuf::from("memory_height.exr"));
    spec.ao = wants("ao").then(|| PathBuf::from("memory_ao.exr"));
    spec.thickness = wants("thickness").then(|| PathBuf::from("memory_thickness.exr"));
    spec.bent_normals = wants("bent_normals").then(|| PathBuf::from("memory_bent.exr"));
    // The maps read off the high mesh, by the names their flags have.
    let file = |name: &str| wants(name).then(|| PathBuf::from(format!("memory_{name}.exr")));
    (spec.color, spec.albedo, spec.material_id, spec.object_id, spec.uv_islands, spec.curvature) =
        (file("color"), file("albedo"), file("material_id"), file("object_id"), file("uv_islands"), file("curvature"));
    spec.high_texture = crate::math::mesh::carried::SLOTS
        .iter()
        .filter(|(slot, _)| *slot != "base_color" && wants(slot))
        .map(|(slot, _)| format!("{slot}=memory_{slot}.exr"))
        .collect();
    let plan = resolve_transfer(&spec, PathBuf::from(&low.name), Some(PathBuf::from(&high[0].name)), &origin)?;
    let plan = TransferPlan { high: high.iter().map(|h| PathBuf::from(&h.name)).collect(), ..plan };
    let mut joined = HighMesh::default();
    for part in high {
        append(&mut joined, part.high()?);
    }
    let (run, _, joined) = transfer_loaded(baker, &plan, low.low()?, joined)?;
    let messages = baker.validation_messages();
    if !messages.is_empty() {
        return Err(Error::Validation { count: messages.len() });
    }
    let [w, h] = plan.size;
    let mut warnings = Vec::new();
    if run.baked.missed + run.baked.partly_missed > 0 {
        warnings.push(format!("{} texel(s) missed the high mesh entirely, {} partly", run.baked.missed, run.baked.partly_missed));
    }
    warnings.extend(run.warnings());
    let carried = crate::job::transfer::carried::carried_images(&plan.carried, &run.baked, &joined)
        .into_iter()
        .map(|i| {
            let values = i.texels.iter().flat_map(|t| t[..i.channels].iter().copied()).collect();
            (i.name, crate::job::Level { width: w, height: h, channels: i.channels, values })
        })
        .collect();
    let b = run.baked;
    let gray = |texels: Vec<f32>| crate::vocab::GrayMap { width: w, height: h, texels };
    Ok(crate::job::Maps {
        normals: Some(b.normals),
        derivatives: None,
        ao: wants("ao").then(|| gray(b.ao)),
        thickness: wants("thickness").then(|| gray(b.thickness)),
        bent_normals: wants("bent_normals").then_some(crate::vocab::NormalMap { width: w, height: h, texels: b.bent }),
        curvature: None,
        mips: None,
        misses: Some(gray(b.misses)),
        carried,
        heights: hits.then(|| gray(b.heights)),
        positions: hits.then(|| crate::job::Level { width: w, height: h, channels: 3, values: b.positions.into_flattened() }),
        run: crate::job::JobRun { width: w, height: h, tiles: 1, warnings, ..crate::job::JobRun::default() },
    })
}

/// A transfer of mesh files into files (Python's `Baker.transfer_file`), exactly as `bumpbake
/// transfer LOW --high HIGH…` with `table`'s keys as its flags does. Returns the summary
/// `--json` prints.
pub fn transfer_file(baker: &mut Baker, table: &std::collections::BTreeMap<String, toml::Value>, low: PathBuf) -> Result<serde_json::Value> {
    let spec = crate::job::settings::table::transfer_spec_from_table(table, &Origin::Keywords)?;
    let plan = resolve_transfer(&spec, low, None, &Origin::Keywords)?;
    let run = run_transfer(baker, &plan)?;
    let messages = baker.validation_messages();
    if !messages.is_empty() {
        return Err(Error::Validation { count: messages.len() });
    }
    Ok(run.json(&plan))
}
