//! Meshes: the frames a mesh carries and the mesh bake's definitions and f64 reference
//! (`bake.rs`), the shading frame a tangent map is written in and the direction of a transfer's
//! rays (`frames.rs`), rasterization in UV space and edge padding (`uv_raster.rs`), the preview
//! camera and its reference (`view.rs`), and the high mesh a transfer reads with what it does
//! per texel (`transfer.rs`).

pub mod bake;
pub mod frames;
pub mod transfer;
pub mod uv_raster;
pub mod view;

pub use bake::{
    background, corner_factors, texel_corners,
    texel_frame, Mesh, MeshScale};
pub use uv_raster::{wrap_index, MAX_SPAN};
