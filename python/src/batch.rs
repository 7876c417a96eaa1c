//! `bumpbake.batch`: a scene's jobs, as `bumpbake batch` runs them: up-to-date jobs skipped,
//! the report returned as the JSON `--json` writes, with the GIL released while it runs.

use crate::errors::{to_py, usage};
use crate::hearing::hear;
use crate::json::json_to_py;
use crate::keywords;
use bumpbake::batch::{BatchOptions, JobReport, Scene, Shard};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The scene: a path to its TOML, or its tables as a dict (paths relative to `root`, else to
/// the current directory).
fn scene(py: Python<'_>, scene: &Bound<'_, PyAny>, root: Option<PathBuf>) -> PyResult<Scene> {
    let value = keywords::value("scene", scene)?;
    match value {
        toml::Value::String(path) => py.allow_threads(|| Scene::load(std::path::Path::new(&path))).map_err(to_py),
        toml::Value::Table(table) => {
            let text = toml::to_string(&table).map_err(|e| usage(format!("scene: cannot be written as TOML: {e}")))?;
            let root = root.unwrap_or_else(|| PathBuf::from("."));
            py.allow_threads(|| Scene::parse(&text, &root.join("<scene>"))).map_err(to_py)
        }
        _ => Err(usage("scene: expected a scene file's path or its tables as a dict")),
    }
}

/// Runs a scene (a path, or a dict of its tables) as `bumpbake batch` does and returns its
/// report. `force` re-bakes what is up to date, `shard=(i, n)` bakes shard i of n,
/// `dry_run` plans only; `progress(job, done, total)` hears each job as it ends, and an
/// exception it raises (or Ctrl-C) stops the batch before its next bake and is raised.
#[pyfunction]
#[pyo3(signature = (scene, force=false, shard=None, dry_run=false, root=None, device=None, validation=None, progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn batch<'py>(
    py: Python<'py>,
    scene: &Bound<'py, PyAny>,
    force: bool,
    shard: Option<(usize, usize)>,
    dry_run: bool,
    root: Option<PathBuf>,
    device: Option<usize>,
    validation: Option<bool>,
    progress: Option<PyObject>,
) -> PyResult<Bound<'py, PyAny>> {
    let scene = self::scene(py, scene, root)?;
    let shard = match shard {
        None => None,
        Some((index, count)) => Some(format!("{index}/{count}").parse::<Shard>().map_err(|e| usage(format!("shard: {e}")))?),
    };
    // Ctrl-C is seen as each job ends (the interpreter's signal check, under the GIL): the
    // batch stops before its next bake, the jobs already baked written, and the
    // KeyboardInterrupt is raised.
    let stop = Arc::new(AtomicBool::new(false));
    let options = BatchOptions { dry_run, force, shard, baker: crate::options::options(device, validation)?, stop: Some(stop.clone()) };
    let mut failure: Option<PyErr> = None;
    let report = py.allow_threads(|| {
        let mut hear = |r: &JobReport, done: usize, total: usize| {
            if failure.is_some() {
                return;
            }
            Python::with_gil(|py| {
                let heard = hear(py, progress.as_ref(), |py| {
                    let job = serde_json::to_value(r).map_err(|e| usage(format!("progress: {e}")))?;
                    (json_to_py(py, &job)?, done, total).into_pyobject(py)
                });
                if let Err(e) = heard {
                    stop.store(true, Ordering::Relaxed);
                    failure = Some(e);
                }
            });
        };
        bumpbake::batch::run(&scene, &options, &mut hear)
    });
    if let Some(e) = failure {
        return Err(e);
    }
    let report = report.map_err(to_py)?;
    let json = serde_json::to_value(&report).map_err(|e| usage(format!("report: {e}")))?;
    json_to_py(py, &json)
}
