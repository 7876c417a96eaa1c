//! The definitions bumpbake computes: gradient kernels, edge rules, Blinn's perturbed normal,
//! and the plain-f64 CPU reference the GPU path is tested against. Nothing here touches Vulkan.

pub mod ao;
pub mod curvature;
pub mod integrate;
pub mod kernels;
pub mod layers;
pub mod mesh;
pub mod mips;
pub mod normal;
pub mod reference;
pub mod shading;
pub mod surface;
pub mod wrap;

pub use normal::{flat_normal, perturbed_normal};
