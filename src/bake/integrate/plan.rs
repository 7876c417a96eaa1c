//! What a solve needs, decided before any GPU object exists: the levels, and every buffer with
//! its size, checked against the device's limits.

use super::levels;
use crate::error::{Error, Result};
use crate::vk::{DeviceLimits, MemoryUse};
use crate::vocab::{Kernel, Wrap};

/// One buffer of a solve.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveBuffer {
    /// Its role.
    pub name: &'static str,
    /// Bytes.
    pub bytes: u64,
    /// Where it lives: filled by the host, on the device alone, or read back.
    pub usage: MemoryUse,
}

/// A planned solve.
#[derive(Debug, Clone, PartialEq)]
pub struct SolvePlan {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// The kernel whose bake is inverted.
    pub kernel: Kernel,
    /// The edge rules along X and Y.
    pub wraps: [Wrap; 2],
    /// The multigrid levels' sizes, finest first (none for the transform solve).
    pub levels: Vec<(u32, u32)>,
    /// Whether a mask limits the solve.
    pub masked: bool,
    /// How it is solved.
    pub method: Method,
    /// How a transform solve's fields are split into storage buffers (one part for multigrid).
    pub parts: Parts,
    /// Every buffer the run allocates, in the order it takes them. Multigrid: the [`FIELDS`], the
    /// [`MASK_WEIGHTS`] of a masked solve, then [`COARSE`] for each coarser level (the edge
    /// gathers and the sums, the size of the edge band and of a few workgroups, come on top).
    /// The transform solves: the complex field's parts, the real field's, then [`TRANSFORM`],
    /// and on the staging path a host copy of each part of both fields.
    pub buffers: Vec<SolveBuffer>,
}

/// How a transform solve holds its fields (`glsl/parts.glsl`): the complex field and the real
/// one each in `count` storage buffers of 2^`shift` texels (the last one shorter), since one
/// storage buffer holds at most maxStorageBufferRange bytes; and the FFT's two scratch buffers
/// of `scratch` texels, a band of whole lines of either axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Parts {
    /// log2 of the texels of a part.
    pub shift: u32,
    /// Parts of each field, 1 to [`MAX_PARTS`].
    pub count: u32,
    /// Texels of each FFT scratch buffer.
    pub scratch: u64,
}

/// The fewest texels an FFT scratch band holds (32 MiB of complex texels): smaller maps run in
/// fewer bands, since each band's stages wait for each other.
pub const MIN_SCRATCH: u64 = 1 << 22;

/// The most parts a field has (the shaders' bindings for it).
pub const MAX_PARTS: u32 = 4;

impl Parts {
    /// One part: a field in one storage buffer.
    pub const WHOLE: Parts = Parts { shift: 31, count: 1, scratch: 0 };

    /// The parts of a `width` × `height` transform solve whose complex texels (8 bytes) take
    /// storage buffers of at most `range` bytes; `None` past [`MAX_PARTS`] parts, or where one
    /// line is longer than a part. The scratch buffers hold an eighth of the map, at least
    /// [`MIN_SCRATCH`] texels and a line of each axis (fewer bands, fewer barriers), at most a
    /// part and the map.
    pub fn new(width: u32, height: u32, range: u64) -> Option<Parts> {
        let texels = width as u64 * height as u64;
        let shift = (range / 8).max(1).ilog2().min(31);
        let part = 1u64 << shift;
        let count = texels.div_ceil(part);
        let line = width.max(height) as u64;
        if count > MAX_PARTS as u64 || line > part {
            return None;
        }
        let scratch = texels.div_ceil(8).max(MIN_SCRATCH).max(line).min(part).min(texels);
        Some(Parts { shift, count: count as u32, scratch })
    }

    /// Texels of part `k` of a field of `texels`.
    pub fn texels(&self, k: u32, texels: u64) -> u64 {
        let part = 1u64 << self.shift;
        texels.saturating_sub(k as u64 * part).min(part)
    }
}

/// How a solve is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Conjugate gradients preconditioned by multigrid (`run.rs`): any map.
    Multigrid,
    /// The direct transform solve (`fourier.rs`): no mask, both axes repeating, and both sides
    /// with no prime factor above 7.
    Fourier,
    /// The direct cosine-transform solve (`fourier.rs`): the same, with both axes clamped and a
    /// 3 × 3 kernel.
    Cosine,
}

impl Method {
    /// Its name in `--json` and `--timings`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Multigrid => "multigrid",
            Method::Fourier => "fourier",
            Method::Cosine => "cosine",
        }
    }
}

/// The transform solves' buffers after the two fields' parts ("integrate spectrum", the complex
/// field: the targets in, the transforms; "integrate real": the heights out, and the cosine
/// solve's right side): the FFT's two scratch bands and the twiddle and symbol tables.
pub const TRANSFORM: [(&str, MemoryUse); 3] = [
    ("integrate fft scratch a", MemoryUse::Device),
    ("integrate fft scratch b", MemoryUse::Device),
    ("integrate fourier tables", MemoryUse::Upload),
];

/// The whole-map fields every solve holds at once: the two targets, which terms each texel has,
/// the four channels, the solution, the residual, the direction, A·p (which doubles as the
/// finest level's scratch in the preconditioner, after the update has read it) and the
/// preconditioned residual.
pub const FIELDS: [(&str, MemoryUse); 12] = [
    ("integrate target x", MemoryUse::Upload),
    ("integrate target y", MemoryUse::Upload),
    ("integrate terms", MemoryUse::Upload),
    ("integrate channel gx", MemoryUse::Device),
    ("integrate channel gy", MemoryUse::Device),
    ("integrate channel qx", MemoryUse::Device),
    ("integrate channel qy", MemoryUse::Device),
    ("integrate heights", MemoryUse::Readback),
    ("integrate residual", MemoryUse::Device),
    ("integrate direction", MemoryUse::Device),
    ("integrate A·direction", MemoryUse::Device),
    ("integrate preconditioned", MemoryUse::Device),
];

/// The finest level's two weight fields, which only a masked solve holds (without a mask the
/// weights follow from the position: `glsl/integrate_mg.comp`'s UNIT).
pub const MASK_WEIGHTS: [(&str, MemoryUse); 2] =
    [("integrate weights right", MemoryUse::Upload), ("integrate weights down", MemoryUse::Upload)];

/// Each coarser level's buffers: its two weight fields, its solution, right side and scratch.
pub const COARSE: [(&str, MemoryUse); 5] = [
    ("integrate coarse weights right", MemoryUse::Upload),
    ("integrate coarse weights down", MemoryUse::Upload),
    ("integrate coarse solution", MemoryUse::Device),
    ("integrate coarse right side", MemoryUse::Device),
    ("integrate coarse scratch", MemoryUse::Device),
];

/// Which transform solve a `width` × `height` map takes, if any: no mask, both sides with no
/// prime factor above 7 ([`radices`]), and both axes repeating (fourier), or both clamped with a
/// 3 × 3 kernel (cosine).
pub fn method(width: u32, height: u32, kernel: Kernel, wraps: [Wrap; 2], masked: bool) -> Option<Method> {
    if masked || radices(width).is_none() || radices(height).is_none() {
        return None;
    }
    match wraps {
        [Wrap::Repeat, Wrap::Repeat] => Some(Method::Fourier),
        [Wrap::Clamp, Wrap::Clamp] if kernel.halo() == 1 => Some(Method::Cosine),
        _ => None,
    }
}

/// The radices of the stages along an axis of `n` texels: eights, then a four or a two for the
/// rest of its power of two, then its threes, fives and sevens; `None` if `n` has another
/// prime factor.
pub fn radices(n: u32) -> Option<Vec<u32>> {
    let mut rest = n.max(1);
    let mut out = Vec::new();
    let mut m = rest.trailing_zeros();
    rest >>= m;
    while m >= 3 {
        out.push(8);
        m -= 3;
    }
    if m > 0 {
        out.push(1 << m);
    }
    for p in [3, 5, 7] {
        while rest % p == 0 {
            out.push(p);
            rest /= p;
        }
    }
    (rest == 1).then_some(out)
}

/// The number of (re, im) pairs `fourier::tables` holds for a `width` × `height` map.
pub fn table_pairs(width: u32, height: u32) -> u64 {
    let (w, h) = (width as u64, height as u64);
    2 * (w + h) + 4 * 5 * w + 5 * h
}

impl SolvePlan {
    /// Plans the solve of a `width` × `height` map, refusing (one line naming the limit and
    /// the size) what one storage buffer or the device's memory cannot hold. `staging`: the
    /// device's memory path copies through staging buffers ([`crate::MemoryPath::Staging`]),
    /// so a transform solve's fields are device-local and the host writes and reads copies.
    pub fn new(
        width: u32,
        height: u32,
        kernel: Kernel,
        wraps: [Wrap; 2],
        masked: bool,
        limits: &DeviceLimits,
        staging: bool,
    ) -> Result<Self> {
        let texels = width as u64 * height as u64;
        let too_large = |limit: String| Error::TooLarge { width: width as u64, height: height as u64, limit };
        if let Some(method) = method(width, height, kernel, wraps, masked) {
            let range = limits.max_storage_buffer_range;
            let parts = Parts::new(width, height, range).ok_or_else(|| {
                too_large(format!(
                    "what height from normals holds on this device: its complex field, {} bytes, in at most {MAX_PARTS} storage buffers of {range} bytes (maxStorageBufferRange)",
                    texels * 8
                ))
            })?;
            let mut buffers = Vec::new();
            let fields = [("integrate spectrum", 8, MemoryUse::Upload), ("integrate real", 4, MemoryUse::Readback)];
            for (name, bytes, usage) in fields {
                let usage = if staging { MemoryUse::Device } else { usage };
                buffers.extend((0..parts.count).map(|k| SolveBuffer { name, bytes: parts.texels(k, texels) * bytes, usage }));
            }
            let sizes = [parts.scratch * 8, parts.scratch * 8, table_pairs(width, height) * 8];
            buffers.extend(TRANSFORM.iter().zip(sizes).map(|(&(name, usage), bytes)| SolveBuffer { name, bytes, usage }));
            // The staging copies live in the host's memory: not in the device's total.
            let total: u64 = buffers.iter().map(|b| b.bytes).sum();
            if staging {
                for (&(_, bytes, usage), name) in fields.iter().zip(["integrate spectrum staging", "integrate real staging"]) {
                    buffers.extend((0..parts.count).map(|k| SolveBuffer { name, bytes: parts.texels(k, texels) * bytes, usage }));
                }
            }
            if total > limits.memory_budget {
                return Err(too_large(format!(
                    "what height from normals holds on this device: {total} bytes of buffers, and the device offers {} bytes",
                    limits.memory_budget
                )));
            }
            return Ok(Self { width, height, kernel, wraps, levels: Vec::new(), masked, method, parts, buffers });
        }
        let levels = levels::sizes(width, height);
        let field = width as u64 * height as u64 * 4;
        let buffer = |&(name, usage): &(&'static str, MemoryUse), bytes| SolveBuffer { name, bytes, usage };
        let weights = if masked { &MASK_WEIGHTS[..] } else { &[] };
        let mut buffers: Vec<SolveBuffer> = FIELDS.iter().chain(weights).map(|f| buffer(f, field)).collect();
        let fields = buffers.len();
        for &(w, h) in &levels[1..] {
            buffers.extend(COARSE.iter().map(|c| buffer(c, w as u64 * h as u64 * 4)));
        }
        let total: u64 = buffers.iter().map(|b| b.bytes).sum();
        let range = limits.max_storage_buffer_range;
        if field > range {
            return Err(too_large(format!(
                "what height from normals holds on this device: each of its {} whole-map fields is one storage buffer of at most {range} bytes (maxStorageBufferRange), {} texels",
                fields,
                range / 4
            )));
        }
        if total > limits.memory_budget {
            return Err(too_large(format!(
                "what height from normals holds on this device: {total} bytes of buffers, and the device offers {} bytes",
                limits.memory_budget
            )));
        }
        Ok(Self { width, height, kernel, wraps, levels, masked, method: Method::Multigrid, parts: Parts::WHOLE, buffers })
    }

    /// Bytes of memory the solve's buffers hold (on the staging path its host copies too).
    pub fn bytes(&self) -> u64 {
        self.buffers.iter().map(|b| b.bytes).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_radices_multiply_to_the_side() {
        for n in 1..=4096u32 {
            let smooth = {
                let mut r = n;
                for p in [2, 3, 5, 7] {
                    while r % p == 0 {
                        r /= p;
                    }
                }
                r == 1
            };
            match radices(n) {
                Some(r) => {
                    assert!(smooth && r.iter().product::<u32>() == n, "{n}: {r:?}");
                    assert!(r.iter().all(|x| [2, 3, 4, 5, 7, 8].contains(x)), "{n}: {r:?}");
                }
                None => assert!(!smooth, "{n}"),
            }
        }
    }
}
