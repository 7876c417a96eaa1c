//! A layered bake's layers on the device (`glsl/layer.comp`): each layer's slopes made whole
//! once (a height map's by the bake shader's derivatives entry point over its own grid, one
//! dispatch; a normal map's uploaded as read), its descriptor sets (its own map and mask, on the
//! one pipeline of its edge rules, mask and blend), its mask copied in per tile, and its pass
//! recorded after the base's bake, one accumulation into the tile's slopes.

use crate::bake::bands::slots::SlotBuffers;
use crate::bake::bands::window::gather_rows;
use crate::bake::device::Gpu;
use crate::bake::layers::pass::{LayerField, LayerInput};
use crate::bake::device::passes::{PassKey, PassPipelines, Shader};
use crate::bake::shader::pipelines::{wrap_id, PipelineKey, Shape};
use crate::bake::plan::{BakePlan, BufferRole, Rect, Tile, Variant, WORKGROUP};
use crate::bake::shader::push::{prescale, FramePush, Push};
use crate::error::{Error, Result};
use crate::math::layers::{layer_map, output_scale};
use crate::shaders::layer;
use crate::vk::commands::Copy as BufferCopy;
use crate::vk::pipeline::DescriptorSets;
use crate::vk::{Buffer, BufferSpec, MemoryPath, MemoryUse, Recording, SLOTS};
use crate::vocab::BakeSettings;
use crate::vocab::HeightField;
use crate::vocab::LayerSettings;
use std::time::Duration;

/// One layer, ready to record.
struct RunLayer {
    key: PassKey,
    /// One descriptor set a submission slot, binding its map and mask.
    sets: DescriptorSets,
    /// Its slopes per layer texel, whole.
    map: Buffer,
    /// Its mask's slot buffer role, if masked.
    mask: Option<BufferRole>,
    /// The push constants but the tile's: the layer's size, A, b and J.
    push: layer::Push,
}

/// The layers of one bake on the device.
pub(in crate::bake) struct LayerRun<'i> {
    layers: Vec<RunLayer>,
    inputs: &'i [LayerInput],
    /// GPU time of the height layers' gradients, where the device has timestamps.
    pub(in crate::bake) gpu: Option<Duration>,
}

impl<'i> LayerRun<'i> {
    /// Makes every layer's slopes (the plan's layers, in order, read as `inputs`) and creates
    /// their pipelines.
    pub(in crate::bake) fn new(gpu: &mut Gpu, plan: &BakePlan, inputs: &'i [LayerInput]) -> Result<Self> {
        if inputs.len() != plan.layers.len() {
            return Err(Error::Internal(format!("{} layer(s) planned, {} read", plan.layers.len(), inputs.len())));
        }
        let mut layers = Vec::new();
        let mut gpu_time = Some(Duration::ZERO);
        for (i, (pass, input)) in plan.layers.iter().zip(inputs).enumerate() {
            if input.size() != (pass.width, pass.height) {
                return Err(Error::Internal(format!("layer {} was planned at {}x{}", i + 1, pass.width, pass.height)));
            }
            let s = &pass.settings;
            let (map, p) = match &input.data {
                LayerField::Slopes { slopes, .. } => (upload_slopes(gpu, slopes, pass.slope_bytes())?, 1.0),
                LayerField::Heights(field) => {
                    let (map, p, t) = gradients(gpu, field, s)?;
                    gpu_time = gpu_time.zip(t).map(|(a, b)| a + b);
                    (map, p)
                }
            };
            let constants = [
                (layer::WORKGROUP_X, WORKGROUP[0]),
                (layer::WORKGROUP_Y, WORKGROUP[1]),
                (layer::WRAP_U, wrap_id(s.wrap_u)),
                (layer::WRAP_V, wrap_id(s.wrap_v)),
                (layer::HAS_MASK, s.masked as u32),
                (layer::BLEND, s.blend.shader_id()),
            ];
            let key = gpu.passes.ensure(&gpu.ctx, Shader::Layer, &constants)?;
            let sets = gpu.passes.get(&key)?.sets(SLOTS, &format!("layer {}", i + 1))?;
            let m = layer_map(&s.uv, (pass.width, pass.height), (plan.width, plan.height));
            let scale = output_scale(s, &plan.settings.surface, (plan.width, plan.height));
            let j = [scale[0] * m.j[0][0] / p, scale[0] * m.j[0][1] / p, scale[1] * m.j[1][0] / p, scale[1] * m.j[1][1] / p];
            let f = |v: f64| v as f32;
            let push = layer::Push {
                layer_w: pass.width,
                layer_h: pass.height,
                a00: f(m.a[0][0]),
                a01: f(m.a[0][1]),
                a10: f(m.a[1][0]),
                a11: f(m.a[1][1]),
                b0: f(m.b[0]),
                b1: f(m.b[1]),
                j00: f(j[0]),
                j01: f(j[1]),
                j10: f(j[2]),
                j11: f(j[3]),
                ..Default::default()
            };
            layers.push(RunLayer { key, sets, map, mask: s.masked.then_some(BufferRole::Mask(i)), push });
        }
        Ok(Self { layers, inputs, gpu: gpu_time })
    }

    /// Binds slot `slot`'s buffers to every layer's set of that slot: the slopes, its map, its
    /// mask (its map again where it has none: the shader never reads it).
    pub(in crate::bake) fn bind(&self, slot: usize, buffers: &SlotBuffers) -> Result<()> {
        let missing = |what: &str| Error::Internal(format!("a layered bake's slot has no {what} buffer"));
        let slopes = buffers.bound_role(BufferRole::Slopes).ok_or_else(|| missing("slopes"))?;
        for l in &self.layers {
            let mask = match l.mask {
                Some(role) => buffers.bound_role(role).ok_or_else(|| missing("mask"))?,
                None => &l.map,
            };
            l.sets.bind(slot, &[slopes, &l.map, mask]);
        }
        Ok(())
    }

    /// Copies the masks' texels of `tile` into the slot's mask buffers.
    pub(in crate::bake) fn upload(&self, buffers: &mut SlotBuffers, tile: &Tile, map_width: u32) -> Result<()> {
        for (l, input) in self.layers.iter().zip(self.inputs) {
            let (Some(role), Some(mask)) = (l.mask, input.mask.as_ref()) else { continue };
            let buffer = buffers.host_role(role).ok_or_else(|| Error::Internal("a mask without its buffer".into()))?;
            let dst = buffer.as_f32_mut();
            for row in 0..tile.height as usize {
                let src = (tile.y as usize + row) * map_width as usize + tile.x as usize;
                let w = tile.width as usize;
                dst[row * w..(row + 1) * w].copy_from_slice(&mask[src..src + w]);
            }
            buffer.flush()?;
        }
        Ok(())
    }

    /// Records every layer's pass over `tile`, each after a barrier (the base's bake, or the
    /// layer before, wrote the slopes it reads).
    pub(in crate::bake) fn record(&self, passes: &PassPipelines, rec: &Recording<'_>, tile: &Tile) -> Result<()> {
        let groups = [tile.width.div_ceil(WORKGROUP[0]), tile.height.div_ceil(WORKGROUP[1]), 1];
        for l in &self.layers {
            let push = layer::Push { width: tile.width, height: tile.height, origin_x: tile.x, origin_y: tile.y, ..l.push };
            rec.barrier();
            rec.dispatch_with(passes.get(&l.key)?, &l.sets, &push.words(), groups);
        }
        Ok(())
    }
}

/// A normal map's slopes on the device, whole: written into mapped memory, and on the staging
/// path copied once into a device-local buffer (a discrete GPU would otherwise read them across
/// the bus for every tile).
fn upload_slopes(gpu: &mut Gpu, slopes: &[[f32; 2]], bytes: u64) -> Result<Buffer> {
    let spec = [BufferSpec { size: bytes, usage: MemoryUse::Upload, name: "layer slopes" }];
    let [mut host] = gpu.checked_group(&spec, "a layer's slopes are held whole")?;
    for (d, v) in host.as_f32_mut().chunks_exact_mut(2).zip(slopes) {
        d.copy_from_slice(v);
    }
    host.flush()?;
    if gpu.memory != MemoryPath::Staging {
        return Ok(host);
    }
    let spec = [BufferSpec { size: bytes, usage: MemoryUse::Device, name: "layer slopes" }];
    let [device] = gpu.checked_group(&spec, "a layer's slopes are held whole")?;
    gpu.submitter.start_staged(0, &[BufferCopy { src: &host, dst: &device }], &[], |_| {})?;
    gpu.submitter.wait(0)?;
    Ok(device)
}

/// A height layer's gradient per texel of its own grid, whole, on the device: its heights with
/// a halo resolved by its edge rules (times a power of two P that keeps them finite) through
/// the bake shader's derivatives entry point at scale 1, one dispatch. Returns the gradient
/// buffer, P and the GPU time.
fn gradients(gpu: &mut Gpu, field: &HeightField, s: &LayerSettings) -> Result<(Buffer, f64, Option<Duration>)> {
    let grid = BakeSettings { kernel: s.kernel, wrap_u: s.wrap_u, wrap_v: s.wrap_v, ..Default::default() };
    let (w, h) = (field.width(), field.height());
    let halo = s.kernel.halo();
    let stride = w + 2 * halo;
    let specs = [
        BufferSpec { size: stride as u64 * (h + 2 * halo) as u64 * 4, usage: MemoryUse::Upload, name: "layer heights" },
        BufferSpec { size: w as u64 * h as u64 * 8, usage: MemoryUse::Device, name: "layer slopes" },
    ];
    let [mut heights, slopes] = gpu.checked_group(&specs, "a layer's heights and slopes are held whole")?;
    let p = prescale(field.max_abs().map_err(Error::NonFinite)?);
    let whole = Rect { x: 0, y: 0, width: w, height: h };
    let tile = Tile { x: 0, y: 0, width: w, height: h, input: whole, halo };
    let texels = field.texels();
    let row = |r: usize| texels.get(r * w as usize..(r + 1) * w as usize);
    gather_rows(row, (w as usize, h as usize), &grid, &tile, p, heights.as_f32_mut())?;
    heights.flush()?;
    let key = PipelineKey::new(Variant::Derivatives, &grid, Shape::Texels(1));
    let Gpu { pipelines, submitter, ctx, .. } = gpu;
    let pipeline = pipelines.get_key(ctx, key)?;
    // Set 0 is free: no band is in flight yet, and the bands bind their own sets after this.
    pipeline.bind_set(0, &[&heights, &slopes]);
    let push = Push {
        width: w,
        height: h,
        in_stride: stride,
        c: [1.0; 2],
        tau: 1.0,
        d: [1.0; 2],
        origin: [0, 0],
        frame: FramePush::new(&grid, w, h),
    };
    let groups = [w.div_ceil(WORKGROUP[0]), h.div_ceil(WORKGROUP[1]), 1];
    let t = submitter.submit(|rec| rec.dispatch(pipeline, &push.words(), groups))?;
    Ok((slopes, p, t))
}
