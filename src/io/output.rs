//! The one output type: a file, what it holds, and so which encoder writes it. A flag
//! (`-o n.png`, `--derivatives d.exr`, `--preview p.png`) or a scene key becomes an [`Output`]
//! once, in the job layer; the encoders take its [`Content`] as it is.

use super::formats::{Compression, EncodeOptions, ExrDepth, OutputFormat, PngBits};
use super::texture::Container;
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// What an output file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Content {
    /// The normal map as OpenEXR (R, G, B in [−1, 1]).
    NormalExr,
    /// The normal map as PNG (RGB codes).
    NormalPng,
    /// B_u, B_v as OpenEXR (f32).
    Derivatives,
    /// A lit preview, RGBA PNG.
    Preview,
    /// The normal map with its mip chain as DDS.
    NormalDds,
    /// The normal map with its mip chain as KTX2.
    NormalKtx2,
    /// The roughness chain as DDS (BC4).
    RoughnessDds,
    /// The roughness chain as KTX2 (BC4).
    RoughnessKtx2,
    /// The roughness chain as OpenEXR (f32, every level).
    RoughnessExr,
    /// The roughness of level 0 as a 16-bit gray PNG.
    RoughnessPng,
    /// Ambient occlusion as OpenEXR (channel Y, f32).
    AoExr,
    /// Ambient occlusion as a gray PNG.
    AoPng,
    /// Mean curvature as OpenEXR (channel Y, f32).
    CurvatureExr,
    /// Mean curvature as a gray PNG.
    CurvaturePng,
    /// A packed texture as PNG (RGB or RGBA, level 0).
    PackPng,
    /// A packed texture as OpenEXR (f32 R, G, B, A, level 0).
    PackExr,
    /// A packed texture as DDS (RGBA8, every level).
    PackDds,
    /// A packed texture as KTX2 (RGBA8, every level).
    PackKtx2,
}

impl Content {
    /// The normal map in the format `path`'s extension names (.exr, .png, .dds or .ktx2).
    pub fn normals_for(path: &Path) -> Result<Content> {
        match Container::of(path) {
            Some(Container::Dds) => return Ok(Content::NormalDds),
            Some(Container::Ktx2) => return Ok(Content::NormalKtx2),
            None => {}
        }
        let Some(format) = OutputFormat::from_path(path) else {
            return Err(Error::Usage(match path.extension().and_then(|e| e.to_str()) {
                Some(ext) => format!("{}: bumpbake cannot write .{ext} files (use .exr, .png, .dds or .ktx2)", path.display()),
                None => format!("{}: no extension; use .exr, .png, .dds or .ktx2", path.display()),
            }));
        };
        Ok(match format {
            OutputFormat::Exr => Content::NormalExr,
            OutputFormat::Png => Content::NormalPng,
        })
    }

    /// The roughness in the format `path`'s extension names.
    pub fn roughness_for(path: &Path) -> std::result::Result<Content, String> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("dds") => Ok(Content::RoughnessDds),
            Some("ktx2") => Ok(Content::RoughnessKtx2),
            Some("exr") => Ok(Content::RoughnessExr),
            Some("png") => Ok(Content::RoughnessPng),
            _ => Err(format!("{}: the roughness is written as .dds, .ktx2, .exr or .png", path.display())),
        }
    }

    /// AO (`curvature` false) or curvature in the format `path`'s extension names.
    pub fn gray_for(path: &Path, curvature: bool) -> std::result::Result<Content, String> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        match (ext.as_deref(), curvature) {
            (Some("exr"), false) => Ok(Content::AoExr),
            (Some("png"), false) => Ok(Content::AoPng),
            (Some("exr"), true) => Ok(Content::CurvatureExr),
            (Some("png"), true) => Ok(Content::CurvaturePng),
            _ => Err(format!("{}: {} is written as .exr or .png", path.display(), if curvature { "curvature" } else { "AO" })),
        }
    }

    /// A packed texture in the format `path`'s extension names.
    pub fn pack_for(path: &Path) -> std::result::Result<Content, String> {
        match (Container::of(path), path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref()) {
            (Some(Container::Dds), _) => Ok(Content::PackDds),
            (Some(Container::Ktx2), _) => Ok(Content::PackKtx2),
            (None, Some("png")) => Ok(Content::PackPng),
            (None, Some("exr")) => Ok(Content::PackExr),
            _ => Err(format!("{}: a packed texture is written as .png, .exr, .dds or .ktx2", path.display())),
        }
    }

    /// Whether it is a packed texture.
    pub fn is_pack(self) -> bool {
        matches!(self, Content::PackPng | Content::PackExr | Content::PackDds | Content::PackKtx2)
    }

    /// The format of a gray map (AO, curvature), `None` for the others.
    pub fn gray_format(self) -> Option<OutputFormat> {
        match self {
            Content::AoExr | Content::CurvatureExr => Some(OutputFormat::Exr),
            Content::AoPng | Content::CurvaturePng => Some(OutputFormat::Png),
            _ => None,
        }
    }

    /// The format of a normal map written from whole rows (EXR, PNG), `None` for the others.
    pub fn normal_format(self) -> Option<OutputFormat> {
        match self {
            Content::NormalExr => Some(OutputFormat::Exr),
            Content::NormalPng => Some(OutputFormat::Png),
            _ => None,
        }
    }

    /// The container of a texture output, the mip chain's bytes.
    pub fn container(self) -> Option<Container> {
        match self {
            Content::NormalDds | Content::RoughnessDds => Some(Container::Dds),
            Content::NormalKtx2 | Content::RoughnessKtx2 => Some(Container::Ktx2),
            _ => None,
        }
    }

    /// Whether the mip chain makes it (a texture, or the roughness in any file).
    pub fn chained(self) -> bool {
        self.container().is_some() || self.is_roughness()
    }

    /// Whether it holds the roughness.
    pub fn is_roughness(self) -> bool {
        matches!(self, Content::RoughnessDds | Content::RoughnessKtx2 | Content::RoughnessExr | Content::RoughnessPng)
    }

    /// The extension its file must have.
    pub fn extension(self) -> &'static str {
        match self {
            Content::NormalExr
            | Content::Derivatives
            | Content::RoughnessExr
            | Content::AoExr
            | Content::CurvatureExr
            | Content::PackExr => "exr",
            Content::NormalPng | Content::Preview | Content::RoughnessPng | Content::AoPng | Content::CurvaturePng | Content::PackPng => {
                "png"
            }
            Content::NormalDds | Content::RoughnessDds | Content::PackDds => "dds",
            Content::NormalKtx2 | Content::RoughnessKtx2 | Content::PackKtx2 => "ktx2",
        }
    }

    /// How it is encoded with `options`, in words (`--timings` and dry runs print it).
    pub fn encoding(self, options: &EncodeOptions) -> String {
        let exr = match options.compression {
            Compression::None => "uncompressed",
            Compression::Rle => "RLE",
            Compression::Zip => "ZIP",
            Compression::Piz => "PIZ",
        };
        match self {
            Content::NormalExr => format!("EXR {} {exr}", if options.depth == ExrDepth::F16 { "f16" } else { "f32" }),
            Content::NormalPng => {
                format!("PNG {}-bit {}", if options.bits == PngBits::Eight { 8 } else { 16 }, options.png_compression.name())
            }
            Content::Derivatives => format!("EXR f32 B_u, B_v {exr}"),
            Content::Preview => "PNG RGBA8 preview".into(),
            Content::NormalDds | Content::NormalKtx2 | Content::RoughnessDds | Content::RoughnessKtx2 => {
                "texture with its mip chain".into()
            }
            Content::RoughnessExr => "EXR f32 roughness, every level".into(),
            Content::RoughnessPng => "PNG 16-bit roughness, level 0".into(),
            Content::AoExr | Content::CurvatureExr => {
                format!("EXR f32 {} {exr}", if self == Content::AoExr { "AO" } else { "curvature" })
            }
            Content::AoPng | Content::CurvaturePng => format!(
                "PNG {}-bit gray {}",
                if options.bits == PngBits::Eight { 8 } else { 16 },
                if self == Content::AoPng { "AO" } else { "curvature" }
            ),
            Content::PackPng => format!("PNG {}-bit packed, level 0", if options.bits == PngBits::Eight { 8 } else { 16 }),
            Content::PackExr => format!("EXR f32 packed {exr}, level 0"),
            Content::PackDds | Content::PackKtx2 => "packed RGBA8 with its mip chain".into(),
        }
    }

    /// Whether the bake's bands feed it as they arrive (a preview, AO and curvature need the
    /// whole map first, and a roughness EXR or PNG its whole chain).
    pub fn streams(self) -> bool {
        !matches!(self, Content::Preview | Content::RoughnessExr | Content::RoughnessPng) && self.gray_format().is_none() && !self.is_pack()
    }
}

/// One file a job writes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Output {
    /// Where it goes.
    pub path: PathBuf,
    /// How reports, the cache and error messages name it: the path as the user gave it, or
    /// relative to a scene's output root.
    pub name: String,
    /// What it holds.
    pub content: Content,
}

impl Output {
    /// An output named by its path.
    pub fn new(path: PathBuf, content: Content) -> Output {
        Output { name: path.display().to_string(), path, content }
    }

    /// Refuses a path whose extension is not the content's.
    pub fn check_extension(&self) -> std::result::Result<(), String> {
        let ext = self.path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        if ext.as_deref() == Some(self.content.extension()) {
            return Ok(());
        }
        Err(match self.content {
            Content::Preview => format!("{}: previews are written as PNG; use a .png name", self.name),
            Content::Derivatives => format!("{}: derivatives are written as OpenEXR; use a .exr name", self.name),
            _ => format!("{}: has the wrong extension for a .{} normal map", self.name, self.content.extension()),
        })
    }
}

/// Whether `a` (which exists) and `b` (which may not yet) name the same file.
pub fn same_file(a: &Path, b: &Path) -> bool {
    let dir = b.parent().map(|p| if p.as_os_str().is_empty() { Path::new(".") } else { p });
    match (a.canonicalize(), dir.and_then(|p| p.canonicalize().ok())) {
        (Ok(a), Some(dir)) => b.file_name().is_some_and(|n| dir.join(n) == a),
        _ => false,
    }
}
