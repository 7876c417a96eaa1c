//! The typed values that flow through a bake: a height field in, a normal map and derivatives out.

/// The most texels bumpbake holds in memory as one map (a decoded JPEG or TIFF, a batch job, a
/// library caller's `HeightField`): the whole height field and the results (4 + 12 + 8 bytes a
/// texel), so 2²⁸ texels (16384²) is about 6 GiB.
pub const MAX_TEXELS: u64 = 1 << 28;

/// The most texels a map may have (65536²): a streamed bake holds only a few bands of it.
pub const MAX_STREAMED_TEXELS: u64 = 1 << 32;

/// How the height samples were stored in the source file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SampleDepth {
    /// 8-bit integers, h = v / 255.
    U8,
    /// 16-bit integers, h = v / 65535.
    U16,
    /// Floating point, h = v.
    F32,
}

impl SampleDepth {
    /// The height of an 8-bit code: v / 255, as every decoder and the Python module read it.
    pub fn of_u8(v: u8) -> f32 {
        v as f32 / 255.0
    }

    /// The height of a 16-bit code: v / 65535.
    pub fn of_u16(v: u16) -> f32 {
        v as f32 / 65535.0
    }
}

/// A grayscale height field, row-major, row 0 at the top of the image as displayed.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightField {
    width: u32,
    height: u32,
    texels: Vec<f32>,
    depth: SampleDepth,
}

impl HeightField {
    /// A field from row-major texels. Returns `None` when the sizes disagree or an axis is zero.
    pub fn new(width: u32, height: u32, texels: Vec<f32>, depth: SampleDepth) -> Option<Self> {
        let n = (width as usize).checked_mul(height as usize)?;
        (width > 0 && height > 0 && texels.len() == n).then_some(Self { width, height, texels, depth })
    }

    /// A field whose texel (c, r) is `f(c, r)`.
    pub fn from_fn(width: u32, height: u32, depth: SampleDepth, mut f: impl FnMut(u32, u32) -> f32) -> Self {
        assert!(width > 0 && height > 0, "a height field has at least one texel");
        let mut texels = Vec::with_capacity(width as usize * height as usize);
        for r in 0..height {
            for c in 0..width {
                texels.push(f(c, r));
            }
        }
        Self { width, height, texels, depth }
    }

    /// Width in texels (columns).
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels (rows).
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The depth of the samples the field was decoded from.
    pub fn depth(&self) -> SampleDepth {
        self.depth
    }

    /// Row-major heights.
    pub fn texels(&self) -> &[f32] {
        &self.texels
    }

    /// The row-major heights, handed back.
    pub fn into_texels(self) -> Vec<f32> {
        self.texels
    }

    /// The height at column `c`, row `r`.
    pub fn at(&self, c: u32, r: u32) -> f32 {
        self.texels[r as usize * self.width as usize + c as usize]
    }

    /// The largest |h|, or the first texel (row-major) that is NaN or ±Inf.
    pub fn max_abs(&self) -> Result<f32, NonFinite> {
        let mut max = 0f32;
        for (i, &h) in self.texels.iter().enumerate() {
            if !h.is_finite() {
                let w = self.width as usize;
                return Err(NonFinite { row: (i / w) as u32, column: (i % w) as u32, value: h });
            }
            max = max.max(h.abs());
        }
        Ok(max)
    }

    /// Replaces every NaN and ±Inf height with `value`; returns how many it replaced.
    pub fn replace_nonfinite(&mut self, value: f32) -> usize {
        let mut n = 0;
        for h in self.texels.iter_mut().filter(|h| !h.is_finite()) {
            *h = value;
            n += 1;
        }
        n
    }
}

/// A height that is NaN or ±Inf, where it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonFinite {
    /// Its row (0 at the top).
    pub row: u32,
    /// Its column (0 at the left).
    pub column: u32,
    /// The value.
    pub value: f32,
}

impl std::fmt::Display for NonFinite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "height at row {}, column {} is {}; heights must be finite (--replace-nonfinite V replaces such texels)",
            self.row, self.column, self.value
        )
    }
}

/// A baked normal map: unit vectors, components in [−1, 1], row-major like the height field.
#[derive(Debug, Clone, PartialEq)]
pub struct NormalMap {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Row-major (x, y, z) normals.
    pub texels: Vec<[f32; 3]>,
}

/// The scaled height derivatives B_u = S_x·gx and B_v = S_y·gy (Y up), row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Derivatives {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Row-major (B_u, B_v).
    pub texels: Vec<[f32; 2]>,
}

/// One value a texel, row-major: an AO or curvature map, in [0, 1].
#[derive(Debug, Clone, PartialEq)]
pub struct GrayMap {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Row-major values.
    pub texels: Vec<f32>,
}
