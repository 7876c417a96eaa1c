//! Height from normals: the least-squares inverse of the bake and its f64 reference
//! (`solve.rs`), and the islands of a mask, each integrated on its own (`islands.rs`).

pub mod islands;
pub mod solve;

pub use islands::{islands, shift_islands};
pub use solve::{
    channels, edge_gathers, regularization, terms};
