//! Running a job: [`open`] reads its input as its plan needs, [`run_job`] bakes it on a
//! [`Baker`] and writes every output atomically: each into a temporary file, all renamed only
//! when every one succeeded (and the validation layer, where on, said nothing), so a failure
//! leaves no output changed. `bake`, `batch` and `bench` all run jobs through here.

use super::mips;
use super::pack::{self, PackInputs, PackLevel};
use super::plan::JobPlan;
use super::maps::{JobRun, Maps, MeshRun};
use super::resolve::Job;
use crate::bake::{file_sinks, Baker, LayerInput, MipPiece, MipPlan, Packing, Preview};
use crate::error::{Error, Result};
use crate::io::{self, AtomicFile, Content, HeightRows, LoadedMesh};
use crate::vocab::{Derivatives, GrayMap, HeightField, NormalMap, MAX_TEXELS};
use std::time::{Duration, Instant};

/// Maps up to this many texels (4096²) may be read whole ahead of their bake ([`open`]'s
/// `read_ahead`), so that a batch decodes the next map while the device bakes this one; larger
/// ones stream from file to file.
pub const READ_AHEAD_TEXELS: u64 = 1 << 24;

/// A job's input, opened, and its layers read.
pub struct Opened {
    input: Input,
    layers: Vec<LayerInput>,
    /// Each pack's file channels, one per channel (`None` where it reads no file).
    pack_files: Vec<Vec<Option<HeightField>>>,
}

/// The height map, opened.
enum Input {
    /// Height rows: streamed from the file, or served from a whole decode where the format
    /// cannot stream (JPEG, TIFF, interlaced PNG, tiled EXR).
    Rows(Box<dyn HeightRows>),
    /// The map decoded whole, with the NaN/±Inf heights replaced while decoding.
    Whole(HeightField, usize),
    /// A mesh job's map, whole (with its count of replaced heights), and its mesh.
    Mesh(HeightField, usize, Box<LoadedMesh>),
}

/// Opens `job`'s input as `plan` needs it: whole for a mesh or a preview, else as rows. With
/// `read_ahead`, a map within `READ_AHEAD_TEXELS` texels is decoded whole now. Its layers are read
/// whole first (their masks must have the input's size).
pub fn open(job: &Job, plan: &JobPlan, read_ahead: bool) -> Result<Opened> {
    let rows = io::open_rows(&job.input, &job.decode, job.replace_nonfinite)?;
    let layers = super::layers::load_layers(&job.layers, rows.width(), rows.height(), job.replace_nonfinite)?;
    let pack_files = pack::load_pack_files(job, rows.width(), rows.height())?;
    let input = open_input(job, plan, read_ahead, rows)?;
    Ok(Opened { input, layers, pack_files })
}

/// Opens `job` on a map already in memory (a program's array), as [`open`] opens its file: the
/// job's layers and pack files are read, and NaN/±Inf heights are replaced where the job says so
/// (else the bake refuses them, as it refuses a file's). A mesh job reads its mesh.
pub fn open_field(job: &Job, mut field: HeightField) -> Result<Opened> {
    let (w, h) = (field.width(), field.height());
    let layers = super::layers::load_layers(&job.layers, w, h, job.replace_nonfinite)?;
    let pack_files = pack::load_pack_files(job, w, h)?;
    let replaced = job.replace_nonfinite.map_or(0, |v| field.replace_nonfinite(v));
    let input = match &job.mesh {
        Some(mesh) => Input::Mesh(field, replaced, Box::new(io::load_mesh(&mesh.path)?)),
        None => Input::Whole(field, replaced),
    };
    Ok(Opened { input, layers, pack_files })
}

fn open_input(job: &Job, plan: &JobPlan, read_ahead: bool, mut rows: Box<dyn HeightRows>) -> Result<Input> {
    let texels = rows.width() as u64 * rows.height() as u64;
    let whole = |rows: &mut Box<dyn HeightRows>, what: &str| -> Result<HeightField> {
        match rows.take_field() {
            Some(field) => Ok(field),
            None if texels > MAX_TEXELS => Err(Error::TooLarge {
                width: rows.width() as u64,
                height: rows.height() as u64,
                limit: format!("what {what} holds in memory ({MAX_TEXELS} texels)"),
            }),
            None => io::read_all(rows.as_mut()),
        }
    };
    if let Some(mesh) = &job.mesh {
        let loaded = io::load_mesh(&mesh.path)?;
        let field = whole(&mut rows, "a mesh job")?;
        return Ok(Input::Mesh(field, rows.replaced(), Box::new(loaded)));
    }
    if plan.whole || (read_ahead && texels <= READ_AHEAD_TEXELS) {
        let field = whole(&mut rows, "a job held whole")?;
        return Ok(Input::Whole(field, rows.replaced()));
    }
    Ok(Input::Rows(rows))
}

/// Bakes `job` from its opened input on `baker` and writes every output atomically.
pub fn run_job(baker: &mut Baker, job: &Job, plan: &JobPlan, opened: Opened) -> Result<JobRun> {
    bake_job(baker, job, plan, opened)?.finish()
}

/// A job whose device work is done: its files, the bands already encoded into them, and the
/// results held in memory that [`BakedJob::finish`] encodes. A batch finishes one job on its
/// encoder thread while the device bakes the next.
pub struct BakedJob<'j> {
    job: &'j Job,
    files: Vec<AtomicFile>,
    /// Whether the band encoders wrote the files as the bake went (else [`BakedJob::finish`]
    /// creates and encodes them from memory).
    streamed: bool,
    run: JobRun,
    normals: Option<NormalMap>,
    derivatives: Option<Derivatives>,
    preview: Option<Preview>,
    ao: Option<GrayMap>,
    curvature: Option<GrayMap>,
    /// Each pack's levels, in the order of their outputs.
    packs: Vec<Vec<PackLevel>>,
    /// The chained outputs' plan and the pieces the device encoded (held in memory).
    mips: Option<(MipPlan, Vec<MipPiece>)>,
}

/// The device half of [`run_job`]: the job bakes, and the validation layer must have said
/// nothing. A streamed bake creates its temporary files first (its encoders write them as the
/// bands arrive); a bake held in memory creates them in [`BakedJob::finish`], so that no
/// temporary waits for the device.
pub fn bake_job<'j>(baker: &mut Baker, job: &'j Job, plan: &JobPlan, opened: Opened) -> Result<BakedJob<'j>> {
    let mut baked = BakedJob {
        job,
        files: Vec::new(),
        streamed: false,
        run: JobRun::default(),
        normals: None,
        derivatives: None,
        preview: None,
        ao: None,
        curvature: None,
        packs: Vec::new(),
        mips: None,
    };
    let layers = &opened.layers;
    match opened.input {
        Input::Rows(mut rows) => {
            baked.files = create_files(job)?;
            baked.run = bake_rows(baker, job, plan, rows.as_mut(), &mut baked.files, layers)?;
            baked.streamed = true;
        }
        Input::Whole(field, replaced) => {
            bake_whole(baker, plan, &field, replaced, &mut baked, layers)?;
            let maps = PackInputs {
                size: (field.width(), field.height()),
                heights: Some(&field),
                thickness: None,
                ao: baked.ao.as_ref(),
                curvature: baked.curvature.as_ref(),
                roughness: None,
            };
            baked.packs = pack::make_packs(job, maps, baked.mips.as_ref(), &opened.pack_files)?;
        }
        Input::Mesh(field, replaced, mesh) => {
            bake_mesh(baker, plan, &field, &mesh, &mut baked, layers)?;
            baked.run.replaced = replaced;
        }
    }
    if baked.run.replaced > 0 {
        let value = job.replace_nonfinite.unwrap_or_default();
        baked.run.warnings.push(format!("replaced {} NaN/Inf height(s) with {value}", baked.run.replaced));
    }
    let messages = baker.validation_messages();
    if !messages.is_empty() {
        return Err(Error::Validation { count: messages.len() });
    }
    Ok(baked)
}

impl<'j> BakedJob<'j> {
    /// The files of `job` from maps made elsewhere (a transfer's normals, its chain and
    /// preview), to be written by [`BakedJob::finish`] as a mesh bake's are.
    pub(super) fn held(
        job: &'j Job,
        normals: NormalMap,
        preview: Option<Preview>,
        mips: Option<(MipPlan, Vec<MipPiece>)>,
    ) -> BakedJob<'j> {
        let run = JobRun { width: normals.width, height: normals.height, tiles: 1, ..JobRun::default() };
        BakedJob {
            job,
            files: Vec::new(),
            streamed: false,
            run,
            normals: Some(normals),
            derivatives: None,
            preview,
            ao: None,
            curvature: None,
            packs: Vec::new(),
            mips,
        }
    }

    /// Makes the packs of a job [`held`](BakedJob::held) from the maps beside its normals (a
    /// transfer's AO and thickness) and the packs' file channels.
    pub(super) fn pack_held(&mut self, maps: PackInputs<'_>, files: &[Vec<Option<HeightField>>]) -> Result<()> {
        self.packs = pack::make_packs(self.job, maps, self.mips.as_ref(), files)?;
        Ok(())
    }
}

impl BakedJob<'_> {
    /// What the device work did (the encode time is added by [`BakedJob::finish`]).
    pub fn run(&self) -> &JobRun {
        &self.run
    }

    /// The maps the bake held in memory, for a program that wants arrays, not files (a job
    /// [`open_field`] opened; a streamed bake holds none). Nothing is written.
    pub fn into_maps(self) -> Maps {
        Maps {
            normals: self.normals,
            derivatives: self.derivatives,
            ao: self.ao,
            curvature: self.curvature,
            mips: self.mips,
            misses: None,
            heights: None,
            positions: None,
            thickness: None,
            bent_normals: None,
            carried: Vec::new(),
            run: self.run,
        }
    }

    /// Encodes what the bake held in memory into its files, then renames them all.
    pub fn finish(mut self) -> Result<JobRun> {
        let t = Instant::now();
        let missing = |name: &str| Error::Internal(format!("{name}: the bake produced no data for it"));
        // Streamed bakes wrote their files band by band already.
        if !self.streamed {
            self.files = create_files(self.job)?;
        }
        let held: Vec<_> = if self.streamed { Vec::new() } else { self.files.iter_mut().zip(&self.job.outputs).collect() };
        let mut encode = 0;
        let mut packs = self.packs.iter();
        let size = (self.run.width, self.run.height);
        for (file, o) in held {
            if o.content.chained() {
                let (plan, pieces) = self.mips.as_ref().ok_or_else(|| missing(&o.name))?;
                let e = encode;
                encode += 1;
                let mine = pieces.iter().filter(|p| p.encode == e).cloned();
                mips::write_chained(file, self.job, o.content, &plan.encodes[e], size, mine)?;
                continue;
            }
            match o.content {
                Content::NormalExr | Content::NormalPng => {
                    let format = o.content.normal_format().ok_or_else(|| missing(&o.name))?;
                    io::write_normals(file, self.normals.as_ref().ok_or_else(|| missing(&o.name))?, format, &self.job.encode)?
                }
                Content::Derivatives => {
                    io::write_derivatives(file, self.derivatives.as_ref().ok_or_else(|| missing(&o.name))?, self.job.encode.compression)?
                }
                Content::Preview => {
                    let image = self.preview.as_ref().ok_or_else(|| missing(&o.name))?;
                    io::write_rgba_png(file, image.width, image.height, &image.pixels)?;
                }
                Content::PackPng | Content::PackExr | Content::PackDds | Content::PackKtx2 => {
                    let levels = packs.next().ok_or_else(|| missing(&o.name))?;
                    let channels = levels.first().map_or(3, |(w, h, v)| v.len() / (*w as usize * *h as usize).max(1));
                    match o.content {
                        Content::PackPng => pack::write_pack_png(file, &levels[0], channels, self.job.encode.bits)?,
                        Content::PackExr => pack::write_pack_exr(file, &levels[0], channels, self.job.encode.compression)?,
                        _ => {
                            let container = if o.content == Content::PackDds { io::Container::Dds } else { io::Container::Ktx2 };
                            let zstd = self.job.texture.as_ref().and_then(|t| t.zstd);
                            pack::write_pack_texture(file, levels, channels, container, zstd)?
                        }
                    }
                }
                Content::AoExr | Content::AoPng | Content::CurvatureExr | Content::CurvaturePng => {
                    let ao = matches!(o.content, Content::AoExr | Content::AoPng);
                    let map = if ao { &self.ao } else { &self.curvature }.as_ref().ok_or_else(|| missing(&o.name))?;
                    io::write_gray(file, map, o.content, self.job.encode.compression, self.job.encode.bits)?
                }
                _ => return Err(Error::Internal(format!("{}: no encoder for it", o.name))),
            }
        }
        self.run.encode += t.elapsed();
        for file in self.files {
            file.commit()?;
        }
        Ok(self.run)
    }
}

/// A temporary file for each output (renamed over it by [`AtomicFile::commit`]).
fn create_files(job: &Job) -> Result<Vec<AtomicFile>> {
    job.outputs.iter().map(|o| AtomicFile::create(&o.path)).collect()
}

/// The core bake streamed into the files' encoders, band by band.
fn bake_rows(
    baker: &mut Baker,
    job: &Job,
    plan: &JobPlan,
    rows: &mut dyn HeightRows,
    files: &mut [AtomicFile],
    layers: &[LayerInput],
) -> Result<JobRun> {
    let (width, height) = (rows.width(), rows.height());
    let request = plan.request(job, (width, height), layers, plan.packing, false)?;
    let bake_plan = baker.plan(&request)?;
    let (chained, by_rows): (Vec<_>, Vec<_>) = files.iter_mut().zip(job.outputs.iter().map(|o| o.content)).partition(|(_, c)| c.chained());
    let mut sinks = file_sinks(by_rows, width, height, &job.encode);
    if let Some(chain) = bake_plan.mips.as_ref() {
        sinks.extend(mips::chained_sinks(chained, job, &chain.plan, (width, height)));
    }
    let stats = baker.stream(rows, &bake_plan, request, sinks)?;
    Ok(JobRun {
        width,
        height,
        streamed: rows.streamed(),
        tiles: stats.tiles,
        buffers: bake_plan.buffers.clone(),
        stats,
        replaced: rows.replaced(),
        encode: stats.encode_tail,
        ..Default::default()
    })
}

/// The core bake of a map held whole, its results kept for [`BakedJob::finish`], with the
/// preview rendered from them. The normals stay floats here, whatever the plan packs for a
/// streamed bake: the encoders write the same bytes from either (tested).
fn bake_whole(
    baker: &mut Baker,
    plan: &JobPlan,
    field: &HeightField,
    replaced: usize,
    baked: &mut BakedJob<'_>,
    layers: &[LayerInput],
) -> Result<()> {
    let (width, height) = (field.width(), field.height());
    let request = plan.request(baked.job, (width, height), layers, Packing::F32, true)?;
    let chain = request.mips.clone();
    let bake_plan = baker.plan(&request)?;
    let mut results = baker.run(field, &bake_plan, request)?;
    baked.mips = chain.map(|c| (c, std::mem::take(&mut results.mips)));
    let t = Instant::now();
    if let (Some(settings), Some(normals)) = (&baked.job.preview, &results.normals) {
        baked.preview = Some(baker.preview(normals, settings)?);
    }
    let preview = t.elapsed();
    let t = Instant::now();
    let mut gpu = Some(Duration::ZERO);
    if let Some(s) = &baked.job.ao {
        let ao = baker.ao(field, &plan.core, s)?;
        gpu = gpu.zip(ao.gpu).map(|(a, b)| a + b);
        baked.ao = Some(ao.map);
    }
    if let Some(s) = &baked.job.curvature {
        let normals = results.normals.as_ref().ok_or_else(|| Error::Internal("curvature without the bake's normals".into()))?;
        let c = baker.curvature(normals, &plan.core, s)?;
        gpu = gpu.zip(c.gpu).map(|(a, b)| a + b);
        baked.curvature = Some(c.map);
    }
    baked.run = JobRun {
        width,
        height,
        tiles: results.stats.tiles,
        buffers: bake_plan.buffers.clone(),
        stats: results.stats,
        replaced,
        preview,
        surface_maps: t.elapsed(),
        surface_maps_gpu: gpu.filter(|_| baked.job.ao.is_some() || baked.job.curvature.is_some()),
        ..Default::default()
    };
    (baked.normals, baked.derivatives) = (results.normals, results.derivatives);
    Ok(())
}

/// The core bake and the mesh passes, held whole, and the mesh's preview.
fn bake_mesh(
    baker: &mut Baker,
    plan: &JobPlan,
    field: &HeightField,
    loaded: &LoadedMesh,
    baked: &mut BakedJob<'_>,
    layers: &[LayerInput],
) -> Result<()> {
    let job = baked.job;
    let m = job.mesh.as_ref().ok_or_else(|| Error::Internal("a mesh input for a job without a mesh".into()))?;
    let result = baker.bake_mesh(field, &plan.core, &loaded.mesh, &m.job, layers)?;
    if let Some(chain) = mips::mip_plan(job, field.width(), field.height()) {
        let rough_in = mips::open_rough_in(job, field.width(), field.height())?;
        let pieces = baker.mips_of_map(&result.normals, chain.clone(), rough_in)?;
        baked.mips = Some((chain, pieces));
    }
    let t = Instant::now();
    if let Some(settings) = &job.preview {
        baked.preview = Some(baker.preview_mesh(&loaded.mesh, &result.normals, m.job.object_space, &plan.core, settings, &m.view)?);
    }
    baked.run = JobRun {
        width: field.width(),
        height: field.height(),
        tiles: 1,
        warnings: super::mesh_warnings::mesh_warnings(&m.name, loaded, &result),
        mesh: Some(MeshRun {
            triangles: loaded.mesh.triangles(),
            generated_tangents: loaded.generated_tangents,
            covered: result.covered,
            padded: result.padded,
            times: result.times,
        }),
        preview: t.elapsed(),
        ..Default::default()
    };
    baked.normals = Some(result.normals);
    Ok(())
}
