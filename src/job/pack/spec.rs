//! `--pack OUT=SPEC`: a packed texture, each channel from one source. SPEC is a preset
//! (`gltf`, `orm`, `unreal`, `unity-mask`) or channels `r:SRC,g:SRC,b:SRC,a:SRC`, where a source
//! is `ao`, `roughness`, `smoothness`, `curvature`, `height`, `thickness` (a transfer's), a constant in [0, 1] (`0.5`) or a
//! channel of another file the map's size (`metal.png:r`). Parsed here, for flags and scene keys
//! alike; `crate::job::pack` makes and writes the levels.

use crate::io::Channel;
use std::path::PathBuf;

/// Where one channel of a packed texture comes from.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PackSource {
    /// The job's AO.
    Ao,
    /// The roughness of the mip chain (vMF, level by level).
    Roughness,
    /// 1 − roughness.
    Smoothness,
    /// The job's curvature.
    Curvature,
    /// The heights as decoded (clamped to [0, 1] where the container needs it).
    Height,
    /// A transfer's thickness over [0, D] (`--thickness-distance`).
    Thickness,
    /// A constant.
    Constant(f32),
    /// A channel of another file, the map's size.
    File(PathBuf, #[serde(skip)] Channel, String),
}

impl PackSource {
    /// Whether it needs the mip chain's roughness.
    pub fn is_roughness(&self) -> bool {
        matches!(self, PackSource::Roughness | PackSource::Smoothness)
    }

    /// Its name in plans and errors.
    pub fn name(&self) -> String {
        match self {
            PackSource::Ao => "ao".into(),
            PackSource::Roughness => "roughness".into(),
            PackSource::Smoothness => "smoothness".into(),
            PackSource::Curvature => "curvature".into(),
            PackSource::Height => "height".into(),
            PackSource::Thickness => "thickness".into(),
            PackSource::Constant(v) => crate::vocab::shortest(*v as f64),
            PackSource::File(p, _, c) => format!("{}:{c}", p.display()),
        }
    }
}

/// One `--pack`: the file and its channels, R first (three, or four with alpha).
#[derive(Debug, Clone, PartialEq)]
pub struct PackSpec {
    /// The packed texture.
    pub path: PathBuf,
    /// Its channels' sources, R, G, B and, where given, A.
    pub channels: Vec<PackSource>,
}

/// The presets: glTF's occlusion–roughness–metallic (metallic 0), Unreal's ORM (the same), and
/// Unity HDRP's mask map (metallic 0, AO, detail mask 1, smoothness).
pub const PRESETS: &[(&str, &str)] = &[
    ("gltf", "r:ao,g:roughness,b:0"),
    ("orm", "r:ao,g:roughness,b:0"),
    ("unreal", "r:ao,g:roughness,b:0"),
    ("unity-mask", "r:0,g:ao,b:1,a:smoothness"),
];

/// Parses `OUT=SPEC` (see the module).
pub fn parse_pack(s: &str) -> Result<PackSpec, String> {
    let (path, spec) = s.rsplit_once('=').ok_or_else(|| format!("expected OUT=PRESET or OUT=r:SRC,g:SRC,…, not '{s}'"))?;
    if path.is_empty() {
        return Err(format!("no file before '=' in '{s}'"));
    }
    let spec = spec.trim();
    let channels_text = match PRESETS.iter().find(|(name, _)| *name == spec) {
        Some((_, text)) => *text,
        None if !spec.contains(':') => {
            let names: Vec<&str> = PRESETS.iter().map(|(n, _)| *n).collect();
            return Err(format!("unknown preset '{spec}' ({}), or give channels r:SRC,g:SRC,b:SRC,a:SRC", names.join(", ")));
        }
        None => spec,
    };
    let mut slots: [Option<PackSource>; 4] = Default::default();
    for part in channels_text.split(',') {
        let (channel, source) = part.trim().split_once(':').ok_or_else(|| format!("'{part}': expected CHANNEL:SOURCE, as r:ao"))?;
        let index = match channel.trim() {
            "r" => 0,
            "g" => 1,
            "b" => 2,
            "a" => 3,
            other => return Err(format!("unknown channel '{other}' (r, g, b or a)")),
        };
        if slots[index].is_some() {
            return Err(format!("channel {channel} is given twice"));
        }
        slots[index] = Some(parse_source(source.trim())?);
    }
    // Unnamed colour channels are 0; without an alpha the texture has none.
    let count = if slots[3].is_some() { 4 } else { 3 };
    let channels = slots.into_iter().take(count).map(|s| s.unwrap_or(PackSource::Constant(0.0))).collect();
    Ok(PackSpec { path: PathBuf::from(path), channels })
}

fn parse_source(s: &str) -> Result<PackSource, String> {
    match s {
        "ao" => return Ok(PackSource::Ao),
        "roughness" => return Ok(PackSource::Roughness),
        "smoothness" => return Ok(PackSource::Smoothness),
        "curvature" => return Ok(PackSource::Curvature),
        "height" => return Ok(PackSource::Height),
        "thickness" => return Ok(PackSource::Thickness),
        _ => {}
    }
    if let Ok(v) = s.parse::<f64>() {
        if !(0.0..=1.0).contains(&v) {
            return Err(format!("a constant channel must lie in 0…1, not {s}"));
        }
        return Ok(PackSource::Constant(v as f32));
    }
    if let Some((file, channel)) = s.rsplit_once(':') {
        let parsed: Channel = channel.parse().map_err(|e: String| format!("{s}: {e}"))?;
        return Ok(PackSource::File(PathBuf::from(file), parsed, channel.to_string()));
    }
    Err(format!("unknown source '{s}' (ao, roughness, smoothness, curvature, height, thickness, a number in 0…1, or FILE:CHANNEL)"))
}

/// The sources a job's packs may read: a bake of the height map its own surface's (no mesh, no
/// thickness), a transfer its rays' and its high mesh's (AO, thickness and curvature, no
/// heights); roughness,
/// constants and file channels either. The message names the first source refused.
pub fn check_sources(packs: &[PackSpec], mesh: bool, transfer: bool) -> Result<(), String> {
    let mut sources = packs.iter().flat_map(|p| p.channels.iter());
    if transfer {
        return match sources.find(|s| matches!(s, PackSource::Height)) {
            Some(s) => Err(format!("a transfer packs ao, thickness, curvature, roughness, smoothness, constants and file channels, not {}", s.name())),
            None => Ok(()),
        };
    }
    if mesh && !packs.is_empty() {
        return Err("packs the maps of the height map's own surface; bake it without --mesh".into());
    }
    match sources.any(|s| *s == PackSource::Thickness) {
        true => Err("thickness comes from a transfer's rays (bumpbake transfer --pack)".into()),
        false => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_and_channels_parse_and_mistakes_are_named() {
        let p = parse_pack("orm.png=gltf").unwrap();
        assert_eq!(p.path, PathBuf::from("orm.png"));
        assert_eq!(p.channels, vec![PackSource::Ao, PackSource::Roughness, PackSource::Constant(0.0)]);
        let u = parse_pack("m.dds=unity-mask").unwrap();
        assert_eq!(u.channels.len(), 4);
        assert_eq!(u.channels[3], PackSource::Smoothness);
        let c = parse_pack("x.exr=g:curvature,a:metal.png:r").unwrap();
        assert_eq!(c.channels[0], PackSource::Constant(0.0));
        assert_eq!(c.channels[3], PackSource::File("metal.png".into(), Channel::R, "r".into()));
        assert!(parse_pack("x.png=glft").unwrap_err().contains("unknown preset 'glft'"));
        assert!(parse_pack("x.png=r:ao,r:height").unwrap_err().contains("given twice"));
        assert!(parse_pack("x.png=q:ao").unwrap_err().contains("unknown channel 'q'"));
        assert!(parse_pack("x.png=r:dirt").unwrap_err().contains("unknown source 'dirt'"));
        assert!(parse_pack("x.png=r:1.5").unwrap_err().contains("0…1"));
        assert!(parse_pack("x.png").unwrap_err().contains("expected OUT="));
    }
}
