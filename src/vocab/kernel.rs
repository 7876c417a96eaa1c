//! The gradient kernels by name: which one a bake uses, and how far it reads. Their weights and
//! what they compute are `math::kernels`.

use std::fmt;
use std::str::FromStr;

/// A gradient kernel. The numeric value is the shader's `KERNEL` specialization constant.
/// The default is Sobel: second order, with smoothing that damps 8-bit quantization noise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default, serde::Serialize)]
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
    /// Five-tap fourth-order central difference (−h₂ + 8h₁ − 8h₋₁ + h₋₂)/12, unsmoothed.
    Central4 = 5,
    /// The fourth-order difference smoothed across with binomial weights 1, 4, 6, 4, 1 (5×5).
    Smooth5 = 6,
}

impl Kernel {
    /// Every kernel, in the order the docs and reports list them.
    pub const ALL: [Kernel; 7] =
        [Kernel::Forward, Kernel::Central, Kernel::Prewitt, Kernel::Sobel, Kernel::Scharr, Kernel::Central4, Kernel::Smooth5];

    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Forward => "forward",
            Kernel::Central => "central",
            Kernel::Prewitt => "prewitt",
            Kernel::Sobel => "sobel",
            Kernel::Scharr => "scharr",
            Kernel::Central4 => "central4",
            Kernel::Smooth5 => "smooth5",
        }
    }

    /// Texels the kernel reads beyond the texel it evaluates, on each side.
    pub fn halo(self) -> u32 {
        match self {
            Kernel::Central4 | Kernel::Smooth5 => 2,
            _ => 1,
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
            .ok_or_else(|| format!("unknown kernel '{s}' (expected forward, central, prewitt, sobel, scharr, central4 or smooth5)"))
    }
}
