//! What the module's hooks do under the GIL as a bake or a batch reaches a step: check the
//! interpreter's signals (Ctrl-C), then call the user's `progress` callback, where given.

use pyo3::prelude::*;
use pyo3::types::PyTuple;

/// The signals, then `callback(*args(py))`: the first exception either raises, which stops the
/// work. `args` is only made when there is a callback.
pub fn hear<'py>(
    py: Python<'py>,
    callback: Option<&PyObject>,
    args: impl FnOnce(Python<'py>) -> PyResult<Bound<'py, PyTuple>>,
) -> PyResult<()> {
    py.check_signals()?;
    match callback {
        None => Ok(()),
        Some(callback) => callback.call1(py, args(py)?).map(drop),
    }
}
