//! What a transfer bake is asked for ([`TransferJob`], with the maps cast from its hits,
//! [`RayMaps`], and those read off the high mesh there, [`Carried`]) and what it gives back
//! ([`Transferred`], [`TransferTimes`]).

pub use crate::math::mesh::frames::{RayNormals, TangentFrame};
pub use crate::math::mesh::carried::TextureWrap;
use crate::math::mesh::texture::TexturePyramid;
use crate::vk::accel::BuildStats;
use crate::vocab::{Green, NormalMap};
use std::time::Duration;

/// What a transfer bake does, beyond the two meshes.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TransferJob {
    /// F: how far in front of the low surface rays start (ignored with a cage).
    pub front: f32,
    /// B: how far behind it they reach.
    pub back: f32,
    /// Object-space normals (else tangent space).
    pub object_space: bool,
    /// Tangent space's green channel.
    pub green: Green,
    /// Samples a texel: 1, 4, 9, 16 or 64.
    pub samples: u32,
    /// Rounds of edge padding.
    pub padding: u32,
    /// Keep each texel's hit distance and position ([`Transferred::heights`] and
    /// [`Transferred::positions`]; empty otherwise, which saves 32 bytes a texel).
    pub hits: bool,
    /// The maps cast from the hits (AO, bent normals, thickness), where any is made.
    pub maps: Option<RayMaps>,
    /// The frame a tangent-space map is written in (the engine's decode).
    pub frame: TangentFrame,
    /// Where the rays point: the normals averaged over shared positions, or the mesh's own.
    pub ray_normals: RayNormals,
    /// Skip a hit whose high normal (interpolated from its vertices) faces away from the ray's
    /// origin, for the normals' rays and AO's, and go on to the next.
    pub ignore_backfaces: bool,
}

/// The maps a transfer casts from each texel's hits on the high mesh: `rays` a texel, shared
/// by its samples (ray k from sample k mod the samples), their directions stratified and
/// cosine-distributed about the high normal (AO, bent normals: a ray is occluded by a hit
/// within `ao_distance`) or its opposite (thickness: the distance to the far side, at most
/// `thickness_distance`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RayMaps {
    /// Rays a texel.
    pub rays: u32,
    /// Make the ambient occlusion and the bent normals.
    pub ao: bool,
    /// Make the thickness.
    pub thickness: bool,
    /// A hit within this occludes an AO ray.
    pub ao_distance: f32,
    /// AO's rays see every part (else, with name matching, the texel's own part).
    pub all_parts: bool,
    /// How far thickness rays reach; one that reaches it (or leaves the mesh) counts this.
    pub thickness_distance: f32,
    /// How far off the hit the rays start, along the high normal.
    pub offset: f32,
    /// An open high mesh's bounding-box diagonal: a thickness ray meeting nothing within it
    /// has left the mesh (counted in [`Transferred::escaped`]). 0 for a closed mesh, whose
    /// rays cannot leave it: no such probe is cast.
    pub reach: f32,
}

/// The most texture slots one transfer samples (`--albedo` and `--high-texture` together).
pub const MAX_SLOTS: usize = 4;

/// What a transfer reads off the high mesh at each hit besides its normal, each the mean over
/// a texel's hits: its vertex colours, texture slots through its UVs, its curvature, and the
/// material and part of the hit nearest the texel's centre.
#[derive(Debug, Clone, Default)]
pub struct Carried {
    /// The vertex colours (the high mesh's, linear), interpolated at the hit.
    pub color: bool,
    /// Per material of the high mesh, per slot sampled (at most [`MAX_SLOTS`], in output
    /// order), what it reads.
    pub table: Vec<Vec<SlotSample>>,
    /// Slots sampled.
    pub slots: usize,
    /// The textures the table reads, with their mips.
    pub textures: Vec<TexturePyramid>,
    /// Per high vertex, its mean curvature (empty: no curvature map).
    pub curvature: Vec<f32>,
    /// Each texel's material and part.
    pub ids: bool,
    /// Per low triangle, its UV island (empty: no island map).
    pub islands: Vec<u32>,
}

impl Carried {
    /// Whether the pass reads anything off the high mesh.
    pub fn any(&self) -> bool {
        self.color || self.slots > 0 || !self.curvature.is_empty() || self.ids
    }
}

/// What one slot of one material reads: a texture (an index into [`Carried::textures`]) times
/// a factor, or the factor alone; one channel as gray, or all.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlotSample {
    /// The texture.
    pub texture: Option<u32>,
    /// Its wrap modes (u, v).
    pub wrap: [TextureWrap; 2],
    /// The channel read as gray (0 R … 3 A), or all four.
    pub channel: Option<u8>,
    /// Linear RGBA.
    pub factor: [f32; 4],
}

/// The maps of what the high mesh carries, each padded (empty where not asked for).
#[derive(Debug, Clone, Default)]
pub struct CarriedMaps {
    /// Per texel, the vertex colour, linear RGBA.
    pub color: Vec<[f32; 4]>,
    /// Per slot, per texel, its value (linear RGBA; gray slots in R, G and B).
    pub slots: Vec<Vec<[f32; 4]>>,
    /// Per texel, the mean curvature, 1/units.
    pub curvature: Vec<f32>,
    /// Per texel, the material of the hit nearest its centre (`u32::MAX`: none).
    pub materials: Vec<u32>,
    /// Per texel, the part of that hit (an index into the high mesh's parts, `u32::MAX`: none).
    pub parts: Vec<u32>,
    /// Per texel, the UV island of its low triangle (`u32::MAX`: none).
    pub islands: Vec<u32>,
}

/// A transfer's maps and counts.
#[derive(Debug, Clone)]
pub struct Transferred {
    /// The normal map (padded).
    pub normals: NormalMap,
    /// Per texel, the fraction of its covered samples whose ray missed (0 where uncovered).
    pub misses: Vec<f32>,
    /// Per texel, the mean signed distance from the low surface to the hit, positive towards
    /// the cage (0 where nothing was hit); empty unless the job keeps hits.
    pub heights: Vec<f32>,
    /// Per texel, the mean hit position (0 where nothing was hit); empty unless the job keeps
    /// hits.
    pub positions: Vec<[f32; 3]>,
    /// Per texel, whether some sample hit the high mesh.
    pub hit: Vec<bool>,
    /// Per texel, the unoccluded fraction of its AO rays, 1 in the open (padded); empty
    /// without AO.
    pub ao: Vec<f32>,
    /// Per texel, the mean unoccluded direction, unit, in the map's space (padded); empty
    /// without AO.
    pub bent: Vec<[f32; 3]>,
    /// Per texel, the mean over its rays of min(distance to the far side, D) (padded); empty
    /// without thickness.
    pub thickness: Vec<f32>,
    /// What was read off the high mesh.
    pub carried: CarriedMaps,
    /// Thickness rays that left the mesh (counted as D).
    pub escaped: u64,
    /// Rays cast for the maps (AO and thickness each).
    pub map_rays: u64,
    /// Texels the low mesh covers.
    pub covered: u64,
    /// Covered texels none of whose rays hit.
    pub missed: u64,
    /// Covered texels some of whose rays missed.
    pub partly_missed: u64,
    /// Texels filled by padding.
    pub padded: u64,
    /// Low corners whose averaged ray normal vanished (opposite faces on one point), which
    /// cast along their own normal instead.
    pub ray_normal_fallbacks: usize,
    /// Rays cast at the high mesh (covered samples).
    pub rays: u64,
    /// The high mesh's bottom level.
    pub high_build: BuildStats,
    /// Stage times.
    pub times: TransferTimes,
}

/// Where a transfer's time went.
#[derive(Debug, Clone, Copy, Default)]
pub struct TransferTimes {
    /// Building both acceleration structures (upload, build, compaction).
    pub build: Duration,
    /// The ray passes, wall time: buffers, every band's dispatch and readback.
    pub rays: Duration,
    /// GPU time of the ray passes (timestamps; `None` without them).
    pub rays_gpu: Option<Duration>,
    /// The rings and the padding rounds.
    pub padding: Duration,
}
