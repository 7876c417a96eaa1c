//! bumpbake: bakes bump (height) maps into normal maps with Vulkan compute shaders.
//!
//! The flow is one way: [`io::load_height`] decodes a [`HeightField`]; a [`Baker`], which owns one
//! Vulkan device, plans and runs the bake ([`BakePlan`], GLSL compute in `glsl/`); [`io`] encodes
//! the [`NormalMap`] and [`Derivatives`] to EXR or PNG through atomic renames.
//!
//! The API is small: the [`Baker`] and its [`bake::Request`], the field and settings types (also in
//! [`vocab`]), typed results ([`Baked`]), the [`Error`], the file entry points in [`io`], a job by
//! its scene keys in [`job`] (from a file or in memory, as the Python module calls it), scenes in
//! [`batch`], and the command line in `cli` behind the default `cli` feature. The math (kernels,
//! edge rules, Blinn's perturbed normal, the f64 reference), the passes' parts, the shaders'
//! interfaces and the report stay inside the crate (see `docs/architecture.md`).
#![deny(missing_docs)]
// Without the command line, what only it uses (its parsers' helpers, the batch merge, the cleanup
// on a signal) is unused; the default build, with it, checks for dead code in full.
#![cfg_attr(not(feature = "cli"), allow(dead_code, unused_imports))]

/// Modules the library uses but does not offer: `pub(crate)` in a normal build, `pub` under the
/// `internals` feature, which only the crate's own integration tests, examples and doc tests turn
/// on (through its dev-dependency on itself) to reach the f64 reference, the report's tables and
/// the passes' internals. A program gets the small API below and cannot name these.
macro_rules! internal {
    ($($(#[$attr:meta])* mod $name:ident;)*) => {$(
        #[cfg(feature = "internals")]
        $(#[$attr])* pub mod $name;
        #[cfg(not(feature = "internals"))]
        $(#[$attr])* pub(crate) mod $name;
    )*};
}

pub mod bake;
pub mod batch;
#[cfg(feature = "cli")]
pub mod cli;
pub mod error;
pub mod io;
pub mod job;
mod shaders;
pub(crate) mod vk;
pub mod vocab;

internal! {
    // The f64 oracles (the reference bake, the layers', meshes', previews' and the solve's) are
    // what the integration tests measure the device against: unused in a build without them.
    #[cfg_attr(not(feature = "internals"), allow(dead_code))]
    mod math;
    #[cfg(feature = "cli")]
    mod report;
}

pub use bake::{BakePlan, BakeStats, Baked, Baker, BakerOptions};
pub use error::{Error, Result};
pub use vk::device::list_devices;
pub use vk::{DeviceInfo, DeviceLimits, DeviceType, MemoryPath};
pub use vocab::{
    BakeSettings, Blend, Derivatives, GrayMap, Green, HeightField, Kernel, LayerKind, LayerSettings, MipNormals, NormalMap, Outputs,
    SampleDepth, Scale, Surface, UvTransform, Wrap,
};

/// `docs/library.md`'s examples, compiled by `cargo test` so the page cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../docs/library.md")]
struct LibraryPage;
