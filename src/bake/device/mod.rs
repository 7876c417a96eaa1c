//! What every pass of a bake borrows: the device, its queue, the pipelines made so far, and the
//! limits and shader shape bakes are planned with. [`crate::bake::Baker`] owns one; each pass (the
//! band loop, the mesh passes, the previews, the probe) is a type borrowing it.

internal! {
    mod passes;
    #[cfg(feature = "bench")]
    mod probe;
}

use crate::bake::options::BakerOptions;
use crate::bake::device::passes::PassPipelines;
use crate::bake::shader::pipelines::{BakePipelines, PipelineKey, Shape};
use crate::bake::plan::BakePlan;
use crate::error::{Error, Result};
use crate::vk::{Buffer, BufferSpec, Context, DeviceInfo, DeviceLimits, DeviceType, MemoryPath, Submitter};
use crate::vocab::BakeSettings;

/// Maps up to this many texels (1024²) may bake in [`Gpu::shape_for`]'s small-map shape.
const SMALL_MAP_TEXELS: u64 = 1 << 20;

/// One Vulkan device and what bakes on it keep.
pub(in crate::bake) struct Gpu {
    // Dropped in this order; each object also holds the device alive by itself.
    pub(in crate::bake) pipelines: BakePipelines,
    pub(in crate::bake) passes: PassPipelines,
    pub(in crate::bake) submitter: Submitter,
    pub(in crate::bake) ctx: Context,
    /// Forced tile side (tests and debugging).
    pub(in crate::bake) tile: Option<u32>,
    /// The device's limits, the memory cap applied.
    pub(in crate::bake) limits: DeviceLimits,
    /// How the bake shader reads heights.
    pub(in crate::bake) shape: Shape,
    /// The shape for maps of at most [`SMALL_MAP_TEXELS`], where the device's default is
    /// not forced: one texel an invocation on CPU devices.
    small_shape: Option<Shape>,
    /// How the band loop's heights and results move (`vk::MemoryPath`).
    pub(in crate::bake) memory: MemoryPath,
    /// The caller's progress hook, where it gave one.
    pub(in crate::bake) progress: Option<crate::bake::progress::Progress>,
}

impl Gpu {
    /// Opens the device and chooses the shader shape.
    pub(in crate::bake) fn open(options: &BakerOptions) -> Result<Self> {
        let ctx = Context::new(options.validation, options.device)?;
        let memory = options.memory.unwrap_or(ctx.info().memory_path);
        let submitter = Submitter::new(&ctx, memory == MemoryPath::Staging)?;
        let mut limits = ctx.info().limits;
        if let Some(cap) = options.max_device_memory {
            limits.memory_budget = limits.memory_budget.min(cap);
        }
        if let Some(cap) = options.max_storage_buffer {
            limits.max_storage_buffer_range = limits.max_storage_buffer_range.min(cap.max(1 << 10));
        }
        let cpu = ctx.info().device_type == DeviceType::Cpu;
        let texels = match options.texels_per_invocation {
            Some(n @ (1 | 2 | 4 | 8)) => n,
            Some(n) => return Err(Error::Usage(format!("{n} texels per invocation: use 1, 2, 4 or 8"))),
            None if cpu => 4,
            None => 1,
        };
        let rows = match options.texel_rows {
            Some(n @ (1 | 2)) => n,
            Some(n) => return Err(Error::Usage(format!("{n} texel rows per invocation: use 1 or 2"))),
            // On lavapipe 4×2 texels from one block measured fastest (bench's roofline).
            None if cpu && options.texels_per_invocation.is_none() => 2,
            None => 1,
        };
        let forced = options.texels_per_invocation.is_some() || options.texel_rows.is_some() || options.shared_memory.is_some();
        let small_shape = (cpu && !forced).then_some(Shape::Texels(1));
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
            small_shape,
            memory,
            progress: None,
        })
    }

    /// The shader shape `plan` bakes with: the device's, or for a small map on a CPU device
    /// one texel an invocation, whose pipeline lavapipe creates in 3–4 ms instead of 8–13 (the
    /// 4×2 block's unrolled code), which more than pays for its slower dispatch up to 1024²
    /// (measured: a 1024² bake 150 ms against 168, a 256² bake 5 ms less). The results are
    /// identical (every shape is tested bit-identical).
    pub(in crate::bake) fn shape_for(&self, plan: &BakePlan) -> Shape {
        self.shape_for_texels(plan.width as u64 * plan.height as u64)
    }

    /// [`Gpu::shape_for`] for a map of `texels`.
    pub(in crate::bake) fn shape_for_texels(&self, texels: u64) -> Shape {
        match self.small_shape {
            Some(small) if texels <= SMALL_MAP_TEXELS => small,
            _ => self.shape,
        }
    }

    /// The device.
    pub(in crate::bake) fn info(&self) -> &DeviceInfo {
        self.ctx.info()
    }

    /// Names a core bake's pipelines in the shader shape this device bakes a map of its size
    /// with (its tiles and layers are planned already, within the device's limits).
    pub(in crate::bake) fn key_pipelines(&self, mut plan: BakePlan, settings: &BakeSettings) -> BakePlan {
        plan.pipelines = PipelineKey::of_passes(plan.variant, settings, plan.packing, !plan.layers.is_empty(), self.shape_for(&plan));
        plan
    }

    /// Texels each invocation of the bake shader computes.
    pub(in crate::bake) fn texels_per_invocation(&self) -> u32 {
        match self.shape {
            Shape::Texels(n) | Shape::Block(n, _) => n,
            Shape::Shared => 1,
        }
    }

    /// Allocates `specs` as one group, refusing first (naming the buffer) what exceeds one
    /// storage buffer's range or the bake's device memory; `what` says what the group is for.
    pub(in crate::bake) fn checked_group<const N: usize>(&self, specs: &[BufferSpec; N], what: &str) -> Result<[Buffer; N]> {
        let range = self.info().limits.max_storage_buffer_range;
        if let Some(s) = specs.iter().find(|s| s.size > range) {
            let reason = format!("one storage buffer holds at most {range} bytes on this device (maxStorageBufferRange); {what}");
            return Err(Error::DeviceMemory { what: s.name, bytes: s.size, reason });
        }
        let total: u64 = specs.iter().map(|s| s.size).sum();
        if total > self.limits.memory_budget {
            let reason = format!("the bake may use {} bytes of device memory; {what}", self.limits.memory_budget);
            return Err(Error::DeviceMemory { what: "the buffers together", bytes: total, reason });
        }
        let group = Buffer::group(&self.ctx, specs, self.min_block())?;
        group.try_into().map_err(|_| Error::Internal(format!("a group of {N} buffers came back with another count")))
    }

    /// The smallest memory block to allocate: a megabyte, or the memory cap if smaller.
    pub(in crate::bake) fn min_block(&self) -> u64 {
        crate::bake::plan::MIN_BLOCK_BYTES.min(self.limits.memory_budget)
    }
}
