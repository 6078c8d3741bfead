//! `plan_many`: many scenes planned in parallel (rayon) with the GIL released.

use std::path::PathBuf;

use grasp_plan::batch::{self, BatchItem, ItemResult};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::json_to_py;
use crate::errors::{IntoPyResult, guard_call, invalid_input};
use crate::plan::Scene;

/// Plans every item in parallel on `jobs` threads (default: one per core) with the GIL
/// released, and returns one dict per item, in input order.
///
/// An item is a `Scene` or a path (str or os.PathLike) to a scene file. A planned item's
/// dict is its report (the same as `plan(scene).report`, every status included). An item
/// that cannot be planned (unreadable or invalid scene file, invalid settings) does not
/// raise: its dict is `{"error": "<cause>", "source": "<scene>"}`. Only a wrong item type
/// (`TypeError`) or `jobs < 1` (`InvalidInputError`) raise.
///
/// With `verify=True` each report with a stable grasp also gets a `"physics"` key: the
/// rigid-body check of `verify()` at the default physics settings.
#[pyfunction]
#[pyo3(signature = (items, jobs=None, verify=false))]
pub fn plan_many<'py>(
    py: Python<'py>,
    items: &Bound<'py, PyAny>,
    jobs: Option<usize>,
    verify: bool,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let mut work = Vec::new();
    let mut load_ms = Vec::new();
    for (i, obj) in items.try_iter()?.enumerate() {
        let obj = obj?;
        if let Ok(scene) = obj.cast::<Scene>() {
            let s = scene.get();
            work.push(BatchItem::scene(i.to_string(), s.inner.clone()));
            load_ms.push(Some(s.load_ms));
        } else if let Ok(path) = obj.extract::<PathBuf>() {
            work.push(BatchItem::scene_file(i.to_string(), path));
            load_ms.push(None);
        } else {
            return Err(PyTypeError::new_err(format!(
                "item {i}: expected a Scene or a scene file path, got {}",
                obj.get_type().name()?
            )));
        }
    }
    if jobs == Some(0) {
        return Err(invalid_input(py, "jobs must be at least 1"));
    }
    let n = work.len();
    guard_call(
        "plan_many",
        || format!("{n} items"),
        || {
            let physics = grasp_plan::physics::PhysicsSettings::default();
            let settings = verify.then_some(&physics);
            let outcomes = py
                .detach(|| batch::plan_all_with(&work, jobs, settings))
                .py_err(py)?;
            outcomes
                .into_iter()
                .zip(load_ms)
                .map(|(o, load)| match o.record.result {
                    ItemResult::Report(mut r) => {
                        if let Some(ms) = load {
                            r.timings.load_ms = ms;
                        }
                        let mut v = serde_json::to_value(&*r)
                            .map_err(|e| invalid_input(py, e.to_string()))?;
                        if let (Some(p), Some(obj)) = (&o.record.physics, v.as_object_mut()) {
                            let p = serde_json::to_value(p)
                                .map_err(|e| invalid_input(py, e.to_string()))?;
                            obj.insert("physics".into(), p);
                        }
                        json_to_py(py, &v, false)
                    }
                    ItemResult::Error(e) => {
                        let d = PyDict::new(py);
                        d.set_item("error", e)?;
                        d.set_item("source", o.record.source)?;
                        Ok(d.into_any())
                    }
                })
                .collect()
        },
    )
}
