//! [`resolve`]: a [`JobSpec`] and its input become a [`Job`]. Every default and every rule of
//! a bake lives here, once, whichever door the spec came through; an error names the setting
//! the way its user wrote it ([`Origin`]: `--flag` on the command line, `file:line: key` in a
//! scene).

pub use super::settings::origin::Origin;
use super::settings::{JobSpec, LightSpec, ProjectionArg, SpaceArg, SurfaceArg, ViewArg};
use crate::bake::MeshJob;
use crate::error::Result;
use crate::io::texture::{self, MipNormals, TextureFormat, TextureSettings};
use crate::io::{same_file, Content, DecodeOptions, EncodeOptions, Output};
use crate::math::ao::{AoSettings, MAX_DIRECTIONS, MAX_RADIUS};
use crate::math::curvature::CurvatureSettings;
use crate::math::mesh::MeshScale;
use crate::math::mesh::view::{MeshView, Projection};
use crate::math::shading::{PreviewSettings, Space, View};
use crate::vocab::{BakeSettings, Scale, Surface, UvTransform};
use std::path::PathBuf;

/// One bake, resolved: what to read, what to compute, what to write.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// The height map.
    pub input: PathBuf,
    /// How reports name the input.
    pub input_name: String,
    /// The math. For a mesh job, the core bake's (see [`MeshJob::core_scale`]).
    pub settings: BakeSettings,
    /// Decoding.
    pub decode: DecodeOptions,
    /// Replace NaN/±Inf heights with this value instead of refusing the map.
    pub replace_nonfinite: Option<f32>,
    /// How normal maps and derivatives are encoded.
    pub encode: EncodeOptions,
    /// The files, normal maps first in the order given, then derivatives, then the preview.
    pub outputs: Vec<Output>,
    /// The preview's light and view, when a preview is written.
    pub preview: Option<PreviewSettings>,
    /// The mesh the job bakes through, if any.
    pub mesh: Option<JobMesh>,
    /// What its texture outputs (DDS, KTX2, roughness) share, when it has any.
    pub texture: Option<TextureSettings>,
    /// The artist's roughness map, read beside the heights.
    pub roughness_in: Option<PathBuf>,
    /// The layers added to the base's slopes, in order.
    pub layers: Vec<super::layers::JobLayer>,
    /// How the AO is sampled, when it is written (or a pack reads it).
    pub ao: Option<AoSettings>,
    /// How the curvature is written, when it is (or a pack reads it).
    pub curvature: Option<CurvatureSettings>,
    /// The packed textures, in the order of their outputs.
    pub packs: Vec<super::pack::spec::PackSpec>,
}

impl Job {
    /// Whether a pack reads `source` (compared by kind).
    pub fn packs_read(&self, f: impl Fn(&super::pack::spec::PackSource) -> bool) -> bool {
        self.packs.iter().any(|p| p.channels.iter().any(&f))
    }

    /// The levels a pack of `content` holds for a `width` × `height` map: every level of the
    /// chain for a texture, level 0 for PNG and EXR.
    pub fn pack_levels(&self, content: Content, width: u32, height: u32) -> u32 {
        match (content, &self.texture) {
            (Content::PackDds | Content::PackKtx2, Some(t)) => t.levels(width, height),
            (Content::PackDds | Content::PackKtx2, None) => texture::full_chain(width, height),
            _ => 1,
        }
    }
}

/// A job's mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct JobMesh {
    /// The mesh file.
    pub path: PathBuf,
    /// How reports and the cache name it.
    pub name: String,
    /// Scale, padding, space.
    pub job: MeshJob,
    /// The preview's camera.
    pub view: MeshView,
}

impl Job {
    /// Whether it writes an output holding `content`.
    pub fn writes(&self, content: Content) -> bool {
        self.outputs.iter().any(|o| o.content == content)
    }
}

/// Resolves `spec` for the height map `input`: every default applied, every rule checked.
pub fn resolve(spec: &JobSpec, input: PathBuf, input_name: String, origin: &Origin) -> Result<Job> {
    resolve_for(spec, input, input_name, origin, Packs::HeightMap)
}

/// Whose maps a job's packs read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Packs {
    /// The height map's own surface: its AO, curvature and heights (no mesh).
    HeightMap,
    /// A transfer's rays: its AO and thickness (the files of a transfer, `mesh` the low mesh).
    Transfer,
}

/// [`resolve`], its packs read from `packs`' maps.
pub(super) fn resolve_for(spec: &JobSpec, input: PathBuf, input_name: String, origin: &Origin, packs: Packs) -> Result<Job> {
    let outputs = outputs(spec, &input, origin)?;
    let mesh = mesh(spec, origin)?;
    if mesh.is_some() && spec.derivatives.is_some() {
        return Err(origin.err("derivatives", "not available with a mesh (bake without the mesh for them)"));
    }
    let sphere = spec.surface == Some(SurfaceArg::Sphere);
    let scale = match &mesh {
        Some(m) => m.job.core_scale(),
        None => Scale::resolve(spec.strength, spec.texel_size, spec.height_range, sphere)
            .map_err(|(key, message)| origin.err(key.name(), message))?,
    };
    let surface = match spec.surface.unwrap_or(SurfaceArg::Flat) {
        SurfaceArg::Sphere if spec.tangent_s.is_some() || spec.tangent_t.is_some() => {
            return Err(origin.err("tangent_s", "--tangent-s/--tangent-t describe a flat frame, not the sphere"));
        }
        SurfaceArg::Sphere => Surface::Sphere { radius: spec.radius.unwrap_or(1.0) },
        SurfaceArg::Flat => {
            let Surface::Flat { p_s, p_t } = Surface::TANGENT else { unreachable!("the tangent frame is flat") };
            Surface::Flat { p_s: spec.tangent_s.unwrap_or(p_s), p_t: spec.tangent_t.unwrap_or(p_t) }
        }
    };
    let uv = UvTransform::from_given(spec.uv_scale, spec.uv_offset, spec.uv_rotate);
    let wrap = spec.wrap.unwrap_or(uv.default_wrap());
    let settings = BakeSettings {
        kernel: spec.kernel.unwrap_or_default(),
        wrap_u: spec.wrap_u.unwrap_or(wrap),
        wrap_v: spec.wrap_v.unwrap_or(wrap),
        scale,
        green: spec.green.unwrap_or_default(),
        surface,
        uv,
    };
    crate::bake::plan::validate_settings(&settings).map_err(|e| origin.job_err(e.to_string()))?;
    let context = super::layers::LayerContext {
        texel_size: spec.texel_size,
        sphere,
        tangent: settings.surface.is_tangent(),
        mesh: mesh.as_ref().map(|m| m.job),
        wrap: [settings.wrap_u, settings.wrap_v],
    };
    let layers = super::layers::resolve_layers(&spec.layer, context, origin)?;
    let preview = match spec.preview {
        None => None,
        Some(_) => Some(preview(spec, &settings, mesh.as_ref(), origin)?),
    };
    super::pack::spec::check_sources(&spec.pack, mesh.is_some(), packs == Packs::Transfer).map_err(|m| origin.err("pack", m))?;
    let pack_roughness = spec.pack.iter().any(|p| p.channels.iter().any(super::pack::spec::PackSource::is_roughness));
    let texture = texture(spec, &outputs, &settings, mesh.as_ref(), pack_roughness, origin)?;
    let (ao, curvature) = surface_maps(spec, &settings, mesh.is_some(), !layers.is_empty(), packs == Packs::HeightMap, origin)?;
    let encode = EncodeOptions {
        depth: spec.textures.depth.unwrap_or_default(),
        compression: spec.textures.compression.unwrap_or_default(),
        bits: spec.textures.bits.unwrap_or_default(),
        png_compression: spec.textures.png_compression.unwrap_or_default(),
    };
    Ok(Job {
        input,
        input_name,
        settings,
        decode: DecodeOptions { channel: spec.channel.unwrap_or_default(), invert: spec.invert, srgb: spec.srgb },
        replace_nonfinite: spec.replace_nonfinite,
        encode,
        outputs,
        preview,
        mesh,
        texture,
        roughness_in: spec.roughness_in.clone(),
        layers,
        ao,
        curvature,
        packs: spec.pack.clone(),
    })
}

/// AO's and curvature's settings and rules: each `None` (refusing its settings) when its map
/// is not written. Radii are texels, or world units with a texel size (then divided by its
/// width: `math::ao` measures in column texels).
fn surface_maps(
    spec: &JobSpec,
    settings: &BakeSettings,
    mesh: bool,
    layered: bool,
    packs_here: bool,
    origin: &Origin,
) -> Result<(Option<AoSettings>, Option<CurvatureSettings>)> {
    use super::pack::spec::PackSource;
    let reads = |s: PackSource| packs_here && spec.pack.iter().any(|p| p.channels.contains(&s));
    let (want_ao, want_curvature) =
        (spec.maps.ao.is_some() || reads(PackSource::Ao), spec.maps.curvature.is_some() || reads(PackSource::Curvature));
    if !want_ao {
        refuse_given(
            &[("ao_radius", spec.maps.ao_radius.is_some()), ("ao_directions", spec.maps.ao_directions.is_some())],
            "goes with --ao",
            origin,
        )?;
    }
    if !want_curvature {
        refuse_given(&[("curvature_radius", spec.maps.curvature_radius.is_some())], "goes with --curvature", origin)?;
    }
    let key = match (spec.maps.ao.is_some(), spec.maps.curvature.is_some()) {
        (true, _) => "ao",
        (false, true) => "curvature",
        (false, false) => "pack",
    };
    if !want_ao && !want_curvature {
        return Ok((None, None));
    }
    if mesh {
        return Err(origin.err(key, "is of the height map's own surface; bake it without --mesh"));
    }
    if layered {
        return Err(origin.err(key, "is of the base's heights, which layers do not change; bake it without --layer"));
    }
    crate::bake::surface::check_settings(settings).map_err(|e| origin.err(key, e.to_string()))?;
    let ao = match want_ao {
        false => None,
        true => Some(ao_settings(spec.maps.ao_radius, spec.maps.ao_directions, spec.texel_size, origin)?),
    };
    let curvature = match want_curvature {
        false => None,
        true => Some(curvature_settings(spec.maps.curvature_radius, spec.texel_size, origin)?),
    };
    Ok((ao, curvature))
}

/// AO's settings from `--ao-radius` (texels, or world units with a texel size) and
/// `--ao-directions`, with their defaults and ranges: the bake's and the height command's rule.
pub(super) fn ao_settings(
    radius: Option<f64>,
    directions: Option<u32>,
    texel_size: Option<[f64; 2]>,
    origin: &Origin,
) -> Result<AoSettings> {
    let texel = texel_size.map_or(1.0, |t| t[0]);
    let r = radius.map_or(crate::math::ao::DEFAULT_RADIUS, |r| r / texel);
    if !(1.0..=MAX_RADIUS).contains(&r) {
        let given = match (texel_size, radius) {
            (Some(_), Some(g)) => format!("{} world units is {} texels; ", crate::vocab::shortest(g), crate::vocab::shortest(r)),
            _ => String::new(),
        };
        return Err(origin.err("ao_radius", format!("{given}the radius must be 1…{MAX_RADIUS} texels")));
    }
    let directions = directions.unwrap_or(crate::math::ao::DEFAULT_DIRECTIONS);
    if !(1..=MAX_DIRECTIONS).contains(&directions) {
        return Err(origin.err("ao_directions", format!("must be 1…{MAX_DIRECTIONS}, not {directions}")));
    }
    Ok(AoSettings { radius: r, directions })
}

/// Curvature's settings from `--curvature-radius` (texels, or world units with a texel size).
pub(super) fn curvature_settings(radius: Option<f64>, texel_size: Option<[f64; 2]>, origin: &Origin) -> Result<CurvatureSettings> {
    let r = radius.map_or(crate::math::curvature::DEFAULT_RADIUS, |r| r / texel_size.map_or(1.0, |t| t[0]));
    if !(r > 0.0 && r.is_finite()) {
        return Err(origin.err("curvature_radius", "must be positive"));
    }
    Ok(CurvatureSettings { radius: r })
}

/// The texture outputs' settings and their rules, or `None` (refusing those settings) when the
/// job writes no texture and no roughness.
fn texture(
    spec: &JobSpec,
    outputs: &[Output],
    settings: &BakeSettings,
    mesh: Option<&JobMesh>,
    pack_roughness: bool,
    origin: &Origin,
) -> Result<Option<TextureSettings>> {
    let has = |c: Content| outputs.iter().any(|o| o.content == c);
    let pack_texture = has(Content::PackDds) || has(Content::PackKtx2);
    if !outputs.iter().any(|o| o.content.chained()) && !pack_roughness && !pack_texture {
        let given = [
            ("format", spec.textures.format.is_some()),
            ("dds_legacy", spec.textures.dds_legacy),
            ("zstd", spec.textures.zstd.is_some()),
            ("mips", spec.textures.mips.is_some()),
            ("mip_normals", spec.textures.mip_normals.is_some()),
            ("base_roughness", spec.textures.base_roughness.is_some()),
            ("roughness_in", spec.roughness_in.is_some()),
        ];
        return refuse_given(&given, "goes with a .dds or .ktx2 output or --roughness", origin).map(|()| None);
    }
    let tangent = match mesh {
        Some(m) => !m.job.object_space,
        None => settings.surface.is_tangent(),
    };
    let format = spec.textures.format.unwrap_or(TextureFormat::Bc5);
    if has(Content::NormalDds) || has(Content::NormalKtx2) {
        texture::check_format(format, tangent).map_err(|e| origin.err("format", e.to_string()))?;
    } else if spec.textures.format.is_some() {
        return Err(origin.err("format", "goes with a .dds or .ktx2 normal map (the roughness is BC4)"));
    }
    if spec.textures.dds_legacy && !has(Content::NormalDds) && !has(Content::RoughnessDds) {
        return Err(origin.err("dds_legacy", "goes with a .dds output"));
    }
    if spec.textures.dds_legacy && !matches!(format, TextureFormat::Bc5 | TextureFormat::Bc5Snorm) && has(Content::NormalDds) {
        return Err(origin.err("dds_legacy", format!("the legacy DDS header has no {} format; use bc5 or drop it", format.name())));
    }
    if let Some(level) = spec.textures.zstd {
        if !has(Content::NormalKtx2) && !has(Content::RoughnessKtx2) && !has(Content::PackKtx2) {
            return Err(origin.err("zstd", "supercompresses KTX2: give a .ktx2 output"));
        }
        if !(1..=22).contains(&level) {
            return Err(origin.err("zstd", format!("the zstd level must lie in 1…22, not {level}")));
        }
    }
    if spec.textures.mips == Some(0) {
        return Err(origin.err("mips", "at least 1 (level 0 alone)"));
    }
    let mip_normals = spec.textures.mip_normals.unwrap_or_default();
    if mip_normals == MipNormals::Slope && !tangent {
        return Err(origin.err("mip_normals", "slope filters the heights' gradient, which tangent-space maps have; use average"));
    }
    let base = spec.textures.base_roughness.unwrap_or(0.0);
    if !(0.0..=1.0).contains(&base) {
        return Err(origin.err("base_roughness", "perceptual roughness lies in 0…1"));
    }
    let rough = outputs.iter().any(|o| o.content.is_roughness()) || pack_roughness;
    if !rough && (spec.textures.base_roughness.is_some() || spec.roughness_in.is_some()) {
        let key = if spec.roughness_in.is_some() { "roughness_in" } else { "base_roughness" };
        return Err(origin.err(key, "goes with --roughness OUT or a pack of the roughness"));
    }
    if spec.roughness_in.is_some() && spec.textures.base_roughness.is_some() {
        return Err(origin.err("base_roughness", "a roughness map (--roughness-in) gives level 0 its roughness already"));
    }
    Ok(Some(TextureSettings {
        format,
        mips: spec.textures.mips,
        mip_normals,
        dds_legacy: spec.textures.dds_legacy,
        zstd: spec.textures.zstd,
        base_roughness: base as f32,
        roughness_in: spec.roughness_in.as_ref().map(|p| p.display().to_string()),
    }))
}

/// The files: each with its content, none twice, none the input.
fn outputs(spec: &JobSpec, input: &std::path::Path, origin: &Origin) -> Result<Vec<Output>> {
    let mut outputs = Vec::new();
    for path in &spec.output {
        let content = Content::normals_for(path).map_err(|e| origin.err("output", e.to_string()))?;
        outputs.push(Output::new(path.clone(), content));
    }
    if let Some(path) = &spec.textures.roughness {
        let content = Content::roughness_for(path).map_err(|m| origin.err("roughness", m))?;
        outputs.push(Output::new(path.clone(), content));
    }
    let named = [("derivatives", &spec.derivatives, Content::Derivatives), ("preview", &spec.preview, Content::Preview)];
    for (key, path, curvature) in [("ao", &spec.maps.ao, false), ("curvature", &spec.maps.curvature, true)] {
        if let Some(path) = path {
            let content = Content::gray_for(path, curvature).map_err(|m| origin.err(key, m))?;
            outputs.push(Output::new(path.clone(), content));
        }
    }
    for p in &spec.pack {
        let content = Content::pack_for(&p.path).map_err(|m| origin.err("pack", m))?;
        outputs.push(Output::new(p.path.clone(), content));
    }
    for (key, path, content) in named {
        if let Some(path) = path {
            let output = Output::new(path.clone(), content);
            output.check_extension().map_err(|m| origin.err(key, m))?;
            outputs.push(output);
        }
    }
    if outputs.is_empty() {
        return Err(origin.job_err(
            "nothing to write: give -o OUT (.exr, .png, .dds or .ktx2), --derivatives D.exr, --preview P.png, --ao AO or --curvature C",
        ));
    }
    for (i, o) in outputs.iter().enumerate() {
        if same_file(input, &o.path) {
            return Err(origin.job_err(format!("{}: output would overwrite the input", o.name)));
        }
        if outputs[..i].iter().any(|p| p.path == o.path) {
            return Err(origin.job_err(format!("{}: named as an output twice", o.name)));
        }
    }
    Ok(outputs)
}

/// Refuses the first of `given`'s settings (key, whether given) that was given, with `message`.
fn refuse_given(given: &[(&str, bool)], message: &str, origin: &Origin) -> Result<()> {
    match given.iter().find(|(_, given)| *given) {
        Some((key, _)) => Err(origin.err(key, message)),
        None => Ok(()),
    }
}

/// The mesh and its rules, or `None` (refusing the mesh's settings without a mesh).
fn mesh(spec: &JobSpec, origin: &Origin) -> Result<Option<JobMesh>> {
    let Some(path) = &spec.mesh else {
        let given = [
            ("space", spec.space.is_some()),
            ("padding", spec.padding.is_some()),
            ("projection", spec.projection.is_some()),
            ("view_from", spec.view_from.is_some()),
            ("fov", spec.fov.is_some()),
        ];
        return refuse_given(&given, "goes with a mesh (--mesh)", origin).map(|()| None);
    };
    if spec.surface == Some(SurfaceArg::Sphere) || spec.tangent_s.is_some() || spec.tangent_t.is_some() {
        return Err(origin.err("mesh", "a mesh brings its own frames: --surface, --tangent-s and --tangent-t do not apply"));
    }
    if spec.texel_size.is_some() {
        return Err(origin.err("texel_size", "a mesh's texel size is its own; give --strength or --height-range"));
    }
    let object_space = spec.space != Some(SpaceArg::Tangent);
    let scale = match (spec.strength, spec.height_range) {
        (_, Some(_)) if !object_space => {
            return Err(origin.err("height_range", "is physical and needs object space; tangent space takes --strength"));
        }
        (_, Some(h)) => MeshScale::HeightRange(h),
        (s, None) => MeshScale::Strength(s.unwrap_or(Scale::DEFAULT_STRENGTH)),
    };
    let padding = spec.padding.unwrap_or(16);
    if padding > 256 {
        return Err(origin.err("padding", format!("padding must be 0…256 texels, not {padding}")));
    }
    let fov = spec.fov.unwrap_or(35.0);
    if !(fov > 1.0 && fov < 170.0) {
        return Err(origin.err("fov", "must lie in 1…170 degrees"));
    }
    let from = spec.view_from.unwrap_or(MeshView::default().from);
    if from == [0.0; 3] {
        return Err(origin.err("view_from", "must be a non-zero direction"));
    }
    let projection = match spec.projection.unwrap_or(ProjectionArg::Perspective) {
        ProjectionArg::Perspective => Projection::Perspective { fov_deg: fov },
        ProjectionArg::Orthographic => Projection::Orthographic,
    };
    Ok(Some(JobMesh {
        path: path.clone(),
        name: path.display().to_string(),
        job: MeshJob { scale, padding, object_space },
        view: MeshView { projection, from },
    }))
}

/// The preview's light and view: a plane in tangent space, the sphere for sphere bakes, the
/// mesh's space for mesh bakes; another flat frame has no preview.
fn preview(spec: &JobSpec, settings: &BakeSettings, mesh: Option<&JobMesh>, origin: &Origin) -> Result<PreviewSettings> {
    let (view, space) = match (mesh, settings.surface) {
        (Some(m), _) => (View::Plane, if m.job.object_space { Space::Object } else { Space::Tangent }),
        (None, Surface::Sphere { .. }) => (View::Sphere, Space::Object),
        (None, s) if s.is_tangent() => (View::Plane, Space::Tangent),
        (None, _) => return Err(origin.err("preview", "shows tangent-space or sphere bakes, not another flat frame")),
    };
    lighting(&spec.light, view, space, origin)
}

/// The light, material and view of a preview from the spec's lighting settings.
pub fn lighting(spec: &LightSpec, default_view: View, space: Space, origin: &Origin) -> Result<PreviewSettings> {
    let d = PreviewSettings::default();
    let s = PreviewSettings {
        view: match spec.view {
            Some(ViewArg::Sphere) => View::Sphere,
            Some(ViewArg::Plane) => View::Plane,
            None => default_view,
        },
        space,
        size: spec.preview_size.unwrap_or(d.size),
        light: spec.light.unwrap_or(d.light),
        light_colour: spec.light_colour.unwrap_or(d.light_colour),
        albedo: spec.albedo.unwrap_or(d.albedo),
        ambient: spec.ambient.unwrap_or(d.ambient),
        specular: spec.specular.unwrap_or(d.specular),
        shininess: spec.shininess.unwrap_or(d.shininess),
        yaw_deg: spec.yaw.unwrap_or(d.yaw_deg),
    };
    if s.shininess < 0.0 {
        return Err(origin.err("shininess", "must be at least 0"));
    }
    if s.size == 0 || s.size > 16384 {
        return Err(origin.err("preview_size", "must lie in 1…16384"));
    }
    Ok(s)
}
