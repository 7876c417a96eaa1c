//! What running a job made: its counts and times ([`JobRun`]) and, for a program that wants
//! arrays rather than files, its maps held in memory ([`Maps`], a chain's [`Level`]s).

use crate::bake::{BakeStats, BufferPlan, MeshTimes, MipPiece, MipPlan};
use crate::vocab::{Derivatives, GrayMap, NormalMap};
use std::time::Duration;

/// What running a job did.
#[derive(Debug, Clone, Default)]
pub struct JobRun {
    /// Map width.
    pub width: u32,
    /// Map height.
    pub height: u32,
    /// Whether the input streamed from its file (else it was held whole).
    pub streamed: bool,
    /// Core-bake dispatches.
    pub tiles: usize,
    /// The core bake's buffers (one set per submission slot), as its tile plan sized them.
    pub buffers: Vec<BufferPlan>,
    /// The core bake's stage times.
    pub stats: BakeStats,
    /// The mesh passes, for a mesh job.
    pub mesh: Option<MeshRun>,
    /// NaN/±Inf heights replaced by `--replace-nonfinite`.
    pub replaced: usize,
    /// What went right but deserves a look (dropped triangles, overlapping islands).
    pub warnings: Vec<String>,
    /// The preview's render time.
    pub preview: Duration,
    /// The AO and curvature passes' time, upload and readback included.
    pub surface_maps: Duration,
    /// Their GPU time, where the device has timestamps.
    pub surface_maps_gpu: Option<Duration>,
    /// Encoding that did not overlap the bake.
    pub encode: Duration,
}

impl JobRun {
    /// GPU time of the job's passes, where the device has timestamps.
    pub fn gpu(&self) -> Option<Duration> {
        match &self.mesh {
            Some(m) => m.times.raster_gpu.zip(m.times.padding_gpu).map(|(a, b)| a + b),
            None => self.stats.dispatch_gpu,
        }
    }
}

/// A mesh job's passes.
#[derive(Debug, Clone, Default)]
pub struct MeshRun {
    /// Triangles baked.
    pub triangles: usize,
    /// Whether the tangents were generated (MikkTSpace).
    pub generated_tangents: bool,
    /// Texels covered by the mesh.
    pub covered: u64,
    /// Texels filled by padding.
    pub padded: u64,
    /// Stage times.
    pub times: MeshTimes,
}

/// A job's results held in memory ([`bake_memory`](super::bake_memory)'s): each map its job computes.
#[derive(Debug, Clone)]
pub struct Maps {
    /// The normals.
    pub normals: Option<NormalMap>,
    /// The derivatives B_u, B_v.
    pub derivatives: Option<Derivatives>,
    /// The ambient occlusion.
    pub ao: Option<GrayMap>,
    /// The curvature, as written (0.5 is flat).
    pub curvature: Option<GrayMap>,
    /// The mip chain's plan and the pieces its encodes made, where the job has a chain.
    pub mips: Option<(MipPlan, Vec<MipPiece>)>,
    /// A transfer's misses: 1 where a texel's rays all missed the high mesh, the fraction that
    /// missed where some did.
    pub misses: Option<GrayMap>,
    /// A transfer's hit distances from the low surface, positive towards the cage.
    pub heights: Option<GrayMap>,
    /// A transfer's hit positions, object space (3 channels).
    pub positions: Option<Level>,
    /// A transfer's thickness, in the meshes' units.
    pub thickness: Option<GrayMap>,
    /// A transfer's bent normals, in the map's space.
    pub bent_normals: Option<NormalMap>,
    /// What a transfer read off its high mesh, by name (`color`, `albedo`, a slot's,
    /// `material_id`, `object_id`, `uv_islands`, `curvature`): linear values, as an EXR holds
    /// them (the IDs' colours, the curvature in 1/units).
    pub carried: Vec<(String, Level)>,
    /// What the run did.
    pub run: JobRun,
}

/// A level of a chain in memory: its size and row-major values, `channels` a texel.
#[derive(Debug, Clone, PartialEq)]
pub struct Level {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Values a texel: 3 for normals, 1 for roughness.
    pub channels: usize,
    /// Row-major values.
    pub values: Vec<f32>,
}
