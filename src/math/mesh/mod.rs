//! Meshes: the frames a mesh carries and the mesh bake's definitions and f64 reference
//! (`bake.rs`), the shading frame a tangent map is written in and the direction of a transfer's
//! rays (`frames.rs`), rasterization in UV space and edge padding (`uv_raster.rs`), the preview
//! camera and its reference (`view.rs`), and the high mesh a transfer reads with what it does
//! per texel (`transfer.rs`), what it carries besides (`carried.rs`: materials, textures, ID
//! colours), its textures' mips (`texture.rs`), its mean curvature (`curvature.rs`) and the low mesh's UV islands (`uv_islands.rs`).

pub mod bake;
pub mod carried;
pub mod curvature;
pub mod frames;
pub mod texture;
pub mod transfer;
pub mod uv_islands;
pub mod uv_raster;
pub mod view;

pub use bake::{
    background, corner_factors, texel_corners,
    texel_frame, Mesh, MeshScale};
pub use uv_raster::{wrap_index, MAX_SPAN};
