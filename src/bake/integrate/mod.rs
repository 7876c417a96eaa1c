//! Height from normals on the device: the least-squares inverse of the bake
//! (`math::integrate` defines it). [`HeightRequest`] is what one solve is; `plan.rs` sizes it
//! against the device before any GPU object exists; `run.rs` solves it; `levels.rs` builds the
//! multigrid hierarchy its preconditioner cycles through.

pub mod fourier;
pub mod levels;
pub mod plan;
pub(super) mod run;

pub use plan::{Method, SolvePlan};

use crate::vocab::{Kernel, NormalMap, Scale, Wrap};
use std::time::Duration;

/// The relative residual of the normal equations a solve stops at by default. On 256²
/// closed-form maps it leaves height errors below 7e-7 of the range (numpy prototype, and
/// `tests/height.rs` on the device).
pub const DEFAULT_TOLERANCE: f64 = 1e-5;

/// Conjugate-gradient iterations a solve may run by default (it converges in 10–40 at every
/// size; the preconditioner keeps the count bounded).
pub const DEFAULT_MAX_ITERATIONS: u32 = 200;

/// One height-from-normals solve: a tangent-space normal map's slopes and the bake they
/// are to invert.
#[derive(Clone)]
pub struct HeightRequest<'a> {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// (B_u, B_v) per texel, row-major, Y up ([`HeightRequest::slopes_of`] a normal map).
    pub slopes: &'a [[f32; 2]],
    /// Or, with `slopes` empty, the slopes a row at a time: fills row r's (B_u, B_v). For a map
    /// too large to hold twice: a transform solve writes each row straight into the device's
    /// buffers (`bumpbake height` computes them from the decoded file's rows).
    #[allow(clippy::type_complexity)]
    pub rows: Option<&'a (dyn Fn(u32, &mut [[f32; 2]]) -> crate::error::Result<()> + Sync)>,
    /// The kernel of the bake to invert.
    pub kernel: Kernel,
    /// Its scale: B = S · gradient.
    pub scale: Scale,
    /// Its edge rules along X and Y.
    pub wraps: [Wrap; 2],
    /// Where to integrate (row-major, true inside): each island on its own, no slope across
    /// the mask's edge used; `None` for the whole map.
    pub mask: Option<&'a [bool]>,
    /// The relative residual to stop at.
    pub tolerance: f64,
    /// The most iterations to run.
    pub max_iterations: u32,
}

impl<'a> HeightRequest<'a> {
    /// The request for `slopes` of a `width` × `height` map baked with `kernel`, `scale` and
    /// `wraps`, with the default tolerance and iteration cap.
    pub fn new(width: u32, height: u32, slopes: &'a [[f32; 2]], kernel: Kernel, scale: Scale, wraps: [Wrap; 2]) -> Self {
        Self {
            width,
            height,
            slopes,
            rows: None,
            kernel,
            scale,
            wraps,
            mask: None,
            tolerance: DEFAULT_TOLERANCE,
            max_iterations: DEFAULT_MAX_ITERATIONS,
        }
    }

    /// The slopes a request integrates, one per normal of `normals`: (−n_x/n_z, −n_y/n_z), with
    /// n_z clamped as a layer's normal map clamps it.
    pub fn slopes_of(normals: &NormalMap) -> Vec<[f32; 2]> {
        normals.texels.iter().map(|&n| crate::math::layers::normal_slopes(n)).collect()
    }
}

impl std::fmt::Debug for HeightRequest<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HeightRequest")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("slopes", &self.slopes.len())
            .field("rows", &self.rows.is_some())
            .field("kernel", &self.kernel)
            .field("scale", &self.scale)
            .field("wraps", &self.wraps)
            .field("masked", &self.mask.is_some())
            .field("tolerance", &self.tolerance)
            .field("max_iterations", &self.max_iterations)
            .finish()
    }
}

/// The heights a solve found, each island shifted so that its minimum is 0 (0 outside a mask).
#[derive(Debug, Clone, PartialEq)]
pub struct Heights {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Row-major heights in the bake's units (texel-size units for a physical scale).
    pub texels: Vec<f32>,
    /// max − min (with a mask, the largest island's).
    pub range: f64,
    /// How it was solved: `"multigrid"` (conjugate gradients), `"fourier"` (the direct
    /// transform solve of a repeating map) or `"cosine"` (of a clamped one).
    pub solver: &'static str,
    /// Conjugate-gradient iterations (0 for the transform solve).
    pub iterations: u32,
    /// The relative residual of the normal equations the iterations reached; `None` for the
    /// transform solve, which is direct (its error is f32 rounding).
    pub relative_residual: Option<f64>,
    /// GPU time (timestamps), where the device has them.
    pub gpu: Option<Duration>,
    /// Pipelines, buffers and uploads.
    pub setup: Duration,
    /// The iterations' wall time.
    pub solve: Duration,
    /// Memory the solve's buffers held, in bytes (on the staging path its host copies too).
    pub device_bytes: u64,
    /// Each texel's island (math::integrate::islands): `None` outside the mask, where the
    /// heights are 0; empty without a mask (the whole map is one island).
    pub islands: Vec<Option<u32>>,
}
