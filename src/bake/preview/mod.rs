//! Lit previews on the GPU (`glsl/preview.comp`), the baker's second kind of work.

internal! {
    mod mesh;
}

use crate::bake::device::Gpu;
use crate::bake::device::passes::Shader;
use crate::bake::plan::WORKGROUP;
use crate::error::{Error, Result};
use crate::math::shading::{PreviewSettings, Space, View};
use crate::shaders::preview;
use crate::vk::{BufferSpec, MemoryUse};
use crate::vocab::NormalMap;

/// A rendered preview: RGBA8, sRGB-encoded, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Preview {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Pixels.
    pub pixels: Vec<[u8; 4]>,
}

/// The light block of `glsl/shading.glsl`, which the preview shaders' push constants end with.
pub(super) struct Light {
    pub(super) l: [f32; 3],
    pub(super) half: [f32; 3],
    pub(super) colour: [f32; 3],
    pub(super) albedo: [f32; 3],
    pub(super) ambient: f32,
    pub(super) specular: f32,
    pub(super) shininess: f32,
}

impl Light {
    /// The light of `s` for a light direction `l` and half vector `half` in the pass's
    /// coordinates.
    pub(super) fn new(s: &PreviewSettings, l: glam::DVec3, half: glam::DVec3) -> Self {
        let f = |v: [f64; 3]| v.map(|x| x as f32);
        Self {
            l: f(l.to_array()),
            half: f(half.to_array()),
            colour: f(s.light_colour),
            albedo: f(s.albedo),
            ambient: s.ambient as f32,
            specular: s.specular as f32,
            shininess: s.shininess as f32,
        }
    }
}

/// A preview shader's push struct from its own fields and a [`Light`]: the light block's fields
/// are named alike in each shader's struct.
macro_rules! lit {
    ($push:path { $($field:ident: $value:expr),* $(,)? }, $light:expr) => {{
        let light: &$crate::bake::preview::Light = &$light;
        $push {
            $($field: $value,)*
            l_x: light.l[0], l_y: light.l[1], l_z: light.l[2],
            h_x: light.half[0], h_y: light.half[1], h_z: light.half[2],
            lc_r: light.colour[0], lc_g: light.colour[1], lc_b: light.colour[2],
            al_r: light.albedo[0], al_g: light.albedo[1], al_b: light.albedo[2],
            ambient: light.ambient, specular: light.specular, shininess: light.shininess,
        }
    }};
}
pub(super) use lit;

/// The lit previews of a plane or sphere.
pub(super) struct Previews<'a> {
    /// The device and what it keeps.
    pub(super) gpu: &'a mut Gpu,
}

impl Previews<'_> {
    /// Renders a lit preview of `normals` (see `math::shading` for the model).
    pub(super) fn render(&mut self, normals: &NormalMap, s: &PreviewSettings) -> Result<Preview> {
        let (w, h) = (normals.width, normals.height);
        let (ow, oh) = s.output_size(w, h);
        if ow == 0 || oh == 0 {
            return Err(Error::Usage("a preview needs at least one pixel".into()));
        }
        let budget = self.gpu.info().limits.max_storage_buffer_range;
        let in_bytes = w as u64 * h as u64 * 12;
        let out_bytes = ow as u64 * oh as u64 * 4;
        if in_bytes > budget || out_bytes > budget || in_bytes + out_bytes > self.gpu.limits.memory_budget {
            return Err(Error::TooLarge {
                width: w.max(ow) as u64,
                height: h.max(oh) as u64,
                limit: format!(
                    "what a preview holds in one {budget}-byte storage buffer within {} bytes of device memory",
                    self.gpu.limits.memory_budget
                ),
            });
        }
        let spec = [(preview::VIEW, (s.view == View::Sphere) as u32), (preview::SPACE, (s.space == Space::Object) as u32)];
        let key = self.gpu.passes.ensure(&self.gpu.ctx, Shader::Preview, &spec)?;
        let specs = [
            BufferSpec { size: in_bytes, usage: MemoryUse::Upload, name: "preview normals" },
            BufferSpec { size: out_bytes, usage: MemoryUse::Readback, name: "preview pixels" },
        ];
        let [mut input, mut output] = self.gpu.checked_group(&specs, &format!("a preview of a {w}x{h} map"))?;
        for (dst, n) in input.as_f32_mut().chunks_exact_mut(3).zip(&normals.texels) {
            dst.copy_from_slice(n);
        }
        input.flush()?;
        let pipeline = self.gpu.passes.get(&key)?;
        pipeline.bind(&[&input, &output]);

        let (l, half) = s.light_and_half();
        let push =
            lit!(preview::Push { out_w: ow, out_h: oh, map_w: w, map_h: h, yaw: s.yaw_deg.to_radians() as f32 }, Light::new(s, l, half));
        let words = push.words();
        let groups = [ow.div_ceil(WORKGROUP[0]), oh.div_ceil(WORKGROUP[1]), 1];
        self.gpu.submitter.submit(|rec| rec.dispatch(pipeline, &words, groups))?;
        let pixels = output.read_u32()?.into_iter().take(ow as usize * oh as usize).map(u32::to_le_bytes).collect();
        Ok(Preview { width: ow, height: oh, pixels })
    }
}
