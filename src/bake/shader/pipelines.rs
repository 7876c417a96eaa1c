//! The bake shader's pipeline variants: the key that names one (entry point and specialization
//! constants), its label, and how it is created.

use crate::bake::shader::packing::Packing;
use crate::bake::shader::push::Push;
use crate::error::Result;
use crate::shaders::{self, bake_normals_derivatives as bake, Read, SpecId};
use crate::vk::pipeline::ComputePipeline;
use crate::vk::Context;
use crate::vocab::{BakeSettings, Green, Outputs, Surface};
use crate::vocab::{Kernel, Wrap};
use std::collections::HashMap;

/// The bake shaders' workgroup size (their `WORKGROUP_X`, `WORKGROUP_Y` constants), and the
/// layer's and the probe's copy shader's.
pub const WORKGROUP: [u32; 2] = [8, 8];

/// Which shader entry point a bake runs: only the results asked for are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variant {
    /// The normal map alone.
    Normals,
    /// B_u and B_v alone.
    Derivatives,
    /// Both.
    NormalsDerivatives,
}

impl Variant {
    /// The variant that writes exactly `outputs`; `None` when nothing is asked for.
    pub fn for_outputs(outputs: Outputs) -> Option<Self> {
        match (outputs.normals, outputs.derivatives) {
            (true, false) => Some(Variant::Normals),
            (false, true) => Some(Variant::Derivatives),
            (true, true) => Some(Variant::NormalsDerivatives),
            (false, false) => None,
        }
    }

    /// Whether it writes normals.
    pub fn normals(self) -> bool {
        self != Variant::Derivatives
    }

    /// Whether it writes derivatives.
    pub fn derivatives(self) -> bool {
        self != Variant::Normals
    }

    /// The entry point's name, as in `glsl/`.
    pub fn shader_name(self) -> &'static str {
        match self {
            Variant::Normals => "bake_normals",
            Variant::Derivatives => "bake_derivatives",
            Variant::NormalsDerivatives => "bake_normals_derivatives",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(in crate::bake) struct PipelineKey {
    variant: Variant,
    kernel: Kernel,
    green: Green,
    /// 0 tangent frame, 1 another flat frame, 2 lat/long sphere (`SURFACE` in the shader).
    surface: u32,
    /// A texture transform resamples the map (`SAMPLED`).
    sampled: bool,
    /// Texels per invocation (`TEXELS`); 1 when sampled.
    pub(in crate::bake) texels: u32,
    /// What the normals buffer receives (`PACK`).
    pub(in crate::bake) packing: Packing,
    /// Heights through shared memory (`SHARED`); texels is then 1.
    pub(in crate::bake) shared: bool,
    /// Rows of texels per invocation (`ROWS`).
    pub(in crate::bake) rows: u32,
    /// A layered bake's last pass: the normal from the summed slopes (`READ_SLOPES`).
    slopes: bool,
}

impl PipelineKey {
    pub(in crate::bake) fn new(variant: Variant, s: &BakeSettings, shape: Shape) -> Self {
        let sampled = !s.uv.is_identity();
        let (texels, rows, shared) = match shape {
            _ if sampled => (1, 1, false),
            Shape::Shared => (1, 1, true),
            Shape::Texels(n) => (n, 1, false),
            Shape::Block(n, r) => (n, r, false),
        };
        Self {
            variant,
            kernel: s.kernel,
            green: s.green,
            surface: surface_id(&s.surface),
            sampled,
            texels,
            rows,
            packing: Default::default(),
            shared,
            slopes: false,
        }
    }

    /// The keys of a bake's passes in this shader shape (its `variant`, math and `packing`):
    /// its bake alone, or where `layered` the base's slopes (the derivatives entry point) and
    /// the last pass, from the summed slopes to the bake's results, one texel an invocation.
    pub(in crate::bake) fn of_passes(
        variant: Variant,
        s: &BakeSettings,
        packing: Packing,
        layered: bool,
        shape: Shape,
    ) -> (Self, Option<Self>) {
        if !layered {
            return (Self { packing, ..Self::new(variant, s, shape) }, None);
        }
        let base = Self::new(Variant::Derivatives, s, shape);
        let last = Self { packing, sampled: false, slopes: true, ..Self::new(variant, s, Shape::Texels(1)) };
        (base, Some(last))
    }

    /// The pipeline's debug name, also what `batch --dry-run` lists.
    fn label(&self) -> String {
        format!(
            "{} {} green-{:?} surface-{}{}",
            self.variant.shader_name(),
            self.kernel,
            self.green,
            ["tangent", "frame", "sphere"][self.surface as usize],
            if self.sampled {
                " sampled"
            } else if self.slopes {
                " from slopes"
            } else {
                ""
            }
        )
    }
}

/// The name of the pipeline variant a bake with these settings and outputs uses (what its
/// debug label says and what `batch --dry-run` lists); `None` when nothing is asked for.
pub fn pipeline_label(settings: &BakeSettings, outputs: Outputs) -> Option<String> {
    Variant::for_outputs(outputs).map(|v| PipelineKey::new(v, settings, Shape::Texels(1)).label())
}

/// The label of a layered bake's last pass, from the summed slopes to `outputs`.
pub fn slopes_label(settings: &BakeSettings, outputs: Outputs) -> Option<String> {
    Variant::for_outputs(outputs)
        .map(|v| PipelineKey { slopes: true, sampled: false, ..PipelineKey::new(v, settings, Shape::Texels(1)) }.label())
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

impl PipelineKey {
    /// How the shader reads heights: the `READ` macro, which picks one of the entry point's
    /// modules (glsl/bake.glsl says why they are separate).
    fn read(&self) -> Read {
        match *self {
            Self { slopes: true, .. } => Read::Slopes,
            Self { sampled: true, .. } => Read::Sampled,
            Self { shared: true, .. } => Read::Shared,
            Self { texels: 1, rows: 1, .. } => Read::Texel,
            _ => Read::Block,
        }
    }
}

/// Creates the pipeline of `key`. The three entry points include one `glsl/bake.glsl`, so they
/// share its constants' ids; these are named from the one that uses them all.
pub(in crate::bake) fn create_pipeline(ctx: &Context, key: PipelineKey) -> Result<ComputePipeline> {
    let spirv = match key.variant {
        Variant::Normals => shaders::bake_normals::spirv(key.read()),
        Variant::Derivatives => shaders::bake_derivatives::spirv(key.read()),
        Variant::NormalsDerivatives => shaders::bake_normals_derivatives::spirv(key.read()),
    };
    let bindings: &[u32] = match key.variant {
        Variant::Normals => &[0, 1],
        Variant::Derivatives => &[0, 2],
        Variant::NormalsDerivatives => &[0, 1, 2],
    };
    let spec = [
        (bake::WORKGROUP_X, WORKGROUP[0]),
        (bake::WORKGROUP_Y, WORKGROUP[1]),
        (bake::KERNEL, key.kernel as u32),
        (bake::GREEN_DOWN, (key.green == Green::Down) as u32),
        (bake::HALO, key.kernel.halo()),
        (bake::SURFACE, key.surface),
        (bake::TEXELS, key.texels),
        (bake::PACK, key.packing.shader_id()),
        (bake::ROWS, key.rows),
    ];
    let mut spec = spec.to_vec();
    spec.extend(kernel_constants(key.kernel));
    ComputePipeline::new(ctx, &key.label(), spirv, bindings, &spec, Push::BYTES)
}

/// An edge rule's value in the shaders (`WRAP_CLAMP`, `WRAP_REPEAT`, `WRAP_MIRROR` in
/// glsl/wrap.glsl), for the passes that take it as a push constant.
pub(in crate::bake) fn wrap_id(w: Wrap) -> u32 {
    match w {
        Wrap::Clamp => 0,
        Wrap::Repeat => 1,
        Wrap::Mirror => 2,
    }
}

/// The kernel's numbers as the bake shader's specialization constants (`SMOOTH_RADIUS`,
/// `W0`–`W2`, `TAP1`, `TAP2`, `DIFF_DIVISOR` in glsl/kernel.glsl), from the one table in
/// `math::kernels`. `forward` has none (the shader's own path); it gets the neutral ones.
pub(in crate::bake) fn kernel_constants(kernel: Kernel) -> [(SpecId, u32); 7] {
    let weights = kernel.smoothing_weights().unwrap_or(&[1.0]);
    let (taps, divisor) = kernel.difference_taps().unwrap_or((&[1.0], 1.0));
    let radius = weights.len() / 2;
    let w = |d: usize| weights.get(radius + d).map_or(0.0, |&v| v as f32).to_bits();
    let tap = |i: usize| taps.get(i).map_or(0.0, |&v| v as f32).to_bits();
    [
        (bake::SMOOTH_RADIUS, radius as u32),
        (bake::W0, w(0)),
        (bake::W1, w(1)),
        (bake::W2, w(2)),
        (bake::TAP1, tap(0)),
        (bake::TAP2, tap(1)),
        (bake::DIFF_DIVISOR, (divisor as f32).to_bits()),
    ]
}

/// The bake pipelines a baker has needed so far, each created on first use.
#[derive(Default)]
pub(in crate::bake) struct BakePipelines {
    made: HashMap<PipelineKey, ComputePipeline>,
}

impl BakePipelines {
    /// The pipeline of `key`.
    pub(in crate::bake) fn get_key(&mut self, ctx: &Context, key: PipelineKey) -> Result<&ComputePipeline> {
        match self.made.entry(key) {
            std::collections::hash_map::Entry::Occupied(e) => Ok(e.into_mut()),
            std::collections::hash_map::Entry::Vacant(e) => {
                let pipeline = create_pipeline(ctx, *e.key())?;
                Ok(e.insert(pipeline))
            }
        }
    }

    /// A pipeline [`BakePipelines::get_key`] created.
    pub(in crate::bake) fn made(&self, key: &PipelineKey) -> Result<&ComputePipeline> {
        self.made.get(key).ok_or_else(|| crate::error::Error::Internal(format!("the {} pipeline was not created", key.label())))
    }

    /// Whether any was created.
    pub(in crate::bake) fn is_empty(&self) -> bool {
        self.made.is_empty()
    }
}
