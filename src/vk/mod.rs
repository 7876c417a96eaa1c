//! Every `unsafe` line of bumpbake: a thin, owning layer over raw Vulkan (ash 0.38).
//!
//! One file per concept: [`instance`] (loader, instance, validation messenger), [`device`]
//! (physical-device choice and the logical device), [`buffer`] (RAII buffers with their memory),
//! [`memory_path`] (mapped buffers or device-local ones fed through staging copies),
//! [`pipeline`] (shader modules and specialized compute pipelines), [`commands`] (double-
//! buffered submission with fences, timestamp queries), [`accel`] (acceleration structures for ray
//! queries). Objects hold an `Arc` of the device they came
//! from, so they are destroyed before it whatever order their owners drop in.

pub mod accel;
pub mod buffer;
pub mod cache;
pub mod commands;
mod copies;
pub mod device;
pub mod instance;
pub mod memory_path;
pub mod pipeline;

pub use buffer::{Buffer, BufferSpec, MemoryUse};
pub use commands::{Recording, Submitter};
pub use device::{Context, DeviceInfo, DeviceLimits, DeviceType};
pub use memory_path::MemoryPath;
pub use pipeline::SLOTS;

use crate::error::Error;
use ash::vk;

/// Maps a failed Vulkan call to the library error, naming the call.
pub(crate) fn check(call: &'static str) -> impl FnOnce(vk::Result) -> Error {
    move |result| match result {
        vk::Result::ERROR_OUT_OF_DEVICE_MEMORY | vk::Result::ERROR_OUT_OF_HOST_MEMORY => {
            Error::DeviceMemory { what: call, bytes: 0, reason: result.to_string() }
        }
        _ => Error::Vulkan { call, result },
    }
}
