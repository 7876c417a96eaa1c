//! A scene's TOML table read as flags: key `wrap_u = "repeat"` is `--wrap-u repeat`, parsed by
//! the flag's own parser and refused in the flag's own words, so a scene key and its flag cannot
//! mean different things (`tests/job.rs` holds every key against clap's parse of its flag, value
//! and error alike). Strings and numbers pass as their text, arrays as comma-separated lists,
//! booleans turn a switch on or leave it off. It needs no clap: the library reads scenes without
//! the `cli` feature.

use crate::job::height::HeightSpec;
use crate::job::layers::spec::parse_layer;
use crate::job::settings::numbers::{parse_f32_range, parse_f32_value, parse_finite, parse_pair, parse_texel_size, parse_vec3};
use crate::job::settings::origin::Origin;
use crate::job::settings::{parse_bits, JobSpec, TextureSpec};
use crate::job::transfer::spec::TransferSpec;
use crate::error::Result;
use std::collections::BTreeMap;
use std::fmt::Display;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use toml::Value;

/// The scene key of a flag: its long name with `_` for `-` (the parity tests name keys by it).
#[cfg(feature = "internals")]
pub fn key_of(long: &str) -> String {
    long.replace('-', "_")
}

/// How a key's value is given.
enum Shape {
    /// One value, its text parsed.
    Value,
    /// A value the flag may also take bare (`--zstd` alone); in a scene it is always given.
    OptionalValue,
    /// A switch: `true` or `false`.
    Switch,
    /// A repeatable flag: a list, one value per item.
    Repeated,
}

/// A command's keys, each with its flag's value name (as `--help` shows it) and how it is
/// given: runs of them in `--help`'s order, a flattened struct's flags one run.
type Keys = &'static [&'static [(&'static str, &'static str, Shape)]];

/// The keys of [`TextureSpec`], in every command that writes normal maps.
const TEXTURE_KEYS: &[(&str, &str, Shape)] = &[
    ("depth", "D", Shape::Value),
    ("compression", "C", Shape::Value),
    ("bits", "N", Shape::Value),
    ("png_compression", "C", Shape::Value),
    ("format", "F", Shape::Value),
    ("dds_legacy", "", Shape::Switch),
    ("zstd", "LEVEL", Shape::OptionalValue),
    ("mips", "N", Shape::Value),
    ("mip_normals", "M", Shape::Value),
    ("roughness", "OUT", Shape::Value),
    ("base_roughness", "R", Shape::Value),
];

/// Every key of a bake.
const KEYS: Keys = &[BAKE_KEYS, TEXTURE_KEYS, BAKE_MESH_KEYS];

/// A bake's keys before its texture keys.
const BAKE_KEYS: &[(&str, &str, Shape)] = &[
    ("output", "OUT", Shape::Repeated),
    ("derivatives", "D.exr", Shape::Value),
    ("preview", "PREVIEW.png", Shape::Value),
    ("ao", "AO", Shape::Value),
    ("ao_radius", "R", Shape::Value),
    ("ao_directions", "D", Shape::Value),
    ("curvature", "C", Shape::Value),
    ("curvature_radius", "R", Shape::Value),
    ("pack", "OUT=SPEC", Shape::Repeated),
    ("kernel", "K", Shape::Value),
    ("strength", "S", Shape::Value),
    ("texel_size", "X[,Y]", Shape::Value),
    ("height_range", "H", Shape::Value),
    ("surface", "S", Shape::Value),
    ("radius", "R", Shape::Value),
    ("tangent_s", "X,Y,Z", Shape::Value),
    ("tangent_t", "X,Y,Z", Shape::Value),
    ("uv_scale", "SU[,SV]", Shape::Value),
    ("uv_offset", "OU,OV", Shape::Value),
    ("uv_rotate", "DEG", Shape::Value),
    ("wrap", "MODE", Shape::Value),
    ("wrap_u", "MODE", Shape::Value),
    ("wrap_v", "MODE", Shape::Value),
    ("green", "DIR", Shape::Value),
    ("invert", "", Shape::Switch),
    ("srgb", "", Shape::Switch),
    ("replace_nonfinite", "V", Shape::Value),
    ("channel", "C", Shape::Value),
];

/// A bake's keys after its texture keys.
const BAKE_MESH_KEYS: &[(&str, &str, Shape)] = &[
    ("roughness_in", "MAP", Shape::Value),
    ("mesh", "MODEL", Shape::Value),
    ("space", "SPACE", Shape::Value),
    ("padding", "N", Shape::Value),
    ("projection", "P", Shape::Value),
    ("view_from", "X,Y,Z", Shape::Value),
    ("fov", "DEG", Shape::Value),
    ("layer", "FILE,KEY=V,…", Shape::Repeated),
    ("view", "V", Shape::Value),
    ("preview_size", "N", Shape::Value),
    ("light", "X,Y,Z", Shape::Value),
    ("light_colour", "R,G,B", Shape::Value),
    ("albedo", "R,G,B", Shape::Value),
    ("ambient", "A", Shape::Value),
    ("specular", "K", Shape::Value),
    ("shininess", "P", Shape::Value),
    ("yaw", "DEG", Shape::Value),
];

/// Fills a spec from a table's keys (every one a [`JobSpec`] setting; the caller has taken the
/// scene's own keys out). Errors name the key at fault through `origin`.
pub fn spec_from_table(table: &BTreeMap<String, Value>, origin: &Origin) -> Result<JobSpec> {
    fill(table, origin, KEYS, set_switch, set)
}

/// The keys of a height job (`bumpbake height`'s flags), as [`KEYS`] lists the bake's.
const HEIGHT_KEYS: Keys = &[&[
    ("output", "OUT", Shape::Repeated),
    ("kernel", "K", Shape::Value),
    ("strength", "S", Shape::Value),
    ("texel_size", "X[,Y]", Shape::Value),
    ("wrap", "MODE", Shape::Value),
    ("wrap_u", "MODE", Shape::Value),
    ("wrap_v", "MODE", Shape::Value),
    ("green", "DIR", Shape::Value),
    ("mask", "M", Shape::Value),
    ("residual", "R.exr", Shape::Value),
    ("json", "J", Shape::Value),
    ("ao", "AO", Shape::Value),
    ("ao_radius", "R", Shape::Value),
    ("ao_directions", "D", Shape::Value),
    ("curvature", "C", Shape::Value),
    ("curvature_radius", "R", Shape::Value),
    ("depth", "D", Shape::Value),
    ("bits", "N", Shape::Value),
    ("replace_nonfinite", "", Shape::Switch),
    ("tolerance", "T", Shape::Value),
    ("surface", "S", Shape::Value),
    ("mesh", "MESH", Shape::Value),
    ("space", "SPACE", Shape::Value),
]];

/// Fills a height job's spec from a table's keys (every one a [`HeightSpec`] setting), as
/// [`spec_from_table`] fills a bake's.
pub fn height_spec_from_table(table: &BTreeMap<String, Value>, origin: &Origin) -> Result<HeightSpec> {
    fill(table, origin, HEIGHT_KEYS, |spec: &mut HeightSpec, _, on| spec.replace_nonfinite = on, set_height)
}

/// The keys of a transfer job (`bumpbake transfer`'s flags).
const TRANSFER_KEYS: Keys = &[TRANSFER_OWN_KEYS, TEXTURE_KEYS];

/// A transfer's keys before its texture keys.
const TRANSFER_OWN_KEYS: &[(&str, &str, Shape)] = &[
    ("output", "OUT", Shape::Repeated),
    ("size", "W[xH]", Shape::Value),
    ("ray_front", "F", Shape::Value),
    ("ray_back", "B", Shape::Value),
    ("high", "HIGH", Shape::Repeated),
    ("match", "HOW", Shape::Value),
    ("cage", "CAGE", Shape::Value),
    ("space", "SPACE", Shape::Value),
    ("tangent_frame", "F", Shape::Value),
    ("ray_normals", "R", Shape::Value),
    ("backfaces", "B", Shape::Value),
    ("green", "DIR", Shape::Value),
    ("samples", "N", Shape::Value),
    ("padding", "N", Shape::Value),
    ("misses", "M.png", Shape::Value),
    ("height", "H", Shape::Value),
    ("ao", "AO", Shape::Value),
    ("ao_rays", "N", Shape::Value),
    ("ao_distance", "D", Shape::Value),
    ("ao_scope", "SCOPE", Shape::Value),
    ("thickness", "T", Shape::Value),
    ("thickness_distance", "D", Shape::Value),
    ("bent_normals", "BN", Shape::Value),
    ("color", "C", Shape::Value),
    ("albedo", "A", Shape::Value),
    ("high_texture", "NAME=FILE", Shape::Repeated),
    ("material_id", "M", Shape::Value),
    ("object_id", "O", Shape::Value),
    ("uv_islands", "U", Shape::Value),
    ("curvature", "K", Shape::Value),
    ("curvature_range", "K", Shape::Value),
    ("pack", "OUT=SPEC", Shape::Repeated),
    ("position", "P.exr", Shape::Value),
    ("preview", "PREVIEW.png", Shape::Value),
    ("view_from", "X,Y,Z", Shape::Value),
];

/// Fills a transfer's spec from a table's keys (every one a [`TransferSpec`] setting), as
/// [`spec_from_table`] fills a bake's.
pub fn transfer_spec_from_table(table: &BTreeMap<String, Value>, origin: &Origin) -> Result<TransferSpec> {
    fill(table, origin, TRANSFER_KEYS, |spec: &mut TransferSpec, _, on| spec.textures.dds_legacy = on, set_transfer)
}

/// Whether `key` is a setting of a transfer job.
pub(crate) fn is_transfer_setting(key: &str) -> bool {
    all(TRANSFER_KEYS).any(|(k, _, _)| *k == key)
}

/// Every key of a bake job, in `--help`'s order (what the Python module's `bake_file` takes).
pub fn bake_keys() -> Vec<&'static str> {
    all(KEYS).map(|(k, _, _)| *k).collect()
}

/// Every key of a height job.
pub fn height_keys() -> Vec<&'static str> {
    all(HEIGHT_KEYS).map(|(k, _, _)| *k).collect()
}

/// Whether `key` is a setting of a bake job, of a height job: what a scene's `[defaults]` may hold.
pub fn is_setting(key: &str) -> (bool, bool) {
    (all(KEYS).any(|(k, _, _)| *k == key), all(HEIGHT_KEYS).any(|(k, _, _)| *k == key))
}

/// Fills a `S` from a table through `keys`: each value's text is parsed by `set` (a switch's by
/// `switch`), and refused in its flag's words.
fn fill<S: Default>(
    table: &BTreeMap<String, Value>,
    origin: &Origin,
    keys: Keys,
    switch: fn(&mut S, &str, bool),
    set: fn(&mut S, &str, &str) -> std::result::Result<(), Why>,
) -> Result<S> {
    let mut spec = S::default();
    for (key, value) in table {
        let Some((_, value_name, shape)) = all(keys).find(|(k, _, _)| k == key) else {
            return Err(origin.err(key, format!("unknown key `{key}`")));
        };
        let long = key.replace('_', "-");
        let flag = match shape {
            Shape::OptionalValue => format!("--{long} [<{value_name}>]"),
            _ => format!("--{long} <{value_name}>"),
        };
        let texts: Vec<String> = match (shape, value) {
            (Shape::Switch, Value::Boolean(on)) => {
                switch(&mut spec, key, *on);
                continue;
            }
            (Shape::Switch, _) => return Err(origin.err(key, "expected true or false")),
            (Shape::Repeated, Value::Array(items)) => {
                items.iter().map(text).collect::<Option<_>>().ok_or_else(|| origin.err(key, "expected a list of strings"))?
            }
            _ => vec![text(value).ok_or_else(|| origin.err(key, "expected a string, a number or a list of them"))?],
        };
        for t in &texts {
            set(&mut spec, key, t).map_err(|why| {
                let because = why.map(|w| format!(": {w}")).unwrap_or_default();
                origin.err(key, format!("invalid value '{t}' for '{flag}'{because}"))
            })?;
        }
    }
    Ok(spec)
}

/// A command's keys, one run after another.
fn all(keys: Keys) -> impl Iterator<Item = &'static (&'static str, &'static str, Shape)> {
    keys.iter().flat_map(|run| run.iter())
}

/// A value as a flag's text: strings as they are, numbers in their shortest form, a list of
/// them comma-separated; `None` for booleans, tables and nested lists.
pub(crate) fn text(value: &Value) -> Option<String> {
    match value {
        Value::String(s) => Some(s.clone()),
        Value::Integer(i) => Some(i.to_string()),
        Value::Float(f) => Some(crate::vocab::shortest(*f)),
        Value::Array(items) => {
            let parts: Option<Vec<String>> = items.iter().map(|v| if matches!(v, Value::Array(_)) { None } else { text(v) }).collect();
            parts.map(|p| p.join(","))
        }
        _ => None,
    }
}

/// A layer's spec from its table of keys (a scene's `[[job.layer]]`, a program's dict): each
/// value read as its text (a boolean as `true`/`false`), the `input` and `mask` files relative
/// to `dir` where given. Errors name the key.
pub fn layer_from_table(table: &toml::Table, dir: Option<&Path>) -> std::result::Result<crate::job::layers::spec::LayerSpec, String> {
    let mut pairs = Vec::new();
    for (key, v) in table {
        let text = match v {
            toml::Value::Boolean(b) => b.to_string(),
            v => text(v).ok_or_else(|| format!("{key}: expected a string, a number or a list of them"))?,
        };
        let text = match (key.as_str(), dir) {
            ("input" | "mask", Some(dir)) => dir.join(text).display().to_string(),
            _ => text,
        };
        pairs.push((key.clone(), text));
    }
    crate::job::layers::spec::LayerSpec::from_pairs(pairs.iter().map(|(k, v)| (k.as_str(), v.as_str())))
}

/// Sets the switch `key` (one of [`KEYS`]' three).
fn set_switch(spec: &mut JobSpec, key: &str, on: bool) {
    match key {
        "invert" => spec.invert = on,
        "srgb" => spec.srgb = on,
        "dds_legacy" => spec.textures.dds_legacy = on,
        _ => {}
    }
}

/// Why a text is refused: the parser's words, or none where the flag names only its values.
type Why = Option<String>;

/// `FromStr`'s parse, its error as the reason.
fn parsed<T: FromStr>(t: &str) -> std::result::Result<T, Why>
where
    T::Err: Display,
{
    t.parse().map_err(|e: T::Err| Some(e.to_string()))
}

/// A parser function's parse.
fn with<T>(parse: fn(&str) -> std::result::Result<T, String>, t: &str) -> std::result::Result<T, Why> {
    parse(t).map_err(Some)
}

/// An integer in `T`'s range, as the flag's integer parser reads it and refuses it.
fn integer<T: TryFrom<i64> + Into<i64> + Copy>(t: &str, min: T, max: T) -> std::result::Result<T, Why> {
    let v: i64 = t.parse().map_err(|e: std::num::ParseIntError| Some(e.to_string()))?;
    T::try_from(v).map_err(|_| Some(format!("{v} is not in {}..={}", min.into(), max.into())))
}

/// One of a closed list of names (the flag lists them in its help).
fn named<T: Copy>(t: &str, values: &[(&str, T)]) -> std::result::Result<T, Why> {
    values.iter().find(|(name, _)| *name == t).map(|(_, v)| *v).ok_or(None)
}

fn set(spec: &mut JobSpec, key: &str, t: &str) -> std::result::Result<(), Why> {
    use crate::job::settings::{ProjectionArg, SpaceArg, SurfaceArg, ViewArg};
    let path = || PathBuf::from(t);
    let light = &mut spec.light;
    match key {
        "output" => spec.output.push(path()),
        "derivatives" => spec.derivatives = Some(path()),
        "preview" => spec.preview = Some(path()),
        "ao" => spec.maps.ao = Some(path()),
        "ao_radius" => spec.maps.ao_radius = Some(with(parse_finite, t)?),
        "ao_directions" => spec.maps.ao_directions = Some(integer(t, u32::MIN, u32::MAX)?),
        "curvature" => spec.maps.curvature = Some(path()),
        "curvature_radius" => spec.maps.curvature_radius = Some(with(parse_finite, t)?),
        "pack" => spec.pack.push(with(crate::job::pack::spec::parse_pack, t)?),
        "kernel" => spec.kernel = Some(parsed(t)?),
        "strength" => spec.strength = Some(with(parse_f32_range, t)?),
        "texel_size" => spec.texel_size = Some(with(parse_texel_size, t)?),
        "height_range" => spec.height_range = Some(with(parse_f32_range, t)?),
        "surface" => spec.surface = Some(named(t, &[("flat", SurfaceArg::Flat), ("sphere", SurfaceArg::Sphere)])?),
        "radius" => spec.radius = Some(with(parse_finite, t)?),
        "tangent_s" => spec.tangent_s = Some(with(parse_vec3, t)?),
        "tangent_t" => spec.tangent_t = Some(with(parse_vec3, t)?),
        "uv_scale" => spec.uv_scale = Some(with(parse_pair, t)?),
        "uv_offset" => spec.uv_offset = Some(with(parse_pair, t)?),
        "uv_rotate" => spec.uv_rotate = Some(with(parse_finite, t)?),
        "wrap" => spec.wrap = Some(parsed(t)?),
        "wrap_u" => spec.wrap_u = Some(parsed(t)?),
        "wrap_v" => spec.wrap_v = Some(parsed(t)?),
        "green" => spec.green = Some(parsed(t)?),
        "replace_nonfinite" => spec.replace_nonfinite = Some(with(parse_f32_value, t)?),
        "channel" => spec.channel = Some(parsed(t)?),
        "roughness_in" => spec.roughness_in = Some(path()),
        "mesh" => spec.mesh = Some(path()),
        "space" => spec.space = Some(named(t, &[("tangent", SpaceArg::Tangent), ("object", SpaceArg::Object)])?),
        "padding" => spec.padding = Some(integer(t, u32::MIN, u32::MAX)?),
        "projection" => {
            spec.projection = Some(named(t, &[("perspective", ProjectionArg::Perspective), ("orthographic", ProjectionArg::Orthographic)])?)
        }
        "view_from" => spec.view_from = Some(with(parse_vec3, t)?),
        "fov" => spec.fov = Some(with(parse_finite, t)?),
        "layer" => spec.layer.push(with(parse_layer, t)?),
        "view" => light.view = Some(named(t, &[("plane", ViewArg::Plane), ("sphere", ViewArg::Sphere)])?),
        "preview_size" => light.preview_size = Some(integer(t, u32::MIN, u32::MAX)?),
        "light" => light.light = Some(with(parse_vec3, t)?),
        "light_colour" => light.light_colour = Some(with(parse_vec3, t)?),
        "albedo" => light.albedo = Some(with(parse_vec3, t)?),
        "ambient" => light.ambient = Some(with(parse_finite, t)?),
        "specular" => light.specular = Some(with(parse_finite, t)?),
        "shininess" => light.shininess = Some(with(parse_finite, t)?),
        "yaw" => light.yaw = Some(with(parse_finite, t)?),
        _ => return set_texture(&mut spec.textures, key, t),
    }
    Ok(())
}

fn set_transfer(spec: &mut TransferSpec, key: &str, t: &str) -> std::result::Result<(), Why> {
    let path = || PathBuf::from(t);
    let word = |values: &[&str]| values.iter().find(|v| **v == t).map(|v| v.to_string()).ok_or(None);
    match key {
        "output" => spec.output.push(path()),
        "size" => spec.size = Some(with(crate::job::transfer::spec::parse_size, t)?),
        "ray_front" => spec.ray_front = Some(with(parse_f32_range, t)?),
        "ray_back" => spec.ray_back = Some(with(parse_f32_range, t)?),
        "high" => spec.high.push(path()),
        "match" => spec.match_parts = Some(word(&["none", "name"])?),
        "cage" => spec.cage = Some(path()),
        "space" => spec.space = Some(word(&["tangent", "object"])?),
        // Checked when the job resolves, so a wrong word is one line from either door.
        "tangent_frame" => spec.tangent_frame = Some(t.to_string()),
        "ray_normals" => spec.ray_normals = Some(t.to_string()),
        "backfaces" => spec.backfaces = Some(t.to_string()),
        "green" => spec.green = Some(parsed(t)?),
        "samples" => spec.samples = Some(integer(t, u32::MIN, u32::MAX)?),
        "padding" => spec.padding = Some(integer(t, u32::MIN, u32::MAX)?),
        "misses" => spec.misses = Some(path()),
        "height" => spec.height = Some(path()),
        "ao" => spec.ao = Some(path()),
        "ao_rays" => spec.ao_rays = Some(integer(t, u32::MIN, u32::MAX)?),
        "ao_distance" => spec.ao_distance = Some(with(parse_f32_range, t)?),
        "ao_scope" => spec.ao_scope = Some(word(&["own", "all"])?),
        "thickness" => spec.thickness = Some(path()),
        "thickness_distance" => spec.thickness_distance = Some(with(parse_f32_range, t)?),
        "bent_normals" => spec.bent_normals = Some(path()),
        "color" => spec.color = Some(path()),
        "albedo" => spec.albedo = Some(path()),
        "high_texture" => spec.high_texture.push(t.to_string()),
        "material_id" => spec.material_id = Some(path()),
        "object_id" => spec.object_id = Some(path()),
        "uv_islands" => spec.uv_islands = Some(path()),
        "curvature" => spec.curvature = Some(path()),
        "curvature_range" => spec.curvature_range = Some(with(parse_f32_range, t)?),
        "pack" => spec.pack.push(with(crate::job::pack::spec::parse_pack, t)?),
        "position" => spec.position = Some(path()),
        "preview" => spec.preview = Some(path()),
        "view_from" => spec.view_from = Some(with(parse_vec3, t)?),
        _ => return set_texture(&mut spec.textures, key, t),
    }
    Ok(())
}

/// Sets one of [`TEXTURE_KEYS`] (but the switch), in any command's [`TextureSpec`].
fn set_texture(spec: &mut TextureSpec, key: &str, t: &str) -> std::result::Result<(), Why> {
    use crate::io::{MipNormals, TextureFormat};
    let path = || PathBuf::from(t);
    match key {
        "depth" => spec.depth = Some(parsed(t)?),
        "compression" => spec.compression = Some(parsed(t)?),
        "bits" => spec.bits = Some(with(parse_bits, t)?),
        "png_compression" => spec.png_compression = Some(parsed(t)?),
        "format" => spec.format = Some(named(t, TextureFormat::NAMED)?),
        "zstd" => spec.zstd = Some(integer(t, i32::MIN, i32::MAX)?),
        "mips" => spec.mips = Some(integer(t, u32::MIN, u32::MAX)?),
        "mip_normals" => spec.mip_normals = Some(named(t, &[("average", MipNormals::Average), ("slope", MipNormals::Slope)])?),
        "roughness" => spec.roughness = Some(path()),
        "base_roughness" => spec.base_roughness = Some(with(parse_finite, t)?),
        _ => return Err(Some(format!("no setting {key}"))),
    }
    Ok(())
}

fn set_height(spec: &mut HeightSpec, key: &str, t: &str) -> std::result::Result<(), Why> {
    let path = || PathBuf::from(t);
    match key {
        "output" => spec.output.push(path()),
        "kernel" => spec.kernel = Some(parsed(t)?),
        "strength" => spec.strength = Some(with(parse_f32_range, t)?),
        "texel_size" => spec.texel_size = Some(with(parse_texel_size, t)?),
        "wrap" => spec.wrap = Some(parsed(t)?),
        "wrap_u" => spec.wrap_u = Some(parsed(t)?),
        "wrap_v" => spec.wrap_v = Some(parsed(t)?),
        "green" => spec.green = Some(parsed(t)?),
        "mask" => spec.mask = Some(path()),
        "residual" => spec.residual = Some(path()),
        "json" => spec.json = Some(path()),
        "ao" => spec.maps.ao = Some(path()),
        "ao_radius" => spec.maps.ao_radius = Some(with(parse_finite, t)?),
        "ao_directions" => spec.maps.ao_directions = Some(integer(t, u32::MIN, u32::MAX)?),
        "curvature" => spec.maps.curvature = Some(path()),
        "curvature_radius" => spec.maps.curvature_radius = Some(with(parse_finite, t)?),
        "depth" => spec.depth = Some(parsed(t)?),
        "bits" => spec.bits = Some(with(parse_bits, t)?),
        "tolerance" => spec.tolerance = Some(with(parse_f32_range, t)?),
        "surface" => spec.surface = Some(t.to_string()),
        "mesh" => spec.mesh = Some(path()),
        "space" => spec.space = Some(t.to_string()),
        _ => return Err(Some(format!("no setting {key}"))),
    }
    Ok(())
}
