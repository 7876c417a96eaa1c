//! `bumpbake._bumpbake`: the Python module, a thin PyO3 layer over the library's public API.
//! Arrays come in and go out as numpy arrays; settings are keyword arguments named as the
//! scene keys and read by the scene's own parser (`bumpbake::job::spec_from_table`), so a keyword, its
//! scene key and its flag cannot mean different things. The device work and the codecs run
//! with the GIL released.

mod arrays;
mod baker;
mod batch;
mod carried;
mod devices;
mod errors;
mod hearing;
mod json;
mod keywords;
mod options;

use pyo3::prelude::*;

/// The module: the `Baker` class, `batch`, `devices`, the exceptions and the setting names.
#[pymodule]
fn _bumpbake(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<baker::PyBaker>()?;
    m.add_function(wrap_pyfunction!(batch::batch, m)?)?;
    m.add_function(wrap_pyfunction!(devices::devices, m)?)?;
    m.add_function(wrap_pyfunction!(keywords::_spec, m)?)?;
    m.add("BumpbakeError", py.get_type::<errors::BumpbakeError>())?;
    m.add("UsageError", py.get_type::<errors::UsageError>())?;
    m.add("BakeError", py.get_type::<errors::BakeError>())?;
    m.add("NoDeviceError", py.get_type::<errors::NoDeviceError>())?;
    m.add("BAKE_KEYWORDS", bumpbake::job::MEMORY_KEYS.to_vec())?;
    m.add("HEIGHT_KEYWORDS", bumpbake::job::MEMORY_HEIGHT_KEYS.to_vec())?;
    m.add("FILE_KEYWORDS", bumpbake::job::bake_keys())?;
    m.add("HEIGHT_FILE_KEYWORDS", bumpbake::job::height_keys())?;
    m.add("MAPS", bumpbake::job::MapName::NAMED.iter().map(|(n, _)| *n).collect::<Vec<_>>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
