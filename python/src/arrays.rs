//! numpy arrays in and out. Heights are 2-D arrays of uint8, uint16, float32 or float64,
//! read as the file decoder reads samples (codes / 255, codes / 65535, floats as they are);
//! normals are (H, W, 3) float arrays in [-1, 1], or uint8/uint16 codes read as the PNG reader
//! reads them. Any layout is read (a strided array is gathered in one pass); the library's
//! maps own their texels, so the array is copied once into them.

use crate::errors::usage;
use bumpbake::{GrayMap, HeightField, NormalMap, SampleDepth};
use numpy::ndarray::{ArrayView2, ArrayView3};
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArray2, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::prelude::*;

/// The array's dtype and shape, for messages.
fn describe(a: &Bound<'_, PyAny>) -> String {
    let dtype = a.getattr("dtype").map(|d| d.to_string()).unwrap_or_else(|_| a.get_type().to_string());
    let shape = a.getattr("shape").map(|s| s.to_string()).unwrap_or_else(|_| "no shape".into());
    format!("{dtype} {shape}")
}

/// Row-major values of a 2-D view, contiguous or not.
fn gather2<T: Copy, U>(v: ArrayView2<'_, T>, f: impl Fn(T) -> U) -> Vec<U> {
    match v.as_slice() {
        Some(s) => s.iter().map(|&x| f(x)).collect(),
        None => v.iter().map(|&x| f(x)).collect(),
    }
}

/// The size of a (rows, columns) shape as a map's, or the argument's error.
fn size(arg: &str, rows: usize, cols: usize) -> PyResult<(u32, u32)> {
    let fit = |n: usize| u32::try_from(n).ok().filter(|&n| n > 0);
    match (fit(cols), fit(rows)) {
        (Some(w), Some(h)) => Ok((w, h)),
        _ => Err(usage(format!("{arg}: a map needs at least one row and one column, and fewer than 2^32 of each ({rows}x{cols} given)"))),
    }
}

/// A height field from a 2-D array of heights.
pub fn heights(arg: &str, a: &Bound<'_, PyAny>) -> PyResult<HeightField> {
    fn field<T: numpy::Element + Copy>(
        arg: &str,
        a: &Bound<'_, PyAny>,
        depth: SampleDepth,
        f: impl Fn(T) -> f32,
    ) -> PyResult<Option<HeightField>> {
        let Ok(arr) = a.extract::<PyReadonlyArray2<'_, T>>() else { return Ok(None) };
        let (rows, cols) = (arr.shape()[0], arr.shape()[1]);
        let (w, h) = size(arg, rows, cols)?;
        let texels = gather2(arr.as_array(), f);
        Ok(HeightField::new(w, h, texels, depth))
    }
    let found = match field::<u8>(arg, a, SampleDepth::U8, SampleDepth::of_u8)? {
        Some(f) => Some(f),
        None => match field::<u16>(arg, a, SampleDepth::U16, SampleDepth::of_u16)? {
            Some(f) => Some(f),
            None => match field::<f32>(arg, a, SampleDepth::F32, |v| v)? {
                Some(f) => Some(f),
                None => field::<f64>(arg, a, SampleDepth::F32, |v| v as f32)?,
            },
        },
    };
    found.ok_or_else(|| {
        usage(format!("{arg}: expected a 2-D numpy array of uint8, uint16, float32 or float64 heights, not {}", describe(a)))
    })
}

/// A normal map from an (H, W, 3) array.
pub fn normals(arg: &str, a: &Bound<'_, PyAny>) -> PyResult<(NormalMap, SampleDepth)> {
    fn map<T: numpy::Element + Copy>(arg: &str, a: &Bound<'_, PyAny>, f: impl Fn(T) -> f32) -> PyResult<Option<NormalMap>> {
        let Ok(arr) = a.extract::<PyReadonlyArray3<'_, T>>() else { return Ok(None) };
        let s = arr.shape();
        if s[2] != 3 {
            return Err(usage(format!("{arg}: expected an (H, W, 3) array of normals, not shape ({}, {}, {})", s[0], s[1], s[2])));
        }
        let (w, h) = size(arg, s[0], s[1])?;
        let v: ArrayView3<'_, T> = arr.as_array();
        let flat: Vec<f32> = match v.as_slice() {
            Some(s) => s.iter().map(|&x| f(x)).collect(),
            None => v.iter().map(|&x| f(x)).collect(),
        };
        let texels = flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        Ok(Some(NormalMap { width: w, height: h, texels }))
    }
    let code = |c: f32| c * 2.0 - 1.0;
    if let Some(m) = map::<f32>(arg, a, |v| v)? {
        return Ok((m, SampleDepth::F32));
    }
    if let Some(m) = map::<f64>(arg, a, |v| v as f32)? {
        return Ok((m, SampleDepth::F32));
    }
    if let Some(m) = map::<u8>(arg, a, |v| code(SampleDepth::of_u8(v)))? {
        return Ok((m, SampleDepth::U8));
    }
    if let Some(m) = map::<u16>(arg, a, |v| code(SampleDepth::of_u16(v)))? {
        return Ok((m, SampleDepth::U16));
    }
    Err(usage(format!(
        "{arg}: expected an (H, W, 3) numpy array of float32 or float64 normals (or uint8/uint16 codes), not {}",
        describe(a)
    )))
}

/// An array of `shape` owning `values` (no copy).
fn shaped<'py>(py: Python<'py>, values: Vec<f32>, shape: &[usize]) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
    PyArray1::from_vec(py, values).reshape(shape)
}

/// Normals as an (H, W, 3) float32 array.
pub fn normals_out<'py>(py: Python<'py>, n: NormalMap) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
    let (w, h) = (n.width as usize, n.height as usize);
    shaped(py, n.texels.into_flattened(), &[h, w, 3])
}

/// (H, W, C) float32 of `c` channels per texel, or (H, W) for one.
pub fn channels_out<'py>(py: Python<'py>, w: u32, h: u32, values: Vec<f32>, c: usize) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
    let (w, h) = (w as usize, h as usize);
    if c == 1 {
        shaped(py, values, &[h, w])
    } else {
        shaped(py, values, &[h, w, c])
    }
}

/// A gray map (AO, curvature) as an (H, W) float32 array.
pub fn gray_out<'py>(py: Python<'py>, g: GrayMap) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
    channels_out(py, g.width, g.height, g.texels, 1)
}

/// Rows of `k` values from an (N, k) array (or a flat one of N·k) of floats or ints, as f32 /
/// u32: `f` converts each value.
fn rows<T: numpy::Element + Copy, U: Copy, const K: usize>(
    a: &Bound<'_, PyAny>,
    f: impl Fn(T) -> Option<U>,
) -> Option<Option<Vec<[U; K]>>> {
    let flat: Vec<T> = if let Ok(arr) = a.extract::<PyReadonlyArray2<'_, T>>() {
        if arr.shape()[1] != K {
            return Some(None);
        }
        gather2(arr.as_array(), |v| v)
    } else if let Ok(arr) = a.extract::<numpy::PyReadonlyArray1<'_, T>>() {
        if arr.len() % K != 0 {
            return Some(None);
        }
        arr.as_array().iter().copied().collect()
    } else {
        return None;
    };
    let values: Option<Vec<U>> = flat.into_iter().map(f).collect();
    Some(values.map(|v| v.chunks_exact(K).map(|c| std::array::from_fn(|i| c[i])).collect()))
}

/// A mesh's float arrays: (N, K) of float32 or float64.
pub fn floats<const K: usize>(arg: &str, key: &str, a: &Bound<'_, PyAny>) -> PyResult<Vec<[f32; K]>> {
    let got = rows::<f32, f32, K>(a, Some).or_else(|| rows::<f64, f32, K>(a, |v| Some(v as f32)));
    got.flatten().ok_or_else(|| usage(format!("{arg}['{key}']: expected an (N, {K}) float array, not {}", describe(a))))
}

/// A mesh's indices: (M, 3) or flat, of any integer type, none negative.
fn indices(arg: &str, a: &Bound<'_, PyAny>) -> PyResult<Vec<u32>> {
    let got = rows::<u32, u32, 3>(a, Some)
        .or_else(|| rows::<i32, u32, 3>(a, |v| u32::try_from(v).ok()))
        .or_else(|| rows::<i64, u32, 3>(a, |v| u32::try_from(v).ok()))
        .or_else(|| rows::<u64, u32, 3>(a, |v| u32::try_from(v).ok()));
    let tris = got
        .flatten()
        .ok_or_else(|| usage(format!("{arg}['indices']: expected an (M, 3) array of non-negative integer indices, not {}", describe(a))))?;
    Ok(tris.into_flattened())
}

/// A mesh from a path (read as the command reads it: a low mesh's corners, or a high mesh's
/// shared vertices) or from a dict of arrays: `positions`, `normals` and `uvs` (v up) per
/// vertex, `indices` three a triangle, optional `tangents` (xyz and the sign w) and `name`; a
/// high mesh's `colors`, `material_ids` and `materials` are allowed, read by `carried.rs`.
pub fn mesh(arg: &str, m: &Bound<'_, PyAny>, high: bool) -> PyResult<bumpbake::io::MeshArrays> {
    use pyo3::types::PyDict;
    let Ok(dict) = m.downcast::<PyDict>() else {
        let path: std::path::PathBuf =
            m.extract().map_err(|_| usage(format!("{arg}: expected a mesh file's path or a dict of arrays, not {}", m.get_type())))?;
        return bumpbake::io::MeshArrays::load(&path, high).map_err(crate::errors::to_py);
    };
    for key in dict.keys() {
        let key: String = key.extract()?;
        const KEYS: [&str; 9] = ["positions", "normals", "uvs", "indices", "tangents", "name", "colors", "material_ids", "materials"];
        if !KEYS.contains(&key.as_str()) || (!high && KEYS[6..].contains(&key.as_str())) {
            return Err(usage(format!(
                "{arg}: unknown key '{key}' ({}{})",
                KEYS[..6].join(", "),
                if high { ", colors, material_ids, materials" } else { "" }
            )));
        }
    }
    let get = |key: &str| dict.get_item(key).ok().flatten().filter(|v| !v.is_none());
    let positions = get("positions").ok_or_else(|| usage(format!("{arg}: the mesh needs 'positions'")))?;
    let index = get("indices").ok_or_else(|| usage(format!("{arg}: the mesh needs 'indices'")))?;
    let name = match get("name") {
        Some(n) => n.extract().map_err(|_| usage(format!("{arg}['name']: expected a string")))?,
        None => arg.to_string(),
    };
    Ok(bumpbake::io::MeshArrays {
        name,
        positions: floats::<3>(arg, "positions", &positions)?,
        normals: get("normals").map(|a| floats::<3>(arg, "normals", &a)).transpose()?.unwrap_or_default(),
        uvs: get("uvs").map(|a| floats::<2>(arg, "uvs", &a)).transpose()?.unwrap_or_default(),
        indices: indices(arg, &index)?,
        tangents: get("tangents").map(|a| floats::<4>(arg, "tangents", &a)).transpose()?.unwrap_or_default(),
        ..Default::default()
    })
}
