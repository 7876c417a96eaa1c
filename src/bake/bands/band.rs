//! Bands: whole rows of results as the device hands them to the encoders, the sinks that consume
//! them (one encoder per output file), and what the normals buffer packs for them.

use crate::bake::plan::Packing;
use crate::error::{Error, Result};
use crate::io::{Content, SampleRows, Samples};
use std::sync::Arc;

/// Whole rows of results, `rows` of them from row `y`: what the encoders consume.
#[derive(Debug)]
pub struct Band {
    /// First row.
    pub y: u32,
    /// Rows.
    pub rows: u32,
    /// Row length in texels.
    pub width: u32,
    /// x, y, z per texel, if the bake makes normals unpacked.
    pub normals: Option<Vec<f32>>,
    /// The normals packed for one encoder (`packing` words a texel), if the plan packs them.
    pub packed: Option<Vec<u32>>,
    /// How `packed` is packed.
    pub packing: Packing,
    /// B_u, B_v per texel, if the bake makes derivatives.
    pub derivatives: Option<Vec<f32>>,
    /// The texture outputs' bytes this band made (the last band also carries the levels made
    /// after every band).
    pub mips: Vec<crate::bake::mips::run::MipPiece>,
}

/// A band's normals, as an encoder's row chunk.
pub struct BandNormals(pub Arc<Band>);

impl AsRef<[f32]> for BandNormals {
    fn as_ref(&self) -> &[f32] {
        self.0.normals.as_deref().expect("the plan bakes unpacked normals for this consumer")
    }
}

impl SampleRows for BandNormals {
    fn samples(&self) -> Samples<'_> {
        match (&self.0.normals, &self.0.packed, self.0.packing) {
            (Some(n), _, _) => Samples::F32(n),
            (None, Some(p), Packing::Png8) => Samples::Png8(p),
            (None, Some(p), Packing::Png16) => Samples::Png16(p),
            (None, Some(p), Packing::Half) => Samples::Half(p),
            _ => unreachable!("the plan bakes the normals an encoder consumes"),
        }
    }
}

impl SampleRows for BandDerivatives {
    fn samples(&self) -> Samples<'_> {
        Samples::F32(self.as_ref())
    }
}

/// A band's derivatives, as an encoder's row chunk.
pub struct BandDerivatives(pub Arc<Band>);

impl AsRef<[f32]> for BandDerivatives {
    fn as_ref(&self) -> &[f32] {
        self.0.derivatives.as_deref().expect("the plan bakes the derivatives an encoder consumes")
    }
}

/// One output's encoder: runs on its own thread and consumes every band, top to bottom. The
/// iterator ends early only when the bake failed (the bake then reports why, not the encoder).
pub type BandSink<'a> = Box<dyn FnOnce(&mut dyn Iterator<Item = Arc<Band>>) -> Result<()> + Send + 'a>;

/// One encoder per file, each writing its output as bands arrive (errors name the file). A
/// preview is no band sink: it needs the whole map, so asking for one here is a defect.
pub fn file_sinks<'a>(
    files: impl IntoIterator<Item = (&'a mut crate::io::AtomicFile, Content)>,
    width: u32,
    height: u32,
    encode: &'a crate::io::EncodeOptions,
) -> Vec<BandSink<'a>> {
    files
        .into_iter()
        .map(|(file, content)| -> BandSink<'a> {
            let path = file.target().to_path_buf();
            let encode_err = move |e: Error| e.writing(&path);
            match content {
                Content::NormalExr | Content::NormalPng => Box::new(move |bands: &mut dyn Iterator<Item = Arc<Band>>| {
                    let format = content.normal_format().unwrap_or(crate::io::OutputFormat::Exr);
                    crate::io::encode_normal_rows(file, width, height, format, encode, bands.map(BandNormals)).map_err(encode_err)
                }),
                Content::Derivatives => Box::new(move |bands: &mut dyn Iterator<Item = Arc<Band>>| {
                    crate::io::encode_derivative_rows(file, width, height, encode.compression, bands.map(BandDerivatives))
                        .map_err(encode_err)
                }),
                other => Box::new(move |_: &mut dyn Iterator<Item = Arc<Band>>| {
                    Err(Error::Internal(format!("{other:?} was handed to the row encoders")))
                }),
            }
        })
        .collect()
}

/// The packing for a bake whose normals feed exactly `outputs` and nothing else.
pub fn packing_for(outputs: &[Content], encode: &crate::io::EncodeOptions) -> Packing {
    // A preview and the mip chain read the floats.
    if outputs.iter().any(|c| *c == Content::Preview || c.chained()) {
        return Packing::F32;
    }
    let normals: Vec<_> = outputs.iter().filter_map(|c| c.normal_format()).collect();
    match normals[..] {
        [format] => Packing::for_output(format, encode),
        _ => Packing::F32,
    }
}
