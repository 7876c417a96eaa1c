//! Physical-device listing and choice, and the [`Context`]: one logical device with a compute
//! queue, shared by everything a baker creates.

use super::cache::CacheIdentity;
use super::instance::{Instance, ValidationLog};
use super::memory_path::MemoryPath;
use crate::error::{Error, Result};
use ash::{ext::debug_utils, vk};
use std::ffi::CString;
use std::fmt;
use std::sync::Arc;

/// The kind of a Vulkan device, in the order bumpbake prefers them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum DeviceType {
    /// A discrete GPU.
    Discrete,
    /// A GPU sharing memory with the CPU.
    Integrated,
    /// A virtualised GPU.
    Virtual,
    /// A CPU implementation such as lavapipe.
    Cpu,
    /// Anything else.
    Other,
}

impl fmt::Display for DeviceType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            DeviceType::Discrete => "discrete GPU",
            DeviceType::Integrated => "integrated GPU",
            DeviceType::Virtual => "virtual GPU",
            DeviceType::Cpu => "CPU",
            DeviceType::Other => "other",
        })
    }
}

/// The limits a bake plan must respect.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DeviceLimits {
    /// maxStorageBufferRange: the largest storage buffer a shader may see, in bytes.
    pub max_storage_buffer_range: u64,
    /// maxComputeWorkGroupCount for X and Y.
    pub max_workgroup_count: [u32; 2],
    /// Bytes of device memory one bake's buffers may use together: the device-local heap's
    /// size, or less where the user caps it (`--max-device-memory`).
    pub memory_budget: u64,
}

/// What `bumpbake devices` shows about one device.
#[derive(Debug, Clone)]
pub struct DeviceInfo {
    /// Index in enumeration order: the value `--device` takes.
    pub index: usize,
    /// The driver's name for the device.
    pub name: String,
    /// Its kind.
    pub device_type: DeviceType,
    /// Vulkan version it supports, "major.minor.patch".
    pub api_version: String,
    /// Whether it has a queue with compute.
    pub has_compute: bool,
    /// Whether its compute queue supports timestamp queries.
    pub timestamps: bool,
    /// Nanoseconds per timestamp tick.
    pub timestamp_period_ns: f32,
    /// Bake-relevant limits.
    pub limits: DeviceLimits,
    /// maxImageDimension2D, for information.
    pub max_image_dimension_2d: u32,
    /// vendorID, deviceID and pipelineCacheUUID: what a pipeline cache file must match.
    pub cache_identity: CacheIdentity,
    /// The memory path its memory types call for (`--memory` may force the other).
    pub memory_path: MemoryPath,
    /// Why that path.
    pub memory_reason: String,
    /// A queue family for transfers alone (a DMA engine), which the staging path's copies use;
    /// `None` where copies go on the compute queue.
    pub transfer_family: Option<u32>,
    /// Whether it has ray queries from compute shaders (Vulkan 1.2 with
    /// `VK_KHR_acceleration_structure`, `VK_KHR_ray_query` and buffer device addresses), which
    /// `bumpbake transfer` needs; bumpbake enables them where it does.
    pub ray_queries: bool,
}

impl DeviceInfo {
    /// The device as reports and tables name it: its name and kind, `llvmpipe (…) (CPU)`.
    pub fn label(&self) -> String {
        format!("{} ({})", self.name, self.device_type)
    }
}

struct Candidate {
    physical: vk::PhysicalDevice,
    info: DeviceInfo,
    queue_family: Option<u32>,
    /// minAccelerationStructureScratchOffsetAlignment, where it has ray queries.
    scratch_alignment: u64,
}

/// The device extensions ray queries take (all promoted to or available on Vulkan 1.2).
pub(crate) const RAY_QUERY_EXTENSIONS: [&std::ffi::CStr; 3] =
    [ash::khr::acceleration_structure::NAME, ash::khr::ray_query::NAME, ash::khr::deferred_host_operations::NAME];

/// Whether `physical` has ray queries (see [`DeviceInfo::ray_queries`]), and its scratch
/// alignment for acceleration-structure builds.
fn ray_query_support(instance: &ash::Instance, physical: vk::PhysicalDevice, api_version: u32) -> (bool, u64) {
    if vk::api_version_minor(api_version) < 2 && vk::api_version_major(api_version) == 1 {
        return (false, 0);
    }
    // SAFETY: plain queries on a physical device of this instance.
    let extensions = unsafe { instance.enumerate_device_extension_properties(physical) }.unwrap_or_default();
    let has = |name: &std::ffi::CStr| extensions.iter().any(|e| e.extension_name_as_c_str() == Ok(name));
    if !RAY_QUERY_EXTENSIONS.iter().all(|n| has(n)) {
        return (false, 0);
    }
    let mut accel = vk::PhysicalDeviceAccelerationStructureFeaturesKHR::default();
    let mut query = vk::PhysicalDeviceRayQueryFeaturesKHR::default();
    let mut v12 = vk::PhysicalDeviceVulkan12Features::default();
    let mut features = vk::PhysicalDeviceFeatures2::default().push_next(&mut accel).push_next(&mut query).push_next(&mut v12);
    // SAFETY: as above; the chained structs outlive the call.
    unsafe { instance.get_physical_device_features2(physical, &mut features) };
    let supported = accel.acceleration_structure == vk::TRUE && query.ray_query == vk::TRUE && v12.buffer_device_address == vk::TRUE;
    let mut accel_props = vk::PhysicalDeviceAccelerationStructurePropertiesKHR::default();
    let mut props = vk::PhysicalDeviceProperties2::default().push_next(&mut accel_props);
    // SAFETY: as above.
    unsafe { instance.get_physical_device_properties2(physical, &mut props) };
    (supported, (accel_props.min_acceleration_structure_scratch_offset_alignment as u64).max(1))
}

fn candidates(instance: &ash::Instance) -> Result<Vec<Candidate>> {
    // SAFETY: plain queries on a valid instance.
    let physicals = unsafe { instance.enumerate_physical_devices() }.map_err(super::check("vkEnumeratePhysicalDevices"))?;
    let mut out = Vec::new();
    for (index, physical) in physicals.into_iter().enumerate() {
        // SAFETY: plain queries on a physical device of this instance.
        let props = unsafe { instance.get_physical_device_properties(physical) };
        // SAFETY: as above.
        let families = unsafe { instance.get_physical_device_queue_family_properties(physical) };
        let compute = |f: &vk::QueueFamilyProperties| f.queue_flags.contains(vk::QueueFlags::COMPUTE);
        // Prefer a compute family that can time itself.
        let queue_family = families
            .iter()
            .position(|f| compute(f) && f.timestamp_valid_bits > 0)
            .or_else(|| families.iter().position(compute))
            .map(|i| i as u32);
        let timestamps =
            queue_family.map(|i| families[i as usize].timestamp_valid_bits > 0 && props.limits.timestamp_period > 0.0).unwrap_or(false);
        let device_type = match props.device_type {
            vk::PhysicalDeviceType::DISCRETE_GPU => DeviceType::Discrete,
            vk::PhysicalDeviceType::INTEGRATED_GPU => DeviceType::Integrated,
            vk::PhysicalDeviceType::VIRTUAL_GPU => DeviceType::Virtual,
            vk::PhysicalDeviceType::CPU => DeviceType::Cpu,
            _ => DeviceType::Other,
        };
        let v = props.api_version;
        // SAFETY: a plain query on a physical device of this instance.
        let memory = unsafe { instance.get_physical_device_memory_properties(physical) };
        let (memory_path, memory_reason) = MemoryPath::choose(&memory);
        let transfer_family = families
            .iter()
            .position(|f| {
                f.queue_count > 0
                    && f.queue_flags.contains(vk::QueueFlags::TRANSFER)
                    && !f.queue_flags.intersects(vk::QueueFlags::COMPUTE | vk::QueueFlags::GRAPHICS)
            })
            .map(|i| i as u32);
        let (ray_queries, scratch_alignment) = ray_query_support(instance, physical, v);
        // The largest heap: a conservative stand-in for what this process may allocate.
        let memory_budget = memory.memory_heaps[..memory.memory_heap_count as usize].iter().map(|h| h.size).max().unwrap_or(0);
        out.push(Candidate {
            physical,
            queue_family,
            scratch_alignment,
            info: DeviceInfo {
                index,
                name: props.device_name_as_c_str().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|_| "(unnamed)".into()),
                device_type,
                api_version: format!("{}.{}.{}", vk::api_version_major(v), vk::api_version_minor(v), vk::api_version_patch(v)),
                has_compute: queue_family.is_some(),
                timestamps,
                timestamp_period_ns: props.limits.timestamp_period,
                limits: DeviceLimits {
                    max_storage_buffer_range: props.limits.max_storage_buffer_range as u64,
                    max_workgroup_count: [props.limits.max_compute_work_group_count[0], props.limits.max_compute_work_group_count[1]],
                    memory_budget,
                },
                max_image_dimension_2d: props.limits.max_image_dimension2_d,
                cache_identity: CacheIdentity { vendor_id: props.vendor_id, device_id: props.device_id, uuid: props.pipeline_cache_uuid },
                memory_path,
                memory_reason,
                transfer_family,
                ray_queries,
            },
        });
    }
    Ok(out)
}

/// Lists every Vulkan device the loader offers, in enumeration order.
pub fn list_devices() -> Result<Vec<DeviceInfo>> {
    let instance = Instance::new(false)?;
    Ok(candidates(&instance.instance)?.into_iter().map(|c| c.info).collect())
}

/// The device and the instance it came from. Dropped last: every object holds an `Arc` of it.
pub(crate) struct Shared {
    pub device: ash::Device,
    pub debug_utils: Option<debug_utils::Device>,
    /// Pipelines are created through this cache (loaded from disk where a valid file exists).
    pub pipeline_cache: vk::PipelineCache,
    // Declared after `device`: the instance is destroyed once the device is gone.
    pub instance: Instance,
}

impl Shared {
    /// Gives a Vulkan object a debug name (shown by the validation layer and by RenderDoc).
    pub fn name<H: vk::Handle>(&self, handle: H, name: &str) {
        if let (Some(du), Ok(name)) = (&self.debug_utils, CString::new(name)) {
            let info = vk::DebugUtilsObjectNameInfoEXT::default().object_handle(handle).object_name(&name);
            // SAFETY: the handle belongs to this device. A failed name is harmless.
            let _ = unsafe { du.set_debug_utils_object_name(&info) };
        }
    }
}

impl Drop for Shared {
    fn drop(&mut self) {
        // SAFETY: every child object holds an Arc<Shared>, so none is alive now.
        unsafe {
            let _ = self.device.device_wait_idle();
            self.device.destroy_pipeline_cache(self.pipeline_cache, None);
            self.device.destroy_device(None);
        }
    }
}

/// One Vulkan device with a compute queue (and a transfer queue where the device has a family
/// for transfers alone): what a baker owns.
pub struct Context {
    pub(crate) shared: Arc<Shared>,
    pub(crate) queue: vk::Queue,
    pub(crate) queue_family: u32,
    /// The transfer queue and its family, where the device has one.
    pub(crate) transfer: Option<(vk::Queue, u32)>,
    pub(crate) memory: vk::PhysicalDeviceMemoryProperties,
    info: DeviceInfo,
    cache_file: Option<std::path::PathBuf>,
    /// The hash of the cache file's bytes as loaded, where one was.
    cache_loaded: Option<blake3::Hash>,
    /// Acceleration-structure commands and their scratch alignment, where the device has ray
    /// queries (they are enabled then).
    pub(crate) accel: Option<(ash::khr::acceleration_structure::Device, u64)>,
}

impl Context {
    /// Opens a device: `choice` is an index from [`list_devices`]; `None` picks the first
    /// discrete GPU, then integrated, virtual, CPU. `validation` turns on the Khronos layer.
    pub fn new(validation: bool, choice: Option<usize>) -> Result<Self> {
        let instance = Instance::new(validation)?;
        let all = candidates(&instance.instance)?;
        let chosen = match choice {
            Some(index) => {
                let c = all.iter().find(|c| c.info.index == index).ok_or(Error::DeviceIndex { index, count: all.len() })?;
                if c.queue_family.is_none() {
                    return Err(Error::NoDevice(format!("device {index} ({}) has no compute queue", c.info.name)));
                }
                c
            }
            None => {
                all.iter().filter(|c| c.queue_family.is_some()).min_by_key(|c| (c.info.device_type, c.info.index)).ok_or_else(|| {
                    Error::NoDevice(if all.is_empty() {
                        "the loader found no device".into()
                    } else {
                        format!("{} device(s), none with compute", all.len())
                    })
                })?
            }
        };
        let queue_family = chosen.queue_family.expect("filtered above");
        let priorities = [1.0f32];
        let mut queue_infos = vec![vk::DeviceQueueCreateInfo::default().queue_family_index(queue_family).queue_priorities(&priorities)];
        if let Some(family) = chosen.info.transfer_family {
            queue_infos.push(vk::DeviceQueueCreateInfo::default().queue_family_index(family).queue_priorities(&priorities));
        }
        let rays = chosen.info.ray_queries;
        let extension_ptrs: Vec<*const std::ffi::c_char> =
            if rays { RAY_QUERY_EXTENSIONS.iter().map(|n| n.as_ptr()).collect() } else { Vec::new() };
        let mut accel_features = vk::PhysicalDeviceAccelerationStructureFeaturesKHR::default().acceleration_structure(true);
        let mut query_features = vk::PhysicalDeviceRayQueryFeaturesKHR::default().ray_query(true);
        let mut v12_features = vk::PhysicalDeviceVulkan12Features::default().buffer_device_address(true);
        let mut create_info = vk::DeviceCreateInfo::default().queue_create_infos(&queue_infos).enabled_extension_names(&extension_ptrs);
        if rays {
            create_info = create_info.push_next(&mut accel_features).push_next(&mut query_features).push_next(&mut v12_features);
        }
        // SAFETY: the physical device came from this instance; pointers outlive the call.
        let device =
            unsafe { instance.instance.create_device(chosen.physical, &create_info, None) }.map_err(super::check("vkCreateDevice"))?;
        // SAFETY: the device was created with one queue of this family.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        // SAFETY: as above, for the transfer family where one was created.
        let transfer = chosen.info.transfer_family.map(|f| (unsafe { device.get_device_queue(f, 0) }, f));
        // SAFETY: a plain query on the physical device the device came from.
        let memory = unsafe { instance.instance.get_physical_device_memory_properties(chosen.physical) };
        let debug_utils = instance.debug_utils.as_ref().map(|_| debug_utils::Device::new(&instance.instance, &device));
        let info = chosen.info.clone();
        let cache_file = super::cache::path(&info.cache_identity);
        let initial = cache_file.as_deref().and_then(|p| super::cache::load(p, &info.cache_identity));
        let pipeline_cache = super::cache::create(&device, initial.as_deref());
        let shared = Arc::new(Shared { device, debug_utils, pipeline_cache, instance });
        shared.name(queue, "bumpbake compute queue");
        if let Some((q, _)) = transfer {
            shared.name(q, "bumpbake transfer queue");
        }
        let cache_loaded = initial.as_deref().map(blake3::hash);
        let accel = rays
            .then(|| (ash::khr::acceleration_structure::Device::new(&shared.instance.instance, &shared.device), chosen.scratch_alignment));
        Ok(Self { shared, queue, queue_family, transfer, memory, info, cache_file, cache_loaded, accel })
    }

    /// Writes the pipeline cache back to its file (atomically; errors are ignored: a cache is
    /// an optimization), unless it holds exactly what was loaded (every warm run of a driver
    /// whose cache is a header only, as lavapipe 22.3's is). Returns whether it wrote.
    pub fn save_pipeline_cache(&self) -> bool {
        match &self.cache_file {
            Some(path) => super::cache::save(&self.shared.device, self.shared.pipeline_cache, path, self.cache_loaded).unwrap_or(false),
            None => false,
        }
    }

    /// Whether a cache file was found valid and loaded.
    pub fn pipeline_cache_loaded(&self) -> bool {
        self.cache_loaded.is_some()
    }

    /// The device this context runs on.
    pub fn info(&self) -> &DeviceInfo {
        &self.info
    }

    /// The validation layer's messages so far; empty when validation is off.
    pub fn validation_messages(&self) -> Vec<String> {
        self.shared.instance.log().map(ValidationLog::messages).unwrap_or_default()
    }

    /// Whether the validation layer is on.
    pub fn validation_enabled(&self) -> bool {
        self.shared.instance.log().is_some()
    }

    pub(crate) fn device(&self) -> &ash::Device {
        &self.shared.device
    }
}
