//! Flags shared by several commands: the device, and how bakes may tile.

use crate::BakerOptions;
use clap::Args;

/// Device options shared by every command that opens one.
#[derive(Debug, Args)]
pub struct DeviceArgs {
    /// Vulkan device index from `bumpbake devices` (default: discrete, integrated, virtual, CPU).
    #[arg(long, value_name = "N", env = "BUMPBAKE_DEVICE")]
    pub device: Option<usize>,

    /// Enable the Khronos validation layer; any message fails the command (exit 1).
    #[arg(long, env = "BUMPBAKE_VALIDATION", value_parser = clap::builder::FalseyValueParser::new())]
    pub validation: bool,
}

/// How bakes may split into tiles, shared by `bake` and `batch` (none changes a result).
#[derive(Debug, Args)]
pub struct TilingArgs {
    /// Bake in square tiles of N texels (a debugging aid; the result is identical).
    #[arg(long, value_name = "N", hide_short_help = true)]
    pub tile: Option<u32>,

    /// Cap the device memory a bake may use (bytes, or with K, M, G): tiles shrink to fit.
    #[arg(long, value_name = "BYTES", env = "BUMPBAKE_MAX_DEVICE_MEMORY", value_parser = parse_bytes)]
    pub max_device_memory: Option<u64>,

    /// Texels each shader invocation bakes along a row, 1, 2, 4 or 8 [default: by device type,
    /// 4 (in 2 rows) on CPU devices, else 1] (the result is identical).
    #[arg(long, value_name = "N", env = "BUMPBAKE_TEXELS_PER_INVOCATION", hide_short_help = true,
          value_parser = clap::builder::PossibleValuesParser::new(["1", "2", "4", "8"]).map(|s| s.parse::<u32>().unwrap_or(1)))]
    pub texels_per_invocation: Option<u32>,

    /// Read heights through a workgroup tile in shared memory (the result is identical).
    #[arg(long, env = "BUMPBAKE_SHARED_MEMORY", hide_short_help = true, value_parser = clap::builder::FalseyValueParser::new())]
    pub shared_memory: bool,

    /// Rows of texels each shader invocation bakes, 1 or 2 (the result is identical).
    #[arg(long, value_name = "N", env = "BUMPBAKE_TEXEL_ROWS", hide_short_help = true,
          value_parser = clap::builder::PossibleValuesParser::new(["1", "2"]).map(|s| s.parse::<u32>().unwrap_or(1)))]
    pub texel_rows: Option<u32>,

    /// How heights reach the shader and results come back: `mapped` buffers, or device-local
    /// buffers fed by `staging` copies [default: by the device's memory, as `bumpbake devices`
    /// says] (the result is identical).
    #[arg(long, value_name = "PATH", env = "BUMPBAKE_MEMORY", hide_short_help = true,
          value_parser = clap::builder::PossibleValuesParser::new(["staging", "mapped"]).map(|s| s.parse::<crate::MemoryPath>().unwrap_or(crate::MemoryPath::Mapped)))]
    pub memory: Option<crate::MemoryPath>,
}

use clap::builder::TypedValueParser as _;

impl DeviceArgs {
    /// The baker's options, with `tiling` where the command takes it.
    pub fn options(&self, tiling: Option<&TilingArgs>) -> BakerOptions {
        BakerOptions {
            validation: self.validation,
            device: self.device,
            tile: tiling.and_then(|t| t.tile),
            max_device_memory: tiling.and_then(|t| t.max_device_memory),
            max_storage_buffer: None,
            texels_per_invocation: tiling.and_then(|t| t.texels_per_invocation),
            shared_memory: tiling.map(|t| t.shared_memory),
            texel_rows: tiling.and_then(|t| t.texel_rows),
            memory: tiling.and_then(|t| t.memory),
        }
    }
}

/// A byte count, with an optional K, M or G.
fn parse_bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let (digits, unit) = match t.char_indices().last() {
        Some((i, c)) if c.is_ascii_alphabetic() => (&t[..i], c.to_ascii_uppercase()),
        _ => (t, 'B'),
    };
    let shift = match unit {
        'B' => 0,
        'K' => 10,
        'M' => 20,
        'G' => 30,
        _ => return Err(format!("'{s}': the unit must be K, M or G")),
    };
    let n: u64 = digits.trim().parse().map_err(|_| format!("'{s}' is not a byte count"))?;
    n.checked_shl(shift).filter(|v| v >> shift == n).ok_or_else(|| format!("'{s}' is too large"))
}
