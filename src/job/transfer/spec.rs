//! Every setting of one high-to-low transfer ([`TransferSpec`]: the flags of `bumpbake transfer`
//! and a transfer job's scene keys), and `--size`'s parser. `crate::job::transfer` resolves and runs it.

use crate::job::settings::TextureSpec;
use crate::vocab::Green;
use std::path::PathBuf;

/// Every setting of one transfer: the flags of `bumpbake transfer`.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct TransferSpec {
    /// Output normal map; the extension picks the format (.exr, .png, or a texture with its
    /// mip chain: .dds, .ktx2). Repeat for several.
    #[cfg_attr(feature = "cli", arg(short, long = "output", value_name = "OUT"))]
    pub output: Vec<PathBuf>,

    /// The map's size, W or WxH [default: 2048].
    #[cfg_attr(feature = "cli", arg(long, value_name = "W[xH]", value_parser = parse_size))]
    pub size: Option<[u32; 2]>,

    /// How far in front of the low surface rays start, along its normal, in the meshes' units
    /// [default: 1% of the high mesh's bounding-box diagonal].
    #[cfg_attr(feature = "cli", arg(long, value_name = "F", allow_negative_numbers = true, value_parser = crate::job::settings::numbers::parse_f32_range))]
    pub ray_front: Option<f64>,

    /// How far behind the low surface rays reach [default: 1% of the high mesh's diagonal].
    #[cfg_attr(feature = "cli", arg(long, value_name = "B", allow_negative_numbers = true, value_parser = crate::job::settings::numbers::parse_f32_range))]
    pub ray_back: Option<f64>,

    /// More high meshes, each file's parts added to HIGH's (a PLY file is one part, named by its
    /// stem, for --match name). Repeat for several.
    #[cfg_attr(feature = "cli", arg(long = "high", value_name = "HIGH"))]
    pub high: Vec<PathBuf>,

    /// Pair parts: `name` gives a low part X_low (or X) only the high part X_high (OBJ o/g
    /// names, glTF node names, PLY file stems); `none` lets every ray see the whole high mesh
    /// [default: none].
    #[cfg_attr(feature = "cli", arg(long = "match", value_name = "HOW", value_parser = ["none", "name"]))]
    pub match_parts: Option<String>,

    /// A cage: the low mesh's vertices and triangles in the same order, pushed outward; rays
    /// start at its matching point and aim at the low surface (--ray-front is not used).
    #[cfg_attr(feature = "cli", arg(long, value_name = "CAGE"))]
    pub cage: Option<PathBuf>,

    /// Normal space: tangent (the low mesh's MikkTSpace frame) or object [default: tangent].
    #[cfg_attr(feature = "cli", arg(long, value_name = "SPACE", value_parser = ["tangent", "object"]))]
    pub space: Option<String>,

    /// Tangent space's frame, as the engine decodes it: mikktspace (T and N interpolated, B =
    /// w·cross(N, T) per pixel: glTF, Blender, Unreal, Unity, Godot), vertex-bitangent (B per
    /// vertex, interpolated) or orthonormal (Gram–Schmidt) [default: mikktspace].
    #[cfg_attr(feature = "cli", arg(long, value_name = "F"))]
    pub tangent_frame: Option<String>,

    /// Where rays point: averaged (the normal averaged over the corners at a position, so hard
    /// edges cast no seam; the shading keeps the split normals) or mesh (each corner's own)
    /// [default: averaged].
    #[cfg_attr(feature = "cli", arg(long, value_name = "R"))]
    pub ray_normals: Option<String>,

    /// Hits where the high normal faces away from the ray's origin: ignore (skip them and go on,
    /// for the normals' and AO's rays) or hit [default: ignore].
    #[cfg_attr(feature = "cli", arg(long, value_name = "B"))]
    pub backfaces: Option<String>,

    /// Tangent space's +Y: up (OpenGL, Blender) or down (DirectX) [default: up].
    #[cfg_attr(feature = "cli", arg(long, value_name = "DIR"))]
    pub green: Option<Green>,

    /// Rays a texel: 1, 4, 9, 16 or 64 stratified positions, their normals averaged
    /// [default: 1, the texel centre].
    #[cfg_attr(feature = "cli", arg(long, value_name = "N"))]
    pub samples: Option<u32>,

    /// Edge padding in texels, 0…256 [default: 16].
    #[cfg_attr(feature = "cli", arg(long, value_name = "N"))]
    pub padding: Option<u32>,

    /// Write the misses: a gray PNG, white where a texel's rays missed the high mesh.
    #[cfg_attr(feature = "cli", arg(long, value_name = "M.png"))]
    pub misses: Option<PathBuf>,

    /// Write the hit distance from the low surface, positive towards the cage: .exr in the
    /// meshes' units, or .png over [-B, F] (printed).
    #[cfg_attr(feature = "cli", arg(long, value_name = "H"))]
    pub height: Option<PathBuf>,

    /// Write the ambient occlusion from the hits: the unoccluded fraction of --ao-rays rays
    /// cosine-distributed about the high normal, 1 in the open (.png 16-bit or .exr).
    #[cfg_attr(feature = "cli", arg(long, value_name = "AO"))]
    pub ao: Option<PathBuf>,

    /// Rays a texel for --ao, --thickness and --bent-normals, 1…4096, shared by its samples
    /// [default: 64].
    #[cfg_attr(feature = "cli", arg(long, value_name = "N"))]
    pub ao_rays: Option<u32>,

    /// A hit within this distance occludes an AO ray [default: 10% of the high mesh's
    /// bounding-box diagonal].
    #[cfg_attr(feature = "cli", arg(long, value_name = "D", allow_negative_numbers = true, value_parser = crate::job::settings::numbers::parse_f32_range))]
    pub ao_distance: Option<f64>,

    /// What occludes AO's rays under --match name: own (the texel's part) or all (every
    /// part) [default: own].
    #[cfg_attr(feature = "cli", arg(long, value_name = "SCOPE", value_parser = ["own", "all"]))]
    pub ao_scope: Option<String>,

    /// Write the thickness: the mean over the rays, cosine-distributed into the high mesh, of
    /// min(distance to its far side, D): .exr in the meshes' units, or .png over [0, D].
    #[cfg_attr(feature = "cli", arg(long, value_name = "T"))]
    pub thickness: Option<PathBuf>,

    /// D: how far thickness rays reach [default: 10% of the high mesh's diagonal].
    #[cfg_attr(feature = "cli", arg(long, value_name = "D", allow_negative_numbers = true, value_parser = crate::job::settings::numbers::parse_f32_range))]
    pub thickness_distance: Option<f64>,

    /// Write the bent normals: the mean unoccluded direction of AO's rays, in the map's space,
    /// encoded as the normal map is (.png or .exr).
    #[cfg_attr(feature = "cli", arg(long, value_name = "BN"))]
    pub bent_normals: Option<PathBuf>,

    /// Write the high mesh's vertex colours at the hits, interpolated in linear light (PLY's
    /// and OBJ's are sRGB as stored, glTF's COLOR_0 linear): .png sRGB, .exr linear, or .dds or
    /// .ktx2 (RGBA8 with its mip chain).
    #[cfg_attr(feature = "cli", arg(long, value_name = "C"))]
    pub color: Option<PathBuf>,

    /// Write the high mesh's base colour at the hits: each material's texture (glTF
    /// baseColorTexture, MTL map_Kd) through the high UVs times its factor (or Kd), bilinear in
    /// linear light at the mip of the texel's footprint: .png sRGB or .exr linear.
    #[cfg_attr(feature = "cli", arg(long, value_name = "A"))]
    pub albedo: Option<PathBuf>,

    /// Write another slot of the high mesh's materials through its UVs, as --albedo does:
    /// NAME=FILE, NAME one of roughness, metallic, metallic_roughness, occlusion, emissive,
    /// opacity, specular (or base_color); written as the texture is (sRGB for colour, linear
    /// for data). Repeat for several (four slots at most, --albedo's included).
    #[cfg_attr(feature = "cli", arg(long, value_name = "NAME=FILE"))]
    pub high_texture: Vec<String>,

    /// Write one flat colour per high material, hashed from its name (--json lists them):
    /// .png or .exr.
    #[cfg_attr(feature = "cli", arg(long, value_name = "M"))]
    pub material_id: Option<PathBuf>,

    /// Write one flat colour per high part (OBJ o/g, glTF node, PLY file), hashed from its
    /// name (--json lists them): .png or .exr.
    #[cfg_attr(feature = "cli", arg(long, value_name = "O"))]
    pub object_id: Option<PathBuf>,

    /// Write one flat colour per UV island of the low mesh: .png or .exr.
    #[cfg_attr(feature = "cli", arg(long, value_name = "U"))]
    pub uv_islands: Option<PathBuf>,

    /// Write the high mesh's mean curvature at the hits, positive where convex: .exr in
    /// 1/units, or .png over [-K, K] (--curvature-range, printed).
    #[cfg_attr(feature = "cli", arg(long, value_name = "K"))]
    pub curvature: Option<PathBuf>,

    /// K: the curvature a PNG (or a pack) maps to 1, -K to 0 [default: the 99th percentile of
    /// |H| over the covered texels].
    #[cfg_attr(feature = "cli", arg(long, value_name = "K", value_parser = crate::job::settings::numbers::parse_f32_range))]
    pub curvature_range: Option<f64>,

    /// Also write a packed texture, as bake --pack does: OUT=PRESET (gltf, orm, unreal,
    /// unity-mask) or OUT=r:SRC,g:SRC,b:SRC,a:SRC, SRC one of ao, thickness (over [0, D]),
    /// curvature (over [-K, K]), roughness, smoothness, a number in 0…1 or FILE:CHANNEL.
    /// Repeat for several.
    #[cfg_attr(feature = "cli", arg(long, value_name = "OUT=SPEC", value_parser = crate::job::pack::spec::parse_pack))]
    pub pack: Vec<crate::job::pack::spec::PackSpec>,

    /// Write the hit positions, object space, as a 3-channel f32 .exr.
    #[cfg_attr(feature = "cli", arg(long, value_name = "P.exr"))]
    pub position: Option<PathBuf>,

    /// Write a lit preview of the low mesh shaded by the transferred map (PNG), as `bake --mesh
    /// --preview` draws it, in the albedo's colours (else the vertex colours') where they are
    /// made.
    #[cfg_attr(feature = "cli", arg(long, value_name = "PREVIEW.png"))]
    pub preview: Option<PathBuf>,

    /// With --preview: direction from the mesh toward the camera, X,Y,Z (object space)
    /// [default: 0.6,0.5,1].
    #[cfg_attr(feature = "cli", arg(long, value_name = "X,Y,Z", value_parser = crate::job::settings::numbers::parse_vec3, allow_negative_numbers = true))]
    pub view_from: Option<[f64; 3]>,

    /// How the normal map's files are encoded, as for `bake`: EXR, PNG, DDS/KTX2 and the
    /// roughness chain.
    #[cfg_attr(feature = "cli", command(flatten))]
    pub textures: TextureSpec,
}

/// `--size`: W or WxH, each side 1…16384.
pub(crate) fn parse_size(s: &str) -> std::result::Result<[u32; 2], String> {
    let parse = |v: &str| v.trim().parse::<u32>().map_err(|_| format!("'{s}' is not a size (W or WxH)"));
    let [w, h] = match s.split_once(['x', 'X']) {
        Some((w, h)) => [parse(w)?, parse(h)?],
        None => [parse(s)?; 2],
    };
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err(format!("size {s}: each side must be 1…16384 texels"));
    }
    Ok([w, h])
}

/// The command's flags as a clap command, for the tests that hold each scene key to its flag.
#[cfg(all(feature = "cli", feature = "internals"))]
pub fn transfer_command() -> clap::Command {
    <TransferSpec as clap::Args>::augment_args(clap::Command::new("transfer").no_binary_name(true).disable_help_flag(true))
}
