//! bumpbake: bakes bump (height) maps into normal maps with Vulkan compute shaders.
//!
//! The flow is one way: [`io::load_height`] decodes a [`HeightField`]; a [`Baker`], which owns one
//! Vulkan device, plans and runs the bake ([`BakePlan`], GLSL compute in `glsl/`); [`io`] encodes
//! the [`NormalMap`] and [`Derivatives`] to EXR or PNG through atomic renames.
//!
//! The math (kernels, edge rules, Blinn's perturbed normal, the f64 reference) lives in [`math`].
#![deny(missing_docs)]

pub mod bake;
pub mod batch;
pub mod error;
pub mod io;
pub mod job;
pub mod math;
pub mod report;
mod shaders;
pub(crate) mod vk;
pub mod vocab;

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
