//! What a bake computes, independent of where its input came from or where its output goes.

use crate::math::{Kernel, Wrap};
use std::str::FromStr;

/// Which way the green channel points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Green {
    /// +Y toward the top of the image (OpenGL, Blender, Substance default).
    #[default]
    Up,
    /// +Y toward the bottom of the image (DirectX, Unreal).
    Down,
}

impl FromStr for Green {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "up" | "opengl" | "gl" => Ok(Green::Up),
            "down" | "directx" | "dx" => Ok(Green::Down),
            _ => Err(format!("unknown green convention '{s}' (expected up or down)")),
        }
    }
}

/// The factors that turn kernel gradients (height units per texel) into B_u and B_v.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    /// S_x: B_u = S_x · gx.
    pub x: f64,
    /// S_y: B_v = S_y · gy.
    pub y: f64,
}

impl Scale {
    /// The default strength: one unit of h is as tall as one texel is wide.
    pub const DEFAULT_STRENGTH: f64 = 1.0;

    /// A unitless strength S, the same along both axes.
    pub fn strength(s: f64) -> Self {
        Self { x: s, y: s }
    }

    /// Physical units: h = 1 spans `height_range` world units, a texel is
    /// `texel_size_x` × `texel_size_y` world units.
    pub fn physical(texel_size_x: f64, texel_size_y: f64, height_range: f64) -> Self {
        Self { x: height_range / texel_size_x, y: height_range / texel_size_y }
    }
}

impl Default for Scale {
    fn default() -> Self {
        Self::strength(Self::DEFAULT_STRENGTH)
    }
}

/// The math of one bake: kernel, edges, strength and green convention.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BakeSettings {
    /// Gradient kernel.
    pub kernel: Kernel,
    /// Edge rule along X (columns).
    pub wrap_u: Wrap,
    /// Edge rule along Y (rows).
    pub wrap_v: Wrap,
    /// Gradient scale.
    pub scale: Scale,
    /// Green channel convention of the normal map (does not affect the derivatives).
    pub green: Green,
}

/// Which results a bake produces. Anything not asked for is neither computed nor allocated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Outputs {
    /// The normal map.
    pub normals: bool,
    /// B_u and B_v.
    pub derivatives: bool,
}

impl Outputs {
    /// Only the normal map.
    pub const NORMALS: Outputs = Outputs { normals: true, derivatives: false };
    /// The normal map and the derivatives.
    pub const ALL: Outputs = Outputs { normals: true, derivatives: true };
}
