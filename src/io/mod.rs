//! Decoding heights and normal maps, encoding normal maps, derivatives and heights, and atomic
//! output files.

pub mod atomic;
pub mod decode;
pub mod encode;
pub mod exr_rows;
pub mod formats;
pub mod heights;
pub mod mesh;
pub mod normals;
pub mod output;
pub mod pixels;
pub mod png_rows;
pub mod rows;
pub mod source;
pub mod texture;

pub use atomic::{remove_live_temporaries_then, AtomicFile};
pub use decode::{load_finite_height, load_height, load_mask};
pub use encode::{
    decode_normals, encode_derivative_rows, encode_normal_rows, encode_normals, png_code, write_derivatives, write_normals, write_rgba_png,
    SampleRows, Samples,
};
pub use formats::{Compression, EncodeOptions, ExrDepth, OutputFormat, PngBits, PngCompression};
pub use heights::{write_gray, write_gray_exr, write_height_exr, write_height_png};
pub use mesh::{load_mesh, LoadedMesh};
pub use normals::load_normal_map;
pub use output::{same_file, Content, Output};
pub use pixels::{Channel, DecodeOptions};
pub use rows::{read_all, FieldRows, HeightRows};
pub use source::open_rows;
pub use texture::writer::{TextureLayout, TextureWriter};
pub use texture::{Container, MipNormals, TextureFormat, TextureSettings};
