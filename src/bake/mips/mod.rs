//! The mip chain: its plan from a job's texture outputs ([`plan`]), the bands of whole rows it
//! rides on (`bands.rs`), and the levels made and encoded on the device with the roughness
//! ([`run`]; `glsl/mip.comp`, `glsl/encode.comp`). The math is `math::mips`.

mod bands;
pub mod plan;
pub mod run;
