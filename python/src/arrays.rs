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
