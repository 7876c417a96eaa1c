//! The bake plan: computed before any GPU object exists, from the job and the device limits.
//!
//! A dispatch always covers a [`Tile`]: a rectangle of the height field plus the halo its kernel
//! reads. A map that fits the device's buffers is one tile; a larger one is a grid of tiles whose
//! halos overlap their neighbours, and the result is the same texel for texel (edge rules apply
//! at the true image edges only, when the halo is gathered).

use crate::error::{Error, Result};
use crate::vk::DeviceLimits;
use crate::vocab::Wrap;
use crate::vocab::{BakeSettings, Green, Outputs, Surface};
use std::fmt;

use crate::bake::layers::pass::LayerPass;
pub use crate::bake::shader::packing::Packing;
use crate::bake::shader::pipelines::{PipelineKey, Shape};
pub use crate::bake::shader::pipelines::{Variant, WORKGROUP};

pub(crate) use crate::vocab::MAX_STREAMED_TEXELS;

/// The largest single buffer a plan asks for; the device's own limits (storage-buffer range,
/// memory heap, workgroup counts) may make it smaller. A band is never larger, which bounds what
/// a streamed bake holds at once: `SLOTS` bands on the device (host memory on a CPU device)
/// and a few more queued for the encoders. 8 MiB was measured (4096², lavapipe, two cores):
/// 4–8 MiB bands bake in 0.67–0.73 s, 16 MiB in 0.72–0.77 s, 32 MiB in 0.95 s, because short
/// bands fill and drain the decode → GPU → encode pipeline sooner.
pub const MAX_BUFFER_BYTES: u64 = 8 << 20;

/// Submissions in flight at once, each with its own buffers.
const SLOTS: u64 = crate::vk::SLOTS as u64;

/// The smallest device-memory block a bake allocates (less only under a smaller memory cap).
pub const MIN_BLOCK_BYTES: u64 = 1 << 20;

/// Bytes per texel of each buffer.
const HEIGHT_BYTES: u64 = 4;
const NORMAL_BYTES: u64 = 12;
const DERIVATIVE_BYTES: u64 = 8;

/// A rectangle of texels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    /// Left column.
    pub x: u32,
    /// Top row.
    pub y: u32,
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
}

/// A rectangle of the output plus the rectangle of input, with its halo, that it reads. The input
/// is the output rectangle itself, except under a texture transform, which samples anywhere in
/// the bump map and so reads the whole map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tile {
    /// Left column of the output rectangle.
    pub x: u32,
    /// Top row of the output rectangle.
    pub y: u32,
    /// Width of the output rectangle.
    pub width: u32,
    /// Height of the output rectangle.
    pub height: u32,
    /// The input rectangle, halo excluded.
    pub input: Rect,
    /// Texels of input beyond the input rectangle on each side.
    pub halo: u32,
}

impl Tile {
    /// Width of the input, halo included: the input's row stride.
    pub fn input_width(&self) -> u32 {
        self.input.width + 2 * self.halo
    }

    /// Height of the input, halo included.
    pub fn input_height(&self) -> u32 {
        self.input.height + 2 * self.halo
    }
}

/// What a buffer holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BufferRole {
    /// The tile's heights plus halo (host to device).
    Heights,
    /// The tile's normals (device to host).
    Normals,
    /// The tile's B_u, B_v (device to host).
    Derivatives,
    /// A layered bake's summed slopes B of the tile (device only: the base's bake writes
    /// them, each layer adds to them, the last pass reads them).
    Slopes,
    /// The mask of the job's layer with this index over the tile (host to device).
    Mask(usize),
}

impl BufferRole {
    /// Its name in plans and debug labels.
    pub fn name(self) -> &'static str {
        match self {
            BufferRole::Heights => "heights",
            BufferRole::Normals => "normals",
            BufferRole::Derivatives => "derivatives",
            BufferRole::Slopes => "slopes",
            BufferRole::Mask(_) => "layer mask",
        }
    }
}

/// One buffer the plan needs, with its size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BufferPlan {
    /// What it holds.
    pub role: BufferRole,
    /// Bytes.
    pub bytes: u64,
}

/// Everything a bake will create and do, decided up front.
#[derive(Debug, Clone, PartialEq)]
pub struct BakePlan {
    /// Map width in texels.
    pub width: u32,
    /// Map height in texels.
    pub height: u32,
    /// The math.
    pub settings: BakeSettings,
    /// The shader entry point.
    pub variant: Variant,
    /// The dispatches, in row-major order of tiles.
    pub tiles: Vec<Tile>,
    /// The buffers, sized for the largest tile and reused by every tile.
    pub buffers: Vec<BufferPlan>,
    /// What the normals buffer holds.
    pub packing: Packing,
    /// Whether the host reads the normals back (else only the mip chain reads them).
    pub read_normals: bool,
    /// The mip chain and its texture encodes riding on the bands ([`BakePlan::with_mips`]).
    pub mips: Option<crate::bake::mips::plan::MipBands>,
    /// The layers added to the base's slopes, in order (none: the base's bake alone).
    pub layers: Vec<LayerPass>,
    /// The core bake's pipeline variants, in the device's shader shape: the bake (a layered
    /// bake's base slopes), and a layered bake's last pass from the summed slopes. The band
    /// loop creates exactly these; `--timings` and `batch --dry-run` name them.
    pub(in crate::bake) pipelines: (PipelineKey, Option<PipelineKey>),
}

impl BakePlan {
    /// Plans a bake of a `width` × `height` map whose normals buffer holds `packing`. `tile`
    /// forces square tiles of that side (for tests and debugging); otherwise tiles are as large
    /// as `limits` and `MAX_BUFFER_BYTES` allow, full rows first (tiles are sized for floats:
    /// packing never needs more bytes).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        width: u32,
        height: u32,
        settings: &BakeSettings,
        outputs: Outputs,
        packing: Packing,
        limits: &DeviceLimits,
        tile: Option<u32>,
    ) -> Result<Self> {
        Self::layered(width, height, settings, outputs, packing, Vec::new(), limits, tile)
    }

    /// [`BakePlan::new`] with `layers` added to the base's slopes: their buffers (the whole
    /// layer, once; a mask and the slopes per tile and slot) count against the same limits.
    #[allow(clippy::too_many_arguments)]
    pub fn layered(
        width: u32,
        height: u32,
        settings: &BakeSettings,
        outputs: Outputs,
        packing: Packing,
        layers: Vec<LayerPass>,
        limits: &DeviceLimits,
        tile: Option<u32>,
    ) -> Result<Self> {
        let variant =
            Variant::for_outputs(outputs).ok_or_else(|| Error::Usage("nothing to bake: ask for a normal map or the derivatives".into()))?;
        validate_settings(settings)?;
        if width == 0 || height == 0 {
            return Err(Error::Usage(format!("a {width}x{height} map has no texels")));
        }
        let sampled = !settings.uv.is_identity();
        if width as u64 * height as u64 > MAX_STREAMED_TEXELS {
            return Err(Error::TooLarge {
                width: width as u64,
                height: height as u64,
                limit: format!("bumpbake's limit of {MAX_STREAMED_TEXELS} texels (65536x65536)"),
            });
        }
        let halo = settings.kernel.halo();
        let out_bytes = match variant {
            Variant::Normals => NORMAL_BYTES,
            Variant::Derivatives => DERIVATIVE_BYTES,
            Variant::NormalsDerivatives => NORMAL_BYTES,
        };
        let range = limits.max_storage_buffer_range;
        let budget = range.min(MAX_BUFFER_BYTES);
        let max_w = (limits.max_workgroup_count[0] as u64 * WORKGROUP[0] as u64).min(u32::MAX as u64);
        let max_h = (limits.max_workgroup_count[1] as u64 * WORKGROUP[1] as u64).min(u32::MAX as u64);
        let input_bytes = |tw: u64, th: u64| (tw + 2 * halo as u64) * (th + 2 * halo as u64) * HEIGHT_BYTES;
        let (w64, h64) = (width as u64, height as u64);
        if sampled && input_bytes(w64, h64) > range {
            return Err(Error::TooLarge {
                width: w64,
                height: h64,
                limit: format!("what a texture transform can sample: the whole map must fit one {range}-byte storage buffer"),
            });
        }
        let out_total = match variant {
            Variant::Normals => NORMAL_BYTES,
            Variant::Derivatives => DERIVATIVE_BYTES,
            Variant::NormalsDerivatives => NORMAL_BYTES + DERIVATIVE_BYTES,
        } + crate::bake::layers::pass::tile_bytes(&layers);
        let whole = crate::bake::layers::pass::check_whole(&layers, range, width, height)?;
        let fits = |tw: u64, th: u64| {
            let input = if sampled { input_bytes(w64, h64) } else { input_bytes(tw, th) };
            (sampled || input <= budget)
                && tw * th * out_bytes <= budget
                && SLOTS * (input + tw * th * out_total) + whole <= limits.memory_budget
                && tw <= max_w
                && th <= max_h
        };
        let (tw, th) = match tile {
            Some(0) => return Err(Error::Usage("--tile must be at least 1".into())),
            Some(n) => (width.min(n), height.min(n)),
            None => {
                // Full rows where a band of at least 8 rows fits, else square-ish column blocks.
                let (w, h) = (width as u64, height as u64);
                let tw = if fits(w, 8.min(h)) { w } else { largest(|tw| fits(tw, 8.min(h)), w) };
                let th = largest(|th| fits(tw, th), h);
                (tw as u32, th as u32)
            }
        };
        if tw == 0 || th == 0 || !fits(tw as u64, th as u64) {
            return Err(Error::TooLarge {
                width: width as u64,
                height: height as u64,
                limit: format!(
                    "what tiles of {}x{} can bake within {budget}-byte buffers and {} bytes of device memory",
                    tw.max(1),
                    th.max(1),
                    limits.memory_budget
                ),
            });
        }
        let mut tiles = Vec::new();
        for y in (0..height).step_by(th as usize) {
            for x in (0..width).step_by(tw as usize) {
                let (w, h) = (tw.min(width - x), th.min(height - y));
                let input = if sampled { Rect { x: 0, y: 0, width, height } } else { Rect { x, y, width: w, height: h } };
                tiles.push(Tile { x, y, width: w, height: h, input, halo });
            }
        }
        let (tw, th) = (tw as u64, th as u64);
        let heights = if sampled { input_bytes(w64, h64) } else { input_bytes(tw, th) };
        let mut buffers = vec![BufferPlan { role: BufferRole::Heights, bytes: heights }];
        if variant.normals() {
            buffers.push(BufferPlan { role: BufferRole::Normals, bytes: tw * th * 4 * packing.words() });
        }
        if variant.derivatives() {
            buffers.push(BufferPlan { role: BufferRole::Derivatives, bytes: tw * th * DERIVATIVE_BYTES });
        }
        buffers.extend(layer_buffers(&layers, tw * th));
        let mut plan = Self {
            width,
            height,
            settings: *settings,
            variant,
            tiles,
            buffers,
            packing,
            read_normals: true,
            mips: None,
            layers,
            pipelines: (PipelineKey::new(variant, settings, Shape::Texels(1)), None),
        };
        // One texel an invocation until the device's planner (`Gpu::plan`) picks its shape.
        plan.pipelines = PipelineKey::of_passes(variant, settings, packing, !plan.layers.is_empty(), Shape::Texels(1));
        Ok(plan)
    }
}

/// The slot buffers of a tile of `texels`: the slopes, then each masked layer's mask.
fn layer_buffers(layers: &[LayerPass], texels: u64) -> Vec<BufferPlan> {
    if layers.is_empty() {
        return Vec::new();
    }
    let masks = layers.iter().enumerate().filter(|(_, l)| l.settings.masked);
    let mut buffers = vec![BufferPlan { role: BufferRole::Slopes, bytes: texels * 8 }];
    buffers.extend(masks.map(|(i, _)| BufferPlan { role: BufferRole::Mask(i), bytes: texels * 4 }));
    buffers
}

/// Refuses settings that have no meaning, whatever the map: a strength beyond f32, a degenerate
/// frame, a bad radius, the green convention off the tangent frame, or a texture transform on a
/// map that does not repeat.
pub fn validate_settings(s: &BakeSettings) -> Result<()> {
    for (axis, v) in [("x", s.scale.x), ("y", s.scale.y)] {
        // Whatever rounds to a finite f32 is accepted: 3.4028235e38, the shortest form of
        // f32::MAX, lies above `f32::MAX as f64` and rounds to it.
        if !(v as f32).is_finite() {
            return Err(Error::Usage(format!("the {axis} strength {} is beyond the largest 32-bit float", crate::vocab::shortest(v))));
        }
    }
    match s.surface {
        Surface::Flat { p_s, p_t } => {
            let n = glam::DVec3::from_array(p_s).cross(glam::DVec3::from_array(p_t));
            if !n.is_finite() || n.length() == 0.0 {
                return Err(Error::Usage(format!("the tangents {p_s:?} and {p_t:?} span no plane (P_s × P_t = 0)")));
            }
        }
        Surface::Sphere { radius } => {
            if !radius.is_finite() || radius <= 0.0 {
                return Err(Error::Usage(format!("--radius {radius} must be a positive number")));
            }
        }
    }
    if s.green == Green::Down && !s.surface.is_tangent() {
        return Err(Error::Usage("--green down applies to tangent-space maps only".into()));
    }
    let uv = &s.uv;
    if !uv.is_identity() {
        if !(uv.scale.iter().chain(&uv.offset).all(|v| v.is_finite()) && uv.rotate_deg.is_finite()) {
            return Err(Error::Usage("the texture transform must be finite".into()));
        }
        if uv.scale.contains(&0.0) {
            return Err(Error::Usage("--uv-scale must not be zero".into()));
        }
        if (s.wrap_u, s.wrap_v) != (Wrap::Repeat, Wrap::Repeat) {
            return Err(Error::Usage("a texture transform repeats the bump map: use --wrap repeat".into()));
        }
    }
    Ok(())
}

/// The largest n in 1..=max with ok(n), for a monotone `ok`; 0 when even 1 fails.
fn largest(ok: impl Fn(u64) -> bool, max: u64) -> u64 {
    let (mut lo, mut hi) = (0, max);
    while lo < hi {
        let mid = lo + (hi - lo).div_ceil(2);
        if ok(mid) {
            lo = mid
        } else {
            hi = mid - 1
        }
    }
    lo
}

impl fmt::Display for BakePlan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = &self.settings;
        writeln!(
            f,
            "map {}x{}, kernel {}, wrap {}/{}, scale {}/{}, green {:?}",
            self.width, self.height, s.kernel, s.wrap_u, s.wrap_v, s.scale.x, s.scale.y, s.green
        )?;
        writeln!(
            f,
            "pipeline {} (kernel {}, green {:?}, surface {:?}, uv {:?})",
            self.variant.shader_name(),
            s.kernel,
            s.green,
            s.surface,
            s.uv
        )?;
        let t = self.tiles[0];
        writeln!(f, "{} tile(s) of up to {}x{} + {}-texel halo", self.tiles.len(), t.width, t.height, t.halo)?;
        for b in &self.buffers {
            writeln!(f, "buffer {}: {} bytes", b.role.name(), b.bytes)?;
        }
        for (i, l) in self.layers.iter().enumerate() {
            writeln!(f, "layer {}: {}x{} ({}), {} bytes held whole", i + 1, l.width, l.height, l.settings.describe(), l.bytes())?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LAVAPIPE: DeviceLimits =
        DeviceLimits { max_storage_buffer_range: 128 << 20, max_workgroup_count: [65535, 65535], memory_budget: 2 << 30 };

    #[test]
    fn tiles_cover_the_map_exactly_once() {
        for (w, h, tile) in [(257, 129, Some(7)), (257, 129, Some(1)), (5000, 5000, None), (100_000, 3, None)] {
            let plan = BakePlan::new(w, h, &BakeSettings::default(), Outputs::ALL, Packing::F32, &LAVAPIPE, tile).unwrap();
            let mut covered = vec![0u8; w as usize * h as usize];
            for t in &plan.tiles {
                for y in t.y..t.y + t.height {
                    for x in t.x..t.x + t.width {
                        covered[y as usize * w as usize + x as usize] += 1;
                    }
                }
            }
            assert!(covered.iter().all(|&c| c == 1), "{w}x{h} tile {tile:?}");
            assert!(plan.buffers.iter().all(|b| b.bytes <= MAX_BUFFER_BYTES));
        }
    }

    #[test]
    fn a_small_map_is_one_tile_and_unrequested_outputs_get_no_buffer() {
        let plan = BakePlan::new(64, 32, &BakeSettings::default(), Outputs::NORMALS, Packing::F32, &LAVAPIPE, None).unwrap();
        let input = Rect { x: 0, y: 0, width: 64, height: 32 };
        assert_eq!(plan.tiles, vec![Tile { x: 0, y: 0, width: 64, height: 32, input, halo: 1 }]);
        assert_eq!(plan.variant, Variant::Normals);
        let roles: Vec<_> = plan.buffers.iter().map(|b| b.role).collect();
        assert_eq!(roles, [BufferRole::Heights, BufferRole::Normals]);
        assert_eq!(plan.buffers[0].bytes, 66 * 34 * 4);
    }

    #[test]
    fn a_memory_cap_shrinks_tiles_and_refuses_what_cannot_fit() {
        let capped = DeviceLimits { memory_budget: 64 << 10, ..LAVAPIPE };
        let plan = BakePlan::new(257, 129, &BakeSettings::default(), Outputs::ALL, Packing::F32, &capped, None).unwrap();
        assert!(plan.tiles.len() > 1);
        assert!(plan.buffers.iter().map(|b| b.bytes).sum::<u64>() <= 64 << 10);
        let tiny = DeviceLimits { memory_budget: 40, ..LAVAPIPE };
        assert!(matches!(
            BakePlan::new(257, 129, &BakeSettings::default(), Outputs::ALL, Packing::F32, &tiny, None),
            Err(Error::TooLarge { .. })
        ));
    }

    #[test]
    fn oversized_maps_and_bad_strengths_are_refused() {
        let s = BakeSettings::default();
        assert!(matches!(
            BakePlan::new(1 << 17, 1 << 16, &s, Outputs::NORMALS, Packing::F32, &LAVAPIPE, None),
            Err(Error::TooLarge { .. })
        ));
        let mut nan = s;
        nan.scale.x = f64::NAN;
        assert!(matches!(BakePlan::new(4, 4, &nan, Outputs::NORMALS, Packing::F32, &LAVAPIPE, None), Err(Error::Usage(_))));
        let none = Outputs { normals: false, derivatives: false };
        assert!(matches!(BakePlan::new(4, 4, &s, none, Packing::F32, &LAVAPIPE, None), Err(Error::Usage(_))));
    }

    #[test]
    fn a_texture_transform_reads_the_whole_map_for_every_tile() {
        let s = BakeSettings {
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::Repeat,
            uv: crate::vocab::UvTransform { scale: [2.0, 2.0], ..crate::vocab::UvTransform::IDENTITY },
            ..Default::default()
        };
        let plan = BakePlan::new(40, 30, &s, Outputs::NORMALS, Packing::F32, &LAVAPIPE, Some(16)).unwrap();
        assert!(plan.tiles.len() > 1);
        assert!(plan.tiles.iter().all(|t| t.input == Rect { x: 0, y: 0, width: 40, height: 30 }));
        assert_eq!(plan.buffers[0].bytes, 42 * 32 * 4);
        let clamped = BakeSettings { wrap_u: Wrap::Clamp, ..s };
        assert!(matches!(BakePlan::new(40, 30, &clamped, Outputs::NORMALS, Packing::F32, &LAVAPIPE, None), Err(Error::Usage(_))));
    }

    #[test]
    fn meaningless_surfaces_are_refused() {
        let flat = BakeSettings { surface: Surface::Flat { p_s: [1.0, 0.0, 0.0], p_t: [2.0, 0.0, 0.0] }, ..Default::default() };
        assert!(matches!(BakePlan::new(4, 4, &flat, Outputs::NORMALS, Packing::F32, &LAVAPIPE, None), Err(Error::Usage(_))));
        let sphere = BakeSettings { surface: Surface::Sphere { radius: 1.0 }, green: Green::Down, ..Default::default() };
        assert!(matches!(BakePlan::new(4, 4, &sphere, Outputs::NORMALS, Packing::F32, &LAVAPIPE, None), Err(Error::Usage(_))));
    }
}
