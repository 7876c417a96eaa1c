//! Reports to Python: a JSON value as the dicts and lists `json.loads` makes of it.

use pyo3::prelude::*;

/// A JSON value as Python's `json.loads` reads it (dicts, lists, numbers, strings, None).
pub fn json_to_py<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (value.to_string(),))
}
