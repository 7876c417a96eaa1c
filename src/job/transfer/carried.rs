//! The maps a transfer reads off its high mesh besides the normals (`--color`, `--albedo`,
//! `--high-texture`, `--material-id`, `--object-id`, `--uv-islands`, `--curvature`): their
//! files resolved ([`CarriedPlan`]), what the pass needs made from the meshes
//! ([`carried_input`]: textures decoded, curvature estimated, islands found, every lack named),
//! and the files written ([`write_carried`]).

use crate::bake::{part_names, Carried, SlotSample, Transferred, MAX_SLOTS};
use crate::error::{Error, Result};
use crate::io::{self, AtomicFile, ColorFile, EncodeOptions, OutputFormat};
use crate::job::settings::origin::Origin;
use crate::job::transfer::TransferSpec;
use crate::math::mesh::carried::{id_colors, srgb_to_linear, SLOTS};
use crate::math::mesh::transfer::HighMesh;
use crate::math::mesh::Mesh;
use std::path::PathBuf;

/// The carried maps a transfer writes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CarriedPlan {
    /// The vertex colours.
    pub color: Option<PathBuf>,
    /// The slots sampled through the high UVs and their files, `--albedo`'s (`base_color`)
    /// first.
    pub slots: Vec<(&'static str, PathBuf)>,
    /// The material IDs.
    pub material_id: Option<PathBuf>,
    /// The part IDs.
    pub object_id: Option<PathBuf>,
    /// The low mesh's UV islands.
    pub uv_islands: Option<PathBuf>,
    /// The curvature.
    pub curvature: Option<PathBuf>,
    /// Whether a pack reads the curvature.
    pub curvature_for_pack: bool,
    /// K, as given.
    pub curvature_range: Option<f64>,
    /// The colour maps' PNG bits: `--bits`, else 8 (the normal map's default is 16).
    pub bits: crate::io::PngBits,
    /// A KTX2's zstd level (`--zstd`).
    pub zstd: Option<i32>,
}

impl CarriedPlan {
    /// Each file with its key, for the check that no file is written twice.
    pub fn files(&self) -> Vec<(&std::path::Path, &'static str)> {
        let mut out: Vec<(&std::path::Path, &'static str)> = Vec::new();
        for (p, k) in [(&self.color, "color"), (&self.material_id, "material_id"), (&self.object_id, "object_id"), (&self.uv_islands, "uv_islands"), (&self.curvature, "curvature")] {
            if let Some(p) = p {
                out.push((p, k));
            }
        }
        for (slot, p) in &self.slots {
            out.push((p, if *slot == "base_color" && out.iter().all(|(_, k)| *k != "albedo") { "albedo" } else { "high_texture" }));
        }
        out
    }

    /// Whether the curvature is made.
    pub fn wants_curvature(&self) -> bool {
        self.curvature.is_some() || self.curvature_for_pack
    }
}

/// The carried maps' flags resolved: each file a .png or .exr, each `--high-texture` a known
/// slot, four slots at most.
pub fn resolve_carried(spec: &TransferSpec, origin: &Origin) -> Result<CarriedPlan> {
    let format = |key: &str, p: &PathBuf| match OutputFormat::from_path(p) {
        Some(OutputFormat::Png | OutputFormat::Exr) => Ok(p.clone()),
        None if key != "curvature" && crate::io::Container::of(p).is_some() => Ok(p.clone()),
        _ => Err(origin.err(key, format!("{}: write .png, .exr{}", p.display(), if key == "curvature" { "" } else { ", .dds or .ktx2" }))),
    };
    let bits = spec.textures.bits.unwrap_or(crate::io::PngBits::Eight);
    let mut plan = CarriedPlan { curvature_range: spec.curvature_range, bits, zstd: spec.textures.zstd, ..CarriedPlan::default() };
    let keyed = [
        ("color", &spec.color, &mut plan.color),
        ("material_id", &spec.material_id, &mut plan.material_id),
        ("object_id", &spec.object_id, &mut plan.object_id),
        ("uv_islands", &spec.uv_islands, &mut plan.uv_islands),
        ("curvature", &spec.curvature, &mut plan.curvature),
    ];
    for (key, given, slot) in keyed {
        if let Some(p) = given {
            *slot = Some(format(key, p)?);
        }
    }
    if let Some(p) = &spec.albedo {
        plan.slots.push(("base_color", format("albedo", p)?));
    }
    for t in &spec.high_texture {
        let names = SLOTS.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ");
        let (name, file) = t.split_once('=').ok_or_else(|| origin.err("high_texture", format!("'{t}': give NAME=FILE, NAME one of {names}")))?;
        let slot = SLOTS.iter().find(|(n, _)| *n == name).map(|(n, _)| *n).ok_or_else(|| origin.err("high_texture", format!("'{name}' is not a slot: use {names}")))?;
        plan.slots.push((slot, format("high_texture", &PathBuf::from(file))?));
    }
    if plan.slots.len() > MAX_SLOTS {
        return Err(origin.err("high_texture", format!("{} textures: a transfer samples at most {MAX_SLOTS} (--albedo's included)", plan.slots.len())));
    }
    use crate::job::pack::spec::PackSource;
    plan.curvature_for_pack = spec.pack.iter().any(|p| p.channels.contains(&PackSource::Curvature));
    if spec.curvature_range.is_some() && !plan.wants_curvature() {
        return Err(origin.err("curvature_range", "goes with --curvature or a pack of curvature"));
    }
    if let Some(k) = spec.curvature_range {
        if k.is_nan() || k <= 0.0 {
            return Err(origin.err("curvature_range", format!("{k}: a range is more than 0")));
        }
    }
    Ok(plan)
}

/// What the pass reads off `high` for `plan`, with `low`'s islands: checked (a map that needs
/// what a part lacks names the part), its textures decoded with their mips.
pub fn carried_input(plan: &CarriedPlan, high: &HighMesh, low: &Mesh) -> Result<Carried> {
    let mut carried = Carried { color: plan.color.is_some(), ids: plan.material_id.is_some() || plan.object_id.is_some(), ..Carried::default() };
    if carried.color {
        if let Some(part) = high.part_lacking(&high.colors) {
            return Err(Error::Input(format!("--color: the high part '{part}' has no vertex colours")));
        }
    }
    let materials = high.materials_or_default();
    let material_of = |t: usize| high.triangle_materials.get(t).copied().unwrap_or(0) as usize;
    for (slot, _) in &plan.slots {
        let flag = if *slot == "base_color" { "--albedo".to_string() } else { format!("--high-texture {slot}") };
        if *slot != "base_color" && !materials.iter().any(|m| m.slot(slot).is_some_and(|s| s.texture.is_some())) {
            let names: Vec<String> = materials.iter().map(|m| format!("'{}'", m.name)).collect();
            return Err(Error::Input(format!("{flag}: no material of the high mesh has a texture for {slot} (its materials: {})", names.join(", "))));
        }
        // A part without UVs whose materials sample a texture here cannot be made.
        for (name, r) in &high.parts {
            let textured = (r.start..r.end).any(|t| materials[material_of(t as usize)].slot(slot).is_some_and(|s| s.texture.is_some()));
            let lacks = high.uvs.is_empty() || high.indices[3 * r.start as usize..3 * r.end as usize].iter().any(|&i| high.uvs[i as usize][0].is_nan());
            if textured && lacks {
                return Err(Error::Input(format!("{flag}: the high part '{name}' has no texture coordinates for its textures")));
            }
        }
    }
    // Each texture decoded once, however many materials and slots read it, the textures side
    // by side on the host's cores.
    let mut refs: Vec<(&crate::math::mesh::carried::TextureRef, &str, &str)> = Vec::new();
    for m in &materials {
        let mut row = Vec::with_capacity(plan.slots.len());
        for (slot, _) in &plan.slots {
            let s = m.slot(slot);
            let t = s.and_then(|s| s.texture.as_ref());
            let texture = t.map(|t| match refs.iter().position(|(r, _, _)| r.source == t.source && r.srgb == t.srgb) {
                Some(k) => k as u32,
                None => {
                    refs.push((t, &m.name, slot));
                    refs.len() as u32 - 1
                }
            });
            row.push(SlotSample {
                texture,
                wrap: t.map_or(Default::default(), |t| t.wrap),
                channel: t.map_or_else(|| gray_channel(slot), |t| t.channel),
                factor: s.map_or(if *slot == "base_color" { [1.0; 4] } else { [0.0, 0.0, 0.0, 1.0] }, |s| s.factor),
            });
        }
        carried.table.push(row);
    }
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(refs.len().max(1));
    let decoded: Vec<Result<_>> = std::thread::scope(|scope| {
        let chunks: Vec<_> = refs.chunks(refs.len().div_ceil(threads).max(1)).map(|chunk| scope.spawn(move || chunk.iter().map(|(t, m, s)| io::load_texture(t, m, s)).collect::<Vec<_>>())).collect();
        chunks.into_iter().flat_map(|c| c.join().unwrap_or_else(|_| vec![Err(Error::Internal("a texture decode panicked".into()))])).collect()
    });
    carried.textures = decoded.into_iter().collect::<Result<_>>()?;
    carried.slots = plan.slots.len();
    if plan.wants_curvature() {
        carried.curvature = crate::math::mesh::curvature::mean_curvature(&high.positions, &high.indices);
    }
    if plan.uv_islands.is_some() {
        carried.islands = crate::math::mesh::uv_islands::uv_islands(low).0;
    }
    Ok(carried)
}

/// The channel a slot without a texture reads as gray (its factor's), where it is a gray slot.
fn gray_channel(slot: &str) -> Option<u8> {
    match slot {
        "roughness" => Some(1),
        "metallic" => Some(2),
        "occlusion" => Some(0),
        "opacity" => Some(3),
        _ => None,
    }
}

/// K: as given, or the 99th percentile of |H| over the texels some ray hit (1 where all are 0).
pub fn curvature_range(plan: &CarriedPlan, b: &Transferred) -> Option<f64> {
    if !plan.wants_curvature() {
        return None;
    }
    plan.curvature_range.or_else(|| {
        let mut v: Vec<f32> = b.carried.curvature.iter().zip(&b.hit).filter(|(_, &h)| h).map(|(k, _)| k.abs()).collect();
        if v.is_empty() {
            return Some(1.0);
        }
        let k = ((v.len() - 1) as f64 * 0.99).round() as usize;
        let (_, p, _) = v.select_nth_unstable_by(k, f32::total_cmp);
        Some(if *p > 0.0 { *p as f64 } else { 1.0 })
    })
}

/// One carried map as it is written: its name (`color`, `albedo`, a slot's, `material_id`,
/// `object_id`, `uv_islands`, `curvature`), its file, its linear texels and how a PNG holds them.
pub struct CarriedImage<'a> {
    /// The map's name (Python's output name).
    pub name: String,
    /// Its file.
    pub path: &'a PathBuf,
    /// Linear RGBA (gray maps in R; the curvature in 1/units).
    pub texels: Vec<[f32; 4]>,
    /// 1, 3 or 4.
    pub channels: usize,
    /// Whether a PNG's codes are sRGB.
    pub srgb: bool,
}

/// Each carried map `plan` writes, from the pass's maps.
pub fn carried_images<'a>(plan: &'a CarriedPlan, b: &Transferred, high: &HighMesh) -> Vec<CarriedImage<'a>> {
    let c = &b.carried;
    let mut out = Vec::new();
    // RGBA where some texel a ray hit is not opaque (the others hold 0).
    let channels = |t: &[[f32; 4]]| if t.iter().zip(&b.hit).any(|(v, &hit)| hit && v[3] < 0.999) { 4 } else { 3 };
    if let Some(p) = &plan.color {
        out.push(CarriedImage { name: "color".into(), path: p, texels: c.color.clone(), channels: channels(&c.color), srgb: true });
    }
    let materials = high.materials_or_default();
    for ((slot, p), texels) in plan.slots.iter().zip(&c.slots) {
        // Written as the slot's textures are: colour or data, gray where one channel is read.
        let first = materials.iter().filter_map(|m| m.slot(slot)).find(|s| s.texture.is_some()).and_then(|s| s.texture.as_ref());
        let srgb = first.map_or(*slot == "base_color" || *slot == "emissive" || *slot == "specular", |t| t.srgb && t.channel.is_none());
        let gray = first.map_or(gray_channel(slot).is_some(), |t| t.channel.is_some());
        let name = if *slot == "base_color" { "albedo".to_string() } else { slot.to_string() };
        out.push(CarriedImage { name, path: p, texels: texels.clone(), channels: if gray { 1 } else { channels(texels) }, srgb });
    }
    // IDs: their colours (sRGB codes in a PNG, linear here and in an EXR); black where none.
    let id_map = |ids: &[u32], names: &[String]| -> Vec<[f32; 4]> {
        let colours: Vec<[f32; 4]> = id_colors(names).into_iter().map(|c| [srgb_to_linear(c[0]), srgb_to_linear(c[1]), srgb_to_linear(c[2]), 1.0]).collect();
        ids.iter().map(|&i| colours.get(i as usize).copied().unwrap_or([0.0, 0.0, 0.0, 1.0])).collect()
    };
    if let Some(p) = &plan.material_id {
        let names: Vec<String> = materials.iter().map(|m| m.name.clone()).collect();
        out.push(CarriedImage { name: "material_id".into(), path: p, texels: id_map(&c.materials, &names), channels: 3, srgb: true });
    }
    if let Some(p) = &plan.object_id {
        out.push(CarriedImage { name: "object_id".into(), path: p, texels: id_map(&c.parts, &part_names(high)), channels: 3, srgb: true });
    }
    if let Some(p) = &plan.uv_islands {
        let count = c.islands.iter().filter(|&&i| i != u32::MAX).max().map_or(0, |m| m + 1);
        let names: Vec<String> = (0..count).map(|i| format!("island {i}")).collect();
        out.push(CarriedImage { name: "uv_islands".into(), path: p, texels: id_map(&c.islands, &names), channels: 3, srgb: true });
    }
    if let Some(p) = &plan.curvature {
        out.push(CarriedImage { name: "curvature".into(), path: p, texels: c.curvature.iter().map(|&v| [v, v, v, 1.0]).collect(), channels: 1, srgb: false });
    }
    out
}

/// Writes the carried maps to temporary files (committed with the transfer's other files): the
/// curvature as an EXR in 1/units or a PNG over [-K, K], the rest through `io::write_color`.
pub fn write_carried(plan: &CarriedPlan, b: &Transferred, high: &HighMesh, (w, h): (u32, u32), encode: &EncodeOptions, range: Option<f64>) -> Result<Vec<AtomicFile>> {
    let write = |image: CarriedImage| -> Result<AtomicFile> {
        let mut f = AtomicFile::create(image.path)?;
        if image.name == "curvature" {
            let k = range.unwrap_or(1.0);
            let values: Vec<f32> = image.texels.iter().map(|t| t[0]).collect();
            match OutputFormat::from_path(image.path) {
                Some(OutputFormat::Exr) => io::write_height_exr(&mut f, w, h, &values, encode.depth)?,
                _ => io::write_height_png(&mut f, w, h, &values.iter().map(|&v| ((v as f64 / k + 1.0) / 2.0) as f32).collect::<Vec<_>>(), 1.0, encode.bits)?,
            }
        } else {
            let how = ColorFile {
                channels: image.channels,
                srgb: image.srgb,
                bits: plan.bits,
                depth: encode.depth,
                compression: encode.compression,
                png: encode.png_compression,
                zstd: plan.zstd,
            };
            io::write_color(&mut f, w, h, &image.texels, how)?;
        }
        Ok(f)
    };
    // The maps encoded side by side on the host's cores.
    let images = carried_images(plan, b, high);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(images.len().max(1));
    let mut queues: Vec<Vec<CarriedImage>> = (0..threads).map(|_| Vec::new()).collect();
    for (k, image) in images.into_iter().enumerate() {
        queues[k % threads].push(image);
    }
    let written: Vec<Result<AtomicFile>> = std::thread::scope(|scope| {
        let workers: Vec<_> = queues.into_iter().map(|q| scope.spawn(|| q.into_iter().map(write).collect::<Vec<_>>())).collect();
        workers.into_iter().flat_map(|t| t.join().unwrap_or_else(|_| vec![Err(Error::Internal("a map's encode panicked".into()))])).collect()
    });
    written.into_iter().collect()
}

/// The curvature over [0, 1] as a pack reads it: (H/K + 1)/2.
pub fn curvature_unit(b: &Transferred, k: f64) -> Vec<f32> {
    b.carried.curvature.iter().map(|&v| ((v as f64 / k + 1.0) / 2.0).clamp(0.0, 1.0) as f32).collect()
}

/// What `--json` says of the carried maps: each material's and part's ID colour, and K.
pub fn carried_json(plan: &CarriedPlan, high: &HighMesh, range: Option<f64>) -> serde_json::Value {
    let table = |names: Vec<String>| {
        let colours = id_colors(&names);
        let hex = |c: [f32; 3]| {
            let c = c.map(|v| (v * 255.0).round() as u8);
            serde_json::Value::from(format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]))
        };
        names.into_iter().zip(colours).map(|(n, c)| (n, hex(c))).collect::<serde_json::Map<_, _>>()
    };
    let mut out = serde_json::Map::new();
    if plan.material_id.is_some() {
        out.insert("material_ids".into(), table(high.materials_or_default().into_iter().map(|m| m.name).collect()).into());
    }
    if plan.object_id.is_some() {
        out.insert("object_ids".into(), table(part_names(high)).into());
    }
    if let Some(k) = range {
        out.insert("curvature_range".into(), k.into());
    }
    out.into()
}
