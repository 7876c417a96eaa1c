//! Height maps from PNG, TIFF, JPEG (through `image`) and OpenEXR (through `exr`).
//!
//! h is 8-bit samples / 255, 16-bit samples / 65535, float samples as they are.

use super::pixels::{exr_channel_index, DecodeOptions, PixelRule};
use crate::error::{Error, Result};
use crate::vocab::MAX_TEXELS;
use crate::vocab::{HeightField, SampleDepth};
use std::io::Read;
use std::path::Path;

/// [`load_height`], then the finiteness policy: NaN and ±Inf heights are replaced by
/// `replace` when given (returning how many), else the map is refused naming the first one.
pub fn load_finite_height(path: &Path, options: &DecodeOptions, replace: Option<f32>) -> Result<(HeightField, usize)> {
    let mut field = load_height(path, options)?;
    match replace {
        Some(v) => {
            let n = field.replace_nonfinite(v);
            Ok((field, n))
        }
        None => match field.max_abs() {
            Ok(_) => Ok((field, 0)),
            Err(bad) => Err(Error::Decode { path: path.to_path_buf(), message: bad.to_string() }),
        },
    }
}

/// Reads a mask that must be `width` × `height` (`of` names whose size that is, "the output's"),
/// its values finite: its luma, or its float value.
pub fn load_mask(path: &Path, width: u32, height: u32, of: &str) -> Result<Vec<f32>> {
    let m = load_height(path, &DecodeOptions::default())?;
    if (m.width(), m.height()) != (width, height) {
        return Err(Error::Usage(format!(
            "the mask {} is {}x{}; a mask has {of} size, {width}x{height}",
            path.display(),
            m.width(),
            m.height()
        )));
    }
    m.max_abs().map_err(|n| Error::Decode {
        path: path.to_path_buf(),
        message: format!("mask value at row {}, column {} is {}; a mask's values must be finite", n.row, n.column, n.value),
    })?;
    Ok(m.texels().to_vec())
}

/// The first four bytes of every OpenEXR file.
pub(super) const EXR_MAGIC: [u8; 4] = [0x76, 0x2f, 0x31, 0x01];

/// Reads a height map.
pub fn load_height(path: &Path, options: &DecodeOptions) -> Result<HeightField> {
    let decode_err = |message: String| Error::Decode { path: path.to_path_buf(), message };
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        return Err(decode_err("is a directory, not an image".into()));
    }
    let mut magic = [0u8; 16];
    let got = std::fs::File::open(path).and_then(|f| f.take(16).read(&mut magic)).map_err(|e| Error::io(path, e))?;
    if got == 0 {
        return Err(decode_err("is empty (0 bytes)".into()));
    }
    // The content decides the format, never the extension.
    if magic[..4] == EXR_MAGIC {
        return load_exr(path, options).map_err(decode_err);
    }
    match image::guess_format(&magic[..got]) {
        Ok(image::ImageFormat::Png) => match super::rows::png::PngRows::open(path, options).map_err(decode_err)? {
            // The streamed decoder, read whole: one PNG path for bake, batch and tests.
            Some(mut rows) => {
                use super::rows::HeightRows;
                let (w, h) = (rows.width() as u64, rows.height() as u64);
                if w * h > MAX_TEXELS {
                    return Err(decode_err(format!(
                        "the header claims {w}x{h} texels ({:.1} GiB decoded), beyond bumpbake's limit of {MAX_TEXELS} texels held in memory",
                        (w * h * 4) as f64 / (1u64 << 30) as f64
                    )));
                }
                super::rows::read_all(&mut rows)
            }
            None => load_image(path, image::ImageFormat::Png, options).map_err(decode_err),
        },
        Ok(format @ (image::ImageFormat::Tiff | image::ImageFormat::Jpeg)) => load_image(path, format, options).map_err(decode_err),
        Ok(other) => Err(decode_err(format!("is {other:?}, which bumpbake does not read (PNG, TIFF, JPEG or OpenEXR)"))),
        Err(_) => Err(decode_err("not an image bumpbake can read: its first bytes are not PNG, TIFF, JPEG or OpenEXR".into())),
    }
}

/// Decodes the PNG, TIFF or JPEG at `path` whole, within bumpbake's limits (2^20 texels a side,
/// [`MAX_TEXELS`] in all), each refusal one line.
pub(super) fn decode_image(path: &Path, format: image::ImageFormat) -> std::result::Result<image::DynamicImage, String> {
    let mut reader = image::ImageReader::open(path).map_err(|e| e.to_string())?;
    reader.set_format(format);
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(1 << 20);
    limits.max_image_height = Some(1 << 20);
    limits.max_alloc = Some(MAX_TEXELS * 8);
    reader.limits(limits);
    let describe = |e: image::ImageError| match e {
        image::ImageError::Limits(_) => {
            format!("the {format:?} header claims a size beyond bumpbake's decoder limits (2^20 texels a side, {MAX_TEXELS} in all)")
        }
        image::ImageError::IoError(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
            format!("cannot decode {format:?}: the file ends early (truncated)")
        }
        other => format!("cannot decode {format:?}: {other}"),
    };
    let decoder = reader.into_decoder().map_err(describe)?;
    // The header's size decides before any pixel is allocated.
    let (w, h) = image::ImageDecoder::dimensions(&decoder);
    let bytes = image::ImageDecoder::total_bytes(&decoder);
    if w as u64 * h as u64 > MAX_TEXELS {
        return Err(format!(
            "the header claims {w}x{h} texels ({:.1} GiB decoded), beyond bumpbake's limit of {MAX_TEXELS} texels",
            bytes as f64 / (1u64 << 30) as f64
        ));
    }
    image::DynamicImage::from_decoder(decoder).map_err(describe)
}

/// Samples of an integer or float image, normalized, with its channel layout.
struct Samples<'a> {
    values: Box<dyn Iterator<Item = f32> + 'a>,
    channels: usize,
    depth: SampleDepth,
}

fn load_image(path: &Path, format: image::ImageFormat, options: &DecodeOptions) -> std::result::Result<HeightField, String> {
    let img = decode_image(path, format)?;
    let (w, h) = (img.width(), img.height());
    use image::DynamicImage as D;
    let n8 = |v: &u8| SampleDepth::of_u8(*v);
    let n16 = |v: &u16| SampleDepth::of_u16(*v);
    let s = match &img {
        D::ImageLuma8(b) => Samples { values: Box::new(b.as_raw().iter().map(n8)), channels: 1, depth: SampleDepth::U8 },
        D::ImageLumaA8(b) => Samples { values: Box::new(b.as_raw().iter().map(n8)), channels: 2, depth: SampleDepth::U8 },
        D::ImageRgb8(b) => Samples { values: Box::new(b.as_raw().iter().map(n8)), channels: 3, depth: SampleDepth::U8 },
        D::ImageRgba8(b) => Samples { values: Box::new(b.as_raw().iter().map(n8)), channels: 4, depth: SampleDepth::U8 },
        D::ImageLuma16(b) => Samples { values: Box::new(b.as_raw().iter().map(n16)), channels: 1, depth: SampleDepth::U16 },
        D::ImageLumaA16(b) => Samples { values: Box::new(b.as_raw().iter().map(n16)), channels: 2, depth: SampleDepth::U16 },
        D::ImageRgb16(b) => Samples { values: Box::new(b.as_raw().iter().map(n16)), channels: 3, depth: SampleDepth::U16 },
        D::ImageRgba16(b) => Samples { values: Box::new(b.as_raw().iter().map(n16)), channels: 4, depth: SampleDepth::U16 },
        D::ImageRgb32F(b) => Samples { values: Box::new(b.as_raw().iter().copied()), channels: 3, depth: SampleDepth::F32 },
        D::ImageRgba32F(b) => Samples { values: Box::new(b.as_raw().iter().copied()), channels: 4, depth: SampleDepth::F32 },
        other => return Err(format!("unsupported pixel layout {:?}", other.color())),
    };
    heights_from_samples(w, h, s, options)
}

fn heights_from_samples(w: u32, h: u32, s: Samples<'_>, options: &DecodeOptions) -> std::result::Result<HeightField, String> {
    let Samples { mut values, channels, depth } = s;
    let rule = PixelRule::new(channels, depth, options)?;
    let mut pixel = [0f32; 4];
    let mut texels = Vec::with_capacity(w as usize * h as usize);
    loop {
        for p in pixel.iter_mut().take(channels) {
            match values.next() {
                Some(v) => *p = v,
                None => {
                    return HeightField::new(w, h, texels, depth)
                        .ok_or_else(|| "decoded sample count does not match the image size".to_string());
                }
            }
        }
        texels.push(rule.height(&pixel[..channels]));
    }
}

fn load_exr(path: &Path, options: &DecodeOptions) -> std::result::Result<HeightField, String> {
    if options.srgb {
        return Err("--srgb applies to 8- and 16-bit images; OpenEXR samples are linear already".into());
    }
    let read = super::exr::read_planes(path, |names| Ok(vec![exr_channel_index(names, options.channel)?]))?;
    let mut texels = read.planes.into_iter().next().unwrap_or_default();
    if options.invert {
        texels.iter_mut().for_each(|v| *v = -*v);
    }
    HeightField::new(read.width as u32, read.height as u32, texels, SampleDepth::F32)
        .ok_or_else(|| "the image has no texels, or a channel has the wrong number of samples".to_string())
}
