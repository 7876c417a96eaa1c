//! Height from normals by size and method against Frankot–Chellappa (`solve.rs`), and end to end
//! from an EXR normal map to an EXR height map against the OpenEXR library (`exr.rs`).

pub mod exr;
pub mod solve;

pub use solve::{run, table};
