//! A job's layers: each [`LayerSpec`] resolved into a [`JobLayer`] (every default and rule of a
//! layer, once), and read into what the device bakes ([`load_layers`]). Errors name the layer:
//! `layer 2 (rock.png): …`.

use crate::job::layers::spec::LayerSpec;
use crate::job::settings::origin::Origin;
use crate::bake::{LayerField, LayerInput};
use crate::error::{Error, Result};
use crate::io::{self, DecodeOptions};
use crate::math::layers::normal_slopes;
use crate::vocab::{Blend, Green, LayerKind, LayerSettings, Scale, UvTransform, Wrap};
use std::path::PathBuf;

/// One layer of a job, resolved.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct JobLayer {
    /// Its input.
    pub input: PathBuf,
    /// How errors and `--dry-run` name it.
    pub name: String,
    /// How a height layer is decoded (a normal map reads R, G, B).
    pub decode: DecodeOptions,
    /// The math.
    pub settings: LayerSettings,
    /// Its mask.
    pub mask: Option<PathBuf>,
}

impl JobLayer {
    fn err(&self, index: usize, e: Error) -> Error {
        Error::Layer { index, name: self.name.clone(), source: Box::new(e) }
    }
}

/// What a job's layers resolve against.
#[derive(Debug, Clone, Copy)]
pub struct LayerContext {
    /// The job's texel size (its physical scale), if it gives one.
    pub texel_size: Option<[f64; 2]>,
    /// A lat/long sphere.
    pub sphere: bool,
    /// The standard tangent frame (or a mesh).
    pub tangent: bool,
    /// The job's mesh.
    pub mesh: Option<crate::bake::MeshJob>,
    /// The job's edge rules (u, v), which a layer at the job's own texels takes by default.
    pub wrap: [Wrap; 2],
}

/// The layers of a job in `context`.
pub fn resolve_layers(specs: &[LayerSpec], context: LayerContext, origin: &Origin) -> Result<Vec<JobLayer>> {
    specs
        .iter()
        .enumerate()
        .map(|(i, spec)| {
            let name = spec.input.display().to_string();
            resolve_one(spec, context).map_err(|m| origin.err("layer", format!("layer {} ({name}): {m}", i + 1)))
        })
        .collect()
}

fn resolve_one(spec: &LayerSpec, context: LayerContext) -> Result<JobLayer, String> {
    let LayerContext { texel_size: job_texel_size, sphere, tangent, mesh, wrap: job_wrap } = context;
    let kind = spec.kind.unwrap_or_default();
    if kind == LayerKind::Normal {
        let heights_only = [
            ("kernel", spec.kernel.is_some()),
            ("channel", spec.channel.is_some()),
            ("invert", spec.invert),
            ("srgb", spec.srgb),
            ("height_range", spec.height_range.is_some()),
            ("texel_size", spec.texel_size.is_some()),
        ];
        if let Some((key, _)) = heights_only.iter().find(|(_, given)| *given) {
            return Err(format!("{key} is a height layer's; a normal map's slopes take strength (their weight)"));
        }
        if !tangent {
            return Err("a detail normal map is tangent-space: it goes with the tangent frame (not the sphere or another frame)".into());
        }
    } else if spec.green.is_some() || spec.blend.is_some() {
        return Err("green and blend are a normal map's (kind=normal)".into());
    }
    let texel_size = spec.texel_size.or(job_texel_size.filter(|_| spec.height_range.is_some()));
    let scale = match (kind, mesh) {
        (_, Some(m)) => mesh_scale(spec, kind, &m)?,
        (LayerKind::Normal, None) => Scale::strength(spec.strength.unwrap_or(1.0)),
        (LayerKind::Height, None) => {
            Scale::resolve(spec.strength, texel_size, spec.height_range, sphere).map_err(|(key, m)| format!("{}: {m}", key.name()))?
        }
    };
    let uv = UvTransform::from_given(spec.uv_scale, spec.uv_offset, spec.uv_rotate);
    if uv.scale.contains(&0.0) {
        return Err("uv_scale must not be zero".into());
    }
    // A layer without a transform lies texel for texel on the job's grid, so it continues past
    // the edges as the job does (a tileable base keeps tiling); a transform repeats it.
    let [default_u, default_v] = if uv.is_identity() { job_wrap } else { [Wrap::Repeat; 2] };
    let settings = LayerSettings {
        kind,
        kernel: spec.kernel.unwrap_or_default(),
        wrap_u: spec.wrap_u.or(spec.wrap).unwrap_or(default_u),
        wrap_v: spec.wrap_v.or(spec.wrap).unwrap_or(default_v),
        scale: [scale.x, scale.y],
        green: spec.green.unwrap_or(Green::Up),
        blend: spec.blend.unwrap_or(Blend::Slope),
        uv,
        masked: spec.mask.is_some(),
    };
    Ok(JobLayer {
        input: spec.input.clone(),
        name: spec.input.display().to_string(),
        decode: DecodeOptions { channel: spec.channel.unwrap_or_default(), invert: spec.invert, srgb: spec.srgb },
        settings,
        mask: spec.mask.clone(),
    })
}

/// A mesh job's layer scale in its core bake's units: a strength where the job gives one, a
/// height range (world units) where the job does.
fn mesh_scale(spec: &LayerSpec, kind: LayerKind, mesh: &crate::bake::MeshJob) -> Result<Scale, String> {
    use crate::math::mesh::MeshScale;
    if spec.texel_size.is_some() {
        return Err("a mesh's texel size is its own; give strength (or height_range where the job does)".into());
    }
    let value = match mesh.scale {
        MeshScale::Strength(_) if spec.height_range.is_some() => {
            return Err("the job gives a strength: give the layer a strength too".into());
        }
        MeshScale::Strength(_) => spec.strength.unwrap_or(1.0),
        MeshScale::HeightRange(_) if kind == LayerKind::Normal => {
            return Err("a detail normal map's slopes have no world units: bake the mesh with --strength".into());
        }
        MeshScale::HeightRange(_) if spec.strength.is_some() => {
            return Err("the job gives a height range: give the layer a height_range (world units) too".into());
        }
        MeshScale::HeightRange(_) => {
            spec.height_range.ok_or("the job gives a height range: give the layer a height_range (world units) too")?
        }
    };
    let [x, y] = mesh.layer_scale([value, value]).ok_or("the job's own scale is 0, and a mesh's layers are relative to it")?;
    Ok(Scale { x, y })
}

/// Reads every layer of a job whose output is `width` × `height`: height maps whole (NaN/±Inf
/// replaced by `replace` where given, else refused), normal maps as their slopes, masks at the
/// output's size.
pub fn load_layers(layers: &[JobLayer], width: u32, height: u32, replace: Option<f32>) -> Result<Vec<LayerInput>> {
    layers.iter().enumerate().map(|(i, l)| load_one(l, width, height, replace).map_err(|e| l.err(i + 1, e))).collect()
}

fn load_one(layer: &JobLayer, width: u32, height: u32, replace: Option<f32>) -> Result<LayerInput> {
    let data = match layer.settings.kind {
        LayerKind::Height => {
            let mut field = io::load_height(&layer.input, &layer.decode)?;
            if let Some(v) = replace {
                field.replace_nonfinite(v);
            }
            field.max_abs().map_err(Error::NonFinite)?;
            LayerField::Heights(field)
        }
        LayerKind::Normal => normal_map(layer)?,
    };
    let mask = match &layer.mask {
        None => None,
        Some(path) => Some(io::load_mask(path, width, height, "the output's")?),
    };
    Ok(LayerInput { settings: layer.settings, data, mask })
}

/// A tangent-space normal map as slopes ([`io::load_normal_map`]), the green convention undone;
/// refused when no texel points out of the surface.
fn normal_map(layer: &JobLayer) -> Result<LayerField> {
    let (map, _) = io::load_normal_map(&layer.input)?;
    let flip = if layer.settings.green == Green::Down { -1.0 } else { 1.0 };
    let mut outward = false;
    let mut slopes = Vec::with_capacity(map.texels.len());
    for (i, &[x, y, z]) in map.texels.iter().enumerate() {
        let n = [x, flip * y, z];
        if !n.iter().all(|v| v.is_finite()) {
            return Err(Error::Usage(format!("texel {i} of the normal map is not finite")));
        }
        outward |= n[2] > 0.0;
        slopes.push(normal_slopes(n));
    }
    if !outward {
        return Err(Error::Usage("no texel of the normal map has n_z > 0: not a tangent-space normal map".into()));
    }
    Ok(LayerField::Slopes { width: map.width, height: map.height, slopes })
}
