//! What a solve needs, decided before any GPU object exists: the levels, and every buffer with
//! its size, checked against the device's limits.

use super::levels;
use crate::error::{Error, Result};
use crate::vk::DeviceLimits;
use crate::vocab::{Kernel, Wrap};

/// One buffer of a solve.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveBuffer {
    /// Its role.
    pub name: &'static str,
    /// Bytes.
    pub bytes: u64,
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
    /// The multigrid levels' sizes, finest first.
    pub levels: Vec<(u32, u32)>,
    /// Every buffer, the coarse levels' summed per role.
    pub buffers: Vec<SolveBuffer>,
}

/// The whole-map fields a solve holds at once: the two targets, which terms each texel has,
/// the four channels, the solution, the residual, the direction, A·p, the preconditioned
/// residual, the finest level's scratch and its two weight fields.
pub const FIELDS: [&str; 15] = [
    "target x",
    "target y",
    "terms",
    "channel gx",
    "channel gy",
    "channel qx",
    "channel qy",
    "heights",
    "residual",
    "direction",
    "A·direction",
    "preconditioned",
    "scratch",
    "weights right",
    "weights down",
];

impl SolvePlan {
    /// Plans the solve of a `width` × `height` map, refusing (one line naming the limit and
    /// the size) what one storage buffer or the device's memory cannot hold.
    pub fn new(width: u32, height: u32, kernel: Kernel, wraps: [Wrap; 2], limits: &DeviceLimits) -> Result<Self> {
        let levels = levels::sizes(width, height);
        let field = width as u64 * height as u64 * 4;
        let coarse: u64 = levels[1..].iter().map(|&(w, h)| w as u64 * h as u64 * 4).sum();
        let mut buffers: Vec<SolveBuffer> = FIELDS.iter().map(|&name| SolveBuffer { name, bytes: field }).collect();
        for name in ["coarse solutions", "coarse right sides", "coarse scratch", "coarse weights"] {
            buffers.push(SolveBuffer { name, bytes: coarse * if name == "coarse weights" { 2 } else { 1 } });
        }
        let total: u64 = buffers.iter().map(|b| b.bytes).sum();
        let range = limits.max_storage_buffer_range;
        let too_large = |limit: String| Error::TooLarge { width: width as u64, height: height as u64, limit };
        if field > range {
            return Err(too_large(format!(
                "what height from normals holds on this device: each of its {} whole-map fields is one storage buffer of at most {range} bytes (maxStorageBufferRange), {} texels",
                FIELDS.len(),
                range / 4
            )));
        }
        if total > limits.memory_budget {
            return Err(too_large(format!(
                "what height from normals holds on this device: {total} bytes of buffers, and the device offers {} bytes",
                limits.memory_budget
            )));
        }
        Ok(Self { width, height, kernel, wraps, levels, buffers })
    }

    /// Bytes of device memory the solve holds.
    pub fn bytes(&self) -> u64 {
        self.buffers.iter().map(|b| b.bytes).sum()
    }
}
