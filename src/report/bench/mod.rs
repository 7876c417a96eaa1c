//! `bumpbake bench`: the bake by size, stage and roofline with the other bakers on the same input
//! (`bake.rs`, `peers.rs`, on the synthetic terrain of `terrain.rs`), and each capability's
//! table: AO (`ao.rs`), layers (`layers.rs`), mesh bakes (`mesh.rs`), start-up (`startup.rs`),
//! high to low against Blender (`transfer.rs`, with the realistic pair `realistic.rs` and the
//! scanned pair's carried maps `carried.rs`), the codecs (`codecs/`) and height from normals
//! (`height/`).

pub mod ao;
pub mod bake;
pub mod carried;
pub mod codecs;
pub mod height;
pub mod layers;
pub mod mesh;
pub mod peer_runs;
pub mod peers;
pub mod realistic;
pub mod startup;
pub mod terrain;
pub mod transfer;

pub use bake::{run, table, BenchOptions};
