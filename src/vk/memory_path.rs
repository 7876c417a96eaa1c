//! How the bake's heights reach the shader and its results reach the host: straight through
//! host-mapped storage buffers, or through device-local storage buffers fed by copies from and
//! to staging buffers. Chosen from the device's memory types; `--memory` forces either.

use ash::vk;
use std::fmt;
use std::str::FromStr;

/// The bake's memory path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MemoryPath {
    /// The shader reads and writes host-mapped buffers (device-local and host-visible memory
    /// for the heights where there is such memory, host-cached memory for the results).
    Mapped,
    /// The shader reads and writes device-local buffers; copy commands (on a transfer queue
    /// where the device has one) move the heights in and the results out through host-visible
    /// staging buffers, overlapping the dispatches of the bands before and after.
    Staging,
}

impl MemoryPath {
    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            MemoryPath::Mapped => "mapped",
            MemoryPath::Staging => "staging",
        }
    }

    /// The path a device's memory calls for, and why. Mapped where the largest device-local
    /// heap has a host-visible memory type: CPU devices, integrated GPUs (one memory) and
    /// discrete GPUs with resizable BAR. Staging otherwise: a discrete GPU whose host-visible
    /// device-local memory is only a small window (256 MiB without resizable BAR), so mapped
    /// buffers would sit in system memory and the shader would read them across the bus.
    pub fn choose(memory: &vk::PhysicalDeviceMemoryProperties) -> (MemoryPath, String) {
        let heaps = &memory.memory_heaps[..memory.memory_heap_count as usize];
        let types = &memory.memory_types[..memory.memory_type_count as usize];
        let local =
            heaps.iter().enumerate().filter(|(_, h)| h.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL)).max_by_key(|(_, h)| h.size);
        let Some((heap, h)) = local else {
            return (MemoryPath::Mapped, "no heap is device-local (all memory is the host's)".into());
        };
        let mib = |b: u64| b >> 20;
        let visible = types.iter().any(|t| {
            t.heap_index as usize == heap
                && t.property_flags.contains(vk::MemoryPropertyFlags::DEVICE_LOCAL | vk::MemoryPropertyFlags::HOST_VISIBLE)
        });
        if visible {
            return (MemoryPath::Mapped, format!("its largest device-local heap ({} MiB) is host-visible", mib(h.size)));
        }
        let window = types
            .iter()
            .filter(|t| t.property_flags.contains(vk::MemoryPropertyFlags::DEVICE_LOCAL | vk::MemoryPropertyFlags::HOST_VISIBLE))
            .map(|t| heaps[t.heap_index as usize].size)
            .max();
        let why = match window {
            Some(w) => {
                format!("its {} MiB device-local heap is not host-visible; only a {} MiB window is (no resizable BAR)", mib(h.size), mib(w))
            }
            None => format!("its {} MiB device-local heap is not host-visible", mib(h.size)),
        };
        (MemoryPath::Staging, why)
    }
}

impl fmt::Display for MemoryPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for MemoryPath {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "mapped" => Ok(MemoryPath::Mapped),
            "staging" => Ok(MemoryPath::Staging),
            _ => Err(format!("unknown memory path '{s}' (expected staging or mapped)")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn props(heaps: &[(u64, bool)], types: &[(u32, vk::MemoryPropertyFlags)]) -> vk::PhysicalDeviceMemoryProperties {
        let mut p = vk::PhysicalDeviceMemoryProperties {
            memory_heap_count: heaps.len() as u32,
            memory_type_count: types.len() as u32,
            ..Default::default()
        };
        for (i, &(size, local)) in heaps.iter().enumerate() {
            p.memory_heaps[i] =
                vk::MemoryHeap { size, flags: if local { vk::MemoryHeapFlags::DEVICE_LOCAL } else { vk::MemoryHeapFlags::empty() } };
        }
        for (i, &(heap_index, property_flags)) in types.iter().enumerate() {
            p.memory_types[i] = vk::MemoryType { property_flags, heap_index };
        }
        p
    }

    use vk::MemoryPropertyFlags as F;

    #[test]
    fn a_discrete_gpu_without_resizable_bar_gets_staging() {
        let p = props(
            &[(8 << 30, true), (32 << 30, false), (256 << 20, true)],
            &[
                (0, F::DEVICE_LOCAL),
                (1, F::HOST_VISIBLE | F::HOST_COHERENT),
                (1, F::HOST_VISIBLE | F::HOST_CACHED),
                (2, F::DEVICE_LOCAL | F::HOST_VISIBLE | F::HOST_COHERENT),
            ],
        );
        let (path, why) = MemoryPath::choose(&p);
        assert_eq!(path, MemoryPath::Staging);
        assert!(why.contains("256 MiB window"), "{why}");
    }

    #[test]
    fn resizable_bar_integrated_and_cpu_devices_get_mapped() {
        // Resizable BAR: the whole VRAM heap has a host-visible type.
        let bar = props(
            &[(8 << 30, true), (32 << 30, false)],
            &[(0, F::DEVICE_LOCAL), (0, F::DEVICE_LOCAL | F::HOST_VISIBLE | F::HOST_COHERENT), (1, F::HOST_VISIBLE)],
        );
        assert_eq!(MemoryPath::choose(&bar).0, MemoryPath::Mapped);
        // lavapipe and integrated GPUs: one heap, every type device-local and host-visible.
        let uma = props(&[(2 << 30, true)], &[(0, F::DEVICE_LOCAL | F::HOST_VISIBLE | F::HOST_COHERENT | F::HOST_CACHED)]);
        assert_eq!(MemoryPath::choose(&uma).0, MemoryPath::Mapped);
        assert_eq!("Staging".parse::<MemoryPath>(), Ok(MemoryPath::Staging));
        assert!("dma".parse::<MemoryPath>().is_err());
    }
}
