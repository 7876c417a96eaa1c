//! One high-to-low transfer job, from its flags to the files it writes: [`TransferSpec`]
//! (`spec.rs`: every setting, one name each, `None` when not given) →
//! [`resolve_transfer`] (every default and rule) → [`TransferPlan`] → [`run_transfer`] (read the
//! meshes, bake on the device, write each file atomically: `run.rs`).

use crate::job::settings::origin::Origin;
use crate::job::resolve::{resolve_for, Job, Packs};
use crate::job::settings::{JobSpec, SpaceArg};
use crate::job::transfer::spec::TransferSpec;
use crate::job::transfer::carried::{carried_input, curvature_range, resolve_carried, CarriedPlan};
use crate::bake::{RayMaps, TransferJob, Transferred};
use crate::error::{Error, Result};
use crate::io::{self, OutputFormat};
use crate::math::mesh::frames::{RayNormals, TangentFrame};
use crate::math::mesh::Mesh;
use crate::math::mesh::transfer::{bounds, boxes_overlap, samples_side, HighMesh, MAX_MAP_RAYS, RELATIVE_DISTANCE, RELATIVE_MAP_DISTANCE, RELATIVE_OFFSET};
use crate::Baker;
use std::path::PathBuf;
use std::time::{Duration, Instant};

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
    /// The maps read off the high mesh besides the normals.
    pub carried: CarriedPlan,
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
    use crate::job::pack::spec::PackSource;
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
    let frame = match spec.tangent_frame.as_deref() {
        None => TangentFrame::default(),
        Some(f) => TangentFrame::NAMED
            .iter()
            .find(|(name, _)| *name == f)
            .map(|(_, v)| *v)
            .ok_or_else(|| origin.err("tangent_frame", format!("'{f}': use mikktspace, vertex-bitangent or orthonormal")))?,
    };
    let ray_normals = match spec.ray_normals.as_deref() {
        None | Some("averaged") => RayNormals::Averaged,
        Some("mesh") => RayNormals::Mesh,
        Some(other) => return Err(origin.err("ray_normals", format!("'{other}': use averaged or mesh"))),
    };
    let ignore_backfaces = match spec.backfaces.as_deref() {
        None | Some("ignore") => true,
        Some("hit") => false,
        Some(other) => return Err(origin.err("backfaces", format!("'{other}': use ignore or hit"))),
    };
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
        textures: spec.textures.clone(),
        pack: spec.pack.clone(),
        ..JobSpec::default()
    };
    let files = resolve_for(&files, low.clone(), low.display().to_string(), origin, Packs::Transfer)?;
    let carried = resolve_carried(spec, origin)?;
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
        .chain(carried.files())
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
            frame,
            ray_normals,
            ignore_backfaces,
        },
        files,
        misses: spec.misses.clone(),
        height: spec.height.clone(),
        position: spec.position.clone(),
        ao: spec.ao.clone(),
        thickness: spec.thickness.clone(),
        bent_normals: spec.bent_normals.clone(),
        map_distances: [spec.ao_distance, spec.thickness_distance],
        carried,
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
    /// K: the curvature a PNG or a pack maps to 1 (where curvature is made).
    pub curvature_range: Option<f64>,
    /// What reading the high mesh warned of.
    pub high_warnings: Vec<String>,
    /// The carried maps' IDs and range, for `--json`.
    pub carried_json: serde_json::Value,
    /// Reading the meshes.
    pub read: Duration,
    /// Writing the files.
    pub write: Duration,
}

impl TransferRun {
    /// What the run warns of: thickness rays that left the high mesh (an open mesh), and low
    /// corners whose averaged ray normal vanished.
    pub fn warnings(&self) -> Vec<String> {
        let mut w = self.high_warnings.clone();
        match (self.job.maps, self.baked.escaped) {
            (Some(m), n) if m.thickness && n > 0 => w.push(format!(
                "{n} of {} thickness ray(s) left the high mesh (it is open there); each counts as --thickness-distance {}",
                self.baked.map_rays, m.thickness_distance
            )),
            _ => {}
        }
        if self.baked.ray_normal_fallbacks > 0 {
            w.push(format!(
                "{} low corner(s) share a position with corners facing the other way, so their averaged ray normal vanishes; they cast along their own normal",
                self.baked.ray_normal_fallbacks
            ));
        }
        w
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
            "acceleration_structure_bytes": { "high": b.high_build.compacted_bytes, "high_before_compaction": b.high_build.built_bytes },
            "carried": self.carried_json.clone(),
            "seconds": { "read": self.read.as_secs_f64(), "build": b.times.build.as_secs_f64(), "rays": b.times.rays.as_secs_f64(),
                         "rays_gpu": b.times.rays_gpu.map(|d| d.as_secs_f64()), "padding": b.times.padding.as_secs_f64(), "write": self.write.as_secs_f64() },
        })
    }
}

fn bad(path: &std::path::Path, message: impl Into<String>) -> Error {
    Error::Decode { path: path.to_path_buf(), message: message.into() }
}

/// The pass on meshes already read: the cage read, parts paired, the distances made from the
/// high mesh's box and the boxes checked, then the rays. Returns the run and both meshes.
pub(super) fn transfer_loaded(baker: &mut Baker, plan: &TransferPlan, loaded: io::LoadedMesh, mut high: HighMesh) -> Result<(TransferRun, Mesh, HighMesh)> {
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
        return Err(Error::Input(format!(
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
    let t = Instant::now();
    let carried = carried_input(&plan.carried, &high, &low)?;
    let read = read + t.elapsed();
    let baked = baker.transfer_carried(w, h, &low, cage.as_ref(), &high, sees.as_deref(), &job, &carried)?;
    let triangles = [low.triangles(), high.triangles()];
    let curvature_range = curvature_range(&plan.carried, &baked);
    let high_warnings = std::mem::take(&mut high.warnings);
    let carried_json = crate::job::transfer::carried::carried_json(&plan.carried, &high, curvature_range);
    let run = TransferRun { baked, job, triangles, generated_normals: high.generated_normals, curvature_range, high_warnings, carried_json, read, write: Duration::ZERO };
    Ok((run, low, high))
}

/// Appends `part` (one file's high mesh, its normals made) to `high`.
pub(super) fn append(high: &mut HighMesh, part: HighMesh) {
    let (v, t, theirs) = (high.positions.len() as u32, high.triangles() as u32, part.triangles());
    // Per-vertex attributes one file has and another lacks: NaN (lacking) for the other's.
    fn join<const N: usize>(a: &mut Vec<[f32; N]>, b: Vec<[f32; N]>, (na, nb): (usize, usize)) {
        if a.is_empty() && b.is_empty() {
            return;
        }
        a.resize(na, [f32::NAN; N]);
        if b.is_empty() {
            a.resize(na + nb, [f32::NAN; N]);
        } else {
            a.extend(b);
        }
    }
    let counts = (high.positions.len(), part.positions.len());
    join(&mut high.uvs, part.uvs, counts);
    join(&mut high.colors, part.colors, counts);
    // Materials: the first file's as they are; each later one's after them (a file without
    // any takes the default material, made material 0 where the mesh had none).
    let mine = high.triangles();
    if mine == 0 {
        high.materials = part.materials;
        high.triangle_materials = part.triangle_materials;
    } else {
        if high.materials.is_empty() {
            high.materials.push(crate::math::mesh::carried::HighMaterial::default_material());
        }
        let m = high.materials.len() as u32;
        high.triangle_materials.resize(mine, 0);
        if part.materials.is_empty() {
            high.triangle_materials.extend(std::iter::repeat_n(0, theirs));
        } else {
            high.triangle_materials.extend((0..theirs).map(|k| m + part.triangle_materials.get(k).copied().unwrap_or(0)));
            high.materials.extend(part.materials);
        }
    }
    high.warnings.extend(part.warnings);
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
    let mut materials = Vec::with_capacity(high.triangle_materials.len());
    let mut parts = Vec::new();
    for name in &names {
        let start = (indices.len() / 3) as u32;
        for (_, r) in high.parts.iter().filter(|(n, _)| n == name) {
            indices.extend_from_slice(&high.indices[3 * r.start as usize..3 * r.end as usize]);
            if !high.triangle_materials.is_empty() {
                materials.extend_from_slice(&high.triangle_materials[r.start as usize..r.end as usize]);
            }
        }
        parts.push((name.clone(), start..(indices.len() / 3) as u32));
    }
    high.indices = indices;
    high.triangle_materials = materials;
    high.parts = parts;
    let wanted: Vec<Option<u32>> =
        low_parts.iter().map(|l| names.iter().position(|n| *n == crate::math::mesh::transfer::high_name(l)).map(|i| i as u32)).collect();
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
