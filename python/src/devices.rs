//! `bumpbake.devices()`: the Vulkan devices `Baker(device=i)` can open, as `bumpbake devices`
//! lists them.

use crate::errors::to_py;
use crate::json::json_to_py;
use pyo3::prelude::*;

/// Every device: its index (what `device=` takes), name, type, Vulkan version, whether it has
/// compute and timestamps, its memory path and the limits a bake plans with.
#[pyfunction]
pub fn devices(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    let list = py.allow_threads(bumpbake::list_devices).map_err(to_py)?;
    let json: Vec<serde_json::Value> = list
        .iter()
        .map(|d| {
            serde_json::json!({
                "index": d.index,
                "name": d.name,
                "type": d.device_type.to_string(),
                "api_version": d.api_version,
                "compute": d.has_compute,
                "timestamps": d.timestamps,
                "ray_queries": d.ray_queries,
                "memory_path": d.memory_path.to_string(),
                "max_storage_buffer_range": d.limits.max_storage_buffer_range,
                "memory_budget": d.limits.memory_budget,
                "max_image_dimension_2d": d.max_image_dimension_2d,
            })
        })
        .collect();
    json_to_py(py, &serde_json::Value::Array(json))
}
