//! Gradient kernels. Each estimates gx = dh/dX and gy = dh/dY at a texel centre, with X to the
//! right (growing column c) and Y up (shrinking row r), in height units per texel.
//!
//! The 3×3 kernels are a central difference across one axis, smoothed along the other with row
//! weights (w₋₁, w₀, w₁), and normalized by 2·Σw so that every kernel reports the same slope on a
//! smooth surface:
//!
//! ```text
//! gx = Σ_d w_d · (h[r+d][c+1] − h[r+d][c−1]) / (2·Σw)
//! gy = Σ_d w_d · (h[r−1][c+d] − h[r+1][c+d]) / (2·Σw)
//! ```
//!
//! | kernel  | weights   | divisor |
//! |---------|-----------|---------|
//! | central | 0, 1, 0   | 2       |
//! | prewitt | 1, 1, 1   | 6       |
//! | sobel   | 1, 2, 1   | 8       |
//! | scharr  | 3, 10, 3  | 32      |
//!
//! `forward` is the simple one-sided difference of the course notes:
//! gx = h[r][c+1] − h[r][c], gy = h[r−1][c] − h[r][c].

use std::fmt;
use std::str::FromStr;

/// A gradient kernel. The numeric value is the shader's `KERNEL` specialization constant.
/// The default is Sobel: second order, with smoothing that damps 8-bit quantization noise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
#[repr(u32)]
pub enum Kernel {
    /// One-sided difference toward +X and +Y (first order, half a texel off centre).
    Forward = 0,
    /// Two-tap central difference (second order).
    Central = 1,
    /// Prewitt 3×3: central difference smoothed with weights 1, 1, 1.
    Prewitt = 2,
    /// Sobel 3×3: central difference smoothed with weights 1, 2, 1.
    #[default]
    Sobel = 3,
    /// Scharr 3×3: central difference smoothed with weights 3, 10, 3.
    Scharr = 4,
}

impl Kernel {
    /// Every kernel, in the order the docs and reports list them.
    pub const ALL: [Kernel; 5] =
        [Kernel::Forward, Kernel::Central, Kernel::Prewitt, Kernel::Sobel, Kernel::Scharr];

    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Forward => "forward",
            Kernel::Central => "central",
            Kernel::Prewitt => "prewitt",
            Kernel::Sobel => "sobel",
            Kernel::Scharr => "scharr",
        }
    }

    /// Texels the kernel reads beyond the texel it evaluates, on each side.
    pub fn halo(self) -> u32 {
        1
    }

    /// Cross-axis smoothing weights (w₋₁, w₀, w₁) of the central-difference kernels;
    /// `None` for `forward`.
    pub fn smoothing_weights(self) -> Option<[f64; 3]> {
        match self {
            Kernel::Forward => None,
            Kernel::Central => Some([0.0, 1.0, 0.0]),
            Kernel::Prewitt => Some([1.0, 1.0, 1.0]),
            Kernel::Sobel => Some([1.0, 2.0, 1.0]),
            Kernel::Scharr => Some([3.0, 10.0, 3.0]),
        }
    }
}

impl fmt::Display for Kernel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Kernel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Kernel::ALL
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| format!("unknown kernel '{s}' (expected forward, central, prewitt, sobel or scharr)"))
    }
}
