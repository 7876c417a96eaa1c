//! Decoding heights and normal maps, encoding normal maps, derivatives and heights, and atomic
//! output files.

internal! {
    mod atomic;
    mod colors;
    mod decode;
    mod encode;
    mod exr;
    mod formats;
    mod heights;
    mod mesh;
    mod normals;
    mod output;
    mod pixels;
    mod rows;
    mod samples;
    mod texture;
}

// The file entry points: decode, encode, write atomically.
pub use atomic::AtomicFile;
pub use decode::load_height;
pub(crate) use encode::write_derivatives;
pub use encode::write_normals;
pub use formats::{Compression, EncodeOptions, ExrDepth, OutputFormat, PngBits, PngCompression};
pub(crate) use heights::{write_height_exr, write_height_png};
pub use mesh::MeshArrays;
pub use mesh::{load_mesh, LoadedMesh};
pub use normals::load_normal_map;
pub use pixels::{Channel, DecodeOptions};
pub use rows::HeightRows;
pub use texture::TextureFormat;

// What the bake, the job layer and the report share.
pub(crate) use atomic::remove_live_temporaries_then;
pub(crate) use colors::{write_color, ColorFile};
pub(crate) use decode::{load_finite_height, load_mask};
pub(crate) use encode::decode_normals;
pub(crate) use encode::{encode_derivative_rows, encode_normal_rows, encode_normals, png_code, write_rgba_png, SampleRows, Samples};
pub(crate) use heights::{write_gray, write_positions_exr};
pub(crate) use mesh::load_high_mesh;
pub(crate) use mesh::load_texture;
pub(crate) use mesh::ply::{read as ply_read, write as ply_write};
pub(crate) use normals::NormalImage;
pub(crate) use output::{same_file, Content, Output};
pub(crate) use rows::source::open_rows;
pub(crate) use rows::{read_all, FieldRows};
pub(crate) use texture::writer::{TextureLayout, TextureWriter};
pub(crate) use texture::Container;
pub(crate) use texture::MipNormals;
