//! A job whose map and results stay in memory: a program's door (the Python module's
//! `Baker.bake`). Its settings are a table of scene keys, parsed and checked by the scene's own
//! parser and [`resolve()`](super::resolve()); the maps it returns are those of the file job the
//! same keys make, only never encoded. Keys that name files or their encodings have no meaning
//! for arrays and are refused by name.

use super::height::{height_input, resolve_height, solve_height, HeightJob, HeightRun};
use super::layers::spec::LayerSpec;
use super::settings::origin::Origin;
use super::plan::JobPlan;
use super::resolve::{resolve, Job};
use super::maps::{Level, Maps};
use super::run::{bake_job, open_field};
use super::settings::table::{height_spec_from_table, spec_from_table};
use crate::bake::MipContent;
use crate::bake::{Baker, MipPiece};
use crate::error::{Error, Result};
use crate::vocab::{HeightField, NormalMap, SampleDepth};
use std::collections::BTreeMap;
use std::path::PathBuf;
use toml::Value;

/// A map an in-memory bake can return.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapName {
    /// The normals, (x, y, z).
    Normals,
    /// The derivatives (B_u, B_v).
    Derivatives,
    /// The ambient occlusion.
    Ao,
    /// The curvature.
    Curvature,
    /// The perceptual roughness each level of the chain implies (level 0 alone without one).
    Roughness,
}

/// Whether an in-memory bake makes the mip chain, and of how many levels: its normals and
/// roughness then come back a level each, level 0 first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Chain {
    /// Level 0 alone.
    None,
    /// Every level, down to 1×1.
    Full,
    /// The first `n` levels (`mips = n`).
    Levels(u32),
}

impl MapName {
    /// Every map by name, as a program names it.
    pub const NAMED: &'static [(&'static str, MapName)] = &[
        ("normals", MapName::Normals),
        ("derivatives", MapName::Derivatives),
        ("ao", MapName::Ao),
        ("curvature", MapName::Curvature),
        ("roughness", MapName::Roughness),
    ];

    /// The map of `name`, or a usage error listing the names.
    pub fn parse(name: &str) -> Result<MapName> {
        Self::NAMED.iter().find(|(n, _)| *n == name).map(|(_, m)| *m).ok_or_else(|| {
            let names: Vec<&str> = Self::NAMED.iter().map(|(n, _)| *n).collect();
            Error::Usage(format!("outputs: no map '{name}'; the maps are {}", names.join(", ")))
        })
    }
}

/// The scene keys an in-memory bake takes: the bake's math, its surface, layers, AO and
/// curvature settings, and its chain's (`mip_normals`, `base_roughness`, `roughness_in`). The others name files, their encodings or the decoder's reading of a
/// file, which an array has no use for.
pub const MEMORY_KEYS: &[&str] = &[
    "kernel",
    "strength",
    "texel_size",
    "height_range",
    "surface",
    "radius",
    "tangent_s",
    "tangent_t",
    "uv_scale",
    "uv_offset",
    "uv_rotate",
    "wrap",
    "wrap_u",
    "wrap_v",
    "green",
    "replace_nonfinite",
    "ao_radius",
    "ao_directions",
    "curvature_radius",
    "mesh",
    "space",
    "padding",
    "mip_normals",
    "base_roughness",
    "roughness_in",
];

/// The name an in-memory job gives its input in messages.
pub const ARRAY_NAME: &str = "<array>";

/// A job for an array: `settings` (scene keys, [`MEMORY_KEYS`]), `layers`
/// ([`super::settings::table::layer_from_table`] reads a program's), the maps wanted and the chain. Errors are usage errors
/// naming the key as `origin` names it.
pub fn memory_job(
    settings: &BTreeMap<String, Value>,
    layers: &[LayerSpec],
    wanted: &[MapName],
    chain: Chain,
    origin: &Origin,
) -> Result<(Job, JobPlan)> {
    if let Some(key) = settings.keys().find(|k| !MEMORY_KEYS.contains(&k.as_str())) {
        let why = match super::settings::table::is_setting(key) {
            (false, _) => format!("unknown key `{key}`"),
            (true, _) => {
                "names a file or how one is read or written; an array's bake returns its maps (outputs=[...]), bake_file writes files"
                    .to_string()
            }
        };
        return Err(origin.err(key, why));
    }
    if wanted.is_empty() {
        return Err(Error::Usage("outputs: ask for at least one map (normals, derivatives, ao, curvature or roughness)".into()));
    }
    let mut spec = spec_from_table(settings, origin)?;
    spec.layer.extend_from_slice(layers);
    // Each map wanted is the file output that computes it; the files are never created. A
    // chain's normals are an internal texture of floats (`Rgb32f`), its roughness the EXR's
    // chain of floats; level 0 of the roughness alone is the PNG's.
    let place = |ext: &str| PathBuf::from(format!("{ARRAY_NAME}.{ext}"));
    let chained = chain != Chain::None;
    for map in wanted {
        match map {
            MapName::Normals => spec.output.push(place("exr")),
            MapName::Derivatives => spec.derivatives = Some(place("derivatives.exr")),
            MapName::Ao => spec.maps.ao = Some(place("ao.exr")),
            MapName::Curvature => spec.maps.curvature = Some(place("curvature.exr")),
            MapName::Roughness => spec.textures.roughness = Some(place(if chained { "roughness.exr" } else { "roughness.png" })),
        }
    }
    if chained && wanted.contains(&MapName::Normals) {
        spec.output.push(place("mips.dds"));
        spec.textures.format = Some(crate::io::TextureFormat::Rgb32f);
    }
    if let Chain::Levels(n) = chain {
        spec.textures.mips = Some(n);
    }
    let job = resolve(&spec, PathBuf::from(ARRAY_NAME), ARRAY_NAME.to_string(), origin)?;
    let plan = JobPlan::new(&job)?;
    Ok((job, plan))
}

/// The levels of the chain's `content` (normals or roughness) a bake held in memory, level 0
/// first, as many as the chain has (`None` where the job made no chain of it).
pub fn chain_levels(maps: &Maps, content: MipContent) -> Result<Option<Vec<Level>>> {
    let Some((plan, pieces)) = &maps.mips else { return Ok(None) };
    let Some(e) = plan.encodes.iter().position(|e| e.content == content) else { return Ok(None) };
    let encode = plan.encodes[e];
    let size = (maps.run.width, maps.run.height);
    let mine = pieces.iter().filter(|p| p.encode == e).cloned();
    let levels = MipPiece::levels(mine, encode.format, size, encode.levels)?;
    let channels = (encode.format.texel_bytes() / 4) as usize;
    let out = levels
        .into_iter()
        .take(plan.levels as usize)
        .enumerate()
        .map(|(k, bytes)| {
            let (width, height) = crate::io::texture::level_size(size.0, size.1, k as u32);
            let values = bytes.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
            Level { width, height, channels, values }
        })
        .collect();
    Ok(Some(out))
}

/// Bakes `field` on `baker` as `job` (from [`memory_job`]) and returns its maps, held in
/// memory; nothing is written. The validation layer, where on, must have said nothing.
pub fn bake_memory(baker: &mut Baker, job: &Job, plan: &JobPlan, field: HeightField) -> Result<Maps> {
    let opened = open_field(job, field)?;
    Ok(bake_job(baker, job, plan, opened)?.into_maps())
}

/// The scene keys an in-memory height solve takes (a height job's, less its files).
pub const MEMORY_HEIGHT_KEYS: &[&str] =
    &["kernel", "strength", "texel_size", "wrap", "wrap_u", "wrap_v", "green", "replace_nonfinite", "tolerance"];

/// A height job for a normal map in memory: `settings` are scene keys of a height job
/// ([`MEMORY_HEIGHT_KEYS`]), checked by its rules. It writes nothing; [`solve_memory`] runs it.
pub fn memory_height_job(settings: &BTreeMap<String, Value>, origin: &Origin) -> Result<HeightJob> {
    if let Some(key) = settings.keys().find(|k| !MEMORY_HEIGHT_KEYS.contains(&k.as_str())) {
        let why = match super::settings::table::is_setting(key) {
            (_, true) => {
                "names a file or how one is written; an array's solve returns the heights (`bumpbake height` and scenes write files)"
                    .to_string()
            }
            _ => format!("unknown key `{key}`"),
        };
        return Err(origin.err(key, why));
    }
    let mut spec = height_spec_from_table(settings, origin)?;
    spec.output.push(PathBuf::from(format!("{ARRAY_NAME}.exr")));
    let mut job = resolve_height(&spec, PathBuf::from(ARRAY_NAME), origin)?;
    job.outputs.clear();
    Ok(job)
}

/// Solves `normals` (green as `job` says, stored at `depth`) for their heights on `baker`, as
/// `bumpbake height` does; nothing is written.
pub fn solve_memory(baker: &mut Baker, job: &HeightJob, normals: NormalMap, depth: SampleDepth) -> Result<HeightRun> {
    let input = height_input(job, normals, depth)?;
    solve_height(baker, job, input)
}
