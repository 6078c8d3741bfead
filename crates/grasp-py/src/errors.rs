//! Python exceptions and the mapping of Rust errors onto them.
//!
//! * `GraspError(Exception)` — base of every exception raised by grasp_rs.
//! * `InvalidInputError(GraspError, ValueError)` — input that is wrong: every variant of
//!   `grasp_core::Error`, `grasp_robot::Error` (and `grasp_plan::PlanError`) maps here; the
//!   message is the Rust error's `Display` followed by its `source()` chain.
//! * `NoGraspError(GraspError)` — a no-grasp outcome, raised only where the caller asked for
//!   it (`raise_on_failure=True`); by default such outcomes are returned as a status.
//!
//! A Rust panic (a bug) is caught at the boundary and raised as
//! `GraspError("internal error: …")` rather than pyo3's `PanicException` (a
//! `BaseException`, which `except Exception` would not catch).

use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

pyo3::create_exception!(
    grasp_rs,
    GraspError,
    PyException,
    "Base class of every exception raised by grasp_rs."
);
pyo3::create_exception!(
    grasp_rs,
    NoGraspError,
    GraspError,
    "No stable or feasible grasp (raised only where asked for, e.g. `raise_on_failure=True`)."
);

static INVALID_INPUT: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// `InvalidInputError(GraspError, ValueError)`: two bases, which `create_exception!` cannot
/// express, so the class is made with `type(name, bases, dict)`.
pub fn invalid_input_type(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    INVALID_INPUT
        .get_or_try_init(py, || -> PyResult<Py<PyType>> {
            let bases = PyTuple::new(
                py,
                [py.get_type::<GraspError>(), py.get_type::<PyValueError>()],
            )?;
            let dict = PyDict::new(py);
            dict.set_item("__module__", "grasp_rs")?;
            dict.set_item(
                "__doc__",
                "Input that is wrong (bad mesh, URDF, scene, setting, face index, …). \
                 Also a ValueError. The message is the Rust error with its cause chain.",
            )?;
            let ty = py
                .get_type::<PyType>()
                .call1(("InvalidInputError", bases, dict))?;
            Ok(ty.cast_into::<PyType>()?.unbind())
        })
        .map(|t| t.bind(py))
}

/// The error's `Display` followed by every `source()` whose text it does not already
/// contain, joined by `": "`.
pub fn message_with_causes(e: &dyn std::error::Error) -> String {
    grasp_plan::error::error_chain(e)
}

/// An `InvalidInputError` with this message.
pub fn invalid_input(py: Python<'_>, msg: impl Into<String>) -> PyErr {
    match invalid_input_type(py) {
        Ok(ty) => PyErr::from_type(ty.clone(), msg.into()),
        Err(e) => e,
    }
}

/// Maps any Rust library error to `InvalidInputError` (message with the cause chain).
pub fn to_py_err(py: Python<'_>, e: &dyn std::error::Error) -> PyErr {
    invalid_input(py, message_with_causes(e))
}

/// Extension to turn `Result<T, E: Error>` into `PyResult<T>`.
pub trait IntoPyResult<T> {
    /// Maps the error with [`to_py_err`].
    fn py_err(self, py: Python<'_>) -> PyResult<T>;
}

impl<T, E: std::error::Error> IntoPyResult<T> for Result<T, E> {
    fn py_err(self, py: Python<'_>) -> PyResult<T> {
        self.map_err(|e| to_py_err(py, &e))
    }
}

/// Runs `f`, turning a panic into `GraspError("internal error: …")`.
pub fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(GraspError::new_err(format!(
                "internal error (a bug in grasp_rs, please report): {what}"
            )))
        }
    }
}

/// Test hook: panics inside [`guard`], to check that a Rust panic surfaces as
/// `GraspError("internal error …")` (not part of the public API).
#[pyfunction]
pub fn _panic_for_tests() -> PyResult<()> {
    guard(|| panic!("deliberate panic from the test hook"))
}

/// Registers the exception classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("GraspError", py.get_type::<GraspError>())?;
    m.add("InvalidInputError", invalid_input_type(py)?)?;
    m.add("NoGraspError", py.get_type::<NoGraspError>())?;
    m.add_function(pyo3::wrap_pyfunction!(_panic_for_tests, m)?)?;
    Ok(())
}
