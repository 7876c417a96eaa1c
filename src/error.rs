//! The library's one error type. Each variant carries what a user needs to act on it, and maps
//! to one of the documented exit codes through [`Error::exit_code`].

use std::path::PathBuf;

/// Everything that can go wrong in bumpbake's library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The Vulkan loader (libvulkan.so.1) could not be loaded.
    #[error("cannot load the Vulkan loader ({0}); install it: apt-get install libvulkan1 mesa-vulkan-drivers")]
    NoLoader(String),
    /// The loader works but offers no usable device.
    #[error("no Vulkan device with a compute queue ({0}); for the CPU device lavapipe: apt-get install mesa-vulkan-drivers")]
    NoDevice(String),
    /// `--device N` / `BUMPBAKE_DEVICE` named a device that does not exist.
    #[error("no Vulkan device {index}: there are {count} (see `bumpbake devices`)")]
    DeviceIndex {
        /// The index asked for.
        index: usize,
        /// How many devices exist.
        count: usize,
    },
    /// Validation was asked for but the Khronos layer is not installed.
    #[error("the Vulkan validation layer VK_LAYER_KHRONOS_validation is not installed; apt-get install vulkan-validationlayers")]
    NoValidationLayer,
    /// The validation layer reported misuse during the bake (the messages went to stderr).
    #[error("the Vulkan validation layer reported {count} message(s); nothing was written")]
    Validation {
        /// How many messages.
        count: usize,
    },
    /// The caller stopped a bake or a batch (the Python module's Ctrl-C,
    /// [`crate::bake::Progress`]): what says so says what was written.
    #[error("interrupted: {0}")]
    Interrupted(String),
    /// Some jobs of a batch failed (the others ran; each was reported).
    #[error("{count} job(s) failed (listed above)")]
    JobsFailed {
        /// How many.
        count: usize,
    },
    /// Merged shard reports miss a shard or a job, or report one twice.
    #[error("the shard reports are incomplete ({problems} problem(s) listed above)")]
    IncompleteReports {
        /// How many problems.
        problems: usize,
    },
    /// `report --stress` found a requirement that does not hold (the table says which).
    #[error("the stability suite failed (see the table above)")]
    StressFailed,
    /// A Vulkan call failed.
    #[error("Vulkan call {call} failed: {result}")]
    Vulkan {
        /// The entry point, e.g. `vkAllocateMemory`.
        call: &'static str,
        /// The result it returned.
        result: ash::vk::Result,
    },
    /// An embedded shader is unusable (a build defect, not a user error).
    #[error("{0}")]
    Shader(String),
    /// A defect in bumpbake itself (a worker thread died, an invariant broke), not the input's.
    #[error("internal error: {0}")]
    Internal(String),
    /// The device ran out of memory or cannot provide a buffer the bake needs.
    #[error("the device cannot hold {what} ({bytes} bytes): {reason}")]
    DeviceMemory {
        /// What was being allocated.
        what: &'static str,
        /// Its size.
        bytes: u64,
        /// Why it failed.
        reason: String,
    },
    /// The GPU did not finish within the time limit.
    #[error("the GPU did not finish the bake within {seconds} s")]
    GpuTimeout {
        /// The limit.
        seconds: u64,
    },
    /// The map is larger than bumpbake can hold.
    #[error("{width}x{height} texels exceeds {limit}")]
    TooLarge {
        /// Width of the map.
        width: u64,
        /// Height of the map.
        height: u64,
        /// The limit, in words.
        limit: String,
    },
    /// A height is NaN or ±Inf.
    #[error("{0}")]
    NonFinite(crate::vocab::NonFinite),
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// An input file could not be decoded as a height map.
    #[error("{}: {message}", path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// An output could not be encoded.
    #[error("{}: {message}", path.display())]
    Encode {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// An image codec failed on data in memory, where no file is named (the functions that
    /// write or read a file turn it into [`Error::Encode`] or [`Error::Decode`] naming it).
    #[error("{0}")]
    Codec(String),
    /// A scene file has an unknown key or a bad value.
    #[error("{}:{line}: {key}: {message}", path.display())]
    Scene {
        /// The scene file.
        path: PathBuf,
        /// The line (from 1).
        line: usize,
        /// The key, or "-" where the problem is the table as a whole.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// The request itself is invalid (bad option values, unsupported output kind).
    #[error("{0}")]
    Usage(String),
    /// The inputs cannot give what was asked, whatever the flags (meshes that do not overlap, a
    /// UV layout that covers no texel): exit code 2, as a usage error, but no flag is at fault.
    #[error("{0}")]
    Input(String),
    /// A problem with one layer of a job (its input, mask or settings), numbered from 1.
    #[error("layer {index} ({name}): {source}")]
    Layer {
        /// The layer's place in the job, from 1.
        index: usize,
        /// Its input as given.
        name: String,
        /// What went wrong.
        source: Box<Error>,
    },
}

/// Shorthand for results with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// The documented process exit code: 1 runtime or I/O, 2 usage, 3 no Vulkan device.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::NoLoader(_) | Error::NoDevice(_) | Error::NoValidationLayer => 3,
            Error::DeviceIndex { .. } | Error::Usage(_) | Error::Input(_) | Error::Scene { .. } => 2,
            Error::Layer { source, .. } => source.exit_code(),
            _ => 1,
        }
    }

    /// An encoder's failure as the failure to write `path`.
    pub fn writing(self, path: &std::path::Path) -> Self {
        match self {
            Error::Codec(message) => Error::Encode { path: path.to_path_buf(), message },
            other => other,
        }
    }

    /// A decoder's failure as the failure to read `path`.
    pub fn reading(self, path: &std::path::Path) -> Self {
        match self {
            Error::Codec(message) => Error::Decode { path: path.to_path_buf(), message },
            other => other,
        }
    }

    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }
}
