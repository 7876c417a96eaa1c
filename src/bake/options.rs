//! How a baker opens its device and shapes its bakes.

/// How to open the baker's device.
#[derive(Debug, Clone, Default)]
pub struct BakerOptions {
    /// Turn on the Khronos validation layer and record its messages.
    pub validation: bool,
    /// A device index from `bumpbake devices`; `None` picks the best device.
    pub device: Option<usize>,
    /// Force square tiles of this side (tests and debugging); `None` sizes tiles by the limits.
    pub tile: Option<u32>,
    /// Cap on the device memory one bake's buffers may use together, bytes; tiles shrink to
    /// fit, and a map that cannot fit even in one-texel tiles is refused.
    pub max_device_memory: Option<u64>,
    /// Cap on one storage buffer's bytes, below the device's maxStorageBufferRange (tests and
    /// debugging): a bake's tiles shrink to it, and a transform solve splits its fields into
    /// more parts.
    pub max_storage_buffer: Option<u64>,
    /// Texels each shader invocation bakes (1, 2 or 4); `None` picks by device type: 4 on CPU
    /// devices, where `make bench` measured it fastest, else 1. The results are identical.
    pub texels_per_invocation: Option<u32>,
    /// Read heights through a workgroup tile in shared memory (`SHARED`) instead; `None` is off
    /// everywhere until a GPU measurement says otherwise. The results are identical.
    pub shared_memory: Option<bool>,
    /// Rows of texels each invocation bakes from its register block (1 or 2); `None` is 2 on
    /// CPU devices with the default texels per invocation (4×2 measured fastest), else 1.
    pub texel_rows: Option<u32>,
    /// Force the memory path (`--memory`); `None` takes the one the device's memory types call
    /// for ([`crate::vk::MemoryPath::choose`]). The results are identical.
    pub memory: Option<crate::vk::MemoryPath>,
}
