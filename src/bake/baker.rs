//! The baker: one Vulkan context, the pipelines its bakes have needed so far, and the loop that
//! runs a plan tile by tile.

use super::plan::{BakePlan, Variant, MAX_TEXELS, WORKGROUP};
use super::stream::{Band, BandDerivatives, BandNormals, BandSink};
use crate::error::{Error, Result};
use crate::field::{Derivatives, HeightField, NormalMap};
use crate::io::FieldRows;
use crate::math::shading::{Space, View};
use crate::math::{reference, surface, Kernel};
use crate::settings::{BakeSettings, Green, Outputs, Surface};
use crate::vk::pipeline::ComputePipeline;
use crate::vk::{Context, DeviceInfo, Submitter};
use std::borrow::Cow;
use std::collections::HashMap;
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

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(super) struct PipelineKey {
    variant: Variant,
    kernel: Kernel,
    green: Green,
    /// 0 tangent frame, 1 another flat frame, 2 lat/long sphere (`SURFACE` in the shader).
    surface: u32,
    /// A texture transform resamples the map (`SAMPLED`).
    sampled: bool,
    /// Texels per invocation (`TEXELS`); 1 when sampled.
    pub(super) texels: u32,
    /// What the normals buffer receives (`PACK`).
    pub(super) packing: super::plan::Packing,
    /// Heights through shared memory (`SHARED`); texels is then 1.
    pub(super) shared: bool,
    /// Rows of texels per invocation (`ROWS`).
    pub(super) rows: u32,
}

impl PipelineKey {
    pub(super) fn new(variant: Variant, s: &BakeSettings, shape: Shape) -> Self {
        let sampled = !s.uv.is_identity();
        let (texels, rows, shared) = match shape {
            _ if sampled => (1, 1, false),
            Shape::Shared => (1, 1, true),
            Shape::Texels(n) => (n, 1, false),
            Shape::Block(n, r) => (n, r, false),
        };
        Self { variant, kernel: s.kernel, green: s.green, surface: surface_id(&s.surface), sampled, texels, rows, packing: Default::default(), shared }
    }

    /// The key of `plan`'s pipeline in this shader shape.
    pub(super) fn of_plan(plan: &BakePlan, shape: Shape) -> Self {
        Self { packing: plan.packing, ..Self::new(plan.variant, &plan.settings, shape) }
    }

    /// The pipeline's debug name, also what `batch --dry-run` lists.
    fn label(&self) -> String {
        format!(
            "{} {} green-{:?} surface-{}{}",
            self.variant.shader_name(),
            self.kernel,
            self.green,
            ["tangent", "frame", "sphere"][self.surface as usize],
            if self.sampled { " sampled" } else { "" }
        )
    }
}

/// The name of the pipeline variant a bake with these settings and outputs uses (what its
/// debug label says and what `batch --dry-run` lists); `None` when nothing is asked for.
pub fn pipeline_label(settings: &BakeSettings, outputs: Outputs) -> Option<String> {
    Variant::for_outputs(outputs).map(|v| PipelineKey::new(v, settings, Shape::Texels(1)).label())
}

fn surface_id(s: &Surface) -> u32 {
    match s {
        _ if s.is_tangent() => 0,
        Surface::Flat { .. } => 1,
        Surface::Sphere { .. } => 2,
    }
}

/// How the bake shader reads its heights (a measured choice per device type).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Shape {
    /// Each invocation bakes this many consecutive texels from a block in registers (1: the
    /// plain path).
    Texels(u32),
    /// Each invocation bakes this many columns times this many rows of texels from one block
    /// in registers (the rows share their halo).
    Block(u32, u32),
    /// The workgroup shares a tile of heights in shared memory; one texel an invocation.
    Shared,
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
    pub(super) pipelines: HashMap<PipelineKey, ComputePipeline>,
    pub(super) previews: HashMap<(View, Space), ComputePipeline>,
    pub(super) mesh_pipelines: HashMap<(&'static str, u32), ComputePipeline>,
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
        Ok(Self { pipelines: HashMap::new(), previews: HashMap::new(), mesh_pipelines: HashMap::new(), submitter, ctx, tile: options.tile, limits, shape })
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
    pub(super) fn checked_group(&self, specs: &[crate::vk::BufferSpec], what: &str) -> Result<Vec<crate::vk::Buffer>> {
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
        crate::vk::Buffer::group(&self.ctx, specs, self.min_block())
    }

    /// The smallest memory block to allocate: a megabyte, or the memory cap if smaller.
    pub(super) fn min_block(&self) -> u64 {
        super::plan::MIN_BLOCK_BYTES.min(self.limits.memory_budget)
    }

    /// Plans a bake of a `width` × `height` map on this baker's device, creating nothing.
    pub fn plan(&self, width: u32, height: u32, settings: &BakeSettings, outputs: Outputs) -> Result<BakePlan> {
        BakePlan::new(width, height, settings, outputs, &self.limits, self.tile)
    }

    /// Plans and runs a bake of `field`.
    pub fn bake(&mut self, field: &HeightField, settings: &BakeSettings, outputs: Outputs) -> Result<Baked> {
        let plan = self.plan(field.width(), field.height(), settings, outputs)?;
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

    /// The pipeline `plan` runs, created on first use.
    pub(super) fn pipeline_for(&mut self, plan: &BakePlan) -> Result<&ComputePipeline> {
        let key = PipelineKey::of_plan(plan, self.shape);
        if !self.pipelines.contains_key(&key) {
            let pipeline = create_pipeline(&self.ctx, key)?;
            self.pipelines.insert(key, pipeline);
        }
        Ok(&self.pipelines[&key])
    }
}

impl Drop for Baker {
    fn drop(&mut self) {
        // Persist what this baker compiled, for the next process (best effort).
        if !self.pipelines.is_empty() || !self.previews.is_empty() {
            self.ctx.save_pipeline_cache();
        }
    }
}

/// How the host keeps every strength and height range finite in the shader's f32 arithmetic.
///
/// Heights far from 1 in magnitude (beyond 2^±32, e.g. ±1e30 or subnormals) are multiplied by a
/// power of two P on upload, which is exact, so their gradients neither overflow nor flush to
/// zero. The gradient scale is then σ = S / P, and the normal is the direction of (−σ·g, 1).
/// Dividing that by K = max(|σ_x|, |σ_y|, 1) gives (−c·g, τ) with |c| ≤ 1 and τ = 1/K in (0, 1],
/// so no product can overflow; at the largest strengths τ underflows to 0 and the normal is the
/// horizontal direction of the gradient, as the limit says. The derivatives B = σ·g saturate at
/// ±f32::MAX.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ShaderScales {
    pub(super) prescale: f64,
    pub(super) c: [f32; 2],
    pub(super) tau: f32,
    pub(super) d: [f32; 2],
}

impl ShaderScales {
    pub(super) fn new(settings: &BakeSettings, width: u32, height: u32, max_abs: f32) -> Self {
        let max_abs = max_abs as f64;
        let prescale = if max_abs == 0.0 || (2f64.powi(-32)..=2f64.powi(32)).contains(&max_abs) {
            1.0
        } else {
            // max_abs · P lands in [0.5, 1).
            2f64.powi(-(max_abs.log2().floor() as i32 + 1))
        };
        let (sx, sy) = reference::derivative_scale(settings, width, height);
        let sigma = [sx / prescale, sy / prescale];
        let k = sigma[0].abs().max(sigma[1].abs()).max(1.0);
        let sat = |v: f64| v.clamp(-(f32::MAX as f64), f32::MAX as f64) as f32;
        Self {
            prescale,
            c: [(sigma[0] / k) as f32, (sigma[1] / k) as f32],
            tau: (1.0 / k) as f32,
            d: [sat(sigma[0]), sat(sigma[1])],
        }
    }
}

/// What the shader needs of the surface and texture transform, the same for every tile.
#[derive(Debug, Clone, Copy)]
pub(super) struct FramePush {
    map: [u32; 2],
    /// The chain rule J (row-major).
    j: [f32; 4],
    /// The transform's linear part M (row-major) and offset.
    m: [f32; 4],
    o: [f32; 2],
    p_s: [f32; 3],
    p_t: [f32; 3],
    radius: f32,
}

impl FramePush {
    pub(super) fn new(s: &BakeSettings, width: u32, height: u32) -> Self {
        let (w, h) = (width as f64, height as f64);
        let j = surface::uv_jacobian(&s.uv, w, h);
        let m = s.uv.matrix();
        let (p_s, p_t, radius) = match s.surface {
            Surface::Flat { p_s, p_t } => (p_s, p_t, 1.0),
            Surface::Sphere { radius } => ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], radius),
        };
        let f = |v: [f64; 3]| v.map(|x| x as f32);
        Self {
            map: [width, height],
            j: [j[0][0], j[0][1], j[1][0], j[1][1]].map(|x| x as f32),
            m: [m[0][0], m[0][1], m[1][0], m[1][1]].map(|x| x as f32),
            o: s.uv.offset.map(|x| x as f32),
            p_s: f(p_s),
            p_t: f(p_t),
            radius: radius as f32,
        }
    }
}

/// The shader's push constants (`Push` in glsl/bake.glsl), 29 words.
pub(super) struct Push {
    pub(super) width: u32,
    pub(super) height: u32,
    pub(super) in_stride: u32,
    pub(super) c: [f32; 2],
    pub(super) tau: f32,
    pub(super) d: [f32; 2],
    pub(super) origin: [u32; 2],
    pub(super) frame: FramePush,
}

impl Push {
    const BYTES: u32 = 29 * 4;

    pub(super) fn words(&self) -> Vec<u32> {
        let f = &self.frame;
        let mut words = vec![self.width, self.height, self.in_stride];
        words.extend([self.c[0], self.c[1], self.tau, self.d[0], self.d[1]].map(f32::to_bits));
        words.extend([self.origin[0], self.origin[1], f.map[0], f.map[1]]);
        words.extend(f.j.iter().chain(&f.m).chain(&f.o).chain(&f.p_s).chain(&f.p_t).map(|v| v.to_bits()));
        words.push(f.radius.to_bits());
        debug_assert_eq!(words.len() * 4, Self::BYTES as usize);
        words
    }
}

pub(super) fn create_pipeline(ctx: &Context, key: PipelineKey) -> Result<ComputePipeline> {
    let spirv = match key.variant {
        Variant::Normals => crate::shaders::BAKE_NORMALS,
        Variant::Derivatives => crate::shaders::BAKE_DERIVATIVES,
        Variant::NormalsDerivatives => crate::shaders::BAKE_NORMALS_DERIVATIVES,
    };
    let bindings: &[u32] = match key.variant {
        Variant::Normals => &[0, 1],
        Variant::Derivatives => &[0, 2],
        Variant::NormalsDerivatives => &[0, 1, 2],
    };
    let spec = [
        (0, WORKGROUP[0]),
        (1, WORKGROUP[1]),
        (2, key.kernel as u32),
        (3, (key.green == Green::Down) as u32),
        (4, key.kernel.halo()),
        (5, key.surface),
        (6, key.sampled as u32),
        (7, key.texels),
        (8, key.packing.shader_id()),
        (9, key.shared as u32),
        (10, key.rows),
    ];
    ComputePipeline::new(ctx, &key.label(), spirv, bindings, &spec, Push::BYTES)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::settings::Scale;

    fn scales(strength: f64, max_abs: f32) -> ShaderScales {
        ShaderScales::new(&BakeSettings { scale: Scale::strength(strength), ..Default::default() }, 8, 8, max_abs)
    }

    #[test]
    fn ordinary_maps_are_not_prescaled_and_keep_their_strength() {
        let s = scales(3.0, 1.0);
        assert_eq!(s.prescale, 1.0);
        assert_eq!(s.c, [1.0, 1.0]);
        assert_eq!(s.tau, 1.0 / 3.0);
        assert_eq!(s.d, [3.0, 3.0]);
        let weak = scales(0.25, 1.0);
        assert_eq!((weak.c, weak.tau), ([0.25, 0.25], 1.0));
    }

    #[test]
    fn extreme_heights_and_strengths_stay_finite() {
        let huge = scales(1.0, 1e30);
        assert!(huge.prescale < 1.0 && (1e30 * huge.prescale) < 1.0 && (1e30 * huge.prescale) >= 0.5);
        let tiny = scales(1.0, 1e-40);
        assert!((1e-40 * tiny.prescale) >= 0.5 && (1e-40 * tiny.prescale) < 1.0);
        let max = scales(f32::MAX as f64, 1.0);
        assert_eq!(max.c, [1.0, 1.0]);
        assert!(max.tau > 0.0 && max.tau < 1e-38, "1/K is subnormal: all but horizontal");
        assert_eq!(max.d, [f32::MAX, f32::MAX]);
        let beyond = scales(f32::MAX as f64, 1e30);
        assert_eq!(beyond.tau, 0.0, "1/K underflows: the normal is horizontal");
        assert_eq!(beyond.d, [f32::MAX, f32::MAX]);
        let zero = scales(0.0, 1.0);
        assert_eq!((zero.c, zero.tau, zero.d), ([0.0, 0.0], 1.0, [0.0, 0.0]));
    }
}
