//! The core bake shader's interface on the host: its pipeline variants (`pipelines.rs`), its
//! push constants and the host's finite arithmetic (`push.rs`), and what its normals buffer
//! holds (`packing.rs`).

internal! {
    mod packing;
    mod pipelines;
    mod push;
}
