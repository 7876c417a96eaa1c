//! The baker: one Vulkan context, the pipelines its bakes have needed so far, and the loop that
//! runs a plan tile by tile.

use super::band::{Band, BandDerivatives, BandNormals, BandSink};
use super::passes::PassPipelines;
use super::pipelines::{BakePipelines, Shape};
use super::plan::{BakePlan, Packing, MAX_TEXELS};
use crate::error::{Error, Result};
use crate::field::{Derivatives, HeightField, NormalMap};
use crate::io::FieldRows;
use crate::settings::{BakeSettings, Outputs};
use crate::vk::{Context, DeviceInfo, Submitter};
use std::borrow::Cow;
use std::sync::Arc;
use std::time::Duration;

/// How to open the baker's device.
#[derive(Debug, Clone, Default)]
pub struct BakerOptions {
    /// Turn on the Khronos validation layer and record its messages.
    pub validation: bool,
    /// A device index from `bumpbake devices`; `None` picks the best device.
    pub device: Option<usize>,
    /// Force square tiles of this side (tests and debugging); `None` sizes tiles by the limits.
    pub tile: Option<u32>,
    /// Cap on the device memory one bake's buffers may use together, bytes; tiles shrink to
    /// fit, and a map that cannot fit even in one-texel tiles is refused.
    pub max_device_memory: Option<u64>,
    /// Texels each shader invocation bakes (1, 2 or 4); `None` picks by device type: 4 on CPU
    /// devices, where `make bench` measured it fastest, else 1. The results are identical.
    pub texels_per_invocation: Option<u32>,
    /// Read heights through a workgroup tile in shared memory (`SHARED`) instead; `None` is off
    /// everywhere until a GPU measurement says otherwise. The results are identical.
    pub shared_memory: Option<bool>,
    /// Rows of texels each invocation bakes from its register block (1 or 2); `None` is 2 on
    /// CPU devices with the default texels per invocation (4×2 measured fastest), else 1.
    pub texel_rows: Option<u32>,
}

/// Where the time of one bake went.
#[derive(Debug, Clone, Copy, Default)]
pub struct BakeStats {
    /// Host time gathering tiles (with their halos) into the upload buffer.
    pub upload: Duration,
    /// GPU time of the dispatches, from timestamp queries; `None` without timestamp support.
    pub dispatch_gpu: Option<Duration>,
    /// Host time from submit to fence, dispatches included.
    pub dispatch_wall: Duration,
    /// Host time copying results out of the readback buffers.
    pub readback: Duration,
    /// Host time creating pipelines and buffers for this bake.
    pub setup: Duration,
    /// Dispatches run.
    pub tiles: usize,
    /// Host time reading the map once before the bake (float maps: the largest |h| and the
    /// finiteness check), zero for integer maps.
    pub scan: Duration,
    /// Time the bake waited for the decoder (decoding that did not overlap the GPU work).
    pub decode_wait: Duration,
    /// Time the bake waited for a full encoder queue.
    pub encode_wait: Duration,
    /// Time from the last band to the encoders' end (encoding that did not overlap).
    pub encode_tail: Duration,
}

/// The results of one bake: what was asked for, and nothing else.
#[derive(Debug, Clone)]
pub struct Baked {
    /// The normal map, if asked for.
    pub normals: Option<NormalMap>,
    /// B_u and B_v, if asked for.
    pub derivatives: Option<Derivatives>,
    /// Stage times.
    pub stats: BakeStats,
}

/// Owns one Vulkan device and bakes height fields on it, one after another.
///
/// ```no_run
/// use bumpbake::{Baker, BakerOptions, BakeSettings, HeightField, Outputs, SampleDepth};
///
/// let mut baker = Baker::new(&BakerOptions::default())?;
/// // A ramp rising to the right: every normal leans left (-X).
/// let field = HeightField::from_fn(16, 16, SampleDepth::F32, |c, _| c as f32 / 16.0);
/// let baked = baker.bake(&field, &BakeSettings::default(), Outputs::NORMALS)?;
/// let n = baked.normals.expect("asked for")
///     .texels[5 * 16 + 8];
/// assert!(n[0] < 0.0 && n[2] > 0.9);
/// # Ok::<(), bumpbake::Error>(())
/// ```
pub struct Baker {
    // Dropped in this order; each object also holds the device alive by itself.
    pub(super) pipelines: BakePipelines,
    pub(super) passes: PassPipelines,
    pub(super) submitter: Submitter,
    pub(super) ctx: Context,
    tile: Option<u32>,
    pub(super) limits: crate::vk::DeviceLimits,
    /// How the shader reads heights.
    pub(super) shape: Shape,
}

impl Baker {
    /// Opens the device and prepares to bake.
    pub fn new(options: &BakerOptions) -> Result<Self> {
        let ctx = Context::new(options.validation, options.device)?;
        let submitter = Submitter::new(&ctx)?;
        let mut limits = ctx.info().limits;
        if let Some(cap) = options.max_device_memory {
            limits.memory_budget = limits.memory_budget.min(cap);
        }
        let texels = match options.texels_per_invocation {
            Some(n @ (1 | 2 | 4 | 8)) => n,
            Some(n) => return Err(Error::Usage(format!("{n} texels per invocation: use 1, 2, 4 or 8"))),
            None if ctx.info().device_type == crate::vk::DeviceType::Cpu => 4,
            None => 1,
        };
        let cpu = ctx.info().device_type == crate::vk::DeviceType::Cpu;
        let rows = match options.texel_rows {
            Some(n @ (1 | 2)) => n,
            Some(n) => return Err(Error::Usage(format!("{n} texel rows per invocation: use 1 or 2"))),
            // On lavapipe 4×2 texels from one block measured fastest (bench's roofline).
            None if cpu && options.texels_per_invocation.is_none() => 2,
            None => 1,
        };
        let shape = match (options.shared_memory, rows) {
            (Some(true), _) => Shape::Shared,
            (_, 1) => Shape::Texels(texels),
            (_, r) => Shape::Block(texels, r),
        };
        Ok(Self {
            pipelines: BakePipelines::default(),
            passes: PassPipelines::default(),
            submitter,
            ctx,
            tile: options.tile,
            limits,
            shape,
        })
    }

    /// The device the baker runs on.
    pub fn device(&self) -> &DeviceInfo {
        self.ctx.info()
    }

    /// Every validation message so far (empty when validation is off).
    pub fn validation_messages(&self) -> Vec<String> {
        self.ctx.validation_messages()
    }

    /// Texels each invocation of the bake shader computes.
    pub fn texels_per_invocation(&self) -> u32 {
        match self.shape {
            Shape::Texels(n) | Shape::Block(n, _) => n,
            Shape::Shared => 1,
        }
    }

    /// How the bake shader reads its heights.
    pub fn shape(&self) -> Shape {
        self.shape
    }

    /// Whether a pipeline cache file valid for this device was loaded when the baker opened.
    pub fn pipeline_cache_loaded(&self) -> bool {
        self.ctx.pipeline_cache_loaded()
    }

    /// Whether the validation layer is on.
    pub fn validation_enabled(&self) -> bool {
        self.ctx.validation_enabled()
    }

    /// Allocates `specs` as one group, refusing first (naming the buffer) what exceeds one
    /// storage buffer's range or the bake's device memory; `what` says what the group is for.
    pub(super) fn checked_group<const N: usize>(&self, specs: &[crate::vk::BufferSpec; N], what: &str) -> Result<[crate::vk::Buffer; N]> {
        let range = self.device().limits.max_storage_buffer_range;
        if let Some(s) = specs.iter().find(|s| s.size > range) {
            let reason = format!("one storage buffer holds at most {range} bytes on this device (maxStorageBufferRange); {what}");
            return Err(Error::DeviceMemory { what: s.name, bytes: s.size, reason });
        }
        let total: u64 = specs.iter().map(|s| s.size).sum();
        if total > self.limits.memory_budget {
            let reason = format!("the bake may use {} bytes of device memory; {what}", self.limits.memory_budget);
            return Err(Error::DeviceMemory { what: "the buffers together", bytes: total, reason });
        }
        let group = crate::vk::Buffer::group(&self.ctx, specs, self.min_block())?;
        group.try_into().map_err(|_| Error::Internal(format!("a group of {N} buffers came back with another count")))
    }

    /// The smallest memory block to allocate: a megabyte, or the memory cap if smaller.
    pub(super) fn min_block(&self) -> u64 {
        super::plan::MIN_BLOCK_BYTES.min(self.limits.memory_budget)
    }

    /// Plans a bake of a `width` × `height` map on this baker's device, creating nothing; its
    /// normals buffer holds `packing`.
    pub fn plan(&self, width: u32, height: u32, settings: &BakeSettings, outputs: Outputs, packing: Packing) -> Result<BakePlan> {
        BakePlan::new(width, height, settings, outputs, packing, &self.limits, self.tile)
    }

    /// Plans and runs a bake of `field`.
    pub fn bake(&mut self, field: &HeightField, settings: &BakeSettings, outputs: Outputs) -> Result<Baked> {
        let plan = self.plan(field.width(), field.height(), settings, outputs, Packing::F32)?;
        self.run(field, &plan)
    }

    /// Runs a plan made for `field` by [`Baker::plan`], keeping the whole result in memory
    /// (the streamed bake of [`Baker::stream`] with sinks that collect the bands).
    pub fn run(&mut self, field: &HeightField, plan: &BakePlan) -> Result<Baked> {
        if field.width() as u64 * field.height() as u64 > MAX_TEXELS {
            return Err(Error::TooLarge {
                width: field.width() as u64,
                height: field.height() as u64,
                limit: format!("bumpbake's limit of {MAX_TEXELS} texels (16384x16384) held in memory"),
            });
        }
        let texels = plan.width as usize * plan.height as usize;
        // Collected straight into texels: the whole map exists once, not as floats and again.
        let mut normals: Option<Vec<[f32; 3]>> = plan.variant.normals().then(|| Vec::with_capacity(texels));
        let mut derivatives: Option<Vec<[f32; 2]>> = plan.variant.derivatives().then(|| Vec::with_capacity(texels));
        let mut sinks: Vec<BandSink<'_>> = Vec::new();
        if let Some(out) = normals.as_mut() {
            sinks.push(Box::new(move |bands: &mut dyn Iterator<Item = Arc<Band>>| {
                bands.for_each(|b| out.extend(BandNormals(b).as_ref().chunks_exact(3).map(|c| [c[0], c[1], c[2]])));
                Ok(())
            }));
        }
        if let Some(out) = derivatives.as_mut() {
            sinks.push(Box::new(move |bands: &mut dyn Iterator<Item = Arc<Band>>| {
                bands.for_each(|b| out.extend(BandDerivatives(b).as_ref().chunks_exact(2).map(|c| [c[0], c[1]])));
                Ok(())
            }));
        }
        let stats = self.stream(&mut FieldRows::new(Cow::Borrowed(field)), plan, sinks)?;
        let (width, height) = (plan.width, plan.height);
        Ok(Baked {
            normals: normals.map(|texels| NormalMap { width, height, texels }),
            derivatives: derivatives.map(|texels| Derivatives { width, height, texels }),
            stats,
        })
    }
}

impl Drop for Baker {
    fn drop(&mut self) {
        // Persist what this baker compiled, for the next process (best effort).
        if !self.pipelines.is_empty() || !self.passes.is_empty() {
            self.ctx.save_pipeline_cache();
        }
    }
}
