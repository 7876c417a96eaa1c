//! A job's layers: `--layer` and `[[job.layer]]` read into a [`LayerSpec`] (`spec.rs`), each
//! resolved into a [`JobLayer`] and read into what the device bakes (`resolve.rs`).

internal! {
    mod resolve;
    mod spec;
}

pub use resolve::{load_layers, resolve_layers, JobLayer, LayerContext};
pub use spec::LayerSpec;
