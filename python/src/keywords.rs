//! Keyword arguments as scene keys: a Python value becomes the TOML value a scene would hold
//! (`strength=4.0` is `strength = 4.0`), for the scene's parser to read and refuse in its own
//! words.

use crate::errors::usage;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::collections::BTreeMap;
use toml::Value;

/// A Python value as a TOML value: bools, ints, floats, strings, paths (`os.PathLike`) and
/// lists or tuples of them, nested as TOML nests them.
pub fn value(key: &str, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        let i: i64 = v.extract().map_err(|_| usage(format!("{key}: {v} does not fit a 64-bit integer")))?;
        return Ok(Value::Integer(i));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: PyResult<Vec<Value>> = v.try_iter()?.map(|item| value(key, &item?)).collect();
        return Ok(Value::Array(items?));
    }
    if v.is_instance_of::<PyDict>() {
        let d = v.downcast::<PyDict>()?;
        let mut table = toml::map::Map::new();
        for (k, item) in d.iter() {
            let k: String = k.extract().map_err(|_| usage(format!("{key}: a table's keys are strings")))?;
            if item.is_none() {
                continue;
            }
            let inner = value(&k, &item)?;
            table.insert(k, inner);
        }
        return Ok(Value::Table(table));
    }
    // A path: os.fspath, as open() takes it.
    if v.hasattr("__fspath__")? {
        let path = v.call_method0("__fspath__")?;
        return value(key, &path);
    }
    let kind = v.get_type().name().map(|n| n.to_string()).unwrap_or_default();
    Err(usage(format!("{key}: expected a string, a number, a bool, a path or a list of them, not {kind}")))
}

/// The settings among `kwargs` (their `None`s left out, as a key left out of a scene).
pub fn table(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<BTreeMap<String, Value>> {
    let mut out = BTreeMap::new();
    let Some(kwargs) = kwargs else { return Ok(out) };
    for (k, v) in kwargs.iter() {
        let key: String = k.extract()?;
        if v.is_none() {
            continue;
        }
        out.insert(key.clone(), value(&key, &v)?);
    }
    Ok(out)
}

/// `layers=[{...}, ...]`: each dict of layer keys read as a scene's `[[job.layer]]` table is.
pub fn layers(layers: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<bumpbake::job::LayerSpec>> {
    let Some(layers) = layers.filter(|l| !l.is_none()) else { return Ok(Vec::new()) };
    let mut out = Vec::new();
    for (i, layer) in layers.try_iter()?.enumerate() {
        let layer = layer?;
        let not_dict = || usage(format!("layers[{i}]: expected a dict of layer keys"));
        if !layer.is_instance_of::<PyDict>() {
            return Err(not_dict());
        }
        let Value::Table(table) = value(&format!("layers[{i}]"), &layer)? else { return Err(not_dict()) };
        out.push(bumpbake::job::layer_from_table(&table, None).map_err(|m| usage(format!("layers[{i}]: {m}")))?);
    }
    Ok(out)
}

/// The spec a job of `kind` (`"bake"` or `"height"`) reads from `kwargs`, or from the scene
/// table `toml`, as its debug text: the keywords' test holds each keyword to its scene key.
#[pyfunction]
#[pyo3(signature = (kind, toml=None, **kwargs))]
pub fn _spec(kind: &str, toml: Option<&str>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<String> {
    use bumpbake::job::{height_spec_from_table, spec_from_table, Origin};
    let table = match toml {
        Some(text) => text.parse::<toml::Table>().map_err(|e| usage(format!("toml: {e}")))?.into_iter().collect(),
        None => table(kwargs)?,
    };
    let spec = match kind {
        "bake" => spec_from_table(&table, &Origin::Keywords).map(|s| format!("{s:?}")),
        "height" => height_spec_from_table(&table, &Origin::Keywords).map(|s| format!("{s:?}")),
        _ => return Err(usage(format!("kind: {kind}: expected bake or height"))),
    };
    spec.map_err(crate::errors::to_py)
}
