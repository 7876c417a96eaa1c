//! Layers: what one added height map or detail normal map contributes to a bake's slopes.
//!
//! Blinn's B_u and B_v are linear in the height, so the normal of a summed surface comes from
//! the summed slopes: B = Σ_i m_i · S_i · ∇(h_i ∘ T_i), each gradient taken on the layer's own
//! grid with its own kernel and edge rules, carried to the output's texels by the chain rule
//! through its transform T_i and the two sizes (`math::layers`). A detail normal map is read as
//! the slopes (−n_x/n_z, −n_y/n_z) it stands for and added the same way, or blended as the
//! engines' UDN, whiteout or RNM formulas do ([`Blend`]).

use super::kernel::Kernel;
use super::settings::{Green, UvTransform};
use super::wrap::Wrap;
use std::str::FromStr;

/// The smallest n_z a detail normal is read with: a texel at or past grazing (n_z ≤ 2⁻¹⁰, 89.94°
/// from the surface normal) reads as the slope 1024·(n_x, n_y), never an infinity or NaN.
pub const MIN_NZ: f32 = 1.0 / 1024.0;

/// How a detail normal-map layer combines with the slopes below it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Blend {
    /// Partial-derivative blending: its slopes are added (exact, as for a height layer).
    #[default]
    Slope,
    /// Unreal's "UDN": normalize(n₁.xy + n₂.xy, n₁.z).
    Udn,
    /// Whiteout: normalize(n₁.xy + n₂.xy, n₁.z · n₂.z).
    Whiteout,
    /// Reoriented normal mapping (Barré-Brisebois and Hill 2012): n₂ rotated onto n₁.
    Rnm,
}

impl Blend {
    /// Its name in flags and scenes.
    pub fn name(self) -> &'static str {
        match self {
            Blend::Slope => "slope",
            Blend::Udn => "udn",
            Blend::Whiteout => "whiteout",
            Blend::Rnm => "rnm",
        }
    }

    /// The shader's `BLEND` value.
    pub fn shader_id(self) -> u32 {
        self as u32
    }
}

impl FromStr for Blend {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        [Blend::Slope, Blend::Udn, Blend::Whiteout, Blend::Rnm]
            .into_iter()
            .find(|b| b.name() == s.to_ascii_lowercase())
            .ok_or_else(|| format!("unknown blend '{s}' (expected slope, udn, whiteout or rnm)"))
    }
}

/// What a layer's input holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LayerKind {
    /// A height map, differentiated with its own kernel.
    #[default]
    Height,
    /// A tangent-space normal map, read as slopes.
    Normal,
}

/// The math of one layer: how its input becomes slopes per output texel.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LayerSettings {
    /// Height map or normal map.
    pub kind: LayerKind,
    /// The height map's gradient kernel (unused by normal maps).
    pub kernel: Kernel,
    /// Edge rule along the layer's columns: its halo and its bilinear neighbours.
    pub wrap_u: Wrap,
    /// Edge rule along its rows.
    pub wrap_v: Wrap,
    /// The slope scale per output axis: B = S · ∇(h ∘ T) for a height layer (h = 1 is S output
    /// texels tall), the weight of a normal map's slopes.
    pub scale: [f64; 2],
    /// The normal map's green convention (unused by height maps).
    pub green: Green,
    /// How a normal map combines (height maps always add their slopes).
    pub blend: Blend,
    /// The texture transform from the output's (u, v) to the layer's (s, t).
    pub uv: UvTransform,
    /// Whether a mask (the output's size, sampled at each output texel) scales its slopes.
    pub masked: bool,
}

impl Default for LayerSettings {
    fn default() -> Self {
        Self {
            kind: LayerKind::Height,
            kernel: Kernel::default(),
            wrap_u: Wrap::Clamp,
            wrap_v: Wrap::Clamp,
            scale: [1.0, 1.0],
            green: Green::Up,
            blend: Blend::Slope,
            uv: UvTransform::IDENTITY,
            masked: false,
        }
    }
}

impl LayerSettings {
    /// Texels of its own grid the gradient reads past each side (0 for normal maps).
    pub fn halo(&self) -> u32 {
        match self.kind {
            LayerKind::Height => self.kernel.halo(),
            LayerKind::Normal => 0,
        }
    }

    /// How `--dry-run` names it.
    pub fn describe(&self) -> String {
        let what = match self.kind {
            LayerKind::Height => format!("height, {}", self.kernel),
            LayerKind::Normal => format!("normal, {}", self.blend.name()),
        };
        let uv = if self.uv.is_identity() { String::new() } else { ", transformed".to_string() };
        let mask = if self.masked { ", masked" } else { "" };
        format!("{what}, wrap {}/{}{uv}{mask}", self.wrap_u, self.wrap_v)
    }
}
