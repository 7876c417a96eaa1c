//! A Vulkan pipeline cache persisted under `$XDG_CACHE_HOME/bumpbake` (else
//! `~/.cache/bumpbake`), one file per device and driver build. A file is used only when its
//! header names this device's vendor, device and cache UUID (Vulkan's own check, done here
//! first so a foreign or corrupt file never reaches the driver); anything else starts an empty
//! cache. Writes go to a temporary file renamed into place, so concurrent bakes never leave a
//! torn file. `BUMPBAKE_PIPELINE_CACHE=0` turns the cache off.

use ash::vk;
use std::path::{Path, PathBuf};

/// The header every cache file starts with (VkPipelineCacheHeaderVersionOne): 32 bytes.
const HEADER_BYTES: usize = 32;

/// The cache file for this device, or `None` when caching is off or no cache directory exists.
pub fn path(id: &CacheIdentity) -> Option<PathBuf> {
    if std::env::var_os("BUMPBAKE_PIPELINE_CACHE").is_some_and(|v| v == "0") {
        return None;
    }
    let base = std::env::var_os("XDG_CACHE_HOME")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").filter(|v| !v.is_empty()).map(|h| PathBuf::from(h).join(".cache")))?;
    let uuid: String = id.uuid.iter().map(|b| format!("{b:02x}")).collect();
    Some(base.join("bumpbake").join(format!("pipelines-{:04x}-{:04x}-{uuid}.bin", id.vendor_id, id.device_id)))
}

/// Whether `data` starts with a version-one header for this device.
pub fn header_matches(data: &[u8], id: &CacheIdentity) -> bool {
    if data.len() < HEADER_BYTES {
        return false;
    }
    let word = |i: usize| u32::from_le_bytes([data[i], data[i + 1], data[i + 2], data[i + 3]]);
    let header_len = word(0) as usize;
    header_len >= HEADER_BYTES
        && header_len <= data.len()
        && word(4) == vk::PipelineCacheHeaderVersion::ONE.as_raw() as u32
        && word(8) == id.vendor_id
        && word(12) == id.device_id
        && data[16..32] == id.uuid
}

/// The file's bytes where they belong to this device.
pub fn load(path: &Path, id: &CacheIdentity) -> Option<Vec<u8>> {
    let data = std::fs::read(path).ok()?;
    header_matches(&data, id).then_some(data)
}

/// A pipeline cache seeded with `initial` (or empty; or null if even that fails, which only
/// means pipelines are compiled afresh).
pub fn create(device: &ash::Device, initial: Option<&[u8]>) -> vk::PipelineCache {
    let make = |data: &[u8]| {
        let info = vk::PipelineCacheCreateInfo::default().initial_data(data);
        // SAFETY: valid device; the data outlives the call.
        unsafe { device.create_pipeline_cache(&info, None) }
    };
    initial.and_then(|d| make(d).ok()).or_else(|| make(&[]).ok()).unwrap_or(vk::PipelineCache::null())
}

/// Which device and driver build a pipeline cache belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CacheIdentity {
    /// PCI vendor.
    pub vendor_id: u32,
    /// Device.
    pub device_id: u32,
    /// The driver's cache UUID (changes with the driver version).
    pub uuid: [u8; 16],
}

/// Writes the cache's data to `path` through a temporary file and a rename, unless its hash is
/// `loaded` (the file already holds it); returns whether it wrote.
pub(crate) fn save(device: &ash::Device, cache: vk::PipelineCache, path: &Path, loaded: Option<blake3::Hash>) -> std::io::Result<bool> {
    if cache == vk::PipelineCache::null() {
        return Ok(false);
    }
    // SAFETY: the cache belongs to this device.
    let data = unsafe { device.get_pipeline_cache_data(cache) }.map_err(|e| std::io::Error::other(e.to_string()))?;
    if loaded == Some(blake3::hash(&data)) {
        return Ok(false);
    }
    let dir = path.parent().ok_or_else(|| std::io::Error::other("no cache directory"))?;
    std::fs::create_dir_all(dir)?;
    let temp = dir.join(format!(".{}.{}.tmp", path.file_name().and_then(|n| n.to_str()).unwrap_or("cache"), std::process::id()));
    std::fs::write(&temp, &data)?;
    std::fs::rename(&temp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&temp);
    })?;
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_header_for_this_device_is_accepted() {
        let id = CacheIdentity { vendor_id: 0x10005, device_id: 0, uuid: [7; 16] };
        let mut good = Vec::new();
        good.extend_from_slice(&32u32.to_le_bytes());
        good.extend_from_slice(&1u32.to_le_bytes());
        good.extend_from_slice(&id.vendor_id.to_le_bytes());
        good.extend_from_slice(&id.device_id.to_le_bytes());
        good.extend_from_slice(&id.uuid);
        good.extend_from_slice(b"payload");
        assert!(header_matches(&good, &id));
        assert!(!header_matches(&good[..31], &id), "truncated");
        let other = CacheIdentity { uuid: [8; 16], ..id };
        assert!(!header_matches(&good, &other), "another driver build");
        let mut bad_len = good.clone();
        bad_len[0] = 200;
        assert!(!header_matches(&bad_len, &id), "header longer than the file");
        assert!(!header_matches(b"garbage garbage garbage garbage garbage", &id));
    }
}
