//! A baker's options from `Baker(...)` and `batch(...)`'s arguments and the environment.

use crate::errors::usage;
use bumpbake::BakerOptions;
use pyo3::PyResult;

/// A baker's options: `device` and `validation` as given, else from `BUMPBAKE_DEVICE` and
/// `BUMPBAKE_VALIDATION` as the CLI reads them (a validation value of "", 0, false, no or off is
/// off).
pub fn options(device: Option<usize>, validation: Option<bool>) -> PyResult<BakerOptions> {
    let env = |name: &str| std::env::var(name).ok();
    let device = match (device, env("BUMPBAKE_DEVICE")) {
        (Some(d), _) => Some(d),
        (None, Some(v)) => Some(v.trim().parse().map_err(|_| usage(format!("BUMPBAKE_DEVICE: {v}: expected a device index")))?),
        (None, None) => None,
    };
    let off = |v: &str| matches!(v.trim().to_ascii_lowercase().as_str(), "" | "0" | "false" | "no" | "off");
    let validation = validation.unwrap_or_else(|| env("BUMPBAKE_VALIDATION").is_some_and(|v| !off(&v)));
    Ok(BakerOptions { device, validation, ..Default::default() })
}
