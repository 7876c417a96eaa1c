//! The library's errors as Python exceptions, by the CLI's exit code: 2 `UsageError`, 1
//! `BakeError`, 3 `NoDeviceError`; each with the message the CLI prints after `bumpbake: error: `.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::PyErr;

create_exception!(_bumpbake, BumpbakeError, PyException, "Every error bumpbake raises.");
create_exception!(_bumpbake, UsageError, BumpbakeError, "A bad setting, value, file name or array: the CLI's exit code 2.");
create_exception!(_bumpbake, BakeError, BumpbakeError, "A bake, a read or a write failed: the CLI's exit code 1.");
create_exception!(_bumpbake, NoDeviceError, BumpbakeError, "No Vulkan loader or device: the CLI's exit code 3.");

/// The exception for `e`, with its one-line message.
pub fn to_py(e: bumpbake::Error) -> PyErr {
    let message = e.to_string();
    match e.exit_code() {
        2 => UsageError::new_err(message),
        3 => NoDeviceError::new_err(message),
        _ => BakeError::new_err(message),
    }
}

/// A usage error of the module's own (a wrong dtype or shape, a keyword's type).
pub fn usage(message: impl Into<String>) -> PyErr {
    UsageError::new_err(message.into())
}
