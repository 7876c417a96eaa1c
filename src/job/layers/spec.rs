//! [`LayerSpec`]: every setting of one layer, from either door. On the command line a layer is
//! one repeatable flag, `--layer 'rock.png,strength=2,uv_scale=8,mask=cloth.png'`: the input
//! first, then `key=value` pairs, and a part without `=` continues the value before it
//! (`uv_scale=8,4`). In a scene it is a `[[job.layer]]` table with the same keys and `input`.
//! The keys are the job's own names for the same settings; [`crate::job::layers`] resolves them.

use crate::job::settings::numbers::{parse_f32_range, parse_finite, parse_pair};
use crate::io::Channel;
use crate::vocab::Green;
use crate::vocab::{Blend, LayerKind};
use crate::vocab::{Kernel, Wrap};
use std::path::PathBuf;

/// Every key a layer takes, in the order `--help` lists them.
pub const LAYER_KEYS: [&str; 18] = [
    "input",
    "kind",
    "channel",
    "invert",
    "srgb",
    "kernel",
    "wrap",
    "wrap_u",
    "wrap_v",
    "strength",
    "height_range",
    "texel_size",
    "uv_scale",
    "uv_offset",
    "uv_rotate",
    "mask",
    "green",
    "blend",
];

/// One layer's settings as given; `None` (or `false`) when not given.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LayerSpec {
    /// The height map or normal map.
    pub input: PathBuf,
    /// `height` (default) or `normal`.
    pub kind: Option<LayerKind>,
    /// The channel holding a height layer's heights.
    pub channel: Option<Channel>,
    /// 1 − h.
    pub invert: bool,
    /// Decode sRGB first.
    pub srgb: bool,
    /// A height layer's kernel.
    pub kernel: Option<Kernel>,
    /// Both edge rules.
    pub wrap: Option<Wrap>,
    /// Edge rule along columns.
    pub wrap_u: Option<Wrap>,
    /// Edge rule along rows.
    pub wrap_v: Option<Wrap>,
    /// Unitless strength (a normal map's weight).
    pub strength: Option<f64>,
    /// World units h = 0…1 spans.
    pub height_range: Option<f64>,
    /// World units of an output texel, `X[,Y]`.
    pub texel_size: Option<[f64; 2]>,
    /// Repeats along u, v.
    pub uv_scale: Option<[f64; 2]>,
    /// Offset in layer units.
    pub uv_offset: Option<[f64; 2]>,
    /// Rotation, degrees.
    pub uv_rotate: Option<f64>,
    /// The mask (the output's size).
    pub mask: Option<PathBuf>,
    /// A normal map's green convention.
    pub green: Option<Green>,
    /// A normal map's blend.
    pub blend: Option<Blend>,
}

fn flag(value: &str) -> Result<bool, String> {
    match value {
        "true" | "1" | "yes" | "" => Ok(true),
        "false" | "0" | "no" => Ok(false),
        _ => Err(format!("expected true or false, not '{value}'")),
    }
}

impl LayerSpec {
    /// The spec from `key`, `value` pairs (the input as `input`). Errors name the key.
    pub fn from_pairs<'a>(pairs: impl IntoIterator<Item = (&'a str, &'a str)>) -> Result<LayerSpec, String> {
        let mut spec = LayerSpec::default();
        let mut input = None;
        let mut seen = Vec::new();
        for (key, value) in pairs {
            if seen.contains(&key) {
                return Err(format!("{key} is given twice"));
            }
            seen.push(key);
            let bad = |e: String| format!("{key}: {e}");
            match key {
                "input" => input = Some(PathBuf::from(value)),
                "kind" => {
                    spec.kind = Some(match value {
                        "height" => LayerKind::Height,
                        "normal" => LayerKind::Normal,
                        _ => return Err(bad(format!("expected height or normal, not '{value}'"))),
                    })
                }
                "channel" => spec.channel = Some(value.parse().map_err(bad)?),
                "invert" => spec.invert = flag(value).map_err(bad)?,
                "srgb" => spec.srgb = flag(value).map_err(bad)?,
                "kernel" => spec.kernel = Some(value.parse().map_err(bad)?),
                "wrap" => spec.wrap = Some(value.parse().map_err(bad)?),
                "wrap_u" => spec.wrap_u = Some(value.parse().map_err(bad)?),
                "wrap_v" => spec.wrap_v = Some(value.parse().map_err(bad)?),
                "strength" => spec.strength = Some(parse_f32_range(value).map_err(bad)?),
                "height_range" => spec.height_range = Some(parse_f32_range(value).map_err(bad)?),
                "texel_size" => {
                    let [x, y] = parse_pair(value).map_err(bad)?;
                    if !(x > 0.0 && y > 0.0) {
                        return Err(bad(format!("texel size {value} must be positive")));
                    }
                    spec.texel_size = Some([x, y]);
                }
                "uv_scale" => spec.uv_scale = Some(parse_pair(value).map_err(bad)?),
                "uv_offset" => spec.uv_offset = Some(parse_pair(value).map_err(bad)?),
                "uv_rotate" => spec.uv_rotate = Some(parse_finite(value).map_err(bad)?),
                "mask" => spec.mask = Some(PathBuf::from(value)),
                "green" => spec.green = Some(value.parse().map_err(bad)?),
                "blend" => spec.blend = Some(value.parse().map_err(bad)?),
                _ => return Err(format!("unknown layer key `{key}` (keys: {})", LAYER_KEYS.join(", "))),
            }
        }
        spec.input = input.filter(|p| !p.as_os_str().is_empty()).ok_or("a layer needs an input file")?;
        Ok(spec)
    }
}

/// The `--layer` flag's value: `FILE,KEY=VALUE,…`, a part without `=` continuing the value
/// before it.
pub fn parse_layer(s: &str) -> Result<LayerSpec, String> {
    let mut parts = s.split(',');
    let input = parts.next().unwrap_or_default().trim();
    if input.contains('=') {
        return Err(format!("'{s}': a layer starts with its input file, then KEY=VALUE pairs"));
    }
    let mut pairs: Vec<(String, String)> = vec![("input".into(), input.into())];
    for part in parts {
        match part.split_once('=') {
            Some((k, v)) => pairs.push((k.trim().replace('-', "_"), v.trim().to_string())),
            None if pairs.len() > 1 => {
                let last = pairs.len() - 1;
                pairs[last].1 = format!("{},{}", pairs[last].1, part.trim());
            }
            None => return Err(format!("'{part}' is not KEY=VALUE")),
        }
    }
    LayerSpec::from_pairs(pairs.iter().map(|(k, v)| (k.as_str(), v.as_str())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flag_reads_its_input_pairs_and_continued_values() {
        let l = parse_layer("rock.png,strength=2,uv_scale=8,4,mask=cloth.png,kind=normal,blend=rnm").unwrap();
        assert_eq!(l.input, PathBuf::from("rock.png"));
        assert_eq!(l.strength, Some(2.0));
        assert_eq!(l.uv_scale, Some([8.0, 4.0]));
        assert_eq!(l.mask, Some(PathBuf::from("cloth.png")));
        assert_eq!((l.kind, l.blend), (Some(LayerKind::Normal), Some(Blend::Rnm)));
        assert_eq!(parse_layer("a.png,uv_scale=8").unwrap().uv_scale, Some([8.0, 8.0]));
        assert!(parse_layer("a.png,bogus=1").unwrap_err().contains("unknown layer key `bogus`"));
        assert!(parse_layer("a.png,strength=x").unwrap_err().starts_with("strength:"));
        assert!(parse_layer("strength=2").is_err());
        assert!(parse_layer("a.png,strength=1,strength=2").unwrap_err().contains("twice"));
    }
}
