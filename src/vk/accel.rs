//! Acceleration structures for ray queries (`VK_KHR_acceleration_structure`): a triangle
//! mesh's bottom level, built by the driver and compacted, and a top level over instances of
//! bottom levels. Shaders reach a top level by its device address (`accelerationStructureEXT`
//! made from a `uvec2` push constant), so no descriptor type beyond storage buffers is needed.
//! On a GPU this is the hardware's ray-tracing path; lavapipe builds on the CPU.

use super::device::{Context, Shared};
use crate::error::{Error, Result};
use ash::khr::acceleration_structure as khr_accel;
use ash::vk;
use std::sync::Arc;

/// Allocations below this many bytes are rounded up to it: the validation layer's best
/// practices warn about small device allocations.
const MIN_ALLOCATION: u64 = 1 << 20;

/// A buffer with its own memory and device address (what acceleration-structure builds read
/// and write), mapped where the host fills it.
struct AddressedBuffer {
    shared: Arc<Shared>,
    buffer: vk::Buffer,
    memory: vk::DeviceMemory,
    address: u64,
    mapped: *mut u8,
    /// Whether host writes need a flush to reach the device.
    flush: bool,
}

impl AddressedBuffer {
    fn new(ctx: &Context, size: u64, usage: vk::BufferUsageFlags, host: bool, name: &str) -> Result<Self> {
        let device = ctx.device();
        let oom = |reason: String| Error::DeviceMemory {
            what: "a buffer read by address (an acceleration structure's, or textures)",
            bytes: size,
            reason,
        };
        let info = vk::BufferCreateInfo::default()
            .size(size.max(4))
            .usage(usage | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid device and create info.
        let buffer = unsafe { device.create_buffer(&info, None) }.map_err(|e| oom(e.to_string()))?;
        // SAFETY: the buffer was just created on this device.
        let req = unsafe { device.get_buffer_memory_requirements(buffer) };
        // The memory kinds storage buffers use: mapped uploads, or device-only memory.
        let usage = if host { super::MemoryUse::Upload } else { super::MemoryUse::Device };
        let Some((type_index, props)) = super::buffer::memory_type(&ctx.memory, req.memory_type_bits, usage) else {
            // SAFETY: not bound to anything.
            unsafe { device.destroy_buffer(buffer, None) };
            return Err(oom("no memory type of the kind it needs fits it".into()));
        };
        let mut flags = vk::MemoryAllocateFlagsInfo::default().flags(vk::MemoryAllocateFlags::DEVICE_ADDRESS);
        let alloc = vk::MemoryAllocateInfo::default()
            .allocation_size(req.size.max(MIN_ALLOCATION))
            .memory_type_index(type_index)
            .push_next(&mut flags);
        // SAFETY: valid device and allocate info.
        let memory = match unsafe { device.allocate_memory(&alloc, None) } {
            Ok(m) => m,
            Err(e) => {
                // SAFETY: not bound to anything.
                unsafe { device.destroy_buffer(buffer, None) };
                return Err(oom(e.to_string()));
            }
        };
        // SAFETY: the memory fits the buffer's requirements and neither is in use.
        let bound = unsafe { device.bind_buffer_memory(buffer, memory, 0) };
        let mapped = match bound.and_then(|()| {
            if host {
                // SAFETY: host-visible memory, mapped once for the buffer's life.
                unsafe { device.map_memory(memory, 0, vk::WHOLE_SIZE, vk::MemoryMapFlags::empty()) }.map(|p| p as *mut u8)
            } else {
                Ok(std::ptr::null_mut())
            }
        }) {
            Ok(p) => p,
            Err(e) => {
                // SAFETY: neither is in use.
                unsafe {
                    device.destroy_buffer(buffer, None);
                    device.free_memory(memory, None);
                }
                return Err(oom(e.to_string()));
            }
        };
        // SAFETY: a buffer created with SHADER_DEVICE_ADDRESS, bound to memory allocated with it.
        let address = unsafe { device.get_buffer_device_address(&vk::BufferDeviceAddressInfo::default().buffer(buffer)) };
        ctx.shared.name(buffer, name);
        let flush = host && !props.contains(vk::MemoryPropertyFlags::HOST_COHERENT);
        Ok(Self { shared: ctx.shared.clone(), buffer, memory, address, mapped, flush })
    }

    /// A host buffer holding `bytes`.
    fn filled(ctx: &Context, bytes: &[u8], usage: vk::BufferUsageFlags, name: &str) -> Result<Self> {
        let b = Self::new(ctx, bytes.len() as u64, usage, true, name)?;
        // SAFETY: the mapping covers at least `size` bytes and nothing else touches it yet.
        unsafe { std::ptr::copy_nonoverlapping(bytes.as_ptr(), b.mapped, bytes.len()) };
        if b.flush {
            let range = vk::MappedMemoryRange::default().memory(b.memory).offset(0).size(vk::WHOLE_SIZE);
            // SAFETY: the memory is mapped whole and not in use by the device.
            unsafe { ctx.device().flush_mapped_memory_ranges(std::slice::from_ref(&range)) }
                .map_err(super::check("vkFlushMappedMemoryRanges"))?;
        }
        Ok(b)
    }
}

impl Drop for AddressedBuffer {
    fn drop(&mut self) {
        // SAFETY: the owner waited for every submission that used the buffer.
        unsafe {
            if !self.mapped.is_null() {
                self.shared.device.unmap_memory(self.memory);
            }
            self.shared.device.destroy_buffer(self.buffer, None);
            self.shared.device.free_memory(self.memory, None);
        }
    }
}

/// Bytes shaders read by device address (`GL_EXT_buffer_reference`), past what one storage
/// buffer may hold (maxStorageBufferRange): a high mesh's textures. Host-visible, filled once.
pub struct AddressedData(AddressedBuffer);

impl AddressedData {
    /// A buffer holding `parts`' words, one after another.
    pub fn filled(ctx: &Context, parts: &[&[u32]], name: &str) -> Result<Self> {
        let bytes: usize = parts.iter().map(|p| std::mem::size_of_val(*p)).sum();
        let b = AddressedBuffer::new(ctx, bytes as u64, vk::BufferUsageFlags::STORAGE_BUFFER, true, name)?;
        let mut at = 0;
        for p in parts {
            let n = std::mem::size_of_val(*p);
            // SAFETY: the mapping covers `bytes`, the parts' sum, and nothing else touches it yet.
            unsafe { std::ptr::copy_nonoverlapping(p.as_ptr() as *const u8, b.mapped.add(at), n) };
            at += n;
        }
        if b.flush {
            let range = vk::MappedMemoryRange::default().memory(b.memory).offset(0).size(vk::WHOLE_SIZE);
            // SAFETY: the memory is mapped whole and not in use by the device.
            unsafe { ctx.device().flush_mapped_memory_ranges(std::slice::from_ref(&range)) }
                .map_err(super::check("vkFlushMappedMemoryRanges"))?;
        }
        Ok(AddressedData(b))
    }

    /// Its device address.
    pub fn address(&self) -> u64 {
        self.0.address
    }
}

/// An acceleration structure with its storage. Freed on drop.
pub struct AccelerationStructure {
    loader: khr_accel::Device,
    handle: vk::AccelerationStructureKHR,
    /// Its memory: dropped after the handle.
    _storage: AddressedBuffer,
    address: u64,
}

impl AccelerationStructure {
    /// The address as the two words of a shader's `uvec2` (low, high).
    pub fn address_words(&self) -> [u32; 2] {
        [self.address as u32, (self.address >> 32) as u32]
    }

    fn create(ctx: &Context, loader: &khr_accel::Device, ty: vk::AccelerationStructureTypeKHR, size: u64, name: &str) -> Result<Self> {
        let storage = AddressedBuffer::new(ctx, size, vk::BufferUsageFlags::ACCELERATION_STRUCTURE_STORAGE_KHR, false, name)?;
        let info = vk::AccelerationStructureCreateInfoKHR::default().buffer(storage.buffer).size(size).ty(ty);
        // SAFETY: the buffer was made for acceleration-structure storage and is large enough.
        let handle =
            unsafe { loader.create_acceleration_structure(&info, None) }.map_err(super::check("vkCreateAccelerationStructureKHR"))?;
        // SAFETY: a structure just created on this device.
        let address = unsafe {
            loader.get_acceleration_structure_device_address(
                &vk::AccelerationStructureDeviceAddressInfoKHR::default().acceleration_structure(handle),
            )
        };
        ctx.shared.name(handle, name);
        Ok(Self { loader: loader.clone(), handle, _storage: storage, address })
    }
}

impl Drop for AccelerationStructure {
    fn drop(&mut self) {
        // SAFETY: the owner waited for every submission that used the structure.
        unsafe { self.loader.destroy_acceleration_structure(self.handle, None) };
    }
}

/// What building a bottom level took.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct BuildStats {
    /// Bytes of the structure before compaction.
    pub built_bytes: u64,
    /// Bytes after compaction (what stays resident).
    pub compacted_bytes: u64,
    /// Bytes of scratch memory the build used.
    pub scratch_bytes: u64,
}

fn loader(ctx: &Context) -> Result<(&khr_accel::Device, u64)> {
    ctx.accel.as_ref().map(|(l, a)| (l, *a)).ok_or_else(|| Error::NoDevice(no_ray_queries(ctx.info())))
}

/// The one line a device without ray queries gets.
pub fn no_ray_queries(info: &super::DeviceInfo) -> String {
    let others: Vec<String> = super::device::list_devices()
        .unwrap_or_default()
        .into_iter()
        .filter(|d| d.ray_queries)
        .map(|d| format!("{}: {}", d.index, d.label()))
        .collect();
    let have =
        if others.is_empty() { "no device here has them".to_string() } else { format!("devices that have them: {}", others.join(", ")) };
    format!(
        "device {} ({}) has no ray queries (VK_KHR_ray_query with VK_KHR_acceleration_structure, Vulkan 1.2); {have}; on Debian 12, lavapipe has them from bookworm-backports' mesa-vulkan-drivers (make deps)",
        info.index,
        info.label()
    )
}

/// Records `record` into a one-time command buffer, submits it on the compute queue, and
/// waits.
fn one_time(ctx: &Context, record: impl FnOnce(vk::CommandBuffer)) -> Result<()> {
    let device = ctx.device();
    let pool_info = vk::CommandPoolCreateInfo::default().queue_family_index(ctx.queue_family).flags(vk::CommandPoolCreateFlags::TRANSIENT);
    // SAFETY: valid device and create info.
    let pool = unsafe { device.create_command_pool(&pool_info, None) }.map_err(super::check("vkCreateCommandPool"))?;
    struct Guard<'a>(&'a ash::Device, vk::CommandPool, vk::Fence);
    impl Drop for Guard<'_> {
        fn drop(&mut self) {
            // SAFETY: the submission finished (waited on) or never started.
            unsafe {
                self.0.destroy_fence(self.2, None);
                self.0.destroy_command_pool(self.1, None);
            }
        }
    }
    // SAFETY: valid device.
    let fence = unsafe { device.create_fence(&vk::FenceCreateInfo::default(), None) }.map_err(super::check("vkCreateFence"))?;
    let _guard = Guard(device, pool, fence);
    let alloc = vk::CommandBufferAllocateInfo::default().command_pool(pool).level(vk::CommandBufferLevel::PRIMARY).command_buffer_count(1);
    // SAFETY: a pool of this device.
    let cmd = unsafe { device.allocate_command_buffers(&alloc) }.map_err(super::check("vkAllocateCommandBuffers"))?[0];
    let begin = vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
    // SAFETY: a fresh command buffer.
    unsafe { device.begin_command_buffer(cmd, &begin) }.map_err(super::check("vkBeginCommandBuffer"))?;
    record(cmd);
    // Builds and copies before whatever reads the structures next: later builds, ray queries.
    let barrier = vk::MemoryBarrier::default()
        .src_access_mask(vk::AccessFlags::ACCELERATION_STRUCTURE_WRITE_KHR)
        .dst_access_mask(vk::AccessFlags::ACCELERATION_STRUCTURE_READ_KHR | vk::AccessFlags::SHADER_READ);
    // SAFETY: the command buffer is recording.
    unsafe {
        device.cmd_pipeline_barrier(
            cmd,
            vk::PipelineStageFlags::ACCELERATION_STRUCTURE_BUILD_KHR,
            vk::PipelineStageFlags::ACCELERATION_STRUCTURE_BUILD_KHR | vk::PipelineStageFlags::COMPUTE_SHADER,
            vk::DependencyFlags::empty(),
            std::slice::from_ref(&barrier),
            &[],
            &[],
        );
        device.end_command_buffer(cmd).map_err(super::check("vkEndCommandBuffer"))?;
        let submit = vk::SubmitInfo::default().command_buffers(std::slice::from_ref(&cmd));
        device.queue_submit(ctx.queue, std::slice::from_ref(&submit), fence).map_err(super::check("vkQueueSubmit"))?;
        let timeout = super::commands::GPU_TIMEOUT.as_nanos() as u64;
        device.wait_for_fences(std::slice::from_ref(&fence), true, timeout).map_err(super::check("vkWaitForFences"))?;
    }
    Ok(())
}

fn bytes_of<T: Copy>(v: &[T]) -> &[u8] {
    // SAFETY: plain-old-data slices (f32, u32 and Vulkan's instance records) read as bytes.
    unsafe { std::slice::from_raw_parts(v.as_ptr() as *const u8, std::mem::size_of_val(v)) }
}

/// Builds the bottom level of the triangles `indices` (three per triangle) over `positions`,
/// opaque, preferring fast traces, then compacts it where the driver can make it smaller.
pub fn build_triangles(ctx: &Context, positions: &[[f32; 3]], indices: &[u32], name: &str) -> Result<(AccelerationStructure, BuildStats)> {
    let (loader, scratch_alignment) = loader(ctx)?;
    let triangles = (indices.len() / 3) as u32;
    let input = vk::BufferUsageFlags::ACCELERATION_STRUCTURE_BUILD_INPUT_READ_ONLY_KHR;
    let vertices = AddressedBuffer::filled(ctx, bytes_of(positions), input, &format!("{name} vertices"))?;
    let index_buf = AddressedBuffer::filled(ctx, bytes_of(indices), input, &format!("{name} indices"))?;
    let tri = vk::AccelerationStructureGeometryTrianglesDataKHR::default()
        .vertex_format(vk::Format::R32G32B32_SFLOAT)
        .vertex_data(vk::DeviceOrHostAddressConstKHR { device_address: vertices.address })
        .vertex_stride(12)
        .max_vertex(positions.len().saturating_sub(1) as u32)
        .index_type(vk::IndexType::UINT32)
        .index_data(vk::DeviceOrHostAddressConstKHR { device_address: index_buf.address });
    let geometry = vk::AccelerationStructureGeometryKHR::default()
        .geometry_type(vk::GeometryTypeKHR::TRIANGLES)
        .geometry(vk::AccelerationStructureGeometryDataKHR { triangles: tri })
        .flags(vk::GeometryFlagsKHR::OPAQUE);
    let flags = vk::BuildAccelerationStructureFlagsKHR::PREFER_FAST_TRACE | vk::BuildAccelerationStructureFlagsKHR::ALLOW_COMPACTION;
    let built =
        build(ctx, loader, scratch_alignment, vk::AccelerationStructureTypeKHR::BOTTOM_LEVEL, geometry, triangles, flags, name, true)?;
    let (full, stats, compacted) = built;
    let compacted = compacted.unwrap_or(stats.built_bytes);
    // A driver that cannot shrink it (lavapipe reports the built size) keeps the structure as
    // built: a copy would hold both at once, twice the memory, for nothing.
    if compacted >= stats.built_bytes {
        return Ok((full, BuildStats { compacted_bytes: stats.built_bytes, ..stats }));
    }
    let small = AccelerationStructure::create(ctx, loader, vk::AccelerationStructureTypeKHR::BOTTOM_LEVEL, compacted, name)?;
    one_time(ctx, |cmd| {
        let copy = vk::CopyAccelerationStructureInfoKHR::default()
            .src(full.handle)
            .dst(small.handle)
            .mode(vk::CopyAccelerationStructureModeKHR::COMPACT);
        // SAFETY: both structures are of this device; the source's build finished.
        unsafe { loader.cmd_copy_acceleration_structure(cmd, &copy) };
    })?;
    drop(full);
    Ok((small, BuildStats { compacted_bytes: compacted, ..stats }))
}

/// The identity as an instance's row-major 3×4 transform.
pub const IDENTITY: [f32; 12] = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0];

/// Builds a top level over `instances`: each a bottom level, its row-major 3×4 object-to-world
/// transform, and the 24-bit custom index shaders read back.
pub fn build_instances(ctx: &Context, instances: &[(&AccelerationStructure, [f32; 12], u32)], name: &str) -> Result<AccelerationStructure> {
    let (loader, scratch_alignment) = loader(ctx)?;
    let records: Vec<vk::AccelerationStructureInstanceKHR> = instances
        .iter()
        .map(|(blas, transform, index)| vk::AccelerationStructureInstanceKHR {
            transform: vk::TransformMatrixKHR { matrix: *transform },
            instance_custom_index_and_mask: vk::Packed24_8::new(*index, 0xff),
            instance_shader_binding_table_record_offset_and_flags: vk::Packed24_8::new(
                0,
                vk::GeometryInstanceFlagsKHR::FORCE_OPAQUE.as_raw() as u8,
            ),
            acceleration_structure_reference: vk::AccelerationStructureReferenceKHR { device_handle: blas.address },
        })
        .collect();
    let input = vk::BufferUsageFlags::ACCELERATION_STRUCTURE_BUILD_INPUT_READ_ONLY_KHR;
    let buf = AddressedBuffer::filled(ctx, bytes_of(&records), input, &format!("{name} instances"))?;
    let data = vk::AccelerationStructureGeometryInstancesDataKHR::default()
        .array_of_pointers(false)
        .data(vk::DeviceOrHostAddressConstKHR { device_address: buf.address });
    let geometry = vk::AccelerationStructureGeometryKHR::default()
        .geometry_type(vk::GeometryTypeKHR::INSTANCES)
        .geometry(vk::AccelerationStructureGeometryDataKHR { instances: data })
        .flags(vk::GeometryFlagsKHR::OPAQUE);
    let flags = vk::BuildAccelerationStructureFlagsKHR::PREFER_FAST_TRACE;
    let ty = vk::AccelerationStructureTypeKHR::TOP_LEVEL;
    let (tlas, _, _) = build(ctx, loader, scratch_alignment, ty, geometry, records.len() as u32, flags, name, false)?;
    Ok(tlas)
}

/// One build of `count` primitives of `geometry`; with `compact`, also the compacted size.
#[allow(clippy::too_many_arguments)]
fn build(
    ctx: &Context,
    loader: &khr_accel::Device,
    scratch_alignment: u64,
    ty: vk::AccelerationStructureTypeKHR,
    geometry: vk::AccelerationStructureGeometryKHR<'_>,
    count: u32,
    flags: vk::BuildAccelerationStructureFlagsKHR,
    name: &str,
    compact: bool,
) -> Result<(AccelerationStructure, BuildStats, Option<u64>)> {
    let device = ctx.device();
    let geometries = [geometry];
    let mut info = vk::AccelerationStructureBuildGeometryInfoKHR::default()
        .ty(ty)
        .flags(flags)
        .mode(vk::BuildAccelerationStructureModeKHR::BUILD)
        .geometries(&geometries);
    let mut sizes = vk::AccelerationStructureBuildSizesInfoKHR::default();
    // SAFETY: the geometry's addresses are valid; a plain size query.
    unsafe { loader.get_acceleration_structure_build_sizes(vk::AccelerationStructureBuildTypeKHR::DEVICE, &info, &[count], &mut sizes) };
    let structure = AccelerationStructure::create(ctx, loader, ty, sizes.acceleration_structure_size, name)?;
    let scratch_bytes = sizes.build_scratch_size + scratch_alignment;
    let scratch = AddressedBuffer::new(ctx, scratch_bytes, vk::BufferUsageFlags::STORAGE_BUFFER, false, &format!("{name} scratch"))?;
    let scratch_address = scratch.address.div_ceil(scratch_alignment) * scratch_alignment;
    info = info.dst_acceleration_structure(structure.handle).scratch_data(vk::DeviceOrHostAddressKHR { device_address: scratch_address });
    let range = vk::AccelerationStructureBuildRangeInfoKHR::default().primitive_count(count);
    let pool = if compact {
        let q = vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::ACCELERATION_STRUCTURE_COMPACTED_SIZE_KHR).query_count(1);
        // SAFETY: valid device and create info.
        Some(unsafe { device.create_query_pool(&q, None) }.map_err(super::check("vkCreateQueryPool"))?)
    } else {
        None
    };
    let recorded = one_time(ctx, |cmd| {
        // SAFETY: the command buffer is recording; every handle and address belongs to this device
        // and lives until the wait in one_time.
        unsafe {
            if let Some(pool) = pool {
                device.cmd_reset_query_pool(cmd, pool, 0, 1);
            }
            loader.cmd_build_acceleration_structures(cmd, std::slice::from_ref(&info), &[std::slice::from_ref(&range)]);
            if let Some(pool) = pool {
                let barrier = vk::MemoryBarrier::default()
                    .src_access_mask(vk::AccessFlags::ACCELERATION_STRUCTURE_WRITE_KHR)
                    .dst_access_mask(vk::AccessFlags::ACCELERATION_STRUCTURE_READ_KHR);
                let stage = vk::PipelineStageFlags::ACCELERATION_STRUCTURE_BUILD_KHR;
                device.cmd_pipeline_barrier(cmd, stage, stage, vk::DependencyFlags::empty(), std::slice::from_ref(&barrier), &[], &[]);
                loader.cmd_write_acceleration_structures_properties(
                    cmd,
                    &[structure.handle],
                    vk::QueryType::ACCELERATION_STRUCTURE_COMPACTED_SIZE_KHR,
                    pool,
                    0,
                );
            }
        }
    });
    let compacted = match pool {
        Some(pool) => {
            let mut size = [0u64];
            let read = recorded.and_then(|()| {
                // SAFETY: the query was written by the submission just waited for.
                unsafe { device.get_query_pool_results(pool, 0, &mut size, vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT) }
                    .map_err(super::check("vkGetQueryPoolResults"))
            });
            // SAFETY: no submission uses the pool any more.
            unsafe { device.destroy_query_pool(pool, None) };
            read?;
            Some(size[0])
        }
        None => {
            recorded?;
            None
        }
    };
    let stats = BuildStats { built_bytes: sizes.acceleration_structure_size, compacted_bytes: 0, scratch_bytes };
    Ok((structure, stats, compacted))
}
