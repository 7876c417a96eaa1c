//! The baker: one Vulkan device, and every kind of work bumpbake does on it, each a method here
//! that hands the device to the type doing it: the band loop of core bakes (`bands/`), the
//! mesh passes (`mesh.rs`), the previews (`preview.rs`, `mesh/preview.rs`) and the benchmark's
//! probe (`probe.rs`).

use crate::bake::baked::{BakeStats, Baked};
use crate::bake::bands::band::BandSink;
use crate::bake::bands::BandPipeline;
use crate::bake::device::Gpu;
use crate::bake::layers::pass::{LayerInput, LayerPass};
use crate::bake::mesh::preview::{MeshPreview, MeshView};
use crate::bake::mesh::{MeshBaked, MeshJob, MeshPasses};
use crate::bake::mips::plan::MipPlan;
use crate::bake::mips::run::MipPiece;
use crate::bake::options::BakerOptions;
use crate::bake::pipelines::Shape;
use crate::bake::plan::{BakePlan, Packing};
use crate::bake::preview::{Preview, Previews};
use crate::error::Result;
use crate::io::HeightRows;
use crate::math::mesh::Mesh;
use crate::math::shading::PreviewSettings;
use crate::vk::DeviceInfo;
use crate::vocab::{BakeSettings, Outputs};
use crate::vocab::{HeightField, NormalMap};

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
    gpu: Gpu,
}

impl Baker {
    /// Opens the device and prepares to bake.
    pub fn new(options: &BakerOptions) -> Result<Self> {
        Ok(Self { gpu: Gpu::open(options)? })
    }

    /// The device the baker runs on.
    pub fn device(&self) -> &DeviceInfo {
        self.gpu.info()
    }

    /// Every validation message so far (empty when validation is off).
    pub fn validation_messages(&self) -> Vec<String> {
        self.gpu.ctx.validation_messages()
    }

    /// Texels each invocation of the bake shader computes.
    pub fn texels_per_invocation(&self) -> u32 {
        self.gpu.texels_per_invocation()
    }

    /// How the bake shader reads its heights.
    pub fn shape(&self) -> Shape {
        self.gpu.shape
    }

    /// The shader shape a `width`×`height` map bakes with (small maps may use another than
    /// [`Baker::shape`]).
    pub fn shape_for_size(&self, width: u32, height: u32) -> Shape {
        self.gpu.shape_for_texels(width as u64 * height as u64)
    }

    /// How the band loop's heights and results move: the device's own path, or the one
    /// `BakerOptions::memory` forced.
    pub fn memory_path(&self) -> crate::vk::MemoryPath {
        self.gpu.memory
    }

    /// Whether a pipeline cache file valid for this device was loaded when the baker opened.
    pub fn pipeline_cache_loaded(&self) -> bool {
        self.gpu.ctx.pipeline_cache_loaded()
    }

    /// Whether the validation layer is on.
    pub fn validation_enabled(&self) -> bool {
        self.gpu.ctx.validation_enabled()
    }

    /// Plans a bake of a `width` × `height` map on this baker's device, creating nothing; its
    /// normals buffer holds `packing`.
    pub fn plan(&self, width: u32, height: u32, settings: &BakeSettings, outputs: Outputs, packing: Packing) -> Result<BakePlan> {
        self.gpu.plan(width, height, settings, outputs, packing)
    }

    /// [`Baker::plan`] with `layers` added to the base's slopes ([`BakePlan::layered`]).
    pub fn plan_layered(
        &self,
        (width, height): (u32, u32),
        settings: &BakeSettings,
        outputs: Outputs,
        packing: Packing,
        layers: Vec<LayerPass>,
    ) -> Result<BakePlan> {
        BakePlan::layered(width, height, settings, outputs, packing, layers, &self.gpu.limits, self.gpu.tile)
    }

    /// Plans and runs a bake of `field`, keeping the results in memory.
    pub fn bake(&mut self, field: &HeightField, settings: &BakeSettings, outputs: Outputs) -> Result<Baked> {
        let plan = self.plan(field.width(), field.height(), settings, outputs, Packing::F32)?;
        self.run(field, &plan)
    }

    /// `plan` retiled to carry `chain` on its bands ([`BakePlan::with_mips`]) on this device.
    pub fn plan_mips(&self, plan: BakePlan, chain: MipPlan, read_normals: bool) -> Result<BakePlan> {
        plan.with_mips(chain, read_normals, &self.gpu.limits, self.gpu.tile)
    }

    /// Runs a plan made for `field` by [`Baker::plan`], keeping the whole result in memory.
    pub fn run(&mut self, field: &HeightField, plan: &BakePlan) -> Result<Baked> {
        self.run_chained(field, plan, None, &[])
    }

    /// [`Baker::run`] with the roughness map a chained plan reads beside the heights, and the
    /// layers a layered plan adds (in its order).
    pub fn run_chained(
        &mut self,
        field: &HeightField,
        plan: &BakePlan,
        rough_in: Option<Box<dyn HeightRows + '_>>,
        layers: &[LayerInput],
    ) -> Result<Baked> {
        BandPipeline { gpu: &mut self.gpu }.collect(field, plan, rough_in, layers)
    }

    /// Bakes `source` by `plan`, band by band, handing every band of results to each sink
    /// (`bake/bands/`); a chained plan reads `rough_in` beside the heights, a layered plan
    /// adds `layers`. Returns the stage times; the sinks' own results stay with them.
    pub fn stream(
        &mut self,
        source: &mut dyn HeightRows,
        plan: &BakePlan,
        sinks: Vec<BandSink<'_>>,
        rough_in: Option<Box<dyn HeightRows + '_>>,
        layers: &[LayerInput],
    ) -> Result<BakeStats> {
        BandPipeline { gpu: &mut self.gpu }.run(source, plan, sinks, rough_in, layers)
    }

    /// The mip chain and texture encodes of a normal map on the host (a mesh bake's),
    /// `bake/mips/run.rs`.
    pub fn mips_of_map(
        &mut self,
        normals: &NormalMap,
        chain: MipPlan,
        rough_in: Option<Box<dyn HeightRows + '_>>,
    ) -> Result<Vec<MipPiece>> {
        crate::bake::mips::run::mips_of_map(&mut self.gpu, normals, chain, rough_in)
    }

    /// Bakes `field` through `mesh`'s UV layout and frames (`bake/mesh.rs`).
    pub fn bake_mesh(&mut self, field: &HeightField, settings: &BakeSettings, mesh: &Mesh, job: &MeshJob) -> Result<MeshBaked> {
        self.bake_mesh_layered(field, settings, mesh, job, Vec::new(), &[])
    }

    /// [`Baker::bake_mesh`] with layers added to the core bake's slopes: their passes, their
    /// scales in the core bake's units ([`MeshJob::layer_scale`]), and their inputs in order.
    pub fn bake_mesh_layered(
        &mut self,
        field: &HeightField,
        settings: &BakeSettings,
        mesh: &Mesh,
        job: &MeshJob,
        passes: Vec<LayerPass>,
        inputs: &[LayerInput],
    ) -> Result<MeshBaked> {
        MeshPasses { gpu: &mut self.gpu }.bake(field, settings, mesh, job, passes, inputs)
    }

    /// Renders a lit preview of `normals` (`bake/preview.rs`; `math::shading` has the model).
    pub fn preview(&mut self, normals: &NormalMap, s: &PreviewSettings) -> Result<Preview> {
        Previews { gpu: &mut self.gpu }.render(normals, s)
    }

    /// Renders `mesh` lit by `normals` (object space, or tangent space carried by the mesh's
    /// frames, `baked.green` applied), `s.size` pixels square, seen as `view` says; the map is
    /// sampled with `baked`'s edge rules (`bake/mesh/preview.rs`).
    pub fn preview_mesh(
        &mut self,
        mesh: &Mesh,
        normals: &NormalMap,
        object_space: bool,
        baked: &BakeSettings,
        s: &PreviewSettings,
        view: &MeshView,
    ) -> Result<Preview> {
        MeshPreview { gpu: &mut self.gpu }.render(mesh, normals, object_space, baked, s, view)
    }

    /// Times the bake and copy shaders on one `width` × `height` tile, `repeats` times each,
    /// in shader shape `shape` (`bake/probe.rs`); `None` without timestamp support.
    #[cfg(feature = "bench")]
    pub fn probe_roofline(
        &mut self,
        width: u32,
        height: u32,
        shape: Shape,
        repeats: usize,
    ) -> Result<Option<crate::bake::probe::Roofline>> {
        crate::bake::probe::Probe { gpu: &mut self.gpu }.roofline(width, height, shape, repeats)
    }
}

impl Drop for Baker {
    fn drop(&mut self) {
        // Persist what this baker compiled, for the next process (best effort).
        if !self.gpu.pipelines.is_empty() || !self.gpu.passes.is_empty() {
            self.gpu.ctx.save_pipeline_cache();
        }
    }
}
