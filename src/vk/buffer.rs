//! Storage buffers in shared memory blocks: host-visible ones mapped for their whole life, and
//! device-local ones that only copy commands reach from the host (the staging path).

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
    /// Only the device touches it; the host fills and reads it through copies from and to
    /// staging buffers. Device-local memory, not mapped.
    Device,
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
        const DEVICE: &[F] = &[F::DEVICE_LOCAL, F::empty()];
        match self {
            MemoryUse::Upload => UPLOAD,
            MemoryUse::Readback => READBACK,
            MemoryUse::Device => DEVICE,
        }
    }
}

/// One device-memory allocation shared by the buffers of a group, mapped for its whole life
/// where the host uses it. Freed when its last buffer drops.
struct Block {
    shared: Arc<Shared>,
    memory: vk::DeviceMemory,
    /// Null for device-only memory.
    mapped: *mut u8,
    coherent: bool,
}

impl Block {
    fn range(&self) -> vk::MappedMemoryRange<'static> {
        vk::MappedMemoryRange::default().memory(self.memory).offset(0).size(vk::WHOLE_SIZE)
    }
}

impl Drop for Block {
    fn drop(&mut self) {
        // SAFETY: every buffer bound to this memory is destroyed (they hold the Arc).
        unsafe {
            if !self.mapped.is_null() {
                self.shared.device.unmap_memory(self.memory);
            }
            self.shared.device.free_memory(self.memory, None);
        }
    }
}

// SAFETY: the mapping pointer is only dereferenced through a Buffer borrowed for the access.
unsafe impl Send for Block {}
// SAFETY: as for Send: shared access to a Block never touches the mapping.
unsafe impl Sync for Block {}

/// A storage buffer (also a copy source and destination) bound into a shared memory block.
/// Freed on drop.
pub struct Buffer {
    shared: Arc<Shared>,
    buffer: vk::Buffer,
    block: Arc<Block>,
    offset: u64,
    size: u64,
}

/// One buffer to create in a [`Buffer::group`].
#[derive(Debug, Clone, Copy)]
pub struct BufferSpec {
    /// Bytes.
    pub size: u64,
    /// Upload or readback.
    pub usage: MemoryUse,
    /// Debug name.
    pub name: &'static str,
}

impl Buffer {
    /// Creates the buffers of `specs` (in that order) with as few allocations as their memory
    /// types allow: one block per memory type, each buffer at an aligned offset, and each block
    /// at least `min_block` bytes. (Many small allocations are what the validation layer's best
    /// practices warn against; allocators such as VMA keep blocks of a megabyte or more.)
    pub fn group(ctx: &Context, specs: &[BufferSpec], min_block: u64) -> Result<Vec<Self>> {
        let device = ctx.device();
        let oom = |what: &'static str, bytes: u64, reason: String| Error::DeviceMemory { what, bytes, reason };
        // Created buffers are destroyed on any failure below.
        struct Pending<'a>(&'a ash::Device, Vec<vk::Buffer>);
        impl Drop for Pending<'_> {
            fn drop(&mut self) {
                for b in &self.1 {
                    // SAFETY: not bound to anything in use.
                    unsafe { self.0.destroy_buffer(*b, None) };
                }
            }
        }
        let mut pending = Pending(device, Vec::new());
        let mut placed = Vec::new(); // (type index, flags, offset, requirements)
        for spec in specs {
            let info = vk::BufferCreateInfo::default()
                .size(spec.size.max(4))
                .usage(vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_SRC | vk::BufferUsageFlags::TRANSFER_DST)
                .sharing_mode(vk::SharingMode::EXCLUSIVE);
            // SAFETY: valid device and create info.
            let buffer = unsafe { device.create_buffer(&info, None) }.map_err(|e| oom(spec.name, spec.size, e.to_string()))?;
            pending.1.push(buffer);
            // SAFETY: the buffer was just created on this device.
            let req = unsafe { device.get_buffer_memory_requirements(buffer) };
            let (type_index, flags) = memory_type(&ctx.memory, req.memory_type_bits, spec.usage)
                .ok_or_else(|| oom(spec.name, spec.size, "no memory type of the kind it needs fits it".into()))?;
            placed.push((type_index, flags, req, spec.usage != MemoryUse::Device));
        }
        // Lay out each memory type's block.
        // Host-used and device-only buffers get separate blocks even of one memory type, so
        // only the host's are mapped.
        let mut blocks: Vec<(u32, vk::MemoryPropertyFlags, u64, bool)> = Vec::new();
        let mut offsets = Vec::new();
        for &(type_index, flags, req, host) in &placed {
            let slot = match blocks.iter().position(|b| b.0 == type_index && b.3 == host) {
                Some(i) => i,
                None => {
                    blocks.push((type_index, flags, 0, host));
                    blocks.len() - 1
                }
            };
            let offset = blocks[slot].2.next_multiple_of(req.alignment.max(1));
            blocks[slot].2 = offset + req.size;
            offsets.push((slot, offset));
        }
        let mut made: Vec<Arc<Block>> = Vec::new();
        for &(type_index, flags, size, host) in &blocks {
            let size = size.max(min_block);
            let alloc = vk::MemoryAllocateInfo::default().allocation_size(size).memory_type_index(type_index);
            let what = specs.iter().zip(&placed).find(|(_, p)| p.0 == type_index && p.3 == host).map(|(s, _)| s.name).unwrap_or("buffers");
            // SAFETY: valid device; the block frees itself on drop.
            let memory = unsafe { device.allocate_memory(&alloc, None) }.map_err(|e| oom(what, size, e.to_string()))?;
            let mapped = match host {
                false => std::ptr::null_mut(),
                // SAFETY: the memory was just allocated, host-visible, and is not mapped yet.
                true => match unsafe { device.map_memory(memory, 0, vk::WHOLE_SIZE, vk::MemoryMapFlags::empty()) } {
                    Ok(p) => p as *mut u8,
                    Err(e) => {
                        // SAFETY: the memory is unmapped, bound to nothing, and not used again.
                        unsafe { device.free_memory(memory, None) };
                        return Err(super::check("vkMapMemory")(e));
                    }
                },
            };
            ctx.shared.name(memory, what);
            made.push(Arc::new(Block {
                shared: ctx.shared.clone(),
                memory,
                mapped,
                coherent: flags.contains(vk::MemoryPropertyFlags::HOST_COHERENT),
            }));
        }
        let mut out = Vec::new();
        for (i, spec) in specs.iter().enumerate() {
            let (slot, offset) = offsets[i];
            let buffer = pending.1[i];
            // SAFETY: the offset is aligned and within the block.
            unsafe { device.bind_buffer_memory(buffer, made[slot].memory, offset) }.map_err(super::check("vkBindBufferMemory"))?;
            ctx.shared.name(buffer, spec.name);
            out.push(Buffer { shared: ctx.shared.clone(), buffer, block: made[slot].clone(), offset, size: spec.size });
        }
        pending.1.clear();
        Ok(out)
    }

    /// Size in bytes, as asked for.
    pub fn size(&self) -> u64 {
        self.size
    }

    pub(crate) fn handle(&self) -> vk::Buffer {
        self.buffer
    }

    fn ptr(&self) -> *mut u8 {
        assert!(!self.block.mapped.is_null(), "a device-only buffer has no mapping: copy through a staging buffer");
        // SAFETY: offset + size lies within the mapped block.
        unsafe { self.block.mapped.add(self.offset as usize) }
    }

    /// The mapping as `f32`s, for the host to fill. Call only while no submission using this
    /// buffer is in flight.
    pub fn as_f32_mut(&mut self) -> &mut [f32] {
        // SAFETY: the range is this buffer's alone, 4-aligned (storage-buffer alignment), and
        // exclusively borrowed.
        unsafe { std::slice::from_raw_parts_mut(self.ptr() as *mut f32, (self.size / 4) as usize) }
    }

    /// The mapping as `u32`s, for the host to fill (as [`Buffer::as_f32_mut`]).
    pub fn as_u32_mut(&mut self) -> &mut [u32] {
        // SAFETY: as in as_f32_mut; u32 and f32 have the same size and alignment.
        unsafe { std::slice::from_raw_parts_mut(self.ptr() as *mut u32, (self.size / 4) as usize) }
    }

    /// The mapping as `f32`s, after making device writes visible to the host. Call only after
    /// the submission that wrote it has finished.
    pub fn read_f32(&mut self) -> Result<&[f32]> {
        if !self.block.coherent {
            let range = self.block.range();
            // SAFETY: the memory is mapped in whole.
            unsafe { self.shared.device.invalidate_mapped_memory_ranges(std::slice::from_ref(&range)) }
                .map_err(super::check("vkInvalidateMappedMemoryRanges"))?;
        }
        // SAFETY: as in as_f32_mut.
        Ok(unsafe { std::slice::from_raw_parts(self.ptr() as *const f32, (self.size / 4) as usize) })
    }

    /// The mapping as 32-bit words, after making device writes visible to the host (as
    /// [`Buffer::read_f32`]).
    pub fn read_words(&mut self) -> Result<&[u32]> {
        let floats = self.read_f32()?;
        // SAFETY: same memory, same length, u32 and f32 have the same size and alignment.
        Ok(unsafe { std::slice::from_raw_parts(floats.as_ptr() as *const u32, floats.len()) })
    }

    /// The mapping as `u32`s, after making device writes visible to the host (as
    /// [`Buffer::read_f32`]).
    pub fn read_u32(&mut self) -> Result<Vec<u32>> {
        Ok(self.read_f32()?.iter().map(|v| v.to_bits()).collect())
    }

    /// Makes host writes visible to the device (a no-op on coherent memory).
    pub fn flush(&self) -> Result<()> {
        if !self.block.coherent {
            let range = self.block.range();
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
        // submitter waits on its fence before returning); the block outlives this call.
        unsafe { self.shared.device.destroy_buffer(self.buffer, None) };
    }
}

/// The first memory type of `type_bits` with the flags `usage` prefers most, and its flags.
pub(super) fn memory_type(
    props: &vk::PhysicalDeviceMemoryProperties,
    type_bits: u32,
    usage: MemoryUse,
) -> Option<(u32, vk::MemoryPropertyFlags)> {
    let types = &props.memory_types[..props.memory_type_count as usize];
    usage.preferences().iter().find_map(|&wanted| {
        types
            .iter()
            .enumerate()
            .find_map(|(i, t)| (type_bits & (1 << i) != 0 && t.property_flags.contains(wanted)).then_some((i as u32, t.property_flags)))
    })
}
