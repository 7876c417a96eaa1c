//! The baker: one Vulkan context, the pipelines its bakes have needed so far, and the loop that
//! runs a plan tile by tile.

use super::plan::{BakePlan, BufferRole, Tile, Variant, WORKGROUP};
use crate::error::{Error, Result};
use crate::field::{Derivatives, HeightField, NormalMap};
use crate::math::Kernel;
use crate::settings::{BakeSettings, Green, Outputs};
use crate::vk::pipeline::ComputePipeline;
use crate::vk::{Buffer, Context, DeviceInfo, MemoryUse, Submitter};
use std::collections::HashMap;
use std::time::{Duration, Instant};

/// How to open the baker's device.
#[derive(Debug, Clone, Default)]
pub struct BakerOptions {
    /// Turn on the Khronos validation layer and record its messages.
    pub validation: bool,
    /// A device index from `bumpbake devices`; `None` picks the best device.
    pub device: Option<usize>,
    /// Force square tiles of this side (tests and debugging); `None` sizes tiles by the limits.
    pub tile: Option<u32>,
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
struct PipelineKey {
    variant: Variant,
    kernel: Kernel,
    green: Green,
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
    pipelines: HashMap<PipelineKey, ComputePipeline>,
    submitter: Submitter,
    ctx: Context,
    tile: Option<u32>,
}

impl Baker {
    /// Opens the device and prepares to bake.
    pub fn new(options: &BakerOptions) -> Result<Self> {
        let ctx = Context::new(options.validation, options.device)?;
        let submitter = Submitter::new(&ctx)?;
        Ok(Self { pipelines: HashMap::new(), submitter, ctx, tile: options.tile })
    }

    /// The device the baker runs on.
    pub fn device(&self) -> &DeviceInfo {
        self.ctx.info()
    }

    /// Every validation message so far (empty when validation is off).
    pub fn validation_messages(&self) -> Vec<String> {
        self.ctx.validation_messages()
    }

    /// Whether the validation layer is on.
    pub fn validation_enabled(&self) -> bool {
        self.ctx.validation_enabled()
    }

    /// Plans a bake of a `width` × `height` map on this baker's device, creating nothing.
    pub fn plan(&self, width: u32, height: u32, settings: &BakeSettings, outputs: Outputs) -> Result<BakePlan> {
        BakePlan::new(width, height, settings, outputs, &self.ctx.info().limits, self.tile)
    }

    /// Plans and runs a bake of `field`.
    pub fn bake(&mut self, field: &HeightField, settings: &BakeSettings, outputs: Outputs) -> Result<Baked> {
        let plan = self.plan(field.width(), field.height(), settings, outputs)?;
        self.run(field, &plan)
    }

    /// Runs a plan made for `field` by [`Baker::plan`].
    pub fn run(&mut self, field: &HeightField, plan: &BakePlan) -> Result<Baked> {
        if (field.width(), field.height()) != (plan.width, plan.height) {
            return Err(Error::Usage(format!(
                "the plan is for {}x{} but the field is {}x{}",
                plan.width,
                plan.height,
                field.width(),
                field.height()
            )));
        }
        let mut stats = BakeStats { tiles: plan.tiles.len(), ..BakeStats::default() };
        let setup = Instant::now();
        let s = &plan.settings;
        let key = PipelineKey { variant: plan.variant, kernel: s.kernel, green: s.green };
        if !self.pipelines.contains_key(&key) {
            let pipeline = create_pipeline(&self.ctx, key)?;
            self.pipelines.insert(key, pipeline);
        }
        let pipeline = &self.pipelines[&key];

        // Exactly the buffers the plan names, bound in its order (the variant's bindings).
        let mut buffers = Vec::with_capacity(plan.buffers.len());
        for b in &plan.buffers {
            let usage = if b.role == BufferRole::Heights { MemoryUse::Upload } else { MemoryUse::Readback };
            buffers.push((b.role, Buffer::new(&self.ctx, b.bytes, usage, b.role.name())?));
        }
        pipeline.bind(&buffers.iter().map(|(_, b)| b).collect::<Vec<_>>());
        stats.setup = setup.elapsed();

        let texels = plan.width as usize * plan.height as usize;
        let mut normals = plan.variant.normals().then(|| vec![[0f32; 3]; texels]);
        let mut derivatives = plan.variant.derivatives().then(|| vec![[0f32; 2]; texels]);
        let mut gpu = Some(Duration::ZERO);

        // The plan lists the heights first, then the results.
        let Some(((BufferRole::Heights, heights), results)) = buffers.split_first_mut() else {
            unreachable!("every plan starts with its heights buffer");
        };
        for tile in &plan.tiles {
            let t0 = Instant::now();
            gather(field, s, tile, heights.as_f32_mut());
            heights.flush()?;
            let t1 = Instant::now();
            stats.upload += t1 - t0;

            let push = Push {
                width: tile.width,
                height: tile.height,
                in_stride: tile.input_width(),
                scale_x: s.scale.x as f32,
                scale_y: s.scale.y as f32,
            };
            let groups = [tile.width.div_ceil(WORKGROUP[0]), tile.height.div_ceil(WORKGROUP[1]), 1];
            let took = self.submitter.submit(|rec| rec.dispatch(pipeline, &push.bytes(), groups))?;
            gpu = gpu.zip(took).map(|(a, b)| a + b);
            let t2 = Instant::now();
            stats.dispatch_wall += t2 - t1;

            for (role, buf) in results.iter_mut() {
                match (role, normals.as_mut(), derivatives.as_mut()) {
                    (BufferRole::Normals, Some(out), _) => scatter(plan.width, tile, buf.read_f32()?, out),
                    (BufferRole::Derivatives, _, Some(out)) => scatter(plan.width, tile, buf.read_f32()?, out),
                    _ => {}
                }
            }
            stats.readback += t2.elapsed();
        }
        stats.dispatch_gpu = gpu;
        Ok(Baked {
            normals: normals.map(|texels| NormalMap { width: plan.width, height: plan.height, texels }),
            derivatives: derivatives.map(|texels| Derivatives { width: plan.width, height: plan.height, texels }),
            stats,
        })
    }
}

/// The shader's push constants (`Push` in glsl/bake.glsl).
struct Push {
    width: u32,
    height: u32,
    in_stride: u32,
    scale_x: f32,
    scale_y: f32,
}

impl Push {
    const BYTES: u32 = 20;

    fn bytes(&self) -> [u8; Self::BYTES as usize] {
        let mut b = [0u8; Self::BYTES as usize];
        b[0..4].copy_from_slice(&self.width.to_ne_bytes());
        b[4..8].copy_from_slice(&self.height.to_ne_bytes());
        b[8..12].copy_from_slice(&self.in_stride.to_ne_bytes());
        b[12..16].copy_from_slice(&self.scale_x.to_ne_bytes());
        b[16..20].copy_from_slice(&self.scale_y.to_ne_bytes());
        b
    }
}

fn create_pipeline(ctx: &Context, key: PipelineKey) -> Result<ComputePipeline> {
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
    ];
    let name = format!("{} {} green-{:?}", key.variant.shader_name(), key.kernel, key.green);
    ComputePipeline::new(ctx, &name, spirv, bindings, &spec, Push::BYTES)
}

/// Copies the tile's rectangle plus halo into `dst` (row stride `tile.input_width()`), resolving
/// texels outside the image by the edge rules. Inside the image the halo is the real neighbours,
/// so tiles stitch seamlessly.
fn gather(field: &HeightField, s: &BakeSettings, tile: &Tile, dst: &mut [f32]) {
    let (w, h) = (field.width() as usize, field.height() as usize);
    let halo = tile.halo as i64;
    let cols: Vec<usize> = (0..tile.input_width() as i64)
        .map(|i| s.wrap_u.resolve(tile.x as i64 - halo + i, w))
        .collect();
    let src = field.texels();
    for (iy, row) in dst.chunks_exact_mut(cols.len()).take(tile.input_height() as usize).enumerate() {
        let r = s.wrap_v.resolve(tile.y as i64 - halo + iy as i64, h);
        let src_row = &src[r * w..(r + 1) * w];
        for (d, &c) in row.iter_mut().zip(&cols) {
            *d = src_row[c];
        }
    }
}

/// Copies a tile's packed results (N floats a texel) into their place in the whole map.
fn scatter<const N: usize>(map_width: u32, tile: &Tile, src: &[f32], out: &mut [[f32; N]]) {
    let (tw, mw) = (tile.width as usize, map_width as usize);
    for row in 0..tile.height as usize {
        let src_row = &src[row * tw * N..(row + 1) * tw * N];
        let start = (tile.y as usize + row) * mw + tile.x as usize;
        for (o, s) in out[start..start + tw].iter_mut().zip(src_row.chunks_exact(N)) {
            o.copy_from_slice(s);
        }
    }
}
