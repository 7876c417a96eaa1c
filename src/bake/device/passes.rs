//! The pipelines of the passes beside the core bake (previews, mesh passes, the probe's copy
//! shader), each specialized for what its job uses and created on first use.

use crate::error::{Error, Result};
use crate::shaders::{self, SpecId};
use crate::vk::pipeline::ComputePipeline;
use crate::vk::Context;
use std::collections::HashMap;

/// A shader of a pass, with its bindings and push-constant size.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(in crate::bake) enum Shader {
    /// `glsl/preview.comp`.
    Preview,
    /// `glsl/mesh_raster.comp`.
    MeshRaster,
    /// `glsl/mesh_shade.comp`.
    MeshShade,
    /// `glsl/mesh_pad.comp`.
    MeshPad,
    /// `glsl/mesh_view.comp`.
    MeshView,
    /// `glsl/mip.comp`: one level of the mip chain from the one before.
    Mip,
    /// `glsl/encode.comp`: a level's bytes in a texture format; the module of this encoder.
    Encode(shaders::Encode),
    /// `glsl/layer.comp`: one layer added to a layered bake's slopes.
    Layer,
    /// `glsl/integrate_grad.comp`: height from normals' channels and their adjoint.
    IntegrateGrad,
    /// `glsl/integrate_mg.comp`: one step of the solve's multigrid cycle.
    IntegrateMg,
    /// `glsl/integrate_vec.comp`: the conjugate gradients' vector steps and sums.
    IntegrateVec,
    /// `glsl/integrate_fft.comp`: one stage of the transform solve's FFT.
    IntegrateFft,
    /// `glsl/integrate_spectrum.comp`: the transform solve's division, and its real part.
    IntegrateSpectrum,
    /// `glsl/ao_sweep.comp`: one AO slice's horizons, line by line.
    AoSweep,
    /// `glsl/ao_gather.comp`: each texel's AO from the horizons.
    AoGather,
    /// `glsl/curvature.comp`: mean curvature from the normals.
    Curvature,
    /// `glsl/transfer.comp`: high poly to low poly, by ray queries.
    Transfer,
    /// `glsl/ray_probe.comp`, the benchmark's floor of a transfer's rays.
    #[cfg_attr(not(feature = "bench"), allow(dead_code))]
    RayProbe,
    /// `glsl/copy.comp`, the roofline probe's.
    #[cfg_attr(not(feature = "bench"), allow(dead_code))]
    Copy,
}

impl Shader {
    fn name(self) -> &'static str {
        match self {
            Shader::Preview => "preview",
            Shader::MeshRaster => "mesh raster",
            Shader::MeshShade => "mesh shade",
            Shader::MeshPad => "mesh pad",
            Shader::MeshView => "mesh view",
            Shader::Mip => "mip",
            Shader::Encode(_) => "encode",
            Shader::Layer => "layer",
            Shader::IntegrateGrad => "integrate channels",
            Shader::IntegrateMg => "integrate multigrid",
            Shader::IntegrateVec => "integrate vectors",
            Shader::IntegrateFft => "integrate fft",
            Shader::IntegrateSpectrum => "integrate spectrum",
            Shader::AoSweep => "ao sweep",
            Shader::AoGather => "ao gather",
            Shader::Curvature => "curvature",
            Shader::Transfer => "transfer",
            Shader::RayProbe => "ray probe",
            Shader::Copy => "copy probe",
        }
    }

    fn spirv(self) -> &'static [u8] {
        match self {
            Shader::Preview => shaders::preview::SPIRV,
            Shader::MeshRaster => shaders::mesh_raster::SPIRV,
            Shader::MeshShade => shaders::mesh_shade::SPIRV,
            Shader::MeshPad => shaders::mesh_pad::SPIRV,
            Shader::MeshView => shaders::mesh_view::SPIRV,
            Shader::Mip => shaders::mip::SPIRV,
            Shader::Encode(module) => shaders::encode::spirv(module),
            Shader::Layer => shaders::layer::SPIRV,
            Shader::IntegrateGrad => shaders::integrate_grad::SPIRV,
            Shader::IntegrateMg => shaders::integrate_mg::SPIRV,
            Shader::IntegrateVec => shaders::integrate_vec::SPIRV,
            Shader::IntegrateFft => shaders::integrate_fft::SPIRV,
            Shader::IntegrateSpectrum => shaders::integrate_spectrum::SPIRV,
            Shader::AoSweep => shaders::ao_sweep::SPIRV,
            Shader::AoGather => shaders::ao_gather::SPIRV,
            Shader::Curvature => shaders::curvature::SPIRV,
            Shader::Transfer => shaders::transfer::SPIRV,
            Shader::RayProbe => shaders::ray_probe::SPIRV,
            Shader::Copy => shaders::copy::SPIRV,
        }
    }

    fn bindings(self) -> &'static [u32] {
        match self {
            Shader::Preview | Shader::Copy | Shader::Curvature | Shader::RayProbe => &[0, 1],
            Shader::AoSweep => &[0, 1, 2, 3],
            Shader::AoGather => &[0, 1, 2, 3, 4, 5, 6],
            Shader::MeshRaster | Shader::MeshShade => &[0, 1, 2, 3, 4],
            Shader::MeshPad | Shader::Layer => &[0, 1, 2],
            Shader::Mip | Shader::Encode(_) => &[0, 1, 2, 3],
            // Two parted fields (four bindings each, glsl/parts.glsl) and the tables.
            Shader::IntegrateFft | Shader::IntegrateSpectrum => &[0, 1, 2, 3, 4, 5, 6, 7, 8],
            Shader::MeshView => &[0, 1, 2, 3, 4, 5, 6, 7],
            Shader::Transfer => &[0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19],
            Shader::IntegrateGrad => &[1, 2, 3, 4, 5, 6, 7],
            Shader::IntegrateMg | Shader::IntegrateVec => &[0, 1, 2, 3, 4, 5],
        }
    }

    /// Its push-constant block's bytes, as the shader declares it.
    fn push_bytes(self) -> u32 {
        match self {
            Shader::Preview => shaders::preview::Push::BYTES,
            Shader::MeshRaster => shaders::mesh_raster::Push::BYTES,
            Shader::MeshShade => shaders::mesh_shade::Push::BYTES,
            Shader::MeshPad => shaders::mesh_pad::Push::BYTES,
            Shader::MeshView => shaders::mesh_view::Push::BYTES,
            Shader::Mip => shaders::mip::Push::BYTES,
            Shader::Encode(_) => shaders::encode::Push::BYTES,
            Shader::Layer => shaders::layer::Push::BYTES,
            Shader::IntegrateGrad => shaders::integrate_grad::Push::BYTES,
            Shader::IntegrateMg => shaders::integrate_mg::Push::BYTES,
            Shader::IntegrateVec => shaders::integrate_vec::Push::BYTES,
            Shader::IntegrateFft => shaders::integrate_fft::Push::BYTES,
            Shader::IntegrateSpectrum => shaders::integrate_spectrum::Push::BYTES,
            Shader::AoSweep => shaders::ao_sweep::Push::BYTES,
            Shader::AoGather => shaders::ao_gather::Push::BYTES,
            Shader::Curvature => shaders::curvature::Push::BYTES,
            Shader::Transfer => shaders::transfer::Push::BYTES,
            Shader::RayProbe => shaders::ray_probe::Push::BYTES,
            Shader::Copy => shaders::copy::Push::BYTES,
        }
    }
}

/// A pass's shader and its specialization constants.
pub(in crate::bake) type PassKey = (Shader, Vec<(SpecId, u32)>);

/// The pass pipelines a baker has needed so far.
#[derive(Default)]
pub(in crate::bake) struct PassPipelines {
    made: HashMap<PassKey, ComputePipeline>,
}

impl PassPipelines {
    /// Creates the pipeline of `shader` with `spec` unless it exists, and returns its key.
    pub(in crate::bake) fn ensure(&mut self, ctx: &Context, shader: Shader, spec: &[(SpecId, u32)]) -> Result<PassKey> {
        let key = (shader, spec.to_vec());
        if let std::collections::hash_map::Entry::Vacant(e) = self.made.entry(key.clone()) {
            let values: Vec<String> = spec.iter().map(|(id, v)| format!("{}={v}", id.0)).collect();
            let name = format!("{} [{}]", shader.name(), values.join(", "));
            e.insert(ComputePipeline::new(ctx, &name, shader.spirv(), shader.bindings(), spec, shader.push_bytes())?);
        }
        Ok(key)
    }

    /// A pipeline [`PassPipelines::ensure`] made.
    pub(in crate::bake) fn get(&self, key: &PassKey) -> Result<&ComputePipeline> {
        self.made.get(key).ok_or_else(|| Error::Internal(format!("the {} pipeline was not created", key.0.name())))
    }

    /// Whether any was created.
    pub(in crate::bake) fn is_empty(&self) -> bool {
        self.made.is_empty()
    }
}
