//! OpenEXR: bumpbake's own block reader for single-part scan-line files (what bumpbake,
//! OpenEXR and most tools write), exr's whole-image reader for the rest, and the writer
//! (`write.rs`), which compresses blocks on every core.
//!
//! The block reader parses the header with exr, reads the offset table, and decodes blocks on
//! every core at once, each block's samples going once from its codec to f32 rows: a whole
//! image into its planes in place, a streamed one a bounded number of blocks ahead. PIZ's
//! Huffman stage is decoded here (`huffman.rs`, OpenEXR's fast decoder in outline), ZIP's
//! inflate by libdeflate (as OpenEXR does); the lossy codecs stay with exr.

mod block;
mod file;
mod huffman;
mod parallel;
mod piz;
mod rows;
mod write;

pub(crate) use rows::ExrRows;
pub(crate) use write::write_exr_rows;

use crate::vocab::MAX_TEXELS;
use std::path::Path;

/// An image's chosen channels, one row-major f32 plane each.
pub(crate) struct Planes {
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) planes: Vec<Vec<f32>>,
}

/// Reads the EXR at `path` whole: the channels `pick` chooses from the file's channel names
/// (indices into them), one plane each. Tiled, mip-mapped and multi-part files go through
/// exr's reader (its largest level, its first valid layer). The size is checked against
/// [`MAX_TEXELS`] before any plane is allocated.
pub(crate) fn read_planes(path: &Path, pick: impl Fn(&[String]) -> Result<Vec<usize>, String>) -> Result<Planes, String> {
    let limit = |w: usize, h: usize| {
        if w as u64 * h as u64 > MAX_TEXELS {
            Err(format!("the header claims {w}x{h} texels, beyond bumpbake's limit of {MAX_TEXELS} texels"))
        } else {
            Ok(())
        }
    };
    if let Some(file) = file::ExrFile::open(path)? {
        limit(file.width, file.height)?;
        let names: Vec<String> = file.channels.iter().map(|c| c.name.clone()).collect();
        let want = pick(&names)?;
        let planes = parallel::read_planes(&file, &want)?;
        return Ok(Planes { width: file.width, height: file.height, planes });
    }
    // The headers decide before any pixel is allocated; a deep-only file is refused by name.
    let meta = exr::meta::MetaData::read_from_file(path, false).map_err(|e| format!("cannot read OpenEXR: {e}"))?;
    if meta.headers.iter().all(|h| h.deep) {
        return Err("is a deep OpenEXR file; bumpbake reads flat (scan-line or tiled) images only".into());
    }
    for h in &meta.headers {
        limit(h.layer_size.x(), h.layer_size.y())?;
    }
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| format!("cannot read OpenEXR: {e}"))?;
    let layer = image.layer_data;
    let list = layer.channel_data.list;
    let names: Vec<String> = list.iter().map(|c| c.name.to_string()).collect();
    let planes = pick(&names)?.into_iter().map(|i| list[i].sample_data.values_as_f32().collect()).collect();
    Ok(Planes { width: layer.size.x(), height: layer.size.y(), planes })
}
