//! What a bake computes, independent of where its input came from or where its output goes.

use super::kernel::Kernel;
use super::wrap::Wrap;
use std::str::FromStr;

/// Which way the green channel points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize)]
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
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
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

/// Which of the scale's inputs a [`Scale::resolve`] error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScaleKey {
    /// The unitless strength.
    Strength,
    /// The texel size.
    TexelSize,
    /// The height range.
    HeightRange,
}

impl ScaleKey {
    /// The setting's name in scenes (its flag is the same with `-` for `_`).
    pub fn name(self) -> &'static str {
        match self {
            ScaleKey::Strength => "strength",
            ScaleKey::TexelSize => "texel_size",
            ScaleKey::HeightRange => "height_range",
        }
    }
}

impl Scale {
    /// The sphere's default height range, world units per unit of h.
    pub const DEFAULT_SPHERE_HEIGHT_RANGE: f64 = 0.05;

    /// The scale from what a user gave: a strength, or a texel size (X, Y) with a height range,
    /// or on the sphere a height range alone; the defaults where nothing is given. Errors name
    /// the input at fault.
    pub fn resolve(
        strength: Option<f64>,
        texel_size: Option<[f64; 2]>,
        height_range: Option<f64>,
        sphere: bool,
    ) -> Result<Scale, (ScaleKey, String)> {
        for (key, v) in [(ScaleKey::Strength, strength), (ScaleKey::HeightRange, height_range)] {
            if let Some(v) = v.filter(|v| !v.is_finite()) {
                return Err((key, format!("{v} is not a finite number")));
            }
        }
        if let Some([x, y]) = texel_size {
            if !(x.is_finite() && y.is_finite() && x > 0.0 && y > 0.0) {
                return Err((ScaleKey::TexelSize, format!("texel sizes must be positive numbers, not {x},{y}")));
            }
        }
        match (strength, texel_size, height_range) {
            (Some(_), _, _) if sphere => Err((ScaleKey::Strength, "a sphere takes a height range (world units), not a strength".into())),
            (Some(_), Some(_), _) => Err((ScaleKey::TexelSize, "give a strength or a texel size with a height range, not both".into())),
            (Some(_), None, Some(_)) => {
                Err((ScaleKey::HeightRange, "give a strength or a texel size with a height range, not both".into()))
            }
            (Some(s), None, None) => Ok(Scale::strength(s)),
            (None, Some([x, y]), Some(h)) => Ok(Scale::physical(x, y, h)),
            (None, Some(_), None) => Err((ScaleKey::TexelSize, "a texel size needs a height range".into())),
            (None, None, Some(h)) if sphere => Ok(Scale::strength(h)),
            (None, None, Some(_)) => Err((ScaleKey::HeightRange, "a height range needs a texel size (or the sphere)".into())),
            (None, None, None) if sphere => Ok(Scale::strength(Self::DEFAULT_SPHERE_HEIGHT_RANGE)),
            (None, None, None) => Ok(Scale::default()),
        }
    }
}

impl Default for Scale {
    fn default() -> Self {
        Self::strength(Self::DEFAULT_STRENGTH)
    }
}

/// The surface the height map perturbs, which decides the frame (N, P_s, P_t) at each texel.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Surface {
    /// A flat tangent frame, the same at every texel: P_s along +X (columns), P_t along +Y (up),
    /// N = P_s × P_t. The default frame is P_s = (1,0,0), P_t = (0,1,0), giving tangent-space
    /// normals; another pair (any length, not necessarily orthogonal) gives normals in the
    /// coordinates P_s and P_t are written in.
    Flat {
        /// ∂P/∂u per texel.
        p_s: [f64; 3],
        /// ∂P/∂v per texel.
        p_t: [f64; 3],
    },
    /// A sphere of this radius under latitude/longitude mapping: columns span longitude
    /// −180°…180°, rows latitude 90°…−90° (top row north). Output normals are in object space;
    /// the strength is in world units of height per unit of h.
    Sphere {
        /// Radius in world units.
        radius: f64,
    },
}

impl Surface {
    /// The standard tangent frame.
    pub const TANGENT: Surface = Surface::Flat { p_s: [1.0, 0.0, 0.0], p_t: [0.0, 1.0, 0.0] };

    /// Whether this is the standard tangent frame (the fast path).
    pub fn is_tangent(&self) -> bool {
        *self == Surface::TANGENT
    }
}

impl Default for Surface {
    fn default() -> Self {
        Surface::TANGENT
    }
}

/// A texture transform from surface coordinates (u, v) ∈ [0, 1]² (u right, v up) to bump-map
/// coordinates (s, t): (s, t) = R(rotate) · diag(scale) · (u, v) + offset. The bump map repeats
/// beyond [0, 1]² and is sampled bilinearly; derivatives follow the chain rule.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct UvTransform {
    /// Repeats along u and v.
    pub scale: [f64; 2],
    /// Offset in bump-map units.
    pub offset: [f64; 2],
    /// Counter-clockwise rotation, degrees.
    pub rotate_deg: f64,
}

impl UvTransform {
    /// No transform.
    pub const IDENTITY: UvTransform = UvTransform { scale: [1.0, 1.0], offset: [0.0, 0.0], rotate_deg: 0.0 };

    /// The transform of the parts given, the identity's where one is not.
    pub fn from_given(scale: Option<[f64; 2]>, offset: Option<[f64; 2]>, rotate_deg: Option<f64>) -> Self {
        Self {
            scale: scale.unwrap_or(Self::IDENTITY.scale),
            offset: offset.unwrap_or(Self::IDENTITY.offset),
            rotate_deg: rotate_deg.unwrap_or(Self::IDENTITY.rotate_deg),
        }
    }

    /// The edge rule a map under this transform gets when none is given: a transform repeats
    /// the map; clamp otherwise.
    pub fn default_wrap(&self) -> Wrap {
        if self.is_identity() {
            Wrap::Clamp
        } else {
            Wrap::Repeat
        }
    }

    /// Whether this is the identity (texels map to themselves, no resampling).
    pub fn is_identity(&self) -> bool {
        *self == Self::IDENTITY
    }

    /// The linear part M = R(rotate) · diag(scale), row-major: (s, t) = M (u, v) + offset.
    pub fn matrix(&self) -> [[f64; 2]; 2] {
        let (sin, cos) = self.rotate_deg.to_radians().sin_cos();
        let [ku, kv] = self.scale;
        [[cos * ku, -sin * kv], [sin * ku, cos * kv]]
    }
}

impl Default for UvTransform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

/// The math of one bake: kernel, edges, strength, green convention, surface and texture
/// transform.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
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
    /// The surface and its frame.
    pub surface: Surface,
    /// The texture transform.
    pub uv: UvTransform,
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
