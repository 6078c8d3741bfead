//! `grasp_rs.render`: the picture of `grasp render` from Python.

use std::path::PathBuf;

use grasp_plan::render::{Framing, ImageFormat, Panels, RenderOptions, View, render_report};
use grasp_plan::scene::ResolveOptions;
use pyo3::prelude::*;

use crate::errors::{IntoPyResult, guard_call, invalid_input};
use crate::plan::report_value;

/// Draws a plan report as a PNG or SVG (by `out`'s extension), written atomically: the
/// scene rebuilt from the report alone (object, obstacles, robot at the final `q`) with the
/// grasp plane, contacts, contact forces and wrist path, from `view` (`"front"`, `"side"`,
/// `"top"`, `"iso"` or `"AZIMUTH,ELEVATION"` in degrees), beside the wrist trajectory of the
/// paper's Figure 8. `size` is `(width, height)` in pixels (100 to 8192 each; `None`:
/// 1200 × 600), `plot` one of `"both"`, `"scene"`, `"wrist"`, `frame` `"grasp"` (fit to
/// the grasp) or `"scene"`.
/// `report` is a plan report dict, its JSON text or a `plan_many` record. Bad options raise
/// `InvalidInputError` naming the option.
#[pyfunction]
#[pyo3(signature = (
    report, out, *, view="iso", size=None, plot="both", frame="grasp",
    accept_changed_files=false
))]
#[allow(clippy::too_many_arguments)]
pub fn render(
    py: Python<'_>,
    report: &Bound<'_, PyAny>,
    out: PathBuf,
    view: &str,
    size: Option<(i64, i64)>,
    plot: &str,
    frame: &str,
    accept_changed_files: bool,
) -> PyResult<()> {
    let value = report_value(py, report)?;
    let default = RenderOptions::default().size;
    let size = size.unwrap_or((i64::from(default.0), i64::from(default.1)));
    let side = |v: i64| {
        u32::try_from(v).map_err(|_| {
            invalid_input(
                py,
                format!(
                    "render option `size`: {}x{}: each side must be 100 to 8192 pixels",
                    size.0, size.1
                ),
            )
        })
    };
    let options = RenderOptions {
        view: view.parse::<View>().py_err(py)?,
        size: (side(size.0)?, side(size.1)?),
        panels: plot.parse::<Panels>().py_err(py)?,
        framing: frame.parse::<Framing>().py_err(py)?,
    };
    options.validate().py_err(py)?;
    let format = ImageFormat::from_path(&out).py_err(py)?;
    let resolve = ResolveOptions {
        accept_changed_files,
    };
    guard_call(
        "render",
        || out.display().to_string(),
        || {
            py.detach(|| {
                let bytes = render_report(&value, None, &resolve, &options, format)?;
                grasp_plan::io::write_atomic(&out, &bytes)
            })
            .py_err(py)
        },
    )
}
