//! [`JobPlan`]: what a job will run and write, complete before any GPU object exists and made
//! from the job alone. `--dry-run` prints it, `bake --timings` names its passes, and the batch
//! lists its pipeline variants; the tile and buffer plan follows from it and the device's
//! limits (`Baker::plan` of [`JobPlan::request`]).

use super::resolve::Job;
use crate::bake::{packing_for, pipeline_label, slopes_label, LayerInput, Packing, Request};
use crate::error::{Error, Result};
use crate::io::{Content, MipNormals};
use crate::vocab::{BakeSettings, Outputs};
use std::fmt;

/// One pass a job runs on the device, in order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Pass {
    /// The core bake: this pipeline variant (`glsl/bake*.comp`); a layered job's writes the
    /// base's slopes.
    Bake(String),
    /// A layer added to the slopes (`glsl/layer.comp`): its number, input and settings.
    Layer(usize, String, String),
    /// A layered job's last pass: the results from the summed slopes (this variant).
    FromSlopes(String),
    /// UV-space rasterization of the mesh's triangles (`glsl/mesh_raster.comp`).
    MeshRaster,
    /// Blinn's normal on the mesh's frames per covered texel (`glsl/mesh_shade.comp`).
    MeshShade,
    /// Edge padding, this many rounds (`glsl/mesh_pad.comp`).
    MeshPad(u32),
    /// The lit preview of the plane or sphere (`glsl/preview.comp`).
    Preview,
    /// The lit preview of the mesh (`glsl/mesh_view.comp`).
    MeshPreview,
    /// Ambient occlusion from the heights (`glsl/ao_sweep.comp`, `glsl/ao_gather.comp`): its
    /// slices and radius, texels (as text: the plan compares whole).
    Ao(u32, String),
    /// Mean curvature from the normals (`glsl/curvature.comp`).
    Curvature,
    /// A packed texture made on the host: its name and its channels' sources.
    Pack(String, String),
    /// The mip chain's levels (`glsl/mip.comp`): how their normals are made.
    Mips(&'static str),
    /// A texture output's levels encoded (`glsl/encode.comp`) in this format.
    Encode(&'static str),
}

impl fmt::Display for Pass {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Pass::Bake(label) | Pass::FromSlopes(label) => write!(f, "{label}"),
            Pass::Layer(i, name, what) => write!(f, "layer {i} {name} ({what})"),
            Pass::MeshRaster => write!(f, "mesh raster"),
            Pass::MeshShade => write!(f, "mesh shade"),
            Pass::MeshPad(n) => write!(f, "mesh padding ×{n}"),
            Pass::Preview => write!(f, "preview"),
            Pass::MeshPreview => write!(f, "mesh preview"),
            Pass::Ao(d, r) => write!(f, "ao ({d} slices, radius {r} texels)"),
            Pass::Curvature => write!(f, "curvature"),
            Pass::Pack(name, sources) => write!(f, "pack {name} ({sources})"),
            Pass::Mips(rule) => write!(f, "mips ({rule})"),
            Pass::Encode(format) => write!(f, "encode {format}"),
        }
    }
}

/// Everything a job will do, decided up front.
#[derive(Debug, Clone, PartialEq)]
pub struct JobPlan {
    /// The device passes, in order.
    pub passes: Vec<Pass>,
    /// The core bake's math (for a mesh job, its core scale).
    pub core: BakeSettings,
    /// What the core bake writes.
    pub core_outputs: Outputs,
    /// What the core bake's normals buffer holds: exactly one encoder's bytes when a single
    /// normal map is all that reads them.
    pub packing: Packing,
    /// Whether the map is held whole (a preview or a mesh needs all of it); else it streams from
    /// file to file in bands.
    pub whole: bool,
    /// Each file with its encoding, in words.
    pub outputs: Vec<(String, String)>,
    /// Whether the host reads the float normals (a row encoder or a preview does), or only
    /// the mip chain does on the device.
    pub read_normals: bool,
}

impl JobPlan {
    /// The plan of `job`.
    pub fn new(job: &Job) -> Result<JobPlan> {
        let contents: Vec<Content> = job.outputs.iter().map(|o| o.content).collect();
        let (core, core_outputs, packing) = match &job.mesh {
            Some(m) => (BakeSettings { scale: m.job.core_scale(), ..job.settings }, m.job.core_outputs(), Packing::F32),
            None => {
                // AO reads the heights alone; curvature reads the normals.
                let normals = contents.iter().any(|c| !matches!(c, Content::Derivatives | Content::AoExr | Content::AoPng));
                let derivatives = contents.contains(&Content::Derivatives) || !normals;
                let outputs = Outputs { normals, derivatives };
                (job.settings, outputs, packing_for(&contents, &job.encode))
            }
        };
        let none = || Error::Internal("a job with nothing to bake".into());
        let mut passes = match job.layers.is_empty() {
            true => vec![Pass::Bake(pipeline_label(&core, core_outputs).ok_or_else(none)?)],
            false => {
                let slopes = Outputs { normals: false, derivatives: true };
                let mut p = vec![Pass::Bake(pipeline_label(&core, slopes).ok_or_else(none)?)];
                p.extend(job.layers.iter().enumerate().map(|(i, l)| Pass::Layer(i + 1, l.name.clone(), l.settings.describe())));
                p.push(Pass::FromSlopes(slopes_label(&core, core_outputs).ok_or_else(none)?));
                p
            }
        };
        if let Some(m) = &job.mesh {
            passes.extend([Pass::MeshRaster, Pass::MeshShade, Pass::MeshPad(m.job.padding)]);
        }
        if job.preview.is_some() {
            passes.push(if job.mesh.is_some() { Pass::MeshPreview } else { Pass::Preview });
        }
        if let Some(a) = &job.ao {
            passes.push(Pass::Ao(a.directions, crate::vocab::shortest(a.radius)));
        }
        if job.curvature.is_some() {
            passes.push(Pass::Curvature);
        }
        if let Some(t) = &job.texture {
            passes.push(Pass::Mips(if t.mip_normals == MipNormals::Slope { "slope" } else { "average" }));
            for o in job.outputs.iter().filter(|o| o.content.chained()) {
                let format = if o.content.is_roughness() { "roughness" } else { t.format.name() };
                passes.push(Pass::Encode(format));
            }
        }
        for (o, pack) in job.outputs.iter().zip(super::mips::pack_of(job)) {
            if let Some(p) = pack {
                let sources: Vec<String> = p.channels.iter().map(super::pack::spec::PackSource::name).collect();
                passes.push(Pass::Pack(o.name.clone(), sources.join(", ")));
            }
        }
        let outputs = job.outputs.iter().map(|o| (o.name.clone(), encoding(job, o.content))).collect();
        let read_normals = job.preview.is_some() || job.curvature.is_some() || contents.iter().any(|c| c.normal_format().is_some());
        let whole = job.mesh.is_some() || job.preview.is_some() || job.ao.is_some() || job.curvature.is_some() || !job.packs.is_empty();
        Ok(JobPlan { passes, core, core_outputs, packing, whole, outputs, read_normals })
    }

    /// The pipeline variant as `batch --dry-run` lists it: the core bake's, and the mesh's space.
    pub fn variant(&self, job: &Job) -> String {
        let mut core = self.passes.first().map(Pass::to_string).unwrap_or_default();
        if !job.layers.is_empty() {
            core = format!("{core} + {} layer(s)", job.layers.len());
        }
        match &job.mesh {
            Some(m) => format!("{core} + mesh {}", if m.job.object_space { "object" } else { "tangent" }),
            None => core,
        }
    }

    /// The core bake of `job`'s `width` × `height` map as one request: its `layers` (as read),
    /// the mip chain riding on its bands where the job has texture outputs (a mesh job makes
    /// its chain from the mesh's normals instead) with the artist's roughness map beside it;
    /// the normals buffer holds `packing`, and the host reads the float normals where
    /// `read_normals` (or the plan says a row encoder or a preview needs them).
    pub fn request<'a>(
        &self,
        job: &Job,
        (width, height): (u32, u32),
        layers: &'a [LayerInput],
        packing: Packing,
        read_normals: bool,
    ) -> Result<Request<'a>> {
        let mips = super::mips::mip_plan(job, width, height).filter(|_| job.mesh.is_none());
        let roughness = match mips {
            Some(_) => super::mips::open_rough_in(job, width, height)?,
            None => None,
        };
        let read_normals = read_normals || self.read_normals;
        Ok(Request { width, height, settings: self.core, outputs: self.core_outputs, packing, read_normals, layers, mips, roughness })
    }
}

/// How `content` is written, in words.
fn encoding(job: &Job, content: Content) -> String {
    let Some(t) = job.texture.as_ref().filter(|_| content.chained()) else { return content.encoding(&job.encode) };
    let mips = match t.mips {
        None => "full mip chain".to_string(),
        Some(1) => "no mips".to_string(),
        Some(n) => format!("up to {n} levels"),
    };
    let zstd = t.zstd.map(|l| format!(", zstd {l}")).unwrap_or_default();
    match content {
        Content::NormalDds => format!("DDS{} {}, {mips}", if t.dds_legacy { " legacy" } else { "" }, t.format.name().to_uppercase()),
        Content::NormalKtx2 => format!("KTX2 {}, {mips}{zstd}", t.format.name().to_uppercase()),
        Content::RoughnessDds => format!("DDS{} BC4 roughness, {mips}", if t.dds_legacy { " legacy" } else { "" }),
        Content::RoughnessKtx2 => format!("KTX2 BC4 roughness, {mips}{zstd}"),
        other => other.encoding(&job.encode),
    }
}

impl fmt::Display for JobPlan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let passes: Vec<String> = self.passes.iter().map(Pass::to_string).collect();
        let outputs: Vec<String> = self.outputs.iter().map(|(name, encoding)| format!("{name} ({encoding})")).collect();
        write!(f, "{}; {}; writes {}", passes.join(" → "), if self.whole { "held whole" } else { "streamed" }, outputs.join(", "))
    }
}
