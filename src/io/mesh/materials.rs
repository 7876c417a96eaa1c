//! A high mesh's materials as read: glTF's metallic-roughness materials (their images, samplers
//! and factors) and an OBJ file's MTL materials, as [`HighMaterial`]s whose slots name their
//! textures (decoded, with their mips, only when a bake samples them: [`load_texture`]).

use super::uri::percent_decode;
use crate::error::{Error, Result};

fn bad(path: &Path, message: impl Into<String>) -> Error {
    Error::Decode { path: path.to_path_buf(), message: message.into() }
}
use crate::math::mesh::carried::{HighMaterial, MaterialSlot, TextureRef, TextureSource, TextureWrap};
use crate::math::mesh::texture::{pyramid, TexturePyramid};
use base64::Engine as _;
use std::path::Path;
use std::sync::Arc;

/// Each image of a glTF document, as where its bytes are.
pub(super) fn gltf_images(path: &Path, doc: &gltf::Document, buffers: &[Vec<u8>]) -> Result<Vec<TextureSource>> {
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    doc.images()
        .map(|image| {
            let name = format!("{} image {}", path.display(), image.name().map_or_else(|| image.index().to_string(), |n| format!("'{n}'")));
            match image.source() {
                gltf::image::Source::View { view, .. } => {
                    let data = buffers.get(view.buffer().index()).and_then(|b| b.get(view.offset()..view.offset() + view.length()));
                    let bytes = data.ok_or_else(|| bad(path, format!("{name}: its buffer view is outside its buffer")))?;
                    Ok(TextureSource::Embedded { name, bytes: Arc::new(bytes.to_vec()) })
                }
                gltf::image::Source::Uri { uri, .. } => match uri.strip_prefix("data:") {
                    Some(rest) => {
                        let (_, data) = rest.split_once(";base64,").ok_or_else(|| bad(path, format!("{name}: a data URI that is not base64")))?;
                        let bytes = base64::engine::general_purpose::STANDARD.decode(data).map_err(|e| bad(path, format!("{name}: bad base64: {e}")))?;
                        Ok(TextureSource::Embedded { name, bytes: Arc::new(bytes) })
                    }
                    None => Ok(TextureSource::File(base.join(percent_decode(uri)))),
                },
            }
        })
        .collect()
}

/// A glTF material's slots.
pub(super) fn gltf_material(m: &gltf::Material, images: &[TextureSource]) -> HighMaterial {
    let wrap = |w: gltf::texture::WrappingMode| match w {
        gltf::texture::WrappingMode::ClampToEdge => TextureWrap::Clamp,
        gltf::texture::WrappingMode::MirroredRepeat => TextureWrap::Mirror,
        gltf::texture::WrappingMode::Repeat => TextureWrap::Repeat,
    };
    let texture = |t: gltf::Texture, srgb: bool, channel: Option<u8>| TextureRef {
        source: images[t.source().index()].clone(),
        srgb,
        wrap: [wrap(t.sampler().wrap_s()), wrap(t.sampler().wrap_t())],
        channel,
    };
    let pbr = m.pbr_metallic_roughness();
    let base = pbr.base_color_texture().map(|i| i.texture());
    let mr = pbr.metallic_roughness_texture().map(|i| i.texture());
    let mr_factor = [1.0, pbr.roughness_factor(), pbr.metallic_factor(), 1.0];
    let e = m.emissive_factor();
    let slot = |slot, texture, factor| MaterialSlot { slot, texture, factor };
    let slots = vec![
        slot("base_color", base.clone().map(|t| texture(t, true, None)), pbr.base_color_factor()),
        slot("opacity", base.map(|t| texture(t, true, Some(3))), pbr.base_color_factor()),
        slot("metallic_roughness", mr.clone().map(|t| texture(t, false, None)), mr_factor),
        slot("roughness", mr.clone().map(|t| texture(t, false, Some(1))), mr_factor),
        slot("metallic", mr.map(|t| texture(t, false, Some(2))), mr_factor),
        slot("occlusion", m.occlusion_texture().map(|i| texture(i.texture(), false, Some(0))), [1.0; 4]),
        slot("emissive", m.emissive_texture().map(|i| texture(i.texture(), true, None)), [e[0], e[1], e[2], 1.0]),
    ];
    let name = m.name().map_or_else(|| m.index().map_or_else(|| "default".into(), |i| format!("material {i}")), str::to_string);
    HighMaterial { name, slots }
}

/// The UV set a glTF material's base colour reads (its `texCoord`; 0 without one).
pub(super) fn gltf_uv_set(m: &gltf::Material) -> u32 {
    m.pbr_metallic_roughness().base_color_texture().map_or(0, |i| i.tex_coord())
}

/// An MTL material's slots, its texture files relative to `dir` (the OBJ file's folder). A
/// texture line's options (`-s 1 1 1`, …) are skipped: its last word is the file. Kd is linear,
/// as Blender reads it; the textures of colour (map_Kd, map_Ke, map_Ks) are sRGB.
pub(super) fn obj_material(dir: &Path, m: &tobj::Material) -> HighMaterial {
    let file = |s: &str| s.split_whitespace().last().map(|f| TextureRef {
        source: TextureSource::File(dir.join(f.replace('\\', "/"))),
        srgb: false,
        wrap: [TextureWrap::Repeat; 2],
        channel: None,
    });
    let param = |k: &str| m.unknown_param.get(k).map(String::as_str);
    let number = |k: &str, or: f32| param(k).and_then(|v| v.trim().parse::<f32>().ok()).unwrap_or(or);
    let colour = |t: Option<TextureRef>| t.map(|t| TextureRef { srgb: true, ..t });
    let gray = |t: Option<TextureRef>| t.map(|t| TextureRef { channel: Some(0), ..t });
    let kd = m.diffuse.unwrap_or([1.0; 3]);
    let d = m.dissolve.unwrap_or(1.0);
    let base = colour(m.diffuse_texture.as_deref().and_then(file));
    let base_factor = if base.is_some() { [1.0, 1.0, 1.0, d] } else { [kd[0], kd[1], kd[2], d] };
    let ke = m.emissive.unwrap_or([0.0; 3]);
    let ks = m.specular.unwrap_or([0.0; 3]);
    let (pr, pm) = (number("Pr", 0.5), number("Pm", 0.0));
    let slot = |slot, texture, factor| MaterialSlot { slot, texture, factor };
    let opacity = gray(m.dissolve_texture.as_deref().and_then(file));
    let emissive = colour(param("map_Ke").and_then(file));
    // A texture replaces its number (as Blender's importer connects it).
    let data = |slot, t: Option<TextureRef>, v: f32| {
        let f = if t.is_some() { 1.0 } else { v };
        MaterialSlot { slot, texture: t, factor: [f; 4] }
    };
    let slots = vec![
        slot("base_color", base, base_factor),
        data("opacity", opacity, d),
        data("roughness", gray(param("map_Pr").and_then(file)), pr),
        data("metallic", gray(param("map_Pm").and_then(file)), pm),
        slot("occlusion", gray(param("map_ao").and_then(file)), [1.0; 4]),
        slot("emissive", emissive.clone(), if emissive.is_some() { [1.0; 4] } else { [ke[0], ke[1], ke[2], 1.0] }),
        slot("specular", colour(m.specular_texture.as_deref().and_then(file)), if m.specular_texture.is_some() { [1.0; 4] } else { [ks[0], ks[1], ks[2], 1.0] }),
    ];
    HighMaterial { name: m.name.clone(), slots }
}

/// Decodes `t` and makes its mips; `material` and `slot` name it in errors (which name the file).
pub fn load_texture(t: &TextureRef, material: &str, slot: &str) -> Result<TexturePyramid> {
    let what = |message: String| {
        let path = match &t.source {
            TextureSource::File(p) => p.clone(),
            TextureSource::Embedded { name, .. } | TextureSource::Pixels { name, .. } => name.into(),
        };
        Error::Decode { path, message: format!("material '{material}' ({slot}): {message}") }
    };
    let image = match &t.source {
        TextureSource::File(p) => {
            let bytes = std::fs::read(p).map_err(|e| what(format!("cannot read its texture: {e}")))?;
            image::load_from_memory(&bytes)
        }
        TextureSource::Embedded { bytes, .. } => image::load_from_memory(bytes),
        TextureSource::Pixels { width, height, rgba, .. } => {
            if rgba.len() != 4 * *width as usize * *height as usize || *width == 0 || *height == 0 {
                return Err(what(format!("{} bytes of RGBA for {width}x{height} texels", rgba.len())));
            }
            return Ok(pyramid(*width, *height, rgba.to_vec(), t.srgb));
        }
    }
    .map_err(|e| what(format!("cannot decode its texture: {e}")))?;
    let rgba = image.into_rgba8();
    let (w, h) = rgba.dimensions();
    if w > 16384 || h > 16384 {
        return Err(what(format!("the texture is {w}x{h}; the most a side is 16384")));
    }
    Ok(pyramid(w, h, rgba.into_raw(), t.srgb))
}

/// The texture files a mesh's materials name, where they exist: an OBJ's MTL files (`mtllib`)
/// and their `map_*`, `bump`, `norm` and `disp` files; a `.gltf`'s image files.
pub(super) fn texture_files(path: &Path) -> Vec<std::path::PathBuf> {
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let mut out = Vec::new();
    match ext.as_deref() {
        Some("obj") => {
            let Ok(text) = std::fs::read_to_string(path) else { return out };
            for lib in text.lines().filter_map(|l| l.trim_start().strip_prefix("mtllib ")) {
                let mtl = dir.join(lib.trim());
                let Ok(m) = std::fs::read_to_string(&mtl) else { continue };
                out.push(mtl);
                for line in m.lines().map(str::trim_start) {
                    let key = line.split_whitespace().next().unwrap_or("");
                    if key.starts_with("map_") || matches!(key, "bump" | "norm" | "disp" | "refl") {
                        if let Some(f) = line.split_whitespace().last().filter(|f| *f != key) {
                            out.push(dir.join(f.replace('\\', "/")));
                        }
                    }
                }
            }
        }
        Some("gltf") => {
            if let Ok(g) = std::fs::read(path).map_err(drop).and_then(|b| gltf::Gltf::from_slice(&b).map_err(drop)) {
                for image in g.document.images() {
                    if let gltf::image::Source::Uri { uri, .. } = image.source() {
                        if !uri.starts_with("data:") {
                            out.push(dir.join(percent_decode(uri)));
                        }
                    }
                }
            }
        }
        _ => {}
    }
    out.retain(|p| p.exists());
    out
}
