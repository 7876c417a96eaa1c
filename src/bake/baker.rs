//! The baker: one Vulkan device, and every kind of work bumpbake does on it, each a method here
//! that hands the device to the type doing it: the band loop of core bakes (`bands/`), the
//! mesh passes (`mesh/`), AO and curvature (`surface/`), height from normals (`integrate/`), the
//! previews (`preview/`) and the benchmark's probe (`device/probe.rs`).

use crate::bake::baked::{BakeStats, Baked};
use crate::bake::bands::band::BandSink;
use crate::bake::bands::BandPipeline;
use crate::bake::device::Gpu;
use crate::bake::integrate::{HeightRequest, Heights, Method, SolvePlan};
use crate::bake::layers::pass::LayerInput;
use crate::bake::preview::mesh::{MeshPreview, MeshView};
use crate::bake::mesh::{MeshBaked, MeshJob, MeshPasses};
use crate::bake::mips::plan::MipPlan;
use crate::bake::mips::run::MipPiece;
use crate::bake::options::BakerOptions;
use crate::bake::shader::pipelines::Shape;
use crate::bake::plan::BakePlan;
use crate::bake::preview::{Preview, Previews};
use crate::bake::request::Request;
use crate::bake::surface::{SurfacePasses, Timed};
use crate::error::Result;
use crate::io::HeightRows;
use crate::math::ao::AoSettings;
use crate::math::curvature::CurvatureSettings;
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
/// let n = baked.normals()?.texels[5 * 16 + 8];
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

    /// Plans `request` on this baker's device, creating nothing: its tiles and buffers within
    /// the device's limits, its layers' passes, and its mip chain's bands. `bake --timings` and
    /// the job's report read this plan; [`Baker::run`] and [`Baker::stream`] run it.
    pub fn plan(&self, request: &Request<'_>) -> Result<BakePlan> {
        let layers = request.layers.iter().map(LayerInput::pass).collect();
        let (limits, tile) = (&self.gpu.limits, self.gpu.tile);
        let (r, settings) = (request, &request.settings);
        let plan = BakePlan::layered(r.width, r.height, settings, r.outputs, r.packing, layers, limits, tile)?;
        let plan = self.gpu.key_pipelines(plan, settings);
        match &request.mips {
            Some(mips) => plan.with_mips(mips.clone(), request.read_normals, limits, tile),
            None => Ok(plan),
        }
    }

    /// Plans the height-from-normals solve of `request` on this device, creating nothing: its
    /// levels and buffers, refused (one line naming the limit and the size) where the device
    /// cannot hold them.
    pub fn plan_height(&self, request: &HeightRequest<'_>) -> Result<SolvePlan> {
        SolvePlan::new(
            request.width,
            request.height,
            request.kernel,
            request.wraps,
            request.mask.is_some(),
            &self.gpu.limits,
            self.gpu.memory == crate::vk::MemoryPath::Staging,
        )
    }

    /// The height whose bake with `request`'s kernel, scale and edge rules is closest in least
    /// squares to its slopes, solved on the device (see `math::integrate`).
    ///
    /// ```
    /// use bumpbake::bake::HeightRequest;
    /// use bumpbake::{Baker, BakerOptions, Error, Kernel, Scale, Wrap};
    ///
    /// # let mut baker = match Baker::new(&BakerOptions::default()) {
    /// #     Ok(b) => b,
    /// #     Err(e @ (Error::NoLoader(_) | Error::NoDevice(_))) if std::env::var_os("CI").is_none() => {
    /// #         eprintln!("*** SKIPPED: no Vulkan device here ({e})");
    /// #         return Ok(());
    /// #     }
    /// #     Err(e) => return Err(e),
    /// # };
    /// # /*
    /// let mut baker = Baker::new(&BakerOptions::default())?;
    /// # */
    /// // A ramp rising to the right by half a unit a texel, as the bake's slopes have it: B_u = 0.5,
    /// // and half that in the edge columns, where the clamp reads the edge texel twice.
    /// let slopes: Vec<[f32; 2]> = (0..32 * 16).map(|i| [if i % 32 == 0 || i % 32 == 31 { 0.25 } else { 0.5 }, 0.0]).collect();
    /// let request = HeightRequest::new(32, 16, &slopes, Kernel::Sobel, Scale::strength(1.0), [Wrap::Clamp; 2]);
    /// let heights = baker.integrate(&request)?;
    /// // The ramp: each texel is half a unit above the one to its left, to 1 % near the edges
    /// // (where the Nyquist terms see the clamped edge's reflection: `math::integrate`) and to
    /// // 0.1 % in the middle.
    /// let row = &heights.texels[8 * 32..9 * 32];
    /// assert!(row.windows(2).all(|p| (p[1] - p[0] - 0.5).abs() < 5e-3));
    /// assert!((row[16] - row[15] - 0.5).abs() < 5e-4);
    /// # Ok::<(), bumpbake::Error>(())
    /// ```
    pub fn integrate(&mut self, request: &HeightRequest<'_>) -> Result<Heights> {
        let plan = self.plan_height(request)?;
        let n = request.width as usize * request.height as usize;
        let given = if request.rows.is_some() && request.slopes.is_empty() { n } else { request.slopes.len() };
        if given != n || request.mask.is_some_and(|m| m.len() != n) {
            return Err(crate::error::Error::Usage(format!(
                "{} slopes and {} mask texels for a {}x{} map",
                request.slopes.len(),
                request.mask.map_or(n, |m| m.len()),
                request.width,
                request.height
            )));
        }
        // The targets B/S (math::integrate::targets), straight to f32: no f64 copy of the map.
        let (sx, sy) = (request.scale.x, request.scale.y);
        let w = request.width as usize;
        let mut targets = |r: u32, row: &mut [[f32; 2]]| -> Result<()> {
            match request.rows {
                Some(rows) if request.slopes.is_empty() => rows(r, row)?,
                _ => row.copy_from_slice(&request.slopes[r as usize * w..(r as usize + 1) * w]),
            }
            for t in row.iter_mut() {
                *t = [(t[0] as f64 / sx) as f32, (t[1] as f64 / sy) as f32];
            }
            Ok(())
        };
        let solution = match plan.method {
            Method::Fourier | Method::Cosine => crate::bake::integrate::fourier::solve(&mut self.gpu, &plan, &mut targets)?,
            Method::Multigrid => {
                let (mut tx, mut ty) = (Vec::with_capacity(n), Vec::with_capacity(n));
                let mut row = vec![[0.0f32; 2]; w];
                for r in 0..request.height {
                    targets(r, &mut row)?;
                    tx.extend(row.iter().map(|t| t[0]));
                    ty.extend(row.iter().map(|t| t[1]));
                }
                crate::bake::integrate::run::solve(&mut self.gpu, &plan, [&tx, &ty], request.mask, request.tolerance, request.max_iterations)?
            }
        };
        let (w, h) = (request.width as usize, request.height as usize);
        let islands = crate::math::integrate::islands(w, h, request.wraps, request.mask);
        let mut texels = solution.heights;
        let range = crate::math::integrate::shift_islands(&mut texels, &islands);
        Ok(Heights {
            width: request.width,
            height: request.height,
            texels,
            range,
            solver: plan.method.name(),
            iterations: solution.iterations,
            relative_residual: solution.relative_residual,
            gpu: solution.gpu,
            setup: solution.setup,
            solve: solution.solve,
            device_bytes: plan.bytes(),
            islands,
        })
    }

    /// Gives the baker a progress hook (or takes it back with `None`): the passes tell it how far
    /// they have come, and it may stop them ([`Progress`](crate::bake::Progress)).
    pub fn set_progress(&mut self, hook: Option<crate::bake::Progress>) {
        self.gpu.progress = hook;
    }

    /// Plans and runs the plain bake of `field` ([`Request::new`]), keeping the results in
    /// memory.
    pub fn bake(&mut self, field: &HeightField, settings: &BakeSettings, outputs: Outputs) -> Result<Baked> {
        self.bake_request(field, Request::new(field, *settings, outputs))
    }

    /// Plans and runs `request` on `field`, keeping the results in memory: one call for a bake
    /// with layers, a mip chain and its roughness.
    pub fn bake_request(&mut self, field: &HeightField, request: Request<'_>) -> Result<Baked> {
        let plan = self.plan(&request)?;
        self.run(field, &plan, request)
    }

    /// Runs a plan [`Baker::plan`] made of `request` on `field`, keeping the whole result in
    /// memory.
    pub fn run(&mut self, field: &HeightField, plan: &BakePlan, request: Request<'_>) -> Result<Baked> {
        BandPipeline { gpu: &mut self.gpu }.collect(field, plan, request.roughness, request.layers)
    }

    /// Runs a plan [`Baker::plan`] made of `request` on `source`, band by band, handing every
    /// band of results to each sink (`bake/bands/`). Returns the stage times; the sinks' own
    /// results stay with them.
    pub fn stream(
        &mut self,
        source: &mut dyn HeightRows,
        plan: &BakePlan,
        request: Request<'_>,
        sinks: Vec<BandSink<'_>>,
    ) -> Result<BakeStats> {
        BandPipeline { gpu: &mut self.gpu }.run(source, plan, sinks, request.roughness, request.layers)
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

    /// Bakes `field` through `mesh`'s UV layout and frames (`bake/mesh/`), with `layers` added
    /// to the core bake's slopes (their scales in its units, [`MeshJob::layer_scale`]).
    pub fn bake_mesh(
        &mut self,
        field: &HeightField,
        settings: &BakeSettings,
        mesh: &Mesh,
        job: &MeshJob,
        layers: &[LayerInput],
    ) -> Result<MeshBaked> {
        MeshPasses { gpu: &mut self.gpu }.bake(field, settings, mesh, job, layers)
    }

    /// Bakes the normals of `high` into `low`'s UV layout at `width`×`height` by ray queries
    /// (`bake/transfer/`; `math::mesh::transfer` has the definitions), rays from `cage` where given;
    /// with `sees`, low triangle t sees only high part `sees[t]` (name matching).
    /// A device without ray queries is an [`crate::Error::NoDevice`] naming the ones with them.
    #[allow(clippy::too_many_arguments)]
    pub fn transfer(
        &mut self,
        width: u32,
        height: u32,
        low: &Mesh,
        cage: Option<&Mesh>,
        high: &crate::math::mesh::transfer::HighMesh,
        sees: Option<&[u32]>,
        job: &crate::bake::TransferJob,
    ) -> Result<crate::bake::Transferred> {
        self.transfer_carried(width, height, low, cage, high, sees, job, &crate::bake::Carried::default())
    }

    /// [`Baker::transfer`], reading `carried` off the high mesh at the hits too: its colours,
    /// textures, curvature and IDs (`Transferred::carried`).
    #[allow(clippy::too_many_arguments)]
    pub fn transfer_carried(
        &mut self,
        width: u32,
        height: u32,
        low: &Mesh,
        cage: Option<&Mesh>,
        high: &crate::math::mesh::transfer::HighMesh,
        sees: Option<&[u32]>,
        job: &crate::bake::TransferJob,
        carried: &crate::bake::Carried,
    ) -> Result<crate::bake::Transferred> {
        crate::bake::transfer::TransferPass { gpu: &mut self.gpu }.run(width, height, low, cage, high, sees, job, carried)
    }

    /// The benchmark's floor of a transfer's rays (`bake/transfer/probe.rs`): `rays` (origin
    /// and length, direction and 0) cast at `high` by a shader that does nothing else,
    /// `repeats` times: each run's GPU time and how many hit.
    #[cfg(feature = "bench")]
    pub fn probe_rays(
        &mut self,
        high: &crate::math::mesh::transfer::HighMesh,
        rays: &[[f32; 8]],
        repeats: usize,
    ) -> Result<(Vec<Option<std::time::Duration>>, u64)> {
        crate::bake::transfer::RayProbe { gpu: &mut self.gpu }.run(high, rays, repeats)
    }

    /// The ambient occlusion of `field` baked with `settings` (`bake/surface/`;
    /// `math::ao` has the definition), a tangent-space bake without a texture transform.
    pub fn ao(&mut self, field: &HeightField, settings: &BakeSettings, s: &AoSettings) -> Result<Timed> {
        SurfacePasses { gpu: &mut self.gpu }.ao(field, settings, s)
    }

    /// The mean curvature of the surface whose tangent-space `normals` these are, as a bake with
    /// `settings` made them (its green, edge rules and texel shape; `math::curvature`).
    pub fn curvature(&mut self, normals: &NormalMap, settings: &BakeSettings, s: &CurvatureSettings) -> Result<Timed> {
        crate::bake::surface::check_settings(settings)?;
        let (_, aspect) = crate::math::ao::geometry(settings);
        let wraps = crate::math::curvature::wraps(settings);
        SurfacePasses { gpu: &mut self.gpu }.curvature(normals, settings.green, aspect, wraps, s)
    }

    /// Renders a lit preview of `normals` (`bake/preview/`; `math::shading` has the model).
    pub fn preview(&mut self, normals: &NormalMap, s: &PreviewSettings) -> Result<Preview> {
        Previews { gpu: &mut self.gpu }.render(normals, s)
    }

    /// Renders `mesh` lit by `normals` (object space, or tangent space carried by the mesh's
    /// frames, `baked.green` applied), `s.size` pixels square, seen as `view` says; the map is
    /// sampled with `baked`'s edge rules (`bake/preview/mesh.rs`).
    pub fn preview_mesh(
        &mut self,
        mesh: &Mesh,
        normals: &NormalMap,
        object_space: bool,
        baked: &BakeSettings,
        s: &PreviewSettings,
        view: &MeshView,
    ) -> Result<Preview> {
        MeshPreview { gpu: &mut self.gpu }.render(mesh, normals, None, object_space, baked, s, view)
    }

    /// [`Baker::preview_mesh`] with the surface's colour from `albedo` (linear RGBA, a texel of
    /// the map each: a transfer's albedo or vertex colours) instead of `s`'s.
    #[allow(clippy::too_many_arguments)]
    pub fn preview_mesh_coloured(
        &mut self,
        mesh: &Mesh,
        normals: &NormalMap,
        albedo: &[[f32; 4]],
        object_space: bool,
        baked: &BakeSettings,
        s: &PreviewSettings,
        view: &MeshView,
    ) -> Result<Preview> {
        MeshPreview { gpu: &mut self.gpu }.render(mesh, normals, Some(albedo), object_space, baked, s, view)
    }

    /// Times the bake and copy shaders on one `width` × `height` tile, `repeats` times each,
    /// in shader shape `shape` (`bake/device/probe.rs`); `None` without timestamp support.
    #[cfg(feature = "bench")]
    pub fn probe_roofline(
        &mut self,
        width: u32,
        height: u32,
        shape: Shape,
        repeats: usize,
    ) -> Result<Option<crate::bake::device::probe::Roofline>> {
        crate::bake::device::probe::Probe { gpu: &mut self.gpu }.roofline(width, height, shape, repeats)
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
