//! One high-to-low transfer job, from its flags to the files it writes: [`TransferSpec`] (every
//! setting, one name each, `None` when not given) → [`resolve_transfer`] (every default and
//! rule) → [`TransferJobSpec`] → [`run_transfer`] (read the meshes, bake on the device, write
//! each file atomically).

use super::origin::Origin;
use super::resolve::{resolve_for, Job, Packs};
use super::run::BakedJob;
use super::spec::{JobSpec, SpaceArg};
use crate::bake::{RayMaps, TransferJob, Transferred};
use crate::error::{Error, Result};
use crate::io::{self, AtomicFile, Compression, ExrDepth, OutputFormat, PngBits};
use crate::math::mesh::Mesh;
use crate::math::transfer::{bounds, boxes_overlap, samples_side, HighMesh, MAX_MAP_RAYS, RELATIVE_DISTANCE, RELATIVE_MAP_DISTANCE, RELATIVE_OFFSET};
use crate::vocab::Green;
use crate::Baker;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Every setting of one transfer: the flags of `bumpbake transfer`.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct TransferSpec {
    /// Output normal map; the extension picks the format (.exr, .png, or a texture with its
    /// mip chain: .dds, .ktx2). Repeat for several.
    #[cfg_attr(feature = "cli", arg(short, long = "output", value_name = "OUT"))]
    pub output: Vec<PathBuf>,

    /// The map's size, W or WxH [default: 2048].
    #[cfg_attr(feature = "cli", arg(long, value_name = "W[xH]", value_parser = parse_size))]
    pub size: Option<[u32; 2]>,

    /// How far in front of the low surface rays start, along its normal, in the meshes' units
    /// [default: 1% of the high mesh's bounding-box diagonal].
    #[cfg_attr(feature = "cli", arg(long, value_name = "F", allow_negative_numbers = true, value_parser = super::numbers::parse_f32_range))]
    pub ray_front: Option<f64>,

    /// How far behind the low surface rays reach [default: 1% of the high mesh's diagonal].
    #[cfg_attr(feature = "cli", arg(long, value_name = "B", allow_negative_numbers = true, value_parser = super::numbers::parse_f32_range))]
    pub ray_back: Option<f64>,

    /// More high meshes, each file's parts added to HIGH's (a PLY file is one part, named by its
    /// stem, for --match name). Repeat for several.
    #[cfg_attr(feature = "cli", arg(long = "high", value_name = "HIGH"))]
    pub high: Vec<PathBuf>,

    /// Pair parts: `name` gives a low part X_low (or X) only the high part X_high (OBJ o/g
    /// names, glTF node names, PLY file stems); `none` lets every ray see the whole high mesh
    /// [default: none].
    #[cfg_attr(feature = "cli", arg(long = "match", value_name = "HOW", value_parser = ["none", "name"]))]
    pub match_parts: Option<String>,

    /// A cage: the low mesh's vertices and triangles in the same order, pushed outward; rays
    /// start at its matching point and aim at the low surface (--ray-front is not used).
    #[cfg_attr(feature = "cli", arg(long, value_name = "CAGE"))]
    pub cage: Option<PathBuf>,

    /// Normal space: tangent (the low mesh's MikkTSpace frame) or object [default: tangent].
    #[cfg_attr(feature = "cli", arg(long, value_name = "SPACE", value_parser = ["tangent", "object"]))]
    pub space: Option<String>,

    /// Tangent space's +Y: up (OpenGL, Blender) or down (DirectX) [default: up].
    #[cfg_attr(feature = "cli", arg(long, value_name = "DIR"))]
    pub green: Option<Green>,

    /// Rays a texel: 1, 4, 9, 16 or 64 stratified positions, their normals averaged
    /// [default: 1, the texel centre].
    #[cfg_attr(feature = "cli", arg(long, value_name = "N"))]
    pub samples: Option<u32>,

    /// Edge padding in texels, 0…256 [default: 16].
    #[cfg_attr(feature = "cli", arg(long, value_name = "N"))]
    pub padding: Option<u32>,

    /// Write the misses: a gray PNG, white where a texel's rays missed the high mesh.
    #[cfg_attr(feature = "cli", arg(long, value_name = "M.png"))]
    pub misses: Option<PathBuf>,

    /// Write the hit distance from the low surface, positive towards the cage: .exr in the
    /// meshes' units, or .png over [-B, F] (printed).
    #[cfg_attr(feature = "cli", arg(long, value_name = "H"))]
    pub height: Option<PathBuf>,

    /// Write the ambient occlusion from the hits: the unoccluded fraction of --ao-rays rays
    /// cosine-distributed about the high normal, 1 in the open (.png 16-bit or .exr).
    #[cfg_attr(feature = "cli", arg(long, value_name = "AO"))]
    pub ao: Option<PathBuf>,

    /// Rays a texel for --ao, --thickness and --bent-normals, 1…4096, shared by its samples
    /// [default: 64].
    #[cfg_attr(feature = "cli", arg(long, value_name = "N"))]
    pub ao_rays: Option<u32>,

    /// A hit within this distance occludes an AO ray [default: 10% of the high mesh's
    /// bounding-box diagonal].
    #[cfg_attr(feature = "cli", arg(long, value_name = "D", allow_negative_numbers = true, value_parser = super::numbers::parse_f32_range))]
    pub ao_distance: Option<f64>,

    /// What occludes AO's rays under --match name: own (the texel's part) or all (every
    /// part) [default: own].
    #[cfg_attr(feature = "cli", arg(long, value_name = "SCOPE", value_parser = ["own", "all"]))]
    pub ao_scope: Option<String>,

    /// Write the thickness: the mean over the rays, cosine-distributed into the high mesh, of
    /// min(distance to its far side, D): .exr in the meshes' units, or .png over [0, D].
    #[cfg_attr(feature = "cli", arg(long, value_name = "T"))]
    pub thickness: Option<PathBuf>,

    /// D: how far thickness rays reach [default: 10% of the high mesh's diagonal].
    #[cfg_attr(feature = "cli", arg(long, value_name = "D", allow_negative_numbers = true, value_parser = super::numbers::parse_f32_range))]
    pub thickness_distance: Option<f64>,

    /// Write the bent normals: the mean unoccluded direction of AO's rays, in the map's space,
    /// encoded as the normal map is (.png or .exr).
    #[cfg_attr(feature = "cli", arg(long, value_name = "BN"))]
    pub bent_normals: Option<PathBuf>,

    /// Also write a packed texture, as bake --pack does: OUT=PRESET (gltf, orm, unreal,
    /// unity-mask) or OUT=r:SRC,g:SRC,b:SRC,a:SRC, SRC one of ao, thickness (over [0, D]),
    /// roughness, smoothness, a number in 0…1 or FILE:CHANNEL. Repeat for several.
    #[cfg_attr(feature = "cli", arg(long, value_name = "OUT=SPEC", value_parser = super::pack_spec::parse_pack))]
    pub pack: Vec<super::pack_spec::PackSpec>,

    /// Write the hit positions, object space, as a 3-channel f32 .exr.
    #[cfg_attr(feature = "cli", arg(long, value_name = "P.exr"))]
    pub position: Option<PathBuf>,

    /// Write a lit preview of the low mesh shaded by the transferred map (PNG), as `bake --mesh
    /// --preview` draws it.
    #[cfg_attr(feature = "cli", arg(long, value_name = "PREVIEW.png"))]
    pub preview: Option<PathBuf>,

    /// With --preview: direction from the mesh toward the camera, X,Y,Z (object space)
    /// [default: 0.6,0.5,1].
    #[cfg_attr(feature = "cli", arg(long, value_name = "X,Y,Z", value_parser = super::numbers::parse_vec3, allow_negative_numbers = true))]
    pub view_from: Option<[f64; 3]>,

    /// PNG bits per sample: 8 or 16 [default: 16].
    #[cfg_attr(feature = "cli", arg(long, value_name = "N", value_parser = super::spec::parse_bits))]
    pub bits: Option<PngBits>,

    /// EXR normal-map sample type: f16 or f32 [default: f16].
    #[cfg_attr(feature = "cli", arg(long, value_name = "D"))]
    pub depth: Option<ExrDepth>,

    /// EXR compression: none, rle, zip or piz [default: zip].
    #[cfg_attr(feature = "cli", arg(long, value_name = "C"))]
    pub compression: Option<Compression>,

    /// DDS/KTX2 texel format: bc5, bc5-snorm, rg8, rgba8, rg16 or rgba16f [default: bc5].
    #[cfg_attr(feature = "cli", arg(long, value_name = "F"))]
    pub format: Option<crate::io::TextureFormat>,

    /// DDS: write the legacy FourCC header (ATI2) that older loaders need, not DX10.
    #[cfg_attr(feature = "cli", arg(long))]
    pub dds_legacy: bool,

    /// KTX2: zstd supercompression, at LEVEL 1…22 [default when given: 3].
    #[cfg_attr(feature = "cli", arg(long, value_name = "LEVEL", num_args = 0..=1, default_missing_value = "3"))]
    pub zstd: Option<i32>,

    /// DDS/KTX2: levels written, level 0 included (1 = no mips) [default: the full chain to 1×1].
    #[cfg_attr(feature = "cli", arg(long, value_name = "N"))]
    pub mips: Option<u32>,

    /// How each mip level's normals are made: average (the normalized mean of the level-0
    /// normals over its footprint) or slope (the normal of the mean slope; tangent space)
    /// [default: average].
    #[cfg_attr(feature = "cli", arg(long, value_name = "M"))]
    pub mip_normals: Option<crate::io::MipNormals>,

    /// Also write the roughness each mip level's normals imply (specular anti-aliasing): .dds
    /// or .ktx2 (BC4, every level), .exr (every level, f32) or .png (level 0, 16-bit).
    #[cfg_attr(feature = "cli", arg(long, value_name = "OUT"))]
    pub roughness: Option<PathBuf>,

    /// The roughness of level 0, perceptual, 0…1 [default: 0].
    #[cfg_attr(feature = "cli", arg(long, value_name = "R", value_parser = super::numbers::parse_finite))]
    pub base_roughness: Option<f64>,
}

/// `--size`: W or WxH, each side 1…16384.
pub(crate) fn parse_size(s: &str) -> std::result::Result<[u32; 2], String> {
    let parse = |v: &str| v.trim().parse::<u32>().map_err(|_| format!("'{s}' is not a size (W or WxH)"));
    let [w, h] = match s.split_once(['x', 'X']) {
        Some((w, h)) => [parse(w)?, parse(h)?],
        None => [parse(s)?; 2],
    };
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err(format!("size {s}: each side must be 1…16384 texels"));
    }
    Ok([w, h])
}

/// The command's flags as a clap command, for the tests that hold each scene key to its flag.
#[cfg(all(feature = "cli", feature = "internals"))]
pub fn transfer_command() -> clap::Command {
    <TransferSpec as clap::Args>::augment_args(clap::Command::new("transfer").no_binary_name(true).disable_help_flag(true))
}

/// A transfer resolved: every default applied, every rule checked that needs no mesh.
#[derive(Debug, Clone)]
pub struct TransferPlan {
    /// The low mesh.
    pub low: PathBuf,
    /// The high meshes (parts of one high mesh).
    pub high: Vec<PathBuf>,
    /// Whether parts are paired by name.
    pub match_names: bool,
    /// The cage, where given.
    pub cage: Option<PathBuf>,
    /// The map's size.
    pub size: [u32; 2],
    /// The distances as given (`None`: relative to the high mesh's box).
    pub front: Option<f64>,
    /// As `front`.
    pub back: Option<f64>,
    /// The pass's settings, distances filled in once the high mesh is read.
    pub job: TransferJob,
    /// The normal maps, the roughness and the preview, as a mesh bake names, checks and writes
    /// them (its `input` is the low mesh; it is never read as heights).
    pub files: Job,
    /// The misses mask.
    pub misses: Option<PathBuf>,
    /// The height.
    pub height: Option<PathBuf>,
    /// The positions.
    pub position: Option<PathBuf>,
    /// The ambient occlusion.
    pub ao: Option<PathBuf>,
    /// The thickness.
    pub thickness: Option<PathBuf>,
    /// The bent normals.
    pub bent_normals: Option<PathBuf>,
    /// The maps' distances as given (`None`: relative to the high mesh's box).
    pub map_distances: [Option<f64>; 2],
}

/// Applies the defaults and rules to `spec`.
pub fn resolve_transfer(spec: &TransferSpec, low: PathBuf, high: Option<PathBuf>, origin: &Origin) -> Result<TransferPlan> {
    let high: Vec<PathBuf> = high.into_iter().chain(spec.high.iter().cloned()).collect();
    if high.is_empty() {
        return Err(origin.err("high", "a transfer needs a high mesh (HIGH, or --high for each part)"));
    }
    let match_names = match spec.match_parts.as_deref() {
        None | Some("none") => false,
        Some("name") => true,
        Some(other) => return Err(origin.err("match", format!("'{other}': use none or name"))),
    };
    if spec.output.is_empty() {
        return Err(origin.err("output", "a transfer needs an output normal map (-o OUT: .png, .exr, .dds or .ktx2)"));
    }
    for (key, v) in [("ray_front", spec.ray_front), ("ray_back", spec.ray_back)] {
        if let Some(v) = v {
            if v.is_nan() || v < 0.0 {
                return Err(origin.err(key, format!("{v} is below 0: a distance is 0 or more")));
            }
        }
    }
    if spec.ray_front == Some(0.0) && spec.ray_back == Some(0.0) && spec.cage.is_none() {
        return Err(origin.err("ray_back", "--ray-front and --ray-back are both 0: rays would have no length"));
    }
    let samples = spec.samples.unwrap_or(1);
    if samples_side(samples).is_none() {
        return Err(origin.err("samples", format!("{samples} samples: use 1, 4, 9, 16 or 64")));
    }
    let padding = spec.padding.unwrap_or(16);
    if padding > 256 {
        return Err(origin.err("padding", format!("padding must be 0…256 texels, not {padding}")));
    }
    if let Some(m) = &spec.misses {
        if OutputFormat::from_path(m) != Some(OutputFormat::Png) {
            return Err(origin.err("misses", format!("{}: the misses mask is a .png", m.display())));
        }
    }
    if let Some(h) = &spec.height {
        if OutputFormat::from_path(h).is_none() {
            return Err(origin.err("height", format!("{}: write .png or .exr", h.display())));
        }
    }
    if let Some(p) = &spec.position {
        if OutputFormat::from_path(p) != Some(OutputFormat::Exr) {
            return Err(origin.err("position", format!("{}: positions are a .exr", p.display())));
        }
    }
    for (key, path) in [("ao", &spec.ao), ("thickness", &spec.thickness), ("bent_normals", &spec.bent_normals)] {
        if let Some(p) = path {
            if OutputFormat::from_path(p).is_none() {
                return Err(origin.err(key, format!("{}: write .png or .exr", p.display())));
            }
        }
    }
    use super::pack_spec::PackSource;
    let packs = |s: PackSource| spec.pack.iter().any(|p| p.channels.contains(&s));
    let (ao, thick, bent) = (spec.ao.is_some() || packs(PackSource::Ao), spec.thickness.is_some() || packs(PackSource::Thickness), spec.bent_normals.is_some());
    if !(ao || thick || bent) {
        let given = [("ao_rays", spec.ao_rays.is_some()), ("ao_distance", spec.ao_distance.is_some()), ("ao_scope", spec.ao_scope.is_some()), ("thickness_distance", spec.thickness_distance.is_some())];
        if let Some((key, _)) = given.iter().find(|(_, g)| *g) {
            return Err(origin.err(key, "goes with --ao, --thickness, --bent-normals or a pack of ao or thickness"));
        }
    }
    let rays = spec.ao_rays.unwrap_or(64);
    if !(1..=MAX_MAP_RAYS).contains(&rays) {
        return Err(origin.err("ao_rays", format!("{rays} rays: use 1…{MAX_MAP_RAYS}")));
    }
    for (key, v) in [("ao_distance", spec.ao_distance), ("thickness_distance", spec.thickness_distance)] {
        if let Some(v) = v {
            if v.is_nan() || v <= 0.0 {
                return Err(origin.err(key, format!("{v}: a distance is more than 0")));
            }
        }
    }
    let all_parts = match spec.ao_scope.as_deref() {
        None | Some("own") => false,
        Some("all") => true,
        Some(other) => return Err(origin.err("ao_scope", format!("'{other}': use own or all"))),
    };
    let maps = (ao || thick || bent).then_some(RayMaps {
        rays,
        ao: ao || bent,
        thickness: thick,
        ao_distance: 0.0,
        all_parts,
        thickness_distance: 0.0,
        offset: 0.0,
        reach: 0.0,
    });
    let object_space = match spec.space.as_deref() {
        None | Some("tangent") => false,
        Some("object") => true,
        Some(other) => return Err(origin.err("space", format!("'{other}': use tangent or object"))),
    };
    // The files a mesh bake writes are written as it writes them: the same names, rules,
    // encoders and preview (its strength and kernel are not used: the normals come from rays).
    let files = JobSpec {
        output: spec.output.clone(),
        preview: spec.preview.clone(),
        view_from: spec.view_from,
        mesh: Some(low.clone()),
        space: Some(if object_space { SpaceArg::Object } else { SpaceArg::Tangent }),
        padding: spec.padding,
        green: spec.green,
        bits: spec.bits,
        depth: spec.depth,
        compression: spec.compression,
        format: spec.format,
        dds_legacy: spec.dds_legacy,
        zstd: spec.zstd,
        mips: spec.mips,
        mip_normals: spec.mip_normals,
        roughness: spec.roughness.clone(),
        base_roughness: spec.base_roughness,
        pack: spec.pack.clone(),
        ..JobSpec::default()
    };
    let files = resolve_for(&files, low.clone(), low.display().to_string(), origin, Packs::Transfer)?;
    // No file written twice, and none over a mesh the transfer reads.
    let written: Vec<(&std::path::Path, &str)> = files
        .outputs
        .iter()
        .map(|o| (o.path.as_path(), "output"))
        .chain(
            [
                (&spec.misses, "misses"),
                (&spec.height, "height"),
                (&spec.position, "position"),
                (&spec.ao, "ao"),
                (&spec.thickness, "thickness"),
                (&spec.bent_normals, "bent_normals"),
            ]
            .into_iter()
            .filter_map(|(p, k)| p.as_deref().map(|p| (p, k))),
        )
        .collect();
    for (i, (path, key)) in written.iter().enumerate() {
        if written[..i].iter().any(|(p, _)| p == path) {
            return Err(origin.err(key, format!("{} is written twice", path.display())));
        }
        let read = std::iter::once(&low).chain(&high).chain(&spec.cage);
        if let Some(m) = read.into_iter().find(|m| m.as_path() == *path || crate::io::same_file(m, path)) {
            return Err(origin.err(key, format!("{} would overwrite the mesh {}", path.display(), m.display())));
        }
    }
    Ok(TransferPlan {
        low,
        high,
        match_names,
        cage: spec.cage.clone(),
        size: spec.size.unwrap_or([2048, 2048]),
        front: spec.ray_front,
        back: spec.ray_back,
        job: TransferJob {
            front: 0.0,
            back: 0.0,
            object_space,
            green: spec.green.unwrap_or_default(),
            samples,
            padding,
            hits: spec.height.is_some() || spec.position.is_some(),
            maps,
        },
        files,
        misses: spec.misses.clone(),
        height: spec.height.clone(),
        position: spec.position.clone(),
        ao: spec.ao.clone(),
        thickness: spec.thickness.clone(),
        bent_normals: spec.bent_normals.clone(),
        map_distances: [spec.ao_distance, spec.thickness_distance],
    })
}

/// What a transfer did.
#[derive(Debug)]
pub struct TransferRun {
    /// The maps and counts.
    pub baked: Transferred,
    /// The settings used, distances included.
    pub job: TransferJob,
    /// Low and high triangles.
    pub triangles: [usize; 2],
    /// Whether the high mesh's normals were made from its triangles.
    pub generated_normals: bool,
    /// Reading the meshes.
    pub read: Duration,
    /// Writing the files.
    pub write: Duration,
}

impl TransferRun {
    /// What the run warns of: thickness rays that left the high mesh (an open mesh).
    pub fn warnings(&self) -> Vec<String> {
        match (self.job.maps, self.baked.escaped) {
            (Some(m), n) if m.thickness && n > 0 => vec![format!(
                "{n} of {} thickness ray(s) left the high mesh (it is open there); each counts as --thickness-distance {}",
                self.baked.map_rays, m.thickness_distance
            )],
            _ => Vec::new(),
        }
    }

    /// The summary `--json` prints.
    pub fn json(&self, plan: &TransferPlan) -> serde_json::Value {
        let b = &self.baked;
        serde_json::json!({
            "low": plan.low, "high": plan.high, "match": if plan.match_names { "name" } else { "none" }, "cage": plan.cage, "outputs": plan.files.outputs.iter().map(|o| &o.name).collect::<Vec<_>>(),
            "width": plan.size[0], "height": plan.size[1],
            "settings": self.job,
            "triangles": { "low": self.triangles[0], "high": self.triangles[1] },
            "high_normals": if self.generated_normals { "area-weighted" } else { "file" },
            "texels": { "covered": b.covered, "missed": b.missed, "partly_missed": b.partly_missed, "padded": b.padded },
            "rays": b.rays,
            "map_rays": b.map_rays,
            "thickness_rays_escaped": b.escaped,
            "acceleration_structure_bytes": { "high": b.high_build.compacted_bytes, "high_before_compaction": b.high_build.built_bytes, "low_uv": b.low_build.compacted_bytes },
            "seconds": { "read": self.read.as_secs_f64(), "build": b.times.build.as_secs_f64(), "rays": b.times.rays.as_secs_f64(),
                         "rays_gpu": b.times.rays_gpu.map(|d| d.as_secs_f64()), "padding": b.times.padding.as_secs_f64(), "write": self.write.as_secs_f64() },
        })
    }
}

fn bad(path: &std::path::Path, message: impl Into<String>) -> Error {
    Error::Decode { path: path.to_path_buf(), message: message.into() }
}

/// Reads the meshes, bakes, and writes every output (each atomically; nothing is written when
/// any step fails before the writes).
pub fn run_transfer(baker: &mut Baker, plan: &TransferPlan) -> Result<TransferRun> {
    let t = Instant::now();
    let loaded = io::load_mesh(&plan.low)?;
    let mut high = HighMesh::default();
    for path in &plan.high {
        append(&mut high, io::load_high_mesh(path)?);
    }
    let [w, h] = plan.size;
    let pack_files = super::run::load_pack_files(&plan.files, w, h)?;
    let read = t.elapsed();
    let (mut run, low) = transfer_loaded(baker, plan, loaded, high)?;
    run.read += read;
    let files = &plan.files;
    let mips = match super::mips::mip_plan(files, w, h) {
        Some(chain) => Some((chain.clone(), baker.mips_of_map(&run.baked.normals, chain, None)?)),
        None => None,
    };
    let preview = match (&files.preview, &files.mesh) {
        (Some(settings), Some(m)) => {
            Some(baker.preview_mesh(&low, &run.baked.normals, run.job.object_space, &files.settings, settings, &m.view)?)
        }
        _ => None,
    };
    let t = Instant::now();
    write_outputs(plan, &run.job, &mut run.baked, preview, mips, &pack_files)?;
    run.write = t.elapsed();
    Ok(run)
}

/// The pass on meshes already read: the cage read, parts paired, the distances made from the
/// high mesh's box and the boxes checked, then the rays. Returns the run and the low mesh.
fn transfer_loaded(baker: &mut Baker, plan: &TransferPlan, loaded: io::LoadedMesh, mut high: HighMesh) -> Result<(TransferRun, Mesh)> {
    let t = Instant::now();
    let low = loaded.mesh;
    let cage: Option<Mesh> = match &plan.cage {
        Some(p) => {
            // Read as a high mesh is: a cage needs positions only, no UVs or normals.
            let read = io::load_high_mesh(p)?;
            if read.triangles() != low.triangles() {
                return Err(bad(
                    p,
                    format!("the cage has {} triangles and the low mesh {}: a cage is the low mesh's triangles, in the same order", read.triangles(), low.triangles()),
                ));
            }
            Some(Mesh { positions: read.indices.iter().map(|&i| read.positions[i as usize]).collect(), ..Mesh::default() })
        }
        None => None,
    };
    let sees = if plan.match_names { Some(pair_parts(plan, &loaded.parts, &loaded.triangle_parts, &mut high)?) } else { None };
    let read = t.elapsed();
    let (hb, lb) = (high.bounds(), bounds(&low.positions));
    let diagonal = (hb.1 - hb.0).length();
    let relative = RELATIVE_DISTANCE * diagonal;
    let front = plan.front.unwrap_or(relative) as f32;
    let back = plan.back.unwrap_or(relative) as f32;
    let reach = if plan.cage.is_some() { diagonal } else { (front.max(back)) as f64 };
    if !boxes_overlap(hb, lb, reach) {
        return Err(Error::Usage(format!(
            "{} and {} do not overlap: the high mesh's box is {:?}…{:?}, the low mesh's {:?}…{:?}",
            plan.low.display(),
            plan.high[0].display(),
            hb.0.to_array().map(|v| v as f32),
            hb.1.to_array().map(|v| v as f32),
            lb.0.to_array().map(|v| v as f32),
            lb.1.to_array().map(|v| v as f32)
        )));
    }
    let maps = plan.job.maps.map(|m| RayMaps {
        ao_distance: plan.map_distances[0].unwrap_or(RELATIVE_MAP_DISTANCE * diagonal) as f32,
        thickness_distance: plan.map_distances[1].unwrap_or(RELATIVE_MAP_DISTANCE * diagonal) as f32,
        offset: (RELATIVE_OFFSET * diagonal) as f32,
        // Only an open mesh's inward rays can leave it: a closed one casts no probe for them.
        reach: if m.thickness && high.open_edges() > 0 { diagonal as f32 } else { 0.0 },
        ..m
    });
    let job = TransferJob { front, back, maps, ..plan.job };
    let [w, h] = plan.size;
    let baked = baker.transfer(w, h, &low, cage.as_ref(), &high, sees.as_deref(), &job)?;
    let triangles = [low.triangles(), high.triangles()];
    Ok((TransferRun { baked, job, triangles, generated_normals: high.generated_normals, read, write: Duration::ZERO }, low))
}

/// The keys a transfer held in memory refuses: they name files.
const FILE_KEYS: [&str; 11] = ["output", "misses", "height", "position", "preview", "roughness", "high", "ao", "thickness", "bent_normals", "pack"];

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
) -> Result<super::Maps> {
    let wants = |m: &str| maps.contains(&m);
    let hits = wants("height") || wants("position");
    let origin = Origin::Keywords;
    if let Some(key) = table.keys().find(|k| FILE_KEYS.contains(&k.as_str())) {
        return Err(origin.err(key, "names a file: a transfer held in memory writes none (Baker.transfer_file writes files)"));
    }
    if high.is_empty() {
        return Err(origin.err("high", "a transfer needs a high mesh"));
    }
    let mut spec = super::table::transfer_spec_from_table(table, &origin)?;
    // A name for the normals the resolver checks; nothing is written.
    spec.output = vec![PathBuf::from("memory.exr")];
    spec.height = hits.then(|| PathBuf::from("memory_height.exr"));
    spec.ao = wants("ao").then(|| PathBuf::from("memory_ao.exr"));
    spec.thickness = wants("thickness").then(|| PathBuf::from("memory_thickness.exr"));
    spec.bent_normals = wants("bent_normals").then(|| PathBuf::from("memory_bent.exr"));
    let plan = resolve_transfer(&spec, PathBuf::from(&low.name), Some(PathBuf::from(&high[0].name)), &origin)?;
    let plan = TransferPlan { high: high.iter().map(|h| PathBuf::from(&h.name)).collect(), ..plan };
    let mut joined = HighMesh::default();
    for part in high {
        append(&mut joined, part.high()?);
    }
    let (run, _) = transfer_loaded(baker, &plan, low.low()?, joined)?;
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
    let b = run.baked;
    let gray = |texels: Vec<f32>| crate::vocab::GrayMap { width: w, height: h, texels };
    Ok(super::Maps {
        normals: Some(b.normals),
        derivatives: None,
        ao: wants("ao").then(|| gray(b.ao)),
        thickness: wants("thickness").then(|| gray(b.thickness)),
        bent_normals: wants("bent_normals").then_some(crate::vocab::NormalMap { width: w, height: h, texels: b.bent }),
        curvature: None,
        mips: None,
        misses: Some(gray(b.misses)),
        heights: hits.then(|| gray(b.heights)),
        positions: hits.then(|| super::Level { width: w, height: h, channels: 3, values: b.positions.into_flattened() }),
        run: super::JobRun { width: w, height: h, tiles: 1, warnings, ..super::JobRun::default() },
    })
}

/// A transfer of mesh files into files (Python's `Baker.transfer_file`), exactly as `bumpbake
/// transfer LOW --high HIGH…` with `table`'s keys as its flags does. Returns the summary
/// `--json` prints.
pub fn transfer_file(baker: &mut Baker, table: &std::collections::BTreeMap<String, toml::Value>, low: PathBuf) -> Result<serde_json::Value> {
    let spec = super::table::transfer_spec_from_table(table, &Origin::Keywords)?;
    let plan = resolve_transfer(&spec, low, None, &Origin::Keywords)?;
    let run = run_transfer(baker, &plan)?;
    let messages = baker.validation_messages();
    if !messages.is_empty() {
        return Err(Error::Validation { count: messages.len() });
    }
    Ok(run.json(&plan))
}

/// Appends `part` (one file's high mesh, its normals made) to `high`.
fn append(high: &mut HighMesh, part: HighMesh) {
    let (v, t) = (high.positions.len() as u32, high.triangles() as u32);
    high.positions.extend(part.positions);
    high.normals.extend(part.normals);
    high.indices.extend(part.indices.iter().map(|i| i + v));
    high.parts.extend(part.parts.into_iter().map(|(n, r)| (n, r.start + t..r.end + t)));
    high.generated_normals |= part.generated_normals;
}

/// Name matching: reorders `high`'s triangles so each named part is one range (its `parts`
/// one entry a name), and returns for each low triangle the high part its rays see. A low part
/// X_low or X sees X_high; low parts without one are the error, listing what there is.
fn pair_parts(plan: &TransferPlan, low_parts: &[String], triangle_parts: &[u32], high: &mut HighMesh) -> Result<Vec<u32>> {
    let mut names: Vec<String> = Vec::new();
    for (n, _) in &high.parts {
        if !names.contains(n) {
            names.push(n.clone());
        }
    }
    let mut indices = Vec::with_capacity(high.indices.len());
    let mut parts = Vec::new();
    for name in &names {
        let start = (indices.len() / 3) as u32;
        for (_, r) in high.parts.iter().filter(|(n, _)| n == name) {
            indices.extend_from_slice(&high.indices[3 * r.start as usize..3 * r.end as usize]);
        }
        parts.push((name.clone(), start..(indices.len() / 3) as u32));
    }
    high.indices = indices;
    high.parts = parts;
    let wanted: Vec<Option<u32>> =
        low_parts.iter().map(|l| names.iter().position(|n| *n == crate::math::transfer::high_name(l)).map(|i| i as u32)).collect();
    let unmatched: Vec<&str> = low_parts.iter().zip(&wanted).filter(|(_, w)| w.is_none()).map(|(l, _)| l.as_str()).collect();
    if !unmatched.is_empty() {
        return Err(Error::Usage(format!(
            "--match name: low part(s) {} of {} have no high part X_high (the high parts: {})",
            unmatched.iter().map(|n| format!("'{n}'")).collect::<Vec<_>>().join(", "),
            plan.low.display(),
            names.iter().map(|n| format!("'{n}'")).collect::<Vec<_>>().join(", ")
        )));
    }
    Ok(triangle_parts.iter().map(|&p| wanted[p as usize].expect("checked above")).collect())
}

/// Every output, each to a temporary file first; the renames come after every encode, so a
/// failed encode leaves no file of this transfer behind. The normal maps, the roughness and the
/// preview are written by the mesh bake's writer ([`BakedJob::finish`]).
fn write_outputs(
    plan: &TransferPlan,
    job: &TransferJob,
    b: &mut Transferred,
    preview: Option<crate::bake::Preview>,
    mips: Option<(crate::bake::MipPlan, Vec<crate::bake::MipPiece>)>,
    pack_files: &[Vec<Option<crate::vocab::HeightField>>],
) -> Result<()> {
    let [w, h] = plan.size;
    let mut files = Vec::new();
    let encode = &plan.files.encode;
    if let Some(path) = &plan.misses {
        let mut f = AtomicFile::create(path)?;
        io::write_height_png(&mut f, w, h, &b.misses, 1.0, PngBits::Eight)?;
        files.push(f);
    }
    if let Some(path) = &plan.height {
        let mut f = AtomicFile::create(path)?;
        match OutputFormat::from_path(path) {
            Some(OutputFormat::Exr) => io::write_height_exr(&mut f, w, h, &b.heights, ExrDepth::F32)?,
            _ => {
                // [-B, F] over [0, 1]; texels without a hit at the middle, 0.
                let span = (job.front + job.back) as f64;
                let shifted: Vec<f32> = b.heights.iter().zip(&b.hit).map(|(&d, &hit)| if hit { d + job.back } else { job.back }).collect();
                io::write_height_png(&mut f, w, h, &shifted, span, encode.bits)?;
            }
        }
        files.push(f);
    }
    if let Some(path) = &plan.position {
        let mut f = AtomicFile::create(path)?;
        io::write_positions_exr(&mut f, w, h, &b.positions, encode.compression)?;
        files.push(f);
    }
    if let Some(path) = &plan.ao {
        let mut f = AtomicFile::create(path)?;
        let content = if OutputFormat::from_path(path) == Some(OutputFormat::Exr) { io::Content::AoExr } else { io::Content::AoPng };
        let map = crate::vocab::GrayMap { width: w, height: h, texels: std::mem::take(&mut b.ao) };
        io::write_gray(&mut f, &map, content, encode.compression, encode.bits)?;
        b.ao = map.texels;
        files.push(f);
    }
    if let (Some(path), Some(m)) = (&plan.thickness, job.maps) {
        let mut f = AtomicFile::create(path)?;
        match OutputFormat::from_path(path) {
            Some(OutputFormat::Exr) => io::write_height_exr(&mut f, w, h, &b.thickness, ExrDepth::F32)?,
            _ => io::write_height_png(&mut f, w, h, &b.thickness, m.thickness_distance as f64, encode.bits)?,
        }
        files.push(f);
    }
    if let Some(path) = &plan.bent_normals {
        let mut f = AtomicFile::create(path)?;
        let format = OutputFormat::from_path(path).expect("checked in resolve");
        let map = crate::vocab::NormalMap { width: w, height: h, texels: std::mem::take(&mut b.bent) };
        io::write_normals(&mut f, &map, format, encode)?;
        b.bent = map.texels;
        files.push(f);
    }
    // The normals move into the writer: a 4096² map is 192 MiB of floats.
    let normals = std::mem::replace(&mut b.normals, crate::vocab::NormalMap { width: w, height: h, texels: Vec::new() });
    let mut held = BakedJob::held(&plan.files, normals, preview, mips);
    if !plan.files.packs.is_empty() {
        // A pack's thickness is over [0, D], as the PNG's.
        let d = job.maps.map_or(1.0, |m| m.thickness_distance);
        let gray = |texels: Vec<f32>| crate::vocab::GrayMap { width: w, height: h, texels };
        let (ao, thickness) = (gray(std::mem::take(&mut b.ao)), gray(b.thickness.iter().map(|t| (t / d).clamp(0.0, 1.0)).collect()));
        let maps = super::pack::PackInputs {
            size: (w, h),
            heights: None,
            thickness: Some(&thickness),
            ao: Some(&ao),
            curvature: None,
            roughness: None,
        };
        held.pack_held(maps, pack_files)?;
        b.ao = ao.texels;
    }
    held.finish()?;
    for f in files {
        f.commit()?;
    }
    Ok(())
}
