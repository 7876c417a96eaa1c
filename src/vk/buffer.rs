//! Storage buffers with their own memory, mapped for the host for their whole life.

use super::device::{Context, Shared};
use crate::error::{Error, Result};
use ash::vk;
use std::sync::Arc;

/// What the host does with a buffer, which decides the memory type it gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MemoryUse {
    /// The host writes, the shader reads: device-local and host-visible where the device has
    /// such memory (integrated GPUs, resizable BAR, lavapipe), plain host-visible otherwise.
    Upload,
    /// The shader writes, the host reads: host-cached memory where there is some, since
    /// uncached reads are slow.
    Readback,
}

impl MemoryUse {
    fn preferences(self) -> &'static [vk::MemoryPropertyFlags] {
        use vk::MemoryPropertyFlags as F;
        const UPLOAD: &[F] = &[
            F::from_raw(F::DEVICE_LOCAL.as_raw() | F::HOST_VISIBLE.as_raw() | F::HOST_COHERENT.as_raw()),
            F::from_raw(F::HOST_VISIBLE.as_raw() | F::HOST_COHERENT.as_raw()),
            F::HOST_VISIBLE,
        ];
        const READBACK: &[F] = &[
            F::from_raw(F::HOST_VISIBLE.as_raw() | F::HOST_CACHED.as_raw() | F::HOST_COHERENT.as_raw()),
            F::from_raw(F::HOST_VISIBLE.as_raw() | F::HOST_CACHED.as_raw()),
            F::from_raw(F::HOST_VISIBLE.as_raw() | F::HOST_COHERENT.as_raw()),
            F::HOST_VISIBLE,
        ];
        match self {
            MemoryUse::Upload => UPLOAD,
            MemoryUse::Readback => READBACK,
        }
    }
}

/// A storage buffer, its memory and a persistent host mapping. Freed on drop.
pub struct Buffer {
    shared: Arc<Shared>,
    buffer: vk::Buffer,
    memory: vk::DeviceMemory,
    mapped: *mut u8,
    size: u64,
    coherent: bool,
}

impl Buffer {
    /// Creates a host-mapped storage buffer of `size` bytes named `name`.
    pub fn new(ctx: &Context, size: u64, usage: MemoryUse, name: &'static str) -> Result<Self> {
        let device = ctx.device();
        let info = vk::BufferCreateInfo::default()
            .size(size.max(4))
            .usage(vk::BufferUsageFlags::STORAGE_BUFFER)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        let oom = |reason: String| Error::DeviceMemory { what: name, bytes: size, reason };
        // SAFETY: valid device and create info; every failure path below frees what it made.
        let buffer = unsafe { device.create_buffer(&info, None) }.map_err(|e| oom(e.to_string()))?;
        let req = unsafe { device.get_buffer_memory_requirements(buffer) };
        let Some((type_index, flags)) = memory_type(&ctx.memory, req.memory_type_bits, usage) else {
            unsafe { device.destroy_buffer(buffer, None) };
            return Err(oom("no host-visible memory type fits it".into()));
        };
        let alloc = vk::MemoryAllocateInfo::default().allocation_size(req.size).memory_type_index(type_index);
        let memory = match unsafe { device.allocate_memory(&alloc, None) } {
            Ok(m) => m,
            Err(e) => {
                unsafe { device.destroy_buffer(buffer, None) };
                return Err(oom(e.to_string()));
            }
        };
        let mapped = unsafe {
            device
                .bind_buffer_memory(buffer, memory, 0)
                .and_then(|()| device.map_memory(memory, 0, vk::WHOLE_SIZE, vk::MemoryMapFlags::empty()))
        };
        let mapped = match mapped {
            Ok(p) => p as *mut u8,
            Err(e) => {
                unsafe {
                    device.free_memory(memory, None);
                    device.destroy_buffer(buffer, None);
                }
                return Err(super::check("vkMapMemory")(e));
            }
        };
        ctx.shared.name(buffer, name);
        ctx.shared.name(memory, name);
        Ok(Self {
            shared: ctx.shared.clone(),
            buffer,
            memory,
            mapped,
            size,
            coherent: flags.contains(vk::MemoryPropertyFlags::HOST_COHERENT),
        })
    }

    /// Size in bytes, as asked for.
    pub fn size(&self) -> u64 {
        self.size
    }

    pub(crate) fn handle(&self) -> vk::Buffer {
        self.buffer
    }

    /// The mapping as `f32`s, for the host to fill. Call only while no submission using this
    /// buffer is in flight.
    pub fn as_f32_mut(&mut self) -> &mut [f32] {
        // SAFETY: the mapping is at least `size` bytes, 4-aligned (Vulkan maps to at least
        // minMemoryMapAlignment ≥ 64), and exclusively borrowed.
        unsafe { std::slice::from_raw_parts_mut(self.mapped as *mut f32, (self.size / 4) as usize) }
    }

    /// The mapping as `f32`s, after making device writes visible to the host. Call only after
    /// the submission that wrote it has finished.
    pub fn read_f32(&mut self) -> Result<&[f32]> {
        if !self.coherent {
            let range = vk::MappedMemoryRange::default().memory(self.memory).offset(0).size(vk::WHOLE_SIZE);
            // SAFETY: the memory is mapped in whole.
            unsafe { self.shared.device.invalidate_mapped_memory_ranges(std::slice::from_ref(&range)) }
                .map_err(super::check("vkInvalidateMappedMemoryRanges"))?;
        }
        // SAFETY: as in as_f32_mut.
        Ok(unsafe { std::slice::from_raw_parts(self.mapped as *const f32, (self.size / 4) as usize) })
    }

    /// The mapping as `u32`s, after making device writes visible to the host (as
    /// [`Buffer::read_f32`]).
    pub fn read_u32(&mut self) -> Result<Vec<u32>> {
        Ok(self.read_f32()?.iter().map(|v| v.to_bits()).collect())
    }

    /// Makes host writes visible to the device (a no-op on coherent memory).
    pub fn flush(&self) -> Result<()> {
        if !self.coherent {
            let range = vk::MappedMemoryRange::default().memory(self.memory).offset(0).size(vk::WHOLE_SIZE);
            // SAFETY: the memory is mapped in whole.
            unsafe { self.shared.device.flush_mapped_memory_ranges(std::slice::from_ref(&range)) }
                .map_err(super::check("vkFlushMappedMemoryRanges"))?;
        }
        Ok(())
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees no submission using the buffer is in flight (the
        // submitter waits on its fence before returning).
        unsafe {
            self.shared.device.unmap_memory(self.memory);
            self.shared.device.destroy_buffer(self.buffer, None);
            self.shared.device.free_memory(self.memory, None);
        }
    }
}

// SAFETY: the raw mapping pointer is only dereferenced through &self / &mut self.
unsafe impl Send for Buffer {}

fn memory_type(
    props: &vk::PhysicalDeviceMemoryProperties,
    type_bits: u32,
    usage: MemoryUse,
) -> Option<(u32, vk::MemoryPropertyFlags)> {
    let types = &props.memory_types[..props.memory_type_count as usize];
    usage.preferences().iter().find_map(|&wanted| {
        types.iter().enumerate().find_map(|(i, t)| {
            (type_bits & (1 << i) != 0 && t.property_flags.contains(wanted)).then_some((i as u32, t.property_flags))
        })
    })
}
