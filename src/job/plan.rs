//! [`JobPlan`]: what a job will run and write, complete before any GPU object exists and made
//! from the job alone. `--dry-run` prints it, `bake --timings` names its passes, and the batch
//! lists its pipeline variants; the tile and buffer plan follows from it and the device's
//! limits ([`JobPlan::bake_plan`]).

use super::resolve::Job;
use crate::bake::{packing_for, pipeline_label, BakePlan, Baker, Packing};
use crate::error::{Error, Result};
use crate::io::Content;
use crate::settings::{BakeSettings, Outputs};
use std::fmt;

/// One pass a job runs on the device, in order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Pass {
    /// The core bake: this pipeline variant (`glsl/bake*.comp`).
    Bake(String),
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
}

impl fmt::Display for Pass {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Pass::Bake(label) => write!(f, "{label}"),
            Pass::MeshRaster => write!(f, "mesh raster"),
            Pass::MeshShade => write!(f, "mesh shade"),
            Pass::MeshPad(n) => write!(f, "mesh padding ×{n}"),
            Pass::Preview => write!(f, "preview"),
            Pass::MeshPreview => write!(f, "mesh preview"),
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
}

impl JobPlan {
    /// The plan of `job`.
    pub fn new(job: &Job) -> Result<JobPlan> {
        let contents: Vec<Content> = job.outputs.iter().map(|o| o.content).collect();
        let (core, core_outputs, packing) = match &job.mesh {
            Some(m) => (BakeSettings { scale: m.job.core_scale(), ..job.settings }, m.job.core_outputs(), Packing::F32),
            None => {
                let normals = contents.iter().any(|c| *c != Content::Derivatives);
                let outputs = Outputs { normals, derivatives: contents.contains(&Content::Derivatives) };
                (job.settings, outputs, packing_for(&contents, &job.encode))
            }
        };
        let label = pipeline_label(&core, core_outputs).ok_or_else(|| Error::Internal("a job with nothing to bake".into()))?;
        let mut passes = vec![Pass::Bake(label)];
        if let Some(m) = &job.mesh {
            passes.extend([Pass::MeshRaster, Pass::MeshShade, Pass::MeshPad(m.job.padding)]);
        }
        if job.preview.is_some() {
            passes.push(if job.mesh.is_some() { Pass::MeshPreview } else { Pass::Preview });
        }
        let outputs = job.outputs.iter().map(|o| (o.name.clone(), o.content.encoding(&job.encode))).collect();
        Ok(JobPlan { passes, core, core_outputs, packing, whole: job.mesh.is_some() || job.preview.is_some(), outputs })
    }

    /// The pipeline variant as `batch --dry-run` lists it: the core bake's, and the mesh's space.
    pub fn variant(&self, job: &Job) -> String {
        let core = self.passes.first().map(Pass::to_string).unwrap_or_default();
        match &job.mesh {
            Some(m) => format!("{core} + mesh {}", if m.job.object_space { "object" } else { "tangent" }),
            None => core,
        }
    }

    /// The tiles and buffers of the core bake of a `width` × `height` map on `baker`'s device.
    pub fn bake_plan(&self, baker: &Baker, width: u32, height: u32) -> Result<BakePlan> {
        baker.plan(width, height, &self.core, self.core_outputs, self.packing)
    }
}

impl fmt::Display for JobPlan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let passes: Vec<String> = self.passes.iter().map(Pass::to_string).collect();
        let outputs: Vec<String> = self.outputs.iter().map(|(name, encoding)| format!("{name} ({encoding})")).collect();
        write!(f, "{}; {}; writes {}", passes.join(" → "), if self.whole { "held whole" } else { "streamed" }, outputs.join(", "))
    }
}
