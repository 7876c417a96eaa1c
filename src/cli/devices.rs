//! `bumpbake devices`: the Vulkan devices and the limits a bake plans with.

use crate::Error;

/// Lists every device with its index, type, timestamps and limits.
pub fn run() -> Result<(), Error> {
    let list = crate::list_devices()?;
    if list.is_empty() {
        return Err(Error::NoDevice("the loader found no device".into()));
    }
    for d in list {
        println!(
            "{}: {} ({}, Vulkan {}){}{}",
            d.index,
            d.name,
            d.device_type,
            d.api_version,
            if d.has_compute { "" } else { ", no compute queue" },
            if d.timestamps { format!(", timestamps {} ns/tick", d.timestamp_period_ns) } else { ", no timestamps".into() },
        );
        println!(
            "   maxStorageBufferRange {} bytes, maxImageDimension2D {}, maxComputeWorkGroupCount {}x{}",
            d.limits.max_storage_buffer_range, d.max_image_dimension_2d, d.limits.max_workgroup_count[0], d.limits.max_workgroup_count[1]
        );
        let copies = match d.transfer_family {
            Some(f) => format!("its copies on a transfer queue (family {f})"),
            None => "its copies on the compute queue (no transfer-only family)".into(),
        };
        println!("   memory path: {} ({}); with --memory staging, {copies}", d.memory_path, d.memory_reason);
        println!(
            "   ray queries: {}",
            if d.ray_queries {
                "yes (VK_KHR_acceleration_structure, VK_KHR_ray_query): bumpbake transfer runs here"
            } else {
                "no (bumpbake transfer needs VK_KHR_ray_query and VK_KHR_acceleration_structure)"
            }
        );
    }
    Ok(())
}
