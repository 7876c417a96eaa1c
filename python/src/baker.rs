//! `bumpbake.Baker`: one Vulkan device, kept, and the bakes run on it. Each call releases the
//! GIL for its device work and codecs, holding only this baker's lock: two threads bake at
//! once on two bakers, one after the other on one.

use crate::arrays;
use crate::errors::{to_py, usage};
use crate::hearing::hear;
use crate::keywords;
use bumpbake::bake::{MipContent, Progress, Step};
use bumpbake::job::{self, Chain, MapName, Origin};
use bumpbake::Baker;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyString};
use std::sync::{Arc, Mutex, MutexGuard};

/// A baker and its device (`device=` an index from `bumpbake devices`, `validation=` the
/// Khronos layer on, failing any bake it complains of; either left out is read from
/// `BUMPBAKE_DEVICE` and `BUMPBAKE_VALIDATION`, as the CLI reads them).
#[pyclass(module = "bumpbake._bumpbake", name = "Baker", frozen)]
pub struct PyBaker {
    baker: Mutex<Baker>,
}

/// The lock, taken whatever a panicked holder left (a bake's error leaves the baker usable).
fn lock(m: &Mutex<Baker>) -> MutexGuard<'_, Baker> {
    m.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// `mips=`: `None` or `False` no chain, `True` the whole chain, an integer that many levels.
fn chain(mips: Option<&Bound<'_, PyAny>>) -> PyResult<Chain> {
    let Some(m) = mips.filter(|m| !m.is_none()) else { return Ok(Chain::None) };
    if m.is_instance_of::<PyBool>() {
        return Ok(if m.extract::<bool>()? { Chain::Full } else { Chain::None });
    }
    match m.extract::<u32>() {
        Ok(n) if n >= 1 => Ok(Chain::Levels(n)),
        _ => Err(usage(format!("mips: expected True, False or a level count of at least 1, not {m}"))),
    }
}

/// `outputs=`: `None` is the normals alone; a string one map; a list those maps.
fn wanted(outputs: Option<&Bound<'_, PyAny>>) -> PyResult<(Vec<MapName>, bool)> {
    let Some(o) = outputs.filter(|o| !o.is_none()) else { return Ok((vec![MapName::Normals], true)) };
    if let Ok(s) = o.downcast::<PyString>() {
        return Ok((vec![MapName::parse(&s.to_cow()?).map_err(to_py)?], true));
    }
    let mut maps = Vec::new();
    for item in o.try_iter().map_err(|_| usage("outputs: expected a map's name or a list of them"))? {
        let name: String = item?.extract().map_err(|_| usage("outputs: expected a map's name or a list of them"))?;
        let map = MapName::parse(&name).map_err(to_py)?;
        if !maps.contains(&map) {
            maps.push(map);
        }
    }
    Ok((maps, false))
}

#[pymethods]
impl PyBaker {
    #[new]
    #[pyo3(signature = (device=None, validation=None))]
    fn new(py: Python<'_>, device: Option<usize>, validation: Option<bool>) -> PyResult<Self> {
        let options = crate::options::options(device, validation)?;
        let baker = py.allow_threads(|| Baker::new(&options)).map_err(to_py)?;
        Ok(PyBaker { baker: Mutex::new(baker) })
    }

    /// The device's name and kind, as `bumpbake devices` prints it.
    #[getter]
    fn device(&self) -> String {
        lock(&self.baker).device().label()
    }

    /// Bakes a 2-D array of heights. `outputs` names the maps wanted (`"normals"`,
    /// `"derivatives"`, `"ao"`, `"curvature"`, `"roughness"`): one name (or none, the normals)
    /// returns that array, a list returns a dict of them. `mips=True` (or a level count) makes
    /// the mip chain: the normals and the roughness then come as a list of levels, level 0
    /// first. The settings are the scene keys (`kernel`, `strength`, `wrap`, …) with their
    /// defaults and rules; `layers` is a list of dicts of layer keys.
    #[pyo3(signature = (height, outputs=None, layers=None, mips=None, progress=None, **settings))]
    #[allow(clippy::too_many_arguments)]
    fn bake<'py>(
        &self,
        py: Python<'py>,
        height: &Bound<'py, PyAny>,
        outputs: Option<&Bound<'py, PyAny>>,
        layers: Option<&Bound<'py, PyAny>>,
        mips: Option<&Bound<'py, PyAny>>,
        progress: Option<PyObject>,
        settings: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (maps, single) = wanted(outputs)?;
        let chain = chain(mips)?;
        let missing = |name: &str| to_py(bumpbake::Error::Internal(format!("{name}: the bake produced no data for it")));
        let table = keywords::table(settings)?;
        let layers = keywords::layers(layers)?;
        let field = arrays::heights("height", height)?;
        let mut baked = self.on_device(py, progress, |baker| {
            let (job, plan) = job::memory_job(&table, &layers, &maps, chain, &Origin::Keywords)?;
            job::bake_memory(baker, &job, &plan, field)
        })?;
        // A chain's levels as a list; without a chain, level 0 alone as its array.
        let levels = |baked: &job::Maps, content: MipContent| -> PyResult<Bound<'py, PyAny>> {
            let levels = job::chain_levels(baked, content).map_err(to_py)?.ok_or_else(|| missing("the chain"))?;
            let mut arrays: Vec<_> =
                levels.into_iter().map(|l| arrays::channels_out(py, l.width, l.height, l.values, l.channels)).collect::<PyResult<_>>()?;
            if let Chain::Levels(n) = chain {
                arrays.truncate(n as usize);
            }
            match chain {
                Chain::None if !arrays.is_empty() => Ok(arrays.swap_remove(0).into_any()),
                _ => Ok(PyList::new(py, arrays)?.into_any()),
            }
        };
        let out = PyDict::new(py);
        for map in &maps {
            let (name, array) = match map {
                MapName::Normals if chain != Chain::None => ("normals", levels(&baked, MipContent::Normals)?),
                MapName::Roughness => ("roughness", levels(&baked, MipContent::Roughness)?),
                MapName::Normals => {
                    ("normals", arrays::normals_out(py, baked.normals.take().ok_or_else(|| missing("normals"))?)?.into_any())
                }
                MapName::Derivatives => {
                    let d = baked.derivatives.take().ok_or_else(|| missing("derivatives"))?;
                    ("derivatives", arrays::channels_out(py, d.width, d.height, d.texels.into_flattened(), 2)?.into_any())
                }
                MapName::Ao => ("ao", arrays::gray_out(py, baked.ao.take().ok_or_else(|| missing("ao"))?)?.into_any()),
                MapName::Curvature => {
                    ("curvature", arrays::gray_out(py, baked.curvature.take().ok_or_else(|| missing("curvature"))?)?.into_any())
                }
            };
            if single {
                return Ok(array);
            }
            out.set_item(name, array)?;
        }
        Ok(out.into_any())
    }

    /// Integrates an (H, W, 3) normal map back into its heights, the exact inverse of the bake
    /// with the same `kernel`, `strength`, `texel_size`, `wrap` and `green` (`bumpbake
    /// height`); returns an (H, W) float32 array in the bake's units, its mean 0.
    #[pyo3(signature = (normals, progress=None, **settings))]
    fn height<'py>(
        &self,
        py: Python<'py>,
        normals: &Bound<'py, PyAny>,
        progress: Option<PyObject>,
        settings: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let table = keywords::table(settings)?;
        let (map, depth) = arrays::normals("normals", normals)?;
        let run = self.on_device(py, progress, |baker| {
            let job = job::memory_height_job(&table, &Origin::Keywords)?;
            let run = job::solve_memory(baker, &job, map, depth)?;
            let messages = baker.validation_messages();
            if !messages.is_empty() {
                return Err(bumpbake::Error::Validation { count: messages.len() });
            }
            Ok(run)
        })?;
        let h = run.heights;
        Ok(arrays::channels_out(py, h.width, h.height, h.texels, 1)?.into_any())
    }

    /// Bakes the height map file `input` into the files `output` names (one path or a list;
    /// `.exr`, `.png`, `.dds`, `.ktx2`) and those of the other file keys (`derivatives`,
    /// `roughness`, `ao`, `curvature`, `pack`, `preview`), exactly as `bumpbake bake` does.
    /// Returns the run's report.
    #[pyo3(signature = (input, output=None, layers=None, progress=None, **settings))]
    fn bake_file<'py>(
        &self,
        py: Python<'py>,
        input: &Bound<'py, PyAny>,
        output: Option<&Bound<'py, PyAny>>,
        layers: Option<&Bound<'py, PyAny>>,
        progress: Option<PyObject>,
        settings: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let input = match keywords::value("input", input)? {
            toml::Value::String(s) => std::path::PathBuf::from(s),
            _ => return Err(usage("input: expected the height map's path")),
        };
        let mut table = keywords::table(settings)?;
        if let Some(o) = output.filter(|o| !o.is_none()) {
            let v = match keywords::value("output", o)? {
                toml::Value::String(s) => toml::Value::Array(vec![toml::Value::String(s)]),
                v => v,
            };
            table.insert("output".into(), v);
        }
        for (key, v) in table.iter_mut() {
            // A single path where the key repeats (`pack="orm.png=gltf"`) is a list of one.
            if matches!(key.as_str(), "pack" | "layer") && matches!(v, toml::Value::String(_)) {
                *v = toml::Value::Array(vec![v.clone()]);
            }
        }
        let layers = keywords::layers(layers)?;
        let report = self.on_device(py, progress, |baker| {
            let mut spec = job::spec_from_table(&table, &Origin::Keywords)?;
            spec.layer.extend(layers);
            let job = job::resolve(&spec, input.clone(), input.display().to_string(), &Origin::Keywords)?;
            let plan = job::JobPlan::new(&job)?;
            let t = std::time::Instant::now();
            let opened = job::open(&job, &plan, false)?;
            let run = job::run_job(baker, &job, &plan, opened)?;
            Ok(serde_json::json!({
                "input": job.input_name,
                "outputs": job.outputs.iter().map(|o| o.name.clone()).collect::<Vec<_>>(),
                "width": run.width,
                "height": run.height,
                "streamed": run.streamed,
                "tiles": run.stats.tiles,
                "plan": plan.to_string(),
                "warnings": run.warnings,
                "wall_ms": t.elapsed().as_secs_f64() * 1e3,
                "gpu_ms": run.gpu().map(|d| d.as_secs_f64() * 1e3),
            }))
        })?;
        crate::json::json_to_py(py, &report)
    }

    /// Bakes the high mesh `high` (a path, a dict of arrays, or a list of them: its parts) into
    /// the low mesh `low`'s UV layout by ray queries, as `bumpbake transfer` does. A mesh dict
    /// holds `positions`, `normals` and `uvs` (v up) per vertex, `indices` three a triangle, and
    /// optionally `tangents` (xyz and the sign w) and `name` (for `match="name"`); a high mesh
    /// needs no `uvs` or `normals`, and may carry `colors` (linear), `material_ids` (one a
    /// triangle) and `materials` (dicts of `name`, `base_color` and `textures`: slot name to an
    /// image array). `outputs` names the maps wanted (`"normals"`, `"misses"`, `"height"`,
    /// `"position"`, `"ao"`, `"thickness"`, `"bent_normals"`, and what the high mesh carries:
    /// `"color"`, `"albedo"`, a slot's name such as `"roughness"`, `"material_id"`,
    /// `"object_id"`, `"uv_islands"`, `"curvature"`, linear as an EXR holds them): one name
    /// (or none, the normals) returns that array, a list a dict of them. The settings are `transfer`'s
    /// flags as scene keys (`size`, `ray_front`, `ray_back`, `cage`, `space`, `green`,
    /// `samples`, `padding`, `match`, `ao_rays`, `ao_distance`, `ao_scope`,
    /// `thickness_distance`).
    #[pyo3(signature = (low, high, outputs=None, progress=None, **settings))]
    fn transfer<'py>(
        &self,
        py: Python<'py>,
        low: &Bound<'py, PyAny>,
        high: &Bound<'py, PyAny>,
        outputs: Option<&Bound<'py, PyAny>>,
        progress: Option<PyObject>,
        settings: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        const NAMES: [&str; 20] = [
            "normals",
            "misses",
            "height",
            "position",
            "ao",
            "thickness",
            "bent_normals",
            "color",
            "albedo",
            "material_id",
            "object_id",
            "uv_islands",
            "curvature",
            "roughness",
            "metallic",
            "metallic_roughness",
            "occlusion",
            "emissive",
            "opacity",
            "specular",
        ];
        let (maps, single): (Vec<String>, bool) = match outputs.filter(|o| !o.is_none()) {
            None => (vec!["normals".into()], true),
            Some(o) if o.downcast::<PyString>().is_ok() => (vec![o.extract()?], true),
            Some(o) => (o.extract().map_err(|_| usage("outputs: expected a map's name or a list of them"))?, false),
        };
        if let Some(bad) = maps.iter().find(|m| !NAMES.contains(&m.as_str())) {
            return Err(usage(format!("outputs: '{bad}' is not a map a transfer makes ({})", NAMES.join(", "))));
        }
        let wanted: Vec<&str> = maps.iter().map(String::as_str).collect();
        let table = keywords::table(settings)?;
        let low = arrays::mesh("low", low, false)?;
        let high = high_parts(high)?;
        let mut baked = self.on_device(py, progress, |baker| job::transfer_memory(baker, &table, &low, &high, &wanted))?;
        let missing = |name: &str| to_py(bumpbake::Error::Internal(format!("{name}: the transfer produced no data for it")));
        let out = PyDict::new(py);
        for name in &maps {
            let array = match name.as_str() {
                "normals" => arrays::normals_out(py, baked.normals.take().ok_or_else(|| missing(name))?)?,
                "misses" => arrays::gray_out(py, baked.misses.take().ok_or_else(|| missing(name))?)?,
                "height" => arrays::gray_out(py, baked.heights.take().ok_or_else(|| missing(name))?)?,
                "ao" => arrays::gray_out(py, baked.ao.take().ok_or_else(|| missing(name))?)?,
                "thickness" => arrays::gray_out(py, baked.thickness.take().ok_or_else(|| missing(name))?)?,
                "bent_normals" => arrays::normals_out(py, baked.bent_normals.take().ok_or_else(|| missing(name))?)?,
                "position" => {
                    let p = baked.positions.take().ok_or_else(|| missing(name))?;
                    arrays::channels_out(py, p.width, p.height, p.values, 3)?
                }
                // What the high mesh carries: (H, W, C) linear, or (H, W) for one channel.
                _ => {
                    let k = baked.carried.iter().position(|(n, _)| n == name).ok_or_else(|| missing(name))?;
                    let (_, l) = baked.carried.swap_remove(k);
                    match l.channels {
                        1 => arrays::gray_out(py, bumpbake::GrayMap { width: l.width, height: l.height, texels: l.values })?,
                        c => arrays::channels_out(py, l.width, l.height, l.values, c)?,
                    }
                }
            };
            if single {
                return Ok(array.into_any());
            }
            out.set_item(name, array)?;
        }
        Ok(out.into_any())
    }

    /// Bakes the mesh files `low` and `high` (a path or a list of them: its parts) into the
    /// files `output` names (one path or a list; `.exr`, `.png`, `.dds`, `.ktx2`) and those of
    /// the other file keys (`misses`, `height`, `position`, `preview`, `roughness`), exactly as
    /// `bumpbake transfer` does. Returns the summary `--json` prints.
    #[pyo3(signature = (low, high, output=None, progress=None, **settings))]
    fn transfer_file<'py>(
        &self,
        py: Python<'py>,
        low: &Bound<'py, PyAny>,
        high: &Bound<'py, PyAny>,
        output: Option<&Bound<'py, PyAny>>,
        progress: Option<PyObject>,
        settings: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let low = match path_text("low", low)? {
            toml::Value::String(s) => std::path::PathBuf::from(s),
            _ => unreachable!("path_text gives a string"),
        };
        let mut table = keywords::table(settings)?;
        let highs: Vec<toml::Value> = match high.downcast::<PyList>() {
            Ok(list) => list.iter().enumerate().map(|(i, h)| path_text(&format!("high[{i}]"), &h)).collect::<PyResult<_>>()?,
            Err(_) => vec![path_text("high", high)?],
        };
        table.insert("high".into(), toml::Value::Array(highs));
        if let Some(o) = output.filter(|o| !o.is_none()) {
            let v = match keywords::value("output", o)? {
                toml::Value::String(s) => toml::Value::Array(vec![toml::Value::String(s)]),
                v => v,
            };
            table.insert("output".into(), v);
        }
        let report = self.on_device(py, progress, |baker| job::transfer_file(baker, &table, low))?;
        crate::json::json_to_py(py, &report)
    }
}

/// The high mesh's parts: one mesh (a path or a dict) or a list of them.
fn high_parts(high: &Bound<'_, PyAny>) -> PyResult<Vec<bumpbake::io::MeshArrays>> {
    // A part's arrays, with what a dict carries besides (colours, materials).
    let part = |arg: &str, m: &Bound<'_, PyAny>| -> PyResult<bumpbake::io::MeshArrays> {
        let mut mesh = arrays::mesh(arg, m, true)?;
        if let Ok(dict) = m.downcast::<PyDict>() {
            crate::carried::read(arg, dict, &mut mesh)?;
        }
        Ok(mesh)
    };
    if let Ok(list) = high.downcast::<PyList>() {
        return list.iter().enumerate().map(|(i, m)| part(&format!("high[{i}]"), &m)).collect();
    }
    Ok(vec![part("high", high)?])
}

/// A path argument as a string, for the table.
fn path_text(arg: &str, p: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    let path: std::path::PathBuf = p.extract().map_err(|_| usage(format!("{arg}: expected a path, not {}", p.get_type())))?;
    Ok(toml::Value::String(path.display().to_string()))
}

impl PyBaker {
    /// Runs `work` on this baker with the GIL released, its lock held, and a progress hook
    /// that hears each step under the GIL: the interpreter's signals are checked (Ctrl-C), then
    /// `progress(pass, done, total)` is called. An exception from either stops the work, and is
    /// what this raises.
    fn on_device<T: Send>(
        &self,
        py: Python<'_>,
        progress: Option<PyObject>,
        work: impl FnOnce(&mut Baker) -> bumpbake::Result<T> + Send,
    ) -> PyResult<T> {
        let failure: Arc<Mutex<Option<PyErr>>> = Arc::default();
        let caught = failure.clone();
        let hook: Progress = Box::new(move |step: Step| {
            Python::with_gil(|py| match hear(py, progress.as_ref(), |py| (step.pass, step.done, step.total).into_pyobject(py)) {
                Ok(()) => true,
                Err(e) => {
                    *caught.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                    false
                }
            })
        });
        let result = py.allow_threads(|| {
            let mut baker = lock(&self.baker);
            baker.set_progress(Some(hook));
            let result = work(&mut baker);
            baker.set_progress(None);
            result
        });
        if let Some(e) = failure.lock().unwrap_or_else(|p| p.into_inner()).take() {
            return Err(e);
        }
        result.map_err(to_py)
    }
}
