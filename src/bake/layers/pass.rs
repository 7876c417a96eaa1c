//! A layered bake's plan and inputs (`crate::layer`): each layer's pass with the size of its
//! map, what it holds on the device, and the host data it is read from. The device side is
//! `run.rs`; the math is `math::layers`.

use crate::error::{Error, Result};
use crate::math::layers::LayerData;
use crate::vocab::HeightField;
use crate::vocab::{LayerKind, LayerSettings};

/// One layer's pass, as the plan knows it before any data is read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayerPass {
    /// The math.
    pub settings: LayerSettings,
    /// The layer map's width.
    pub width: u32,
    /// Its height.
    pub height: u32,
}

impl LayerPass {
    /// The bytes its slopes hold on the device, whole: two floats a texel.
    pub fn slope_bytes(&self) -> u64 {
        self.width as u64 * self.height as u64 * 8
    }

    /// The bytes its map holds on the device while it bakes: its slopes, and a height map's
    /// heights with their halo (from which the slopes are made once).
    pub fn bytes(&self) -> u64 {
        let halo = self.settings.halo() as u64;
        let (w, h) = (self.width as u64, self.height as u64);
        match self.settings.kind {
            LayerKind::Height => self.slope_bytes() + (w + 2 * halo) * (h + 2 * halo) * 4,
            LayerKind::Normal => self.slope_bytes(),
        }
    }
}

/// Bytes per output texel the layers add to each slot: the slopes, and one float per mask.
pub(in crate::bake) fn tile_bytes(layers: &[LayerPass]) -> u64 {
    match layers.len() {
        0 => 0,
        _ => 8 + 4 * layers.iter().filter(|l| l.settings.masked).count() as u64,
    }
}

/// The bytes the layers' maps hold together, each refused where one storage buffer of `range`
/// bytes cannot hold it.
pub(in crate::bake) fn check_whole(layers: &[LayerPass], range: u64, width: u32, height: u32) -> Result<u64> {
    for (i, l) in layers.iter().enumerate() {
        if l.slope_bytes() > range {
            return Err(Error::TooLarge {
                width: l.width as u64,
                height: l.height as u64,
                limit: format!(
                    "what layer {} can hold on the device: its slopes, two floats a texel, must fit one {range}-byte storage buffer (the output is {width}x{height})",
                    i + 1
                ),
            });
        }
    }
    Ok(layers.iter().map(LayerPass::bytes).sum())
}

/// What a layer's input holds on the host.
#[derive(Debug, Clone, PartialEq)]
pub enum LayerField {
    /// A height map.
    Heights(HeightField),
    /// A normal map's slopes (`math::layers::normal_slopes`), row-major.
    Slopes {
        /// Columns.
        width: u32,
        /// Rows.
        height: u32,
        /// (B_u, B_v) per texel.
        slopes: Vec<[f32; 2]>,
    },
}

/// One layer of a bake: its math and its data, read (its map and its mask, the output's size,
/// row-major).
#[derive(Debug, Clone, PartialEq)]
pub struct LayerInput {
    /// The math.
    pub settings: LayerSettings,
    /// The map.
    pub data: LayerField,
    /// The mask.
    pub mask: Option<Vec<f32>>,
}

impl LayerInput {
    /// The map's size.
    pub fn size(&self) -> (u32, u32) {
        self.as_data().size()
    }

    /// The map as the f64 reference reads it.
    pub fn as_data(&self) -> LayerData<'_> {
        match &self.data {
            LayerField::Heights(f) => LayerData::Heights(f),
            LayerField::Slopes { width, height, slopes } => LayerData::Slopes { width: *width, height: *height, slopes },
        }
    }

    /// Its pass, as the plan knows it.
    pub fn pass(&self) -> LayerPass {
        let (width, height) = self.size();
        LayerPass { settings: self.settings, width, height }
    }
}
