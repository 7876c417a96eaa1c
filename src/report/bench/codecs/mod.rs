//! The codecs' tables: PNG decoders and encoders on real-looking maps, with the `bench --codecs`
//! run that adds OpenEXR (`png.rs`), bumpbake's OpenEXR against the OpenEXR library (`exr.rs`),
//! BC5 against the other encoders (`bc5.rs`), and decode-bound bakes against Pillow
//! (`decode.rs`).

pub mod bc5;
pub mod decode;
pub mod exr;
pub mod png;

pub use png::{codecs_table, run_codecs, run_map, table, CodecRow};
