//! Lit previews on the GPU (`glsl/preview.comp`), the baker's second kind of work.

use super::gpu::Gpu;
use super::passes::{Shader, LIGHT_WORDS};
use super::plan::WORKGROUP;
use crate::error::{Error, Result};
use crate::math::shading::{PreviewSettings, Space, View};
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

/// The light block of `glsl/shading.glsl` for a light direction `l` and half vector `half` in
/// the pass's coordinates.
pub(super) fn light_words(s: &PreviewSettings, l: glam::DVec3, half: glam::DVec3) -> [u32; LIGHT_WORDS as usize] {
    let [lc, al] = [s.light_colour, s.albedo];
    let floats = [l.x, l.y, l.z, half.x, half.y, half.z, lc[0], lc[1], lc[2], al[0], al[1], al[2], s.ambient, s.specular, s.shininess];
    floats.map(|v| (v as f32).to_bits())
}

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
        let spec = [(0, (s.view == View::Sphere) as u32), (1, (s.space == Space::Object) as u32)];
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
        let mut words = vec![ow, oh, w, h, (s.yaw_deg.to_radians() as f32).to_bits()];
        words.extend(light_words(s, l, half));
        debug_assert_eq!(words.len() as u32, Shader::Preview.push_words());
        let groups = [ow.div_ceil(WORKGROUP[0]), oh.div_ceil(WORKGROUP[1]), 1];
        self.gpu.submitter.submit(|rec| rec.dispatch(pipeline, &words, groups))?;
        let pixels = output.read_u32()?.into_iter().take(ow as usize * oh as usize).map(u32::to_le_bytes).collect();
        Ok(Preview { width: ow, height: oh, pixels })
    }
}
