//! [`JobSpec`]: every setting a bake can take, with one name each. The command line fills it
//! through clap (`bumpbake bake --strength 4`), a scene fills it from a TOML table
//! (`strength = 4`, see [`crate::job::settings::table`]): a scene key is the flag's long name with `_` for `-`,
//! parsed by the same parser. Nothing here has a default or a rule; [`crate::job::resolve()`] holds
//! them all, so a setting left out reads as `None` from either door.

use crate::io::Channel;
use crate::job::settings::TextureSpec;
use crate::vocab::Green;
use crate::vocab::{Kernel, Wrap};
use std::path::PathBuf;

pub use crate::job::settings::numbers::{parse_f32_range, parse_finite, parse_pair, parse_vec3};
#[cfg(feature = "cli")]
use crate::job::settings::numbers::{parse_f32_value, parse_texel_size};

/// The surface a height map perturbs (`--surface`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum SurfaceArg {
    /// Tangent space, or the frame of `--tangent-s`/`--tangent-t`.
    Flat,
    /// A lat/long map on a sphere: object-space normals.
    Sphere,
}

/// What a mesh bake's normals are relative to (`--space`), and what a preview reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum SpaceArg {
    /// Tangent space.
    Tangent,
    /// Object space.
    Object,
}

/// What a preview shows the map on (`--view`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum ViewArg {
    /// A plane, one pixel per texel.
    Plane,
    /// A sphere, the map wrapped lat/long around it.
    Sphere,
}

/// The mesh preview's camera (`--projection`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum ProjectionArg {
    /// A pinhole camera with `--fov`.
    Perspective,
    /// Parallel rays.
    Orthographic,
}

/// Every setting of one bake. Each field is a flag of `bumpbake bake` and a key of a scene's
/// `[defaults]` and `[[job]]` tables; `None` (or `false`, or empty) means not given. (The field
/// docs are the flags' help text, value names like `X[,Y]` included, not links.)
#[allow(rustdoc::broken_intra_doc_links)]
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct JobSpec {
    /// Output normal map; the extension picks the format (.exr, .png, or a texture with its
    /// mip chain: .dds, .ktx2). Repeat for several.
    #[cfg_attr(feature = "cli", arg(short, long = "output", value_name = "OUT"))]
    pub output: Vec<PathBuf>,

    /// Also write the scaled derivatives B_u, B_v to this EXR (channels B_u, B_v, f32).
    #[cfg_attr(feature = "cli", arg(long, value_name = "D.exr"))]
    pub derivatives: Option<PathBuf>,

    /// Also render a lit preview of the result (plane, or sphere for --surface sphere).
    #[cfg_attr(feature = "cli", arg(long, value_name = "PREVIEW.png"))]
    pub preview: Option<PathBuf>,

    /// AO and curvature.
    #[cfg_attr(feature = "cli", command(flatten))]
    pub maps: SurfaceMapSpec,

    /// Also write a packed texture: OUT=PRESET (gltf, orm, unreal, unity-mask) or
    /// OUT=r:SRC,g:SRC,b:SRC,a:SRC, SRC one of ao, roughness, smoothness, curvature, height, a
    /// number in 0…1 or FILE:CHANNEL; .png, .exr, .dds or .ktx2 (RGBA8 with mips). Repeat for
    /// several.
    #[cfg_attr(feature = "cli", arg(long, value_name = "OUT=SPEC", value_parser = crate::job::pack::spec::parse_pack))]
    pub pack: Vec<crate::job::pack::spec::PackSpec>,

    /// Gradient kernel: forward, central, prewitt, sobel, scharr (3×3), central4 or smooth5
    /// (5-tap, fourth order) [default: sobel].
    #[cfg_attr(feature = "cli", arg(short, long, value_name = "K"))]
    pub kernel: Option<Kernel>,

    /// Slope scale: B = S·gradient, i.e. h = 1 is S texels tall [default: 1].
    #[cfg_attr(feature = "cli", arg(short, long, value_name = "S", value_parser = parse_f32_range, allow_negative_numbers = true))]
    pub strength: Option<f64>,

    /// World units per texel, X[,Y] (non-square allowed); needs --height-range.
    #[cfg_attr(feature = "cli", arg(long, value_name = "X[,Y]", value_parser = parse_texel_size))]
    pub texel_size: Option<[f64; 2]>,

    /// World units spanned by h from 0 to 1; with --texel-size, or alone with --surface sphere
    /// [sphere default: 0.05].
    #[cfg_attr(feature = "cli", arg(long, value_name = "H", value_parser = parse_f32_range, allow_negative_numbers = true))]
    pub height_range: Option<f64>,

    /// Surface: flat (tangent space, or the frame of --tangent-s/--tangent-t) or sphere
    /// (lat/long map, object-space normals) [default: flat].
    #[cfg_attr(feature = "cli", arg(long, value_name = "S"))]
    pub surface: Option<SurfaceArg>,

    /// Sphere radius in world units [default: 1].
    #[cfg_attr(feature = "cli", arg(long, value_name = "R", value_parser = parse_finite))]
    pub radius: Option<f64>,

    /// Flat frame: P_s, the surface tangent per texel along +X, as X,Y,Z [default: 1,0,0].
    #[cfg_attr(feature = "cli", arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_negative_numbers = true))]
    pub tangent_s: Option<[f64; 3]>,

    /// Flat frame: P_t, the surface tangent per texel along +Y (up), as X,Y,Z [default: 0,1,0].
    #[cfg_attr(feature = "cli", arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_negative_numbers = true))]
    pub tangent_t: Option<[f64; 3]>,

    /// Texture transform: repeats of the bump map along u and v, SU[,SV] (implies --wrap repeat).
    #[cfg_attr(feature = "cli", arg(long, value_name = "SU[,SV]", value_parser = parse_pair, allow_negative_numbers = true))]
    pub uv_scale: Option<[f64; 2]>,

    /// Texture transform: offset in bump-map units, OU,OV.
    #[cfg_attr(feature = "cli", arg(long, value_name = "OU,OV", value_parser = parse_pair, allow_negative_numbers = true))]
    pub uv_offset: Option<[f64; 2]>,

    /// Texture transform: counter-clockwise rotation of the bump map, degrees.
    #[cfg_attr(feature = "cli", arg(long, value_name = "DEG", value_parser = parse_finite, allow_negative_numbers = true))]
    pub uv_rotate: Option<f64>,

    /// Edge rule for both axes: clamp, repeat or mirror [default: clamp; repeat with a texture
    /// transform; the sphere repeats in longitude and continues across the poles].
    #[cfg_attr(feature = "cli", arg(long, value_name = "MODE"))]
    pub wrap: Option<Wrap>,

    /// Edge rule along X (columns), overriding --wrap.
    #[cfg_attr(feature = "cli", arg(long, value_name = "MODE"))]
    pub wrap_u: Option<Wrap>,

    /// Edge rule along Y (rows), overriding --wrap.
    #[cfg_attr(feature = "cli", arg(long, value_name = "MODE"))]
    pub wrap_v: Option<Wrap>,

    /// Green channel: up (OpenGL) or down (DirectX) [default: up].
    #[cfg_attr(feature = "cli", arg(long, value_name = "DIR"))]
    pub green: Option<Green>,

    /// Use 1 − h (float input: −h): black is high.
    #[cfg_attr(feature = "cli", arg(long))]
    pub invert: bool,

    /// Decode the sRGB transfer function of 8/16-bit input first (default: linear).
    #[cfg_attr(feature = "cli", arg(long))]
    pub srgb: bool,

    /// Replace NaN and ±Inf heights with V and say how many (default: refuse such a map).
    #[cfg_attr(feature = "cli", arg(long, value_name = "V", value_parser = parse_f32_value, allow_negative_numbers = true))]
    pub replace_nonfinite: Option<f32>,

    /// Channel holding the heights: r, g, b, a or luma (default; EXR: Y, else R).
    #[cfg_attr(feature = "cli", arg(long, value_name = "C"))]
    pub channel: Option<Channel>,

    /// How the normal map's files are encoded: EXR, PNG, DDS/KTX2 and the roughness chain.
    #[cfg_attr(feature = "cli", command(flatten))]
    pub textures: TextureSpec,

    /// An artist's roughness map (perceptual, the height map's size) for level 0 instead of
    /// --base-roughness; each level averages it over its footprint.
    #[cfg_attr(feature = "cli", arg(long, value_name = "MAP"))]
    pub roughness_in: Option<PathBuf>,

    /// Bake for this mesh (.gltf, .glb or .obj): normals in its UV layout, object space by
    /// default; texels outside its triangles are padded, then background.
    #[cfg_attr(feature = "cli", arg(long, value_name = "MODEL"))]
    pub mesh: Option<PathBuf>,

    /// With --mesh: object (normals in the mesh's coordinates) or tangent (the core bake,
    /// masked and padded by the mesh) [default: object].
    #[cfg_attr(feature = "cli", arg(long, value_name = "SPACE"))]
    pub space: Option<SpaceArg>,

    /// With --mesh: dilate the UV islands by N texels into the background (0…256) [default: 16].
    #[cfg_attr(feature = "cli", arg(long, value_name = "N"))]
    pub padding: Option<u32>,

    /// With --mesh --preview: perspective or orthographic [default: perspective].
    #[cfg_attr(feature = "cli", arg(long, value_name = "P"))]
    pub projection: Option<ProjectionArg>,

    /// With --mesh --preview: direction from the mesh toward the camera, X,Y,Z (object space)
    /// [default: 0.6,0.5,1].
    #[cfg_attr(feature = "cli", arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_negative_numbers = true))]
    pub view_from: Option<[f64; 3]>,

    /// With --mesh --preview and perspective: vertical field of view, degrees [default: 35].
    #[cfg_attr(feature = "cli", arg(long, value_name = "DEG", value_parser = parse_finite))]
    pub fov: Option<f64>,

    /// Add a layer to the slopes: FILE,KEY=VALUE,… with keys kind (height|normal), channel,
    /// invert, srgb, kernel, wrap, wrap_u, wrap_v, strength, height_range, texel_size,
    /// uv_scale, uv_offset, uv_rotate, mask (the output's size), green, blend
    /// (slope|udn|whiteout|rnm); see the README's "Layers". Repeat for several, applied in order.
    #[cfg_attr(feature = "cli", arg(long = "layer", value_name = "FILE,KEY=V,…", value_parser = crate::job::layers::spec::parse_layer))]
    pub layer: Vec<crate::job::layers::spec::LayerSpec>,

    /// The preview's light, material and view.
    #[cfg_attr(feature = "cli", command(flatten))]
    pub light: LightSpec,
}

/// AO and curvature: settings of a bake and of a height job (`bumpbake height`), the same flags
/// and keys for both.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct SurfaceMapSpec {
    /// Also write the ambient occlusion of the heights (`height`: of the heights it integrates):
    /// .exr (f32) or .png (gray, --bits); see docs/ao.md.
    #[cfg_attr(feature = "cli", arg(long, value_name = "AO"))]
    pub ao: Option<PathBuf>,

    /// AO: occluders count within R texels (world units with --texel-size), 1…4096 texels
    /// [default: 32].
    #[cfg_attr(feature = "cli", arg(long, value_name = "R", value_parser = parse_finite, allow_negative_numbers = true))]
    pub ao_radius: Option<f64>,

    /// AO: slices through each texel, each searched for its two opposite horizons, 1…1024
    /// [default: 16].
    #[cfg_attr(feature = "cli", arg(long, value_name = "D"))]
    pub ao_directions: Option<u32>,

    /// Also write the mean curvature, 0.5 where flat, 1 on a sphere of --curvature-radius (hills
    /// light, cavities dark; `height`: straight from the normals): .exr (f32) or .png (gray).
    #[cfg_attr(feature = "cli", arg(long, value_name = "C"))]
    pub curvature: Option<PathBuf>,

    /// Curvature: the radius of the sphere that reads white, texels (world units with
    /// --texel-size) [default: 8].
    #[cfg_attr(feature = "cli", arg(long, value_name = "R", value_parser = parse_finite, allow_negative_numbers = true))]
    pub curvature_radius: Option<f64>,
}

/// A preview's light, material and view: settings of a job, and of `bumpbake preview`.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct LightSpec {
    /// Preview: plane (one pixel per texel) or sphere (the map wrapped lat/long around a sphere)
    /// [default: plane; sphere for --surface sphere bakes].
    #[cfg_attr(feature = "cli", arg(long, value_name = "V"))]
    pub view: Option<ViewArg>,

    /// Preview: side of the sphere view in pixels [default: 512].
    #[cfg_attr(feature = "cli", arg(long = "preview-size", value_name = "N"))]
    pub preview_size: Option<u32>,

    /// Preview: direction toward the light, X,Y,Z (+X right, +Y up, +Z toward the viewer)
    /// [default: -0.4,0.6,0.7].
    #[cfg_attr(feature = "cli", arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_negative_numbers = true))]
    pub light: Option<[f64; 3]>,

    /// Preview: light colour, linear R,G,B [default: 1,1,1].
    #[cfg_attr(feature = "cli", arg(long, value_name = "R,G,B", value_parser = parse_vec3))]
    pub light_colour: Option<[f64; 3]>,

    /// Preview: diffuse albedo, linear R,G,B [default: 0.72,0.72,0.72].
    #[cfg_attr(feature = "cli", arg(long, value_name = "R,G,B", value_parser = parse_vec3))]
    pub albedo: Option<[f64; 3]>,

    /// Preview: ambient light [default: 0.08].
    #[cfg_attr(feature = "cli", arg(long, value_name = "A", value_parser = parse_finite))]
    pub ambient: Option<f64>,

    /// Preview: Blinn–Phong specular strength [default: 0.35].
    #[cfg_attr(feature = "cli", arg(long, value_name = "K", value_parser = parse_finite))]
    pub specular: Option<f64>,

    /// Preview: Blinn–Phong exponent [default: 48].
    #[cfg_attr(feature = "cli", arg(long, value_name = "P", value_parser = parse_finite))]
    pub shininess: Option<f64>,

    /// Preview: sphere longitude facing the viewer, degrees [default: 0].
    #[cfg_attr(feature = "cli", arg(long, value_name = "DEG", value_parser = parse_finite, allow_negative_numbers = true))]
    pub yaw: Option<f64>,
}

/// The clap command that parses a [`JobSpec`] from flags, with no binary name: the command
/// line's door (scenes read their tables without it, `crate::job::settings::table`); the parity tests' side.
#[cfg(all(feature = "cli", feature = "internals"))]
pub fn spec_command() -> clap::Command {
    <JobSpec as clap::Args>::augment_args(clap::Command::new("job").no_binary_name(true).disable_help_flag(true))
}
