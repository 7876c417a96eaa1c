//! What a high mesh dict carries besides its shape: `colors` ((N, 3) or (N, 4) floats, linear),
//! `material_ids` (one a triangle) and `materials` (a list of dicts: `name`, `base_color` (3 or
//! 4 floats, linear) and `textures`, a dict of slot name to an (H, W) or (H, W, C) array of
//! uint8 codes or floats over [0, 1], sRGB for the colour slots).

use crate::errors::usage;
use numpy::{PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// A texture array: its width, height, channels and values over [0, 1].
fn texture(arg: &str, a: &Bound<'_, PyAny>) -> PyResult<(u32, u32, usize, Vec<f32>)> {
    let bad = || usage(format!("{arg}: expected an (H, W) or (H, W, C) array of uint8 or floats, C 1, 3 or 4"));
    let (shape, values): (Vec<usize>, Vec<f32>) = if let Ok(arr) = a.extract::<PyReadonlyArrayDyn<'_, u8>>() {
        (arr.shape().to_vec(), arr.as_array().iter().map(|&v| v as f32 / 255.0).collect())
    } else if let Ok(arr) = a.extract::<PyReadonlyArrayDyn<'_, f32>>() {
        (arr.shape().to_vec(), arr.as_array().iter().copied().collect())
    } else if let Ok(arr) = a.extract::<PyReadonlyArrayDyn<'_, f64>>() {
        (arr.shape().to_vec(), arr.as_array().iter().map(|&v| v as f32).collect())
    } else {
        return Err(bad());
    };
    let (h, w, c) = match shape.as_slice() {
        [h, w] => (*h, *w, 1),
        [h, w, c] if [1, 3, 4].contains(c) => (*h, *w, *c),
        _ => return Err(bad()),
    };
    Ok((w as u32, h as u32, c, values))
}

/// Reads `dict`'s colours, material ids and materials into `mesh`.
pub fn read(arg: &str, dict: &Bound<'_, PyDict>, mesh: &mut bumpbake::io::MeshArrays) -> PyResult<()> {
    let get = |key: &str| dict.get_item(key).ok().flatten().filter(|v| !v.is_none());
    if let Some(c) = get("colors") {
        mesh.colors = match crate::arrays::floats::<4>(arg, "colors", &c) {
            Ok(v) => v,
            Err(_) => crate::arrays::floats::<3>(arg, "colors", &c)?.into_iter().map(|[r, g, b]| [r, g, b, 1.0]).collect(),
        };
    }
    if let Some(ids) = get("material_ids") {
        let ids: Vec<i64> = ids
            .extract()
            .or_else(|_| ids.call_method0("tolist").and_then(|l| l.extract()))
            .map_err(|_| usage(format!("{arg}['material_ids']: expected one integer a triangle")))?;
        mesh.triangle_materials = ids
            .iter()
            .map(|&i| u32::try_from(i).map_err(|_| usage(format!("{arg}['material_ids']: {i} is negative"))))
            .collect::<PyResult<_>>()?;
    }
    if let Some(list) = get("materials") {
        let list = list.downcast::<PyList>().map_err(|_| usage(format!("{arg}['materials']: expected a list of dicts")))?;
        for (k, m) in list.iter().enumerate() {
            let at = format!("{arg}['materials'][{k}]");
            let m = m.downcast::<PyDict>().map_err(|_| usage(format!("{at}: expected a dict (name, base_color, textures)")))?;
            let field = |key: &str| m.get_item(key).ok().flatten().filter(|v| !v.is_none());
            let name: String = match field("name") {
                Some(n) => n.extract().map_err(|_| usage(format!("{at}['name']: expected a string")))?,
                None => format!("material {k}"),
            };
            let base: Vec<f32> = match field("base_color") {
                Some(b) => b.extract().map_err(|_| usage(format!("{at}['base_color']: expected 3 or 4 floats")))?,
                None => vec![1.0; 4],
            };
            let base = match base.as_slice() {
                [r, g, b] => [*r, *g, *b, 1.0],
                [r, g, b, a] => [*r, *g, *b, *a],
                _ => return Err(usage(format!("{at}['base_color']: expected 3 or 4 floats"))),
            };
            let material = mesh.add_material(&name, base);
            if let Some(t) = field("textures") {
                let t = t.downcast::<PyDict>().map_err(|_| usage(format!("{at}['textures']: expected a dict of slot name to array")))?;
                for (slot, a) in t.iter() {
                    let slot: String = slot.extract()?;
                    let (w, h, c, values) = texture(&format!("{at}['textures']['{slot}']"), &a)?;
                    mesh.add_texture(material, &slot, w, h, c, &values).map_err(crate::errors::to_py)?;
                }
            }
        }
    }
    Ok(())
}
