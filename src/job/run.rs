//! Running a job: [`open`] reads its input as its plan needs, [`run_job`] bakes it on a
//! [`Baker`] and writes every output atomically: each into a temporary file, all renamed only
//! when every one succeeded (and the validation layer, where on, said nothing), so a failure
//! leaves no output changed. `bake`, `batch` and `bench` all run jobs through here.

use super::plan::JobPlan;
use super::resolve::Job;
use crate::bake::{file_sinks, Baker, Band, BandNormals, BandSink, BufferPlan, MeshBaked, MeshTimes};
use crate::error::{Error, Result};
use crate::field::{HeightField, NormalMap, MAX_TEXELS};
use crate::io::{self, AtomicFile, Content, HeightRows, LoadedMesh};
use crate::BakeStats;
use std::borrow::Cow;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Maps up to this many texels (4096²) may be read whole ahead of their bake ([`open`]'s
/// `read_ahead`), so that a batch decodes the next map while the device bakes this one; larger
/// ones stream from file to file.
pub const READ_AHEAD_TEXELS: u64 = 1 << 24;

/// A job's input, opened.
pub enum Opened {
    /// Height rows: streamed from the file, or already in memory.
    Rows(Box<dyn HeightRows>),
    /// A mesh job's map, whole, and its mesh.
    Mesh(HeightField, Box<LoadedMesh>),
}

/// Opens `job`'s input as `plan` needs it: whole for a mesh or a preview, else as rows. With
/// `read_ahead`, a map within [`READ_AHEAD_TEXELS`] is decoded whole now.
pub fn open(job: &Job, plan: &JobPlan, read_ahead: bool) -> Result<Opened> {
    let mut rows = io::open_rows(&job.input, &job.decode, job.replace_nonfinite)?;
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
        return Ok(Opened::Mesh(whole(&mut rows, "a mesh job")?, Box::new(loaded)));
    }
    if plan.whole || (read_ahead && rows.streamed() && texels <= READ_AHEAD_TEXELS) {
        let field = whole(&mut rows, "a job with a preview")?;
        return Ok(Opened::Rows(Box::new(io::FieldRows::new(Cow::Owned(field)))));
    }
    Ok(Opened::Rows(rows))
}

/// What running a job did.
#[derive(Debug, Clone, Default)]
pub struct JobRun {
    /// Map width.
    pub width: u32,
    /// Map height.
    pub height: u32,
    /// Whether the input streamed from its file (else it was held whole).
    pub streamed: bool,
    /// Core-bake dispatches.
    pub tiles: usize,
    /// The core bake's buffers (one set per submission slot), as its tile plan sized them.
    pub buffers: Vec<BufferPlan>,
    /// The core bake's stage times.
    pub stats: BakeStats,
    /// The mesh passes, for a mesh job.
    pub mesh: Option<MeshRun>,
    /// NaN/±Inf heights replaced by `--replace-nonfinite`.
    pub replaced: usize,
    /// What went right but deserves a look (dropped triangles, overlapping islands).
    pub warnings: Vec<String>,
    /// The preview's render time.
    pub preview: Duration,
    /// Encoding that did not overlap the bake.
    pub encode: Duration,
}

impl JobRun {
    /// GPU time of the job's passes, where the device has timestamps.
    pub fn gpu(&self) -> Option<Duration> {
        match &self.mesh {
            Some(m) => m.times.raster_gpu.zip(m.times.padding_gpu).map(|(a, b)| a + b),
            None => self.stats.dispatch_gpu,
        }
    }
}

/// A mesh job's passes.
#[derive(Debug, Clone, Default)]
pub struct MeshRun {
    /// Triangles baked.
    pub triangles: usize,
    /// Whether the tangents were generated (MikkTSpace).
    pub generated_tangents: bool,
    /// Texels covered by the mesh.
    pub covered: u64,
    /// Texels filled by padding.
    pub padded: u64,
    /// Stage times.
    pub times: MeshTimes,
}

/// Bakes `job` from its opened input on `baker` and writes every output atomically.
pub fn run_job(baker: &mut Baker, job: &Job, plan: &JobPlan, opened: Opened) -> Result<JobRun> {
    let messages_before = baker.validation_messages().len();
    let mut files = Vec::new();
    for o in &job.outputs {
        files.push(AtomicFile::create(&o.path)?);
    }
    let run = match opened {
        Opened::Rows(mut rows) => bake_rows(baker, job, plan, rows.as_mut(), &mut files)?,
        Opened::Mesh(field, mesh) => bake_mesh(baker, job, plan, &field, &mesh, &mut files)?,
    };
    let messages = baker.validation_messages();
    if messages.len() > messages_before {
        return Err(Error::Validation { count: messages.len() - messages_before });
    }
    for file in files {
        file.commit()?;
    }
    Ok(run)
}

/// The core bake streamed into the files' encoders, collecting the normals too for a preview.
fn bake_rows(baker: &mut Baker, job: &Job, plan: &JobPlan, rows: &mut dyn HeightRows, files: &mut [AtomicFile]) -> Result<JobRun> {
    let (width, height) = (rows.width(), rows.height());
    let bake_plan = plan.bake_plan(baker, width, height)?;
    let (streams, preview_file): (Vec<_>, Vec<_>) = files.iter_mut().zip(&job.outputs).partition(|(_, o)| o.content.streams());
    let mut collected: Option<Vec<[f32; 3]>> = job.preview.map(|_| Vec::new());
    let stats = {
        let mut sinks = file_sinks(streams.into_iter().map(|(f, o)| (f, o.content)), width, height, &job.encode);
        if let Some(out) = collected.as_mut() {
            sinks.push(Box::new(move |bands: &mut dyn Iterator<Item = Arc<Band>>| {
                bands.for_each(|b| out.extend(BandNormals(b).as_ref().chunks_exact(3).map(|c| [c[0], c[1], c[2]])));
                Ok(())
            }) as BandSink<'_>);
        }
        baker.stream(rows, &bake_plan, sinks)?
    };
    let mut run = JobRun {
        width,
        height,
        streamed: rows.streamed(),
        tiles: stats.tiles,
        buffers: bake_plan.buffers.clone(),
        stats,
        replaced: rows.replaced(),
        encode: stats.encode_tail,
        ..Default::default()
    };
    if let (Some(settings), Some(texels), Some((file, _))) = (&job.preview, collected, preview_file.into_iter().next()) {
        let t = Instant::now();
        let image = baker.preview(&NormalMap { width, height, texels }, settings)?;
        io::write_rgba_png(file, image.width, image.height, &image.pixels)?;
        run.preview = t.elapsed();
    }
    if run.replaced > 0 {
        let value = job.replace_nonfinite.unwrap_or_default();
        run.warnings.push(format!("replaced {} NaN/Inf height(s) with {value}", run.replaced));
    }
    Ok(run)
}

/// The core bake and the mesh passes, written whole, then the mesh's preview.
fn bake_mesh(
    baker: &mut Baker,
    job: &Job,
    plan: &JobPlan,
    field: &HeightField,
    loaded: &LoadedMesh,
    files: &mut [AtomicFile],
) -> Result<JobRun> {
    let m = job.mesh.as_ref().ok_or_else(|| Error::Internal("a mesh input for a job without a mesh".into()))?;
    let baked = baker.bake_mesh(field, &plan.core, &loaded.mesh, &m.job)?;
    let t = Instant::now();
    for (file, o) in files.iter_mut().zip(&job.outputs) {
        if let Some(format) = o.content.normal_format() {
            io::write_normals(file, &baked.normals, format, &job.encode)?;
        }
    }
    let encode = t.elapsed();
    let t = Instant::now();
    if let (Some(settings), Some(file)) = (&job.preview, files.iter_mut().zip(&job.outputs).find(|(_, o)| o.content == Content::Preview)) {
        let image = baker.preview_mesh(&loaded.mesh, &baked.normals, m.job.object_space, &plan.core, settings, &m.view)?;
        io::write_rgba_png(file.0, image.width, image.height, &image.pixels)?;
    }
    Ok(JobRun {
        width: field.width(),
        height: field.height(),
        streamed: false,
        tiles: 1,
        warnings: mesh_warnings(&m.name, loaded, &baked),
        mesh: Some(MeshRun {
            triangles: loaded.mesh.triangles(),
            generated_tangents: loaded.generated_tangents,
            covered: baked.covered,
            padded: baked.padded,
            times: baked.times,
        }),
        preview: t.elapsed(),
        encode,
        ..Default::default()
    })
}

/// What a mesh job warns about: dropped triangles and primitives, overlapping islands, a map no
/// triangle covers.
fn mesh_warnings(name: &str, loaded: &LoadedMesh, m: &MeshBaked) -> Vec<String> {
    let mut w = Vec::new();
    if loaded.degenerate > 0 {
        w.push(format!("{name}: skipped {} degenerate triangle(s) (no area in space or in UV space)", loaded.degenerate));
    }
    if loaded.skipped_primitives > 0 {
        w.push(format!("{name}: skipped {} primitive(s) that are not triangles", loaded.skipped_primitives));
    }
    if m.covered == 0 {
        w.push(format!("{name}: no triangle covers a texel of the map (UVs outside [0, 1] need --wrap repeat)"));
    }
    if m.overlap_texels > 0 {
        w.push(format!(
            "{name}: UV islands overlap: {} texel(s) are covered by more than one triangle ({} triangle(s) lose texels); each such texel takes the first triangle in the file",
            m.overlap_texels, m.overlapping_triangles
        ));
    }
    w
}
