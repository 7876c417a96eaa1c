//! High poly to low poly on the device (`glsl/transfer.comp`; the definitions are
//! `math::mesh::transfer`): the driver builds and compacts the high mesh's acceleration structure
//! and one of the low mesh's UV layout (its triangles in texel space, at z = their index), then
//! one ray query a sample finds the low triangle and a second the high surface, band by band
//! of rows; the padding rounds are the mesh bake's (`mesh_pad.comp` over the rings of
//! `bake::mesh::rings`).

mod carried;
mod job;
mod maps;
mod pass;
#[cfg(feature = "bench")]
mod probe;

pub use carried::part_names;
pub use job::{Carried, CarriedMaps, RayMaps, RayNormals, SlotSample, TangentFrame, TextureWrap, TransferJob, TransferTimes, Transferred, MAX_SLOTS};
pub(in crate::bake) use pass::TransferPass;
#[cfg(feature = "bench")]
pub(in crate::bake) use probe::RayProbe;
