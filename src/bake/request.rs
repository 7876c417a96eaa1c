//! [`Request`]: everything one core bake is, the one value [`crate::Baker::plan`] plans from
//! and [`crate::Baker::run`] runs: the map's size, the math, the results wanted, the layers
//! with their data, and the mip chain with the artist's roughness map.

use crate::bake::layers::pass::LayerInput;
use crate::bake::mips::plan::MipPlan;
use crate::bake::plan::Packing;
use crate::io::HeightRows;
use crate::vocab::{BakeSettings, HeightField, Outputs};

/// One core bake.
///
/// A layered bake with its mip chain and roughness, in memory, in one call:
///
/// ```
/// use bumpbake::bake::{LayerField, LayerInput, MipContent, MipEncode, MipPlan, Request};
/// use bumpbake::io::TextureFormat;
/// use bumpbake::{BakeSettings, Baker, BakerOptions, Error, HeightField, LayerSettings, MipNormals, Outputs, SampleDepth, UvTransform};
///
/// # let mut baker = match Baker::new(&BakerOptions::default()) {
/// #     Ok(b) => b,
/// #     Err(e @ (Error::NoLoader(_) | Error::NoDevice(_))) if std::env::var_os("CI").is_none() => {
/// #         eprintln!("*** SKIPPED: no Vulkan device here ({e})");
/// #         return Ok(());
/// #     }
/// #     Err(e) => return Err(e),
/// # };
/// # /*
/// let mut baker = Baker::new(&BakerOptions::default())?;
/// # */
/// let base = HeightField::from_fn(256, 256, SampleDepth::F32, |c, r| ((c as f32) * 0.05).sin() * ((r as f32) * 0.03).cos());
/// // A detail tiled 4× over the base, added to its slopes.
/// let detail = HeightField::from_fn(64, 64, SampleDepth::F32, |c, r| (((c + r) % 8) as f32) / 8.0);
/// let uv = UvTransform { scale: [4.0, 4.0], ..UvTransform::IDENTITY };
/// let layers = [LayerInput { settings: LayerSettings { scale: [2.0, 2.0], uv, ..Default::default() }, data: LayerField::Heights(detail), mask: None }];
/// // The full mip chain as BC5, with the roughness each level's normals imply as BC4.
/// let levels = 9;
/// let mips = MipPlan {
///     levels,
///     encodes: vec![
///         MipEncode { format: TextureFormat::Bc5, content: MipContent::Normals, levels },
///         MipEncode { format: TextureFormat::Bc4, content: MipContent::Roughness, levels },
///     ],
///     normals: MipNormals::Average,
///     base_roughness: 0.2,
/// };
/// let request = Request { layers: &layers, mips: Some(mips), ..Request::new(&base, BakeSettings::default(), Outputs::NORMALS) };
/// let baked = baker.bake_request(&base, request)?;
/// let normals = baked.normals()?;
/// assert_eq!((normals.width, normals.height), (256, 256));
/// // Each encode's level pieces: level 0 of the BC5 is 64 × 64 blocks of 16 bytes.
/// let level0: usize = baked.mips.iter().filter(|p| p.encode == 0 && p.level == 0).map(|p| p.bytes.len()).sum();
/// assert_eq!(level0, 64 * 64 * 16);
/// // The roughness, BC4: level 0 is the base's 0.2 (code 51) everywhere; the last level, 1×1,
/// // is rougher where the layer's ridges spread the normals.
/// let first = baked.mips.iter().find(|p| p.encode == 1 && p.level == 0 && p.offset == 0).expect("level 0");
/// assert_eq!(&first.bytes[..2], &[51, 51]);
/// let last = baked.mips.iter().find(|p| p.encode == 1 && p.level == levels - 1).expect("the 1×1 level");
/// assert!(last.bytes[0] > 51);
/// # Ok::<(), bumpbake::Error>(())
/// ```
pub struct Request<'a> {
    /// The map's width in texels.
    pub width: u32,
    /// Its height.
    pub height: u32,
    /// The math.
    pub settings: BakeSettings,
    /// The results wanted.
    pub outputs: Outputs,
    /// What the normals buffer hands the sinks of a streamed bake (floats in memory).
    pub packing: Packing,
    /// Whether the host reads the normals back; with a mip chain it may not (only the chain's
    /// encodes read them on the device).
    pub read_normals: bool,
    /// The layers added to the base's slopes, in order, each with its data.
    pub layers: &'a [LayerInput],
    /// The mip chain and its texture encodes, riding on the bake's bands.
    pub mips: Option<MipPlan>,
    /// The artist's roughness map (the map's size) the chain's roughness starts from, read
    /// beside the heights; without it, `mips.base_roughness`.
    pub roughness: Option<Box<dyn HeightRows + 'a>>,
}

impl<'a> Request<'a> {
    /// The plain bake of a map of `field`'s size: no layers, no mip chain, float normals.
    pub fn new(field: &HeightField, settings: BakeSettings, outputs: Outputs) -> Self {
        Self::of_size(field.width(), field.height(), settings, outputs)
    }

    /// [`Request::new`] for a `width` × `height` map (one streamed from rows, say).
    pub fn of_size(width: u32, height: u32, settings: BakeSettings, outputs: Outputs) -> Self {
        Self { width, height, settings, outputs, packing: Packing::F32, read_normals: true, layers: &[], mips: None, roughness: None }
    }
}
